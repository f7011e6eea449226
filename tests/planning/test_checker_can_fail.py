"""Each invariant check can fail: corrupt one thing and the checker must report it."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import assert_costs_equal, dijkstra_to_goal, g_of, shapely_path_free

from rrtqx.planning import _rrtx_kernel as K
from rrtqx.planning.geometry import Circle
from rrtqx.planning.queue import IndexedHeap
from rrtqx.planning.rrtx import RRTX


@pytest.fixture
def planner():
    P = RRTX([[0, 10], [0, 10]], (1, 1), None, delta=1.5, epsilon=0.0, ball_constant=6.0,
             rng=np.random.default_rng(7), obstacles=[Circle("c", (5, 5), 1.0)])
    P.grow(150)
    assert not P.invariant_report()
    return P


def leaf(P):
    return next(v for v in range(2, P.n) if not P.children(v) and P._parent[v] >= 0)


def test_corrupt_g_is_reported_and_breaks_dijkstra(planner):
    v = leaf(planner)
    planner._g[v] += 0.5
    assert any("I1" in e for e in planner.invariant_report())
    G = planner.export_graph()
    with pytest.raises(AssertionError):
        assert_costs_equal(g_of(G), dijkstra_to_goal(G))


def test_corrupt_lmc_is_reported(planner):
    v = leaf(planner)
    planner._lmc[v] += 0.5
    planner._g[v] = planner._lmc[v]
    errs = planner.invariant_report()
    assert any("I4" in e for e in errs) and any("I2" in e for e in errs)


def test_cycle_is_reported(planner):
    v = leaf(planner)
    p = int(planner._parent[v])
    planner._parent[p] = v
    assert any("I5" in e or "I6" in e for e in planner.invariant_report())


def test_children_mismatch_is_reported(planner):
    v = leaf(planner)
    K.ch_remove(planner._SS, int(planner._parent[v]), v)  # v leaves its parent's list behind the tree's back
    assert any("I6" in e for e in planner.invariant_report())


def test_pair_store_corruption_is_reported(planner):
    v = next(v for v in range(2, planner.n) if planner._n0len[v] >= 2)
    k = int(planner._off[v])
    planner._pb[k] = planner._pb[k + 1]  # a pair of N0(v) now joins another node than its running list says
    assert any("pairs:" in e for e in planner.invariant_report())


def test_culled_edge_leaves_both_lists(planner):
    """A cull flag removes the edge from N+(pb) and, mirrored, from N-(pa): the audit's I7 holds."""
    k = next(k for k in range(planner._npairs) if not planner._pcull[k]
             and planner._parent[planner._pb[k]] != planner._pa[k])
    a, b = int(planner._pa[k]), int(planner._pb[k])
    planner._pcull[k] = True
    assert a not in planner.out_neighbors(b) and b not in planner.in_neighbors(a)
    assert not any("I7" in e for e in planner.invariant_report(check_edges=False))


def test_compiled_queue_corruption_is_reported(planner):
    for v in (2, 3, 4):
        planner._verify_queue(v)
    assert planner._Q.check() == []
    planner._qpos[2], planner._qpos[3] = planner._qpos[3], planner._qpos[2]
    assert any("indexed at" in e for e in planner._Q.check())


def test_heap_index_corruption_is_reported():
    h = IndexedHeap()
    for i, k in enumerate([5.0, 3.0, 8.0, 1.0]):
        h.push(i, (k, k))
    assert h.check() == []
    h._pos[0], h._pos[1] = h._pos[1], h._pos[0]
    assert h.check()
    h2 = IndexedHeap()
    for i, k in enumerate([5.0, 3.0, 8.0, 1.0]):
        h2.push(i, (k, k))
    h2._keys[0] = (100.0, 100.0)
    assert any("order" in e for e in h2.check())


def test_stale_key_is_reported(planner):
    v = leaf(planner)
    planner._Q.push(v, (0.0, 0.0))
    assert any("stored key" in e for e in planner.invariant_report())


def test_tree_edge_through_obstacle_is_reported(planner):
    # put an obstacle in the set behind the planner's back: tree edges now cross it
    planner.obstacles.add(Circle("sneaky", tuple(planner.xy(leaf(planner))), 0.4))
    errs = planner.invariant_report()
    assert any("tree:" in e for e in errs) and any("finite-cost edge" in e for e in errs)


def test_shapely_check_detects_collision():
    assert not shapely_path_free(np.array([[0.0, 0.0], [10.0, 0.0]]), [Circle("c", (5, 0.5), 1.0)])
    assert shapely_path_free(np.array([[0.0, 0.0], [10.0, 0.0]]), [Circle("c", (5, 1.5), 1.0)])


def test_epsilon_violation_is_reported():
    P = RRTX([[0, 10], [0, 10]], (1, 1), None, delta=1.5, epsilon=0.2, rng=np.random.default_rng(3))
    P.grow(100)
    assert not P.invariant_report()
    v = leaf(P)
    P._g[v] = P._lmc[v] + 0.5
    assert any("eps" in e for e in P.invariant_report())
