"""The 3-D city (uam-city): the world generator, the kinodynamic distance and augmentation in space,
and Algorithm 1 flying through it, each checked by independent geometry."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rrtqx.errors import ScenarioError
from rrtqx.navigation import augment, kinodynamic_distance, navigate
from rrtqx.planning.geometry import Box
from rrtqx.scenario import load_scenario, parse_scenario
from rrtqx.sim.city import random_city


def _clip_distance(p, boxes):
    """Distance to the nearest box by projection onto each box (independent of City.distances)."""
    return min(float(np.linalg.norm(p - np.clip(p, o.lo, o.hi))) for o in boxes)


@pytest.mark.parametrize("seed", range(6))
def test_city_layout(seed):
    sc = load_scenario("uam-city")
    w = sc.world
    s, g = np.array([-30.0, -30.0, 10.0]), np.array([30.0, 30.0, 10.0])
    city = random_city(w, s, g, np.random.default_rng(seed))
    boxes = list(city.present.values())
    assert 0 < len(boxes) <= w.blocks ** 2
    for o in boxes:
        assert o.lo[2] == w.bounds[2, 0] and w.building_height[0] <= o.hi[2] - o.lo[2] <= w.building_height[1]
        assert np.all(o.lo >= w.bounds[:, 0]) and np.all(o.hi <= w.bounds[:, 1])
        assert float(o.distance(s)[0]) >= w.clear_radius and float(o.distance(g)[0]) >= w.clear_radius
    # streets: two buildings never come closer than the street width horizontally
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            gap = np.maximum(np.maximum(a.lo[:2] - b.hi[:2], b.lo[:2] - a.hi[:2]), 0.0)
            assert float(gap.max()) >= w.street_width - 1e-9
    rng = np.random.default_rng(100 + seed)
    pts = rng.uniform(w.bounds[:, 0], w.bounds[:, 1], (200, 3))
    assert np.allclose(city.clearances(pts), [_clip_distance(p, boxes) for p in pts])
    for p in pts[:20]:
        seen = city.perceive(p, 15.0)
        assert set(seen) == {o.id for o in boxes if _clip_distance(p, [o]) <= 15.0}
        ids = list(city.present)  # and exactly the buildings of the distance table, in the city's order
        assert list(seen) == [ids[k] for k in np.flatnonzero(city.distances(p)[0] <= 15.0)]


def test_kinodynamic_distance_in_space_is_the_distance_to_the_line():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = rng.normal(size=6) * 5, rng.normal(size=6) * 5
        u = a[:3] / np.linalg.norm(a[:3])
        want = np.linalg.norm(b[:3] - (b[:3] @ u) * u)
        assert np.isclose(kinodynamic_distance(a, b, 3), want)
    a, b = np.array([3.0, 4.0, 0.0, 1.0]), np.array([1.0, -2.0, 0.0, 0.0])
    assert np.isclose(kinodynamic_distance(np.r_[a[:3], 0, 0, 0], np.r_[b[:3], 0, 0, 0], 3),
                      kinodynamic_distance(a[[0, 1, 3]], b[[0, 1, 3]]))


def test_the_augmentation_of_a_building_contains_the_ball_sum():
    rng = np.random.default_rng(4)
    o = Box("b", [0.0, 0.0, 0.0], [4.0, 6.0, 20.0])
    R = 1.7
    A = augment(o, R, 8)
    d = rng.normal(size=(2000, 3))
    p = np.clip(rng.uniform(-1, 21, (2000, 3)), o.lo, o.hi) + R * d / np.linalg.norm(d, axis=1)[:, None] * \
        rng.uniform(0, 1, (2000, 1))
    assert A.contains(p).all()


def test_a_city_needs_three_rows_of_bounds():
    raw = {"name": "x", "system": {"A": [[0.0]], "B": [[1.0]], "F": [[1.0]]}, "cost": {"M": [[1.0]], "R": [[1.0]], "gamma": 2.0,
                                                                       "P_T": [[1.0]], "horizon": 1.0},
           "world": {"kind": "city", "bounds": [[0.0, 1.0], [0.0, 1.0]]}}
    with pytest.raises(ScenarioError, match="world.bounds"):
        parse_scenario(raw)


def test_uam_city_flies_to_the_goal_clear_of_every_building():
    sc = load_scenario("uam-city")
    r = navigate(sc, 0)
    assert r.status == "ok" and r.reached_goal and r.collisions == 0 and r.min_clearance > 0.0
    tr = np.asarray(r.history["trajectory"], float)
    assert tr.shape[1] == 3 and np.linalg.norm(tr[-1] - sc.navigation.goal[:3]) < 2.0
    boxes = list(r.world.present.values())
    # the reported minimum clearance, against projection onto every box along the chords (independent)
    seg = float(np.max(np.linalg.norm(np.diff(tr, axis=0), axis=1)))
    t = np.linspace(0.0, 1.0, 5)[:, None, None]
    dense = (tr[:-1][None] + t * (tr[1:] - tr[:-1])[None]).reshape(-1, 3)
    truth = min(float(np.linalg.norm(dense - np.clip(dense, o.lo, o.hi), axis=1).min()) for o in boxes)
    truth -= sc.navigation.robot_radius
    assert -1e-9 <= r.min_clearance - truth <= seg + 1e-9
    # zero control stays where it starts: the learner, not the plant, flies
    zero = navigate(sc, 0, controller="zero", record=False)
    assert not zero.reached_goal and zero.final_distance_to_goal > 50.0


def test_uam_city_is_deterministic_per_seed():
    sc = dataclasses.replace(load_scenario("uam-city"))
    a = navigate(sc, 3, record=False).summary()
    b = navigate(sc, 3, record=False).summary()
    for k in ("reached_goal", "collisions", "min_clearance", "time_to_goal", "total_cost", "bvps", "replans"):
        assert a[k] == b[k], k
