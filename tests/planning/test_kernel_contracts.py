"""Contracts of single compiled procedures of RRT^X that the whole-tree checks cannot see, because a
breach leaves a consistent tree: the grid's cell of a point, a moved ball that blocked one pair, the start
joining the grid, the pops counted, a full pair store, rewiring's cull, the parent walk at its bound, and
the kernels computing the same interpreted (``NUMBA_DISABLE_JIT=1``, as the mutant catalogue runs them)
as compiled."""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rrtqx.planning import _kernel_grid as KG
from rrtqx.planning import _kernel_queue as KQ
from rrtqx.planning import _rrtx_kernel as K
from rrtqx.planning.geometry import Circle, ConvexPolygon, Sphere
from rrtqx.planning.rrtx import RRTX
from rrtqx.planning.rrtx_core import _NODE_ARRAYS, _PAIR_ARRAYS

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("d", [2, 3])
def test_a_point_falls_in_the_cell_of_its_coordinates(d):
    """Cell k of a coordinate is floor((x - lo) / h), the points outside the world in the border cells."""
    pl = RRTX([[-50, 50]] * d, [0.0] * d, None, delta=4.0, rng=np.random.default_rng(d))
    pl.grow(300)
    st, prm = pl._st, pl._prm
    h, rng = prm[4], np.random.default_rng(7)
    seen = set()
    for k in range(d):
        m = int(st[7 + k])
        assert m > 2
        for x in np.concatenate([rng.uniform(-50, 50, 200), [-50.0, -1e3, 49.999, 1e3]]):
            want = min(max(int(math.floor((x - prm[5 + k]) / h)), 0), m - 1)
            assert KG._cell_axis(prm, st, float(x), k) == want, (k, x)
            seen.add(want)
    assert len(seen) > 3  # interior cells, not only the borders


def _a_lone_blocker(pl: RRTX, dim: int):
    """A tiny ball on one tree edge that blocks exactly that one pair (None when none is found)."""
    X, par = pl.coords, pl.parent
    for v in np.flatnonzero(par >= 0)[::7]:
        mid = 0.5 * (X[v] + X[par[v]])
        ball = (Circle if dim == 2 else Sphere)("lone", mid, 1e-3)
        pl.update_obstacles(add=[ball])
        if pl._n_blocked == 1:
            return ball
        pl.update_obstacles(remove=["lone"])
        pl.reduce_inconsistency(full=True)
    return None


@pytest.mark.parametrize("dim", [2, 3])
def test_a_moved_ball_restores_the_one_pair_it_blocked(dim):
    """removeObstacle with a replacement (Algorithm 11) restores a pair the ball no longer meets, also when it
    was the only blocked pair (the moved balls' compiled route and the one-at-a-time route alike)."""
    for batch in (True, False):
        pl = RRTX([[-50, 50]] * dim, [40.0] * dim, [-40.0] * dim, delta=8.0, epsilon=0.0,
                  rng=np.random.default_rng(11))
        pl.batch_balls = batch
        pl.grow(600)
        ball = _a_lone_blocker(pl, dim)
        assert ball is not None
        blocked = np.flatnonzero(pl._pblk[:pl._npairs])
        assert len(blocked) == 1
        far = (Circle if dim == 2 else Sphere)("lone", np.full(dim, -49.0), 1e-3)
        pl.update_obstacles(replace=[far])
        assert pl._n_blocked == 0 and not pl._pblk[blocked[0]], batch


@pytest.mark.parametrize("dim", [2, 3])
def test_an_edge_stays_blocked_while_another_obstacle_meets_it(dim):
    """removeObstacle (Algorithm 11) restores only the pairs no remaining obstacle meets: a tiny ball B on the
    far end of one edge that a large ball A meets keeps that edge blocked when A goes, although B lies far
    from the middle of A's edges (a restore that tested only the obstacles about that middle would free it),
    and the edge comes back when B goes too."""
    Ball = Circle if dim == 2 else Sphere
    pl = RRTX([[-50, 50]] * dim, [40.0] * dim, [-40.0] * dim, delta=8.0, epsilon=0.0, rng=np.random.default_rng(5))
    pl.grow(800)
    A = Ball("A", np.zeros(dim), 6.0)
    pl.update_obstacles(add=[A])
    pl.reduce_inconsistency(full=True)
    X, pa, pb = pl.coords, pl._pa, pl._pb
    met = np.flatnonzero(pl._pblk[:pl._npairs])
    ends = np.concatenate([X[pa[met]], X[pb[met]]])
    ctr = 0.5 * (ends.min(axis=0) + ends.max(axis=0))
    # B on the end point of A's edges farthest from their centre, off A
    far = max(range(len(met)), key=lambda i: min(np.linalg.norm(X[pa[met[i]]] - ctr), np.linalg.norm(X[pb[met[i]]] - ctr)))
    k = int(met[far])
    e = X[pa[k]] if np.linalg.norm(X[pa[k]]) > np.linalg.norm(X[pb[k]]) else X[pb[k]]
    x = e + 0.05 * (X[pb[k]] + X[pa[k]] - 2 * e) / 2
    assert np.linalg.norm(x) > 6.5 and np.linalg.norm(x - ctr) > 6.0
    pl.update_obstacles(add=[Ball("B", x, 1e-3)])
    pl.update_obstacles(remove=["A"])
    assert pl._pblk[k], "the edge B meets was restored with A"
    assert pl.invariant_report() == []
    pl.update_obstacles(remove=["B"])
    assert not pl._pblk[k] and pl._n_blocked == 0
    assert pl.invariant_report() == []


def test_the_start_joins_the_grid_once_it_has_a_parent():
    """A start beyond the goal's ball is a node outside the grid until the tree reaches it; from then on the
    grid holds it, once (a near query at the start finds it)."""
    pl = RRTX([[-50, 50], [-50, 50]], [40.0, 40.0], [-40.0, -40.0], delta=5.0, rng=np.random.default_rng(3))
    s = pl._start
    assert not pl._start_indexed and pl.parent[s] < 0
    while pl.parent[s] < 0:
        pl.grow(200)
        assert pl._start_indexed == (pl.parent[s] >= 0)
        assert pl.n < 20000
    assert pl._start_indexed
    ids, dist = pl._near(pl.coords[s], 1e-9)
    assert ids.tolist().count(s) == 1


def test_the_pops_are_counted():
    """reduceInconsistency returns its pops: none of an empty queue, one per consistent node queued."""
    pl = RRTX([[0, 10], [0, 10]], (1, 1), None, delta=1.0, rng=np.random.default_rng(0))
    pl.grow(200)
    pl.reduce_inconsistency(full=True)
    assert len(pl._Q) == 0 and pl.reduce_inconsistency(full=True) == 0
    for v in (3, 9, 17, 40, 41):
        pl._Q.push(v, (float(pl._g[v]), float(pl._g[v])))
    assert pl.reduce_inconsistency(full=True) == 5 and len(pl._Q) == 0


def test_a_full_pair_store_refuses_the_sample_and_changes_nothing():
    """extend returns -2 when the sample's pairs do not fit (nothing written) and the main loop stops at that
    sample: the pair arrays are passed with room for one pair only."""
    pl = RRTX([[-20, 20], [-20, 20]], [10.0, 10.0], None, delta=4.0, rng=np.random.default_rng(4))
    pl.grow(800)
    k = pl._npairs
    P1 = tuple(a[:k + 1] for a in pl._PP)
    x = pl.coords[5] + 0.01
    ids, dist = pl._near(x, pl.radius)
    assert len(ids) >= 2
    before = {name: getattr(pl, name)[:pl.n].copy() for name, _, _ in _NODE_ARRAYS if not name.startswith("_buf")}
    st0 = pl._st.copy()
    ids = np.ascontiguousarray(ids, dtype=np.int64)
    assert K.extend(pl._SS, P1, pl._G, pl._O(), pl._st, pl._prm, x, ids, np.asarray(dist, float), len(ids)) == -2
    pts = np.repeat(x[None], 5, axis=0)
    assert K.grow(pl._SS, P1, pl._G, pl._O(), pl._st, pl._prm, pts, -1, 0) == 0
    assert np.array_equal(pl._st, st0)
    for name, a in before.items():
        assert np.array_equal(getattr(pl, name)[:pl.n], a, equal_nan=True), name


@pytest.mark.parametrize("scale", [1.0, 0.05])
def test_rewiring_culls_the_running_pairs_beyond_the_radius(scale):
    """rewireNeighbors (Algorithm 4) culls first (Algorithm 3, its line 2): after it, every running pair of v
    longer than the current ball radius r, but its parent's, is culled, none within r is, and the longest within r is
    recorded as v's longest running edge.
    Pairs just beyond r (within r + 1) are among them. The same world scaled by 0.05 puts every length below 1."""
    w = 30.0 * scale
    pl = RRTX([[-w, w], [-w, w]], [25.0 * scale, 25.0 * scale], None, delta=6.0 * scale, ball_constant=20.0 * scale,
              epsilon=0.0, rng=np.random.default_rng(9))
    pl.grow(3000)
    X, r = pl.coords, pl.radius
    assert r < 6.0 * scale
    checked = near_r = 0
    for v in range(1, pl.n, 3):
        ks = K.running_pairs(pl._SS, pl._PP, v)
        if not len(ks):
            continue
        length = np.linalg.norm(X[pl._pa[ks]] - X[v], axis=1)
        long_ = (length > r * (1 + 1e-9)) & (pl._pa[ks] != pl.parent[v]) & ~pl._pcull[ks]
        if not long_.any():
            continue
        near_r += int(np.any(long_ & (length <= r + scale)))
        pl._g[v] = pl._lmc[v] + 1.0  # inconsistent: the rewiring runs
        K.rewire_neighbors(pl._SS, pl._PP, pl._st, pl._prm, v)
        assert np.all(pl._pcull[ks[long_]]), v
        within = length <= r * (1 + 1e-9)  # the longest of these is v's longest kept running edge
        assert not pl._pcull[ks[within]].any()
        assert pl._nr_max[v] == pytest.approx(length[within].max() if within.any() else 0.0, rel=1e-12)
        checked += 1
        if checked >= 40:
            break
    assert checked >= 10 and near_r >= 5


def test_the_parent_walk_stops_at_its_bound():
    """parent_chain takes v and at most ``steps`` ancestors: a chain of exactly that many is whole."""
    parent = np.array([-1, 0, 1, 2, 3], dtype=np.int64)
    assert K.parent_chain(parent, 4, 4).tolist() == [4, 3, 2, 1, 0]
    assert K.parent_chain(parent, 4, 2).tolist() == [4, 3, 2]
    assert K.parent_chain(parent, 0, 0).tolist() == [0]


def test_sifting_down_reads_no_slot_beyond_the_heap():
    """q_down compares a node with its second child only when that child is in the heap: a stale entry just
    past the end, with the least key of all, stays out (a heap of two whose root is the larger)."""
    pl = RRTX([[0, 10], [0, 10]], (1, 1), None, delta=1.0, rng=np.random.default_rng(0))
    pl.grow(50)
    S, st = pl._SS, pl._st
    qpos, heap, k1, k2 = S[13], S[14], S[15], S[16]
    a, b, stale = 3, 4, 5
    st[2] = 2
    heap[:3] = [a, b, stale]
    qpos[a], qpos[b], qpos[stale] = 0, 1, -1
    k1[a], k1[b], k1[stale] = 5.0, 3.0, 1.0
    k2[a], k2[b], k2[stale] = 5.0, 3.0, 1.0
    KQ.q_down(S, st, 0)
    assert heap[:2].tolist() == [b, a] and (qpos[a], qpos[b], qpos[stale]) == (1, 0, -1) and st[2] == 2


def test_a_sample_without_a_free_neighbour_is_rejected():
    """extend returns -1 when no near node can see the sample, and step returns -1 for a sample inside an
    obstacle, both with the store unchanged."""
    ball = Circle("c", np.array([5.0, 5.0]), 1.0)
    pl = RRTX([[0, 10], [0, 10]], (1, 1), None, delta=1.0, obstacles=[ball], rng=np.random.default_rng(0))
    pl.grow(300)
    st0 = pl._st.copy()
    none = np.zeros(0, dtype=np.int64)
    x = np.array([2.0, 8.0])
    assert K.extend(pl._SS, pl._PP, pl._G, pl._O(), pl._st, pl._prm, x, none, np.zeros(0), 0) == -1
    inside = np.array([5.2, 4.9])
    assert K.step(pl._SS, pl._PP, pl._G, pl._O(), pl._st, pl._prm, inside, -1) == -1
    assert np.array_equal(pl._st, st0)


def test_the_pair_store_admits_a_sample_that_fills_it_exactly():
    """extend refuses a sample exactly when its f pairs do not fit: with room for f - 1 more it returns -2, with
    room for f it adds the node; over stores whose pair count shares bits with f (where k ^ f < k + f)."""
    seen = 0
    for seed in range(12):
        pl = RRTX([[-20, 20], [-20, 20]], [10.0, 10.0], None, delta=4.0, rng=np.random.default_rng(seed))
        pl.grow(300 + 37 * seed)
        k = pl._npairs
        x = pl.coords[7] + 0.01
        ids, dist = pl._near(x, pl.radius)
        f = len(ids)
        if f < 2 or not k & f:
            continue
        ids = np.ascontiguousarray(ids, dtype=np.int64)
        args = (pl._G, pl._O(), pl._st, pl._prm, x, ids, np.asarray(dist, float), f)
        short = tuple(a[:k + f - 1] for a in pl._PP)
        assert K.extend(pl._SS, short, *args) == -2
        exact = tuple(a[:k + f] for a in pl._PP)
        assert K.extend(pl._SS, exact, *args) >= 0 and pl._st[1] == k + f
        seen += 1
    assert seen >= 3


@pytest.mark.parametrize("scale", [1.0, 0.05])
def test_culling_records_the_longest_running_edge_kept(scale):
    """cullNeighbors (Algorithm 3) called on a node whose bound is loose (as an orphan's old parent edge
    leaves it) culls its running pairs beyond r but the parent's, and records the longest within r (the
    parent's among them), at lengths above and below 1."""
    w = 20.0 * scale
    pl = RRTX([[-w, w], [-w, w]], [15.0 * scale, 15.0 * scale], None, delta=4.0 * scale, epsilon=0.0,
              ball_constant=15.0 * scale, rng=np.random.default_rng(5))
    pl.grow(1500)
    X, r, checked = pl.coords, pl.radius * (1 + 1e-9), 0
    for v in range(1, pl.n, 7):
        ks = K.running_pairs(pl._SS, pl._PP, v)
        ks = ks[~pl._pcull[ks]]
        length = np.linalg.norm(X[pl._pa[ks]] - X[v], axis=1)
        if not (length <= r).any():
            continue
        pl._nr_max[v] = 10.0 * w
        K.cull_neighbors(pl._SS, pl._PP, pl._prm, v)
        assert np.all(pl._pcull[ks] == ((length > r) & (pl._pa[ks] != pl.parent[v]))), v
        assert pl._nr_max[v] == pytest.approx(length[length <= r].max(), rel=1e-12)
        checked += 1
    assert checked >= 20


def _robot_planner():
    pl = RRTX([[-20, 20], [-20, 20]], [15.0, 15.0], [-15.0, -15.0], delta=4.0, rng=np.random.default_rng(2))
    while pl.parent[pl._start] < 0:
        pl.grow(200)
    pl.reduce_inconsistency(full=True)
    return pl, pl._start


def test_the_robots_node_at_the_top_of_the_queue_is_popped():
    """Algorithm 5's loop goes on while v_bot is in Q, at its top too: a consistent v_bot alone in Q is popped."""
    pl, b = _robot_planner()
    assert pl._bot == b and len(pl._Q) == 0
    pl._Q.push(b, (float(pl._g[b]), float(pl._g[b])))
    assert pl.reduce_inconsistency() == 1 and len(pl._Q) == 0


def test_an_inconsistent_robot_node_keeps_the_queue_popping():
    """Algorithm 5's loop goes on while v_bot is inconsistent, even out of Q and below the top key."""
    pl, b = _robot_planner()
    u = int(pl.parent[b])
    pl._g[b] = pl._lmc[b] + 1.0
    pl._Q.push(u, (1e9, 1e9))
    assert pl.reduce_inconsistency() >= 1 and u not in pl._Q


_SCRIPT = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from tests.planning.test_kernel_contracts import churn
print(json.dumps(churn()))
"""


def churn() -> dict:
    """A planner through growth and obstacle events (balls added across the tree, moved, removed, the robot
    moved), its store's digest after each phase."""
    pl = RRTX([[-50, 50], [-50, 50]], [40.0, 40.0], [-40.0, -40.0], delta=8.0, epsilon=0.0, ball_constant=30.0,
              rng=np.random.default_rng(21))  # r < delta: culls, also next to parents newer than their child
    out = {}

    def digest(tag):
        n, k = pl.n, pl._npairs
        h = hashlib.sha256()
        for name, _, _ in _NODE_ARRAYS:
            if not name.startswith("_buf"):  # scratch
                h.update(np.ascontiguousarray(getattr(pl, name)[:n]).tobytes())
        for name, _ in _PAIR_ARRAYS:
            h.update(np.ascontiguousarray(getattr(pl, name)[:k]).tobytes())
        h.update(pl._X[:n].tobytes() + pl._st.tobytes())
        path = pl.path()
        h.update(b"none" if path is None else np.ascontiguousarray(path).tobytes())
        out[tag] = h.hexdigest()

    pl.grow(600)
    digest("grown")
    balls = [Circle(f"b{i}", c, 6.0) for i, c in enumerate(([0.0, 0.0], [-20.0, -15.0], [15.0, 20.0]))]
    pl.update_obstacles(add=balls)
    pl.reduce_inconsistency()
    digest("added")
    pl.update_obstacles(replace=[Circle("b0", [4.0, -3.0], 7.0), Circle("b1", [-24.0, -10.0], 5.0)])
    pl.update_robot([-35.0, -38.0])
    pl.reduce_inconsistency()
    digest("moved")
    pl.update_obstacles(remove=["b2"])
    pl.grow(200)
    pl.reduce_inconsistency(full=True)
    digest("removed")
    pl.update_obstacles(add=[Circle("b3", [10.0, 10.0], 8.0)])
    pl.reduce_inconsistency(full=True)
    digest("cut again")
    return out


def test_the_kernels_compute_the_same_interpreted_as_compiled():
    """The catalogue's planner mutants run the kernels interpreted: the same planner through the same events
    must give the same store, bit for bit, both ways."""
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    r = subprocess.run([sys.executable, "-c", _SCRIPT, str(ROOT)], capture_output=True, text=True, env=env,
                       timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    interpreted = json.loads(r.stdout.strip().splitlines()[-1])
    compiled = churn()
    assert set(compiled) == {"grown", "added", "moved", "removed", "cut again"}
    for tag in compiled:
        assert interpreted[tag] == compiled[tag], tag


def _drained(eps: float = 0.0) -> RRTX:
    pl = RRTX([[-20, 20], [-20, 20]], [15.0, 15.0], None, delta=4.0, epsilon=eps, rng=np.random.default_rng(3))
    pl.grow(800)
    pl.reduce_inconsistency(full=True)
    return pl


def test_updating_a_consistent_tree_queues_nothing_and_a_changed_node_is_queued():
    """updateLMC then verifyQueue (update_and_queue): at epsilon = 0 with the queue drained every lmc is already
    its minimum, so no lmc or parent changes and nothing is queued; a node whose g and lmc were raised gets its
    lower lmc back and is queued, inconsistent."""
    pl = _drained()
    n = pl.n
    lmc, par = pl._lmc[:n].copy(), pl.parent[:n].copy()
    K.update_and_queue(pl._SS, pl._PP, pl._st, pl._prm, np.arange(1, n, dtype=np.int64))
    assert len(pl._Q) == 0 and np.array_equal(pl._lmc[:n], lmc) and np.array_equal(pl.parent[:n], par)
    v = int(np.flatnonzero(par > 0)[5])
    pl._g[v] += 1.0
    pl._lmc[v] += 1.0
    K.update_and_queue(pl._SS, pl._PP, pl._st, pl._prm, np.array([v], dtype=np.int64))
    assert pl._Q.items() == [v] and pl._lmc[v] == lmc[v] and pl._g[v] == lmc[v] + 1.0


def _box(lo: float, hi: float, w: float = 0.2) -> list:
    """Four walls of width w around the square [lo, hi]^2: no edge leaves it."""
    a, b = lo - w, hi + w
    return [ConvexPolygon(f"wall{k}", v) for k, v in enumerate((
        [(a, a), (b, a), (b, lo), (a, lo)], [(a, hi), (b, hi), (b, b), (a, b)],
        [(a, a), (lo, a), (lo, b), (a, b)], [(hi, a), (b, a), (b, b), (hi, b)]))]


def _queue_then_cut(pl: RRTX, queued: list[int], shapes: list) -> None:
    """Put ``queued`` on Q with their consistent keys, cut the edges the shapes block, run the batch repair."""
    for u in queued:
        pl._Q.push(u, (float(pl._lmc[u]), float(pl._lmc[u])))
    for o in shapes:
        pl._add_new_obstacle(o)
    pl._propagate_descendants()


def test_an_orphan_that_was_queued_goes_back_on_the_queue_only_when_re_attached():
    """Step 4 of the batch repair: an orphan that was in Q and not itself cut off from its parent is put
    back on Q with g = infinity when it is re-attached, and left off Q when walls enclose it (lmc stays
    infinite)."""
    pl = _drained()
    X, par = pl.coords, pl.parent
    inside = np.all((X[:pl.n] > -13.0) & (X[:pl.n] < -7.0), axis=1)
    w = int(next(u for u in np.flatnonzero(inside) if par[u] >= 0 and inside[par[u]]))
    _queue_then_cut(pl, [w], _box(-13.0, -7.0))
    assert pl._lmc[w] == math.inf and w not in pl._Q

    pl = _drained()
    par = pl.parent
    grand = [u for u in range(1, pl.n) if par[u] > 0 and par[par[u]] > 0]
    u = grand[len(grand) // 2]
    v = int(par[u])
    mid = 0.5 * (pl.coords[v] + pl.coords[par[v]])
    _queue_then_cut(pl, [u], [Circle("cut", mid, 1e-3)])
    assert pl._lmc[u] < math.inf and u in pl._Q and pl._g[u] == math.inf
