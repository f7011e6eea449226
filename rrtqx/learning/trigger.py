"""The error gap (2) and the event trigger (41).

    e = xhat - x                                                                 (2)
    ||e||^2 >= upper_bar * [(1 - beta^2) lmin(M) ||x||^2 + lmin(R) ||u_d||^2 - gamma^2 ||d_hat||^2]
                          / [4 lmax(R) (L^2 + L1^2)]                             (41)

The paper fires an event when the gap reaches 95 % of the threshold (Section VI-A); a
non-positive threshold fires at every sample (recorded, so Zeno-like behaviour shows).

**Time regularisation (the dwell).** (41) as printed compares the gap with a threshold that
vanishes with the state, and with measurement noise in the gap it fires at most samples (measured:
events at 62-87 % of the samples on random games with exact data, 75-92 % at 1 % noise). The
*dwell* lets no event fire sooner than ``dwell`` seconds after the previous one: the
time-regularised event-triggered control of W. P. M. H. Heemels, M. C. F. Donkers and A. R. Teel,
"Periodic event-triggered control for linear systems", IEEE TAC 58(4), 2013, and of
D. Tallapragada and N. Chopra, "Event-triggered dynamic output feedback control for LTI
systems", CDC 2012 (a minimum inter-event time). It bounds the event rate by ``dt / dwell``
whatever the data. The consistent learner's default is ``DEFAULT_DWELL_SAMPLES`` samples
(event rate <= 1/8); the paper's learner keeps (41) as printed unless a dwell is set.
"""

from __future__ import annotations

import numpy as np

__all__ = ["trigger_threshold", "error_gap_sq", "TriggerConstants", "DEFAULT_DWELL_SAMPLES", "default_dwell"]

#: The consistent learner's default dwell in samples: an event rate of at most 1/8 (12.5 %), inside the
#: verdict's 20 %; measured to leave every preset's and 24 random games' learned gains unchanged.
DEFAULT_DWELL_SAMPLES = 8


def default_dwell(dwell: float | None, dt: float, samples: int = DEFAULT_DWELL_SAMPLES) -> float:
    """The dwell in seconds: ``dwell`` when it is given, else ``samples`` sampling steps."""
    return float(dwell) if dwell is not None else samples * float(dt)


class TriggerConstants:
    """Pre-computed constants of (41).

    Parameters
    ----------
    M, R : ndarray
        Cost weights.
    gamma : float
        Attenuation level.
    beta : float or ndarray
        Bandwidth parameter(s) in [0, 1) (an array gives one per run of a batch).
    L, L1 : float
        Lipschitz constants.
    upper_bar : float
        Fraction of the threshold that fires an event.
    """

    def __init__(self, M, R, gamma, beta, L, L1, upper_bar):
        self.lmin_M = float(np.linalg.eigvalsh(M)[0])
        wR = np.linalg.eigvalsh(R)
        self.lmin_R, self.lmax_R = float(wR[0]), float(wR[-1])
        self.gamma2 = float(gamma) ** 2
        self.one_minus_beta2 = 1.0 - np.asarray(beta, dtype=float) ** 2
        self.denominator = 4.0 * self.lmax_R * (L**2 + L1**2)
        self.upper_bar = float(upper_bar)


def trigger_threshold(c: TriggerConstants, x_sq, u_sq, d_sq):
    """Right-hand side of (41) for squared norms of x, u_d and d_hat (broadcasting)."""
    return (c.one_minus_beta2 * c.lmin_M * x_sq + c.lmin_R * u_sq - c.gamma2 * d_sq) / c.denominator


def error_gap_sq(xhat, x):
    """||e||^2 with e = xhat - x of (2), over the last axis."""
    e = xhat - x
    return np.einsum("...i,...i->...", e, e)
