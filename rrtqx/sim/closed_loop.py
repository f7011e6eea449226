"""Whole horizons of the plant (1) in closed loop with a learner, in compiled code.

The per-sample Python loop of :func:`rrtqx.sim.game.run_game` costs tens of microseconds a step;
this runs the same loop inside numba: the plant's zero-order-hold step (the only place A, B, F
enter, through ``Ad, Bd, Fd`` of :class:`rrtqx.sim.plant.LinearPlant`, and the matrices of the shorter
last step when T is not a multiple of dt), the probing signal, and the learner's own kernel
(:func:`rrtqx.learning._kernels.paper_observe` or
:func:`rrtqx.learning._consistent_kernel.consistent_observe`), which sees only the measurements.
Results are identical to the Python loop, sample for sample.

The drivers are cached on disk with :func:`rrtqx._jit.cached_njit`, whose cache key includes the
source of the kernel modules they call, so an edit of a kernel never leaves a stale driver.

A game whose state leaves ``divergence_bound`` (or turns non-finite) is stopped there and marked
(``diverged_at``): divergence is a finding, never a number computed from infinities.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rrtqx._jit import cached_njit
from rrtqx.learning import _consistent_kernel, _kernels, _trigger_kernel
from rrtqx.learning._consistent_kernel import consistent_observe, probe_into
from rrtqx.learning._kernels import paper_observe
from rrtqx.sim import sensing
from rrtqx.sim.plant import LinearPlant
from rrtqx.sim.sensing import Imperfections
from rrtqx.timegrid import step_lengths

__all__ = ["run_paper_episode", "run_consistent_horizon", "divergence_bounds", "DIVERGENCE_FACTOR"]

#: A game diverged when |x|_inf exceeds this multiple of max(1, |x(0)|_inf).
DIVERGENCE_FACTOR = 1e6


def divergence_bounds(x0: np.ndarray) -> np.ndarray:
    """Per-game divergence bound ``DIVERGENCE_FACTOR * max(1, |x0|_inf)``."""
    return DIVERGENCE_FACTOR * np.maximum(1.0, np.max(np.abs(np.asarray(x0, float)), axis=1))


@njit(cache=True)
def _plant_step(Ad, Bd, Fd, x, u, d, bi, xn, bound) -> bool:
    """``xn[bi] = Ad x[bi] + Bd u[bi] + Fd d[bi]``; True when a component leaves ``bound`` (or is not finite)."""
    n = x.shape[1]
    big = False
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Ad[i, j] * x[bi, j]
        for j in range(u.shape[1]):
            acc += Bd[i, j] * u[bi, j]
        for j in range(d.shape[1]):
            acc += Fd[i, j] * d[bi, j]
        xn[bi, i] = acc
        if not (abs(acc) <= bound):
            big = True
    return big


@njit(cache=True)
def _keep(kk, xn, u, gap, thr, ev, X_hist, U_hist, gap_hist, thr_hist, ev_hist):
    """Store game 0's sample ``kk`` in the histories."""
    for i in range(xn.shape[1]):
        X_hist[kk + 1, i] = xn[0, i]
    for j in range(u.shape[1]):
        U_hist[kk, j] = u[0, j]
    gap_hist[kk] = gap[0]
    thr_hist[kk] = thr[0]
    ev_hist[kk] = ev[0]


@cached_njit(deps=(_kernels, _trigger_kernel))
def _episode(Ad, Bd, Fd, AdL, BdL, FdL, x, D, k0, t0, dt, hs, w, steps, b_tab, db_tab, record_stride, probe_amp,
             probe_w, probe_phi, c, s, X_hist, U_hist, gap_hist, thr_hist, ev_hist, keep, bound, diverged_at):
    B, n = x.shape
    m = Bd.shape[1]
    recording = s[14]
    u_hold = s[8]
    u = np.empty((B, m))
    x_prev = x.copy()
    xn = np.empty((B, n))
    t = t0
    for kk in range(steps):
        k = k0 + kk
        h = hs[kk]
        any_rec = False
        for bi in range(B):
            if recording[bi]:
                any_rec = True
        for bi in range(B):
            for j in range(m):
                v = u_hold[bi, j]
                if probe_amp > 0.0 and recording[bi]:
                    acc = 0.0
                    for hh in range(probe_w.shape[2]):
                        acc += np.sin(probe_w[bi, j, hh] * t + probe_phi[bi, j, hh])
                    v += probe_amp * acc / 2.0
                u[bi, j] = v
        dk = D[kk]
        short = h != dt
        for bi in range(B):
            if not np.isnan(diverged_at[bi]):  # frozen at its last bounded state
                for i in range(n):
                    xn[bi, i] = x[bi, i]
                continue
            if short:
                big = _plant_step(AdL, BdL, FdL, x, u, dk, bi, xn, bound[bi])
            else:
                big = _plant_step(Ad, Bd, Fd, x, u, dk, bi, xn, bound[bi])
            if big:
                diverged_at[bi] = t + h
                for i in range(n):
                    xn[bi, i] = x[bi, i]
        kn = k + 1
        tn = t + h
        do_record = kn >= w and kn % record_stride == 0 and any_rec
        paper_observe(kn, tn, h, (w - 1) * dt + h, xn, u, dk, x_prev, b_tab[kk + 1], db_tab[kk + 1], do_record,
                      c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13],
                      c[14], c[15], c[16], c[17], c[18], c[19], c[20], c[21], c[22], c[23], c[24],
                      s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11], s[12], s[13],
                      s[14], s[15], s[16], s[17], s[18], s[19], s[20], s[21], s[22])
        if keep:
            _keep(kk, xn, u, s[20], s[21], s[22], X_hist, U_hist, gap_hist, thr_hist, ev_hist)
        x_prev[:, :] = xn
        x[:, :] = xn
        t = tn
    return x


def _last_step_matrices(plant: LinearPlant, hs: np.ndarray):
    """ZOH matrices of the horizon's last step (the plant's own when it is a full step)."""
    return plant.matrices(float(hs[-1]) if hs.size else plant.dt)


def run_paper_episode(learner, plant: LinearPlant, x0: np.ndarray, D: np.ndarray,
                      t0: float = 0.0, keep_history: bool = True, snapshot=None, stride: int = 0,
                      bounds: np.ndarray | None = None):
    """Run one episode (from ``reset`` to T) of a batch of games with the paper's learner.

    Parameters
    ----------
    learner : PaperLearner
        The learner; :meth:`~rrtqx.learning.paper.PaperLearner.reset` is called here.
    plant : LinearPlant
        The simulated plant (same dt as the learner).
    x0 : ndarray (B, n)
        Initial error states.
    D : ndarray (steps, B, q)
        The measured disturbance at each sample (held over the sample).
    t0 : float
        Start time of the episode (a sample time).
    keep_history : bool
        Keep the first run's x, u, gap, threshold and events at every sample.
    snapshot : callable, optional
        Called as ``snapshot(t)`` every ``stride`` samples (the compiled loop runs in chunks).
    stride : int
        Samples between snapshots.
    bounds : ndarray (B,), optional
        Divergence bounds (default :func:`divergence_bounds` of ``x0``); a game that leaves its
        bound is frozen at its last bounded state.

    Returns
    -------
    dict
        ``x`` (final states), ``diverged_at`` (NaN where none) and, with ``keep_history``, ``X``,
        ``U``, ``gap``, ``threshold``, ``events``.
    """
    cfg = learner.cfg
    x0 = np.ascontiguousarray(x0, dtype=float).reshape(learner.B, learner.n)
    learner.reset(x0.copy(), t0)
    tt = cfg.sample_times(t0)
    hs = step_lengths(cfg.T, cfg.dt, t0)
    steps = hs.size
    k0 = cfg.steps - steps
    AdL, BdL, FdL = _last_step_matrices(plant, hs)
    b_tab = np.ascontiguousarray(learner.basis(tt))
    db_tab = np.ascontiguousarray(learner.basis.derivative(tt))
    X = np.zeros((steps + 1, learner.n)); X[0] = x0[0]
    U = np.zeros((steps, learner.m)); gap = np.zeros(steps); thr = np.zeros(steps)
    ev = np.zeros(steps, dtype=np.bool_)
    c, s = learner.kernel_args()
    D = np.ascontiguousarray(D, dtype=float)
    x = x0.copy()
    bounds = divergence_bounds(x0) if bounds is None else np.asarray(bounds, float)
    div = np.full(learner.B, np.nan)
    chunk = stride if (snapshot is not None and stride > 0) else steps
    k = 0
    while k < steps:
        nk = min(chunk, steps - k)
        x = _episode(plant.Ad, plant.Bd, plant.Fd, AdL, BdL, FdL, x, D[k:k + nk], k0 + k, float(tt[k]), cfg.dt,
                     hs[k:k + nk], learner.w, nk, b_tab[k:k + nk + 1], db_tab[k:k + nk + 1], learner.record_stride,
                     float(cfg.probe_amplitude), learner.probe_w, learner.probe_phi, c, s, X[k:k + nk + 1],
                     U[k:k + nk], gap[k:k + nk], thr[k:k + nk], ev[k:k + nk], keep_history, bounds, div)
        k += nk
        learner.k, learner.t = k0 + k, float(tt[k])
        if snapshot is not None:
            snapshot(learner.t)
    learner.buf_full |= ~learner.recording
    learner.x_prev = x.copy()
    return {"x": x, "X": X, "U": U, "gap": gap, "threshold": thr, "events": ev, "diverged_at": div}


@cached_njit(deps=(_consistent_kernel, _trigger_kernel, sensing))
def _consistent_chunk(Ad, Bd, Fd, AdL, BdL, FdL, dt, x, D, ts, hs, close_last, bound, diverged_at, amp, omega,
                      phase, c, s, X_hist, U_hist, gap_hist, thr_hist, ev_hist, keep,
                      xm_prev, noise, line, head, u_max, sat, Ac, Bc, Fc, drag, mask):
    B, n = x.shape
    m = Bd.shape[1]
    u_hold = s[7]
    active = s[26]
    u_cmd = np.empty((B, m))
    u = np.empty((B, m))
    xn = x.copy()
    xm = np.empty((B, n))
    tg = np.empty(B)  # every game's clock: one grid
    steps = ts.shape[0] - 1
    for kk in range(steps):
        t = ts[kk]
        h = hs[kk]
        probe_into(u_cmd, u_hold, amp, omega, phase, t)
        sensing._apply(u_cmd, u, line, head, u_max, sat)
        dk = D[kk]
        short = h != dt
        for bi in range(B):
            if not active[bi]:
                continue
            if drag > 0.0:
                sensing.drag_step(Ac, Bc, Fc, drag, mask, x[bi], u[bi], dk[bi], h, sensing.DRAG_SUBSTEPS, xn[bi])
                big = False
                for i in range(n):
                    if not (abs(xn[bi, i]) <= bound[bi]):
                        big = True
            elif short:
                big = _plant_step(AdL, BdL, FdL, x, u, dk, bi, xn, bound[bi])
            else:
                big = _plant_step(Ad, Bd, Fd, x, u, dk, bi, xn, bound[bi])
            if big:
                active[bi] = False
                diverged_at[bi] = t + h
                for i in range(n):
                    xn[bi, i] = x[bi, i]
        for bi in range(B):
            for i in range(n):
                xm[bi, i] = xn[bi, i] + noise[kk, bi, i]
        close = close_last and kk == steps - 1
        tg[:] = ts[kk + 1]
        consistent_observe(tg, h, close, xm, u, dk, xm_prev,
                           c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13],
                           c[14], c[15],
                           s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11], s[12], s[13],
                           s[14], s[15], s[16], s[17], s[18], s[19], s[20], s[21], s[22], s[23], s[24], s[25], s[26],
                           s[27], s[28], s[29], s[30], s[31], s[32], s[33], s[34], s[35], s[36], s[37], s[38])
        if keep:
            _keep(kk, xn, u, s[23], s[24], s[25], X_hist, U_hist, gap_hist, thr_hist, ev_hist)
        xm_prev[:, :] = xm
        x[:, :] = xn
    return x


def run_consistent_horizon(learner, plant: LinearPlant, x0: np.ndarray, D: np.ndarray, t0: float = 0.0,
                           probe: bool = True, keep_history: bool = True, snapshot=None, stride: int = 0,
                           bounds: np.ndarray | None = None, diverged_at: np.ndarray | None = None,
                           imperfections=None):
    """Run one horizon (from ``reset`` to T) of a batch of games with the consistent learner.

    The compiled loop stops at the learner's mid-horizon checkpoints (critic solves while it
    probes) and at snapshots; the critic is solved at the end (:meth:`end_horizon`).

    Parameters
    ----------
    learner : ConsistentLearner
        The learner; :meth:`~rrtqx.learning.consistent.ConsistentLearner.reset` is called here.
    plant : LinearPlant
        The simulated plant (same dt as the learner).
    x0 : ndarray (B, n)
        Initial error states.
    D : ndarray (steps, B, q)
        The measured disturbance at each sample.
    t0 : float
        Start (game) time of the horizon.
    probe : bool
        Allow the probe this horizon (False: the evaluation episode).
    keep_history : bool
        Keep game 0's x, u, gap, threshold and events at every sample.
    snapshot : callable, optional
        Called as ``snapshot(t)`` every ``stride`` samples.
    stride : int
        Samples between snapshots.
    bounds : ndarray (B,), optional
        Divergence bounds (default :func:`divergence_bounds` of ``x0``).
    diverged_at : ndarray (B,), optional
        Filled with the time of divergence (NaN where none).
    imperfections : rrtqx.sim.sensing.Imperfections, optional
        Measurement noise, input limits and delay, drag (default none: exact measurements of (1)).
        The plant runs on the true state ``x``; the learner sees ``x + v`` and the applied input.

    Returns
    -------
    dict
        ``x`` (final states), ``diverged_at`` and, with ``keep_history``, ``X``, ``U``, ``gap``,
        ``threshold``, ``events``.
    """
    cfg = learner.cfg
    x0 = np.ascontiguousarray(x0, dtype=float).reshape(learner.B, learner.n)
    imp = imperfections if imperfections is not None else Imperfections.none(plant, learner.B)
    xm = np.ascontiguousarray(imp.measure(x0))
    learner.reset(xm.copy(), t0, probe=probe)
    tt = cfg.sample_times(t0)
    hs = step_lengths(cfg.T, cfg.dt, t0)
    steps = hs.size
    AdL, BdL, FdL = _last_step_matrices(plant, hs)
    X = np.zeros((steps + 1, learner.n)); X[0] = x0[0]
    U = np.zeros((steps, learner.m)); gap = np.zeros(steps); thr = np.zeros(steps)
    ev = np.zeros(steps, dtype=np.bool_)
    D = np.ascontiguousarray(D, dtype=float)
    bounds = divergence_bounds(x0) if bounds is None else np.asarray(bounds, float)
    div = np.full(learner.B, np.nan) if diverged_at is None else diverged_at
    x = x0.copy()
    k = 0
    while k < steps:
        nk = steps - k
        if snapshot is not None and stride > 0:
            nk = min(nk, stride - (k % stride))
        if learner.probe_on:
            to_solve = int(math.ceil((learner.next_solve - 0.5 * cfg.dt - tt[k]) / cfg.dt))
            if to_solve > 0:
                nk = min(nk, to_solve)
        c, s = learner.kernel_args()
        x = _consistent_chunk(plant.Ad, plant.Bd, plant.Fd, AdL, BdL, FdL, cfg.dt, x, D[k:k + nk],
                              tt[k:k + nk + 1], hs[k:k + nk], k + nk == steps, bounds, div, learner.amp, learner.omega,
                              learner.phase, c, s, X[k:k + nk + 1], U[k:k + nk], gap[k:k + nk], thr[k:k + nk],
                              ev[k:k + nk], keep_history, xm, *imp.chunk_args(nk))
        k += nk
        learner.t = float(tt[k])
        learner.x_prev[...] = xm
        if k < steps:
            learner.checkpoint()
        if snapshot is not None and stride > 0 and k % stride == 0:
            snapshot(learner.t)
    if snapshot is not None and stride > 0 and steps % stride != 0:
        snapshot(learner.t)
    learner.end_horizon()
    return {"x": x, "X": X, "U": U, "gap": gap, "threshold": thr, "events": ev, "diverged_at": div}
