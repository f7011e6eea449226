"""The search space: piecewise-constant admissible disturbances as a vector in ``[-1, 1]^N``.

Over ``[0, T]`` every disturbance channel holds a value for ``hold`` seconds: ``pieces =
ceil(T / hold)`` values per channel, ``N = pieces * q`` in all. A vector ``z`` in ``[-1, 1]^N`` (row
``k`` of ``z.reshape(pieces, q)`` on ``[k hold, (k + 1) hold)``) is the disturbance ``d = bound * z``,
inside the admissible set ``|d_i| <= bound`` by construction, and zero after ``T``. It is flown as a
replay signal (:class:`rrtqx.sim.replay.ReplaySignal`), so the file of a counterexample is the signal
that was simulated, to the last bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.sim.replay import ReplaySignal

__all__ = ["PiecewiseConstant"]


@dataclass(frozen=True)
class PiecewiseConstant:
    """Piecewise-constant disturbances on ``q`` channels, held ``hold`` s, over ``[0, deadline]``.

    Parameters
    ----------
    q : int
        Disturbance channels.
    bound : float
        The admissible set ``|d_i| <= bound`` (> 0).
    hold : float
        Seconds each value holds (> 0).
    deadline : float
        T: the signal covers ``[0, T]`` (> 0).

    Raises
    ------
    ParameterError
        A bound, hold or deadline that is not a positive finite number.
    """

    q: int
    bound: float
    hold: float
    deadline: float

    def __post_init__(self):
        for name, v in (("--bound", self.bound), ("--hold", self.hold), ("--deadline", self.deadline)):
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"{name}: expected a positive number; found {v}")

    @property
    def pieces(self) -> int:
        """Values per channel."""
        return max(1, math.ceil(self.deadline / self.hold - 1e-9))

    @property
    def dim(self) -> int:
        """N, the dimension of the search space."""
        return self.pieces * self.q

    def values(self, z) -> np.ndarray:
        """The disturbance values ``bound * z`` as rows (pieces, q), clipped to the box."""
        z = np.asarray(z, float)
        if z.shape != (self.dim,):
            raise ParameterError(f"falsify: expected a candidate of {self.dim} numbers; found shape {z.shape}")
        return self.bound * np.clip(z, -1.0, 1.0).reshape(self.pieces, self.q)

    def signal(self, z) -> ReplaySignal:
        """The candidate ``z`` as the replay signal the navigation flies."""
        v = self.values(z)
        v.setflags(write=False)
        return ReplaySignal(float(self.hold), v)

    def constant(self, sign: float) -> np.ndarray:
        """The constant candidate ``sign`` on every piece and channel (a vertex of the box)."""
        return np.full(self.dim, float(np.sign(sign) or 1.0))

    def bangbang(self, rng: np.random.Generator) -> np.ndarray:
        """A random vertex of the box: every value ``+bound`` or ``-bound``."""
        return rng.choice((-1.0, 1.0), size=self.dim)
