"""The learners: the model-free wall, hand-computed steps of the paper's laws, fixed points."""

from __future__ import annotations

import ast
import json
import pathlib
from dataclasses import fields

import numpy as np
import pytest

import rrtqx.learning
from rrtqx.sim.game import learner_config, run_game
from rrtqx.learning.basis import QuadraticFeatures, parse_time_basis
from rrtqx.learning.config import LearnerConfig
from rrtqx.learning.paper import PaperLearner
from rrtqx.scenario import load_scenario
from rrtqx_verify.checks.compare import fixed_point_residuals, gain_errors, projection_floor, true_kernel
from rrtqx_verify.truth.riccati import solve_riccati


def test_learner_config_has_no_plant():
    names = {f.name for f in fields(LearnerConfig)}
    assert not names & {"A", "B", "F", "problem", "plant"}


def test_learning_package_imports_no_model():
    root = pathlib.Path(rrtqx.learning.__file__).parent
    banned = ("rrtqx.sim.plant", "rrtqx.problem", "rrtqx.scenario", "rrtqx.sim.game", "rrtqx_verify", "casadi", "cvxpy", "control")
    for f in root.glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""]
            else:
                continue
            for mod in mods:
                assert not any(mod == b or mod.startswith(b + ".") for b in banned), (f.name, mod)


def test_quadratic_features_and_kernel_roundtrip():
    rng = np.random.default_rng(0)
    for doubling in ("features", "weights"):
        qf = QuadraticFeatures(5, doubling)
        W = rng.normal(size=(5, 5))
        Q = W + W.T
        U = rng.normal(size=5)
        w = qf.kernel_to_weights(Q)
        assert w @ qf(U) == pytest.approx(0.5 * U @ Q @ U)
        assert np.allclose(qf.weights_to_kernel(w), Q)
        dU = rng.normal(size=5)
        h = 1e-6
        assert np.allclose(qf.directional(U, dU), (qf(U + h * dU) - qf(U - h * dU)) / (2 * h), atol=1e-6)


def test_legendre_basis_derivative():
    b = parse_time_basis("legendre:6", 10.0)
    t = np.linspace(0.1, 9.9, 7)
    h = 1e-6
    assert np.allclose(b.derivative(t), (b(t + h) - b(t - h)) / (2 * h), atol=1e-5)
    assert b(3.0).shape == (6,) and b(t).shape == (7, 6)


def tiny_config(**kw) -> LearnerConfig:
    base = dict(n=1, m=1, q=1, M=np.array([[2.0]]), R=np.array([[0.5]]), gamma=3.0, P_T=np.array([[0.4]]),
                T=1.0, dt=0.01, alpha_c=5.0, alpha_a=0.7, alpha_d=2.0, beta=0.5, L=2.0, L1=1.0,
                bellman_window=0.01, probe_amplitude=0.0, init_scale=0.5)
    base.update(kw)
    return LearnerConfig(**base)


def test_paper_laws_one_hand_computed_step():
    """One sample of Algorithm 3 on a scalar game, recomputed by hand from (2), (35)-(37), (41)."""
    cfg = tiny_config(final_error="every_step")
    lr = PaperLearner(cfg, batch=1, rng=np.random.default_rng(3))
    lr.buf_full[:] = True  # no recordData in this step
    x0 = np.array([[1.2]])
    lr.reset(x0)
    Wc0, Wa0, Wd0 = lr.Wc.copy().ravel(), lr.Wa.copy().ravel()[0], lr.Wd.copy().ravel()[0]
    dhat0 = lr.d_hat.copy()[0, 0]
    assert dhat0 == pytest.approx(Wd0 * 1.2)
    u = lr.control().copy()
    assert u[0, 0] == pytest.approx(Wa0 * 1.2)
    d = np.array([[0.3]])
    x1 = np.array([[1.15]])
    ev = lr.observe(x1, u, d)
    dt = cfg.dt
    # critic (35): window of one step
    U0 = np.array([1.2, u[0, 0], 0.0])  # at reset the ring holds zeros for Phi: U(t - dt) features are 0
    U1 = np.array([1.15, u[0, 0], 0.3])
    qf = QuadraticFeatures(3)
    phi1 = qf(U1)
    xm = 0.5 * (1.2 + 1.15)
    r = 2.0 * xm**2 + 0.5 * u[0, 0] ** 2 - 9.0 * 0.3**2
    C = 0.5 * r * dt
    sigma = phi1 - np.zeros(6)
    e1 = Wc0 @ sigma + C
    e2 = 0.5 * 0.4 * 1.15**2 - Wc0 @ phi1
    grad = sigma * e1 / (1 + sigma @ sigma) ** 2 - phi1 * e2 / (1 + phi1 @ phi1) ** 2
    Wc1 = Wc0 - cfg.alpha_c * dt * grad
    assert np.allclose(lr.Wc.ravel(), Wc1)
    # disturbance actor (37) with the critic's Q_dx (known Q_dd = -gamma^2)
    Q = qf.weights_to_kernel(Wc1)
    Ldx = Q[2, 0] / 9.0
    ed = Wd0 * 1.15 - Ldx * 1.15
    Wd1 = Wd0 - cfg.alpha_d * dt * 1.15 * ed / (1 + 1.15**2)
    assert lr.Wd.ravel()[0] == pytest.approx(Wd1)
    assert lr.d_hat[0, 0] == pytest.approx(Wd1 * 1.15)
    # trigger (41), with the d_hat of the previous sample (Algorithm 3, line 5)
    gap = (1.2 - 1.15) ** 2
    dhat = dhat0
    thr = ((1 - 0.25) * 2.0 * 1.15**2 + 0.5 * u[0, 0] ** 2 - 9.0 * dhat**2) / (4 * 0.5 * (4.0 + 1.0))
    assert lr.threshold[0] == pytest.approx(thr)
    assert lr.gap[0] == pytest.approx(gap)
    assert bool(ev[0]) == (gap >= 0.95 * thr)


def test_paper_actor_jump_hand_computed():
    cfg = tiny_config(beta=0.0, L=100.0, L1=100.0)  # small threshold and a big gap force an event
    lr = PaperLearner(cfg, batch=1, rng=np.random.default_rng(4))
    lr.buf_full[:] = True
    lr.reset(np.array([[1.0]]))
    lr.xhat[:] = 50.0  # a gap far above any threshold
    Wa0 = lr.Wa.ravel()[0]
    u = lr.control().copy()
    lr.observe(np.array([[0.9]]), u, np.zeros((1, 1)))
    assert lr.events[0] == 1
    Q = QuadraticFeatures(3).weights_to_kernel(lr.Wc.ravel())
    Kc = Q[1, 0] / 0.5
    ea = Wa0 * 0.9 + Kc * 0.9
    Wa1 = Wa0 - 0.7 * 0.9 * ea / (1 + 0.81)
    assert lr.Wa.ravel()[0] == pytest.approx(Wa1)
    assert lr.u_hold[0, 0] == pytest.approx(Wa1 * 0.9)
    assert lr.xhat[0, 0] == 0.9


@pytest.fixture(scope="module")
def vib_run():
    sc = load_scenario("paper-vi-b-game")
    return sc, run_game(sc, "paper", 1, seed=1), solve_riccati(sc.problem, np.linspace(0, 10, 2001))


def test_truth_is_fixed_point_of_actor_laws_not_of_the_critic(vib_run):
    sc, run, sol = vib_run
    res = fixed_point_residuals(run, sol)
    # the actor laws (36), (37) hold the truth given the true critic
    assert res["control_actor_e_a"] < 1e-10
    assert res["disturbance_actor_e_d"] < 1e-10
    # the paper's critic errors do not vanish at the truth (off-policy data, e_c2 at every t)
    assert res["critic_e_c1"] > 0.1
    assert res["critic_e_c2"] > 0.1


def test_flipped_sign_breaks_the_fixed_point(vib_run):
    sc, run, sol = vib_run
    t = run.t_w
    Q = true_kernel(sol, t)
    n, m = 4, 2
    K_from_kernel = np.linalg.solve(sc.problem.R, Q[:, n:n + m, :n])
    assert gain_errors(K_from_kernel, sol.K_at(t))[0] < 1e-12      # e_a target as printed: the truth
    assert gain_errors(-K_from_kernel, sol.K_at(t))[0] > 1.5       # a flipped sign: far from it


def test_projection_floor_decreases_with_richer_basis(vib_run):
    sc, run, sol = vib_run
    t = np.linspace(0, 10, 1001)
    Ks = sol.K_at(t)
    f0 = projection_floor(Ks, t, "constant", 10.0)[0]
    f9 = projection_floor(Ks, t, "legendre:9", 10.0)[0]
    assert f9 < 0.02 < 0.5 < f0


def test_learn_cli_paper_vi_a(capsys):
    from rrtqx_verify.cli import main

    rc = main(["learn", "paper-vi-a", "--json"])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert rc == 1  # a finding: gamma = 0.1 has no saddle point to learn
    assert "no ground truth" in cap.err and len(cap.err.strip().splitlines()) == 1
    assert not d["verdict"]["converged"]
    for k in ("learner", "episodes", "events", "min_inter_event_time", "mean_inter_event_time", "cost",
              "saddle_value", "gain_error", "gain_error_integrated", "critic_gain_error", "disturbance_gain_error",
              "critic_kernel_error", "projection_floor", "fixed_point_residuals", "timing"):
        assert k in d
    assert d["saddle_value"] is None and d["gain_error"] is None and "no ground truth" in d["note"]
    assert d["events"] > 0 and d["paper"]["events"] == 61


def test_learn_cli_bad_input(capsys):
    from rrtqx_verify.cli import main

    assert main(["learn", "paper-vi-b", "--json"]) == 2  # no [game] table
    assert "[game]" in capsys.readouterr().err
    assert main(["learn", "paper-vi-a", "--episodes", "0"]) == 2
    assert "--episodes" in capsys.readouterr().err


def test_game_is_deterministic():
    sc = load_scenario("paper-vi-b-game")
    a, b = run_game(sc, "paper", 1, seed=5), run_game(sc, "paper", 1, seed=5)
    assert np.array_equal(a.x, b.x) and a.events == b.events
    cfg = learner_config(sc)
    assert cfg.T == 10.0 and cfg.beta == 0.9 and cfg.L1 == 2.5
