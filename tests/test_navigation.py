"""Navigation (Algorithm 1), the world and the geometry it relies on."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st
from shapely.geometry import Point, Polygon

from rrtqx.navigation import absolute_hold_input, augment, augmentation_radius, kinodynamic_distance, navigate
from rrtqx.scenario import load_scenario
from rrtqx.sim.world import World, random_forest, random_tree

from navsmall import small_scenario

finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)


@given(st.tuples(finite, finite, finite, finite), st.tuples(finite, finite, finite, finite))
@example((3.0, 4.0, 1.0, 0.0), (0.0, 5.0, 0.0, 0.0))
def test_kinodynamic_distance_is_distance_to_the_segment_line(a, b):
    a, b = np.array(a), np.array(b)
    d = float(kinodynamic_distance(a, b))
    pa, pb = a[:2], b[:2]
    if np.hypot(*pa) < 1e-6:
        assert d == 0.0 or np.isfinite(d)
        return
    u = pa / np.linalg.norm(pa)
    perp = pb - (pb @ u) * u  # hand computation: remove the component along the line
    assert abs(d - np.linalg.norm(perp)) <= 1e-9 * (1 + np.linalg.norm(pb))
    assert d <= np.linalg.norm(pb) + 1e-9


def test_kinodynamic_distance_by_hand():
    # BVP from (0, 0) to (10, 0): xbar0 = (-10, 0); at position (4, 3) xbar = (-6, 3) -> 3
    assert kinodynamic_distance([-10, 0, 0, 0], [-6, 3, 1, 2]) == pytest.approx(3.0)
    # diagonal: line y = x through x_r; point offset (1, -1) from it -> sqrt(2)
    assert kinodynamic_distance([-5, -5, 0, 0], [-2, -4, 0, 0]) == pytest.approx(np.sqrt(2))
    assert kinodynamic_distance([0, 0, 1, 1], [1, 1, 0, 0]) == 0.0


@settings(max_examples=60)
@given(st.integers(0, 10_000), st.integers(3, 9), st.floats(0.3, 4.0))
def test_clearance_matches_shapely(seed, k, r):
    rng = np.random.default_rng(seed)
    trees = {f"t{i}": random_tree(rng, rng.uniform(-10, 10, 2), r * rng.uniform(0.5, 1.5), k, f"t{i}")
             for i in range(4)}
    w = World(bounds=np.array([[-20.0, 20], [-20, 20]]), trees=trees)
    pts = rng.uniform(-15, 15, size=(40, 2))
    got = w.clearances(pts)
    shp = [Polygon(t.vertices) for t in trees.values()]
    for p, g in zip(pts, got):
        P = Point(p)
        inside = [s for s in shp if s.covers(P)]
        if inside:
            want = -max(s.exterior.distance(P) for s in inside)
        else:
            want = min(s.distance(P) for s in shp)
        assert abs(g - want) <= 1e-9 * (1 + abs(want)), (p, g, want)
        assert w.clearance(p) == pytest.approx(g)


@settings(max_examples=40)
@given(st.integers(0, 10_000), st.floats(0.01, 3.0), st.integers(3, 12), st.floats(0.05, 0.5))
def test_augmentation_contains_inflated_obstacle(seed, d_kin, p_kin, step):
    rng = np.random.default_rng(seed)
    tree = random_tree(rng, [0.0, 0.0], rng.uniform(0.5, 3.0), int(rng.integers(3, 9)), "t")
    r = augmentation_radius(d_kin, step)
    assert r >= d_kin and r - d_kin < step + 1e-12
    aug = Polygon(augment(tree, r, p_kin).vertices)
    inflated = Polygon(tree.vertices).buffer(d_kin, quad_segs=64)
    assert aug.buffer(1e-9).covers(inflated)


def test_absolute_hold_input_is_twenty_per_unit():
    sc = load_scenario("paper-vi-b")
    u = absolute_hold_input(sc.problem.A, sc.problem.B, [40.0, -40.0, 0.0, 0.0])
    assert u == pytest.approx([800.0, -800.0])  # 0.5 * 40 / 0.025


def test_world_schedules_vanish_reappear_and_defer():
    rng = np.random.default_rng(0)
    t0 = random_tree(rng, [0, 0], 1.0, 5, "a")
    w = World(bounds=np.array([[-10.0, 10], [-10, 10]]), trees={"a": t0},
              schedules={"a": [(1.0, None), (2.0, t0)]}, appear_margin=2.0)
    assert w.advance(0.5, [5, 5]) is False and "a" in w.present
    assert w.advance(1.0, [5, 5]) is True and "a" not in w.present
    assert w.clearance([0.0, 0.0]) == np.inf
    assert w.advance(2.5, [0.5, 0.0]) is False and "a" not in w.present and w.deferred == 1  # rover on it
    assert w.advance(2.6, [8.0, 8.0]) is True and "a" in w.present
    assert w.perceive([8.0, 8.0], 3.0) == {} and "a" in w.perceive([8.0, 8.0], 12.0)


def test_random_forest_keeps_endpoints_clear_and_gaps():
    sc = load_scenario("paper-vi-b")
    w = random_forest(sc.world, [-40, 40], [0, -40], np.random.default_rng(3))
    assert len(w.present) == sc.world.trees
    assert w.clearance([-40, 40]) >= sc.world.clear_radius - sc.world.tree_radius[1]
    assert w.clearance([0, -40]) > 0
    polys = [Polygon(t.vertices) for t in w.present.values()]
    gaps = [a.distance(b) for i, a in enumerate(polys) for b in polys[i + 1:]]
    assert min(gaps) >= sc.world.min_gap - 1e-9


def test_small_navigation_reaches_goal_without_collision(tmp_path):
    sc, _ = small_scenario(tmp_path)
    r = navigate(sc, seed=1)
    assert r.reached_goal and r.collisions == 0 and r.min_clearance > 0
    assert r.final_distance_to_goal < 1.5
    assert r.control_updates > 0 and r.max_kinodynamic_distance > 0
    assert r.augmentation_radius >= r.max_kinodynamic_distance
    # the true clearance is measured on the whole trajectory: recompute it from the history
    h = r.history
    assert np.min(r.world.clearances(np.stack([h["x"], h["y"]], axis=1))) >= r.min_clearance - 1e-12
    again = navigate(sc, seed=1)
    s1, s2 = r.summary(), again.summary()
    s1.pop("timing"); s2.pop("timing")
    assert s1 == s2


def test_collisions_are_recorded_not_hidden(tmp_path):
    # a tree planted on the straight start-goal line that the rover can never perceive
    sc, _ = small_scenario(tmp_path)
    import dataclasses

    sc = dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, perception_radius=1e-6,
                                                                max_time=60.0))
    tree = random_tree(np.random.default_rng(0), [0.0, 0.0], 2.0, 6, "wall")
    w = World(bounds=np.array([[-20.0, 20], [-20, 20]]), trees={"wall": tree})
    r = navigate(sc, seed=0, world=w, start=[-5.0, 5.0, 0, 0], goal=[5.0, -5.0, 0, 0])
    assert r.collisions >= 1 and r.collision_steps >= 1 and r.min_clearance < 0


@pytest.mark.slow
def test_small_navigation_with_vanishing_trees(tmp_path):
    sc, _ = small_scenario(tmp_path, dynamic="vanish")
    r = navigate(sc, seed=2, vary_endpoints=True)
    assert r.reached_goal and r.collisions == 0 and r.world_changes > 0


@pytest.mark.parametrize("dim, n", [(2, 4), (3, 6)])
def test_kinodynamic_distance_of_a_batch_is_each_states(dim, n):
    """The vectorised (7) over (N, n) states equals the one-state path row by row, in the plane and in space."""
    rng = np.random.default_rng(dim)
    a, b = rng.normal(size=(40, n)), rng.normal(size=(40, n))
    batch = kinodynamic_distance(a, b, dim)
    assert np.allclose(batch, [kinodynamic_distance(a[i], b[i], dim) for i in range(40)], rtol=1e-12, atol=1e-12)
