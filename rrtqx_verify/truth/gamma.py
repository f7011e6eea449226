"""Attenuation bounds: gamma* of the infinite-horizon game and gamma_T of the horizon [0, T].

``gamma*`` is the smallest gamma for which the game algebraic Riccati equation

    A'P + PA + M - P (B R^-1 B' - gamma^-2 F F') P = 0

has a stabilizing solution P >= 0; equivalently (full-information H-infinity state feedback)
the infimum over stabilizing gains ``u = K x`` of the H-infinity norm from d to
``z = [M^1/2 x; R^1/2 u]``. Two independent computations:

* :func:`gamma_star_sdp`: the bounded real lemma as an LMI in (X, Y = K X, gamma), minimised
  with cvxpy + Clarabel;
* :func:`gamma_star_hamiltonian`: bisection on the Hamiltonian test (no imaginary-axis
  eigenvalues, complementary stable subspace, P = X2 X1^-1 >= 0).

:func:`gamma_star_certificate` confirms the SDP with a gain: the closed-loop H-infinity norm
(computed by Hamiltonian bisection) of a gain returned by the LMI.

``gamma_T`` (:func:`gamma_horizon`) is the smallest gamma for which the Riccati ODE (11) has no
conjugate point on [0, T], by bisection on :func:`rrtqx_verify.truth.riccati.conjugate_point`. It is
non-decreasing in T; when ``P_T`` lies below the stabilizing solution at gamma*, it is at most
gamma*.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from rrtqx.errors import SolverFailure
from rrtqx.problem import GameProblem, sqrtm_psd
from rrtqx_verify.truth.riccati import conjugate_point

__all__ = [
    "GammaBounds",
    "gamma_bounds",
    "gamma_star_sdp",
    "gamma_star_hamiltonian",
    "gamma_star_certificate",
    "gamma_horizon",
    "gare_stabilizing",
    "hinf_norm",
]

#: Relative precision of the bisections.
BISECTION_RTOL = 1e-10

#: gamma of the certificate gain: (1 + CERTIFICATE_SLACK) * gamma*_SDP (the LMI is then solved
#: with the largest strictness margin, so the gain is well conditioned).
CERTIFICATE_SLACK = 1e-4


def gare_stabilizing(problem: GameProblem, gamma: float, *, rtol: float = 1e-9) -> np.ndarray | None:
    """Stabilizing solution P >= 0 of the game ARE at ``gamma``, or None when there is none.

    The Hamiltonian ``H = [[A, -G], [-M, -A']]`` with ``G = B R^-1 B' - gamma^-2 F F'`` must have
    no eigenvalue on the imaginary axis; its stable invariant subspace ``[X1; X2]`` (ordered
    real Schur form) must have X1 invertible; and ``P = X2 X1^-1`` must be symmetric and
    positive semidefinite.

    Parameters
    ----------
    problem : GameProblem
        Provides A, B, F, M, R (its own gamma is ignored).
    gamma : float
        Attenuation level.
    rtol : float
        Relative tolerance of the imaginary-axis, invertibility and definiteness tests.

    Returns
    -------
    ndarray or None
    """
    A, B, F, M, R = problem.A, problem.B, problem.F, problem.M, problem.R
    n = problem.n
    G = B @ np.linalg.solve(R, B.T) - F @ F.T / gamma**2
    H = np.block([[A, -G], [-M, -A.T]])
    scale = max(1.0, float(np.linalg.norm(H, 1)))
    eig = np.linalg.eigvals(H)
    if np.min(np.abs(eig.real)) <= rtol * scale:
        return None
    T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    if sdim != n:
        return None
    X1, X2 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(X1) > 1.0 / (rtol * 1e-3):
        return None
    P = np.linalg.solve(X1.T, X2.T).T
    if np.max(np.abs(P - P.T)) > 1e-6 * max(1.0, np.max(np.abs(P))):
        return None
    P = 0.5 * (P + P.T)
    w = np.linalg.eigvalsh(P)
    if w[0] < -rtol * max(1.0, abs(w[-1])):
        return None
    return P


def _bisect(feasible, lo: float, hi: float, rtol: float) -> float:
    """Smallest feasible value in (lo, hi]: ``feasible(hi)`` true, ``feasible(lo)`` false."""
    while hi - lo > rtol * hi:
        mid = math.sqrt(lo * hi) if lo > 0 and hi / lo > 4 else 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _bracket(feasible, start: float) -> tuple[float, float] | None:
    """Find lo < hi with feasible(hi) and not feasible(lo); None when feasible everywhere."""
    hi = start
    for _ in range(200):
        if feasible(hi):
            break
        hi *= 2.0
    else:
        raise SolverFailure("gamma bisection: no feasible gamma found up to 2^200 times the start")
    lo = hi / 2.0
    for _ in range(200):
        if not feasible(lo):
            return lo, hi
        hi, lo = lo, lo / 2.0
        if lo < 1e-300:
            break
    return None


def gamma_star_hamiltonian(problem: GameProblem, rtol: float = BISECTION_RTOL) -> float:
    """gamma* by bisection on the existence of a stabilizing GARE solution.

    Returns
    -------
    float
        The smallest gamma (to relative precision ``rtol``) with a stabilizing ``P >= 0``;
        0.0 when every gamma > 0 admits one (the disturbance cannot raise the cost).
    """
    feas = lambda g: gare_stabilizing(problem, g) is not None  # noqa: E731
    br = _bracket(feas, max(1e-3, float(problem.gamma)))
    if br is None:
        return 0.0
    return _bisect(feas, br[0], br[1], rtol)


def _lmi_blocks(problem: GameProblem, X, Y, g, cp):
    A, B, F = problem.A, problem.B, problem.F
    n, m, q = problem.n, problem.m, problem.q
    Mh = sqrtm_psd(problem.M)
    Rh = sqrtm_psd(problem.R)
    AXBY = A @ X + B @ Y
    blk = cp.bmat([
        [AXBY + AXBY.T, F, X @ Mh, Y.T @ Rh],
        [F.T, -g * np.eye(q), np.zeros((q, n)), np.zeros((q, m))],
        [Mh @ X, np.zeros((n, q)), -g * np.eye(n), np.zeros((n, m))],
        [Rh @ Y, np.zeros((m, q)), np.zeros((m, n)), -g * np.eye(m)],
    ])
    # symmetric by construction: average with the transpose (exact for this block pattern)
    return 0.5 * (blk + blk.T)


def gamma_star_sdp(problem: GameProblem, *, return_gain: bool = False):
    """gamma* from the bounded real lemma, as an SDP solved by Clarabel.

    Minimise gamma over X = X' >= 0, Y, subject to

        [[He(A X + B Y), F, X M^1/2, Y' R^1/2],
         [F', -gamma I, 0, 0],
         [M^1/2 X, 0, -gamma I, 0],
         [R^1/2 Y, 0, 0, -gamma I]]  <= 0,

    the closure of ``||T_zd||_inf < gamma`` for ``u = Y X^-1 x``. No strictness margin is
    imposed (a margin would shift the optimum); the certificate checks the result.

    Parameters
    ----------
    problem : GameProblem
    return_gain : bool
        Also return the gain ``K = Y X^-1`` of the optimum (possibly ill conditioned).

    Returns
    -------
    float, or (float, ndarray)

    Raises
    ------
    SolverFailure
        Clarabel did not reach an optimal status.
    """
    import cvxpy as cp

    n, m = problem.n, problem.m
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    g = cp.Variable(nonneg=True)
    lmi = _lmi_blocks(problem, X, Y, g, cp)
    prob = cp.Problem(cp.Minimize(g), [X >> 0, lmi << 0])
    try:
        with warnings.catch_warnings():
            # OPTIMAL_INACCURATE is accepted below and reported by the certificate check
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9, max_iter=500)
    except cp.error.SolverError as exc:
        raise SolverFailure(f"gamma* SDP: Clarabel failed ({exc}); inconclusive") from None
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or g.value is None:
        raise SolverFailure(f"gamma* SDP: Clarabel returned status {prob.status!r}; inconclusive")
    gam = float(g.value)
    if return_gain:
        K = np.linalg.lstsq(X.value.T, Y.value.T, rcond=None)[0].T
        return gam, K
    return gam


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, rtol: float = 1e-10) -> float:
    """H-infinity norm of ``C (sI - A)^-1 B`` (D = 0) by Hamiltonian bisection.

    Returns ``inf`` when A is not Hurwitz.
    """
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return math.inf
    n = A.shape[0]
    # lower bound from a frequency sweep (including 0 and the modal frequencies)
    w = np.unique(np.concatenate([[0.0], np.abs(np.linalg.eigvals(A).imag), np.logspace(-3, 3, 60)]))
    lo = max(float(np.linalg.svd(C @ np.linalg.solve(1j * wi * np.eye(n) - A, B), compute_uv=False)[0]) for wi in w)
    if lo == 0.0:
        return 0.0

    def has_imag(gam: float) -> bool:
        Hm = np.block([[A, B @ B.T / gam**2], [-C.T @ C, -A.T]])
        ev = np.linalg.eigvals(Hm)
        return bool(np.any(np.abs(ev.real) < 1e-9 * max(1.0, np.max(np.abs(ev)))))

    hi = lo * 2.0
    while has_imag(hi):
        lo, hi = hi, hi * 2.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if has_imag(mid):
            lo = mid
        else:
            hi = mid
    return hi


def gamma_star_certificate(problem: GameProblem, gamma_sdp: float, slack: float = CERTIFICATE_SLACK) -> tuple[float, np.ndarray]:
    """Closed-loop H-infinity norm achieved by an LMI gain at ``(1 + slack) gamma_sdp``.

    The LMI of :func:`gamma_star_sdp` is solved with gamma fixed at ``(1 + slack) gamma_sdp``
    and the largest strictness margin, so ``K = Y X^-1`` is well conditioned; the H-infinity
    norm of ``(A + B K, F, [M^1/2; R^1/2 K])`` is then an upper bound on gamma* that any reader
    can recompute from K.

    Returns
    -------
    (float, ndarray)
        The achieved norm and the gain K.
    """
    import cvxpy as cp

    n, m = problem.n, problem.m
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    t = cp.Variable()
    gam = (1.0 + slack) * gamma_sdp
    lmi = _lmi_blocks(problem, X, Y, gam, cp)
    k = lmi.shape[0]
    prob = cp.Problem(cp.Maximize(t), [X >> t * np.eye(n), lmi << -t * np.eye(k), t <= 1.0,
                                        cp.norm(X, "fro") <= 1e3])
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise SolverFailure(f"gamma* certificate SDP: Clarabel failed ({exc})") from None
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or X.value is None or t.value <= 0:
        raise SolverFailure(f"gamma* certificate SDP: status {prob.status!r}, margin {t.value}")
    K = np.linalg.solve(X.value.T, Y.value.T).T
    Acl = problem.A + problem.B @ K
    C = np.vstack([sqrtm_psd(problem.M), sqrtm_psd(problem.R) @ K])
    return hinf_norm(Acl, problem.F, C), K


def gamma_horizon(problem: GameProblem, rtol: float = 1e-8) -> float:
    """gamma_T: the smallest gamma without a conjugate point of (11) on [0, T].

    Returns
    -------
    float
        gamma_T (to relative precision ``rtol``); 0.0 when every gamma > 0 is free of
        conjugate points (for example F = 0).
    """
    feas = lambda g: conjugate_point(problem.with_(gamma=g, check_assumption=False)) is None  # noqa: E731
    br = _bracket(feas, max(1e-3, float(problem.gamma)))
    if br is None:
        return 0.0
    return _bisect(feas, br[0], br[1], rtol)


@dataclass(frozen=True)
class GammaBounds:
    """gamma of the scenario against gamma* (three ways) and gamma_T.

    Attributes
    ----------
    gamma : float
        The scenario's gamma.
    gamma_star : float
        SDP value.
    gamma_star_hamiltonian : float
        Bisection value.
    gamma_star_certificate : float
        H-infinity norm achieved by the certificate gain.
    gamma_T : float
        Finite-horizon threshold on [0, T].
    horizon : float
    escape_time : float or None
        Forward time of the conjugate point at the scenario's gamma, if any.
    """

    gamma: float
    gamma_star: float
    gamma_star_hamiltonian: float
    gamma_star_certificate: float
    gamma_T: float
    horizon: float
    escape_time: float | None

    @property
    def saddle_point_exists(self) -> bool:
        """True when P of (11) exists on all of [0, T] at the scenario's gamma."""
        return self.escape_time is None

    @property
    def sdp_vs_hamiltonian(self) -> float:
        """Relative difference of the two gamma* computations."""
        ref = max(self.gamma_star_hamiltonian, 1e-300)
        return abs(self.gamma_star - self.gamma_star_hamiltonian) / ref

    def as_dict(self) -> dict:
        """The JSON object of ``rrtqx-verify gamma``."""
        return {
            "gamma": self.gamma,
            "gamma_star": self.gamma_star,
            "gamma_star_hamiltonian": self.gamma_star_hamiltonian,
            "gamma_star_certificate": self.gamma_star_certificate,
            "gamma_T": self.gamma_T,
            "horizon": self.horizon,
            "saddle_point_exists": self.saddle_point_exists,
            "escape_time": self.escape_time,
        }


def gamma_bounds(problem: GameProblem) -> GammaBounds:
    """All gamma bounds of a game (see the module docstring)."""
    g_sdp = gamma_star_sdp(problem)
    g_ham = gamma_star_hamiltonian(problem)
    g_cert, _ = gamma_star_certificate(problem, g_sdp) if g_sdp > 0 else (0.0, None)
    return GammaBounds(
        gamma=problem.gamma,
        gamma_star=g_sdp,
        gamma_star_hamiltonian=g_ham,
        gamma_star_certificate=g_cert,
        gamma_T=gamma_horizon(problem),
        horizon=problem.T,
        escape_time=conjugate_point(problem),
    )
