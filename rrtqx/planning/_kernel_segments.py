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


# ====================================================================== exact segment tests
@_NJ
def segment_hits(O, p, q):
    """True if the closed segment [p, q] meets an obstacle (the tests of rrtqx.planning.geometry)."""
    cc, cr, pn, pbo, pbc, pbr = O
    d = p.shape[0]
    dd = 0.0
    for c in range(d):
        t = q[c] - p[c]
        dd += t * t
    L = math.sqrt(dd)
    if dd < 1e-300:
        dd = 1e-300
    for k in range(cr.shape[0]):
        r = cr[k]
        if not (r >= 0.0):
            continue  # a free slot
        ww = 0.0
        wd = 0.0
        for c in range(d):
            w = cc[k, c] - p[c]
            ww += w * w
            wd += w * (q[c] - p[c])
        if math.sqrt(ww) - r > L:
            continue
        t = wd / dd
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        e = 0.0
        for c in range(d):
            s = cc[k, c] - p[c] - t * (q[c] - p[c])
            e += s * s
        if e <= r * r:
            return True
    for k in range(pbr.shape[0]):
        r = pbr[k]
        if not (r >= 0.0):
            continue
        ww = 0.0
        for c in range(d):
            w = pbc[k, c] - p[c]
            ww += w * w
        if math.sqrt(ww) - r > L:
            continue
        lo, hi = 0.0, 1.0
        out = False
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
                out = True
                break
        if not out and lo <= hi:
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
