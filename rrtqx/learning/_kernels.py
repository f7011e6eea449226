"""Compiled per-sample kernels of the learners (numba).

They hold no knowledge of the plant: their inputs are the measured signals, the design constants
and the learner's own state. Each loops over the batch, so one call steps B games.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rrtqx._jit import cached_njit
from rrtqx.learning import _trigger_kernel
from rrtqx.learning._trigger_kernel import count_event, trigger_fires

__all__ = ["paper_observe"]


@njit(cache=True)
def _rank(Om, count):
    if count == 0:
        return 0
    sv = np.linalg.svd(Om[:count].copy())[1]
    tol = 1e-9 * max(1.0, sv[0])
    r = 0
    for s in sv:
        if s > tol:
            r += 1
    return r


@cached_njit(deps=(_trigger_kernel,))
def paper_observe(k, t, dt, span, x, u, d, x_prev, b, db, do_record,
                  # constants
                  M, R, R_inv, P_T, D, gamma2, fi, fj, fscale, wscale,
                  alpha_c, alpha_a, alpha_d, e2_sign, use_e2, dist_measured, blocks_known,
                  lminM, lminR, denom, one_minus_beta2, upper_bar, dwell, w, rank_target,
                  # state (mutated)
                  Wc, Wa, Wd, C, ringPhi, ringC, ringX, xhat, u_hold, d_hat,
                  buf_omega, buf_const, buf_norm, buf_count, recording,
                  events, last_event_t, min_iet, sum_iet, thr_nonpos, gap_out, thr_out, ev_out):
    """One sample of the paper's learner for every game of the batch (Algorithms 3 and 4).

    ``dt`` is the length of the step just taken, ``span`` the time covered by the Bellman window
    (``w`` steps back), ``dwell`` the trigger's time regularisation (0: (41) as printed).
    """
    B, n = x.shape
    m = u.shape[1]
    q = d.shape[1]
    N = n + m + q
    p = fi.shape[0]
    K = b.shape[0]
    Kp = K * p
    L = w + 1
    slot = k % L
    old = (k - w) % L
    bb = 0.0
    for kk in range(K):
        bb += b[kk] * b[kk]
    U = np.empty(N)
    phi = np.empty(p)
    Phi = np.empty(Kp)
    grad = np.empty(Kp)
    Wt = np.empty(p)
    Q = np.empty((N, N))
    for bi in range(B):
        # running cost (3) over the sample
        r = 0.0
        for i in range(n):
            xi = 0.5 * (x[bi, i] + x_prev[bi, i])
            for j in range(n):
                r += xi * M[i, j] * 0.5 * (x[bi, j] + x_prev[bi, j])
        for i in range(m):
            for j in range(m):
                r += u[bi, i] * R[i, j] * u[bi, j]
        for i in range(q):
            r -= gamma2 * d[bi, i] * d[bi, i]
        C[bi] += 0.5 * r * dt
        # U = [x; u; d] and the features
        for i in range(n):
            U[i] = x[bi, i]
        for i in range(m):
            U[n + i] = u[bi, i]
        for i in range(q):
            U[n + m + i] = d[bi, i] if dist_measured else d_hat[bi, i]
        for a in range(p):
            phi[a] = U[fi[a]] * U[fj[a]] * fscale[a]
        for kk in range(K):
            for a in range(p):
                Phi[kk * p + a] = b[kk] * phi[a]
        for a in range(Kp):
            grad[a] = 0.0
        Wflat = Wc[bi].ravel()
        if k >= w:
            e1 = C[bi] - ringC[old, bi]
            ss = 0.0
            for a in range(Kp):
                s = Phi[a] - ringPhi[old, bi, a]
                e1 += Wflat[a] * s
                ss += s * s
            f = e1 / (1.0 + ss) ** 2
            for a in range(Kp):
                grad[a] += (Phi[a] - ringPhi[old, bi, a]) * f
        if use_e2:
            e2 = 0.0
            for i in range(n):
                for j in range(n):
                    e2 += 0.5 * x[bi, i] * P_T[i, j] * x[bi, j]
            ff = 0.0
            for a in range(Kp):
                e2 -= Wflat[a] * Phi[a]
                ff += Phi[a] * Phi[a]
            f = e2_sign * e2 / (1.0 + ff) ** 2
            for a in range(Kp):
                grad[a] += Phi[a] * f
        for i in range(buf_count[bi]):
            eb = buf_const[bi, i]
            for a in range(Kp):
                eb += buf_omega[bi, i, a] * Wflat[a]
            f = eb * buf_norm[bi, i]
            for a in range(Kp):
                grad[a] += buf_omega[bi, i, a] * f
        # actor gains at t (before the jump)
        Ga = np.zeros((m, n))
        Gd = np.zeros((q, n))
        for kk in range(K):
            for i in range(n):
                for j in range(m):
                    Ga[j, i] += b[kk] * Wa[bi, kk, i, j]
                for j in range(q):
                    Gd[j, i] += b[kk] * Wd[bi, kk, i, j]
        # recordData (Algorithm 4)
        if do_record and recording[bi]:
            c = buf_count[bi]
            if c < buf_omega.shape[1]:
                dU = np.zeros(N)
                for i in range(n):
                    dU[i] = (x[bi, i] - ringX[old, bi, i]) / span
                oo = 0.0
                for kk in range(K):
                    for a in range(p):
                        dphi = (dU[fi[a]] * U[fj[a]] + U[fi[a]] * dU[fj[a]]) * fscale[a]
                        val = db[kk] * phi[a] + b[kk] * dphi
                        buf_omega[bi, c, kk * p + a] = val
                        oo += val * val
                cst = 0.0
                for i in range(N):
                    for j in range(N):
                        cst += 0.5 * U[i] * D[i, j] * U[j]
                duc = np.empty(m)
                for j in range(m):
                    s = 0.0
                    for i in range(n):
                        s += Ga[j, i] * x[bi, i]
                    duc[j] = s - u_hold[bi, j]
                for i in range(m):
                    for j in range(m):
                        cst -= 0.5 * duc[i] * R[i, j] * duc[j]
                buf_const[bi, c] = cst
                buf_norm[bi, c] = 1.0 / (1.0 + oo) ** 2
                buf_count[bi] = c + 1
                if _rank(buf_omega[bi], c + 1) >= rank_target or c + 1 >= buf_omega.shape[1]:
                    recording[bi] = False
        # critic flow (35), explicit Euler over the sample
        for a in range(Kp):
            Wflat[a] -= alpha_c * dt * grad[a]
        for a in range(Kp):
            ringPhi[slot, bi, a] = Phi[a]
        ringC[slot, bi] = C[bi]
        for i in range(n):
            ringX[slot, bi, i] = x[bi, i]
        # the critic's kernel at t
        for a in range(p):
            s = 0.0
            for kk in range(K):
                s += b[kk] * Wflat[kk * p + a]
            Wt[a] = 2.0 * s / wscale[a]
        for a in range(p):
            Q[fi[a], fj[a]] = Wt[a]
            Q[fj[a], fi[a]] = Wt[a]
        Qux = Q[n:n + m, :n].copy()
        Qdx = Q[n + m:, :n].copy()
        if blocks_known:
            Kc = R_inv @ Qux
            Lc = Qdx / gamma2
        else:
            Kc = np.linalg.solve(Q[n:n + m, n:n + m].copy(), Qux)
            Lc = -np.linalg.solve(Q[n + m:, n + m:].copy(), Qdx)
        xx = 0.0
        for i in range(n):
            xx += x[bi, i] * x[bi, i]
        # trigger (41) on the gap (2), with the d_hat of the previous sample (Algorithm 3, line 5)
        ev = trigger_fires(bi, t, x, xhat, u_hold, d_hat, lminM, lminR, gamma2, one_minus_beta2, denom, upper_bar,
                           dwell, last_event_t, thr_nonpos, gap_out, thr_out, ev_out)
        if ev:
            # control actor jump (36)
            ea = np.empty(m)
            for j in range(m):
                s = 0.0
                for i in range(n):
                    s += (Ga[j, i] + Kc[j, i]) * x[bi, i]
                ea[j] = s
            f = alpha_a / (1.0 + bb * xx)
            for kk in range(K):
                for i in range(n):
                    for j in range(m):
                        Wa[bi, kk, i, j] -= f * b[kk] * x[bi, i] * ea[j]
            for i in range(n):
                xhat[bi, i] = x[bi, i]
            for j in range(m):
                s = 0.0
                for kk in range(K):
                    for i in range(n):
                        s += b[kk] * Wa[bi, kk, i, j] * x[bi, i]
                u_hold[bi, j] = s
            count_event(bi, t, last_event_t, min_iet, sum_iet, events)
        # disturbance actor (37), then d_hat (25) from the updated weights (Algorithm 3, lines 9-10)
        ed = np.empty(q)
        for j in range(q):
            s = 0.0
            s2 = 0.0
            for i in range(n):
                s += Gd[j, i] * x[bi, i]
                s2 += Lc[j, i] * x[bi, i]
            ed[j] = s - s2
        f = alpha_d * dt / (1.0 + bb * xx)
        for kk in range(K):
            for i in range(n):
                for j in range(q):
                    Wd[bi, kk, i, j] -= f * b[kk] * x[bi, i] * ed[j]
        for j in range(q):
            s = 0.0
            for kk in range(K):
                for i in range(n):
                    s += b[kk] * Wd[bi, kk, i, j] * x[bi, i]
            d_hat[bi, j] = s
