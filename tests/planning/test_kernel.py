"""The compiled store of RRT^X against plain references: the queue against the reference heap, the
node grid against brute force, the compiled segment tests against the vectorised ones in space."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrtqx.planning import _rrtx_kernel as K
from rrtqx.planning.geometry import Box, ConvexPolytope, ObstacleSet, Sphere
from rrtqx.planning.queue import IndexedHeap
from rrtqx.planning.rrtx import RRTX


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["push", "pop", "remove"]), st.integers(2, 40), st.floats(0, 10)),
                max_size=120))
def test_compiled_queue_against_the_reference_heap(ops):
    P = RRTX([[0, 10], [0, 10]], (1, 1), None, delta=1.0, rng=np.random.default_rng(0))
    P.grow(200)
    while P._Q:
        P._Q.pop()
    Q, ref = P._Q, IndexedHeap()
    for op, v, k in ops:
        v = v % P.n
        if op == "push":
            Q.push(v, (k, -k)); ref.push(v, (k, -k))
        elif op == "remove":
            assert Q.remove(v) == ref.remove(v)
        elif ref:
            top = ref.top_key()
            assert Q.top_key() == top
            a = Q.pop()
            assert ref.key(a) == top  # the same item, up to ties of the key
            ref.remove(a)
        assert len(Q) == len(ref) and sorted(Q.items()) == sorted(ref.items())
        assert Q.check() == []


@pytest.mark.parametrize("d", [2, 3])
def test_grid_near_and_nearest_match_brute_force(d):
    b = [[-50, 50]] * d
    P = RRTX(b, [0.0] * d, None, rng=np.random.default_rng(d))
    rng = np.random.default_rng(10 + d)
    for n in (50, 2000, 8000):
        P.grow_to(n)
        X = P.coords
        for x in rng.uniform(-60, 60, (40, d)):
            for r in (0.3, 2.0, 17.0, 200.0):
                ids, dist = P._near(x, r)
                D = np.linalg.norm(X - x, axis=1)
                assert sorted(ids.tolist()) == np.flatnonzero(D <= r).tolist()
                assert np.allclose(dist, D[ids])
            v, dv = K.grid_nearest(P._SS, P._G, P._st, P._prm, x)
            assert np.isclose(dv, D.min()) and np.isclose(D[v], D.min())


@pytest.mark.parametrize("d", [2, 3])
def test_nearest_on_a_fine_grid_with_few_nodes_matches_brute_force(d):
    """A tiny delta makes the node grid as fine as it goes (1024 cells a side in the plane, 128 in
    space) while a few nodes sit far apart: the ring search must still find the nearest (it visits
    only each ring's cells, so a far sample costs O(R^d) cells, not O(R^(d+1)))."""
    P = RRTX([[-50, 50]] * d, [0.0] * d, None, delta=1e-3, rng=np.random.default_rng(d))
    rng = np.random.default_rng(20 + d)
    for n in (2, 12, 40):
        P.grow_to(n)
        X = P.coords
        for x in rng.uniform(-55, 55, (25, d)):
            v, dv = K.grid_nearest(P._SS, P._G, P._st, P._prm, x)
            D = np.linalg.norm(X - x, axis=1)
            assert np.isclose(dv, D.min()) and np.isclose(D[v], D.min())


def test_compiled_segment_tests_in_space_through_churn():
    rng = np.random.default_rng(5)

    def shapes(tag, k):
        out = []
        for i in range(k):
            c = rng.uniform(-20, 20, 3)
            kind = i % 3
            if kind == 0:
                out.append(Sphere(f"{tag}{i}", c, float(rng.uniform(1, 5))))
            elif kind == 1:
                h = rng.uniform(1, 6, 3)
                out.append(Box(f"{tag}{i}", c - h, c + h))
            else:
                out.append(ConvexPolytope(f"{tag}{i}", c + rng.normal(0, 3, (8, 3))))
        return out

    obs = shapes("a", 9)
    S = ObstacleSet(obs, bounds=[[-30, 30]] * 3, reach=5.0)
    for round_ in range(4):
        O = (S._cc, S._cr, S._pn, S._pb, S._pbc, S._pbr)
        p = rng.uniform(-25, 25, (400, 3))
        q = p + rng.normal(0, 6, (400, 3))
        assert np.array_equal(np.array([K.segment_hits(O, p[i], q[i]) for i in range(400)]), S.segments_hit(p, q))
        assert np.array_equal(np.array([K.point_in(O, x) for x in p]), S.points_in(p))
        for o in obs[:2]:
            S.remove(o.id)
        obs = obs[2:] + shapes(f"r{round_}_", 2)
        for o in obs[-2:]:
            S.add(o)


@pytest.mark.parametrize("d", [2, 3])
def test_the_event_scan_finds_every_edge_the_shape_meets(d):
    """The obstacle events test only the edges near the shape (with a length prefilter); they must
    find exactly the edges that a test of every edge finds."""
    from rrtqx.planning.geometry import Circle, ConvexPolygon, regular_polygon
    from rrtqx.planning.rrtx_events import _single

    P = RRTX([[-20, 20]] * d, [0.0] * d, None, rng=np.random.default_rng(d))
    P.grow_to(6000)
    rng = np.random.default_rng(40 + d)
    k = np.arange(P._npairs)
    a, b = P._pa[k], P._pb[k]
    for i in range(30):
        c = rng.uniform(-22, 22, d)
        r = float(rng.uniform(0.05, 3.0))
        if d == 2 and i % 2:
            o = ConvexPolygon(f"p{i}", regular_polygon(int(rng.integers(3, 8)), r, phase=float(rng.uniform())) + c)
        elif d == 2:
            o = Circle(f"c{i}", c, r)
        elif i % 2:
            h = rng.uniform(0.05, 3.0, 3)
            o = Box(f"b{i}", c - h, c + h)
        else:
            o = Sphere(f"s{i}", c, r)
        want = np.flatnonzero(o.segments_hit(P._X[a], P._X[b]))
        got = np.sort(P._pairs_hit(o))
        assert np.array_equal(got, want), (i, len(got), len(want))
        assert np.array_equal(K.pairs_hit_any(P._SS, P._PP, _single(o, d), k), o.segments_hit(P._X[a], P._X[b]))


def test_the_repair_kernels_declare_the_modules_they_call():
    """A cached repair kernel is recompiled when a kernel it calls changes (rrtqx._jit.cached_njit)."""
    from rrtqx._jit import source_fingerprint
    from rrtqx.planning import _kernel_grid, _kernel_queue, _kernel_repair, _kernel_segments

    mods = [K, _kernel_queue, _kernel_grid, _kernel_segments]
    for disp in (_kernel_repair.repair_orphans, _kernel_repair.cut_pairs, _kernel_repair.restore_pairs,
                 _kernel_repair.reattach, _kernel_repair.orphan_closure):
        stamp = disp._cache._cache_file._source_stamp
        assert isinstance(stamp, tuple) and stamp[1] == source_fingerprint(mods)


@pytest.mark.parametrize("d", [2, 3])
def test_the_obstacles_within_reach_decide_every_segment_from_the_point(d):
    """extend tests its edges against the obstacles within reach of the sample only: the same verdict as
    against all of them, for every segment from the sample no longer than the reach."""
    from rrtqx.planning._kernel_segments import obstacles_within, segment_hits, segment_hits_among
    from rrtqx.planning.geometry import Circle, ConvexPolygon, regular_polygon

    rng = np.random.default_rng(d)
    obs = []
    for i in range(40):
        c = rng.uniform(-20, 20, d)
        r = float(rng.uniform(0.2, 3.0))
        if d == 2:
            obs.append(Circle(f"c{i}", c, r) if i % 2 else ConvexPolygon(f"p{i}", regular_polygon(5, r) + c))
        else:
            obs.append(Sphere(f"s{i}", c, r) if i % 2 else Box(f"b{i}", c - r, c + r))
    os_ = ObstacleSet(obs[:-3], dim=d)
    os_.remove(obs[0].id)  # a free slot
    O = (os_._cc, os_._cr, os_._pn, os_._pb, os_._pbc, os_._pbr)
    balls, polys = np.empty(len(os_._cr), np.int64), np.empty(len(os_._pbr), np.int64)
    hits = 0
    for _ in range(400):
        x = rng.uniform(-22, 22, d)
        reach = float(rng.uniform(0.1, 6.0))
        nb, npl = obstacles_within(O, x, reach, balls, polys)
        assert nb + npl < len(obs)
        for _ in range(5):
            u = rng.normal(size=d)
            q = x + u / np.linalg.norm(u) * reach * rng.uniform(0, 1)
            want = segment_hits(O, x, q)
            hits += want
            assert segment_hits_among(O, balls, nb, polys, npl, x, q) == want
    assert 0 < hits < 2000


def test_the_ball_radius_shrinks_as_otte_writes_it():
    """Algorithm 7 as in Otte's code (reference/RRTX.md): r = min(delta, K (log(1 + n) / n)^(1/d)), n nodes."""
    import math

    from rrtqx.planning.rrtx import RRTX

    for d, bounds, K in ((2, [[-50, 50], [-50, 50]], 30.0), (3, [[-20, 20], [-20, 20], [0, 10]], 12.0)):
        pl = RRTX(bounds, [1.0] * d, None, delta=4.0, ball_constant=K, rng=np.random.default_rng(d))
        seen_below = seen_cap = False
        for count in (10, 30, 100, 300, 1000):
            pl.grow(count)
            n = pl.n
            r = pl.shrinking_ball_radius()
            assert r == pytest.approx(min(4.0, pl.ball_constant * (math.log(1 + n) / n) ** (1 / d)), rel=1e-12)
            seen_below |= r < 4.0
            seen_cap |= r == 4.0
        assert seen_below and seen_cap


def test_tree_edges_in_a_dense_forest_are_free():
    """Frontier growth with r < delta (a wide world, a small ball constant): a sample with no node within r
    is steered toward its nearest node, an edge up to delta long; the obstacles it can meet are those
    within that edge's length, not r. Every parent edge is checked against shapely."""
    import shapely
    from shapely.geometry import Point

    from rrtqx.planning.geometry import Circle
    from rrtqx.planning.rrtx import RRTX

    rng = np.random.default_rng(5)
    c = rng.uniform(-200, 200, (800, 2))
    rad = rng.uniform(0.5, 2.0, 800)
    keep = np.hypot(*(c - [180.0, 180.0]).T) > rad + 1.0
    obs = [Circle(f"t{i}", c[i], float(rad[i])) for i in np.flatnonzero(keep)]
    pl = RRTX([[-200, 200], [-200, 200]], [180.0, 180.0], None, delta=15.0, ball_constant=30.0,
              rng=np.random.default_rng(6), obstacles=obs)
    pl.grow(1500)
    X, par = pl.coords, pl.parent
    v = np.flatnonzero(par >= 0)
    length = np.hypot(*(X[v] - X[par[v]]).T)
    assert pl.radius < 5.0 and np.sum(length > 10.0) > 100
    segs = shapely.linestrings(np.stack([X[v], X[par[v]]], axis=1))
    for o in obs:
        assert np.all(shapely.distance(segs, Point(o.center)) > o.radius), o.id
    # a node joined beyond r culls its running list at once (its longest edge exceeds r): only what lies beyond r
    n = pl._npairs
    pa, pb, pc = pl._pa[:n], pl._pb[:n], pl._pcull[:n]
    assert np.all(np.hypot(*(X[pa[pc]] - X[pb[pc]]).T) > pl.radius * (1 - 1e-12))


def test_culled_neighbours_are_longer_than_the_radius():
    """cullNeighbors (Algorithm 3) drops a running neighbour only beyond the ball radius of its time, and the
    radius only shrinks: every culled pair is longer than the current r, and culling did happen."""
    from rrtqx.planning.geometry import Circle
    from rrtqx.planning.rrtx import RRTX

    obs = [Circle("a", [0.0, 0.0], 6.0), Circle("b", [20.0, -15.0], 4.0)]
    pl = RRTX([[-50, 50], [-50, 50]], [45.0, 45.0], [-45.0, -45.0], delta=6.0, ball_constant=30.0, epsilon=0.0,
              rng=np.random.default_rng(2), obstacles=obs)
    culled = 0
    for k in range(5):
        pl.grow(500)
        pl.add_obstacle(Circle(f"c{k}", [-30.0 + 15 * k, 10.0], 3.0))
        pl.remove_obstacle("a" if k == 2 else f"c{k}")
        pl.reduce_inconsistency(full=True)
        n = pl._npairs
        pa, pb, pc = pl._pa[:n], pl._pb[:n], pl._pcull[:n]
        X = pl.coords
        length = np.hypot(*(X[pa] - X[pb]).T)
        assert np.all(length[pc] > pl.radius * (1 - 1e-12)), k
        culled = max(culled, int(pc.sum()))
    assert culled > 0 and pl.radius < 6.0
