"""The sampling grid of one horizon: steps of ``dt``, the last one shortened so the grid ends at T.

A horizon T need not be a multiple of the sampling step dt: the grid is
``0, dt, 2 dt, ..., (N - 1) dt, T`` with ``N = ceil(T / dt)`` steps, the last of length
``T - (N - 1) dt`` (in ``(0, dt]``). A remainder below ``TOLERANCE * dt`` (floating-point noise
of a T that is a multiple of dt) is absorbed, so ``T = 10, dt = 1e-3`` gives exactly 10,000 equal
steps.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx.errors import ParameterError

__all__ = ["step_count", "sample_times", "step_lengths", "TOLERANCE"]

#: Relative slack (in steps) under which T counts as a multiple of dt.
TOLERANCE = 1e-9


def _check(T: float, dt: float) -> None:
    if not (math.isfinite(T) and T > 0):
        raise ParameterError(f"horizon: expected a positive finite number; found {T}")
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt: expected a positive finite step; found {dt}")
    if dt > T:
        raise ParameterError(f"dt: expected a step no longer than the horizon {T:g}; found {dt:g}")


def step_count(T: float, dt: float) -> int:
    """Number of sampling steps of a horizon T at step dt (the last one possibly shorter).

    Parameters
    ----------
    T : float
        Horizon (seconds).
    dt : float
        Sampling step (seconds).

    Raises
    ------
    ParameterError
        T or dt not positive and finite, or dt > T.
    """
    _check(T, dt)
    r = T / dt
    return max(1, int(math.ceil(r - TOLERANCE * max(1.0, r))))


def sample_times(T: float, dt: float, t0: float = 0.0) -> np.ndarray:
    """Sample times from ``t0`` to ``T`` (both included) on the grid of :func:`step_count`.

    ``t0`` must be a grid time ``k dt`` (a restart inside the horizon); the returned array is
    ``[t0, t0 + dt, ..., T]``.
    """
    N = step_count(T, dt)
    t = np.arange(N + 1, dtype=float) * dt
    t[-1] = T
    k0 = int(round(t0 / dt))
    if k0 < 0 or k0 > N or abs(k0 * dt - t0) > 1e-9 * max(1.0, T):
        raise ParameterError(f"t0: expected a sample time k*dt in [0, {T:g}]; found {t0:g}")
    return t[k0:]


def step_lengths(T: float, dt: float, t0: float = 0.0) -> np.ndarray:
    """Lengths of the steps from ``t0`` to T: exactly ``dt``, except possibly the last (shorter) one."""
    N = step_count(T, dt)
    h = np.full(N, float(dt))
    last = T - (N - 1) * dt
    if abs(last - dt) > TOLERANCE * dt * max(1.0, T / dt):
        h[-1] = last
    return h[N - (sample_times(T, dt, t0).size - 1):]
