"""Disturbance signals d(t) applied by the simulated world (and measured by the robot).

``zero``: d = 0. ``sine``: ``amplitude * sin(frequency * t + phase)`` on every channel (Section VI-B:
0.3 sin t). ``uniform``: bounded random, piecewise constant over ``hold`` seconds, uniform in
``[-amplitude, amplitude]``, drawn from the run's generator.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Disturbance"]


class Disturbance:
    """A batch of disturbance signals.

    Parameters
    ----------
    kind : {"zero", "sine", "uniform"}
        Family.
    q : int
        Number of channels.
    batch : int
        Number of runs.
    amplitude, frequency, phase, hold : float
        Parameters of the family (see the module docstring).
    rng : numpy.random.Generator, optional
        Source of the ``uniform`` samples.
    """

    def __init__(self, kind: str, q: int, batch: int = 1, amplitude: float = 0.0, frequency: float = 1.0,
                 phase: float = 0.0, hold: float = 0.1, rng: np.random.Generator | None = None):
        self.kind, self.q, self.B = kind, q, batch
        self.amplitude, self.frequency, self.phase, self.hold = amplitude, frequency, phase, hold
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._k = -1
        self._val = np.zeros((batch, q))

    @classmethod
    def from_spec(cls, spec, q: int, batch: int = 1, rng: np.random.Generator | None = None) -> "Disturbance":
        """Build from a :class:`rrtqx.scenario.DisturbanceSpec`."""
        return cls(spec.kind, q, batch, spec.amplitude, spec.frequency, spec.phase, spec.hold, rng)

    def __call__(self, t: float) -> np.ndarray:
        """d(t), shape (B, q)."""
        if self.kind == "zero" or self.amplitude == 0.0:
            return np.zeros((self.B, self.q))
        if self.kind == "sine":
            return np.full((self.B, self.q), self.amplitude * np.sin(self.frequency * t + self.phase))
        k = int(np.floor(t / self.hold + 1e-9))
        if k != self._k:
            self._k = k
            self._val = self.rng.uniform(-self.amplitude, self.amplitude, size=(self.B, self.q))
        return self._val
