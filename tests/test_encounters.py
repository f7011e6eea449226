"""Scripted encounters (rrtqx.navigation.encounters) and the report's check on them: the vehicle avoids
intruders it must avoid, the blind control collides, and a vehicle that does not perceive the others
fails the check (the mutant the fleet check alone lets pass)."""

from __future__ import annotations

import numpy as np
import pytest

import rrtqx.navigation.encounters as enc
from rrtqx.navigation.fleet import FleetView
from rrtqx.scenario import load_scenario
from rrtqx_verify.report.sections.uam_city import _encounter_check

GATED = [nm for nm, (_, v) in enc.ENCOUNTERS.items() if v <= enc.AVOIDED_SPEED]


@pytest.fixture(scope="module")
def sc():
    return load_scenario("uam-city")


@pytest.fixture(scope="module")
def blind(sc):
    return enc.blind_flight(sc, 1)


def test_the_intruder_is_where_the_blind_vehicle_passes_the_crossing(sc, blind):
    c = enc.central_crossing(sc)
    assert np.linalg.norm(blind["p_star"][:2] - c) < 4.0  # the route goes through the crossing
    # p* is the blind flight's closest point to the crossing, at t*: no recorded point is closer
    assert np.all(np.linalg.norm(blind["x"][:, :2] - c, axis=1) >= np.linalg.norm(blind["p_star"][:2] - c))
    assert blind["t_star"] in blind["t"] and np.array_equal(blind["x"][list(blind["t"]).index(blind["t_star"])],
                                                            blind["p_star"])
    for nm in enc.ENCOUNTERS:
        e = enc._intruder(nm, blind)
        assert np.allclose(e.at(e.t_star)[:3], blind["p_star"])
        assert np.isclose(np.linalg.norm(e.at(0.0)[3:]), enc.ENCOUNTERS[nm][1])
        assert enc._control_separation(blind, e, sc.navigation.robot_radius) == pytest.approx(-1.0)


def test_the_check_passes_on_an_encounter_the_vehicle_avoids(sc, monkeypatch):
    """The unmutated side of the next test (every encounter of the report: the report's own runs)."""
    monkeypatch.setattr(enc, "ENCOUNTERS", {GATED[0]: enc.ENCOUNTERS[GATED[0]]})
    check, rows = _encounter_check(sc, 1, 1)
    assert check.verdict == "PASS", check.evidence
    assert rows[0]["min_separation"] > 0 and rows[0]["control_min_separation"] <= 0 and rows[0]["must_avoid"]


def test_a_vehicle_blind_to_the_others_fails_the_check(sc, monkeypatch):
    """The mutant a fleet that never meets lets pass: FleetView without the others' spheres."""
    monkeypatch.setattr(enc, "ENCOUNTERS", {GATED[0]: enc.ENCOUNTERS[GATED[0]]})
    orig = FleetView.__init__
    monkeypatch.setattr(FleetView, "__init__", lambda self, city, fleet, i, see_others=True:
                        orig(self, city, fleet, i, see_others=False))
    check, rows = _encounter_check(sc, 1, 1)
    assert check.verdict == "FAIL" and rows[0]["min_separation"] <= 0.0


def test_a_check_that_evaluated_nothing_fails(sc, monkeypatch):
    monkeypatch.setattr(enc, "ENCOUNTERS", {})
    monkeypatch.setattr(enc, "encounter_rows", lambda *a, **k: [])
    check, _ = _encounter_check(sc, 1, 1)
    assert check.verdict == "FAIL" and "evaluated nothing" in check.evidence


def test_every_encounter_is_named_by_its_speed():
    """"... at v m/s" names the intruder's speed (the gate reads the speed, a reader the name)."""
    for nm, (kind, speed) in enc.ENCOUNTERS.items():
        assert nm.startswith(kind) and nm.endswith(f" at {speed:g} m/s"), nm


@pytest.mark.parametrize("crossing", [None, (30.0, -70.0)])
def test_the_route_runs_straight_through_the_crossing(sc, monkeypatch, crossing):
    """Start and goal lie LEG either side of the central crossing along x, at the encounters' height (the
    city's own crossing, and one off the diagonal, x != y)."""
    if crossing is not None:
        monkeypatch.setattr(enc, "central_crossing", lambda scenario: np.array(crossing))
    start, goal, c = enc._route(sc)
    np.testing.assert_allclose((start[:2] + goal[:2]) / 2, c[:2])
    np.testing.assert_allclose(goal[:3] - start[:3], [2 * enc.LEG, 0.0, 0.0])
    assert start[2] == goal[2] == enc.HEIGHT


def test_the_blind_record_starts_at_zero_and_its_separation_is_the_surface_distance(sc, blind):
    """The record's clock starts at 0 and steps by dt; the least separation is min |x - x_other| - 2 r over
    the flown steps (the other vehicle parked far away, unseen)."""
    dt, r = sc.navigation.dt, sc.navigation.robot_radius
    t = blind["t"]
    assert t[0] == 0.0 and np.allclose(np.diff(t), dt)
    far = np.asarray(sc.world.bounds, float)[:, 1] + 1e3
    want = float(np.min(np.linalg.norm(blind["x"][1:] - far, axis=1))) - 2.0 * r
    assert blind["min_separation"] == pytest.approx(want, rel=1e-12)


def test_a_crossing_intruder_flies_square_to_the_route():
    """The crossing intruder's velocity is the route's heading turned a quarter left, whatever the heading."""
    t = np.linspace(0.0, 20.0, 201)
    for ang in (0.3, 2.0, -1.1):
        h = np.array([np.cos(ang), np.sin(ang), 0.0])
        blind = {"t": t, "t_star": 10.0, "x": t[:, None] * h[None] + np.array([1.0, 2.0, 30.0]),
                 "p_star": 10.0 * h + np.array([1.0, 2.0, 30.0])}
        name = next(nm for nm, (kind, _) in enc.ENCOUNTERS.items() if kind == "crossing")
        e = enc._intruder(name, blind)
        v = e.at(0.0)[3:] / enc.ENCOUNTERS[name][1]
        np.testing.assert_allclose(v, [-h[1], h[0], 0.0], atol=1e-12)
