"""The ground truth against what shares none of its code (toolbox checks).

Every backend of :mod:`rrtqx_verify.truth.riccati` integrates (11) through the same ``S`` of the
problem; a wrong ``S`` would make them agree on a wrong answer. These checks compare the truth
with results that never touch it:

* ``truth.closed_form``: scalar games, where (11) has a closed form (real roots: a logistic; complex
  roots: a tangent), written here from a, b, f, m, r, gamma directly;
* ``truth.care_limit``: over a long horizon, P(0) tends to the stabilising solution of the algebraic
  game Riccati equation, computed by :func:`scipy.linalg.solve_continuous_are` with the stacked
  input [B F] and the indefinite weight blkdiag(R, -gamma^2 I);
* ``truth.gamma_T``: gamma_T (bisection on the Davison-Maki conjugate-point test) against an
  independent integration of (11), its right-hand side written here from (A, B, F, M, R, gamma):
  bounded on [0, T] just above gamma_T, escaping just below it.

(The saddle inequalities and the simulated J(u*, d*) = 1/2 x0'P(0)x0 are ``theorem1``.)
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from proofs_checks.common import DEFAULT_GAME, CheckResult
from rrtqx.problem import GameProblem
from rrtqx.scenario import load_scenario

__all__ = ["check_closed_form", "check_care_limit", "check_gamma_T"]

#: Scalar games (a, b, f, m, r, gamma, p_T, T): control-dominated, disturbance-dominated, unstable.
SCALAR_CASES = ((-0.5, 1.0, 0.5, 2.0, 1.0, 1.0, 0.3, 5.0), (-2.0, 0.2, 1.0, 1.0, 1.0, 2.0, 0.1, 3.0),
                (0.7, 1.0, 0.3, 1.0, 0.5, 3.0, 1.0, 4.0))


def scalar_closed_form(a, b, f, m, r, gamma, pT, tau):
    """P(tau) of dP/dtau = 2 a P + m + s P^2, s = f^2/gamma^2 - b^2/r, P(0) = pT (reversed time)."""
    s = f * f / gamma**2 - b * b / r
    D = a * a - s * m
    if D > 0:
        r1, r2 = (-a + math.sqrt(D)) / s, (-a - math.sqrt(D)) / s
        c = (pT - r1) / (pT - r2)
        e = np.exp(s * (r1 - r2) * tau)
        return (r1 - r2 * c * e) / (1 - c * e)
    w = math.sqrt(-D)
    return -a / s + (w / s) * np.tan(w * tau + math.atan((pT + a / s) * s / w))


def check_closed_form(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """Every backend against the scalar closed forms."""
    from rrtqx_verify.truth.riccati import BACKENDS, solve_riccati

    worst, rows = 0.0, {}
    for case in SCALAR_CASES:
        a, b, f, m, r, g, pT, T = case
        p = GameProblem(A=[[a]], B=[[b]], F=[[f]], M=[[m]], R=[[r]], gamma=g, P_T=[[pT]], T=T)
        for be in BACKENDS:
            sol = solve_riccati(p, np.linspace(0.0, T, 101), backend=be)
            exact = scalar_closed_form(a, b, f, m, r, g, pT, T - sol.t)
            e = float(np.max(np.abs(sol.P[:, 0, 0] - exact) / np.abs(exact)))
            rows[f"{case[:3]}:{be}"] = e
            worst = max(worst, e)
    return CheckResult("truth.closed_form", "(11)", "every backend integrates (11) to its closed form on scalar games",
                       measured=worst, threshold=1e-7, verdict="PASS" if worst < 1e-7 else "FAIL",
                       evidence=f"{len(SCALAR_CASES)} scalar games x 3 backends: largest relative error {worst:.2g}",
                       details=rows)


def _long_game(seed: int) -> GameProblem:
    rng = np.random.default_rng(seed)
    n = 3
    A = np.diag([0.3, -0.5, -1.0]) + 0.3 * rng.normal(size=(n, n))
    B = rng.normal(size=(n, 2))
    F = rng.normal(size=(n, 1))
    W = rng.normal(size=(n, n))
    return GameProblem(A=A, B=B, F=F, M=W @ W.T / n + 0.5 * np.eye(n), R=np.eye(2), gamma=10.0,
                       P_T=0.1 * np.eye(n), T=60.0)


def check_care_limit(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """P(0) over a long horizon against scipy's algebraic Riccati solver (stacked input, indefinite weight)."""
    from rrtqx_verify.truth.riccati import BACKENDS, solve_riccati

    p = _long_game(seed)
    X = sla.solve_continuous_are(p.A, np.hstack([p.B, p.F]), p.M, sla.block_diag(p.R, -p.gamma**2 * np.eye(p.q)))
    errs = {}
    for be in BACKENDS:
        sol = solve_riccati(p, np.linspace(0.0, p.T, 601), backend=be)
        errs[be] = float(np.linalg.norm(sol.P0 - X) / np.linalg.norm(X))
    worst = max(errs.values())
    return CheckResult("truth.care_limit", "(11), T -> infinity", "over a long horizon P(0) is the stabilising solution "
                       "of the algebraic game Riccati equation", measured=errs, threshold=1e-7,
                       verdict="PASS" if worst < 1e-7 else "FAIL",
                       evidence=f"a random n = 3 game over T = 60: ||P(0) - X_CARE|| / ||X_CARE|| <= {worst:.2g} for every "
                                f"backend")


def _escapes(p: GameProblem, gamma: float) -> bool:
    """Does (11), written here, blow up on [0, T] at this gamma (reversed time from P_T)?"""
    if not (gamma > 0 and np.isfinite(gamma)):
        return True
    n = p.n
    A, B, F, M, Ri = p.A, p.B, p.F, p.M, np.linalg.inv(p.R)
    scale = 1e8 * (np.linalg.norm(p.P_T) + np.linalg.norm(M) * p.T + 1.0)

    def f(_tau, v):
        P = v.reshape(n, n)
        return (P @ A + A.T @ P + M + P @ F @ F.T @ P / gamma**2 - P @ B @ Ri @ B.T @ P).ravel()

    def big(_tau, v):
        return scale - np.max(np.abs(v)) if np.all(np.isfinite(v)) else -1.0

    big.terminal = True
    s = solve_ivp(f, (0.0, p.T), p.P_T.ravel(), method="RK45", rtol=1e-8, atol=1e-10, events=big)
    return s.status == 1 or not s.success or s.t[-1] < p.T * (1 - 1e-9)


def check_gamma_T(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """gamma_T against an independent blow-up test of (11) just above and just below it."""
    from rrtqx_verify.truth.gamma import gamma_horizon

    rows, ok = {}, True
    for name in (scenario_name, "rover-di-game", "paper-vi-a"):
        p = load_scenario(name).problem
        gT = gamma_horizon(p)
        if not gT > 0:  # F != 0 in every preset: some small gamma always escapes
            rows[name] = {"gamma_T": gT, "escapes_above": None, "escapes_below": None}
            ok = False
            continue
        above, below = _escapes(p, gT * (1 + 1e-3)), _escapes(p, gT * (1 - 1e-3))
        rows[name] = {"gamma_T": gT, "escapes_above": above, "escapes_below": below}
        ok &= (not above) and below and gT > 0
    return CheckResult("truth.gamma_T", "(11), Theorem 1", "gamma_T is where (11) stops escaping on [0, T]",
                       measured=rows, threshold="bounded at 1.001 gamma_T, escaping at 0.999 gamma_T",
                       verdict="PASS" if ok else "FAIL",
                       evidence="; ".join(f"{k}: gamma_T = {v['gamma_T']:.6g}, (11) integrated independently escapes "
                                          f"above: {v['escapes_above']}, below: {v['escapes_below']}" for k, v in rows.items()))
