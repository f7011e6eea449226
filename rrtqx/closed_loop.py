"""Whole episodes of the plant (1) in closed loop with the paper's learner, in compiled code.

The per-sample Python loop of :func:`rrtqx.game.run_game` costs tens of microseconds a step;
this runs the same loop inside numba: the plant's zero-order-hold step (the only place A, B, F
enter, through ``Ad, Bd, Fd`` of :class:`rrtqx.plant.LinearPlant`), the probing signal, and the
learner's own kernel :func:`rrtqx.learning._kernels.paper_observe`, which sees only the
measurements. Results are identical to the Python loop, sample for sample.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rrtqx.learning._kernels import paper_observe
from rrtqx.learning.paper import PaperLearner
from rrtqx.plant import LinearPlant

__all__ = ["run_paper_episode"]


@njit(cache=True)
def _episode(Ad, Bd, Fd, x, D, k0, t0, dt, steps, b_tab, db_tab, record_stride, probe_amp, probe_w, probe_phi,
             c, s, X_hist, U_hist, gap_hist, thr_hist, ev_hist, keep):
    B, n = x.shape
    m = Bd.shape[1]
    q = Fd.shape[1]
    w = c[22]
    recording = s[14]
    u_hold = s[8]
    u = np.empty((B, m))
    x_prev = x.copy()
    xn = np.empty((B, n))
    t = t0
    for kk in range(steps):
        k = k0 + kk
        any_rec = False
        for bi in range(B):
            if recording[bi]:
                any_rec = True
        for bi in range(B):
            for j in range(m):
                v = u_hold[bi, j]
                if probe_amp > 0.0 and recording[bi]:
                    acc = 0.0
                    for h in range(probe_w.shape[2]):
                        acc += np.sin(probe_w[bi, j, h] * t + probe_phi[bi, j, h])
                    v += probe_amp * acc / 2.0
                u[bi, j] = v
        dk = D[kk]
        for bi in range(B):
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += Ad[i, j] * x[bi, j]
                for j in range(m):
                    acc += Bd[i, j] * u[bi, j]
                for j in range(q):
                    acc += Fd[i, j] * dk[bi, j]
                xn[bi, i] = acc
        kn = k + 1
        tn = t + dt
        do_record = kn >= w and kn % record_stride == 0 and any_rec
        paper_observe(kn, tn, dt, xn, u, dk, x_prev, b_tab[kk + 1], db_tab[kk + 1], do_record,
                      c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13],
                      c[14], c[15], c[16], c[17], c[18], c[19], c[20], c[21], c[22], c[23],
                      s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11], s[12], s[13],
                      s[14], s[15], s[16], s[17], s[18], s[19], s[20], s[21])
        if keep:
            for i in range(n):
                X_hist[kk + 1, i] = xn[0, i]
            for j in range(m):
                U_hist[kk, j] = u[0, j]
            gap_hist[kk] = s[19][0]
            thr_hist[kk] = s[20][0]
            ev_hist[kk] = s[21][0]
        x_prev[:, :] = xn
        x[:, :] = xn
        t = tn
    return x


def run_paper_episode(learner: PaperLearner, plant: LinearPlant, x0: np.ndarray, D: np.ndarray,
                      t0: float = 0.0, keep_history: bool = True, snapshot=None, stride: int = 0):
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
        Start time of the episode.
    keep_history : bool
        Keep the first run's x, u, gap, threshold and events at every sample.
    snapshot : callable, optional
        Called as ``snapshot(t)`` every ``stride`` samples (the compiled loop runs in chunks).
    stride : int
        Samples between snapshots.

    Returns
    -------
    dict
        ``x`` (final states) and, with ``keep_history``, ``X``, ``U``, ``gap``, ``threshold``, ``events``.
    """
    cfg = learner.cfg
    x0 = np.ascontiguousarray(x0, dtype=float).reshape(learner.B, learner.n)
    learner.reset(x0.copy(), t0)
    steps = int(round((cfg.T - t0) / cfg.dt))
    tt = t0 + np.arange(steps + 1) * cfg.dt
    b_tab = np.ascontiguousarray(learner.basis(tt))
    db_tab = np.ascontiguousarray(learner.basis.derivative(tt))
    X = np.zeros((steps + 1, learner.n)); X[0] = x0[0]
    U = np.zeros((steps, learner.m)); gap = np.zeros(steps); thr = np.zeros(steps)
    ev = np.zeros(steps, dtype=np.bool_)
    c, s = learner.kernel_args()
    D = np.ascontiguousarray(D, dtype=float)
    x = x0.copy()
    chunk = stride if (snapshot is not None and stride > 0) else steps
    k = 0
    while k < steps:
        nk = min(chunk, steps - k)
        x = _episode(plant.Ad, plant.Bd, plant.Fd, x, D[k:k + nk], k, float(t0 + k * cfg.dt), cfg.dt, nk,
                     b_tab[k:k + nk + 1], db_tab[k:k + nk + 1], learner.record_stride, float(cfg.probe_amplitude),
                     learner.probe_w, learner.probe_phi, c, s, X[k:k + nk + 1], U[k:k + nk], gap[k:k + nk],
                     thr[k:k + nk], ev[k:k + nk], keep_history)
        k += nk
        learner.k, learner.t = k, t0 + k * cfg.dt
        if snapshot is not None:
            snapshot(learner.t)
    learner.buf_full |= ~learner.recording
    learner.x_prev = x.copy()
    return {"x": x, "X": X, "U": U, "gap": gap, "threshold": thr, "events": ev}
