"""rrtqx-verify tune: the search space inside the conditions, the scores, the Pareto front, the TOML
that reproduces the measurement, determinism, exit codes, and mutants the section must catch."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import optuna
import pytest

from rrtqx.scenario import load_scenario, parse_scenario
from rrtqx_verify.cli import main
from rrtqx_verify.truth.conditions import check_conditions, condition_truth
from rrtqx_verify.checks.randomgames import random_game
from rrtqx_verify.tune.search import HELD_OUT_OFFSET, pareto_front, tune
from rrtqx_verify.tune.output import dump_toml, scenario_snippet, tuned_scenario_text
from rrtqx_verify.tune.space import SearchSpace, with_constants

#: a search small enough for the test suite (serial: monkeypatched mutants reach the runs)
SMALL = {"candidates": 4, "seeds": 1, "held_out": 2, "horizons": 2, "batch": 4, "executor": "serial"}


def _sample(space: SearchSpace, k: int, seed: int = 0) -> list[dict]:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed))
    out = []
    for _ in range(k):
        tr = study.ask()
        out.append(space.sample(tr))
        study.tell(tr, 0.0)
    return out


@pytest.mark.parametrize("which", ["rover-di-game", "paper-vi-b-game", 1, 2, 5])
def test_every_candidate_holds_the_bounds_it_is_drawn_inside(which):
    sc = load_scenario(which) if isinstance(which, str) else random_game(which)[0]
    truth = condition_truth(sc)
    for learner in ("consistent", "paper"):
        space = SearchSpace(sc, truth, learner)
        for c in _sample(space, 25):
            conds = {x.id: x for x in check_conditions(with_constants(sc, c, learner), truth=truth)}
            bad = [k for k in ("eq42.L1", "eq42.alpha_d", "eq43.alpha_a", "eq43.alpha_c", "fact1.L")
                   if not conds[k].holds]
            assert not bad, (which, learner, c, bad)
            assert sc.game.dt <= c["dwell"] <= sc.problem.T / 20 * (1 + 1e-3)


def test_the_drawn_constants_span_their_documented_ranges():
    """alpha_a is drawn as a fraction in [0.05, 0.99] of the bound (43) and L as a multiple in [1, 10] of the
    bound of Fact 1 (both bounds as check_conditions computes them): 60 draws stay inside and reach near both
    ends of each range."""
    sc = load_scenario("rover-di-game")
    truth = condition_truth(sc)
    fa, fl = [], []
    for c in _sample(SearchSpace(sc, truth, "consistent"), 60, seed=4):
        conds = {x.id: x for x in check_conditions(with_constants(sc, c, "consistent"), truth=truth)}
        fa.append(c["alpha_a"] / conds["eq43.alpha_a"].rhs)
        fl.append(c["L"] / conds["fact1.L"].rhs)
    assert 0.05 * (1 - 1e-3) <= min(fa) < 0.15 and 0.9 < max(fa) <= 0.99, (min(fa), max(fa))
    assert 1.0 <= min(fl) < 1.5 and 6.0 < max(fl) <= 10.0 * (1 + 1e-3), (min(fl), max(fl))


def test_check_conditions_with_the_precomputed_truth_is_the_same():
    sc = load_scenario("rover-di-game")
    a = [c.as_dict() for c in check_conditions(sc)]
    b = [c.as_dict() for c in check_conditions(sc, truth=condition_truth(sc))]
    assert a == b


def test_pareto_front_against_brute_force(rng):
    cands = []
    for i in range(40):
        feas = bool(rng.random() < 0.8)
        cands.append({"index": i, "feasible": feas,
                      "score": {"events_per_horizon": float(rng.integers(1, 8)), "time_to_converge":
                                float(rng.integers(1, 4)), "cost_ratio": float(rng.integers(1, 6))}})
    front = set(pareto_front(cands))
    key = lambda c: (c["score"]["events_per_horizon"], c["score"]["time_to_converge"], c["score"]["cost_ratio"])  # noqa: E731
    for c in cands:
        if not c["feasible"]:
            assert c["index"] not in front
            continue
        dom = any(o["feasible"] and all(a <= b for a, b in zip(key(o), key(c))) and key(o) != key(c) for o in cands)
        assert (c["index"] in front) == (not dom)


def test_toml_writer_round_trips_a_preset():
    c = {"alpha_c": 90.0, "alpha_a": 0.25, "alpha_d": 1.5, "bellman_window": 0.02, "time_basis": "hat:100",
         "probe_scale": 0.05, "beta": 0.3, "L": 7.5, "L1": 0.4, "dwell": 0.01}
    text = tuned_scenario_text("rover-di-game", c, "consistent")
    sc = parse_scenario(tomllib.loads(text), origin="tuned")
    ref = load_scenario("rover-di-game")
    assert np.array_equal(sc.problem.A, ref.problem.A) and np.array_equal(sc.game.x0, ref.game.x0)
    assert sc.trigger.dwell == 0.01 and sc.trigger.L == 7.5 and sc.learning.time_basis == "hat:100"
    assert sc.learning.probe_scale == 0.05 and sc.learning.learner == "consistent"
    snip = tomllib.loads(scenario_snippet(c, "consistent"))
    assert snip["trigger"]["beta"] == 0.3 and snip["learning"]["alpha_a"] == 0.25
    assert tomllib.loads(dump_toml({"a": [[1.0, 2.0]], "t": {"s": 'q"x'}})) == {"a": [[1.0, 2.0]], "t": {"s": 'q"x'}}


@pytest.fixture(scope="module")
def small_rover():
    return tune(load_scenario("rover-di-game"), **SMALL)


def test_small_tune_scores_and_reproduces(small_rover):
    out = small_rover
    assert out["drawn"] == 4 and out["search_seeds"] == [0]
    assert out["held_out_seeds"] == [HELD_OUT_OFFSET, HELD_OUT_OFFSET + 1]
    assert out["defaults"]["score"]["seeds"] == 1
    for c in out["candidates"]:
        assert c["conditions_hold"] == (not c["conditions_failed"])
        if c["score"] is not None:
            assert 0 <= c["score"]["convergence_share"] <= 1
    assert out["chosen"] is not None
    # the printed TOML, run through learn at a held-out seed, gives what the search recorded
    from rrtqx_verify.checks.learn import learn_summary

    row = out["chosen"]["held_out"]["rows"][1]
    sc = parse_scenario(tomllib.loads(tuned_scenario_text("rover-di-game", out["chosen"]["constants"], "consistent")))
    got = learn_summary(sc, "consistent", episodes=2, seed=row["seed"])
    assert float(np.mean(got["events_per_episode"])) == row["events_per_horizon"]
    assert got["gain_error"] == row["gain_error"]
    assert all(c.holds for c in check_conditions(sc))


def test_chosen_point_is_the_best_feasible_in_the_objective(small_rover):
    from rrtqx_verify.tune.search import _sort_key

    out = small_rover
    pool = [c for c in out["candidates"] + [out["defaults"]] if c["feasible"]]
    assert pool and out["chosen"]["index"] == min(pool, key=lambda c: _sort_key(c["score"], "events"))["index"]
    assert out["chosen"]["search_score"]["events_per_horizon"] == min(c["score"]["events_per_horizon"] for c in pool)
    assert set(out["pareto_front"]) <= {c["index"] for c in pool}
    assert out["chosen"]["index"] in out["pareto_front"]
    for objective, key in (("cost", "cost_ratio"), ("time", "time_to_converge")):
        best = min(pool, key=lambda c: _sort_key(c["score"], objective))
        assert best["score"][key] == min(c["score"][key] for c in pool)


def test_tune_is_deterministic(small_rover):
    again = tune(load_scenario("rover-di-game"), **SMALL)
    a = {k: v for k, v in small_rover.items() if k != "timing"}
    b = {k: v for k, v in again.items() if k != "timing"}
    assert json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)


def test_process_pool_gives_the_same_candidates(small_rover):
    par = tune(load_scenario("rover-di-game"), **dict(SMALL, executor="process"))
    assert [c["constants"] for c in par["candidates"]] == [c["constants"] for c in small_rover["candidates"]]
    assert par["chosen"]["held_out"] == small_rover["chosen"]["held_out"]


def _cli(capsys, *argv):
    rc = main(["tune", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("argv, field", [
    (["rover-di-game", "--candidates", "0"], "--candidates"),
    (["rover-di-game", "--held-out", "-1"], "--held-out"),
    (["rover-di-game", "--min-share", "1.5"], "--min-share"),
    (["rover-di-game", "--objective", "speed"], "--objective"),
    (["paper-vi-b"], "[game]"),
    (["paper-vi-a"], "saddle point"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, field):
    rc, out, err = _cli(capsys, *argv)
    assert rc == 2 and out == ""
    assert field in err and len(err.strip().splitlines()) == 1


def test_paper_learner_nothing_converges_is_a_finding(capsys, tmp_path):
    png = tmp_path / "p.png"
    rc, out, err = _cli(capsys, "paper-vi-b-game", "--learner", "paper", "--candidates", "2", "--seeds", "1",
                        "--held-out", "1", "--horizons", "1", "--executor", "serial", "--json", "--plot", str(png))
    d = json.loads(out)
    assert rc == 1 and d["chosen"] is None and not d["verdict"]["holds"]
    assert "converged" in err and len(err.strip().splitlines()) == 1
    assert d["best_reached"]["score"]["gain_error"] > 0.1
    assert png.stat().st_size > 10_000


def test_cli_writes_a_scenario_that_gains_and_learn_accept(capsys, tmp_path):
    toml = tmp_path / "tuned.toml"
    rc, out, _ = _cli(capsys, "rover-di-game", "--candidates", "2", "--seeds", "1", "--held-out", "1", "--horizons",
                      "2", "--batch", "2", "--executor", "serial", "--out-toml", str(toml))
    assert rc in (0, 1) and "paste into the scenario" in out
    assert main(["gains", str(toml)]) == 0
    capsys.readouterr()
    assert main(["learn", str(toml), "--learner", "consistent", "--episodes", "2", "--seed", "3"]) in (0, 1)


# --- the report section and its mutants -----------------------------------------------------------


def _section(presets=("rover-di-game", "paper-vi-b-game"), paper=True, trials=6):
    from rrtqx_verify.report.model import Context, Report
    from rrtqx_verify.report.sections.parameter_selection import run

    rep = Report(mode="full", seed=0)
    run(rep, Context(mode="full", seed=0), budget=dict(SMALL, candidates=trials, batch=trials),
        presets=presets, paper=paper)
    return rep


def test_section_passes_and_records_the_paper_learner():
    rep = _section(("paper-vi-b-game",))
    ids = {c.id: c.verdict for c in rep.checks}
    assert ids == {"tune.paper-vi-b-game": "PASS", "tune.paper-vi-b-game.toml": "PASS"}, ids
    claims = {c.id: c.verdict for c in rep.claims}
    assert claims["tune.paper-vi-b-game.paper_learner"] == "NOT REPRODUCED"
    assert rep.sections["parameter_selection"]["paper-vi-b-game"]["consistent"]["chosen"]["constants"]["dwell"] > 0


def test_mutant_toml_drops_the_dwell_is_caught(monkeypatch):
    import rrtqx_verify.tune.output as to

    real = to._tables

    def drop(constants, learner):
        t = real(constants, learner)
        t["trigger"].pop("dwell")
        return t

    monkeypatch.setattr(to, "_tables", drop)
    rep = _section(("paper-vi-b-game",), paper=False)
    assert {c.id: c.verdict for c in rep.checks}["tune.paper-vi-b-game.toml"] == "FAIL"


def test_mutant_actor_never_jumps_is_caught(monkeypatch):
    from rrtqx.learning.consistent import ConsistentLearner

    real = ConsistentLearner.kernel_args

    def frozen(self):
        c, s = real(self)
        return c[:9] + (0.0,) + c[10:], s  # alpha_a = 0: the control actor never moves

    monkeypatch.setattr(ConsistentLearner, "kernel_args", frozen)
    rep = _section(("paper-vi-b-game",), paper=False, trials=2)
    assert {c.id: c.verdict for c in rep.checks}["tune.paper-vi-b-game"] == "FAIL"


def test_mutant_search_outside_fact1_with_a_blind_filter_is_caught(monkeypatch):
    import rrtqx_verify.tune.search as tu
    import rrtqx_verify.tune.space as ts

    real = ts.SearchSpace.sample
    def low(self, trial):
        c = real(self, trial)
        return dict(c, L=0.9 * self.truth.K_norm)  # below Fact 1

    monkeypatch.setattr(ts.SearchSpace, "sample", low)
    real_check = tu.check_conditions

    def blind(*a, **k):
        out = real_check(*a, **k)
        for c in out:
            c.holds = True
        return out

    monkeypatch.setattr(tu, "check_conditions", blind)
    rep = _section(("paper-vi-b-game",), paper=False, trials=2)
    chk = {c.id: c for c in rep.checks}["tune.paper-vi-b-game"]
    assert chk.verdict == "FAIL" and "fact1.L" in chk.measured


def test_probe_scale_and_time_basis_reach_the_learner():
    from rrtqx.sim.game import learner_config, make_learner

    sc = load_scenario("rover-di-game")
    tuned = with_constants(sc, {"probe_scale": 0.2, "time_basis": "hat:50"}, "consistent")
    lrn = make_learner("consistent", learner_config(tuned))
    assert lrn.rule.scale == 0.2 and lrn.K == 51
    assert make_learner("consistent", learner_config(sc)).rule.scale == 0.01


def test_bad_time_basis_is_a_scenario_error(tmp_path, capsys):
    text = tuned_scenario_text("rover-di-game", {"alpha_c": 90.0, "alpha_a": 0.8, "alpha_d": 3.0,
                                                 "bellman_window": 0.01, "time_basis": "hat:0", "beta": 0.9,
                                                 "L": 10.0, "L1": 2.5, "dwell": 0.0}, "consistent")
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["gains", str(f)]) == 2
    assert "learning.time_basis" in capsys.readouterr().err


def test_candidates_are_numbered_once_and_the_table_marks_the_chosen(small_rover):
    from rrtqx_verify.tune.output import pareto_table

    out = small_rover
    assert [c["index"] for c in out["candidates"]] == list(range(out["drawn"]))
    table = pareto_table(out)
    assert table.count("(chosen)") == 1
    assert f"| {'defaults' if out['chosen']['index'] == -1 else out['chosen']['index']} (chosen) |" in table


def test_the_tuned_scenario_is_renamed_and_its_header_wraps():
    text = tuned_scenario_text("rover-di-game", scenario_constants_of("rover-di-game"), "consistent")
    data = tomllib.loads(text)
    assert data["name"] == "rover-di-game-tuned"
    header = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert len(header) >= 3 and all(len(ln) <= 100 for ln in header)  # 98 characters and the last word


def scenario_constants_of(spec):
    from rrtqx_verify.tune.space import scenario_constants

    return scenario_constants(load_scenario(spec), "consistent")


def test_no_candidate_inside_the_conditions_counts_each_failed_condition():
    from rrtqx_verify.tune.search import _nothing_line

    cands = [{"conditions_hold": False, "conditions_failed": f} for f in (["eq42.L1"], ["eq42.L1", "fact1.L"])]
    line = _nothing_line("consistent", None, 1, cands)
    assert "eq42.L1 in 2, fact1.L in 1" in line and "every one of the 2 candidates" in line


def test_the_verdict_ratio_is_none_without_a_finite_objective():
    from rrtqx_verify.tune.search import _PENALTY, _verdict

    def held(share, events):
        return {"convergence_share": share, "converged": 1, "seeds": 1, "failures": [], "events_per_horizon": events,
                "cost_ratio": None, "time_to_converge": None}

    v = _verdict(held(1.0, 2.0), held(1.0, 4.0), "events", 1.0)
    assert v["holds"] and v["objective_ratio_to_defaults"] == pytest.approx(0.5)
    pen = _verdict(held(0.0, _PENALTY), held(1.0, 4.0), "events", 1.0)
    assert pen["objective_ratio_to_defaults"] is None and pen["objective_chosen"] is None and not pen["holds"]


def test_the_search_seeds_follow_the_root_seed():
    out = tune(load_scenario("rover-di-game"), candidates=1, seeds=2, held_out=1, horizons=1, batch=1,
               executor="serial", seed=3)
    assert out["search_seeds"] == [3, 4] and out["held_out_seeds"] == [3 + HELD_OUT_OFFSET]
    assert out["defaults"]["score"]["seeds"] == 2


@pytest.mark.parametrize("dt, hats, windows", [(1e-3, [25, 50, 100, 200, 400], [5, 10, 20, 50]),
                                               (0.2, [25, 50], [5, 10, 20]), (0.4, [25], [5, 10, 20]),
                                               (1.0, [10], [5]), (2.5, [4], [1])])
def test_the_time_choices_fit_the_horizon(dt, hats, windows):
    """Hat intervals of at most one per step (the steps themselves when fewer than 25); Bellman windows
    shorter than the horizon (T = 10 s here)."""
    import dataclasses

    from rrtqx_verify.tune.space import SearchSpace

    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, game=dataclasses.replace(sc.game, dt=dt))
    space = SearchSpace(sc, condition_truth(sc), "consistent")
    assert sc.problem.T == 10.0
    assert space.hat_intervals() == hats and space.windows() == windows
