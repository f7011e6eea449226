"""The simulated plant (1): ``x' = A x + B u + F d``, the only place that holds A, B, F at run time.

Integration is exact for inputs held over each sample (zero-order hold): with
``expm([[A, B, F], [0, 0, 0]] dt) = [[Ad, Bd, Fd], [0, I, 0]]``, ``x_{k+1} = Ad x_k + Bd u_k + Fd d_k``.
The learner samples at the same step, so what it measures is what the plant did.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numba import njit

from rrtqx.errors import DimensionError, ParameterError

__all__ = ["LinearPlant"]


class LinearPlant:
    """A continuous-time LTI plant (1) stepped exactly under zero-order-hold inputs.

    Parameters
    ----------
    A, B, F : array_like
        Plant, input and disturbance matrices of (1).
    dt : float
        Sampling step (seconds).
    """

    def __init__(self, A, B, F, dt: float):
        A = np.asarray(A, float)
        B = np.asarray(B, float)
        F = np.asarray(F, float)
        n = A.shape[0]
        if A.shape != (n, n) or B.shape[0] != n or F.shape[0] != n:
            raise DimensionError(f"plant: incompatible shapes A {A.shape}, B {B.shape}, F {F.shape}")
        if not (dt > 0 and np.isfinite(dt)):
            raise ParameterError(f"dt: expected a positive step; found {dt}")
        self.A, self.B, self.F, self.dt = A, B, F, float(dt)
        self.n, self.m, self.q = n, B.shape[1], F.shape[1]
        self._zoh: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.Ad, self.Bd, self.Fd = self.matrices(self.dt)

    def matrices(self, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Ad, Bd, Fd)`` of a zero-order-hold step of length ``h`` (cached per length)."""
        h = float(h)
        if h not in self._zoh:
            if not (h > 0 and np.isfinite(h)):
                raise ParameterError(f"step: expected a positive length; found {h}")
            n, m, q = self.n, self.m, self.q
            big = np.zeros((n + m + q, n + m + q))
            big[:n, :n] = self.A
            big[:n, n:n + m] = self.B
            big[:n, n + m:] = self.F
            E = sla.expm(big * h)
            self._zoh[h] = (E[:n, :n].copy(), E[:n, n:n + m].copy(), E[:n, n + m:].copy())
        return self._zoh[h]

    def step(self, x: np.ndarray, u: np.ndarray, d: np.ndarray, h: float | None = None) -> np.ndarray:
        """``x_{k+1}`` for states (B, n), inputs (B, m) and disturbances (B, q) held over one step.

        ``h`` is the step length (default ``dt``; the last step of a horizon that is not a
        multiple of dt is shorter, see :mod:`rrtqx.timegrid`).
        """
        Ad, Bd, Fd = (self.Ad, self.Bd, self.Fd) if h is None or h == self.dt else self.matrices(h)
        return x @ Ad.T + u @ Bd.T + d @ Fd.T

    def step_into(self, x: np.ndarray, u: np.ndarray, d: np.ndarray, out: np.ndarray) -> None:
        """One state's step of length ``dt``: ``out = Ad x + Bd u + Fd d`` for x (n,), u (m,), d (q,) (one
        compiled call, no temporaries: the navigation's every step)."""
        zoh_step(x, u, d, self.Ad, self.Bd, self.Fd, out)


@njit(cache=True)
def zoh_step(x, u, d, Ad, Bd, Fd, out):
    """``out = Ad x + Bd u + Fd d`` (out may not alias x)."""
    for i in range(Ad.shape[0]):
        s = 0.0
        for k in range(x.shape[0]):
            s += Ad[i, k] * x[k]
        su = 0.0
        for k in range(u.shape[0]):
            su += Bd[i, k] * u[k]
        sd = 0.0
        for k in range(d.shape[0]):
            sd += Fd[i, k] * d[k]
        out[i] = s + su + sd
