"""The game Riccati ODE (11): closed forms, the CARE limit, backend agreement, escapes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from rrtqx.errors import NoSaddlePoint, ParameterError
from rrtqx.problem import GameProblem
from rrtqx.scenario import load_scenario
from rrtqx_verify.truth.riccati import (
    BACKENDS,
    compare_backends,
    conjugate_point,
    riccati_rhs,
    solve_riccati,
    unvech,
    vech,
)
from systems import random_game


def scalar_game(a, b, f, m, r, gamma, pT, T):
    return GameProblem(A=[[a]], B=[[b]], F=[[f]], M=[[m]], R=[[r]], gamma=gamma, P_T=[[pT]], T=T)


def scalar_closed_form(a, b, f, m, r, gamma, pT, tau):
    """P(tau) of dP/dtau = 2 a P + m + s P^2, s = f^2/gamma^2 - b^2/r, P(0) = pT."""
    s = f * f / gamma**2 - b * b / r
    D = a * a - s * m
    if abs(s) < 1e-14:
        raise ValueError("linear case not used here")
    if D > 0:
        r1 = (-a + math.sqrt(D)) / s
        r2 = (-a - math.sqrt(D)) / s
        c = (pT - r1) / (pT - r2)
        e = np.exp(s * (r1 - r2) * tau)
        return (r1 - r2 * c * e) / (1 - c * e)
    w = math.sqrt(-D)
    phi = math.atan((pT + a / s) * s / w)
    return -a / s + (w / s) * np.tan(w * tau + phi)


def scalar_escape_tau(a, b, f, m, r, gamma, pT):
    s = f * f / gamma**2 - b * b / r
    w = math.sqrt(s * m - a * a)
    phi = math.atan((pT + a / s) * s / w)
    return (math.pi / 2 - phi) / w


def rel_err(x, ref):
    return float(np.max(np.abs(np.asarray(x) - ref) / np.abs(ref)))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", [
    # (a, b, f, m, r, gamma, pT, T): s < 0 (control dominates), real roots
    (-0.5, 1.0, 0.5, 2.0, 1.0, 1.0, 0.3, 5.0),
    # s > 0 with real roots below pT's escape region (stable a, weak control)
    (-2.0, 0.2, 1.0, 1.0, 1.0, 2.0, 0.1, 3.0),
    # unstable plant
    (0.7, 1.0, 0.3, 1.0, 0.5, 3.0, 1.0, 4.0),
])
def test_scalar_closed_form(backend, case):
    a, b, f, m, r, gamma, pT, T = case
    p = scalar_game(a, b, f, m, r, gamma, pT, T)
    sol = solve_riccati(p, np.linspace(0, T, 101), backend=backend)
    exact = scalar_closed_form(a, b, f, m, r, gamma, pT, T - sol.t)
    assert rel_err(sol.P[:, 0, 0], exact) < 1e-8


@pytest.mark.parametrize("case", [
    (0.0, 0.1, 1.0, 1.0, 1.0, 0.5, 0.3, 5.0),
    (-0.3, 0.05, 1.0, 5.0, 1.0, 0.1, 0.3, 15.0),
])
def test_scalar_escape_time_matches_closed_form(case):
    a, b, f, m, r, gamma, pT, T = case
    p = scalar_game(a, b, f, m, r, gamma, pT, T)
    tau_star = scalar_escape_tau(a, b, f, m, r, gamma, pT)
    assert tau_star < T
    t_esc = conjugate_point(p)
    assert t_esc is not None
    assert abs(t_esc - (T - tau_star)) <= 1e-8 * T
    with pytest.raises(NoSaddlePoint) as exc:
        solve_riccati(p)
    assert exc.value.escape_time == pytest.approx(T - tau_star, rel=1e-8)
    assert "conjugate point" in str(exc.value)


def test_no_escape_when_horizon_short():
    a, b, f, m, r, gamma, pT = 0.0, 0.1, 1.0, 1.0, 1.0, 0.5, 0.3
    tau_star = scalar_escape_tau(a, b, f, m, r, gamma, pT)
    p = scalar_game(a, b, f, m, r, gamma, pT, 0.9 * tau_star)
    assert conjugate_point(p) is None
    solve_riccati(p)


@pytest.mark.parametrize("backend", BACKENDS)
def test_long_horizon_matches_game_care(backend):
    p = random_game(seed=3, n=3, m=2, q=1, gamma=20.0, T=60.0, P_T_scale=0.01)
    sol = solve_riccati(p, np.linspace(0, p.T, 601), backend=backend)
    Rbar = sla.block_diag(p.R, -p.gamma**2 * np.eye(p.q))
    Pcare = sla.solve_continuous_are(p.A, np.hstack([p.B, p.F]), p.M, Rbar)
    assert np.max(np.abs(sol.P0 - Pcare)) / np.max(np.abs(Pcare)) < 1e-8


def test_casadi_and_scipy_agree_on_paper_vi_b():
    p = load_scenario("paper-vi-b").problem
    assert compare_backends(p) < 1e-7
    assert compare_backends(p, b="expm") < 1e-7


def test_solution_is_symmetric_and_satisfies_the_ode():
    p = load_scenario("paper-vi-b").problem
    sol = solve_riccati(p)
    assert np.array_equal(sol.P, np.swapaxes(sol.P, 1, 2))
    # dense output against a fresh integration on a fine grid
    fine = np.linspace(0, p.T, 2001)
    ref = solve_riccati(p, fine, backend="scipy")
    mid = fine[1:-1:7]
    err = np.linalg.norm(sol.P_at(mid) - ref.P_at(mid), axis=(1, 2)) / np.linalg.norm(ref.P_at(mid), axis=(1, 2))
    assert np.max(err) < 1e-7
    # the derivative is the ODE's
    assert np.allclose(sol.Pdot, -riccati_rhs(sol.P, p))
    assert np.all(np.linalg.eigvalsh(sol.P)[:, 0] > 0)


def test_policies_and_value():
    sc = load_scenario("paper-vi-b")
    p = sc.problem
    sol = solve_riccati(p)
    x = np.array([1.0, -2.0, 0.5, 0.1])
    P0 = sol.P_at(0.0)
    assert np.allclose(sol.u_star(0.0, x), -np.linalg.solve(p.R, p.B.T @ P0 @ x))
    assert np.allclose(sol.d_star(0.0, x), p.F.T @ P0 @ x / p.gamma**2)
    assert sol.value(x) == pytest.approx(0.5 * x @ P0 @ x)
    assert np.allclose(sol.P_at(p.T), p.P_T)


def test_paper_vi_a_has_no_saddle_point():
    p = load_scenario("paper-vi-a").problem
    with pytest.raises(NoSaddlePoint) as exc:
        solve_riccati(p)
    assert 0.0 <= exc.value.escape_time < p.T


def test_vech_roundtrip():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(5, 5))
    P = W + W.T
    assert np.array_equal(unvech(vech(P), 5), P)


def test_bad_backend_and_grid():
    p = load_scenario("paper-vi-b").problem
    with pytest.raises(ParameterError, match="backend"):
        solve_riccati(p, backend="nope")
    with pytest.raises(ParameterError, match="grid"):
        solve_riccati(p, grid=[0.0, 5.0, 3.0, 10.0])
    with pytest.raises(ParameterError, match="grid"):
        solve_riccati(p, grid=[0.0, 5.0])
    sol = solve_riccati(p)
    with pytest.raises(ParameterError, match="t:"):
        sol.P_at(11.0)


def test_pdot_is_the_derivative_of_p():
    """dP/dt of the solution against a central difference of its own P(t) (not of the right-hand side)."""
    p = load_scenario("paper-vi-b").problem
    sol = solve_riccati(p, np.linspace(0, p.T, 4001), backend="scipy")
    h = 1e-4
    for t in (0.5, 3.0, 7.5):
        fd = (sol.P_at(t + h) - sol.P_at(t - h)) / (2 * h)
        assert np.allclose(sol.Pdot_at(t), fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


def test_a_stiff_stable_game_has_no_conjugate_point():
    """||H|| T = 2e5: the steps must follow ||H|| h <= resolution (200 steps of T / 200 overflow expm(H h)
    and Davison-Maki then fails on infinities)."""
    from rrtqx_verify.truth.riccati import conjugate_point

    p = GameProblem(A=np.array([[-2e4]]), B=np.array([[1.0]]), F=np.array([[0.1]]), M=np.array([[1.0]]),
                    R=np.array([[1.0]]), gamma=5.0, P_T=np.array([[0.5]]), T=10.0)
    assert conjugate_point(p) is None


def test_two_escapes_in_one_step_give_the_first():
    """Two decoupled scalar games whose escapes (closed form tau* = (pi/2 - atan((c p_T + a)/w))/w, with
    c = f^2/gamma^2 - b^2/r and w = sqrt(c m - a^2)) fall a quarter step apart in one step of h = T/200:
    det X changes sign twice there, ends positive, and the scan must find the first root."""
    a, b, r, f, m, g, T = 0.1, 1.0, 1.0, 2.0, 1.0, 1.0, 2.0
    c = f * f / g**2 - b * b / r
    w = math.sqrt(c * m - a * a)
    tau1 = (math.pi / 2 - math.atan((c * 0.5 + a) / w)) / w
    h = T / 200
    tau2 = tau1 + h / 4
    assert math.floor(tau1 / h) == math.floor(tau2 / h)
    pT2 = (w * math.tan(math.pi / 2 - w * tau2) - a) / c
    I2 = np.eye(2)
    p = GameProblem(A=a * I2, B=b * I2, F=f * I2, M=m * I2, R=r * I2, gamma=g, P_T=np.diag([0.5, pT2]), T=T)
    assert conjugate_point(p, resolution=1e6) == pytest.approx(T - tau1, abs=1e-9)
