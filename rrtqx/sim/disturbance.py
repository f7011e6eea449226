"""Disturbance signals d(t) applied by the simulated world (and measured by the robot).

The admissible set is ``|d_i(t)| <= bound`` on every channel (``[disturbance] bound``; without it,
the amplitude). Every family below stays inside it by construction:

``zero``
    d = 0.
``sine``
    ``amplitude * sin(frequency * t + phase)`` on every channel (Section VI-B: 0.3 sin t).
``uniform``
    Bounded random: piecewise constant over ``hold`` seconds, uniform in ``[-amplitude, amplitude]``.
``bandlimited``
    Band-limited random: on every channel a sum of ``COMPONENTS`` sines with frequencies drawn
    uniformly in ``(0, bandwidth]`` rad/s, random phases and weights, normalised by the sum of the
    weights, so ``|d_i| <= amplitude`` with no clipping and no content above ``bandwidth``.
``bangbang``
    A bang-bang adversary: on every channel ``+amplitude`` or ``-amplitude``, redrawn every ``hold``
    seconds (the extreme points of the admissible box, where a worst case of a bounded-input game
    lives).
``replay``
    A recorded signal (:mod:`rrtqx.sim.replay`), held over its step and zero after its end, so a
    saved counterexample is reproduced sample for sample.

The random families draw from the run's generator, in the order the samples are asked for.

A navigation asks for each step's disturbance through :meth:`Disturbance.sample`, which also hands
over the BVP's clock and error state; a feedback adversary built elsewhere (the game's maximiser of
the verification wing, :mod:`rrtqx_verify.truth.adversary`) implements the same method and is
passed to :func:`rrtqx.navigation.navigate` as ``disturbance=``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rrtqx.errors import ParameterError

__all__ = ["Disturbance", "KINDS", "COMPONENTS", "with_disturbance"]

#: The families, in the order ``--disturbance`` lists them.
KINDS = ("zero", "sine", "uniform", "bandlimited", "bangbang", "replay")
#: Sines per channel of the band-limited family.
COMPONENTS = 8


class Disturbance:
    """A batch of disturbance signals.

    Parameters
    ----------
    kind : str
        A family of :data:`KINDS`.
    q : int
        Number of channels.
    batch : int
        Number of runs.
    amplitude, frequency, phase, hold, bandwidth : float
        Parameters of the family (see the module docstring).
    rng : numpy.random.Generator, optional
        Source of the random families' draws.
    replay : rrtqx.sim.replay.ReplaySignal, optional
        The recorded signal of ``replay``.
    """

    def __init__(self, kind: str, q: int, batch: int = 1, amplitude: float = 0.0, frequency: float = 1.0,
                 phase: float = 0.0, hold: float = 0.1, rng: np.random.Generator | None = None,
                 bandwidth: float = 2.0, replay=None):
        if kind not in KINDS:
            raise ParameterError(f"disturbance.kind: expected one of {', '.join(KINDS)}; found {kind!r}")
        if kind == "replay" and replay is None:
            raise ParameterError("disturbance.file: a replay disturbance needs the recorded signal")
        self.kind, self.q, self.B = kind, q, batch
        self.amplitude, self.frequency, self.phase, self.hold = amplitude, frequency, phase, hold
        self.bandwidth, self.replay = bandwidth, replay
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._k = -1
        self._val = np.zeros((batch, q))
        if kind == "bandlimited":
            shape = (batch, q, COMPONENTS)
            self._omega = self.rng.uniform(0.0, 1.0, size=shape)
            self._omega = bandwidth * (1.0 - self._omega)  # in (0, bandwidth]
            self._phi = self.rng.uniform(0.0, 2.0 * np.pi, size=shape)
            w = self.rng.uniform(0.5, 1.0, size=shape)
            self._w = w / w.sum(axis=2, keepdims=True)

    @classmethod
    def from_spec(cls, spec, q: int, batch: int = 1, rng: np.random.Generator | None = None) -> "Disturbance":
        """Build from a :class:`rrtqx.scenario.DisturbanceSpec`."""
        return cls(spec.kind, q, batch, spec.amplitude, spec.frequency, spec.phase, spec.hold, rng,
                   bandwidth=spec.bandwidth, replay=spec.replay)

    def sample(self, t: float, t_bvp: float, xbar: np.ndarray) -> np.ndarray:
        """The disturbance of the step from ``t`` (shape (B, q)); the open-loop families ignore the
        BVP's clock ``t_bvp`` and error state ``xbar``, which a feedback adversary reads."""
        return self(t)

    def __call__(self, t: float) -> np.ndarray:
        """d(t), shape (B, q)."""
        if self.kind == "replay":
            return np.broadcast_to(self.replay(t), (self.B, self.q)).copy()
        if self.kind == "zero" or self.amplitude == 0.0:
            return np.zeros((self.B, self.q))
        if self.kind == "sine":
            out = np.empty((self.B, self.q))
            out.fill(self.amplitude * math.sin(self.frequency * t + self.phase))
            return out
        if self.kind == "bandlimited":
            return self.amplitude * np.einsum("bqh,bqh->bq", self._w, np.sin(self._omega * t + self._phi))
        k = int(np.floor(t / self.hold + 1e-9))
        if k != self._k:
            self._k = k
            if self.kind == "uniform":
                self._val = self.rng.uniform(-self.amplitude, self.amplitude, size=(self.B, self.q))
            else:  # bangbang
                self._val = self.amplitude * self.rng.choice((-1.0, 1.0), size=(self.B, self.q))
        return self._val


def with_disturbance(scenario, kind: str | None, bound: float | None = None):
    """The scenario with another disturbance family and bound (None keeps each).

    ``bound`` sets the admissible set ``|d_i| <= bound`` and the family's amplitude (the signal
    then uses the whole set); a ``kind`` that is a path to a file replays the signal recorded there.

    Raises
    ------
    ParameterError
        An unknown family, a bound that is negative or not finite.
    """
    from pathlib import Path

    from rrtqx.sim.replay import load_replay

    d = scenario.disturbance
    if bound is not None:
        if not (np.isfinite(bound) and bound >= 0):
            raise ParameterError(f"--bound: expected a non-negative number; found {bound}")
        d = dataclasses.replace(d, amplitude=float(bound), bound=float(bound))
    if kind is not None:
        if kind not in KINDS and Path(kind).suffix == ".json":
            sig = load_replay(kind, q=scenario.problem.q, bound=d.bound, where="--disturbance")
            d = dataclasses.replace(d, kind="replay", file=str(kind), replay=sig)
        elif kind in KINDS and kind != "replay":
            d = dataclasses.replace(d, kind=kind)
        else:
            raise ParameterError(f"--disturbance: expected one of {', '.join(k for k in KINDS if k != 'replay')} "
                                 f"or a replay file (.json); found {kind!r}")
    return dataclasses.replace(scenario, disturbance=d)
