"""The compiled hot path of RRT^X: the node store's procedures as numba functions over flat arrays.

One implementation of cull (Algorithm 3), rewire (4), reduceInconsistency (5), the parent search
and insertion (2, 6), the shrinking ball (7), updateLMC (14) and makeParentOf, with the queue
(:mod:`~rrtqx.planning._kernel_queue`), a grid of the nodes for near and nearest queries
(:mod:`~rrtqx.planning._kernel_grid`) and the exact segment tests of :mod:`rrtqx.planning.geometry`
(:mod:`~rrtqx.planning._kernel_segments`), which the cache of every function here depends on.  The
Python methods of :class:`rrtqx.planning.rrtx.RRTX` call these (event repair included); the main loop
runs here for whole blocks of samples.

The store, as the tuples the functions take (built by :class:`rrtqx.planning.rrtx_store.Store`):

``S`` (per node, capacity ``cap``)
    0 X (cap, d), 1 g, 2 lmc, 3 parent, 4 nr_max, 5 off, 6 n0len, 7 nr_head, 8 nr_tail,
    9 ch_head, 10 ch_next, 11 ch_prev, 12 orphan mask, 13 qpos (-1 when not queued),
    14 qheap (the heap's slots), 15 qk1, 16 qk2 (the stored key of a queued node),
    17 cell_next (the grid's lists), 18-21 scratch (ids, distances, twice), 22 emax (the longest of
    the node's own pairs N0, for the obstacle events' prefilter).
``P`` (per pair)
    0 pa, 1 pb (pair k is the edge {pa, pb}, pb in N0(pa), pa newer), 2 pnext (the next pair of
    pb's running list: the newer nodes that chose pb), 3 blocked, 4 culled (pa culled from Nr+(pb)).
``G``
    the grid's cell heads.
``st`` (int64)
    0 n, 1 pairs, 2 queue size, 3 start (-1 none), 4 start indexed, 5 blocked pairs, 6 d,
    7-9 cells per axis.
``prm`` (float64)
    0 delta, 1 epsilon, 2 gamma (ball constant), 3 r, 4 cell side, 5-7 lower corner.
``O``
    the obstacle arrays of :class:`rrtqx.planning.geometry.ObstacleSet`: ball centres and hit
    radii, polygon/polytope normals and hit offsets (padded), their bounding balls.  A free slot
    has a NaN radius and is skipped.

Neighbour lists (see :mod:`rrtqx.planning.rrtx`): N0(v) are the pairs ``off[v] ..
off[v] + n0len[v]``; the running lists of v are the pairs with ``pb == v`` linked from
``nr_head[v]`` in insertion order.  N+(v) = N0(v) U {pa of v's running pairs not culled};
N-(v) = {pa of v's running pairs} U {pb of v's own pairs not culled}.  Blocked pairs cost infinity.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx._jit import cached_njit
from rrtqx.planning import _kernel_grid, _kernel_queue, _kernel_segments
from rrtqx.planning._kernel_grid import sq_to_point, grid_add, grid_fill, grid_near, grid_nearest  # noqa: F401
from rrtqx.planning._kernel_queue import key_less, q_pop, q_push, q_push_key, q_remove  # noqa: F401
from rrtqx.planning._kernel_segments import obstacles_within, point_in, segment_hits, segment_hits_among  # noqa: F401

INF = math.inf

_NJ = cached_njit(deps=(_kernel_queue, _kernel_grid, _kernel_segments))
#: the small helpers called once per pair or neighbour, inlined into their callers where numba compiles them: a call
#: that passes arrays updates each one's reference count twice, which cost more than these helpers' work
_NJ_INLINE = cached_njit(deps=(_kernel_queue, _kernel_grid, _kernel_segments), inline="always")


# ====================================================================== children, makeParentOf
@_NJ
def ch_remove(S, p, v):
    head, nxt, prv = S[9], S[10], S[11]
    a, b = prv[v], nxt[v]
    if a >= 0:
        nxt[a] = b
    elif head[p] == v:
        head[p] = b
    if b >= 0:
        prv[b] = a
    prv[v] = -1
    nxt[v] = -1


@_NJ
def ch_add(S, p, v):
    head, nxt, prv = S[9], S[10], S[11]
    h = head[p]
    nxt[v] = h
    prv[v] = -1
    if h >= 0:
        prv[h] = v
    head[p] = v


@_NJ_INLINE
def _dist(X, a, b):
    s = 0.0
    for k in range(X.shape[1]):
        t = X[a, k] - X[b, k]
        s += t * t
    return math.sqrt(s)


@_NJ
def make_parent_of(S, p, v):
    X, parent, nr_max = S[0], S[3], S[4]
    old = parent[v]
    if old >= 0:
        ch_remove(S, old, v)
        # the old parent edge may be a running edge longer than r that cull kept
        do = _dist(X, v, old)
        if do > nr_max[v]:
            nr_max[v] = do
    parent[v] = p
    ch_add(S, p, v)


# ====================================================================== Algorithm 3
@_NJ
def cull_neighbors(S, P, prm, v):
    """Drop u from Nr+(v) when its length exceeds r (never the parent)."""
    X, parent, nr_max, nr_head = S[0], S[3], S[4], S[7]
    pa, pnext, pcull = P[0], P[2], P[4]
    r = prm[3] * (1.0 + 1e-9)  # saturated edges have length delta up to rounding
    if nr_max[v] <= r:
        return
    r2 = r * r
    p = parent[v]
    best = -1.0
    k = nr_head[v]
    while k >= 0:
        u = pa[k]
        s = 0.0
        for c in range(X.shape[1]):
            t = X[u, c] - X[v, c]
            s += t * t
        if s > r2:
            if u != p:
                pcull[k] = True
        elif s > best:
            best = s
        k = pnext[k]
    nr_max[v] = math.sqrt(best) if best >= 0.0 else 0.0


# ====================================================================== Algorithm 14
@_NJ_INLINE
def _sq(X, u, v):
    """|X[u] - X[v]|^2 (the square root of which is ``_dist(X, v, u)``, bit for bit)."""
    s = 0.0
    for c in range(X.shape[1]):
        t = X[u, c] - X[v, c]
        s += t * t
    return s


@_NJ_INLINE
def _cull_pair(pcull, k, u, p, s, r2, kept):
    """cullNeighbors (Algorithm 3) on one running pair k of v (length^2 s, parent p); returns the longest
    kept length^2 so far."""
    if s > r2:
        if u != p:
            pcull[k] = True
    elif s > kept:
        kept = s
    return kept


@_NJ
def update_lmc(S, P, prm, v):
    """Pick the best parent among N+(v) minus the orphans (no lmc reset; see rrtx).

    cullNeighbors(v) (Algorithm 3, its first line) runs in the same walk of v's running list: a pair's cull
    depends on that pair alone, so culling it just before reading it is culling the list first."""
    X, lmc, parent, nr_max, off, n0len, nr_head, orph = S[0], S[2], S[3], S[4], S[5], S[6], S[7], S[12]
    pa, pb, pnext, pblk, pcull = P[0], P[1], P[2], P[3], P[4]
    r = prm[3] * (1.0 + 1e-9)  # saturated edges have length delta up to rounding
    cull = nr_max[v] > r
    r2 = r * r
    p = parent[v]
    kept = -1.0
    best = INF
    bu = -1
    o = off[v]
    for k in range(o, o + n0len[v]):
        u = pb[k]
        if pblk[k] or parent[u] == v or orph[u]:
            continue
        c = _dist(X, v, u) + lmc[u]
        if c < best:
            best = c
            bu = u
    k = nr_head[v]
    while k >= 0:
        u = pa[k]
        if cull or not (pcull[k] or pblk[k]):
            s = _sq(X, u, v)
            if cull:
                kept = _cull_pair(pcull, k, u, p, s, r2, kept)
            if not pcull[k] and not pblk[k] and parent[u] != v and not orph[u]:
                c = math.sqrt(s) + lmc[u]
                if c < best:
                    best = c
                    bu = u
        k = pnext[k]
    if cull:
        nr_max[v] = math.sqrt(kept) if kept >= 0.0 else 0.0
    if bu >= 0 and best < lmc[v]:
        lmc[v] = best
        make_parent_of(S, bu, v)


# ====================================================================== Algorithm 4
@_NJ
def _adopt(S, st, prm, v, u, c):
    """u takes v as its parent at the lower lmc c, and is queued when that leaves it inconsistent.  Called
    only for a rewiring that happens: the call passes the node arrays, whose reference counts cost more than
    the test of lmc(u) > c that the caller makes for each in-neighbour."""
    g, qpos = S[1], S[13]
    S[2][u] = c
    make_parent_of(S, v, u)
    if g[u] > c + prm[1] or qpos[u] >= 0:
        q_push_key(S, st, u)


@_NJ
def rewire_neighbors(S, P, st, prm, v):
    """Offer v as parent to its in-neighbours when that lowers their lmc."""
    X, g, lmc, parent, off, n0len, nr_head = S[0], S[1], S[2], S[3], S[5], S[6], S[7]
    pa, pb, pnext, pblk, pcull = P[0], P[1], P[2], P[3], P[4]
    if not (g[v] > lmc[v] + prm[1]):
        return
    # cullNeighbors(v) (line 2) in the same walk of the running list, as in update_lmc
    r = prm[3] * (1.0 + 1e-9)
    cull = S[4][v] > r
    r2 = r * r
    kept = -1.0
    p = parent[v]
    k = nr_head[v]
    while k >= 0:
        u = pa[k]
        if cull or (not pblk[k] and u != p):
            s = _sq(X, u, v)
            if cull:
                kept = _cull_pair(pcull, k, u, p, s, r2, kept)
            if not pblk[k] and u != p:
                c = math.sqrt(s) + lmc[v]
                if lmc[u] > c:
                    _adopt(S, st, prm, v, u, c)
        k = pnext[k]
    if cull:
        S[4][v] = math.sqrt(kept) if kept >= 0.0 else 0.0
    o = off[v]
    for k in range(o, o + n0len[v]):
        u = pb[k]
        if not pcull[k] and not pblk[k] and u != p:
            c = _dist(X, v, u) + lmc[v]
            if lmc[u] > c:
                _adopt(S, st, prm, v, u, c)


# ====================================================================== Algorithm 5
@_NJ
def reduce_inconsistency(S, P, st, prm, full, b):
    """Pop Q until v_bot (b, -1 for none) is consistent, or Q is empty; returns the pops."""
    g, lmc, qpos, heap, k1, k2 = S[1], S[2], S[13], S[14], S[15], S[16]
    eps = prm[1]
    full = full or b < 0
    pops = 0
    while st[2] > 0:
        if not full:
            t = heap[0]
            bk1 = g[b] if g[b] < lmc[b] else lmc[b]
            if not (key_less(k1[t], k2[t], bk1, g[b]) or lmc[b] != g[b] or g[b] == INF or qpos[b] >= 0):
                break
        v = q_pop(S, st)
        pops += 1
        if g[v] > lmc[v] + eps:
            update_lmc(S, P, prm, v)
            rewire_neighbors(S, P, st, prm, v)
        g[v] = lmc[v]
    return pops


# ====================================================================== Algorithms 2, 6, 7
@_NJ
def shrinking_ball_radius(st, prm):
    n = st[0]
    r = prm[2] * (math.log(1.0 + n) / n) ** (1.0 / st[6]) if n > 0 else INF
    prm[3] = r if r < prm[0] else prm[0]
    return prm[3]


@_NJ
def extend(S, P, G, O, st, prm, x, ids, dist, m):
    """findParent over the free near set (ids[:m], dist[:m]) of x, insert, record neighbours.

    Returns the new node, -1 when no parent was found, -2 when the pair store is full (nothing
    changed: grow it and call again).
    """
    X, g, lmc, parent, nr_max, off, n0len, nr_head, nr_tail = S[0], S[1], S[2], S[3], S[4], S[5], S[6], S[7], S[8]
    fid, fd = S[20], S[21]
    pa, pb, pnext = P[0], P[1], P[2]
    # only the obstacles within the longest candidate edge of x can meet an edge from x
    reach = prm[3]
    for i in range(m):
        if dist[i] > reach:
            reach = dist[i]
    balls = np.empty(O[1].shape[0], dtype=np.int64)
    polys = np.empty(O[5].shape[0], dtype=np.int64)
    nb, npl = obstacles_within(O, x, reach * (1.0 + 1e-9), balls, polys)
    clear = nb == 0 and npl == 0  # no obstacle within reach: every edge from x is free, no test is called
    f = 0
    for i in range(m):
        u = ids[i]
        if clear or not segment_hits_among(O, balls, nb, polys, npl, x, X[u]):
            fid[f] = u
            fd[f] = dist[i]
            f += 1
    s = st[3]
    if st[4] == 0:
        ds = 0.0
        for c in range(x.shape[0]):
            t = X[s, c] - x[c]
            ds += t * t
        ds = math.sqrt(ds)
        if ds <= prm[3] and (clear or not segment_hits_among(O, balls, nb, polys, npl, x, X[s])):
            fid[f] = s
            fd[f] = ds
            f += 1
    if f == 0:
        return -1
    if st[1] + f > pa.shape[0]:
        return -2
    best, k = INF, -1
    for i in range(f):
        c = fd[i] + lmc[fid[i]]
        if c < best:
            best, k = c, i
    if k < 0:
        return -1
    v = st[0]
    st[0] = v + 1
    X[v] = x
    g[v] = INF
    lmc[v] = best
    parent[v] = -1
    nr_max[v] = 0.0
    nr_head[v] = -1
    nr_tail[v] = -1
    S[9][v] = -1
    S[12][v] = False
    S[13][v] = -1
    p = fid[k]
    parent[v] = p
    ch_add(S, p, v)
    emax = S[22]
    emax[v] = 0.0
    k0 = st[1]
    off[v] = k0
    n0len[v] = f
    for i in range(f):
        u = fid[i]
        j = k0 + i
        pa[j] = v
        pb[j] = u
        pnext[j] = -1
        P[3][j] = False
        P[4][j] = False
        if nr_tail[u] >= 0:
            pnext[nr_tail[u]] = j
        else:
            nr_head[u] = j
        nr_tail[u] = j
        if fd[i] > nr_max[u]:
            nr_max[u] = fd[i]
        if fd[i] > emax[v]:
            emax[v] = fd[i]
    st[1] = k0 + f
    grid_add(S, G, st, prm, v)
    # new node: its in-neighbours are exactly N0-(v)
    rewire_neighbors(S, P, st, prm, v)
    g[v] = lmc[v]
    if st[4] == 0 and parent[s] >= 0:
        grid_add(S, G, st, prm, s)
        st[4] = 1
    return v


@_NJ
def step(S, P, G, O, st, prm, x, bot):
    """One iteration of Algorithm 2 for the sample x; returns the new node, -1 (rejected) or -2."""
    X, ids, dist = S[0], S[18], S[19]
    r = shrinking_ball_radius(st, prm)
    m = grid_near(S, G, st, prm, x, r, ids, dist)
    if m == 0:
        nn, dn = grid_nearest(S, G, st, prm, x)
        if dn > prm[0]:
            sc = prm[0] / dn
            y = np.empty_like(x)
            for c in range(x.shape[0]):
                y[c] = X[nn, c] + (x[c] - X[nn, c]) * sc
            x = y
        m = grid_near(S, G, st, prm, x, r, ids, dist)
        seen = False
        for i in range(m):
            if ids[i] == nn:
                seen = True
        if not seen:
            ids[m] = nn
            dist[m] = math.sqrt(sq_to_point(X, nn, x, x.shape[0]))
            m += 1
    if point_in(O, x):
        return -1
    v = extend(S, P, G, O, st, prm, x, ids, dist, m)
    if v >= 0:
        reduce_inconsistency(S, P, st, prm, False, bot)
    return v


@_NJ
def grow(S, P, G, O, st, prm, pts, bot, pair_room):
    """Run the main loop over the samples ``pts`` in order; stop early when fewer than
    ``pair_room`` pairs are left or the node store is full.  Returns the samples consumed."""
    cap = S[1].shape[0]
    for j in range(pts.shape[0]):
        if st[0] + 2 > cap or st[1] + pair_room > P[0].shape[0]:
            return j
        v = step(S, P, G, O, st, prm, pts[j], bot)
        if v == -2:
            return j
    return pts.shape[0]


# ====================================================================== reading the lists
@_NJ
def out_neighbors(S, P, v):
    """N+(v): N0(v), then the running out-neighbours not culled."""
    off, n0len, nr_head = S[5], S[6], S[7]
    pa, pb, pnext, pcull = P[0], P[1], P[2], P[4]
    out = S[18]
    m = 0
    for k in range(off[v], off[v] + n0len[v]):
        out[m] = pb[k]
        m += 1
    k = nr_head[v]
    while k >= 0:
        if not pcull[k]:
            out[m] = pa[k]
            m += 1
        k = pnext[k]
    return out[:m].copy()


@_NJ
def in_neighbors(S, P, v):
    """N-(v): the running in-neighbours, then N0(v) minus those that culled v."""
    off, n0len, nr_head = S[5], S[6], S[7]
    pa, pb, pnext, pcull = P[0], P[1], P[2], P[4]
    out = S[18]
    m = 0
    k = nr_head[v]
    while k >= 0:
        out[m] = pa[k]
        m += 1
        k = pnext[k]
    for k in range(off[v], off[v] + n0len[v]):
        if not pcull[k]:
            out[m] = pb[k]
            m += 1
    return out[:m].copy()


@_NJ
def running_pairs(S, P, v):
    """The pair ids of v's running list (the newer nodes that chose v), in insertion order."""
    pnext = P[2]
    out = S[18]
    m = 0
    k = S[7][v]
    while k >= 0:
        out[m] = k
        m += 1
        k = pnext[k]
    return out[:m].copy()


@_NJ
def pairs_of(S, P, nodes):
    """Ids of the pairs with an end point in ``nodes`` (own N0 pairs, then running ones; may repeat)."""
    off, n0len, nr_head = S[5], S[6], S[7]
    pnext = P[2]
    tot = 0
    for v in nodes:
        tot += n0len[v]
        k = nr_head[v]
        while k >= 0:
            tot += 1
            k = pnext[k]
    out = np.empty(tot, dtype=np.int64)
    m = 0
    for v in nodes:
        for k in range(off[v], off[v] + n0len[v]):
            out[m] = k
            m += 1
        k = nr_head[v]
        while k >= 0:
            out[m] = k
            m += 1
            k = pnext[k]
    return out


@_NJ
def children_of(S, v):
    nxt = S[10]
    m = 0
    c = S[9][v]
    while c >= 0:
        m += 1
        c = nxt[c]
    out = np.empty(m, dtype=np.int64)
    c = S[9][v]
    m = 0
    while c >= 0:
        out[m] = c
        m += 1
        c = nxt[c]
    return out


@_NJ
def parent_chain(parent, v, steps):
    """v and its ancestors up the tree, at most ``steps`` parent steps (the path's nodes when it ends at the goal)."""
    out = np.empty(steps + 1, dtype=np.int64)
    out[0] = v
    m = 1
    for _ in range(steps):
        p = parent[v]
        if p < 0:
            break
        out[m] = p
        m += 1
        v = p
    return out[:m]


@_NJ
def detach_orphans(S, O):
    """Lines 4-7 of Algorithm 9 on the tree's links: every orphan leaves its parent's children
    (orphan parents' lists are dropped whole) and has no parent."""
    parent, orph = S[3], S[12]
    for v in O:
        p = parent[v]
        if p >= 0 and not orph[p]:
            ch_remove(S, p, v)
    for v in O:
        S[9][v] = -1
        S[10][v] = -1
        S[11][v] = -1
        parent[v] = -1


@_NJ
def attach(S, vs, ps):
    """Make ps[i] the parent of vs[i] (vs parentless)."""
    for i in range(vs.shape[0]):
        S[3][vs[i]] = ps[i]
        ch_add(S, ps[i], vs[i])


# ====================================================================== obstacle events (Algorithms 11, 12)
@_NJ_INLINE
def _seg_sq_dist(X, a, b, c):
    """Squared distance from the point c to the segment [X[a], X[b]]."""
    dd = 0.0
    wd = 0.0
    for q in range(c.shape[0]):
        e = X[b, q] - X[a, q]
        dd += e * e
        wd += (c[q] - X[a, q]) * e
    t = wd / dd if dd > 0.0 else 0.0
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    s = 0.0
    for q in range(c.shape[0]):
        e = c[q] - X[a, q] - t * (X[b, q] - X[a, q])
        s += e * e
    return s


@_NJ
def pairs_hit(S, P, G, st, prm, O1, c, R, blocked_only):
    """Ids of the pairs that the obstacle ``O1`` (the obstacle arrays of one shape, inside the ball of
    centre ``c`` and radius ``R``) meets, each once; with ``blocked_only`` only the pairs already blocked.

    A pair is visited from its newer end pa, whose own pairs N0 are contiguous: only the nodes within
    ``R + delta`` of ``c`` (no edge is longer than delta) whose longest own edge reaches the ball, and
    only the edges that pass within ``R`` of ``c``, get the exact test.
    """
    X, off, n0len, emax = S[0], S[5], S[6], S[22]
    pb, pblk = P[1], P[3]
    ids, dist = S[18], S[19]
    rad = R + prm[0] * (1.0 + 1e-9)
    tol = 1e-9 * (1.0 + rad)
    R2 = (R + tol) * (R + tol)
    m = grid_near(S, G, st, prm, c, rad, ids, dist)
    out = np.empty(64, dtype=np.int64)
    f = 0
    for i in range(m):
        w = ids[i]
        if dist[i] - R > emax[w] + tol:
            continue  # no own edge of w is long enough to reach the shape's ball
        for k in range(off[w], off[w] + n0len[w]):
            if blocked_only and not pblk[k]:
                continue
            z = pb[k]
            if _seg_sq_dist(X, w, z, c) > R2 or not segment_hits(O1, X[w], X[z]):
                continue
            if f == out.shape[0]:
                grown = np.empty(2 * f, dtype=np.int64)
                grown[:f] = out
                out = grown
            out[f] = k
            f += 1
    return out[:f].copy()


@_NJ
def pairs_hit_any(S, P, O, pids):
    """For each pair id, whether some obstacle of ``O`` meets the edge."""
    X, pa, pb = S[0], P[0], P[1]
    out = np.zeros(pids.shape[0], dtype=np.bool_)
    for i in range(pids.shape[0]):
        out[i] = segment_hits(O, X[pa[pids[i]]], X[pb[pids[i]]])
    return out


@_NJ
def cull_many(S, P, prm, ids):
    for v in ids:
        cull_neighbors(S, P, prm, v)


@_NJ
def update_and_queue(S, P, st, prm, ids):
    """updateLMC of each node, then verifyQueue when it became inconsistent (else refresh its key)."""
    g, lmc, qpos = S[1], S[2], S[13]
    for v in ids:
        update_lmc(S, P, prm, v)
        if lmc[v] != g[v] or qpos[v] >= 0:
            q_push_key(S, st, v)
