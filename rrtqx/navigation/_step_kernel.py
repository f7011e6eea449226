"""Compiled arithmetic of one navigation step (:meth:`rrtqx.navigation.navigator.Navigator.act_and_learn`).

The navigator runs Algorithm 1 line 7 at every step of every vehicle; its arithmetic on vectors of
six numbers costs far less than the NumPy calls that would carry it, so it is one compiled call here.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["stage", "norm", "kinodynamic_distance_3d"]


@njit(cache=True)
def _quad(v, W):
    s = 0.0
    for i in range(v.shape[0]):
        r = 0.0
        for j in range(v.shape[0]):
            r += W[i, j] * v[j]
        s += v[i] * r
    return s


@njit(cache=True)
def stage(x, xa, xb, u, d, M, R, gamma2, h, bound):
    """One step's check and running cost: ``(ok, cost, energy)``.

    ``ok``: every component of the state ``x`` reached is finite and at most ``bound`` in modulus (else
    the step diverged); ``cost = h/2 (xm'M xm + u'R u - gamma^2 d'd)`` with ``xm = (xa + xb)/2`` the
    midpoint of the step's error states (the game's running cost (3) by the midpoint rule); ``energy =
    h u'u``.
    """
    ok = True
    for i in range(x.shape[0]):
        if not abs(x[i]) <= bound:
            ok = False
    xm = 0.5 * (xa + xb)
    dd = 0.0
    for i in range(d.shape[0]):
        dd += d[i] * d[i]
    uu = 0.0
    for i in range(u.shape[0]):
        uu += u[i] * u[i]
    cost = 0.5 * h * (_quad(xm, M) + _quad(u, R) - gamma2 * dd)
    return ok, cost, h * uu


@njit(cache=True)
def norm(v):
    """The Euclidean norm of a vector."""
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return math.sqrt(s)


@njit(cache=True)
def kinodynamic_distance_3d(a, b):
    """The kinodynamic distance (7) in space for one pair of states: ``|a x b| / |a|`` on the positions (0
    when ``a`` has none)."""
    cx, cy, cz = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
    cross = math.sqrt(cx * cx + cy * cy + cz * cz)
    d0 = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    return cross / d0 if d0 > 0 else 0.0
