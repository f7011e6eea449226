"""Model-based baselines beside a learned result: zero control and the saddle-point policy.

Both run the plant (1) from the same state under the *same measured disturbance* as the learner's
episode, on the same sampling grid, and are scored with the same cost (3) and the same quadrature
as the learners (the step's mean state for ``x'Mx``, inputs held over the step). The saddle-point
controller applies ``u = -K*(t_k) x_k`` of (12) at every sample (time-triggered, the best any
learner can do against this disturbance up to the sampling); zero control applies ``u = 0``. If
zero control does as well as a learner, the learner's result says little about learning.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rrtqx.sim.plant import LinearPlant
from rrtqx.problem import GameProblem
from rrtqx.timegrid import step_lengths

__all__ = ["episode_cost", "baseline_costs"]


@njit(cache=True)
def _cost_loop(Ad, Bd, Fd, Ad1, Bd1, Fd1, hs, x0, D, K, use_gain, M, R, g2, P_T, lim):
    """The horizon of :func:`episode_cost` (the last step with ``Ad1, Bd1, Fd1``); NaN when it diverges."""
    n, m = x0.shape[0], Bd.shape[1]
    x = x0.copy()
    u = np.zeros(m)
    C = 0.0
    last = hs.shape[0] - 1
    for k in range(hs.shape[0]):
        if use_gain:
            u = -(K[k] @ x)
        A_, B_, F_ = (Ad1, Bd1, Fd1) if k == last else (Ad, Bd, Fd)
        xn = A_ @ x + B_ @ u + F_ @ D[k]
        for i in range(n):
            if not abs(xn[i]) <= lim:
                return np.nan
        xm = 0.5 * (x + xn)
        C += 0.5 * hs[k] * (xm @ M @ xm + u @ R @ u - g2 * (D[k] @ D[k]))
        x = xn
    return C + 0.5 * (x @ P_T @ x)


def episode_cost(problem: GameProblem, xbar0: np.ndarray, D: np.ndarray, dt: float, gains: np.ndarray | None = None,
                 bound: float = 1e6) -> float | None:
    """Cost (3) of one horizon under the feedback ``u_k = -gains[k] x_k`` (zero control when None).

    Parameters
    ----------
    problem : GameProblem
        The game.
    xbar0 : ndarray (n,)
        Initial error state.
    D : ndarray (N, q)
        The disturbance held over each of the N steps.
    dt : float
        Sampling step (the last step is shortened when T is not a multiple of dt).
    gains : ndarray (N, m, n), optional
        Feedback gain at each step's start.
    bound : float
        A state beyond ``bound * max(1, |xbar0|_inf)`` counts as diverged (returns None).
    """
    p = problem
    plant = LinearPlant(p.A, p.B, p.F, dt)
    hs = np.asarray(step_lengths(p.T, dt), float)
    x = np.asarray(xbar0, float).copy()
    lim = bound * max(1.0, float(np.max(np.abs(x))))
    K = np.zeros((1, p.m, p.n)) if gains is None else np.ascontiguousarray(gains, float)
    mats = plant.matrices(dt) + plant.matrices(float(hs[-1]))
    C = _cost_loop(*mats, hs, x, np.ascontiguousarray(D, float), K, gains is not None, np.asarray(p.M, float),
                   np.asarray(p.R, float), float(p.gamma) ** 2, np.asarray(p.P_T, float), lim)
    return None if not np.isfinite(C) else float(C)


def baseline_costs(sol, xbar0: np.ndarray, D: np.ndarray, t: np.ndarray, dt: float) -> dict:
    """``{"zero_control_cost", "saddle_point_cost"}`` on the given disturbance and grid ``t`` (N + 1,)."""
    K = sol.K_at(t[:-1])
    return {"zero_control_cost": episode_cost(sol.problem, xbar0, D, dt),
            "saddle_point_cost": episode_cost(sol.problem, xbar0, D, dt, gains=K)}
