"""Quadratic features of U = [x; u; d] and time bases for the critic and actors.

**vech and its doubling** (eq. (20)). The paper writes ``Q = 1/2 U' Qbar U = 1/2 vech(Qbar)'(U (x) U)``
with a vector of length N(N+1)/2, N = n + m + q. We take ``vech`` as the upper triangle of a
symmetric matrix row by row, and put the doubling of the off-diagonal terms on the feature side
(``doubling="features"``, the default):

    phi(U)_ij = U_i U_j (i == j),  2 U_i U_j (i < j),   so  1/2 U' Qbar U = 1/2 vech(Qbar)' phi(U).

With ``doubling="weights"`` the features are the plain products ``U_i U_j`` and the weights carry
the factor 2 on the off-diagonal entries. The learned kernel is the same either way; the
normalisations of (35) differ.

**Time bases** ("universal basis that depends explicitly on time", (23)-(25)). A basis is a
vector ``b(t)`` of K scalar functions; the critic is ``nu(t)' W_c = (b(t) (x) I_p)' W_c``, i.e.
``vech(Qbar(t))/2 = sum_k b_k(t) W_c[k]``; the actors alike with ``I_n``. ``"constant"`` (K = 1,
``b = 1``) is the square ``nu in R^{p x p} = I`` of the paper's printed dimensions;
``"legendre:K"`` uses Legendre polynomials of degree < K in ``s = 2 t / T - 1``; ``"hat:N"`` the
piecewise-linear hat functions on N equal intervals of [0, T] (K = N + 1 nodes ``t_k = k T / N``,
``b_k(t_k) = 1``): a local basis whose weights are the nodal values of the function, so it follows
any continuous gain history to ``O((T/N)^2)`` (the consistent learner's actors use it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from rrtqx.errors import ParameterError

__all__ = ["QuadraticFeatures", "TimeBasis", "parse_time_basis"]


@lru_cache(maxsize=32)
def _pairs(N: int) -> tuple[np.ndarray, np.ndarray]:
    i, j = np.triu_indices(N)
    return i, j


class QuadraticFeatures:
    """phi(U) of (20) for U in R^N and the matching vech / mat maps.

    Parameters
    ----------
    N : int
        Length of U (n + m + q).
    doubling : {"features", "weights"}
        Where the factor 2 of the off-diagonal terms goes (see the module docstring).
    """

    def __init__(self, N: int, doubling: str = "features"):
        if doubling not in ("features", "weights"):
            raise ParameterError(f"doubling: expected 'features' or 'weights'; found {doubling!r}")
        self.N = N
        self.doubling = doubling
        self.i, self.j = _pairs(N)
        self.p = self.i.size
        off = (self.i != self.j).astype(float)
        self.feature_scale = 1.0 + off if doubling == "features" else np.ones(self.p)
        self.weight_scale = np.ones(self.p) if doubling == "features" else 1.0 + off

    def __call__(self, U: np.ndarray) -> np.ndarray:
        """phi(U) for U of shape (..., N); returns shape (..., p)."""
        return U[..., self.i] * U[..., self.j] * self.feature_scale

    def directional(self, U: np.ndarray, dU: np.ndarray) -> np.ndarray:
        """Derivative of phi at U in the direction dU: ``d/de phi(U + e dU)`` at e = 0."""
        return (dU[..., self.i] * U[..., self.j] + U[..., self.i] * dU[..., self.j]) * self.feature_scale

    def kernel_to_weights(self, Qbar: np.ndarray) -> np.ndarray:
        """Weights w with ``w' phi(U) = 1/2 U' Qbar U`` (that is ``vech(Qbar)/2`` up to doubling)."""
        return 0.5 * Qbar[..., self.i, self.j] * self.weight_scale

    def weights_to_kernel(self, w: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`kernel_to_weights`: the symmetric kernel ``Qbar`` (``mat`` of the paper)."""
        v = 2.0 * w / self.weight_scale
        out = np.zeros(w.shape[:-1] + (self.N, self.N))
        out[..., self.i, self.j] = v
        out[..., self.j, self.i] = v
        return out


@dataclass(frozen=True)
class TimeBasis:
    """A vector of K scalar time functions b(t) on [0, T] and its derivative.

    Parameters
    ----------
    kind : {"constant", "legendre", "hat"}
        Family.
    K : int
        Number of functions.
    T : float
        Horizon (the Legendre argument is ``s = 2 t / T - 1``).
    """

    kind: str
    K: int
    T: float

    def __call__(self, t) -> np.ndarray:
        """b(t), shape ``t.shape + (K,)``."""
        t = np.asarray(t, dtype=float)
        if self.kind == "constant":
            return np.ones(t.shape + (1,))
        if self.kind == "hat":
            k, s = self.cell(t)
            out = np.zeros(t.shape + (self.K,))
            np.put_along_axis(out, k[..., None], (1.0 - s)[..., None], axis=-1)
            np.put_along_axis(out, (k + 1)[..., None], s[..., None], axis=-1)
            return out
        s = 2.0 * t / self.T - 1.0
        return np.polynomial.legendre.legvander(s.ravel(), self.K - 1).reshape(t.shape + (self.K,))

    def cell(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Hat basis: the interval index k in [0, N - 1] and the position s in [0, 1] of each t."""
        N = self.K - 1
        u = np.clip(np.asarray(t, dtype=float) / self.T, 0.0, 1.0) * N
        k = np.minimum(np.floor(u).astype(np.int64), N - 1)
        return k, u - k

    @property
    def nodes(self) -> np.ndarray:
        """Hat basis: the node times ``k T / N``."""
        return np.linspace(0.0, self.T, self.K)

    def derivative(self, t) -> np.ndarray:
        """db/dt, shape ``t.shape + (K,)``."""
        t = np.asarray(t, dtype=float)
        if self.kind == "constant":
            return np.zeros(t.shape + (1,))
        if self.kind == "hat":
            k, _ = self.cell(t)
            out = np.zeros(t.shape + (self.K,))
            slope = (self.K - 1) / self.T
            np.put_along_axis(out, k[..., None], np.full(k.shape + (1,), -slope), axis=-1)
            np.put_along_axis(out, (k + 1)[..., None], np.full(k.shape + (1,), slope), axis=-1)
            return out
        s = 2.0 * t / self.T - 1.0
        V = np.zeros(t.shape + (self.K,))
        for k in range(1, self.K):
            c = np.zeros(self.K)
            c[k] = 1.0
            V[..., k] = np.polynomial.legendre.legval(s, np.polynomial.legendre.legder(c)) * (2.0 / self.T)
        return V


def parse_time_basis(spec: str, T: float) -> TimeBasis:
    """Parse ``"constant"``, ``"legendre:K"`` or ``"hat:N"`` into a :class:`TimeBasis`.

    Parameters
    ----------
    spec : str
        The basis name.
    T : float
        Horizon.

    Raises
    ------
    ParameterError
        Unknown name or K < 1.
    """
    if spec == "constant":
        return TimeBasis("constant", 1, T)
    for kind, lo in (("legendre", 1), ("hat", 1)):
        if spec.startswith(kind + ":"):
            try:
                K = int(spec.split(":", 1)[1])
            except ValueError:
                K = 0
            if K >= lo:
                return TimeBasis(kind, K + 1 if kind == "hat" else K, T)
    raise ParameterError(f"time_basis: expected 'constant', 'legendre:K' (K >= 1) or 'hat:N' (N >= 1); found {spec!r}")
