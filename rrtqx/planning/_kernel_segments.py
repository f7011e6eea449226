"""The exact, conservative segment and point tests of :mod:`rrtqx.planning.geometry`, compiled.

``O`` is the obstacle arrays of :class:`rrtqx.planning.geometry.ObstacleSet`: ball centres and hit
radii (the touching tolerance included), polygon/polytope normals and hit offsets (padded with
faces 0.x <= 1), their bounding balls.  A free slot has a NaN radius and is skipped.  Balls: the
distance from the centre to the segment; polygons and polytopes: Cyrus-Beck clipping.
"""

from __future__ import annotations

import math

from rrtqx._jit import cached_njit


_NJ = cached_njit(deps=())
#: the small helpers called once per pair or neighbour, inlined into their callers where numba compiles them: a call
#: that passes arrays updates each one's reference count twice, which cost more than these helpers' work
_NJ_INLINE = cached_njit(deps=(), inline="always")


# ====================================================================== exact segment tests
@_NJ_INLINE
def _length(p, q):
    """|q - p|^2 (at least 1e-300, the projections divide by it) and |q - p|."""
    dd = 0.0
    for c in range(p.shape[0]):
        t = q[c] - p[c]
        dd += t * t
    L = math.sqrt(dd)
    return (dd if dd >= 1e-300 else 1e-300), L


@_NJ_INLINE
def ball_hits(cc, cr, k, p, q, dd, L):
    """True if the closed segment [p, q] (squared length dd, length L) meets ball k (a free slot never)."""
    r = cr[k]
    if not (r >= 0.0):
        return False  # a free slot
    ww = 0.0
    wd = 0.0
    for c in range(p.shape[0]):
        w = cc[k, c] - p[c]
        ww += w * w
        wd += w * (q[c] - p[c])
    if math.sqrt(ww) - r <= L:
        t = wd / dd
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        e = 0.0
        for c in range(p.shape[0]):
            s = cc[k, c] - p[c] - t * (q[c] - p[c])
            e += s * s
        return e <= r * r
    return False


@_NJ
def polytope_hits(pn, pbo, pbc, pbr, k, p, q, L):
    """True if the closed segment [p, q] (length L) meets polygon/polytope k: Cyrus-Beck clipping."""
    r = pbr[k]
    if not (r >= 0.0):
        return False
    d = p.shape[0]
    ww = 0.0
    for c in range(d):
        w = pbc[k, c] - p[c]
        ww += w * w
    if math.sqrt(ww) - r > L:
        return False
    lo, hi = 0.0, 1.0
    for f in range(pn.shape[1]):
        num = pbo[k, f]
        den = 0.0
        for c in range(d):
            num -= pn[k, f, c] * p[c]
            den += pn[k, f, c] * (q[c] - p[c])
        if den < 0.0:
            t = num / den
            if t > lo:
                lo = t
        elif den > 0.0:
            t = num / den
            if t < hi:
                hi = t
        elif num < 0.0:
            return False
    return lo <= hi


@_NJ
def segment_hits(O, p, q):
    """True if the closed segment [p, q] meets an obstacle (the tests of rrtqx.planning.geometry)."""
    cc, cr, pn, pbo, pbc, pbr = O
    dd, L = _length(p, q)
    for k in range(cr.shape[0]):
        if ball_hits(cc, cr, k, p, q, dd, L):
            return True
    for k in range(pbr.shape[0]):
        if polytope_hits(pn, pbo, pbc, pbr, k, p, q, L):
            return True
    return False


@_NJ
def _balls_within(centres, radii, x, reach, out):
    """The slots k whose ball (``centres[k]``, ``radii[k]``) comes within ``reach`` of x, into ``out``; their count
    (a free slot's NaN radius fails the test)."""
    count = 0
    for k in range(radii.shape[0]):
        ww = 0.0
        for c in range(x.shape[0]):
            w = centres[k, c] - x[c]
            ww += w * w
        if math.sqrt(ww) - radii[k] <= reach:
            out[count] = k
            count += 1
    return count


@_NJ
def obstacles_within(O, x, reach, balls, polys):
    """The obstacles a segment from x of length <= reach can meet (their bounding balls come within reach of
    x): their slots in ``balls`` and ``polys``; returns the two counts.  :func:`segment_hits_among` over
    them equals :func:`segment_hits` for such segments, as every other obstacle fails the same test there."""
    cc, cr, pn, pbo, pbc, pbr = O
    return _balls_within(cc, cr, x, reach, balls), _balls_within(pbc, pbr, x, reach, polys)


@_NJ
def segment_hits_among(O, balls, nb, polys, npl, p, q):
    """:func:`segment_hits` over the obstacles ``balls[:nb]`` and ``polys[:npl]`` only."""
    cc, cr, pn, pbo, pbc, pbr = O
    dd, L = _length(p, q)
    for i in range(nb):
        if ball_hits(cc, cr, balls[i], p, q, dd, L):
            return True
    for i in range(npl):
        if polytope_hits(pn, pbo, pbc, pbr, polys[i], p, q, L):
            return True
    return False


@_NJ
def point_in(O, x):
    """True if the point lies in an obstacle (touching tolerance included)."""
    cc, cr, pn, pbo, pbc, pbr = O
    d = x.shape[0]
    for k in range(cr.shape[0]):
        r = cr[k]
        if not (r >= 0.0):
            continue
        s = 0.0
        for c in range(d):
            t = x[c] - cc[k, c]
            s += t * t
        if s <= r * r:
            return True
    for k in range(pbr.shape[0]):
        if not (pbr[k] >= 0.0):
            continue
        inside = True
        for f in range(pn.shape[1]):
            s = 0.0
            for c in range(d):
                s += pn[k, f, c] * x[c]
            if not (s <= pbo[k, f]):
                inside = False
                break
        if inside:
            return True
    return False
