"""The rrtqx-verify commands: JSON keys, exit codes, the report files and their determinism."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from rrtqx_verify.cli import main


def run_json(capsys, *argv):
    rc = main(list(argv) + ["--json"])
    out, err = capsys.readouterr()
    return rc, json.loads(out), err


def test_riccati_json_paper_vi_b(capsys):
    rc, d, _ = run_json(capsys, "riccati", "paper-vi-b")
    assert rc == 0
    for key in ("P0", "K0", "L0", "value", "max_rel_diff", "escape_time"):
        assert key in d
    assert d["escape_time"] is None and d["value"] is None  # no [game] table in paper-vi-b
    assert d["max_rel_diff"] < 1e-7
    P0, K0, L0 = (np.array(d[k]) for k in ("P0", "K0", "L0"))
    assert P0.shape == (4, 4) and K0.shape == (2, 4) and L0.shape == (1, 4)
    assert np.allclose(K0, P0[2:, :] * 0.025 / 0.525)  # R^-1 B' P with B = 0.025 [0; I]
    assert np.allclose(L0, (P0[2] + P0[3]) / 15.0**2)


def test_riccati_json_paper_vi_a_escapes(capsys):
    rc, d, _ = run_json(capsys, "riccati", "paper-vi-a")
    assert rc == 1
    assert d["P0"] is None and d["value"] is None and 0 <= d["escape_time"] <= 15


def test_riccati_value_on_a_game(tmp_path, capsys):
    from test_scenarios import GOOD

    f = tmp_path / "g.toml"
    f.write_text(GOOD)
    rc, d, _ = run_json(capsys, "riccati", str(f))
    assert rc == 0
    P0 = np.array(d["P0"])
    assert d["value"] == pytest.approx(0.5 * P0[0, 0])  # x0 - x_r = e1


def test_gamma_json(capsys):
    rc, d, _ = run_json(capsys, "gamma", "paper-vi-a")
    assert rc == 1  # gamma = 0.1 admits no saddle point on [0, 15]
    for key in ("gamma", "gamma_star", "gamma_star_hamiltonian", "gamma_star_certificate", "gamma_T",
                "horizon", "saddle_point_exists", "escape_time"):
        assert key in d
    assert d["saddle_point_exists"] is False and d["gamma"] == 0.1
    assert "NO saddle point" in d["verdict"]
    rc, d, _ = run_json(capsys, "gamma", "paper-vi-b")
    assert rc == 0 and d["saddle_point_exists"] is True and d["escape_time"] is None
    assert d["gamma_T"] <= d["gamma_star"] < d["gamma"]


def test_human_output(capsys):
    assert main(["gamma", "paper-vi-a"]) == 1
    out = capsys.readouterr().out
    assert "NO saddle point" in out and "gamma_T" in out


#: The sections the second, independent run repeats: every one but the two whose Monte-Carlo flights
#: dominate the quick report's time (rover_di, uam_city); their per-seed determinism on the same
#: executors is asserted by tests/test_uam_city.py, tests/test_fleet.py and tests/test_experiments.py.
REPEATED = "ground_truth,conditions,learning,sensing,proofs,planner,navigation,montecarlo,robustness,reach_tubes,falsification"


def _by_id(items: list) -> dict:
    return {c["id"]: c for c in items}


@pytest.mark.slow
def test_report_writes_and_is_deterministic(tmp_path):
    """The whole quick report passes and writes its files; a second run (another hash seed, another
    output path) gives the same data for every section it repeats.

    Both run as the command, each in a fresh process: the learned numbers depend in their last digits
    on the BLAS library's thread count (measured: OPENBLAS_NUM_THREADS=1 against the default changes
    the learning section), and a test process's BLAS state is whatever earlier tests left it in."""
    a, b = tmp_path / "a", tmp_path / "b"
    # seed 0 is the seed of the committed report (README); at some other seeds the consistent learner's
    # disturbance gain error exceeds its 0.20 target and the report rightly exits 1 (learning.consistent_converges)
    cmd = [sys.executable, "-m", "rrtqx_verify.cli", "report", "--quick", "--seed", "0"]
    r = subprocess.run(cmd + ["--out", str(a)], capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    r = subprocess.run(cmd + ["--sections", REPEATED, "--out", str(b), "--junit", str(tmp_path / "j.xml")],
                       capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    ja, jb = (json.loads((d / "report.json").read_text()) for d in (a, b))
    assert ja.pop("timing") and jb.pop("timing")
    assert jb["sections"].pop("run") == REPEATED.split(",") and ja["sections"]["run"][-1] == "parameter_selection"
    assert set(jb["sections"]) <= set(ja["sections"]) and len(jb["sections"]) >= 6
    for key, sec in jb["sections"].items():
        assert json.dumps(sec) == json.dumps(ja["sections"][key]), key
    for kind in ("checks", "claims"):
        ca, cb = _by_id(ja[kind]), _by_id(jb[kind])
        assert len(cb) >= (20 if kind == "checks" else 5) and set(cb) <= set(ca)
        for cid, c in cb.items():
            assert json.dumps(c) == json.dumps(ca[cid]), cid
    assert ja["summary"]["failed"] == 0 and ja["summary"]["findings"] >= 1
    assert {"ground_truth", "conditions", "learning", "proofs", "navigation", "rover_di", "uam_city"} <= set(ja["sections"])
    md = (a / "report.md").read_text()
    assert "INCONSISTENT" in md and "paper-vi-a" in md
    root = ET.parse(a / "junit.xml").getroot()
    assert root.tag == "testsuite" and int(root.get("tests")) == len(ja["checks"])
    assert (tmp_path / "j.xml").exists()
    # nothing else left behind (atomic writes leave no temporary files)
    names = sorted(p.name for p in a.iterdir())
    assert {"junit.xml", "report.json", "report.md"} <= set(names)
    # besides the figures, the falsifier's counterexample (a replay file) when it found one
    assert ja["sections"]["robustness"]["falsification"]["augmentation_off"]["replay_file"] == "counterexample.json"
    assert all(n.endswith(".png") for n in set(names) - {"junit.xml", "report.json", "report.md", "counterexample.json"})
    # every figure the report drew passed the figure check (labels, legends: strict in the suite) and opens
    from test_figures import opened

    pngs = [n for n in names if n.endswith(".png")]
    assert {"figure3.png", "figure4.png", "figure5.png", "rover-di.png", "tubes.png", "uam-city-fleet.png",
            "uam-city-flight.png"} <= set(pngs) and any(n.startswith("figure2_") for n in pngs)
    for n in pngs:
        opened(a / n)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging directory left


def test_report_bad_scenario(capsys, tmp_path):
    rc = main(["report", "--out", str(tmp_path / "r"), "--scenario", "nope"])
    err = capsys.readouterr().err
    assert rc == 2 and "nope" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()
