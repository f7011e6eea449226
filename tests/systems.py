"""Constructive random systems for property tests (no filtering with ``assume``)."""

from __future__ import annotations

import numpy as np
from scipy.stats import ortho_group

from rrtqx.problem import GameProblem


def controllable_pair(rng: np.random.Generator, n: int, m: int, shift: float | None = None):
    """A controllable (A, B): a companion form with a random orthogonal similarity.

    The last column of B drives the companion chain, so (A, B) is controllable by
    construction; the other columns are random. With ``shift`` the spectrum of A is moved so
    its spectral abscissa equals ``shift``.
    """
    coeffs = rng.uniform(-2.0, 2.0, size=n)
    Ac = np.zeros((n, n))
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = coeffs
    bc = np.zeros((n, 1))
    bc[-1, 0] = 1.0
    Q = ortho_group.rvs(n, random_state=rng) if n > 1 else np.ones((1, 1))
    A = Q @ Ac @ Q.T
    B = np.hstack([Q @ bc, rng.normal(size=(n, m - 1))]) if m > 1 else Q @ bc
    if shift is not None:
        A = A - (np.max(np.linalg.eigvals(A).real) - shift) * np.eye(n)
    return A, B


def spd(rng: np.random.Generator, n: int, floor: float = 0.2, scale: float = 1.0) -> np.ndarray:
    """A random symmetric positive-definite matrix with eigenvalues >= floor * scale."""
    W = rng.normal(size=(n, n))
    return scale * (W @ W.T / n + floor * np.eye(n))


def random_game(seed: int, n: int, m: int, q: int, gamma: float = 10.0, T: float = 2.0,
                P_T_scale: float = 0.1) -> GameProblem:
    """A random well-posed game (controllable, M > 0, R > 0, P_T > 0)."""
    rng = np.random.default_rng(seed)
    A, B = controllable_pair(rng, n, m)
    F = rng.normal(size=(n, q))
    return GameProblem(A=A, B=B, F=F, M=spd(rng, n), R=spd(rng, m), gamma=gamma,
                       P_T=P_T_scale * np.eye(n), T=T)
