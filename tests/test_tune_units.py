"""The tuner's parts one at a time (rrtqx_verify.tune): the rounding of the drawn constants, the violation
the optimiser is told, a candidate's scores, the evaluation's bookkeeping (which candidates run, which rows
are whose), the verdict's ratio, zero control's comparison, the table and the TOML writer. No simulation
runs here: where a part calls the learner, a stand-in returns rows that name their candidate and seed."""

from __future__ import annotations

import dataclasses
import json
import re
import time

import optuna
import pytest

from rrtqx.errors import ParameterError
from rrtqx.scenario import load_scenario
from rrtqx_verify.tune import output, search, space
from rrtqx_verify.tune.space import SearchSpace, round_sig
from rrtqx_verify.truth.conditions import condition_truth

LIMITS = {"gain_error": 0.10, "gain_error_integrated": 0.05, "disturbance_gain_error": 0.20}


@pytest.mark.parametrize("v", [1.23441, 0.123441, 1.23456, 45.6712, 0.0098765, 7.0])
def test_the_rounding_keeps_each_capped_constant_on_its_safe_side(v):
    """Four digits, to the nearest when that is on the constant's safe side (below for beta, L1, alpha_d,
    alpha_a; above for L and alpha_c), else just past it."""
    out = space._rounded({k: v for k in ("beta", "L1", "alpha_d", "alpha_a", "L", "alpha_c", "dwell")})
    near = round_sig(v)
    for k in ("beta", "L1", "alpha_d", "alpha_a"):
        assert out[k] <= v and out[k] >= v * (1 - 2e-3) and out[k] == round_sig(out[k])
        assert out[k] == near or near > v
    for k in ("L", "alpha_c"):
        assert out[k] >= v and out[k] <= v * (1 + 2e-3) and out[k] == round_sig(out[k])
        assert out[k] == near or near < v
    assert out["dwell"] == near


def test_the_probe_scale_and_the_fractions_are_drawn_on_a_log_scale():
    """The probe's scale spans three decades: it is drawn log-uniformly, as are L1's, alpha_d's and L's."""
    sc = load_scenario("rover-di-game")
    sp = SearchSpace(sc, condition_truth(sc), "consistent")
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    trial = study.ask()
    sp.sample(trial)
    dist = trial.distributions
    assert all(dist[k].log for k in ("probe_scale", "L1_fraction", "alpha_d_fraction", "L_over_K", "dwell"))
    assert not dist["beta"].log and not dist["alpha_a_fraction"].log


def _row(converged=False, **errors):
    row = {"converged": converged, **{k: None for k in LIMITS}}
    row.update(errors)
    return row


def test_the_violation_is_the_largest_relative_excess():
    assert search._violation(_row(True, gain_error=5.0)) == 0.0
    assert search._violation(_row()) == 100.0  # no gain: diverged
    assert search._violation(_row(gain_error=0.2)) == pytest.approx(2.0)  # twice its limit, the others unmeasured
    assert search._violation(_row(gain_error=0.05, gain_error_integrated=0.2)) == pytest.approx(4.0)
    assert search._violation(_row(gain_error=1e6)) == pytest.approx(101.0)  # capped
    # not converged for another reason, every error half its limit: 1, no credit for the slack
    assert search._violation(_row(gain_error=0.05, gain_error_integrated=0.025, disturbance_gain_error=0.1)) == 1.0


def _scored_row(seed, converged=True, events=10.0, cost_ratio=1.2):
    return {"seed": seed, "converged": converged, "failures": [] if converged else ["gain error"],
            "gain_error": 0.01, "gain_error_integrated": 0.01, "disturbance_gain_error": 0.01,
            "events_per_horizon": events, "events_last_horizon": 3, "min_inter_event_time": 0.1,
            "cost": 2.0 * cost_ratio, "cost_ratio": cost_ratio, "saddle_point_cost": 2.0, "zero_control_cost": 5.0,
            "time_to_converge": 1.0}


def test_a_candidates_scores_over_its_seeds():
    rows = [_scored_row(0), _scored_row(1, converged=False, events=20.0), _scored_row(2, events=30.0)]
    s = search.score_candidate(rows)
    assert s["seeds"] == 3 and s["converged"] == 2 and s["convergence_share"] == pytest.approx(2 / 3)
    assert s["events_per_horizon"] == pytest.approx(20.0) and s["failures"] == ["gain error"]


def test_a_score_missing_on_one_seed_is_missing():
    """The worst and the mean over the seeds exist only when every seed measured them."""
    rows = [_scored_row(0), _scored_row(1), _scored_row(2)]
    rows[1] = {**rows[1], "gain_error": None, "saddle_point_cost": None}
    s = search.score_candidate(rows)
    assert s["gain_error"] is None and s["saddle_point_cost"] is None
    assert s["gain_error_integrated"] == 0.01 and s["zero_control_cost"] == 5.0


def test_a_candidates_failures_are_its_first_five():
    rows = [{**_scored_row(k, converged=False), "failures": [f"f{k}", f"f{k + 3}"]} for k in range(4)]
    assert search.score_candidate(rows)["failures"] == ["f0", "f1", "f2", "f3", "f4"]


def test_the_sort_key_ranks_by_the_objective_then_the_others_in_order():
    score = {"events_per_horizon": 1.0, "time_to_converge": 2.0, "cost_ratio": 3.0}
    assert search._sort_key(score, "time") == (2.0, 1.0, 3.0)
    assert search._sort_key(score, "cost") == (3.0, 1.0, 2.0)
    assert search._sort_key(score, "events") == (1.0, 2.0, 3.0)


def test_the_search_refuses_a_share_outside_zero_to_one():
    sc = load_scenario("rover-di-game")
    args = ("events", 4, 1, 2, 2, 4)
    for share in (1.0, 0.5, 1e-9):
        search._validate(*args, share, sc)
    for share in (0.0, -0.5, 1.5):
        with pytest.raises(ParameterError, match="--min-share"):
            search._validate(*args, share, sc)


def test_the_evaluation_runs_the_defaults_even_outside_the_conditions_and_gives_each_candidate_its_rows(monkeypatch):
    """Candidates outside their conditions are not simulated, except the defaults (index -1, the
    reference); each simulated candidate gets the rows of its own runs, one per seed in order."""
    sc = load_scenario("rover-di-game")
    monkeypatch.setattr(search, "map_tasks", lambda fn, tasks, **kw: [fn(t) for t in tasks])
    monkeypatch.setattr(search, "_score_seed", lambda task: _scored_row(task[4], events=task[0].trigger.beta))
    base = space.scenario_constants(sc, "consistent")
    cands = [{"index": i, "constants": dict(base, beta=b), "conditions_hold": ok}
             for i, b, ok in ((-1, 0.11, False), (0, 0.22, True), (1, 0.33, False), (2, 0.44, True))]
    search._evaluate(cands, sc, "consistent", [5, 6], 2, "episodes", {}, keep_rows=True)
    by = {c["index"]: c for c in cands}
    assert by[1]["score"] is None and not by[1]["feasible"]
    for i, b in ((-1, 0.11), (0, 0.22), (2, 0.44)):
        rows = by[i]["score"]["rows"]
        assert [r["seed"] for r in rows] == [5, 6] and all(r["events_per_horizon"] == b for r in rows)
    assert by[0]["feasible"] and by[2]["feasible"] and not by[-1]["feasible"]


def _learn_out(cost, saddle):
    return {"status": "ok", "verdict": {"time_within_gain_threshold": 0.5, "converged": True, "failures": []},
            "min_inter_event_time_per_episode": [0.2, None], "baselines": {"saddle_point_cost": saddle,
                                                                           "zero_control_cost": 9.0},
            "gain_error": 0.01, "gain_error_integrated": 0.02, "disturbance_gain_error": 0.03,
            "events_per_episode": [4, 6], "events": 6, "cost": cost}


@pytest.mark.parametrize("saddle, ratio", [(0.5, 6.0), (2.0, 1.5), (0.0, None), (None, None), (-1.0, None)])
def test_a_runs_cost_ratio_is_to_a_positive_saddle_value(monkeypatch, saddle, ratio):
    import rrtqx_verify.checks.learn as learn

    monkeypatch.setattr(learn, "learn_summary", lambda *a, **k: _learn_out(3.0, saddle))
    row = search._score_seed((None, "consistent", 2, "episodes", 7))
    assert row["cost_ratio"] == ratio and row["events_per_horizon"] == 5.0 and row["min_inter_event_time"] == 0.2


def _held(share=1.0, events=5.0):
    return {"convergence_share": share, "converged": round(3 * share), "seeds": 3, "failures": ["x"],
            "events_per_horizon": events}


@pytest.mark.parametrize("dflt_events, ratio", [(1.0, 0.5), (2.0, 0.25), (0.0, None)])
def test_the_verdicts_ratio_to_the_defaults(dflt_events, ratio):
    v = search._verdict(_held(events=0.5), _held(events=dflt_events), "events", 0.95)
    assert v["objective_ratio_to_defaults"] == ratio
    assert v["holds"] == (dflt_events > 0.5)
    assert v["objective_chosen"] == 0.5 and v["objective_defaults"] == dflt_events


def test_chosen_constants_that_also_miss_the_share_must_beat_the_defaults_objective():
    """Missing the share is excused against defaults that miss it only when the chosen constants reach it: with
    both below it, chosen constants worse in the objective fail on both counts."""
    v = search._verdict(_held(share=0.5, events=9.0), _held(share=0.5, events=1.0), "events", 0.95)
    assert not v["holds"] and len(v["failures"]) == 2 and "do not beat the defaults" in v["failures"][1]


def test_the_verdict_reports_no_objective_for_defaults_that_have_none():
    v = search._verdict(_held(events=0.5), _held(events=None), "events", 0.95)
    assert v["objective_defaults"] is None and v["objective_chosen"] == 0.5 and v["objective_ratio_to_defaults"] is None


def test_the_held_out_seeds_are_consecutive_after_the_offset():
    """n held-out seeds seed + HELD_OUT_OFFSET + i, i < n: distinct, and apart from every search seed."""
    for seed in (0, 3, 7, 100):
        held = search.held_out_seeds(seed, 12)
        assert held == list(range(seed + search.HELD_OUT_OFFSET, seed + search.HELD_OUT_OFFSET + 12))
    assert search.held_out_seeds(5, 0) == []


@pytest.mark.parametrize("zero, learner, same", [(1.0, 1.0, True), (1.009, 1.0, True), (1.02, 1.0, False),
                                                 (0.5, 1.0, True), (None, 1.0, False), (1.0, None, False)])
def test_zero_control_does_as_well_within_one_percent(zero, learner, same):
    assert search._zero_as_well({"zero_control_cost": zero, "learner_cost": learner}) is same


def test_the_table_shows_each_rows_scores():
    k = {"beta": 0.9, "L": 3.0, "L1": 1.0, "alpha_a": 0.4, "alpha_d": 20.0, "dwell": 0.08}
    score = {"converged": 3, "seeds": 3, "events_per_horizon": 12.0, "min_inter_event_time": 0.05,
             "time_to_converge": 2.0, "cost_ratio": 1.1, "gain_error": 0.004}
    out = {"candidates": [{"index": 0, "constants": k, "score": score}], "pareto_front": [0],
           "defaults": {"index": -1, "constants": k, "score": dict(score, converged=1, events_per_horizon=30.0)},
           "chosen": {"index": 0}}
    rows = output.pareto_table(out).splitlines()[2:]
    assert rows[0].startswith("| 0 (chosen) | 3/3 | 12 |") and rows[1].startswith("| defaults | 1/3 | 30 |")


def test_booleans_are_written_as_toml_booleans():
    assert output.dump_toml({"a": True, "b": False, "t": {"c": False}}) == "a = true\nb = false\n\n[t]\nc = false\n"


def test_a_comment_line_takes_a_word_that_fills_it_to_99_characters_exactly():
    """The width is 99 characters included: a word that makes the line exactly 99 long stays on it; a word too
    long for any line stands alone on its own (no empty comment line before it)."""
    assert output._header("a" * 97 + " b").splitlines() == ["# " + "a" * 97, "# b"]
    assert output._header("a" * 50 + " " + "c" * 46 + " b").splitlines() == ["# " + "a" * 50 + " " + "c" * 46, "# b"]
    assert output._header("a" * 50 + " " + "c" * 47).splitlines() == ["# " + "a" * 50, "# " + "c" * 47]
    assert output._header("a" * 98 + " b").splitlines() == ["# " + "a" * 98, "# b"]
    assert output._header("b " + "a" * 98).splitlines() == ["# b", "# " + "a" * 98]


def test_the_header_is_filled_greedily_to_its_width():
    """Every comment line of the header is at most 99 characters and none could have taken the next
    line's first word."""
    lines = output._header().splitlines()
    assert all(ln.startswith("#") and len(ln) <= 99 for ln in lines)
    for a, b in zip(lines, lines[1:]):
        assert len(a) + 1 + len(b.split()[1]) > 99
    assert " ".join(w for ln in lines for w in ln.split()[1:]) == output.MODEL_KNOWLEDGE


def test_the_default_dwell_is_eight_of_the_learners_steps():
    """Without a dwell the consistent learner waits 8 sampling steps: the game's, or in a scenario without a
    game the navigation's, as the navigating learner itself does."""
    import numpy as np

    from rrtqx.navigation.parts import build_parts

    game = load_scenario("rover-di-game")
    game = dataclasses.replace(game, trigger=dataclasses.replace(game.trigger, dwell=None))
    assert space.scenario_constants(game, "consistent")["dwell"] == pytest.approx(8 * game.game.dt)
    nav = load_scenario("rover-di")
    nav = dataclasses.replace(nav, trigger=dataclasses.replace(nav.trigger, dwell=None))
    assert nav.game is None
    dwell = space.scenario_constants(nav, "consistent")["dwell"]
    assert dwell == pytest.approx(8 * nav.navigation.dt)
    learner = build_parts(nav, np.random.SeedSequence(0), controller="learner").controller.lrn
    assert learner.dwell == pytest.approx(dwell)
    assert space.scenario_constants(nav, "paper")["dwell"] == 0.0
    with pytest.raises(ParameterError, match="sampling step"):
        space.scenario_constants(dataclasses.replace(nav, navigation=None), "consistent")


@pytest.mark.parametrize("v, want", [(1.23456, 1.235), (-0.000123456, -0.0001235), (98766.0, 98770.0), (7.0, 7.0),
                                     (0.0, 0.0), (float("inf"), float("inf"))])
def test_round_sig_keeps_four_significant_digits(v, want):
    assert space.round_sig(v) == want


def test_a_paper_search_draws_the_paper_learners_constants():
    """The paper learner's candidates draw alpha_c freely and a paper time basis; no probe, no hat basis."""
    sc = load_scenario("rover-di-game")
    sp = SearchSpace(sc, condition_truth(sc), "paper")
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    for _ in range(4):
        trial = study.ask()
        c = sp.sample(trial)
        assert "probe_scale" not in c and c["time_basis"] in ("constant", "legendre:2", "legendre:3")
        d = trial.distributions["alpha_c_over_alpha_a"]
        assert d.log and d.low == pytest.approx(1.01 * space.ALPHA_RATIO) and d.high == 1000.0  # up to 1000 alpha_a
        study.tell(trial, 0.0)


def test_the_nothing_line_says_why_nothing_converged():
    ok = [{"conditions_hold": True, "conditions_failed": []}]
    assert "every run diverged" in search._nothing_line("consistent", None, 3, ok)
    best = {"index": 4, "score": {"failures": ["gain error 0.3 > 0.1"], "gain_error": 0.3,
                                  "gain_error_integrated": 0.2, "converged": 1, "seeds": 3}}
    line = search._nothing_line("consistent", best, 3, ok)
    assert "best reached gain error 0.3" in line and "1/3 seeds (candidate 4: gain error 0.3 > 0.1)" in line


def test_reaching_the_share_the_defaults_miss_is_better_at_the_share_itself():
    """Defaults below the share and the chosen constants exactly at it: better whatever the objective."""
    v = search._verdict(_held(share=0.95, events=9.0), _held(share=0.5, events=1.0), "events", 0.95)
    assert v["holds"] and v["failures"] == []


@pytest.mark.parametrize("batch", [4, 3])
def test_a_tune_draws_exactly_its_candidates_in_batches(monkeypatch, batch):
    """candidates = 5 in batches of 4 (4, then the 1 left) or 3 (3, then 2): 5 drawn, numbered 0-4 once; the
    search's time lies within the whole run's. The simulations are stand-ins (every run converges)."""
    monkeypatch.setattr(search, "map_tasks", lambda fn, tasks, **kw: [fn(t) for t in tasks])
    monkeypatch.setattr(search, "_score_seed", lambda task: _scored_row(task[4], events=task[0].trigger.beta))
    out = search.tune(load_scenario("rover-di-game"), candidates=5, batch=batch, seeds=1, held_out=1, horizons=1,
                      executor="serial")
    assert out["drawn"] == 5 and [c["index"] for c in out["candidates"]] == [0, 1, 2, 3, 4]
    assert 0.0 <= out["timing"]["search_s"] <= out["timing"]["total_s"]


def _scored(events, feasible=True, cost=1.5, gain=0.02):
    return {"score": {"events_per_horizon": events, "cost_ratio": cost, "gain_error": gain,
                      "time_to_converge": 1.0}, "feasible": feasible}


def test_identical_candidates_both_stay_on_the_pareto_front():
    """Equal in every objective, neither dominates the other (domination needs one strict improvement)."""
    cands = [dict(_scored(10.0), index=0), dict(_scored(10.0), index=1), dict(_scored(12.0), index=2)]
    assert search.pareto_front(cands) == [0, 1]


@pytest.mark.parametrize("flag", ["candidates", "seeds", "held_out", "horizons", "batch"])
def test_a_count_of_zero_is_refused(flag):
    kw = dict(objective="events", candidates=4, seeds=1, held_out=1, horizons=1, batch=4, min_share=0.9,
              scenario=load_scenario("rover-di-game"))
    search._validate(**kw)
    with pytest.raises(ParameterError, match="--" + flag.replace("_", "-")):
        search._validate(**dict(kw, **{flag: 0}))


def test_the_dwell_default_reads_a_learner_named_at_run_time():
    """A learner's name read from a command line is a string built at run time: it is the consistent learner."""
    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, trigger=dataclasses.replace(sc.trigger, dwell=None))
    name = "".join(["consis", "tent"])
    assert space._effective_dwell(sc, name) == space._effective_dwell(sc, "consistent") > 0.0


def _stub_search(monkeypatch) -> list:
    """tune() in process with stand-in simulations (a run's events are its beta); returns the list that
    receives the Optuna studies it creates."""
    monkeypatch.setattr(search, "map_tasks", lambda fn, tasks, **kw: [fn(t) for t in tasks])
    monkeypatch.setattr(search, "_score_seed", lambda task: _scored_row(task[4], events=task[0].trigger.beta))
    studies = []
    real = optuna.create_study
    monkeypatch.setattr(optuna, "create_study", lambda **kw: studies.append(real(**kw)) or studies[-1])
    return studies


def test_every_candidate_is_told_to_the_optimiser_with_its_value_and_constraints(monkeypatch):
    """Each drawn trial is told: complete, with the candidate's objective value and its two constraints."""
    studies = _stub_search(monkeypatch)
    out = search.tune(load_scenario("rover-di-game"), candidates=5, batch=4, seeds=1, held_out=1, horizons=1,
                      executor="serial")
    trials = studies[0].trials
    assert len(trials) == 5 and all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    for t, c in zip(trials, out["candidates"]):
        want = search._objective_value(c["score"], "events") if c["score"] else search._PENALTY
        assert t.value == want and set(t.constraints) == {"conditions_failed", "not_converged"}
        assert t.constraints["conditions_failed"] == float(len(c["conditions_failed"]))


@pytest.mark.parametrize("chosen", [True, False])
def test_the_held_out_line_counts_its_runs(monkeypatch, capsys, chosen):
    """The progress line counts the held-out runs: the defaults on each seed, and the chosen constants too."""
    monkeypatch.setattr(search, "map_tasks", lambda fn, tasks, **kw: [fn(t) for t in tasks])
    monkeypatch.setattr(search, "_score_seed", lambda task: _scored_row(task[4], converged=chosen))
    t0 = time.perf_counter()
    search.tune(load_scenario("rover-di-game"), candidates=2, batch=2, seeds=1, held_out=3, horizons=1,
                executor="serial", progress=True)
    wall = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert f"3 held-out seeds ({6 if chosen else 3} runs)" in err
    took = re.search(r"tune: 2/2 candidates, \d+ feasible \((\d+) s\)", err)
    assert took is not None and int(took.group(1)) <= wall + 1.0  # the seconds since the search began


def test_a_candidates_least_margin_is_that_of_its_conditions():
    """_candidate's min_condition_margin: the least margin over the conditions that have one."""
    from rrtqx_verify.truth.conditions import check_conditions

    sc = load_scenario("rover-di-game")
    tt = condition_truth(sc)
    consts = space.scenario_constants(sc, "consistent")
    c = search._candidate(0, consts, sc, "consistent", tt)
    margins = [x.margin for x in check_conditions(space.with_constants(sc, consts, "consistent"), truth=tt)]
    assert c["min_condition_margin"] == min(m for m in margins if m is not None)


def test_the_pareto_plot_draws_each_group_and_the_front_where_it_says(monkeypatch, tmp_path):
    """Left: cost ratio, right: gain error, the candidates that did not converge and those that did each in
    their own scatter, and the front (the defaults on it) as the line of the left axes."""
    figs = []
    monkeypatch.setattr(output, "save_png", lambda fig, path, dpi=None: figs.append(fig))
    cands = [dict(_scored(10.0, False, 2.0, 0.5), index=0), dict(_scored(20.0, True, 1.2, 0.03), index=1),
             dict(_scored(30.0, True, 1.1, 0.04), index=2)]
    out = {"scenario": "s", "learner": "consistent", "drawn": 3, "candidates": cands,
           "defaults": dict(_scored(15.0, True, 1.3, 0.05), index=-1), "pareto_front": [-1, 1, 2],
           "chosen": {"search_score": cands[1]["score"]}}
    output.plot_pareto(out, str(tmp_path / "p.png"))
    ax0, ax1 = figs[0].axes
    assert ax0.collections[0].get_offsets().tolist() == [[10.0, 2.0]]
    assert ax0.collections[1].get_offsets().tolist() == [[20.0, 1.2], [30.0, 1.1]]
    assert ax1.collections[0].get_offsets().tolist() == [[10.0, 0.5]]
    assert ax1.collections[1].get_offsets().tolist() == [[20.0, 0.03], [30.0, 0.04]]
    line = [ln for ln in ax0.lines if ln.get_label().startswith("Pareto")][0]
    assert line.get_xydata().tolist() == [[15.0, 1.3], [20.0, 1.2], [30.0, 1.1]]

    def marks(ax, label):
        return [c.get_offsets().tolist() for c in ax.collections if c.get_label() == label]

    assert marks(ax0, "defaults") == [[[15.0, 1.3]]] and marks(ax1, "defaults") == [[[15.0, 0.05]]]
    assert marks(ax0, "chosen") == [[[20.0, 1.2]]] and marks(ax1, "chosen") == [[[20.0, 0.03]]]


def test_the_pareto_plot_draws_thin_lines_and_small_legends_as_the_reports_figures_do(monkeypatch, tmp_path):
    """The front and the 0.10 threshold at line width 0.8, each panel's legend at 7 pt, on a figure of
    12 x 4.8 in; the defaults and the chosen point marked at 120 pt^2 in both panels, the candidates at 18."""
    figs = []
    monkeypatch.setattr(output, "save_png", lambda fig, path, dpi=None: figs.append(fig))
    cands = [dict(_scored(20.0, True, 1.2, 0.03), index=0)]
    out = {"scenario": "s", "learner": "consistent", "drawn": 1, "candidates": cands,
           "defaults": dict(_scored(15.0, True, 1.3, 0.05), index=-1), "pareto_front": [-1, 0], "chosen": None}
    output.plot_pareto(out, str(tmp_path / "p.png"))
    ax0, ax1 = figs[0].axes
    front = [ln for ln in ax0.lines if ln.get_label().startswith("Pareto")][0]
    limit = [ln for ln in ax1.lines if ln.get_label() == "gain error 0.10"][0]
    assert front.get_linewidth() == 0.8 and limit.get_linewidth() == 0.8 and list(limit.get_ydata()) == [0.1, 0.1]
    assert all(t.get_fontsize() == 7 for a in (ax0, ax1) for t in a.get_legend().get_texts())
    assert figs[0].get_size_inches().tolist() == [12.0, 4.8]
    for a in (ax0, ax1):
        sizes = {c.get_label(): c.get_sizes().tolist() for c in a.collections}
        assert sizes["defaults"] == [120.0] and sizes["converged at every search seed"] == [18.0], sizes


def test_a_candidate_converged_at_each_of_many_seeds_is_feasible(monkeypatch):
    """Feasibility compares the count of converged seeds with the count of seeds by value: at 300 seeds, past
    the small integers CPython keeps one object of, as at two."""
    sc = load_scenario("rover-di-game")
    monkeypatch.setattr(search, "map_tasks", lambda fn, tasks, **kw: [fn(t) for t in tasks])
    monkeypatch.setattr(search, "_score_seed", lambda task: _scored_row(task[4]))
    cands = [{"index": 0, "constants": space.scenario_constants(sc, "consistent"), "conditions_hold": True}]
    search._evaluate(cands, sc, "consistent", list(range(300)), 2, "episodes", {})
    assert cands[0]["score"]["converged"] == 300 and cands[0]["feasible"]


@pytest.mark.parametrize("learner", ["consistent", "paper"])
def test_constants_read_back_from_json_apply_as_given(learner):
    """A tune's JSON gives the constants back with keys read from the file, not the code's literals: they
    set the same tables, and the learner named in them is the one passed."""
    sc = load_scenario("rover-di-game")
    given = space.scenario_constants(sc, learner)
    read = json.loads(json.dumps(given))
    a, b = space.with_constants(sc, given, learner), space.with_constants(sc, read, learner)
    assert b.learning == a.learning and b.trigger == a.trigger and b.learning.learner == learner


def _fixed(sp: SearchSpace, **over) -> dict:
    """A candidate drawn with every fraction fixed (the box's middle unless given)."""
    params = {"beta": 0.5, "L1_fraction": 0.5, "alpha_d_fraction": 0.5, "alpha_a_fraction": 0.5, "L_over_K": 2.0,
              "dwell": sp.dt * 2, "bellman_window_steps": sp.windows()[0], "hat_intervals": sp.hat_intervals()[0],
              "probe_scale": 0.1}
    params.update(over)
    return sp.sample(optuna.trial.FixedTrial(params))


@pytest.mark.parametrize("scale", [1.0, 0.2, 0.05])
def test_at_the_least_ratio_l_still_exceeds_the_gain_norm(scale):
    """Fact 1 asks L > max_t ||R^-1 B'P(t)||: the draw at r = 1 is just above it, never at or below, for gain
    norms above and below 1 (the scenario's 6.5 scaled to 1.3 and 0.32)."""
    sc = load_scenario("rover-di-game")
    tt = condition_truth(sc)
    tt = dataclasses.replace(tt, K_norm=tt.K_norm * scale)
    c = _fixed(SearchSpace(sc, tt, "consistent"), L_over_K=1.0)
    assert c["L"] > tt.K_norm and c["L"] >= 1.0001 * tt.K_norm


def test_alpha_c_of_the_consistent_learner_is_its_floor_when_that_is_larger():
    """``max(scenario's, 10.1 alpha_a)`` (the module docstring), rounded up."""
    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, alpha_c=1.0))  # below the floor
    sp = SearchSpace(sc, condition_truth(sc), "consistent")
    c = _fixed(sp, alpha_a_fraction=0.99)
    floor = 1.01 * space.ALPHA_RATIO * c["alpha_a"]
    assert space.ALPHA_RATIO * 1.01 == pytest.approx(10.1) and floor > sc.learning.alpha_c
    assert floor <= c["alpha_c"] <= floor * (1 + 4e-3)  # alpha_a rounded down, alpha_c up: four digits each


def test_only_the_consistent_learners_table_has_a_probe():
    consts = {"alpha_c": 1.0, "alpha_a": 0.1, "alpha_d": 0.01, "bellman_window": 0.05, "time_basis": "constant",
              "probe_scale": 0.3, "beta": 0.9, "L": 2.0, "L1": 0.1, "dwell": 0.01}
    assert output._tables(consts, "consistent")["learning"]["probe_scale"] == 0.3
    assert "probe_scale" not in output._tables(consts, "paper")["learning"]
    assert "probe_scale" not in output._tables(consts, "".join(["pa", "per"]))["learning"]
    assert output._tables(consts, "".join(["consis", "tent"]))["learning"]["probe_scale"] == 0.3


def test_the_bellman_window_is_its_steps_of_dt():
    sc = load_scenario("rover-di-game")
    sp = SearchSpace(sc, condition_truth(sc), "consistent")
    for k in sp.windows():
        assert _fixed(sp, bellman_window_steps=k)["bellman_window"] == pytest.approx(k * sp.dt, rel=1e-3)


def test_tunes_defaults_are_the_commands():
    """Called from Python, tune searches as `rrtqx-verify tune` does by default."""
    import inspect

    from rrtqx_verify.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command").choices["tune"]
    cli = {a.dest: a.default for a in sub._actions}
    sig = inspect.signature(search.tune).parameters
    for k in ("candidates", "seeds", "held_out", "horizons"):
        assert sig[k].default == cli[k], k


def test_the_pareto_plot_marks_the_chosen_candidate_when_the_defaults_have_no_score(monkeypatch, tmp_path):
    figs = []
    monkeypatch.setattr(output, "save_png", lambda fig, path, dpi=None: figs.append(fig))
    cands = [dict(_scored(20.0, True, 1.2, 0.03), index=0)]
    out = {"scenario": "s", "learner": "consistent", "drawn": 1, "candidates": cands,
           "defaults": {"index": -1, "score": None}, "pareto_front": [0], "chosen": {"search_score": cands[0]["score"]}}
    output.plot_pareto(out, str(tmp_path / "p.png"))
    labels = [c.get_label() for a in figs[0].axes for c in a.collections]
    assert "chosen" in labels and "defaults" not in labels


def test_an_unsimulated_candidate_is_told_the_worst_violation_of_every_seed(monkeypatch):
    """A candidate with no score (never simulated: outside the conditions) is told ``not_converged`` = 100 per
    search seed, the violation of a run that diverged at every seed; and the result's total time holds the
    search's and no more than the call's."""
    import time

    studies = _stub_search(monkeypatch)
    real_candidate = search._candidate

    def candidate(index, *a, **kw):  # candidate 1 outside a condition: never simulated
        c = real_candidate(index, *a, **kw)
        if index == 1:
            c.update(conditions_hold=False, conditions_failed=["(43)"])
        return c

    monkeypatch.setattr(search, "_candidate", candidate)
    t0 = time.perf_counter()
    out = search.tune(load_scenario("rover-di-game"), candidates=3, batch=3, seeds=2, held_out=1, horizons=1,
                      executor="serial")
    wall = time.perf_counter() - t0
    t = studies[0].trials[1]
    assert out["candidates"][1]["score"] is None and t.constraints["not_converged"] == 200.0
    assert t.value == search._PENALTY
    assert 0.0 < out["timing"]["search_s"] <= out["timing"]["total_s"] <= wall
