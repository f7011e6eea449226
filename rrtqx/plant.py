"""The simulated plant (1): ``x' = A x + B u + F d``, the only place that holds A, B, F at run time.

Integration is exact for inputs held over each sample (zero-order hold): with
``expm([[A, B, F], [0, 0, 0]] dt) = [[Ad, Bd, Fd], [0, I, 0]]``, ``x_{k+1} = Ad x_k + Bd u_k + Fd d_k``.
The learner samples at the same step, so what it measures is what the plant did.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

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
        m, q = B.shape[1], F.shape[1]
        big = np.zeros((n + m + q, n + m + q))
        big[:n, :n] = A
        big[:n, n:n + m] = B
        big[:n, n + m:] = F
        E = sla.expm(big * dt)
        self.A, self.B, self.F, self.dt = A, B, F, float(dt)
        self.Ad = E[:n, :n]
        self.Bd = E[:n, n:n + m]
        self.Fd = E[:n, n + m:]
        self.n, self.m, self.q = n, m, q

    def step(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``x_{k+1}`` for states (B, n), inputs (B, m) and disturbances (B, q) held over one step."""
        return x @ self.Ad.T + u @ self.Bd.T + d @ self.Fd.T
