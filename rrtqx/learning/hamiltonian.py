"""The consistent learner's critic: the integral Hamiltonian of (15), learned from the replay buffer.

**The identity.** Along any trajectory of (1), whatever input u is applied and whatever
disturbance d acts, every quadratic form ``1/2 x'Ex`` (E symmetric) changes over a window
[t_a, t_b] as

    1/2 x'Ex |_{t_a}^{t_b} = int 1/2 x'(EA + A'E)x + x'(EB)u + x'(EF)d dt,

the integral form of the Hamiltonian (15) without its cost terms. The three matrices
``H(E) = EA + A'E``, ``G_u(E) = EB`` and ``G_d(E) = EF`` are exactly the blocks the paper's
Q-function kernel (20) needs (``Q_xu = PB``, ``Q_xd = PF``, and ``Q_xx`` through ``PA + A'P``), and
they are *linear* in E. Each window of measured data gives one linear equation in
``theta(E) = [vech H(E); vec G_u(E); vec G_d(E)]`` with the regressor

    phi_w = [1/2 int phi(x) dt ;  int x (x) u dt ;  int x (x) d dt],

the same for every E, and the left-hand side ``1/2 [phi(x_b) - phi(x_a)] . vech(E)``
(``phi`` the doubled quadratic features of :class:`~rrtqx.learning.basis.QuadraticFeatures`,
``vec`` row-major: ``G[i, j]`` multiplies ``x_i u_j``). Least squares over all windows therefore
learns the whole linear map ``vech(E) -> theta(E)`` at once, from the normal equations

    G = sum_w c_w phi_w phi_w',   Hs = sum_w c_w phi_w dphi_w',   theta(E) = G^-1 Hs vech(E),

which are all the replay buffer has to keep (its sufficient statistics: constant memory, and
data of every horizon and every BVP pool into them). The row weight ``c_w = 1 / int_w |x|^2 dt``
makes every window count alike whatever the scale of the state (the normalisation of (35)); it
keeps an unstable first horizon from dominating the fit.

**The critic.** With the learned map, the game Riccati equation (11) is

    -dP/dt = H(P) + M + gamma^-2 G_d(P) G_d(P)' - G_u(P) R^-1 G_u(P)',   P(T) = P_T,

integrated backward over [0, T] (a compiled Dormand-Prince 5(4); scipy's LSODA, which switches to a
stiff method, when the learned closed loop is too fast for an explicit one), and the saddle-point gains follow as
``K(t) = R^-1 G_u(P(t))'`` (u = -K x, (12), (21)) and ``L(t) = gamma^-2 G_d(P(t))'`` (d = L x, (13),
(22)). The fixed point is the truth whatever the data, since the identity holds exactly for the
true (A, B, F): the critic is consistent. No A, B or F is ever formed; only the map, learned from
measurements, and the user's M, R, gamma, P(T), T enter.

**Quadrature.** Inputs are held over a sample (zero-order hold), so ``int x (x) u`` and
``int x (x) d`` use the step's mean state ``(x_k + x_{k+1})/2``, and ``int phi(x)`` uses ``phi`` of
that mean: a bias of order ``(omega dt)^2`` (measured below 4e-3 on the gains at dt = 0.01 over
random games, below 2e-5 at dt = 1e-3).

**Identifiability.** The columns of the weighted regressor are scaled to unit norm; for each
group of columns (``P``: the ``x (x) x`` block, which identifies H; ``K``: ``x (x) u``, which
identifies G_u and so the control gain; ``L``: ``x (x) d``, the disturbance gain) the Schur
complement of the scaled normal matrix on that group measures what the data say about it once
the other groups are fitted. Its rank, its condition number and its smallest eigenvalue's root
(the *smallest scaled singular value* ``s``, in [0, 1]) are reported, with the predicted relative
error ``epsilon = rho / s`` (``rho`` the weighted residual relative to the weighted left-hand
side, floored at ``RESIDUAL_FLOOR``, the cancellation level of the normal equations). A group is
identifiable when its Schur complement has full numerical rank
(``s > RANK_TOL``) and ``epsilon <= IDENTIFIABLE_ERROR``. The learner needs P and K; when L is
not identifiable (no measured disturbance, or one that does not vary independently of the
state) its columns are dropped, G_d is taken as 0 and the critic solves the game without the
disturbance term: the output says so (``identifiable: false`` with the reason) and the control
gain is then not the saddle point's.

References
----------
The data-matrix form of off-policy integral reinforcement learning: Y. Jiang and Z.-P. Jiang,
"Computational adaptive optimal control for continuous-time linear systems with completely
unknown dynamics", Automatica 48(10), 2012; its value-iteration form, T. Bian and Z.-P. Jiang,
"Value iteration and adaptive dynamic programming for data-driven adaptive optimal control
design", Automatica 71, 2016. Here the same identity drives the finite-horizon game's Riccati
differential equation (11) directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.special import stdtrit

from rrtqx.learning import _riccati_kernel as _rk
from rrtqx.learning.basis import QuadraticFeatures

__all__ = ["RegressionLayout", "CriticSolution", "solve_critic", "group_diagnostics", "GROUPS",
           "RANK_TOL", "IDENTIFIABLE_ERROR", "ESTIMATORS", "jackknife_errors"]

#: The critic's estimators: instrumental variables with the intercept (default), least squares with it.
ESTIMATORS = ("iv", "ls")

GROUPS = ("P", "K", "L")

#: Smallest scaled singular value of a group counted as numerical rank (eigenvalue 1e-13 of the
#: unit-diagonal normal matrix, about the rounding floor of a Gram matrix in double precision).
RANK_TOL = np.sqrt(1e-13)
#: Largest predicted relative error at which a group still counts as identified.
IDENTIFIABLE_ERROR = 0.1
#: Evaluations of the learned Riccati ODE's right-hand side after which its integration is given up
#: (a learned map that noise made wild can be so stiff that LSODA crawls; learned maps of exact data
#: take a few hundred).
MAX_RHS_CALLS = 20000
#: With the jackknife's group errors above this, the control gain's own error is jackknifed through
#: the Riccati ODE (11) (a few more integrations; on exact data the group errors stay below it).
JACKKNIFE_GAIN_FROM = 1e-3
#: |P| beyond this multiple of the problem's scale means the learned Riccati ODE escapes.
ESCAPE_FACTOR = 1e10
#: Relative and (times the problem's scale) absolute tolerances of the learned Riccati ODE's integration.
RTOL, ATOL = 1e-9, 1e-12
#: The relative residual is computed from the normal equations (``tr Y - 2 tr L'Hs + tr L'GL``), which
#: cancels to about this level in double precision; a smaller residual is reported as this floor.
RESIDUAL_FLOOR = 1e-8
#: A fit's relative residual above which the data count as measured with noise (a condition of
#: ``CriticSolution.noise_limited``): exact data leave only the quadrature's misfit, measured at 2.6e-7 to
#: 8.2e-4 at the early solves that failed (20 random games, dt = 1e-3, and paper-vi-b-game); noise of 0.1 % of the state's RMS
#: left 6.9e-3 to 5.1e-2, and rover-di-game at noise std 0.002 0.34 (one exact game of 20, random-9, passed it
#: at an early solve; its probe was raised and it learned as before, 7.4e-5).
NOISE_RESIDUAL = 3e-3
#: The measured state's second-difference energy ratio (lag 2 to lag 1) below which its residual counts as
#: noise's (the other condition of ``CriticSolution.noise_limited``). A smooth signal gives 16, a kink (an
#: input that jumps) 6, white measurement noise 1; with smooth data and white noise mixed, the ratio is
#: ``16 - 15 nu`` for the noise's share nu of the lag-1 energy, so 3 means nu > 0.87. The quadrature's
#: misfit grows as dt^2 with the signal's smoothness, so at dt = 0.01 the residual alone took exact data for
#: noisy (the rule is data-only: no model enters it).
SMOOTH_RATIO = 3.0


@dataclass(frozen=True)
class RegressionLayout:
    """Column layout of the regressor: ``[x (x) x (nP) | x (x) u (n m) | x (x) d (n q)]``."""

    n: int
    m: int
    q: int

    @property
    def nP(self) -> int:
        """Number of distinct entries of a symmetric n x n matrix."""
        return self.n * (self.n + 1) // 2

    @property
    def p(self) -> int:
        """Number of columns."""
        return self.nP + self.n * self.m + self.n * self.q

    def group(self, name: str) -> np.ndarray:
        """Column indices of a group (``"P"``, ``"K"`` or ``"L"``)."""
        nP, nm = self.nP, self.n * self.m
        return {"P": np.arange(nP), "K": np.arange(nP, nP + nm), "L": np.arange(nP + nm, self.p)}[name]


@dataclass
class CriticSolution:
    """What one solve of the critic produced.

    Attributes
    ----------
    ok : bool
        A critic was learned (P and K identified and the learned Riccati ODE integrated over [0, T]).
    reason : str
        Why not, when ``ok`` is false ("" otherwise).
    Lmap : ndarray (p, nP) or None
        The learned map ``vech(E) -> theta(E)``.
    groups : dict
        Per group (``P``, ``K``, ``L``): ``columns``, ``rank``, ``condition``, ``min_scaled_sv``,
        ``predicted_error``, ``identifiable`` and ``reason``.
    residual : float
        Weighted residual of the fit relative to the weighted left-hand side.
    rows : int
        Windows in the replay buffer.
    nodes : ndarray
        Times at which ``P``, ``K`` and ``L`` are tabulated.
    P, K, L : ndarray
        ``P(t)``, ``K(t)`` (m x n) and ``L(t)`` (q x n) at the nodes.
    dense : callable or None
        ``dense(t)`` gives ``vech(P(t))`` at any t in [0, T].
    escape_time : float or None
        Where the learned Riccati ODE escaped, if it did.
    noise_limited : bool
        The solve failed on measurement noise alone: full rank, the jackknife's error bound too large,
        and a relative residual above ``NOISE_RESIDUAL`` (more data, or a larger probe, is what helps),
        with a ``difference_ratio`` below ``SMOOTH_RATIO`` when one was given.
    difference_ratio : float or None
        The measured state's second-difference energy ratio (lag 2 to lag 1) the solve was given.
    """

    ok: bool
    reason: str = ""
    Lmap: np.ndarray | None = None
    groups: dict = field(default_factory=dict)
    residual: float | None = None
    rows: int = 0
    nodes: np.ndarray | None = None
    P: np.ndarray | None = None
    K: np.ndarray | None = None
    L: np.ndarray | None = None
    dense: Any = None
    escape_time: float | None = None
    gain_error_bound: float | None = None
    dropped: tuple = ()
    quadrature_bias: float = 0.0
    noise_limited: bool = False
    difference_ratio: float | None = None

    def summary(self) -> dict:
        """JSON-ready diagnostics (no arrays)."""
        return {"solved": self.ok, "reason": self.reason or None, "rows": int(self.rows),
                "residual": self.residual, "groups": self.groups, "escape_time": self.escape_time,
                "gain_error_bound": self.gain_error_bound, "quadrature_bias": self.quadrature_bias,
                "dropped": list(self.dropped), "noise_limited": self.noise_limited,
                "difference_ratio": self.difference_ratio}


def _schur_spectrum(Gs: np.ndarray, idx: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Eigenvalues of the Schur complement of ``Gs`` on ``idx`` (the other columns fitted first)."""
    S = Gs[np.ix_(idx, idx)]
    if others.size:
        Go = Gs[np.ix_(others, others)]
        w, V = np.linalg.eigh(Go)
        keep = w > RANK_TOL**2 * max(w[-1], 1e-300)
        X = Gs[np.ix_(idx, others)] @ V[:, keep]
        S = S - (X / w[keep]) @ X.T
    return np.linalg.eigvalsh(0.5 * (S + S.T))


def group_diagnostics(Gs: np.ndarray, layout: RegressionLayout, residual: float,
                      active: np.ndarray | None = None, jackknife: dict | None = None) -> dict:
    """Rank, condition number, smallest scaled singular value and predicted error of each group.

    Parameters
    ----------
    Gs : ndarray (p, p)
        The normal matrix with unit diagonal (zero rows/columns where a column is empty).
    layout : RegressionLayout
        Column groups.
    residual : float
        Relative weighted residual of the fit (``rho``).
    active : ndarray of bool, optional
        Columns taking part in the fit (default: the non-empty ones).
    jackknife : dict, optional
        Per group, the jackknife's 95 % relative error (:func:`jackknife_errors`); with it the
        predicted error is that plus the cancellation floor ``RESIDUAL_FLOOR / s``, without it the
        worst case ``rho / s``.
    """
    if active is None:  # Gs has the layout's columns, and the intercept when the regressor has one
        active = np.diag(Gs) > 0
    out = {}
    for g in GROUPS:
        idx = layout.group(g)
        entry = {"columns": int(idx.size), "rank": 0, "condition": None, "min_scaled_sv": 0.0,
                 "predicted_error": None, "identifiable": False, "reason": ""}
        if idx.size == 0:
            entry.update(identifiable=True, reason="no columns")
            out[g] = entry
            continue
        if not np.all(np.diag(Gs)[idx] > 0):
            entry["reason"] = "some of its regressor columns are identically zero"
            out[g] = entry
            continue
        rest = np.array(active, dtype=bool)
        rest[idx] = False
        others = np.flatnonzero(rest)  # the active columns outside the group, in order
        ev = _schur_spectrum(Gs, idx, others)
        ev = np.maximum(ev, 0.0)
        smin = float(np.sqrt(ev[0]))
        rank = int(np.sum(np.sqrt(ev) > RANK_TOL))
        entry.update(rank=rank, min_scaled_sv=smin,
                     condition=float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0 else None)
        if rank < idx.size:
            entry["reason"] = (f"the regression has rank {rank} of {idx.size} in this group "
                               f"(smallest scaled singular value {smin:.2g} <= {RANK_TOL:.2g})")
        else:
            jk = (jackknife or {}).get(g)
            err = (jk + RESIDUAL_FLOOR / smin) if jk is not None else (residual / smin if residual is not None else None)
            entry["predicted_error"] = err
            if err is not None and err > IDENTIFIABLE_ERROR:
                entry["reason"] = f"predicted relative error {err:.2g} > {IDENTIFIABLE_ERROR:g}"
            else:
                entry["identifiable"] = True
        out[g] = entry
    return out


def _mask(size: int, cols: np.ndarray) -> np.ndarray:
    """The boolean mask of ``cols`` among ``size`` columns."""
    out = np.zeros(size, dtype=bool)
    out[cols] = True
    return out


def _fit(G: np.ndarray, Hs: np.ndarray, Y: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares map on the columns ``cols`` (others zero) and its relative residual."""
    p, nP = Hs.shape
    Lmap = np.zeros((p, nP))
    if cols.size:
        d = np.sqrt(np.diag(G)[cols])
        Gs = G[np.ix_(cols, cols)] / np.outer(d, d)
        w, V = np.linalg.eigh(Gs)
        keep = w > RANK_TOL**2 * max(w[-1], 1e-300)
        rhs = Hs[cols] / d[:, None]
        sol = V[:, keep] @ ((V[:, keep].T @ rhs) / w[keep, None])
        Lmap[cols] = sol / d[:, None]
    return Lmap, _relative_residual(G, Hs, Y, Lmap)


def _fit_iv(G: np.ndarray, Hs: np.ndarray, Y: np.ndarray, Z: np.ndarray, Hz: np.ndarray,
            cols: np.ndarray) -> tuple[np.ndarray, float]:
    """Instrumental-variable map on the columns ``cols``: ``(Z'F) theta = Z' dphi`` (scaled like :func:`_fit`),
    and its relative residual over the least-squares sums ``G``, ``Hs``, ``Y``."""
    p, nP = Hs.shape
    Lmap = np.zeros((p, nP))
    if cols.size:
        d = np.sqrt(np.diag(G)[cols])
        A = Z[np.ix_(cols, cols)] / np.outer(d, d)
        U, sv, Vt = np.linalg.svd(A)
        keep = sv > RANK_TOL**2 * max(sv[0], 1e-300)
        rhs = Hz[cols] / d[:, None]
        sol = Vt[keep].T @ ((U[:, keep].T @ rhs) / sv[keep, None])
        Lmap[cols] = sol / d[:, None]
    return Lmap, _relative_residual(G, Hs, Y, Lmap)


def jackknife_errors(blocks, cols: np.ndarray, layout: RegressionLayout, fit) -> dict:
    """Delete-one-block jackknife of the map: per group, the 95 % relative error of its rows.

    ``blocks`` is ``(Gb, Hb, Yb)``, the least-squares sums of each block of windows (J, ...);
    ``fit(G, Hs, Y, cols)`` the estimator. With J' non-empty blocks, the map is fitted J' times
    without one block; the jackknife variance ``(J'-1)/J' sum |theta_(j) - mean|^2`` of a group's rows,
    times Student's t quantile (97.5 %, J'-1 degrees of freedom), relative to the full fit's rows, is
    the group's error (Efron and Stein 1981; blocks of consecutive windows keep the noise's
    correlations inside a block, Kunsch 1989). Empty dict when fewer than 3 blocks hold data.
    """
    Gb, Hb, Yb = blocks
    full = [a_.sum(axis=0) for a_ in (Gb, Hb, Yb)]
    used = _usable_blocks(blocks, full, cols)
    if len(used) < 3:
        return {}
    theta, _ = fit(*full, cols)
    loo = np.array([fit(full[0] - Gb[j], full[1] - Hb[j], full[2] - Yb[j], cols)[0] for j in used])
    J = len(used)
    q = _student_975(J - 1)
    out = {}
    for g in GROUPS:
        idx = layout.group(g)
        if idx.size == 0:
            continue
        dev = loo[:, idx] - loo[:, idx].mean(axis=0)
        var = (J - 1) / J * float(np.sum(dev**2))
        scale = float(np.linalg.norm(theta[idx]))
        out[g] = q * np.sqrt(var) / scale if scale > 0 else None
    return out


def _student_975(dof: int) -> float:
    """Student's t quantile at 97.5 % (``scipy.special.stdtrit``: the same as ``scipy.stats.t.ppf``
    without importing scipy.stats, about a second at a process's first solve)."""
    return float(stdtrit(dof, 0.975))


def _usable_blocks(blocks, full, cols: np.ndarray) -> list[int]:
    """Blocks that hold data and whose removal leaves every fitted column some data (a block that holds
    all of a column's data cannot be left out: the fit without it has nothing to say about that column)."""
    Gb, _, Yb = blocks
    dg = np.diag(full[0])[cols]
    return [j for j in range(Gb.shape[0]) if np.trace(Yb[j]) > 0
            and np.all(dg - np.diag(Gb[j])[cols] > 1e-12 * np.maximum(dg, 1e-300))]


def _relative_residual(G, Hs, Y, Lmap) -> float | None:
    """``sqrt(sum c |dphi - theta' phi|^2 / sum c |dphi|^2)`` from the sums, floored at ``RESIDUAL_FLOOR``."""
    trY = float(np.trace(Y))
    res2 = trY - 2.0 * float(np.sum(Lmap * Hs)) + float(np.sum(Lmap * (G @ Lmap)))
    return max(float(np.sqrt(max(res2, 0.0) / trY)), RESIDUAL_FLOOR) if trY > 0 else None


class _TooStiff(Exception):
    """The learned Riccati ODE needed more than ``MAX_RHS_CALLS`` evaluations."""


def _unvech(v: np.ndarray, feat: QuadraticFeatures, n: int) -> np.ndarray:
    P = np.zeros(v.shape[:-1] + (n, n))
    P[..., feat.i, feat.j] = v
    P[..., feat.j, feat.i] = v
    return P


class _Dense:
    """The learned ODE's solution P(t) in upper-triangle coordinates between its accepted steps (the cubic
    Hermite interpolant with the Dormand-Prince pair's fourth-order correction,
    :func:`rrtqx.learning._riccati_kernel.interpolate`); ``dense(t)`` is (nP,) at a scalar
    t and (nP, len(t)) at an array, as a dense output of scipy's."""

    def __init__(self, T: float, taus: np.ndarray, vs: np.ndarray, fs: np.ndarray, cs: np.ndarray):
        self.T, self.taus, self.vs, self.fs, self.cs = T, taus, vs, fs, cs

    def table(self, t) -> np.ndarray:
        tau = self.T - np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((tau.size, self.vs.shape[1]))
        _rk.interpolate(self.taus, self.vs, self.fs, self.cs, self.taus.size, np.ascontiguousarray(tau.ravel()), out)
        return out

    def __call__(self, t):
        V = self.table(t)
        return V[0] if np.ndim(t) == 0 else V.T


def _lsoda(rhs, v0, T: float, scale: float):
    """(11) by scipy's LSODA (stiff learned closed loops): (dense, None), (None, escape time) or (None, None)."""
    def escape(_tau, v):
        big = float(np.max(np.abs(v)))
        return ESCAPE_FACTOR * scale - big if np.isfinite(big) else -1.0

    escape.terminal = True
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            sol = solve_ivp(rhs, (0.0, T), v0, method="LSODA", dense_output=True, events=escape,
                            rtol=RTOL, atol=ATOL * scale)
    except (ValueError, _TooStiff):  # a non-finite P met the event's root finder, or the learned ODE is so
        return None, None  # stiff that LSODA crawls: either way (11) is not integrated
    if sol.status == 1 or (sol.status == 0 and sol.t[-1] < T * (1 - 1e-12)):
        tau = float(sol.t_events[0][0]) if sol.t_events and len(sol.t_events[0]) else float(sol.t[-1])
        return None, T - tau
    if sol.status < 0:
        return None, None
    return (lambda t: sol.sol(T - np.asarray(t, dtype=float))), None


def _integrate(Lmap: np.ndarray, layout: RegressionLayout, feat: QuadraticFeatures, M, R, gamma2: float,
               P_T, T: float, nodes: np.ndarray):
    """The learned Riccati ODE (11) backward from P_T; returns (P, K, L at nodes, dense, escape).

    Compiled Dormand-Prince 5(4) (:mod:`rrtqx.learning._riccati_kernel`) at relative tolerance ``RTOL``;
    a learned loop so stiff that it needs more than ``MAX_RHS_CALLS`` evaluations there, or a step that
    fails, goes to scipy's LSODA (which switches to a stiff method) with the same tolerances and budget.
    """
    n, m, q, nP = layout.n, layout.m, layout.q, layout.nP
    R_inv = np.ascontiguousarray(np.linalg.inv(R))
    iu, ju = feat.i, feat.j
    Lx, Lu, Ld = (np.ascontiguousarray(a_) for a_ in (Lmap[:nP], Lmap[nP:nP + n * m], Lmap[nP + n * m:]))
    scale = float(np.linalg.norm(P_T) + np.linalg.norm(M) * T + 1.0)
    M_v = np.ascontiguousarray(np.asarray(M, float)[iu, ju])
    v0 = np.ascontiguousarray(np.asarray(P_T, float)[iu, ju])
    consts = (Lx, Lu, Ld, M_v, R_inv, 1.0 / gamma2, iu, ju)
    with np.errstate(over="ignore", invalid="ignore"):
        status, taus, vs, fs, cs, steps, tau_esc, _ = _rk.dopri_backward(
            v0, float(T), RTOL, ATOL * scale, ESCAPE_FACTOR * scale, MAX_RHS_CALLS, *consts)
    if status == _rk.ESCAPE:
        return None, None, None, None, T - float(tau_esc)
    if status == _rk.DONE:
        dense = _Dense(float(T), taus[:steps].copy(), vs[:steps].copy(), fs[:steps].copy(), cs[:steps].copy())
        V = dense.table(nodes)
    else:
        dense, esc = _lsoda(_counted_rhs(consts), v0, float(T), scale)
        if dense is None:
            return None, None, None, None, esc
        V = np.atleast_2d(dense(nodes).T)
    P = _unvech(V, feat, n)
    Gu = (V @ Lu.T).reshape(len(V), n, m)
    Gd = (V @ Ld.T).reshape(len(V), n, q)
    K = np.einsum("ij,snj->sin", R_inv, Gu)
    L = np.swapaxes(Gd, 1, 2) / gamma2
    return P, K, L, dense, None


def _counted_rhs(consts):
    """The compiled right-hand side for scipy, raising :class:`_TooStiff` after ``MAX_RHS_CALLS`` calls."""
    calls = [0]

    def rhs(_tau, v):
        calls[0] += 1
        if calls[0] > MAX_RHS_CALLS:
            raise _TooStiff
        out = np.empty(v.shape[0])
        _rk.learned_rhs(np.ascontiguousarray(v, dtype=float), *consts, out)
        return out

    return rhs


def solve_critic(G: np.ndarray, Hs: np.ndarray, Y: np.ndarray, rows: int, layout: RegressionLayout,
                 M, R, gamma: float, P_T, T: float, nodes: np.ndarray, iv=None, blocks=None,
                 dt: float | None = None, difference_ratio: float | None = None) -> CriticSolution:
    """Learn the Hamiltonian map from the normal equations and integrate the learned game (11).

    Parameters
    ----------
    G, Hs, Y : ndarray
        ``sum c phi phi'`` (p, p), ``sum c phi dphi'`` (p, nP), ``sum c dphi dphi'`` (nP, nP); with
        ``p + 1`` rows, the last column of the regressor is the window length (the intercept).
    rows : int
        Number of windows behind them.
    layout : RegressionLayout
        Dimensions.
    M, R, gamma, P_T, T
        The user's cost (3).
    nodes : ndarray
        Times at which to tabulate P, K, L.
    iv : (Z, Hz), optional
        The instrumental-variable sums ``sum c z phi'`` and ``sum c z dphi'`` (same shapes as G and Hs):
        the map is their solution; None: least squares (with the intercept, when G has it).
    blocks : (Gb, Hb, Yb), optional
        The least-squares sums per block of windows. With them and an intercept, the fit is first the
        exact-data one (no intercept, worst-case errors ``rho / s``); only when that fails on its error
        bound alone (full rank, ``rho / s > IDENTIFIABLE_ERROR``: the residual of noisy data) is the map
        refitted with the intercept, and the predicted errors come from the jackknife
        (:func:`jackknife_errors`), which sees the noise.
    dt : float, optional
        The sampling step: the control gain's error bound (``gain_error_bound``) then also carries the
        quadrature's bias bound :func:`quadrature_bias` (which no residual shows), with exact data as with
        noisy (without it, 3 of 50 random games' exact-data bounds fell short of the true error, by
        factors 1.2, 1.1 and 6: ``benchmarks/learner_noise.py``).
    difference_ratio : float, optional
        The measured state's second-difference energy ratio, lag 2 to lag 1
        (:func:`rrtqx.learning._consistent_kernel.difference_ratio`): a failed solve counts as
        ``noise_limited`` only when it is below ``SMOOTH_RATIO`` (None: the residual alone decides).

    Returns
    -------
    CriticSolution
    """
    p = layout.p
    if G.shape[0] == p + 1 and blocks is not None:
        first = _solve(G[:p, :p], Hs[:p], Y, rows, layout, M, R, gamma, P_T, T, nodes,
                       None if iv is None else (iv[0][:p, :p], iv[1][:p]), None, dt, difference_ratio)
        if first.ok or not _noise_limited(first):
            return first
    return _solve(G, Hs, Y, rows, layout, M, R, gamma, P_T, T, nodes, iv, blocks, dt, difference_ratio)


def _noise_limited(sol: CriticSolution) -> bool:
    """The least-squares fit without intercept failed only on its worst-case error bound: P and K have full
    rank but ``rho / s`` exceeds ``IDENTIFIABLE_ERROR`` (what measurement noise does to the residual)."""
    g = sol.groups
    if not g or sol.escape_time is not None or sol.Lmap is not None:
        return False
    full = all(g[k]["rank"] == g[k]["columns"] for k in ("P", "K"))
    return full and any(g[k]["reason"].startswith("predicted relative error") for k in ("P", "K"))


def _noisy_residual(rel: float | None, ratio: float | None) -> bool:
    """A residual that measurement noise explains: above ``NOISE_RESIDUAL``, and (when measured) a
    second-difference ratio below ``SMOOTH_RATIO`` (the quadrature's misfit of smooth data leaves it near 16)."""
    return rel is not None and rel > NOISE_RESIDUAL and (ratio is None or ratio < SMOOTH_RATIO)


def _solve(G, Hs, Y, rows, layout, M, R, gamma, P_T, T, nodes, iv, blocks, dt, ratio) -> CriticSolution:
    """:func:`solve_critic` on the sums as given (see there)."""
    G, Hs, Y = (np.asarray(a_, float) for a_ in (G, Hs, Y))
    out = CriticSolution(ok=False, rows=int(rows), nodes=nodes, difference_ratio=ratio)
    if rows == 0:
        out.reason = "the replay buffer is empty"
        return out
    arrays = (G, Hs, Y) + (tuple(np.asarray(a_, float) for a_ in iv) if iv is not None else ())
    if not all(np.all(np.isfinite(a_)) for a_ in arrays):
        out.reason = "the replay buffer holds non-finite data"
        return out
    fit = _fit if iv is None else (lambda G_, H_, Y_, c_: _fit_iv(G_, H_, Y_, arrays[3], arrays[4], c_))
    pe = G.shape[0]
    diag = np.diag(G).copy()
    nonempty = diag > 1e-300 * max(1.0, float(np.max(diag)))
    cols = np.arange(pe)[nonempty]
    Lmap, rel = fit(G, Hs, Y, cols)
    d = np.where(nonempty, np.sqrt(np.where(nonempty, diag, 1.0)), 1.0)
    Gs = np.where(np.outer(nonempty, nonempty), G / np.outer(d, d), 0.0)
    jk = jackknife_errors(blocks, cols, layout, fit) if blocks is not None else None
    groups = group_diagnostics(Gs, layout, rel, active=nonempty, jackknife=jk)
    structural = groups["L"]["rank"] < groups["L"]["columns"] or not groups["L"]["columns"] \
        or "zero" in groups["L"]["reason"]
    if not groups["L"]["identifiable"] and layout.q > 0 and (structural or jk is None):
        Lidx = layout.group("L")
        groups["L"]["reason"] = _disturbance_reason(groups["L"]["reason"], nonempty[Lidx], Gs[np.ix_(Lidx, Lidx)],
                                                    layout)
        cols = cols[(cols < Lidx[0]) | (cols > Lidx[-1])]  # the group's columns are one range
        out.dropped = ("L",)
        Lmap, rel = fit(G, Hs, Y, cols)
        Gs2 = Gs.copy()
        Gs2[:, Lidx] = 0.0
        Gs2[Lidx, :] = 0.0
        keep_L = groups["L"]
        if jk is not None:
            jk = jackknife_errors(blocks, cols, layout, fit)
        groups = group_diagnostics(Gs2, layout, rel, active=_mask(pe, cols), jackknife=jk)
        groups["L"] = keep_L
    out.groups, out.residual = groups, rel
    noisy = jk is not None  # the predicted errors see the noise: the gain's own error decides
    missing = [g for g in ("P", "K") if not groups[g]["identifiable"]
               and (not noisy or groups[g]["rank"] < groups[g]["columns"] or groups[g]["predicted_error"] is None
                    or groups[g]["predicted_error"] > 1.0)]
    if missing:
        what = {"P": "the state has not explored every quadratic direction (P)",
                "K": "the applied input has not varied independently of the state (K)"}
        out.reason = "; ".join(f"{what[g]}: {groups[g]['reason']}" for g in missing)
        out.noise_limited = noisy and _noisy_residual(rel, ratio) and all(
            groups[g]["rank"] == groups[g]["columns"] for g in missing)
        return out
    Lmap = Lmap[:layout.p]  # the fit of the columns kept; the intercept's row absorbed the noise's offset; the game does not use it
    feat = QuadraticFeatures(layout.n, "features")
    args = (layout, feat, np.asarray(M, float), np.asarray(R, float), float(gamma) ** 2, np.asarray(P_T, float),
            float(T), nodes)
    P, K, L, dense, esc = _integrate(Lmap, *args)
    out.Lmap = Lmap
    if P is None:
        out.escape_time = esc
        out.reason = (f"the learned game Riccati ODE (11) escapes at t = {esc:.4g} s: the learned game has no "
                      f"saddle point on [0, {T:g}] at gamma = {gamma:g}" if esc is not None
                      else "the learned game Riccati ODE (11) could not be integrated")
        return out
    bias = quadrature_bias(Lmap, layout, K, dt) if dt is not None else 0.0
    out.quadrature_bias = bias
    group_bound = max(groups[g]["predicted_error"] for g in ("P", "K"))
    bound = group_bound + bias
    if noisy and group_bound > JACKKNIFE_GAIN_FROM:
        bound = _jackknife_gain(blocks, cols, layout, fit, K, args) + bias
    out.gain_error_bound = float(bound)
    # exact data: the groups' identifiability decided above; the quadrature's bias bound is reported, not gated
    # (it is a worst case: random-4 at dt = 0.01 learned to 4.6e-6 with a bias bound of 3.99)
    if noisy and bound > IDENTIFIABLE_ERROR:
        out.noise_limited = _noisy_residual(rel, ratio)
        out.reason = (f"the learned control gain's predicted relative error {bound:.2g} > {IDENTIFIABLE_ERROR:g} "
                      f"(jackknife over blocks of windows, with the quadrature's bias): the data are too noisy or "
                      f"too few for this gain")
        return out
    out.ok, out.P, out.K, out.L, out.dense = True, P, K, L, dense
    return out


def _jackknife_gain(blocks, cols, layout, fit, K, args) -> float:
    """The control gain's 95 % relative error over the horizon, by the delete-one-block jackknife.

    Each block's leave-one-out map goes through the learned Riccati ODE (11) like the full one; a
    leave-one-out map whose ODE escapes makes the error infinite (the data do not pin the game down).
    """
    Gb, Hb, Yb = blocks
    full = [a_.sum(axis=0) for a_ in (Gb, Hb, Yb)]
    used = _usable_blocks(blocks, full, cols)
    if len(used) < 3:
        return float("inf")
    Ks = []
    for j in used:
        Lj, _ = fit(full[0] - Gb[j], full[1] - Hb[j], full[2] - Yb[j], cols)
        Kj = _integrate(Lj[:layout.p], *args)[1]
        if Kj is None:
            return float("inf")
        Ks.append(Kj)
    Ks = np.array(Ks)
    J = len(used)
    dev = Ks - Ks.mean(axis=0)
    var = (J - 1) / J * np.sum(dev**2, axis=0)  # (nodes, m, n)
    spread = float(np.max(np.sqrt(np.sum(var, axis=(1, 2)))))
    scale = float(np.max(np.linalg.norm(K, axis=(1, 2))))
    return _student_975(J - 1) * spread / scale if scale > 0 else float("inf")


def quadrature_bias(Lmap: np.ndarray, layout: RegressionLayout, K: np.ndarray, dt: float) -> float:
    """A bound of the relative bias the sample-mean quadrature leaves in the map: ``(omega dt)^2 / 4``.

    A window's integrals use each step's mean state, which is exact to ``O((omega dt)^2)`` for a state
    moving at ``omega`` rad/s; the fit then absorbs the misfit (the residual does not show it: with
    one-step windows a slightly different A fits exactly). ``omega`` is read from the learned map, not
    from the plant: the spectral radius of the learned open loop ``A_hat`` and of the learned closed loops
    ``A_hat - B_hat K(t)`` at the nodes (``A_hat`` and ``B_hat`` are the rows ``H(e_i e_i')[i]`` and
    ``G_u(e_i e_i')[i]``). The constant 1/4 covers the measured biases (critic gain errors 5.3e-6 and
    6.7e-6 at dt = 0.01 on rover-di-game and paper-vi-b-game, against bounds 3.2e-5 and 1.3e-5).
    """
    n, m, nP = layout.n, layout.m, layout.nP
    feat = QuadraticFeatures(n, "features")
    diag = np.flatnonzero(feat.i == feat.j)  # the feature of x_i^2, for each i in order
    pos = np.empty((n, n), dtype=np.intp)  # pos[i, k]: the feature of x_i x_k
    pos[feat.i, feat.j] = np.arange(nP)
    pos[feat.j, feat.i] = np.arange(nP)
    rows = np.arange(n)
    A = Lmap[pos, diag[:, None]]  # row i of H(e_i e_i'): the map's column of x_i^2 at the features of x_i x_k
    A[rows, rows] *= 0.5
    Bm = Lmap[nP + rows[:, None] * m + np.arange(m), diag[:, None]]  # row i of G_u(e_i e_i')
    scale = feat.feature_scale[diag]
    A /= scale[:, None] if np.all(scale > 0) else 1.0
    Bm /= scale[:, None] if np.all(scale > 0) else 1.0
    loops = np.array([A] + [A - Bm @ K[k] for k in range(0, K.shape[0], max(1, K.shape[0] // 10))])
    omega = float(np.max(np.abs(np.linalg.eigvals(loops))))  # one batched call: each loop's own eigenvalues
    return (omega * dt) ** 2 / 4.0


def _disturbance_reason(reason: str, present: np.ndarray, GL: np.ndarray, layout: RegressionLayout) -> str:
    """Why the disturbance gain is not identifiable, naming collinear disturbance channels when that is why.

    ``GL`` is the scaled normal matrix of the ``x (x) d`` columns (row-major: column ``i q + j`` is
    ``x_i d_j``). Two channels are collinear when, for every state component, their columns are
    (numerically) parallel: one disturbance signal drives both, and only their sum is seen.
    """
    if not np.any(present):
        return "the measured disturbance is zero: the data carry nothing of how d enters (1)"
    n, q = layout.n, layout.q
    pairs = []
    for j in range(q):
        for k in range(j + 1, q):
            cos = [abs(GL[i * q + j, i * q + k]) / np.sqrt(max(GL[i * q + j, i * q + j] * GL[i * q + k, i * q + k],
                                                                 1e-300)) for i in range(n)]
            if min(cos) > 1.0 - 1e-9:
                pairs.append(f"d{j + 1} and d{k + 1}")
    if pairs:
        return (f"the disturbance channels {', '.join(pairs)} are collinear (one signal drives them): only their "
                f"combined effect is seen, so how each enters (1) cannot be told apart: " + reason)
    return "the measured disturbance does not vary independently of the state: " + reason
