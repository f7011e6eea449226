"""Property tests of RRT^X over random forests and random obstacle changes (issue 4).

After every reduceInconsistency (epsilon = 0, no robot so the queue is drained) the g of every
node equals an independent Dijkstra distance-to-goal on the exported graph, and the
invariants I1-I9 of ``shared/reference/RRTX.md`` hold (``invariant_report``).
"""

from __future__ import annotations


import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from conftest import assert_costs_equal, dijkstra_to_goal, g_of, shapely_path_free
from strategies import BOUNDS, GOAL, START, obstacle, scenario

from rrtqx.planning.geometry import Circle, ConvexPolygon
from rrtqx.planning.rrtx import RRTX


def grown(obs, o_id_D):
    """The augmentation (8) of one obstacle: Minkowski sum with a disc (circle) or hexagon."""
    o, D = o_id_D
    return o.inflated(D) if isinstance(o, Circle) else o.minkowski_regular(6, D)


def check_all(P: RRTX, where: str):
    errs = P.invariant_report()
    assert not errs, f"{where}: {errs[:5]}"
    G = P.export_graph()
    assert_costs_equal(g_of(G), dijkstra_to_goal(G))


def apply_ops(P: RRTX, ops, after_each):
    for op in ops:
        if op[0] == "add":
            P.add_obstacle(op[1])
        elif op[0] == "remove":
            P.remove_obstacle(op[1])
        elif op[0] == "replace":
            P.replace_obstacle(op[1], grown(P.obstacles.get(op[1]), (P.obstacles.get(op[1]), op[2])))
        else:
            P.grow(op[1])
        after_each(op)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario())
@example(([], [("add", Circle("e0", (5.0, 5.0), 1.0)), ("remove", "e0")], 0, 60))
def test_g_equals_dijkstra_under_changes(sc):
    """epsilon = 0: g = Dijkstra on the exported graph and I1-I9 after every change."""
    obs, ops, seed, n0 = sc
    P = RRTX(BOUNDS, GOAL, None, delta=1.5, epsilon=0.0, ball_constant=6.0,
             rng=np.random.default_rng(seed), obstacles=obs, block_size=32)
    P.grow(n0)
    check_all(P, "after growth")
    apply_ops(P, ops, lambda op: check_all(P, f"after {op[0]}"))


@settings(max_examples=60, deadline=None)
@given(scenario(), st.floats(0.05, 1.0))
def test_epsilon_consistency_off_queue(sc, eps):
    """epsilon > 0: g - lmc <= epsilon for every node off the queue; structure invariants hold."""
    obs, ops, seed, n0 = sc
    P = RRTX(BOUNDS, GOAL, START, delta=1.5, epsilon=eps, ball_constant=6.0,
             rng=np.random.default_rng(seed), obstacles=obs, block_size=32)
    P.grow(n0)

    def chk(op):
        errs = P.invariant_report()
        assert not errs, errs[:5]
        g, lmc = P.g, P.lmc
        inq = set(P._Q.items())
        for v in range(P.n):
            if v not in inq:
                assert not (g[v] > lmc[v] + eps * (1 + 1e-12)), (v, g[v], lmc[v])
        path = P.path()
        if path is not None:
            assert shapely_path_free(path, list(P.obstacles))

    chk(None)
    apply_ops(P, ops, chk)


@settings(max_examples=60, deadline=None)
@given(st.lists(obstacle("x"), min_size=1, max_size=1), st.integers(0, 2**31 - 1), st.integers(30, 120))
def test_add_then_remove_restores_every_cost(obs1, seed, n0):
    """Round trip: add O then remove O (static graph, epsilon = 0) restores every g and lmc.

    The ball constant is large so that r = delta throughout and culling never fires (culling is
    lossy by design and would change the graph between the two states).
    """
    P = RRTX(BOUNDS, GOAL, None, delta=1.5, epsilon=0.0, ball_constant=1e3,
             rng=np.random.default_rng(seed), block_size=32)
    P.grow(n0)
    g0, l0, E0 = P.g, P.lmc, P.export_graph()["edges"]
    P.add_obstacle(obs1[0])
    check_all(P, "after add")
    P.remove_obstacle("x")
    check_all(P, "after remove")
    assert_costs_equal(P.g, g0)
    assert_costs_equal(P.lmc, l0)
    assert P.export_graph()["edges"] == E0


@settings(max_examples=40, deadline=None)
@given(scenario(max_ops=3), st.integers(0, 2**31 - 1))
def test_robot_early_stop_and_path(sc, walk_seed):
    """With a robot (early-stopping reduceInconsistency, epsilon = 0): g(v_bot) is the
    Dijkstra value, and the returned path never meets an obstacle (shapely)."""
    obs, ops, seed, n0 = sc
    P = RRTX(BOUNDS, GOAL, START, delta=1.5, epsilon=0.0, ball_constant=6.0,
             rng=np.random.default_rng(seed), obstacles=obs, block_size=32)
    P.grow(n0 + 60)
    wr = np.random.default_rng(walk_seed)

    def chk(op):
        b = P.v_bot
        G = P.export_graph()
        dj = dijkstra_to_goal(G)
        if P.path() is not None:
            assert abs(P._g[b] - dj[b]) <= 1e-9 * (1 + dj[b])
            assert shapely_path_free(P.path(), list(P.obstacles))
            assert np.allclose(P.path()[-1], GOAL)
        # move the robot a little along its path
        path = P.path()
        if path is not None and len(path) > 1:
            t = wr.uniform(0.1, 0.9)
            P.update_robot(path[0] + t * (path[1] - path[0]))
            if P.path() is not None:
                assert shapely_path_free(P.path(), list(P.obstacles))

    chk(None)
    apply_ops(P, ops, chk)


def test_robot_edge_cut_retargets():
    """A disc dropped across the robot's current edge re-targets the robot."""
    P = RRTX(BOUNDS, GOAL, START, delta=1.0, epsilon=0.0, rng=np.random.default_rng(4))
    P.grow(1500)
    path = P.path()
    assert path is not None
    mid = path[0] + 0.5 * (path[1] - path[0])
    P.update_robot(mid)
    tgt = P.xy(P.v_bot)
    # a small disc across the segment robot -> v_bot, not containing the robot
    c = mid + 0.6 * (tgt - mid)
    rad = 0.3 * np.linalg.norm(tgt - mid)
    P.add_obstacle(Circle("cut", c, rad))
    new = P.path()
    assert new is not None
    assert np.allclose(new[0], mid)
    assert shapely_path_free(new, list(P.obstacles))
    assert not P.invariant_report()


def test_goal_unreachable_gives_no_path():
    """A wall of obstacles around the start: no path, cost None, invariants still hold."""
    ring = [Circle(f"r{k}", (9.0 + 1.2 * np.cos(a), 9.0 + 1.2 * np.sin(a)), 0.6)
            for k, a in enumerate(np.linspace(0, 2 * np.pi, 16, endpoint=False))]
    P = RRTX(BOUNDS, GOAL, START, delta=1.0, epsilon=0.0, rng=np.random.default_rng(1), obstacles=ring)
    P.grow(800)
    assert P.path() is None and P.path_cost() is None
    assert not P.invariant_report()


def test_minkowski_growth_only_rechecks_nearby_edges():
    """replace_obstacle with a grown shape blocks exactly the edges the new shape meets."""
    sq = ConvexPolygon("sq", [(4, 4), (6, 4), (6, 6), (4, 6)])
    P = RRTX(BOUNDS, GOAL, START, delta=1.0, epsilon=0.0, rng=np.random.default_rng(2), obstacles=[sq])
    P.grow(1500)
    big = sq.minkowski_regular(8, 0.5)
    P.replace_obstacle("sq", big)
    s, d, c = P.edges()
    hit = big.segments_hit(P._X[s], P._X[d])
    assert np.array_equal(~np.isfinite(c), hit)
    assert not P.invariant_report()
    P.reduce_inconsistency(full=True)  # the robot's early stop leaves nodes queued; drain to compare all
    check_all(P, "after growth")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario())
def test_queue_repair_path_still_exact(sc):
    """The paper's queue-based repair (``batch_repair = False``) keeps g = Dijkstra and I1-I9,
    as the default batch repair of the orphaned region does (test above)."""
    obs, ops, seed, n0 = sc
    P = RRTX(BOUNDS, GOAL, None, delta=1.5, epsilon=0.0, ball_constant=6.0,
             rng=np.random.default_rng(seed), obstacles=obs, block_size=32)
    P.batch_repair = False
    P.grow(n0)
    apply_ops(P, ops, lambda op: check_all(P, f"after {op[0]}"))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario(max_ops=3), st.integers(0, 2**31 - 1), st.sampled_from([0.0, 0.3]))
def test_batch_repair_with_robot_and_pending_queue(sc, walk_seed, eps):
    """Batch repair while the robot's early stop leaves nodes on Q: invariants, epsilon-consistency
    off the queue, and after a full drain (epsilon = 0) g = Dijkstra again."""
    obs, ops, seed, n0 = sc
    P = RRTX(BOUNDS, GOAL, START, delta=1.5, epsilon=eps, ball_constant=6.0,
             rng=np.random.default_rng(seed), obstacles=obs, block_size=32)
    P.grow(n0 + 60)

    def chk(op):
        errs = P.invariant_report()
        assert not errs, errs[:5]
        g, lmc, inq = P.g, P.lmc, set(P._Q.items())
        for v in range(P.n):
            if v not in inq:
                assert not (g[v] > lmc[v] + eps * (1 + 1e-12)), (v, g[v], lmc[v])

    apply_ops(P, ops, chk)
    if eps == 0.0:
        P.reduce_inconsistency(full=True)
        check_all(P, "after full drain")


def test_a_robot_standing_in_an_obstacle_has_no_free_edge():
    """A disc dropped over the robot: no free edge leads from it (the path's first edge crosses the disc,
    and robot_edge_free says so); the disc removed, the edge is free again."""
    P = RRTX(BOUNDS, GOAL, START, delta=1.0, epsilon=0.0, rng=np.random.default_rng(4))
    P.grow(1500)
    path = P.path()
    mid = path[0] + 0.5 * (path[1] - path[0])
    P.update_robot(mid)
    assert P.robot_edge_free and shapely_path_free(P.path(), list(P.obstacles))
    P.add_obstacle(Circle("over", mid, 0.2))  # around the robot only: v_bot keeps its path
    P.update_robot(mid)
    assert not P.robot_edge_free and P.path() is not None
    assert not shapely_path_free(P.path()[:2], list(P.obstacles))
    P.remove_obstacle("over")
    P.update_robot(mid)
    assert P.robot_edge_free and shapely_path_free(P.path(), list(P.obstacles))
