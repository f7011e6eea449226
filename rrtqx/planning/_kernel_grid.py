"""A uniform grid over the workspace for the planner's near and nearest queries (compiled).

Cells of side ``prm[4]`` from the lower corner ``prm[5:]``, ``st[7:10]`` cells per axis (one on the
third axis in the plane); each cell heads a list of node ids linked through ``S[17]``.  Points
outside the box fall in the border cells.  See :mod:`rrtqx.planning._rrtx_kernel` for the store.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx._jit import cached_njit

INF = math.inf

_NJ = cached_njit(deps=())


# ====================================================================== the node grid
@_NJ
def _cell_axis(prm, st, x, k):
    i = int(math.floor((x - prm[5 + k]) / prm[4]))
    m = st[7 + k]
    return 0 if i < 0 else (m - 1 if i >= m else i)


@_NJ
def grid_add(S, G, st, prm, v):
    X, nxt = S[0], S[17]
    c = 0
    for k in range(st[6]):
        c = c * st[7 + k] + _cell_axis(prm, st, X[v, k], k)
    nxt[v] = G[c]
    G[c] = v


@_NJ
def grid_fill(S, G, st, prm, ids):
    G[:] = -1
    for v in ids:
        grid_add(S, G, st, prm, v)


@_NJ
def _cell_range(prm, st, x, r, k):
    return _cell_axis(prm, st, x[k] - r, k), _cell_axis(prm, st, x[k] + r, k)


@_NJ
def sq_to_point(X, v, x, d):
    s = 0.0
    for c in range(d):
        t = X[v, c] - x[c]
        s += t * t
    return s


@_NJ
def grid_near(S, G, st, prm, x, r, out_ids, out_d):
    """The indexed nodes within r of x (written to out_ids, out_d); returns their count."""
    X, nxt = S[0], S[17]
    d = st[6]
    i0, i1 = _cell_range(prm, st, x, r, 0)
    j0, j1 = _cell_range(prm, st, x, r, 1)
    l0, l1 = (_cell_range(prm, st, x, r, 2) if d == 3 else (0, 0))
    ny = st[8]
    nz = st[9] if d == 3 else 1
    r2 = r * r
    m = 0
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            for l in range(l0, l1 + 1):
                v = G[(i * ny + j) * nz + l]
                while v >= 0:
                    s = sq_to_point(X, v, x, d)
                    if s <= r2:
                        out_ids[m] = v
                        out_d[m] = math.sqrt(s)
                        m += 1
                    v = nxt[v]
    return m


@_NJ
def _scan_cell(X, nxt, G, cell, x, d, best, bv):
    """The nearest of the best so far and the nodes listed in one cell."""
    v = G[cell]
    while v >= 0:
        s = sq_to_point(X, v, x, d)
        if s < best:
            best, bv = s, v
        v = nxt[v]
    return best, bv


@_NJ
def _scan_ring(X, nxt, G, ci, ring, nx, ny, nz, x, d, best, bv):
    """Visit only the cells at Chebyshev distance ``ring`` from ``ci`` (8 ring cells in the plane,
    about 26 ring^2 in space), so a search of R rings costs O(R^d) cells, not O(R^(d+1))."""
    for i in range(max(ci[0] - ring, 0), min(ci[0] + ring, nx - 1) + 1):
        edge_i = abs(i - ci[0]) == ring
        if d == 2 and not edge_i:  # a column inside the ring: its two ends only
            for j in (ci[1] - ring, ci[1] + ring):
                if 0 <= j < ny:
                    best, bv = _scan_cell(X, nxt, G, i * ny + j, x, d, best, bv)
            continue
        for j in range(max(ci[1] - ring, 0), min(ci[1] + ring, ny - 1) + 1):
            if edge_i or abs(j - ci[1]) == ring:
                for l in range(max(ci[2] - ring, 0), min(ci[2] + ring, nz - 1) + 1):
                    best, bv = _scan_cell(X, nxt, G, (i * ny + j) * nz + l, x, d, best, bv)
            else:  # inside the ring in i and j: its two faces in l only
                for l in (ci[2] - ring, ci[2] + ring):
                    if 0 <= l < nz:
                        best, bv = _scan_cell(X, nxt, G, (i * ny + j) * nz + l, x, d, best, bv)
    return best, bv


@_NJ
def grid_nearest(S, G, st, prm, x):
    """The indexed node nearest to x and its distance (-1, inf if none): rings of cells outwards."""
    X, nxt = S[0], S[17]
    d = st[6]
    h = prm[4]
    ci = np.zeros(3, dtype=np.int64)
    for k in range(d):
        ci[k] = _cell_axis(prm, st, x[k], k)
    nx, ny = st[7], st[8]
    nz = st[9] if d == 3 else 1
    best, bv = INF, -1
    ring = 0
    top = max(nx, ny, nz)
    while ring <= top:
        if ring == 0:
            best, bv = _scan_cell(X, nxt, G, (ci[0] * ny + ci[1]) * nz + ci[2], x, d, best, bv)
        else:
            best, bv = _scan_ring(X, nxt, G, ci, ring, nx, ny, nz, x, d, best, bv)
        # every cell beyond this ring is at least ring * h away from x
        if bv >= 0 and math.sqrt(best) <= ring * h:
            break
        ring += 1
    return bv, math.sqrt(best)
