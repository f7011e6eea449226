"""Monte-Carlo trials, the Figure 5 sweep, executors and the experiment commands."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rrtqx.cli import main
from rrtqx.experiments.executors import map_tasks
from rrtqx.experiments.montecarlo import run_montecarlo
from rrtqx.experiments.sweep import analyse, run_sweep, sweep_grid
from rrtqx.scenario import load_scenario

from navsmall import small_scenario


def _square(x):
    return x * x


def _strip(out):
    out = json.loads(json.dumps(out, default=float))
    out.pop("timing", None)
    return out


def _blas_env(_):
    import os

    return os.environ.get("OPENBLAS_NUM_THREADS")


def test_process_workers_share_the_cores_among_their_blas_threads(monkeypatch):
    import os

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    per = str(max(1, (os.cpu_count() or 1) // 2))
    assert map_tasks(_blas_env, range(2), executor="process", workers=2) == [per, per]
    assert "OPENBLAS_NUM_THREADS" not in os.environ  # the parent's environment is left as it was
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")  # a user's setting wins
    assert map_tasks(_blas_env, range(2), executor="process", workers=2) == ["3", "3"]


def test_map_tasks_order_and_errors():
    assert map_tasks(_square, range(5), executor="serial") == [0, 1, 4, 9, 16]
    assert map_tasks(_square, range(5), executor="process", workers=2) == [0, 1, 4, 9, 16]
    from rrtqx.errors import ParameterError

    with pytest.raises(ParameterError, match="executor"):
        map_tasks(_square, [1], executor="threads")
    with pytest.raises(ParameterError, match="scheduler"):
        map_tasks(_square, [1], executor="process", scheduler="tcp://x:1")


def test_montecarlo_serial_and_process_agree(tmp_path):
    sc, _ = small_scenario(tmp_path)
    a = run_montecarlo(sc, 2, seed=5, executor="serial")
    b = run_montecarlo(sc, 2, seed=5, executor="process", workers=2)
    assert _strip(a) == _strip(b)
    t = a["totals"]
    assert t["trials"] == 2 and t["reached_goal"] == 2 and t["collision_free"] == 2 and t["min_clearance"] > 0
    assert a["trials"][0]["start"] != a["trials"][1]["start"]  # different endpoints per trial


@pytest.mark.slow
def test_montecarlo_dask_localcluster_agrees(tmp_path):
    sc, _ = small_scenario(tmp_path)
    a = run_montecarlo(sc, 2, seed=5, executor="serial")
    c = run_montecarlo(sc, 2, seed=5, executor="dask", workers=2)
    assert _strip(a) == _strip(c)


def test_sweep_small_grid_and_executor_independence():
    sc = load_scenario("paper-vi-b")
    a = run_sweep(sc, theta_steps=8, beta_steps=3, seed=1, executor="serial", chunks=3)
    b = run_sweep(sc, theta_steps=8, beta_steps=3, seed=1, executor="process", workers=2, chunks=3)
    assert _strip(a) == _strip(b)
    assert a["theta_deg"] == [0, 45, 90, 135, 180, 225, 270, 315]
    assert a["beta"] == pytest.approx([0.0, 0.4875, 0.975])
    D = np.array(a["max_kinodynamic_distance"])
    assert D.shape == (3, 8) and np.all(D >= 0) and np.all(np.isfinite(D))
    c = run_sweep(sc, theta_steps=8, beta_steps=3, seed=1, executor="serial", chunks=3, weights="common")
    assert c["settings"]["weights"] == "common"


def test_sweep_grid_is_the_papers():
    th, be = sweep_grid()
    assert len(th) == 72 and th[0] == 0 and th[-1] == 355
    assert len(be) == 40 and be[0] == 0 and be[-1] == pytest.approx(0.975)


def test_analyse_detects_trend_and_period():
    th = np.arange(72) * 5.0
    be = np.linspace(0, 0.975, 40)
    D = (1.5 - be)[:, None] * (1.2 + np.cos(np.deg2rad(2 * th)))[None, :]
    a = analyse(th, be, D)
    assert a["spearman_beta_vs_mean"] == pytest.approx(-1.0)
    assert a["theta_harmonic_power_share"]["2"] == pytest.approx(1.0)
    assert a["corr_with_180deg_shift_beta_mean_profile"] == pytest.approx(1.0)


def test_navigate_cli_json(tmp_path, capsys):
    _, f = small_scenario(tmp_path)
    png = tmp_path / "fig3.png"
    assert main(["navigate", str(f), "--seed", "1", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    for k in ("reached_goal", "collisions", "min_clearance", "time_to_goal", "replans", "control_updates",
              "mean_inter_event_time", "max_kinodynamic_distance"):
        assert k in out
    assert set(out["timing"]) >= {"wall_time_s", "real_time_factor"}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_and_montecarlo_cli_plots(tmp_path, capsys):
    _, f = small_scenario(tmp_path)
    p4, p5 = tmp_path / "fig4.png", tmp_path / "fig5.png"
    assert main(["montecarlo", str(f), "--trials", "1", "--executor", "serial", "--json", "--plot", str(p4)]) == 0
    mc = json.loads(capsys.readouterr().out)
    assert mc["totals"]["trials"] == 1 and len(mc["trials"]) == 1 and "history" not in mc["trials"][0]
    assert main(["sweep", "fig5", "--theta-steps", "4", "--beta-steps", "2", "--chunks", "1", "--executor",
                 "serial", "--json", "--plot", str(p5)]) == 0
    sw = json.loads(capsys.readouterr().out)
    assert len(sw["max_kinodynamic_distance"]) == 2 and len(sw["max_kinodynamic_distance"][0]) == 4
    assert p4.stat().st_size > 1000 and p5.stat().st_size > 1000


@pytest.mark.parametrize("argv, needle", [
    (["montecarlo", "paper-vi-b", "--trials", "0"], "--trials"),
    (["montecarlo", "paper-vi-b", "--trials", "2", "--executor", "threads"], "--executor"),
    (["montecarlo", "paper-vi-b", "--trials", "2", "--scheduler", "tcp://h:1"], "--scheduler"),
    (["montecarlo", "paper-vi-b", "--trials", "2", "--workers", "0"], "--workers"),
    (["navigate", "no-such-scenario"], "no-such-scenario"),
    (["navigate", "paper-vi-b", "--seed", "-1"], "--seed"),
    (["navigate", "paper-vi-a"], "navigation"),
    (["sweep", "fig5", "--theta-steps", "0"], "--theta-steps"),
    (["sweep", "fig6"], "fig6"),
    (["sweep", "fig5", "--dt", "-1"], "--dt"),
])
def test_malformed_inputs_exit_2_one_line(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err and "Traceback" not in err


@pytest.mark.parametrize("table, line, needle", [
    ("world", "trees = -3", "world.trees"),
    ("world", "bogus = 1", "world.bogus"),
    ("planner", "p_kin = 2", "planner.p_kin"),
    ("world", 'dynamic = "teleport"', "world.dynamic"),
    ("world", "tree_radius = [3.0, 1.0]", "world.tree_radius"),
    ("world", "bounds = [[1.0, 0.0], [0.0, 1.0]]", "world.bounds"),
])
def test_malformed_world_tables_exit_2(tmp_path, capsys, table, line, needle):
    from importlib import resources

    text = resources.files("rrtqx.presets").joinpath("paper-vi-b.toml").read_text()
    f = tmp_path / "bad.toml"
    import re

    key = line.split("=")[0].strip()
    head = text.index(f"[{table}]")
    body = text[head:]
    if re.search(rf"^{key} =", body, flags=re.M):
        body = re.sub(rf"^{key} =.*$", line, body, count=1, flags=re.M)
    else:
        body = body.replace(f"[{table}]", f"[{table}]\n{line}", 1)
    f.write_text(text[:head] + body)
    assert main(["navigate", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err
