"""Leaving an augmentation the vehicle stands in (rrtqx.navigation.escape): the escape point's geometry,
and a vehicle that finds another vehicle's inflated sphere around it flies out instead of on into it."""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrtqx.navigation import encounters as enc
from rrtqx.navigation.escape import escape_waypoint, exit_distance
from rrtqx.navigation.fleet import Fleet, FleetView
from rrtqx.navigation.navigator import Navigator
from rrtqx.navigation.parts import build_parts
from rrtqx.planning.geometry import Box, Sphere
from rrtqx.scenario import load_scenario

BOUNDS = np.array([[-20.0, 20.0]] * 3)


def test_out_of_one_sphere_straight_away_from_its_centre():
    s = Sphere("s", [0.0, 0.0, 0.0], 2.0)
    p = np.array([0.5, 0.0, 0.0])
    q = escape_waypoint(p, [s], BOUNDS, margin=0.25, window=0.2)
    exit_ = 2.0 - 0.5
    assert np.allclose(q[1:], 0.0, atol=1e-6) and q[0] > p[0]
    assert q[0] - p[0] == pytest.approx((exit_ + 0.25) / 0.8, rel=1e-6)
    assert not s.contains(q[None])[0]


def test_from_just_inside_a_sphere_out_through_the_near_side():
    """0.1 inside a ball's surface: the exit is 0.1 away along the outward normal, plus the margin; no direction
    whose backward extension leaves the ball gives a nearer point."""
    s = Sphere("s", [0.0, 0.0, 0.0], 5.0)
    p = np.array([4.9, 0.0, 0.0])
    q = escape_waypoint(p, [s], BOUNDS, margin=0.3)
    assert np.allclose(q, [4.9 + 0.1 + 0.3, 0.0, 0.0], atol=1e-6)


def test_out_of_a_box_through_its_nearest_face():
    b = Box("b", [-1.0, -3.0, -3.0], [4.0, 3.0, 3.0])
    q = escape_waypoint(np.array([0.0, 0.0, 0.0]), [b], BOUNDS, margin=0.1)
    assert np.allclose(q, [-1.1, 0.0, 0.0], atol=1e-6)


def test_nothing_to_leave_and_no_way_out():
    s = Sphere("s", [0.0, 0.0, 0.0], 1.0)
    assert escape_waypoint(np.array([5.0, 0.0, 0.0]), [s], BOUNDS, margin=0.1) is None
    big = Sphere("big", [0.0, 0.0, 0.0], 100.0)  # its outside lies beyond the world's box
    assert escape_waypoint(np.array([0.0, 0.0, 0.0]), [big], BOUNDS, margin=0.1) is None


def test_a_wall_behind_turns_the_escape_aside():
    """Straight away from the sphere is a wall: the escape goes another way, and its segment misses the wall."""
    s = Sphere("s", [0.0, 0.0, 0.0], 2.0)
    wall = Box("w", [1.0, -0.5, -0.5], [1.5, 0.5, 0.5])
    p = np.array([0.5, 0.0, 0.0])
    q = escape_waypoint(p, [s, wall], BOUNDS, margin=0.25)
    assert q is not None and not s.contains(q[None])[0] and not wall.contains(q[None])[0]
    assert not wall.segments_hit(p[None], q[None])[0]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3), st.floats(0.5, 3.0)),
                min_size=1, max_size=4),
       st.lists(st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(-8, 8), st.floats(0.2, 2.0)), max_size=3))
def test_the_escape_point_is_outside_everything_and_reached_along_a_free_segment(balls, boxes):
    obs = [Sphere(f"s{i}", b[:3], b[3]) for i, b in enumerate(balls)]
    obs += [Box(f"b{i}", np.array(b[:3]) - b[3], np.array(b[:3]) + b[3]) for i, b in enumerate(boxes)]
    p = np.array(balls[0][:3])  # inside the first sphere
    q = escape_waypoint(p, obs, BOUNDS, margin=0.1)
    if q is None:
        return
    assert np.all(q >= BOUNDS[:, 0]) and np.all(q <= BOUNDS[:, 1])
    assert not any(o.contains(q[None])[0] for o in obs)
    assert not any(o.segments_hit(p[None], q[None])[0] for o in obs if not o.contains(p[None])[0])


def test_the_exit_distance_is_exact():
    s = Sphere("s", [1.0, 2.0, 3.0], 2.0)
    u = np.array([0.0, 0.6, 0.8])
    p = np.array([1.0, 2.0, 3.0])
    assert exit_distance(s, p, u) == pytest.approx(s.hit_radius)
    b = Box("b", [0.0, 0.0, 0.0], [2.0, 2.0, 2.0])
    assert exit_distance(b, np.array([0.5, 1.0, 1.0]), np.array([1.0, 0.0, 0.0])) == pytest.approx(1.5, abs=1e-6)
    assert exit_distance(b, np.array([5.0, 1.0, 1.0]), np.array([1.0, 0.0, 0.0])) == 0.0


def _jump(sc, seed: int, gap: float = 1.4) -> tuple[float, int]:
    """The encounters' route: once the vehicle flies toward a waypoint over 3 m away (after 5 s), another
    vehicle appears ``gap`` ahead of it on its edge and hovers there (surfaces ``gap - 2 r`` apart: the
    vehicle stands in its inflated sphere). Returns the least separation over the next 8 s and the escapes."""
    nav = sc.navigation
    city, start, goal, _, s_vehicle = enc._setup(sc, seed)
    far = np.r_[BOUNDS[:, 1] + 1e3, np.zeros(3)]
    fleet = Fleet(2, [start, far], nav.robot_radius, nav.perception_period)
    nv = Navigator(build_parts(sc, s_vehicle, start=start, goal=goal, world=FleetView(city, fleet, 0),
                               controller="learner"), dynamics=nav.dynamics, record=False, record_gains=False)
    other, t_jump, seps = far, None, []
    while (t_jump is None or nv.t < t_jump + 8.0) and nv.failure is None and not nv.step():
        fleet.move(0, nv.x)
        ahead = nv.x_r[:3] - nv.x[:3]
        if t_jump is None and nv.t >= 5.0 and np.linalg.norm(ahead) > 3.0:
            other, t_jump = np.r_[nv.x[:3] + gap * ahead / np.linalg.norm(ahead), np.zeros(3)], nv.t
        fleet.move(1, other)
        if t_jump is not None:
            seps.append(float(np.linalg.norm(nv.x[:3] - other[:3])) - 2 * nav.robot_radius)
    assert t_jump is not None
    return min(seps), nv.stats["escapes"]


@pytest.mark.parametrize("seed", [0, 1])
def test_a_vehicle_in_another_ones_inflated_sphere_flies_out(seed):
    sep, escapes = _jump(load_scenario("uam-city"), seed)
    assert escapes >= 1 and sep > 0.0


def test_without_the_escape_it_flies_on_into_the_other(monkeypatch):
    """The mutant: no escape; the vehicle holds its BVP, whose waypoint lies beyond the other vehicle."""
    monkeypatch.setattr(Navigator, "escape", lambda self: None)
    sep, _ = _jump(load_scenario("uam-city"), 0)
    assert sep <= 0.0


def test_without_the_blocked_edge_the_planner_keeps_the_old_path(monkeypatch):
    """The mutant: a robot standing in an obstacle keeps its path (the retarget's verdict ignored), so no
    escape starts and it flies into the other vehicle."""
    from rrtqx.planning import rrtx_robot

    orig = rrtx_robot.Robot._retarget

    def keep(self):
        orig(self)
        self._bot_edge_valid = True

    monkeypatch.setattr(rrtx_robot.Robot, "_retarget", keep)
    sep, escapes = _jump(load_scenario("uam-city"), 0)
    assert escapes == 0 and sep <= 0.0


def test_a_way_out_that_only_goes_down_is_found():
    """Standing at a sphere's centre (no direction away from it) in the top corner of the world: every
    direction with a positive component leaves the world's box before it leaves the sphere, so the way
    out has only negative components (an escape that tried only the nonnegative directions finds none)."""
    s = Sphere("s", [0.0, 0.0, 0.0], 2.0)
    top = np.array([[-20.0, 1.0]] * 3)
    q = escape_waypoint(np.zeros(3), [s], top, margin=0.1)
    assert q is not None and np.all(q <= 0.0) and np.any(q < 0.0)
    assert np.linalg.norm(q) == pytest.approx(2.0 + 0.1, rel=1e-6)
    assert not s.contains(q[None])[0]


def test_off_the_lattice_the_escape_leaves_straight_away_from_the_centre():
    """The shortest way out of one ball is along the ray from its centre; for a point off every lattice
    direction no lattice ray is as short, so the escape must take the direction away from the centre."""
    s = Sphere("s", [1.0, -2.0, 0.5], 3.0)
    p = np.array([1.3, -1.5, 0.6])
    w = p - s.center
    q = escape_waypoint(p, [s], BOUNDS, margin=0.2, window=0.1)
    d = q - p
    assert np.allclose(np.cross(d, w), 0.0, atol=1e-9) and float(d @ w) > 0.0
    assert np.linalg.norm(d) == pytest.approx((s.hit_radius - np.linalg.norm(w) + 0.2) / 0.9, rel=1e-9)


def test_a_direction_that_leaves_the_world_is_passed_over_for_the_next():
    """Straight away from the centre (+x) the exit point lies past the world's edge: that direction is
    skipped and another, inside the world, is taken."""
    s = Sphere("s", [0.0, 0.0, 0.0], 2.0)
    edge = np.array([[-20.0, 2.0], [-20.0, 20.0], [-20.0, 20.0]])
    q = escape_waypoint(np.array([0.5, 0.0, 0.0]), [s], edge, margin=0.25)
    assert q is not None and q[0] <= 2.0 and not s.contains(q[None])[0]


def test_the_nearest_face_wins_over_the_direction_away_from_the_centre():
    """In a box whose centre is off the point's nearest face normal, the shortest way out is along the axis
    to that face (1.0), not away from the centre (1.2): the axis directions must be among the candidates."""
    b = Box("b", [-1.0, -3.0, -3.0], [4.0, 3.0, 5.0])
    q = escape_waypoint(np.array([0.0, 0.0, 0.0]), [b], BOUNDS, margin=0.1)
    np.testing.assert_allclose(q, [-1.1, 0.0, 0.0], atol=1e-6)


def test_the_kinodynamic_distance_of_many_start_states_to_one_is_each_ones():
    from rrtqx.navigation.augmentation import kinodynamic_distance

    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(5, 6)), rng.normal(size=6)
    for dim in (2, 3):
        many = kinodynamic_distance(a, b, dim)
        assert np.shape(many) == (5,)
        np.testing.assert_allclose(many, [kinodynamic_distance(r, b, dim) for r in a], rtol=1e-12)


def test_the_direction_away_weighs_each_containing_ball_by_its_depth():
    """``_away``: the sum over the containing obstacles of (r - |p - c|) (p - c) / |p - c|, normalised; p lies
    4 deep in the first ball and 1 deep in the second, so the direction is (4, -1, 0) / sqrt(17)."""
    from rrtqx.navigation.escape import _away

    a, b = Sphere("a", [0.0, 0.0, 0.0], 5.0), Sphere("b", [1.0, 3.0, 0.0], 4.0)
    u = _away(np.array([1.0, 0.0, 0.0]), [a, b])
    np.testing.assert_allclose(u, np.array([4.0, -1.0, 0.0]) / np.sqrt(17.0), rtol=0, atol=1e-8)  # radii padded 1e-9


def test_a_ball_whose_centre_the_point_is_at_gives_no_direction_and_the_others_decide():
    """``_away`` skips a containing ball whose centre is the point itself (no direction away from it): the
    other containing ball decides; alone, such a ball gives none."""
    from rrtqx.navigation.escape import _away

    a, b = Sphere("a", [1.0, 0.0, 0.0], 5.0), Sphere("b", [1.0, 3.0, 0.0], 4.0)
    np.testing.assert_allclose(_away(np.array([1.0, 0.0, 0.0]), [a, b]), [0.0, -1.0, 0.0], rtol=0, atol=1e-12)
    assert _away(np.array([1.0, 0.0, 0.0]), [a]) is None

