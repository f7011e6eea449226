"""Units of the navigation that its flights cannot pin down: the augmentation's rounding and its zero, (7)
for one state, the escape's exit distance and directions, the fleet's trips, crossings and refusals, and
the encounters' intruder direction."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from rrtqx.errors import ParameterError
from rrtqx.navigation import encounters as enc
from rrtqx.navigation.augmentation import augment, augmentation_radius, kinodynamic_distance
from rrtqx.navigation.escape import _directions, exit_distance
from rrtqx.navigation.fleet import MIN_TRIP, _trips, fleet_endpoints, navigate_fleet
from rrtqx.planning.geometry import Box, ConvexPolygon, Sphere, regular_polygon
from rrtqx.scenario import load_scenario


def test_an_augmentation_of_zero_is_the_obstacle_itself():
    """With the augmentation off (radius 0) the planner meets the obstacles as they are, not a grown copy."""
    poly = ConvexPolygon("p", regular_polygon(5, 2.0) + [3.0, 4.0])
    box = Box("b", [0.0, 0.0, 0.0], [1.0, 2.0, 3.0])
    for o in (poly, box):
        assert augment(o, 0.0, 8) is o
        assert augment(o, 0.5, 8) is not o


def test_the_augmentation_radius_rounds_up_to_the_step_and_keeps_a_multiple():
    assert augmentation_radius(0.5, 0.25) == 0.5
    assert augmentation_radius(0.75, 0.25) == 0.75
    assert augmentation_radius(0.5, 0.25, margin=0.25) == 0.75
    assert augmentation_radius(0.51, 0.25) == 0.75
    assert augmentation_radius(0.0, 0.25) == 0.0


def test_one_state_in_the_plane_is_computed_in_floats():
    """(7) for one state (every navigation step) is a numpy float from plain float arithmetic:
    |a_x b_y - a_y b_x| / hypot(a_x, a_y) with math.hypot, which differs from numpy's hypot in the last bit
    for some states (measured: 88 of 20,000 random pairs)."""
    rng = np.random.default_rng(3)
    for _ in range(5000):
        a = rng.normal(size=4) * rng.choice([1e-3, 1.0, 1e3])
        b = rng.normal(size=4) * rng.choice([1e-3, 1.0, 1e3])
        d = kinodynamic_distance(a, b, 2)
        assert type(d) is np.float64
        assert d == abs(float(a[0]) * float(b[1]) - float(a[1]) * float(b[0])) / math.hypot(a[0], a[1])
    assert kinodynamic_distance(np.zeros(4), np.ones(4), 2) == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_a_batch_of_states_gets_the_distance_of_each(dim):
    """(7) for one BVP start and a batch of states of any shape (a flight (N, n), the tube's (B, N, n)) is the
    one-state value of each, in the plane and in space."""
    rng = np.random.default_rng(dim)
    n = 4 if dim == 2 else 6
    a = rng.normal(size=n) * 5
    for shape in ((7, n), (3, 5, n)):
        b = rng.normal(size=shape) * 5
        d = kinodynamic_distance(a, b, dim)
        assert d.shape == shape[:-1]
        want = np.array([kinodynamic_distance(a, x, dim) for x in b.reshape(-1, n)]).reshape(shape[:-1])
        np.testing.assert_allclose(d, want, rtol=1e-12, atol=1e-12)


def test_the_exit_distance_of_a_ball_near_its_edge():
    """Along a chord: the closed form sqrt(R^2 - |w|^2 + (u.w)^2) - u.w, also where it is below 1."""
    s = Sphere("s", [0.0, 0.0, 0.0], 1.0)
    R = s.hit_radius
    for p, u in (([0.5, 0.0, 0.0], [0.0, 1.0, 0.0]), ([0.9, 0.0, 0.0], [0.0, 0.0, 1.0]),
                 ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), ([0.3, 0.2, 0.0], [0.6, 0.8, 0.0])):
        p, u = np.array(p), np.array(u)
        b = float(u @ p)
        assert exit_distance(s, p, u) == pytest.approx(math.sqrt(R * R - p @ p + b * b) - b, rel=1e-12)
    small = Sphere("t", [1.0, 1.0, 1.0], 0.2)
    assert exit_distance(small, np.array([1.0, 1.0, 1.0]), np.array([0.0, 1.0, 0.0])) == pytest.approx(small.hit_radius)


@pytest.mark.parametrize("dim", [2, 3])
def test_the_escape_tries_every_lattice_direction(dim):
    """The unit lattice directions: the 3^d - 1 nonzero vectors of {-1, 0, 1}^d, normalised; ``away`` first."""
    want = {tuple(np.round(np.array(v) / np.linalg.norm(v), 12))
            for v in itertools.product((-1, 0, 1), repeat=dim) if any(v)}
    got = _directions(dim, None)
    assert len(got) == 3 ** dim - 1 and {tuple(np.round(v, 12)) for v in got} == want
    away = np.ones(dim) / math.sqrt(dim)
    assert _directions(dim, away)[0] is away and len(_directions(dim, away)) == 3 ** dim


def test_a_trip_of_exactly_the_least_length_is_allowed():
    sites = np.array([[0.0, 0.0], [MIN_TRIP, 0.0]])
    assert sorted(map(sorted, _trips(sites, 1, np.random.default_rng(0)))) == [[0, 1]]
    with pytest.raises(ParameterError):
        _trips(np.array([[0.0, 0.0], [MIN_TRIP * (1 - 1e-9), 0.0]]), 1, np.random.default_rng(0))


def _city(blocks: int, half: float):
    sc = load_scenario("uam-city")
    b = np.array(sc.world.bounds, float)
    b[:2] = [[-half, half], [-half, half]]
    return dataclasses.replace(sc, world=dataclasses.replace(sc.world, bounds=b, blocks=blocks))


def test_the_endpoints_stand_on_the_crossings_of_blocks_that_do_not_divide_the_city():
    """The crossings are the corners lo + i (hi - lo) / blocks, also where that is no whole number."""
    sc = _city(3, 100.0)
    crossings = {-100.0 + 200.0 / 3, -100.0 + 400.0 / 3}
    for seed in range(3):
        for x0, x1 in fleet_endpoints(sc, 2, np.random.default_rng(seed)):
            for p in (x0, x1):
                assert p[0] in crossings and p[1] in crossings, p[:2]


@pytest.mark.parametrize("blocks", [1, 2])
def test_a_city_of_fewer_than_two_crossings_is_refused_as_such(blocks):
    with pytest.raises(ParameterError, match="street crossings hold"):
        fleet_endpoints(_city(blocks, 50.0), 2, np.random.default_rng(0))


def test_a_vehicle_flown_alone_is_one_of_the_fleet():
    sc = load_scenario("uam-city")
    with pytest.raises(ParameterError, match=r"alone: expected a vehicle of the fleet \(0 to 2\); found 3$"):
        navigate_fleet(sc, 0, 3, alone=3)


def _arc(n: int, k: int) -> dict:
    """A blind flight along a circle of radius 20 m at 10 m height, n samples, closest to the crossing at k."""
    th = np.linspace(0.0, 1.5, n)
    x = np.stack([20 * np.cos(th), 20 * np.sin(th), np.full(n, 10.0)], axis=1)
    t = np.arange(n) * 0.01
    return {"t": t, "x": x, "t_star": float(t[k]), "p_star": x[k].copy()}


def test_the_intruder_flies_along_the_vehicles_heading_at_t_star():
    """The heading is the chord of the blind flight over 50 samples either side of t*: on a circle that is
    the tangent at t*, exactly, and the three encounters take it against, across and along."""
    blind = _arc(400, 100)
    th = 1.5 * 100 / 399  # the angle at sample 100
    tangent = np.array([-math.sin(th), math.cos(th), 0.0])
    head, cross, over = (enc._intruder(name, blind).direction
                         for name in ("head-on at 1 m/s", "crossing at 1 m/s", "overtaking at 0.5 m/s"))
    assert np.allclose(over, tangent, atol=1e-12) and np.allclose(head, -tangent, atol=1e-12)
    assert np.allclose(cross, [-tangent[1], tangent[0], 0.0], atol=1e-12)


def test_near_the_end_of_the_flight_the_heading_window_stops_at_its_last_sample():
    blind = _arc(60, 55)
    u = enc._intruder("overtaking at 0.5 m/s", blind).direction
    chord = blind["x"][59] - blind["x"][5]
    chord[2] = 0.0
    assert np.allclose(u, chord / np.linalg.norm(chord), atol=1e-12)


def test_the_cruising_heights_fill_the_documented_band():
    """docs/navigation.md: endpoints at cruising heights drawn uniformly between 6 and 14, trips at least 40."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "navigation.md").read_text()
    assert "at cruising heights drawn uniformly between 6 and 14" in " ".join(doc.split())
    assert "to another at least 40 apart" in " ".join(doc.split()) and MIN_TRIP == 40.0
    sc = load_scenario("uam-city")
    z = np.array([p[2] for seed in range(40) for pair in fleet_endpoints(sc, 4, np.random.default_rng(seed))
                  for p in pair])
    assert z.min() >= 6.0 and z.max() <= 14.0
    assert z.min() < 6.3 and z.max() > 13.7  # 320 uniform draws reach within 0.3 of both ends
