"""The game's maximiser as a disturbance: the worst case of (13) against the controller flown.

Every BVP of a navigation is the same game in error coordinates. Its maximising player (13) is the
feedback ``d*(t) = gamma^-2 F' P(t) xbar(t)``, with P the solution of the game Riccati equation (11)
and t the BVP's game clock. :class:`MaximiserDisturbance` applies it to the error state the
controller actually produced (the learner's, zero control's, the oracle's), clipped to the admissible
box ``|d_i| <= bound``: far from a waypoint the clipped maximiser is bang-bang on the sign of
``F' P xbar``, the direction that raises the game's value fastest; near it, the unclipped (13).

It needs the model, so it lives in the verification wing and reaches the navigation only as a
factory (``navigate(..., disturbance=MaximiserFactory(bound))``). The learner measures the d it
applies, as it measures every disturbance, and never sees how it was chosen.
"""

from __future__ import annotations

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx_verify.truth.riccati import solve_riccati

__all__ = ["MaximiserDisturbance", "MaximiserFactory", "NAME"]

#: The family's name in Monte-Carlo rows and report tables.
NAME = "maximiser"


class MaximiserDisturbance:
    """``d = clip(gamma^-2 F' P(t_bvp) xbar, -bound, bound)``, the gain tabulated on the step grid.

    Parameters
    ----------
    sol : rrtqx_verify.truth.riccati.RiccatiSolution
        The ground truth of the scenario's game.
    bound : float
        The admissible set ``|d_i| <= bound``.
    dt : float
        The navigation's step.
    """

    kind = NAME

    def __init__(self, sol, bound: float, dt: float):
        p = sol.problem
        self.q, self.T, self.dt, self.bound = p.q, p.T, float(dt), float(bound)
        grid = np.minimum(np.arange(int(np.ceil(p.T / dt)) + 1) * dt, p.T)
        self.L = sol.L_at(grid)

    def gain(self, t_bvp: float) -> np.ndarray:
        """``L*(t) = gamma^-2 F' P(t)`` at the sample nearest the game clock (clipped to [0, T])."""
        k = min(max(int(round(t_bvp / self.dt)), 0), len(self.L) - 1)
        return self.L[k]

    def sample(self, t: float, t_bvp: float, xbar: np.ndarray) -> np.ndarray:
        """The clipped maximiser of the step from ``t``, shape (1, q)."""
        d = self.gain(t_bvp) @ np.asarray(xbar, float)
        return np.clip(d, -self.bound, self.bound)[None]

    def __call__(self, t: float) -> np.ndarray:
        raise TypeError("the maximiser is a feedback: call sample(t, t_bvp, xbar)")


class MaximiserFactory:
    """A picklable factory ``f(scenario, rng) -> MaximiserDisturbance`` (process pools, Dask).

    Parameters
    ----------
    bound : float, optional
        The admissible bound (default: the scenario's ``[disturbance]`` bound).

    Raises
    ------
    ParameterError
        A bound that is negative or not finite.
    rrtqx_verify.truth.riccati.NoSaddlePoint
        A scenario whose game has no saddle point on [0, T] (its maximiser does not exist).
    """

    name = NAME

    def __init__(self, bound: float | None = None):
        if bound is not None and not (np.isfinite(bound) and bound >= 0):
            raise ParameterError(f"bound: expected a non-negative number; found {bound}")
        self.bound = bound

    def __call__(self, scenario, rng=None) -> MaximiserDisturbance:
        """Solve the scenario's game and build its clipped maximiser."""
        p = scenario.problem
        sol = solve_riccati(p, np.linspace(0.0, p.T, 2001), backend="auto")
        bound = scenario.disturbance.admissible if self.bound is None else self.bound
        return MaximiserDisturbance(sol, bound, scenario.navigation.dt)
