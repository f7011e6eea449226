"""Scenario files: presets load, and malformed files get exit code 2 and one line naming the field."""

from __future__ import annotations

import numpy as np
import pytest

from rrtqx.errors import DimensionError, ParameterError, ScenarioError
from rrtqx.problem import GameProblem
from rrtqx.scenario import list_presets, load_scenario
from rrtqx_verify.cli import main as verify_main

GOOD = """
name = "tiny"
[system]
A = [[0.0, 1.0], [-1.0, -0.5]]
B = [[0.0], [1.0]]
F = [[0.0], [0.3]]
[cost]
M = [[1.0, 0.0], [0.0, 1.0]]
R = [[1.0]]
gamma = 5.0
P_T = [[0.5, 0.0], [0.0, 0.5]]
horizon = 3.0
[game]
x0 = [1.0, 0.0]
x_r = [0.0, 0.0]
"""


def test_presets_load():
    assert {"paper-vi-a", "paper-vi-b"} <= set(list_presets())
    a = load_scenario("paper-vi-a")
    assert a.problem.gamma == 0.1 and a.problem.T == 15.0
    assert a.trigger.beta == 0.1 and a.trigger.L1 == 0.14 and a.trigger.upper_bar == 0.95
    assert a.learning.alpha_c == 90 and a.learning.alpha_a == 0.8 and a.learning.alpha_d == 3
    assert np.array_equal(a.game.x0, [0, 3, 1, -1]) and np.array_equal(a.game.x_r, [5, 1, 0, 0])
    assert np.array_equal(a.problem.M, 5 * np.eye(4)) and np.array_equal(a.problem.P_T, 0.3 * np.eye(4))
    assert a.disturbance.kind == "zero"
    b = load_scenario("paper-vi-b")
    assert b.problem.gamma == 15.0 and b.problem.T == 10.0 and b.trigger.beta == 0.9
    assert np.array_equal(b.problem.R, 0.525 * np.eye(2)) and b.trigger.L1 == 2.5
    assert b.navigation.rho == 0.2 and b.navigation.perception_radius == 20
    assert b.disturbance.kind == "sine" and b.disturbance.amplitude == 0.3
    assert np.array_equal(b.navigation.start, [-40, 40, 0, 0]) and np.array_equal(b.navigation.goal, [0, -40, 0, 0])
    for s in (a, b):  # the rover (44)
        assert s.problem.B[2, 0] == 0.025 and s.problem.A[2, 2] == -1.125


def test_good_file_loads(tmp_path):
    f = tmp_path / "tiny.toml"
    f.write_text(GOOD)
    s = load_scenario(f)
    assert s.name == "tiny" and s.problem.n == 2 and s.game.dt == 1e-3


def edit(old: str, new: str) -> str:
    assert old in GOOD, old
    return GOOD.replace(old, new)


MALFORMED = {
    "wrong shape of B": (edit("B = [[0.0], [1.0]]", "B = [[0.0], [1.0], [2.0]]"), "system.B"),
    "R wrong size": (edit("R = [[1.0]]", "R = [[1.0, 0.0], [0.0, 1.0]]"), "cost.R"),
    "NaN entry": (edit("A = [[0.0, 1.0]", "A = [[nan, 1.0]"), "system.A"),
    "inf entry": (edit("F = [[0.0], [0.3]]", "F = [[0.0], [inf]]"), "system.F"),
    "R not PD": (edit("R = [[1.0]]", "R = [[-0.1]]"), "cost.R"),
    "M not PSD": (edit("M = [[1.0, 0.0], [0.0, 1.0]]", "M = [[1.0, 0.0], [0.0, -1.0]]"), "cost.M"),
    "M not symmetric": (edit("M = [[1.0, 0.0], [0.0, 1.0]]", "M = [[1.0, 0.5], [0.0, 1.0]]"), "cost.M"),
    "P_T not PD": (edit("P_T = [[0.5, 0.0], [0.0, 0.5]]", "P_T = [[0.5, 0.0], [0.0, 0.0]]"), "cost.P_T"),
    "gamma zero": (edit("gamma = 5.0", "gamma = 0.0"), "cost.gamma"),
    "gamma negative": (edit("gamma = 5.0", "gamma = -2.0"), "cost.gamma"),
    "horizon zero": (edit("horizon = 3.0", "horizon = 0"), "cost.horizon"),
    "missing key": (edit("gamma = 5.0\n", ""), "cost.gamma"),
    "missing table": (GOOD.split("[cost]")[0], "scenario.cost"),
    "unknown key": (edit("gamma = 5.0", "gamma = 5.0\ngama = 4.0"), "cost.gama"),
    "unknown table": (GOOD + "\n[planer]\nx = 1\n", "scenario.planer"),
    "TOML syntax error": (edit("gamma = 5.0", "gamma = = 5.0"), "TOML syntax error"),
    "wrong type string": (edit("gamma = 5.0", 'gamma = "five"'), "cost.gamma"),
    "wrong type bool": (edit("horizon = 3.0", "horizon = true"), "cost.horizon"),
    "matrix as a number": (edit("B = [[0.0], [1.0]]", "B = 1.0"), "system.B"),
    "ragged rows": (edit("A = [[0.0, 1.0], [-1.0, -0.5]]", "A = [[0.0, 1.0], [-1.0]]"), "ragged"),
    "string entry in matrix": (edit("B = [[0.0], [1.0]]", 'B = [[0.0], ["1"]]'), "system.B"),
    "uncontrollable (A, B)": (edit("A = [[0.0, 1.0], [-1.0, -0.5]]", "A = [[-1.0, 0.0], [0.0, -2.0]]")
                              .replace("B = [[0.0], [1.0]]", "B = [[0.0], [1.0]]"), "controllable"),
    "x0 wrong length": (edit("x0 = [1.0, 0.0]", "x0 = [1.0, 0.0, 3.0]"), "game.x0"),
    "dt negative": (GOOD + "dt = -0.1\n", "game.dt"),
    "disturbance kind unknown": (GOOD + '[disturbance]\nkind = "square"\n', "disturbance.kind"),
    "beta out of range": (GOOD + "[trigger]\nbeta = 1.0\nL = 1.0\nL1 = 1.0\n", "trigger.beta"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_scenario_exit_2_one_line(case, tmp_path, capsys):
    text, needle = MALFORMED[case]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    for cmd in ("riccati", "gamma"):
        rc = verify_main([cmd, str(f), "--json"])
        out, err = capsys.readouterr()
        assert rc == 2, (case, err)
        assert out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert needle in lines[0], (needle, lines[0])
        assert "Traceback" not in err
        assert str(f) in lines[0]


def test_missing_file_and_usage(tmp_path, capsys):
    rc = verify_main(["riccati", str(tmp_path / "nope.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "no such file" in err
    rc = verify_main(["riccati"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1
    rc = verify_main(["gamma", "paper-vi-b", "--bogus"])
    err = capsys.readouterr().err
    assert rc == 2 and "--bogus" in err and len(err.strip().splitlines()) == 1


def test_game_problem_validation_messages():
    ok = dict(A=np.eye(2) * -1, B=[[1.0], [1.0]], F=[[1.0], [0.0]], M=np.eye(2), R=[[1.0]], gamma=2.0,
              P_T=np.eye(2), T=1.0)
    GameProblem(**{**ok, "A": [[0.0, 1.0], [0.0, 0.0]], "B": [[0.0], [1.0]]})
    with pytest.raises(DimensionError, match=r"Incompatible dimensions of system.B; expected 2x1 but found 3x1"):
        GameProblem(**{**ok, "B": [[1.0], [1.0], [1.0]]})
    with pytest.raises(ParameterError, match="cost.R: expected a symmetric positive-definite 1x1 matrix; found eigenvalue -0.1"):
        GameProblem(**{**ok, "R": [[-0.1]]})
    with pytest.raises(ParameterError, match="detectable"):
        # (sqrt(M), A) with an unstable mode unseen by M
        GameProblem(**{**ok, "A": [[1.0, 0.0], [0.0, -1.0]], "B": [[1.0], [1.0]], "M": [[0.0, 0.0], [0.0, 1.0]]})
    with pytest.raises(ParameterError, match="cost.gamma"):
        GameProblem(**{**ok, "gamma": float("nan")})


def test_from_statespace():
    import control

    sc = load_scenario("paper-vi-b")
    p = sc.problem
    sys = control.ss(p.A, np.hstack([p.B, p.F]), np.eye(4), np.zeros((4, 3)))
    q = GameProblem.from_statespace(sys, 2, M=p.M, R=p.R, gamma=p.gamma, P_T=p.P_T, T=p.T)
    assert np.array_equal(q.B, p.B) and np.array_equal(q.F, p.F) and q.m == 2 and q.q == 1
    with pytest.raises(ParameterError, match="m: expected"):
        GameProblem.from_statespace(sys, 3, M=p.M, R=p.R, gamma=p.gamma, P_T=p.P_T, T=p.T)
    dsys = control.ss(p.A, np.hstack([p.B, p.F]), np.eye(4), np.zeros((4, 3)), 0.1)
    with pytest.raises(ParameterError, match="continuous-time"):
        GameProblem.from_statespace(dsys, 2, M=p.M, R=p.R, gamma=p.gamma, P_T=p.P_T, T=p.T)


def test_scenario_error_is_valueerror():
    assert issubclass(ScenarioError, ValueError)
