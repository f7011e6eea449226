"""RRT^X's obstacle-event repair compiled: addNewObstacle's cut and verifyOrphan (Algorithms 12, 10),
removeObstacle's restore (11), and propagateDescendants with the batch repair of the orphaned region
(Algorithm 9 and :meth:`rrtqx.planning.rrtx_events.ObstacleEvents._repair_orphans`), as numba
functions over the planner's store.

The store tuples ``S``, ``P``, ``st``, ``prm`` and ``O`` are those of
:mod:`rrtqx.planning._rrtx_kernel`.  The repair's search is a binary-heap Dijkstra over the orphans
(:func:`reattach`): its heap is one of its own, of ``(lmc, node)`` entries with stale ones skipped, not
the planner's queue Q, which keeps the nodes it holds.  Every function here costs in the size of the
affected region (the cut or restored edges, the orphans and their edges), never in the graph's size.
The pure-Python reference of these kernels is the paper's queue-based repair
(``batch_repair = False``), which the tests compare them with.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx._jit import cached_njit
from rrtqx.planning import _kernel_grid, _kernel_queue, _kernel_segments, _rrtx_kernel
from rrtqx.planning._kernel_queue import q_push_key, q_remove
from rrtqx.planning._kernel_segments import segment_hits
from rrtqx.planning._rrtx_kernel import _dist, ch_add, cull_neighbors, detach_orphans, update_and_queue

INF = math.inf
GOAL = 0

_DEPS = (_rrtx_kernel, _kernel_queue, _kernel_grid, _kernel_segments)
_NJ = cached_njit(deps=_DEPS)
#: the search's helpers, inlined into it (a call that passes the store's tuples costs more than their work)
_INLINE = cached_njit(deps=_DEPS, inline="always")


@_NJ
def _room_for(buf, size, keep):
    """``buf`` with room for ``size`` entries, its first ``keep`` kept (at least doubled when it grows)."""
    if size <= buf.shape[0]:
        return buf
    out = np.empty(max(2 * buf.shape[0], size), dtype=buf.dtype)
    out[:keep] = buf[:keep]
    return out


# ====================================================================== Algorithms 12 and 10
@_NJ
def verify_orphan(S, st, v, out, m):
    """Algorithm 10: take v off Q and put it in V^c_T (the mask, and ``out[m]`` when new); the new m."""
    q_remove(S, st, v)
    if not S[12][v]:
        S[12][v] = True
        out[m] = v
        m += 1
    return m


@_NJ
def cut_pairs(S, P, st, pids):
    """Lines 3-5 of Algorithm 12 for the pairs ``pids`` an obstacle meets: d_pi <- infinity (the pair is
    blocked) and verifyOrphan of each end whose parent edge it is.  Returns the new orphans (the newer
    ends first, then the older ones, each in the order of ``pids``)."""
    pa, pb, pblk = P[0], P[1], P[3]
    parent = S[3]
    out = np.empty(2 * pids.shape[0], dtype=np.int64)
    m = 0
    for k in pids:
        if not pblk[k]:
            pblk[k] = True
            st[5] += 1
    for k in pids:
        if parent[pa[k]] == pb[k]:
            m = verify_orphan(S, st, pa[k], out, m)
    for k in pids:
        if parent[pb[k]] == pa[k]:
            m = verify_orphan(S, st, pb[k], out, m)
    return out[:m].copy()


# ====================================================================== Algorithm 11
@_NJ
def restore_pairs(S, P, st, prm, O, pids):
    """Lines 2-7 of Algorithm 11 for the blocked pairs ``pids`` the vanished obstacle met: the pairs no
    obstacle of ``O`` meets are unblocked, and each of their end points (ascending ids) gets updateLMC
    and verifyQueue when it became inconsistent.  Returns the number of pairs restored."""
    X, pa, pb, pblk = S[0], P[0], P[1], P[3]
    ends = np.empty(2 * pids.shape[0], dtype=np.int64)
    m = 0
    for k in pids:
        if not segment_hits(O, X[pa[k]], X[pb[k]]):
            if pblk[k]:
                pblk[k] = False
                st[5] -= 1
            ends[m] = pa[k]
            ends[m + 1] = pb[k]
            m += 2
    if m:
        update_and_queue(S, P, st, prm, np.unique(ends[:m]))
    return m // 2


# ====================================================================== Algorithms 11 and 12 for moved balls
@_NJ
def restore_balls(S, P, st, prm, O, slots, centres, radii, pids, off):
    """removeObstacle with a replacement (Algorithm 11) for balls that moved, one after another, as
    :func:`restore_pairs` one ball at a time: ball i takes its new centre and hit radius in its own slot
    ``slots[i]`` of ``O`` (the balls after it are still where they were), then the blocked pairs it met
    (``pids[off[i]:off[i + 1]]``) that no obstacle meets are restored (when any pair is blocked)."""
    cc, cr = O[0], O[1]
    for i in range(slots.shape[0]):
        k = slots[i]
        for c in range(cc.shape[1]):
            cc[k, c] = centres[i, c]
        cr[k] = radii[i]
        if off[i + 1] > off[i] and st[5] != 0:
            restore_pairs(S, P, st, prm, O, pids[off[i]:off[i + 1]])


@_NJ
def cut_balls(S, P, G, st, prm, centres, radii, none, robot, bot, test_robot):
    """addNewObstacle (Algorithm 12) for balls, one after another, as :func:`_rrtx_kernel.pairs_hit` and
    :func:`cut_pairs` one ball at a time: ball i (centre ``centres[i]``, hit radius ``radii[i]``; with the
    empty polytope arrays ``none``, the shape arrays of that one ball) blocks the pairs it meets and
    orphans the ends whose parent edge they are.  Returns the pairs each met (concatenated, with the
    offsets ``off``), the new orphans (concatenated in the balls' order) and whether a ball meets the
    robot's segment to ``bot`` (tested when ``test_robot``)."""
    nb = centres.shape[0]
    off = np.zeros(nb + 1, dtype=np.int64)
    met = np.empty(16 * nb, dtype=np.int64)
    orphans = np.empty(16, dtype=np.int64)
    m = 0
    hit_robot = False
    for i in range(nb):
        one = (centres[i:i + 1], radii[i:i + 1], none[0], none[1], none[2], none[3])
        pid = _rrtx_kernel.pairs_hit(S, P, G, st, prm, one, centres[i], radii[i], False)
        off[i + 1] = off[i] + pid.shape[0]
        met = _room_for(met, off[i + 1], off[i])
        met[off[i]:off[i + 1]] = pid
        if pid.shape[0]:
            cut = cut_pairs(S, P, st, pid)
            orphans = _room_for(orphans, m + cut.shape[0], m)
            orphans[m:m + cut.shape[0]] = cut
            m += cut.shape[0]
        if test_robot and segment_hits(one, robot, bot):
            hit_robot = True
    return met[:off[nb]].copy(), off, orphans[:m].copy(), hit_robot


# ====================================================================== Algorithm 9, batch repair
@_NJ
def orphan_closure(S, seeds):
    """Line 1 of Algorithm 9: V^c_T closed over descendants (breadth first over the children lists),
    marked in the orphan mask; the goal is never an orphan.  Returns V^c_T sorted."""
    orph, head, nxt = S[12], S[9], S[10]
    out = np.empty(2 * seeds.shape[0] + 16, dtype=np.int64)
    m = 0
    for v in seeds:
        if v != GOAL:
            orph[v] = True
            out = _room_for(out, m + 1, m)
            out[m] = v
            m += 1
    k = 0
    while k < m:
        c = head[out[k]]
        while c >= 0:
            if not orph[c]:
                orph[c] = True
                out = _room_for(out, m + 1, m)
                out[m] = c
                m += 1
            c = nxt[c]
        k += 1
    return np.sort(out[:m])


@_NJ
def leave_queue(S, st, O):
    """The orphans leave Q; returns those that were in it (in the order of ``O``)."""
    out = np.empty(O.shape[0], dtype=np.int64)
    m = 0
    for v in O:
        if q_remove(S, st, v):
            out[m] = v
            m += 1
    return out[:m].copy()


@_NJ
def cull_boundary(S, P, prm, O):
    """Cull (Algorithm 3) the nodes the queue-based repair would pop next to V^c_T: the non-orphans with a
    finite lmc in N+(v) (blocked edges included) of an orphan v.  An orphan's parent is one of them: I4
    keeps it in N+(v), and v's culls spare it.  Their culls change no edge the search over the orphans
    reads (only the boundary nodes' own running lists)."""
    lmc, off, n0len, nr_head, orph = S[2], S[5], S[6], S[7], S[12]
    pa, pb, pnext, pcull = P[0], P[1], P[2], P[4]
    for v in O:
        for k in range(off[v], off[v] + n0len[v]):
            u = pb[k]
            if not orph[u] and lmc[u] < INF:
                cull_neighbors(S, P, prm, u)
        k = nr_head[v]
        while k >= 0:
            u = pa[k]
            if not pcull[k] and not orph[u] and lmc[u] < INF:
                cull_neighbors(S, P, prm, u)
            k = pnext[k]


@_NJ
def release_orphans(S, O):
    """Lines 4-7 of Algorithm 9: every orphan leaves the tree with g = lmc = infinity; its old parent
    edge was exempt from culling, so the cull bound nr_max covers it again."""
    X, g, lmc, parent, nr_max = S[0], S[1], S[2], S[3], S[4]
    for v in O:
        p = parent[v]
        if p >= 0:
            d = _dist(X, v, p)
            if d > nr_max[v]:
                nr_max[v] = d
    detach_orphans(S, O)
    for v in O:
        g[v] = INF
        lmc[v] = INF


# ====================================================================== the search: a binary heap
@_INLINE
def _push(hk, hv, n, key, v):
    """Push (key, v) on the binary heap ``hk``/``hv`` of n entries (the caller leaves room)."""
    i = n
    while i > 0:
        j = (i - 1) >> 1
        if hk[j] <= key:
            break
        hk[i] = hk[j]
        hv[i] = hv[j]
        i = j
    hk[i] = key
    hv[i] = v


@_INLINE
def _pop(hk, hv, n):
    """Remove the top of the heap of n entries; returns its (key, v)."""
    key, v = hk[0], hv[0]
    n -= 1
    lk, lv = hk[n], hv[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and hk[c + 1] < hk[c]:
            c += 1
        if hk[c] >= lk:
            break
        hk[i] = hk[c]
        hv[i] = hv[c]
        i = c
    if n > 0:
        hk[i] = lk
        hv[i] = lv
    return key, v


@_INLINE
def _offer(X, lmc, parent, hk, hv, n, lu, u, v):
    """Relax the edge v -> u (u settled with lmc lu, v an unsettled orphan); returns the heap's size."""
    c = lu + _dist(X, v, u)
    if c < lmc[v]:
        lmc[v] = c
        parent[v] = u
        _push(hk, hv, n, c, v)
        n += 1
    return n


@_INLINE
def _best_boundary_edge(S, P, v):
    """min over u in N+(v) outside V^c_T with a finite lmc, over unblocked edges, of d_pi(v, u) + lmc(u),
    its minimiser (-1 for none), and the number of v's pairs."""
    X, lmc, off, n0len, nr_head, orph = S[0], S[2], S[5], S[6], S[7], S[12]
    pa, pb, pnext, pblk, pcull = P[0], P[1], P[2], P[3], P[4]
    best, bu = INF, -1
    for k in range(off[v], off[v] + n0len[v]):
        u = pb[k]
        if not pblk[k] and not orph[u] and lmc[u] < INF:
            c = lmc[u] + _dist(X, v, u)
            if c < best:
                best, bu = c, u
    deg = n0len[v]
    k = nr_head[v]
    while k >= 0:
        u = pa[k]
        if not pblk[k] and not pcull[k] and not orph[u] and lmc[u] < INF:
            c = lmc[u] + _dist(X, v, u)
            if c < best:
                best, bu = c, u
        deg += 1
        k = pnext[k]
    return best, bu, deg


@_INLINE
def _settle(S, P, hk, hv, n, u):
    """Relax every unsettled orphan of N-(u) (the newer nodes that chose u, u in their N0+, and u's own
    pairs whose older end did not cull u, u in its Nr+) over unblocked edges; returns the heap's size."""
    X, lmc, parent, off, n0len, nr_head, orph = S[0], S[2], S[3], S[5], S[6], S[7], S[12]
    pa, pb, pnext, pblk, pcull = P[0], P[1], P[2], P[3], P[4]
    lu = lmc[u]
    k = nr_head[u]
    while k >= 0:
        v = pa[k]
        if not pblk[k] and orph[v]:
            n = _offer(X, lmc, parent, hk, hv, n, lu, u, v)
        k = pnext[k]
    for k in range(off[u], off[u] + n0len[u]):
        v = pb[k]
        if not pblk[k] and not pcull[k] and orph[v]:
            n = _offer(X, lmc, parent, hk, hv, n, lu, u, v)
    return n


@_NJ
def reattach(S, P, O):
    """The Dijkstra search of the batch repair over the released orphans O (all with lmc = infinity and
    no parent; the orphan mask marks the unsettled ones): each orphan v reached gets
    ``lmc(v) = min_{u in N+(v)} d_pi(v, u) + lmc(u)``, the minimiser as p+(v) and g(v) = lmc(v).  Each
    orphan starts from its best edge to a non-orphan with a finite lmc; a settled orphan u relaxes the
    orphans of N-(u).  The heap holds (lmc, node) entries, a stale one skipped when popped; an orphan is
    pushed once to start and at most once per pair at it after, which sizes the heap.  Returns the orphans
    reached, in the order they were settled."""
    lmc, parent, orph = S[2], S[3], S[12]
    start = np.empty(O.shape[0], dtype=np.float64)
    via = np.empty(O.shape[0], dtype=np.int64)
    room = O.shape[0]
    for i in range(O.shape[0]):
        start[i], via[i], deg = _best_boundary_edge(S, P, O[i])
        room += deg
    hk = np.empty(room, dtype=np.float64)
    hv = np.empty(room, dtype=np.int64)
    n = 0
    for i in range(O.shape[0]):
        if via[i] >= 0:
            v = O[i]
            lmc[v] = start[i]
            parent[v] = via[i]
            _push(hk, hv, n, start[i], v)
            n += 1
    done = np.empty(O.shape[0], dtype=np.int64)
    m = 0
    while n > 0:
        key, u = _pop(hk, hv, n)
        n -= 1
        if not orph[u] or key > lmc[u]:
            continue  # settled already, or a stale entry
        orph[u] = False
        done[m] = u
        m += 1
        n = _settle(S, P, hk, hv, n, u)
    for i in range(m):
        v = done[i]
        S[1][v] = lmc[v]
        ch_add(S, parent[v], v)
    return done[:m].copy()


@_NJ
def repair_orphans(S, P, st, prm, seeds):
    """Algorithm 9 with the batch repair (the steps of
    :meth:`rrtqx.planning.rrtx_events.ObstacleEvents._repair_orphans`): close V^c_T over descendants,
    take it off Q, release it, re-attach it by :func:`reattach`, cull the nodes the queue-based repair
    would pop, put back on Q (with g = infinity) the re-attached orphans that were in it, clear the mask.
    Returns |V^c_T|."""
    g, lmc, orph = S[1], S[2], S[12]
    O = orphan_closure(S, seeds)
    requeue = leave_queue(S, st, O)
    cull_boundary(S, P, prm, O)
    release_orphans(S, O)
    for v in reattach(S, P, O):
        cull_neighbors(S, P, prm, v)
    for v in requeue:
        if lmc[v] < INF:
            g[v] = INF
            q_push_key(S, st, v)
    for v in seeds:
        orph[v] = False
    for v in O:
        orph[v] = False
    return O.shape[0]
