"""The saddle-point oracle: the model-based controller beside the learner in a navigation.

Every BVP of a navigation is the same game in error coordinates, so the oracle applies the
saddle-point policy (12) of the ground truth, ``u = -K*(t) xbar`` with t the BVP's game clock,
at every sample (time-triggered): the best any controller can do against the worst case, and the
yardstick of a learner's cost. It implements :class:`rrtqx.controllers.Controller` and plugs into
the same navigation loop (:func:`rrtqx.navigation.navigate` with ``controller=OracleFactory()``);
it lives here because it needs the model.
"""

from __future__ import annotations

import numpy as np

from rrtqx.controllers import Controller
from rrtqx_verify.truth.riccati import RiccatiSolution, solve_riccati

__all__ = ["OracleController", "OracleFactory"]


class OracleController(Controller):
    """``u = -K*(t) xbar`` of (12), t the BVP's game clock (clipped to [0, T]).

    Parameters
    ----------
    sol : RiccatiSolution
        The ground truth of the scenario's game.
    dt : float
        The navigation's step (the gain is tabulated on its grid).
    """

    name = "oracle"

    def __init__(self, sol: RiccatiSolution, dt: float):
        p = sol.problem
        self.m, self.n, self.T, self.dt = p.m, p.n, p.T, float(dt)
        self.sol = sol
        grid = np.arange(int(np.ceil(p.T / dt)) + 1) * dt
        self.grid = np.minimum(grid, p.T)
        self.K = sol.K_at(self.grid)
        self.t = 0.0
        self.xbar = np.zeros(self.n)

    def begin_bvp(self, xbar0: np.ndarray) -> None:
        """Game clock to 0."""
        self.t = 0.0
        self.xbar = np.asarray(xbar0, float).copy()

    def control(self) -> np.ndarray:
        """The saddle-point input at the current sample."""
        k = min(int(round(self.t / self.dt)), len(self.grid) - 1)
        return -self.K[k] @ self.xbar

    def observe(self, xbar: np.ndarray, u: np.ndarray, d: np.ndarray, h: float) -> bool:
        """Advance the clock; the oracle updates at every sample."""
        self.t = min(self.t + h, self.T)
        self.xbar = np.asarray(xbar, float).copy()
        return True

    def bvp_stats(self) -> dict:
        """Time-triggered: no events to count."""
        return {"events": 0, "sum_iet": 0.0, "min_iet": float("inf")}

    def held(self) -> tuple[np.ndarray, np.ndarray]:
        """Every sample is an update: ``v = -K*(t) xbar`` at the current sample."""
        k = min(int(round(self.t / self.dt)), len(self.grid) - 1)
        return -self.K[k] @ self.xbar, self.K[k]

    def gain_table(self, t: np.ndarray) -> np.ndarray:
        """``K*(t)``."""
        return self.sol.K_at(np.clip(np.asarray(t, float), 0.0, self.T))


class OracleFactory:
    """A picklable factory ``f(scenario, config, rng) -> OracleController`` for process pools."""

    def __call__(self, scenario, config, rng) -> OracleController:
        """Solve the scenario's game and build the oracle."""
        sol = solve_riccati(scenario.problem, np.linspace(0.0, scenario.problem.T, 2001), backend="auto")
        return OracleController(sol, config.dt)
