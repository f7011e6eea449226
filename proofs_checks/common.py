"""Shared pieces of the proofs checks: the result record and closed-loop simulations with the truth."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from rrtqx.scenario import Scenario, load_scenario
from rrtqx_verify.checks.result import KINDS, CheckResult
from rrtqx_verify.truth.riccati import RiccatiSolution, solve_riccati

__all__ = ["CheckResult", "truth_for", "simulate_policy", "DEFAULT_GAME", "KINDS"]

#: The preset with a saddle point on which the checks run (paper-vi-a has none).
DEFAULT_GAME = "paper-vi-b-game"


def truth_for(name: str = DEFAULT_GAME, grid: int = 2001) -> tuple[Scenario, RiccatiSolution]:
    """The scenario and its ground truth on a uniform grid.

    Parameters
    ----------
    name : str
        Preset or file.
    grid : int
        Number of grid points on [0, T].
    """
    sc = load_scenario(name)
    return sc, solve_riccati(sc.problem, np.linspace(0, sc.problem.T, grid))


def simulate_policy(sol: RiccatiSolution, x0: np.ndarray, u_fn, d_fn, n_out: int = 2001):
    """Integrate (1) with u = u_fn(t, x), d = d_fn(t, x) and return (t, x, J) with J the cost (3).

    Parameters
    ----------
    sol : RiccatiSolution
        Provides the problem.
    x0 : ndarray
        Initial error state.
    u_fn, d_fn : callable
        Feedback laws.
    n_out : int
        Output samples.
    """
    p = sol.problem
    n = p.n

    def f(t, z):
        x = z[:n]
        u = u_fn(t, x)
        d = d_fn(t, x)
        r = x @ p.M @ x + u @ p.R @ u - p.gamma**2 * d @ d
        return np.concatenate([p.A @ x + p.B @ u + p.F @ d, [0.5 * r]])

    ts = np.linspace(0, p.T, n_out)
    s = solve_ivp(f, (0, p.T), np.concatenate([x0, [0.0]]), t_eval=ts, rtol=1e-10, atol=1e-12, method="DOP853")
    x = s.y[:n].T
    J = float(s.y[n, -1] + 0.5 * x[-1] @ p.P_T @ x[-1])
    return ts, x, J
