"""Compiled per-sample kernel of the consistent learner (numba), batched over B games.

It sees only the measurements (x, the applied u, the measured d), time, the design constants and
the learner's own state; :mod:`rrtqx.learning.consistent` documents every law it runs. The trigger
(41) comes from :mod:`rrtqx.learning._trigger_kernel`, a declared dependency of the cached kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rrtqx._jit import cached_njit
from rrtqx.learning import _trigger_kernel
from rrtqx.learning._trigger_kernel import count_event, trigger_fires

__all__ = ["consistent_observe", "actor_gain", "probe_into", "flush_windows", "difference_ratio", "BLOCK_WINDOWS",
           "JACKKNIFE_BLOCKS"]

#: Consecutive windows that go to one block of the jackknife (so a block's windows share their noise's
#: correlations within it), and the number of blocks the windows go to in turn.
BLOCK_WINDOWS = 25
JACKKNIFE_BLOCKS = 8


@njit(cache=True)
def _flush(bi, xb, fi, fj, fscale, wtheta, wxx, wxa, wcount, Gi, Hi, Y, rows, wlen, zprev, zn, Zi, Hz, Gb, Hb, Yb):
    """Close game ``bi``'s open window at state ``xb``: add its weighted equation to the normal equations.

    The regressor is extended by the window's length (the intercept that absorbs the constant offset a
    measurement noise adds to ``int phi(x)``). Beside the least-squares sums ``Gi = sum c f f'``,
    ``Hi = sum c f dphi'`` and ``Y``, the instrumental-variable sums ``Zi = sum c z f'`` and
    ``Hz = sum c z dphi'`` use as instrument z the regressor of the window two before (it shares no
    sample, hence no measurement noise, with this one). The least-squares sums are also kept per block
    (``Gb``, ``Hb``, ``Yb``: windows ``k`` go to block ``(k // BLOCK_WINDOWS) % J``), for the jackknife of
    the critic's error (:mod:`rrtqx.learning.hamiltonian`).
    """
    nP = fi.shape[0]
    p1 = Gi.shape[1]
    p = p1 - 1
    if wcount[bi] > 0 and wxx[bi] > 0.0:
        c = 1.0 / wxx[bi]
        dphi = np.empty(nP)
        f = np.empty(p1)
        for a in range(nP):
            dphi[a] = 0.5 * fscale[a] * (xb[fi[a]] * xb[fj[a]] - wxa[bi, fi[a]] * wxa[bi, fj[a]])
        for a in range(p):
            f[a] = wtheta[bi, a]
        f[p] = wlen[bi]
        for a in range(p1):
            ca_ = c * f[a]
            for b in range(p1):
                Gi[bi, a, b] += ca_ * f[b]
            for b in range(nP):
                Hi[bi, a, b] += ca_ * dphi[b]
        for a in range(nP):
            for b in range(nP):
                Y[bi, a, b] += c * dphi[a] * dphi[b]
        blk = (rows[bi] // BLOCK_WINDOWS) % Gb.shape[1]
        for a in range(p1):
            ca_ = c * f[a]
            for b in range(p1):
                Gb[bi, blk, a, b] += ca_ * f[b]
            for b in range(nP):
                Hb[bi, blk, a, b] += ca_ * dphi[b]
        for a in range(nP):
            for b in range(nP):
                Yb[bi, blk, a, b] += c * dphi[a] * dphi[b]
        if zn[bi] >= 2:
            for a in range(p1):
                cz = c * zprev[bi, 1, a]
                for b in range(p1):
                    Zi[bi, a, b] += cz * f[b]
                for b in range(nP):
                    Hz[bi, a, b] += cz * dphi[b]
        for a in range(p1):
            zprev[bi, 1, a] = zprev[bi, 0, a]
            zprev[bi, 0, a] = f[a]
        zn[bi] += 1
        rows[bi] += 1
    wcount[bi] = 0


@njit(cache=True)
def _second_differences(bi, x_prev, x, xh, nh, sd):
    """Add game ``bi``'s second differences of the measured state at lags 1 and 2 to ``sd[bi]``.

    ``xh[bi, j]`` holds the samples ``x_{k-1-j}`` (``nh[bi]`` of them); the two differences are centred on
    the same sample ``x_{k-2}``: ``x_{k-1} - 2 x_{k-2} + x_{k-3}`` and ``x_k - 2 x_{k-2} + x_{k-4}``. A step
    whose start ``x_prev`` is not the last sample (a new episode, a new BVP) restarts the history, so no
    difference straddles a jump of the state. For a smooth signal the lag-2 difference is 4 times the
    lag-1 one (energy ratio 16), at a kink (an input that jumps) the ratio of energies is 6, and for white
    measurement noise it is 1 (both have variance 6 sigma^2).
    """
    n = x.shape[1]
    if nh[bi] > 0:
        for i in range(n):
            if xh[bi, 0, i] != x_prev[bi, i]:
                nh[bi] = 0
                break
    if nh[bi] == 0:
        for i in range(n):
            xh[bi, 0, i] = x_prev[bi, i]
        nh[bi] = 1
    if nh[bi] >= 4:
        s1 = 0.0
        s2 = 0.0
        for i in range(n):
            c = 2.0 * xh[bi, 1, i]
            a = xh[bi, 0, i] - c + xh[bi, 2, i]
            b = x[bi, i] - c + xh[bi, 3, i]
            s1 += a * a
            s2 += b * b
        sd[bi, 0] += s1
        sd[bi, 1] += s2
    for j in range(xh.shape[1] - 1, 0, -1):
        for i in range(n):
            xh[bi, j, i] = xh[bi, j - 1, i]
    for i in range(n):
        xh[bi, 0, i] = x[bi, i]
    if nh[bi] < xh.shape[1]:
        nh[bi] += 1


def difference_ratio(sd_row) -> float | None:
    """The lag-2 to lag-1 energy ratio of the measured state's second differences (None without any)."""
    s1, s2 = float(sd_row[0]), float(sd_row[1])
    return s2 / s1 if s1 > 0.0 else None


@njit(cache=True)
def flush_windows(x, fi, fj, fscale, wtheta, wxx, wxa, wcount, Gi, Hi, Y, rows, wlen, zprev, zn, Zi, Hz, Gb, Hb, Yb):
    """Close every game's open window at the states ``x`` (B, n) (end of a horizon or a BVP)."""
    for bi in range(x.shape[0]):
        _flush(bi, x[bi], fi, fj, fscale, wtheta, wxx, wxa, wcount, Gi, Hi, Y, rows, wlen, zprev, zn, Zi, Hz, Gb, Hb,
               Yb)


@njit(cache=True)
def actor_gain(W0, WT, c, t, T, out):
    """``out[j, i] = sum_k b_k(t) (WT + c (W0 - WT))[k, i, j]`` on the hat basis of ``W0.shape[0]`` nodes."""
    K = W0.shape[0]
    N = K - 1
    u = t / T
    if u < 0.0:
        u = 0.0
    if u > 1.0:
        u = 1.0
    u *= N
    k = int(math.floor(u))
    if k > N - 1:
        k = N - 1
    s = u - k
    n, m = W0.shape[1], W0.shape[2]
    for j in range(m):
        for i in range(n):
            a = WT[k, i, j] + c * (W0[k, i, j] - WT[k, i, j])
            b = WT[k + 1, i, j] + c * (W0[k + 1, i, j] - WT[k + 1, i, j])
            out[j, i] = (1.0 - s) * a + s * b


@njit(cache=True)
def probe_into(u, u_hold, amp, omega, phase, t):
    """``u = u_hold + amp sqrt(2/H) sum_h sin(omega t + phase)`` for every game of the batch."""
    B, m = u.shape
    H = omega.shape[2]
    g = math.sqrt(2.0 / H)
    for bi in range(B):
        for j in range(m):
            v = u_hold[bi, j]
            if amp[bi] > 0.0:
                acc = 0.0
                for hh in range(H):
                    acc += math.sin(omega[bi, j, hh] * t + phase[bi, j, hh])
                v += amp[bi] * g * acc
            u[bi, j] = v


@cached_njit(deps=(_trigger_kernel,))
def consistent_observe(t, h, close, x, u, d, x_prev,
                       # constants
                       M, R, gamma2, lminM, lminR, denom, one_minus_beta2, upper_bar, dwell, alpha_a, alpha_d,
                       T, fi, fj, fscale, spw,
                       # actors (hat basis, lazily relaxed toward their targets)
                       Wa0, WaT, ca, Wd0, WdT, cd,
                       # sampled state, held control, trigger statistics
                       xhat, u_hold, d_hat, last_event_t, events, min_iet, sum_iet, thr_nonpos,
                       # replay buffer (one open window and the normal equations)
                       wtheta, wxx, wxa, wcount, G, Hs, Y, rows,
                       # running cost and outputs
                       C, gap_out, thr_out, ev_out, active, target_moved,
                       # the window's length, the instruments (regressors of the last two windows), the IV sums
                       wlen, zprev, zn, Zi, Hz, Gb, Hb, Yb,
                       # the last four measured states and the second differences' energies (the noise test)
                       xh, nh, sd):
    """One sample of every game in the batch: record, trigger, control actor jump, disturbance actor flow.

    ``x`` is the state reached at the games' times ``t`` (B,) (each game its own clock: the vehicles
    of a fleet are in different BVPs) after holding ``u`` and ``d`` over the step of length ``h``
    from ``x_prev``. ``close`` ends the open window of the replay buffer after this sample.
    ``target_moved[bi]`` is set by a successful critic solve: an event then fires at the first sample
    the dwell allows, whatever the gap, so that a changed actor target reaches the plant.
    """
    B, n = x.shape
    m = u.shape[1]
    q = d.shape[1]
    nP = fi.shape[0]
    p = G.shape[1] - 1
    xm = np.empty(n)
    Ga = np.empty((m, n))
    Gd = np.empty((q, n))
    for bi in range(B):
        ev_out[bi] = False
        if not active[bi]:
            continue
        tb = t[bi]
        # running cost (3) over the step
        r = 0.0
        for i in range(n):
            xm[i] = 0.5 * (x[bi, i] + x_prev[bi, i])
        for i in range(n):
            for j in range(n):
                r += xm[i] * M[i, j] * xm[j]
        for i in range(m):
            for j in range(m):
                r += u[bi, i] * R[i, j] * u[bi, j]
        for i in range(q):
            r -= gamma2 * d[bi, i] * d[bi, i]
        C[bi] += 0.5 * r * h
        _second_differences(bi, x_prev, x, xh, nh, sd)
        # replay buffer: the open window's regressor [1/2 int phi(x); int x u; int x d]
        if wcount[bi] == 0:
            for i in range(n):
                wxa[bi, i] = x_prev[bi, i]
            for a in range(p):
                wtheta[bi, a] = 0.0
            wxx[bi] = 0.0
            wlen[bi] = 0.0
        for a in range(nP):
            wtheta[bi, a] += 0.5 * h * xm[fi[a]] * xm[fj[a]] * fscale[a]
        for i in range(n):
            for j in range(m):
                wtheta[bi, nP + i * m + j] += h * xm[i] * u[bi, j]
            for j in range(q):
                wtheta[bi, nP + n * m + i * q + j] += h * xm[i] * d[bi, j]
            wxx[bi] += h * xm[i] * xm[i]
        wlen[bi] += h
        wcount[bi] += 1
        if wcount[bi] >= spw or close:
            _flush(bi, x[bi], fi, fj, fscale, wtheta, wxx, wxa, wcount, G, Hs, Y, rows, wlen, zprev, zn, Zi, Hz, Gb, Hb,
                   Yb)
        # trigger (41) on the gap (2), with the previous sample's d_hat (Algorithm 3, line 5)
        ev = trigger_fires(bi, tb, x, xhat, u_hold, d_hat, lminM, lminR, gamma2, one_minus_beta2, denom, upper_bar,
                           dwell, last_event_t, thr_nonpos, gap_out, thr_out, ev_out)
        if not ev and target_moved[bi] and (tb - last_event_t[bi]) >= dwell * (1.0 - 1e-9):
            ev = True
            ev_out[bi] = True
        if ev:
            target_moved[bi] = False
            # control actor jump toward the critic's gain over the whole horizon (cf. (36))
            ca[bi] *= 1.0 - alpha_a
            actor_gain(Wa0[bi], WaT[bi], ca[bi], tb, T, Ga)
            for i in range(n):
                xhat[bi, i] = x[bi, i]
            for j in range(m):
                s = 0.0
                for i in range(n):
                    s += Ga[j, i] * x[bi, i]
                u_hold[bi, j] = s
            count_event(bi, tb, last_event_t, min_iet, sum_iet, events)
        # disturbance actor: exact flow of dW_d/dt = -alpha_d (W_d - W_d*) (cf. (37)), then d_hat (25)
        cd[bi] *= math.exp(-alpha_d * h)
        actor_gain(Wd0[bi], WdT[bi], cd[bi], tb, T, Gd)
        for j in range(q):
            s = 0.0
            for i in range(n):
                s += Gd[j, i] * x[bi, i]
            d_hat[bi, j] = s
