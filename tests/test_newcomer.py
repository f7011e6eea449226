"""What a newcomer hits: one seeding rule (any trial replays alone), one number per quantity in text and
figure, conditions printed as written, suggestions that read back, output files by one rule, a report
without numpy reprs, figures with labels and legends."""

from __future__ import annotations

import functools
import json

import matplotlib
import numpy as np
import pytest

from navsmall import small_scenario
from rrtqx.cli import main
from rrtqx.experiments.montecarlo import ROW_FIELDS, trial_seed
from rrtqx_verify.cli import main as verify_main

matplotlib.use("Agg")


def test_one_seeding_rule_any_trial_replays_alone(tmp_path, capsys):
    """Row k of a Monte-Carlo run is ``rrtqx navigate --trial k``; a single flight (the root seed) is the same
    in ``rrtqx navigate`` and ``rrtqx-verify navigate --trials 1``; trial k's seed does not depend on N."""
    _, f = small_scenario(tmp_path)
    assert main(["montecarlo", str(f), "--trials", "2", "--seed", "4", "--executor", "serial", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["trials"]
    assert main(["navigate", str(f), "--seed", "4", "--trial", "1", "--json"]) == 0
    alone = json.loads(capsys.readouterr().out)
    assert alone["trial"] == 1
    assert {k: alone[k] for k in ROW_FIELDS} == {k: rows[1][k] for k in ROW_FIELDS}
    assert main(["navigate", str(f), "--seed", "4", "--json"]) == 0
    root = json.loads(capsys.readouterr().out)
    assert root["min_clearance"] != alone["min_clearance"]
    verify_main(["navigate", str(f), "--seed", "4", "--controller", "learner", "--executor", "serial", "--json"])
    row = json.loads(capsys.readouterr().out)["learner"]["rows"][0]
    assert row["min_clearance"] == root["min_clearance"] and row["time_to_goal"] == root["time_to_goal"]
    assert trial_seed(4, 1).spawn_key == np.random.SeedSequence(4).spawn(7)[1].spawn_key


def test_figure4_shows_the_number_the_text_prints(tmp_path):
    import matplotlib.pyplot as plt

    from rrtqx.experiments import plots

    seen = {}
    real = plots.save_png
    plots.save_png = lambda fig, path, **kw: seen.setdefault("title", fig.axes[0].get_title()) and plt.close(fig)
    try:
        # sub-sampled curves whose own minimum (0.5) is above the run's least clearance (0.313)
        plots.save_figure4([{"t": [0, 1, 2], "clearance": [1.0, 0.5, 0.8]}], tmp_path / "f.png", 0.313, title="x")
    finally:
        plots.save_png = real
    assert "0.313" in seen["title"] and "0.500" not in seen["title"]


@functools.lru_cache(maxsize=1)
def _rover_conditions() -> dict:
    from rrtqx.scenario import load_scenario
    from rrtqx_verify.truth.conditions import check_conditions

    return {c.id: c for c in check_conditions(load_scenario("rover-di-game"))}


@pytest.mark.parametrize("cid, left, rel", [("gamma.star", "gamma", ">="), ("eq42.L1", "lmin", ">"),
                                            ("eq43.alpha_c", "alpha_c", ">="), ("fact1.L", "L", ">="),
                                            ("eq43.alpha_a", "alpha_a", "<")])
def test_each_condition_is_printed_as_the_paper_writes_it(cid, left, rel):
    from rrtqx.scenario import load_scenario

    sc = load_scenario("rover-di-game")
    c = _rover_conditions()[cid]
    assert c.relation == rel
    value = {"gamma": sc.problem.gamma, "alpha_c": sc.learning.alpha_c, "L": sc.trigger.L,
             "alpha_a": sc.learning.alpha_a}.get(left)
    if value is not None:
        assert c.lhs == pytest.approx(value)
    ok = {"<": c.lhs < c.rhs, ">": c.lhs > c.rhs, ">=": c.lhs >= c.rhs}[rel]
    assert ok == c.holds and c.margin > 0


def test_gains_prints_left_relation_right(capsys):
    assert verify_main(["gains", "rover-di-game"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "gamma.star" in x)
    toks = line.split()
    i = toks.index(">=")
    assert float(toks[i - 1]) == pytest.approx(3.0) and float(toks[i + 1]) < 3.0


def test_suggested_constants_read_back_and_satisfy_the_conditions(tmp_path, capsys):
    """Without [learning] and [trigger] (the scenario page's example minus its optional tables)."""
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    example = doc.split("```toml\n")[1].split("```")[0]
    f = tmp_path / "ex.toml"
    f.write_text(re.sub(r"\[learning\][\s\S]*", "", example))
    assert verify_main(["gains", str(f)]) == 2
    assert "--suggest" in capsys.readouterr().err
    assert verify_main(["gains", str(f), "--suggest", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["all_hold"]
    for k in ("alpha_a", "alpha_d", "L1", "L", "beta"):
        assert len(repr(out["suggested"][k]).replace("0.", "").lstrip("0")) <= 12, out["suggested"][k]


def test_no_saddle_point_suggests_nothing(capsys):
    assert verify_main(["gains", "paper-vi-a", "--suggest"]) == 1
    err = capsys.readouterr().err
    assert "no constants to suggest" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, flag", [(["navigate", "X", "--plot", "nowhere/deep/f.png"], "--plot"),
                                        (["navigate", "X", "--plot", "f.txt"], "--plot"),
                                        (["plan", "w.json", "--start", "0", "0", "--goal", "1", "1", "--samples", "1",
                                          "--export", "g.png"], "--export")])
def test_an_output_file_is_checked_before_anything_runs(tmp_path, capsys, monkeypatch, argv, flag):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert flag in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.rglob("*.png"))


def test_fmt_never_shows_a_numpy_repr():
    from rrtqx_verify.report.model import cell, fmt

    for v in (np.False_, np.float64(0.25), np.int64(3), np.array([1.5, 2.0]), {"a": np.float64(1.0), "b": np.True_},
              [np.float32(0.5), None], (np.bool_(True),)):
        s = fmt(v) + cell(v)
        assert "np." not in s and "array(" not in s and "float64" not in s and "{" not in s, s


def test_the_report_head_says_what_ran_and_when():
    from rrtqx_verify.report.build import provenance
    from rrtqx_verify.report.markdown import render_markdown
    from rrtqx_verify.report.model import Report

    rep = Report(mode="quick", seed=0, provenance=provenance())
    rep.timing["total"] = 12.5
    rep.timing["navigation.real_time_factor"] = 7.25
    rep.sections["x"] = None
    md = render_markdown(rep)
    head = md.splitlines()[2]
    assert "rrtqx " in head and "commit" in head and "UTC" in head and "12.5 s" in head
    from rrtqx_verify.report.markdown import with_timings

    assert "7.25" in with_timings("real time: see timing.navigation.real_time_factor;", rep.timing)


def test_a_report_that_checked_nothing_fails(tmp_path, capsys):
    from rrtqx_verify.report.build import build_report

    rep = build_report(sections=("conditions",), out_dir=None)
    assert [c.id for c in rep.failed] == ["report.checked_something"]
    assert "evaluated nothing" in rep.failed[0].evidence


def test_the_figure_check_catches_a_figure_without_labels_or_legend():
    import matplotlib.pyplot as plt

    from rrtqx.figures import figure_problems

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="named")
    assert any("x-axis label" in p for p in figure_problems(fig))
    assert any("no legend" in p for p in figure_problems(fig))
    ax.set_xlabel("t"); ax.set_ylabel("y"); ax.legend()
    assert figure_problems(fig) == []
    plt.close(fig)
