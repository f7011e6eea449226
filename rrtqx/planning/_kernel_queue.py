"""RRT^X's queue Q compiled: a binary heap of node ids in the planner's store, keyed by the stored
``(k1, k2)`` compared lexicographically (verifyQueue, Algorithm 13; the pops of Algorithm 5).

The store tuple ``S`` is described in :mod:`rrtqx.planning._rrtx_kernel`; the heap uses its slots 13
(qpos, -1 when not queued), 14 (the heap's slots), 15-16 (the stored keys) and ``st[2]`` (the size).
"""

from __future__ import annotations

from rrtqx._jit import cached_njit


_NJ = cached_njit(deps=())


# ====================================================================== queue (Algorithms 13, 5)
@_NJ
def key_less(a1, a2, b1, b2):
    return a1 < b1 or (a1 == b1 and a2 < b2)


@_NJ
def q_up(S, i):
    qpos, heap, k1, k2 = S[13], S[14], S[15], S[16]
    v = heap[i]
    while i > 0:
        j = (i - 1) >> 1
        u = heap[j]
        if not key_less(k1[v], k2[v], k1[u], k2[u]):
            break
        heap[i] = u
        qpos[u] = i
        i = j
    heap[i] = v
    qpos[v] = i


@_NJ
def q_down(S, st, i):
    qpos, heap, k1, k2 = S[13], S[14], S[15], S[16]
    n = st[2]
    v = heap[i]
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        u = heap[c]
        if c + 1 < n:
            w = heap[c + 1]
            if key_less(k1[w], k2[w], k1[u], k2[u]):
                c += 1
                u = w
        if not key_less(k1[u], k2[u], k1[v], k2[v]):
            break
        heap[i] = u
        qpos[u] = i
        i = c
    heap[i] = v
    qpos[v] = i


@_NJ
def q_push(S, st, v, a, b):
    """Insert v with key (a, b), or update its key (verifyQueue)."""
    qpos, heap, k1, k2 = S[13], S[14], S[15], S[16]
    i = qpos[v]
    if i >= 0:
        lower = key_less(a, b, k1[v], k2[v])
        higher = key_less(k1[v], k2[v], a, b)
        k1[v] = a
        k2[v] = b
        if lower:
            q_up(S, i)
        elif higher:
            q_down(S, st, i)
        return
    i = st[2]
    st[2] = i + 1
    heap[i] = v
    k1[v] = a
    k2[v] = b
    q_up(S, i)


@_NJ
def q_push_key(S, st, v):
    """verifyQueue with the current key (min(g, lmc), g)."""
    g, l = S[1][v], S[2][v]
    q_push(S, st, v, g if g < l else l, g)


@_NJ
def q_remove(S, st, v):
    qpos, heap, k1, k2 = S[13], S[14], S[15], S[16]
    i = qpos[v]
    if i < 0:
        return False
    qpos[v] = -1
    n = st[2] - 1
    st[2] = n
    if i < n:
        last = heap[n]
        heap[i] = last
        qpos[last] = i
        if key_less(k1[last], k2[last], k1[v], k2[v]):
            q_up(S, i)
        else:
            q_down(S, st, i)
    return True


@_NJ
def q_pop(S, st):
    v = S[14][0]
    q_remove(S, st, v)
    return v
