"""The event trigger (41) with the error gap (2), compiled (numba), shared by both learners' kernels.

:mod:`rrtqx.learning.trigger` documents the law; these are its per-sample steps for one game of a
batch. The kernels that call them are cached with :func:`rrtqx._jit.cached_njit` and list this
module among their dependencies, so an edit here recompiles them.
"""

from __future__ import annotations

from numba import njit

__all__ = ["trigger_fires", "count_event"]


@njit(cache=True)
def trigger_fires(bi, t, x, xhat, u_hold, d_hat, lminM, lminR, gamma2, one_minus_beta2, denom, upper_bar, dwell,
                  last_event_t, thr_nonpos, gap_out, thr_out, ev_out):
    """Evaluate (41) for game ``bi`` at time t; record gap, threshold, event; return whether it fires.

    The threshold uses the held control ``u_hold`` and the previous sample's ``d_hat`` (Algorithm 3,
    line 5); a non-positive threshold is counted in ``thr_nonpos``; with ``dwell > 0`` no event
    fires sooner than ``dwell`` after the previous one.
    """
    n = x.shape[1]
    xx = 0.0
    gap = 0.0
    for i in range(n):
        xx += x[bi, i] * x[bi, i]
        e = xhat[bi, i] - x[bi, i]
        gap += e * e
    uu = 0.0
    for j in range(u_hold.shape[1]):
        uu += u_hold[bi, j] * u_hold[bi, j]
    dd = 0.0
    for j in range(d_hat.shape[1]):
        dd += d_hat[bi, j] * d_hat[bi, j]
    thr = (one_minus_beta2[bi] * lminM * xx + lminR * uu - gamma2 * dd) / denom
    if thr <= 0.0:
        thr_nonpos[bi] += 1
    gap_out[bi] = gap
    thr_out[bi] = thr
    ev = gap >= upper_bar * thr and (t - last_event_t[bi]) >= dwell * (1.0 - 1e-9)
    ev_out[bi] = ev
    return ev


@njit(cache=True)
def count_event(bi, t, last_event_t, min_iet, sum_iet, events):
    """Book an event of game ``bi`` at time t: inter-event statistics and the event count."""
    iet = t - last_event_t[bi]
    if iet < min_iet[bi]:
        min_iet[bi] = iet
    sum_iet[bi] += iet
    last_event_t[bi] = t
    events[bi] += 1
