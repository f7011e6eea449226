"""The error gap (2) and the event trigger (41).

    e = xhat - x                                                                 (2)
    ||e||^2 >= upper_bar * [(1 - beta^2) lmin(M) ||x||^2 + lmin(R) ||u_d||^2 - gamma^2 ||d_hat||^2]
                          / [4 lmax(R) (L^2 + L1^2)]                             (41)

The paper fires an event when the gap reaches 95 % of the threshold (Section VI-A); a
non-positive threshold fires at every sample (recorded, so Zeno-like behaviour shows).
"""

from __future__ import annotations

import numpy as np

__all__ = ["trigger_threshold", "error_gap_sq", "TriggerConstants"]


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
