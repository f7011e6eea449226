"""Several vehicles in one city (rrtqx.navigation.fleet): endpoints, the others as moving spheres, and flights
that never bring two vehicles or a vehicle and a building into contact."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time

import numpy as np
import pytest

from rrtqx.navigation.fleet import (CONFLICT_SEPARATION, MAX_ROBOTS, MIN_TRIP, SEPARATION_FACTOR, SPHERE_QUANTUM,
                                   Fleet, FleetView, clear_endpoints, fleet_endpoints, navigate_fleet, separations)
from rrtqx.errors import ParameterError
from rrtqx.scenario import load_scenario
from rrtqx.sim.city import City


@pytest.fixture(scope="module")
def sc():
    return load_scenario("uam-city")


@pytest.mark.parametrize("k", [2, 4, 8])
def test_endpoints_are_distinct_street_crossings(sc, k):
    ends = fleet_endpoints(sc, k, np.random.default_rng(k))
    pts = [tuple(p[:2]) for pair in ends for p in pair]
    assert len(set(pts)) == 2 * k
    for a, b in ends:
        assert np.linalg.norm(a[:2] - b[:2]) >= MIN_TRIP and np.all(a[3:] == 0) and np.all(b[3:] == 0)


def test_the_others_are_spheres_of_their_reach(sc):
    fleet = Fleet(3, [np.zeros(6), np.array([10.0, 0, 10, 0, 0, 0]), np.array([40.0, 0, 10, 0, 0, 0])], 0.5, 0.1)
    view = FleetView(City(sc.world.bounds, {}), fleet, 0)
    fleet.move(1, np.array([10.0, 0.0, 10.0, 3.0, 4.0, 0.0]))
    seen = view.perceive(np.zeros(3), 20.0)
    assert set(seen) == {"vehicle1"}  # vehicle 2 is beyond the perception radius, vehicle 0 is the viewer
    s = seen["vehicle1"]
    assert np.allclose(s.center, [10, 0, 10]) and np.isclose(s.radius, 0.5 + 5.0 * 0.1 + SPHERE_QUANTUM)
    fleet.move(1, np.array([10.1, 0.0, 10.0, 3.0, 4.0, 0.0]))  # less than the quantum: the same sphere
    assert view.perceive(np.zeros(3), 20.0)["vehicle1"] is s
    fleet.move(1, np.array([10.0 + SPHERE_QUANTUM, 0.0, 10.0, 3.0, 4.0, 0.0]))
    assert view.perceive(np.zeros(3), 20.0)["vehicle1"] is not s


def _parked_on_the_route(sc, monkeypatch):
    """An empty city; vehicle 0 flies corner to corner; vehicle 1 hovers at the point that vehicle 0,
    blind to it, flies through 15 m after its start (found by a first blind run with vehicle 1 far away)."""
    import rrtqx.navigation.fleet as fleet_mod

    monkeypatch.setattr(fleet_mod, "random_city", lambda spec, s, g, rng: City(spec.bounds, {}))
    a = (np.array([-30.0, -30.0, 10.0, 0, 0, 0]), np.array([30.0, 30.0, 10.0, 0, 0, 0]))
    far = np.array([45.0, -45.0, 38.0, 0, 0, 0])
    with monkeypatch.context() as m:
        m.setattr(Fleet, "spheres", lambda self, i: {})
        r = navigate_fleet(sc, 0, 2, endpoints=[a, (far, far.copy())], record=True)
    tr = np.asarray(r.vehicles[0].history["trajectory"], float)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(tr, axis=0), axis=1))]
    p = np.r_[tr[np.searchsorted(arc, 15.0)], 0.0, 0.0, 0.0]
    return [a, (p, p.copy())]


def test_a_vehicle_avoids_one_hovering_on_its_route(sc, monkeypatch):
    ends = _parked_on_the_route(sc, monkeypatch)
    r = navigate_fleet(sc, 0, 2, endpoints=ends, arrived="hover").summary()
    assert r["all_reached"] and r["fleet_collisions"] == 0 and r["building_collisions"] == 0
    assert r["min_separation"] > 0.0


def test_a_blind_vehicle_flies_into_one_hovering_on_its_route(sc, monkeypatch):
    """The check can fail: without the others' spheres the same flight collides."""
    ends = _parked_on_the_route(sc, monkeypatch)
    monkeypatch.setattr(Fleet, "spheres", lambda self, i: {})
    monkeypatch.setattr(Fleet, "near", lambda self, i, xyz, radius: {})
    t0 = time.perf_counter()
    r = navigate_fleet(sc, 0, 2, endpoints=ends, arrived="hover").summary()
    wall = time.perf_counter() - t0
    assert r["fleet_collisions"] == 1 and r["min_separation"] <= 0.0  # one pass through it: one contact episode
    assert 0.0 < r["timing"]["wall_time_s"] <= wall
    assert all(v["bvps"] == len(v["bvps_detail"]) for v in r["vehicles"])  # every BVP closed and recorded


def test_a_fleet_run_is_deterministic_per_seed(sc):
    a = navigate_fleet(sc, 11, 3).summary()
    b = navigate_fleet(sc, 11, 3).summary()
    for k in ("reached", "fleet_collisions", "building_collisions", "min_separation", "min_clearance", "sim_time"):
        assert a[k] == b[k], k
    assert a["reached"] == 3 and a["fleet_collisions"] == 0 and a["building_collisions"] == 0


@pytest.mark.parametrize("argv, field", [(["navigate", "uam-city", "--robots", "1"], "--robots"),
                                         (["navigate", "rover-di", "--robots", "2"], "--robots"),
                                         (["montecarlo", "uam-city", "--robots", "65", "--trials", "1"], "--robots")])
def test_bad_fleet_requests_are_usage_errors(argv, field):
    r = subprocess.run([sys.executable, "-m", "rrtqx.cli", *argv], capture_output=True, text=True)
    assert r.returncode == 2 and field in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def _strip_timing(out: dict) -> dict:
    out = dict(out)
    out.pop("timing")
    out["trials"] = [{k: v for k, v in r.items() if k != "timing"} for r in out["trials"]]
    return out


def test_fleet_trials_are_the_same_on_every_executor(sc):
    from rrtqx.experiments.montecarlo import run_fleet_montecarlo

    runs = [run_fleet_montecarlo(sc, 2, 2, 4, executor=e, workers=2) for e in ("serial", "process", "dask")]
    want = _strip_timing(runs[0])
    for r in runs[1:]:
        assert _strip_timing(r) == want
    assert want["totals"]["collision_free"] == 2


@pytest.mark.parametrize("k", [9, 32, MAX_ROBOTS])
def test_a_dense_sky_stacks_its_endpoints_over_the_crossings(sc, k):
    """More endpoints than the 16 crossings of uam-city: stacked, each pair still the separation apart,
    below the ceiling, every trip long enough, no endpoint shared."""
    ends = fleet_endpoints(sc, k, np.random.default_rng(k))
    pts = np.array([p[:3] for pair in ends for p in pair])
    assert len(ends) == k and len({tuple(p) for p in pts}) == 2 * k
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(2 * k) * 1e9
    assert d.min() >= SEPARATION_FACTOR * sc.navigation.robot_radius * (1 - 1e-12)
    assert pts[:, 2].max() <= sc.world.bounds[2][1] - SEPARATION_FACTOR * sc.navigation.robot_radius
    assert all(np.linalg.norm(a[:2] - b[:2]) >= MIN_TRIP for a, b in ends)


def test_separations_count_each_pair_once_per_conflict():
    r = 0.5
    inc = np.zeros((3, 3), np.bool_)
    far = np.array([[0.0, 0, 0], [10, 0, 0], [20, 0, 0]])
    near01 = np.array([[0.0, 0, 0], [2 * r + 1.0, 0, 0], [20, 0, 0]])  # 1.0 apart: closer than 2
    touch = np.array([[0.0, 0, 0], [2 * r, 0, 0], [20, 0, 0]])
    up = np.ones(3, np.bool_)
    least, new, touching = separations(far, r, CONFLICT_SEPARATION, inc, up)
    assert np.isclose(least, 10 - 2 * r) and new == 0 and touching == 0
    assert separations(near01, r, CONFLICT_SEPARATION, inc, up)[1] == 1  # the pair (0, 1) comes within 2
    assert separations(near01, r, CONFLICT_SEPARATION, inc, up)[1] == 0  # still in it: not counted again
    least, new, touching = separations(touch, r, CONFLICT_SEPARATION, inc, up)
    assert least <= 0 and new == 0 and touching == 1
    separations(far, r, CONFLICT_SEPARATION, inc, up)
    assert separations(near01, r, CONFLICT_SEPARATION, inc, up)[1] == 1  # a new episode counts again
    assert separations(far[:1], r, CONFLICT_SEPARATION, np.zeros((1, 1), np.bool_), up[:1])[0] == np.inf
    landed = np.array([True, False, True])  # vehicle 1 landed: its pairs are no traffic
    least, new, touching = separations(touch, r, CONFLICT_SEPARATION, inc, landed)
    assert np.isclose(least, 20 - 2 * r) and touching == 0 and not inc[0, 1]


def test_a_vehicle_that_arrived_lands_or_hovers(sc, monkeypatch):
    """Vehicle 1 starts at its goal: landed at once it is nobody's obstacle, and vehicle 0 flies through its
    point; hovering it is an obstacle vehicle 0 avoids (the next two tests)."""
    ends = _parked_on_the_route(sc, monkeypatch)
    landed = navigate_fleet(sc, 0, 2, endpoints=ends, arrived="land").summary()
    assert landed["all_reached"] and landed["vehicles"][1]["time_to_goal"] <= 2 * sc.navigation.dt
    assert landed["min_separation"] > 5.0  # the pair's separation stops once vehicle 1 has landed
    with pytest.raises(ParameterError, match="arrived"):
        navigate_fleet(sc, 0, 2, endpoints=ends, arrived="park")


def test_vehicles_not_flying_are_nobodys_obstacle(sc):
    fleet = Fleet(3, [np.zeros(6), np.array([5.0, 0, 10, 0, 0, 0]), np.array([8.0, 0, 10, 0, 0, 0])], 0.5, 0.1,
                  active=[0, 2])
    assert set(FleetView(City(sc.world.bounds, {}), fleet, 0).perceive(np.zeros(3), 20.0)) == {"vehicle2"}
    assert set(fleet.spheres(0)) == {"vehicle2"}
    fleet.land(2)
    assert fleet.spheres(0) == {} and fleet.near(0, np.zeros(3), 50.0) == {}


def test_every_other_active_vehicle_is_a_mover_to_each_vehicle(sc):
    """A vehicle's view schedules every other active vehicle as moving (never a static tree: its sphere over
    the goal is no failure, standing in it is an escape from a mover), those before it and after it alike."""
    starts = [np.array([10.0 * j, 0, 10, 0, 0, 0]) for j in range(5)]
    fleet = Fleet(5, starts, 0.5, 0.1, active=[0, 1, 3, 4])
    city = City(sc.world.bounds, {})
    for i in range(5):
        want = {f"vehicle{j}" for j in (0, 1, 3, 4) if j != i}
        assert set(FleetView(city, fleet, i).schedules) == want, i


@pytest.mark.slow
def test_a_vehicle_flown_alone_is_the_fleets_vehicle_in_the_same_city(sc):
    fleet = navigate_fleet(sc, 11, 3)
    solo = navigate_fleet(sc, 11, 3, alone=1)
    assert len(solo.vehicles) == 1 and solo.vehicles[0].start == fleet.vehicles[1].start
    assert solo.vehicles[0].goal == fleet.vehicles[1].goal and solo.vehicles[0].reached_goal
    assert solo.summary()["conflicts"] == 0 and solo.min_separation == np.inf
    for alone in (3, 4, -1):
        with pytest.raises(Exception, match="alone"):
            navigate_fleet(sc, 11, 3, alone=alone)


def test_a_sky_too_low_for_the_stacked_endpoints_is_refused(sc):
    """Below a 20 m ceiling the 16 crossings hold 2 layers (6 and 9 m, each 3 m below the ceiling or more):
    16 vehicles fit, 64 (8 layers, up to 27 m) do not."""
    b = [list(r) for r in sc.world.bounds]
    b[2][1] = 20.0
    low = dataclasses.replace(sc, world=dataclasses.replace(sc.world, bounds=b))
    assert len(fleet_endpoints(low, 16, np.random.default_rng(0))) == 16
    with pytest.raises(ParameterError, match="--robots: 64 vehicles need 128 endpoints"):
        fleet_endpoints(low, 64, np.random.default_rng(0))
    b[2][1] = 12.0  # the top layer (9 m) exactly the separation below the ceiling: it still fits
    edge = dataclasses.replace(sc, world=dataclasses.replace(sc.world, bounds=b))
    assert max(p[2] for pair in fleet_endpoints(edge, 16, np.random.default_rng(0)) for p in pair) == 9.0


def test_delays_against_flying_alone(sc):
    """fleet_delays: each vehicle's time to goal in the fleet minus its time alone (same city, endpoints and
    seeds); a number where both reached."""
    from rrtqx.navigation.fleet import fleet_delays

    r = navigate_fleet(sc, 11, 2)
    delays = fleet_delays(sc, 11, 2, r)
    assert r.summary()["all_reached"] and len(delays) == 2 and all(isinstance(dl, float) for dl in delays)
    solo = navigate_fleet(sc, 11, 2, alone=1).vehicles[0]
    assert delays[1] == pytest.approx(r.vehicles[1].time_to_goal - solo.time_to_goal)


def test_the_fleet_starts_where_the_vehicles_start():
    """The separation counted from the first instant is that of the starts: with two goals 3 m apart and the
    starts far apart, a flight cut after five steps keeps about the starts' separation (a fleet placed at
    the goals would report the goals')."""
    from rrtqx.experiments.montecarlo import with_navigation_overrides

    sc = load_scenario("uam-city")
    (s0, g0), (s1, _) = fleet_endpoints(sc, 2, np.random.default_rng(3))
    g1 = g0.copy()
    g1[0] += 3.0 if g0[0] < 0 else -3.0
    r = sc.navigation.robot_radius
    apart = float(np.linalg.norm(s0[:3] - s1[:3])) - 2 * r
    assert apart > 10.0
    short = with_navigation_overrides(sc, max_time=5 * sc.navigation.dt)
    out = navigate_fleet(short, 0, 2, endpoints=[(s0, g0), (s1, g1)])
    assert out.min_separation == pytest.approx(apart, abs=0.5)


def test_a_refused_sky_states_how_many_endpoints_it_holds(sc):
    """The refusal's capacity is the truth: half of it in vehicles fits, one vehicle more does not."""
    import re

    b = [list(r) for r in sc.world.bounds]
    b[2][1] = 20.0
    low = dataclasses.replace(sc, world=dataclasses.replace(sc.world, bounds=b))
    with pytest.raises(ParameterError) as e:
        fleet_endpoints(low, 64, np.random.default_rng(0))
    cap = int(re.search(r"crossings hold (\d+) stacked", str(e.value)).group(1))
    assert len(fleet_endpoints(low, cap // 2, np.random.default_rng(0))) == cap // 2
    with pytest.raises(ParameterError):
        fleet_endpoints(low, cap // 2 + 1, np.random.default_rng(0))


def test_a_cut_flight_reports_its_simulated_time_and_a_separation_every_twentieth_second(sc):
    from rrtqx.experiments.montecarlo import with_navigation_overrides

    short = with_navigation_overrides(sc, max_time=0.5)
    r = navigate_fleet(short, 3, 2, record=True)
    assert r.sim_time == pytest.approx(0.5, abs=1e-9)
    t = np.asarray(r.history["t"])
    np.testing.assert_allclose(t, 0.05 * np.arange(1, len(t) + 1), atol=1e-9)
    assert len(t) == 10 and len(r.history["separation"]) == 10
    assert r.timing["real_time_factor"] == pytest.approx(r.sim_time / r.timing["wall_time_s"], rel=1e-12)
    for v in r.summary()["vehicles"]:  # the BVP each was flying when the flight was cut is closed and recorded
        assert v["bvps"] == len(v["bvps_detail"]) >= 1 and v["bvps_detail"][-1]["end"] == "max_time"


def test_the_fleet_seed_defaults_to_zero(sc):
    """A fleet flown without a seed is the seed-0 fleet (its endpoints, hence its first separation), and
    another seed draws another one."""
    from rrtqx.experiments.montecarlo import with_navigation_overrides

    short = with_navigation_overrides(sc, max_time=3 * sc.navigation.dt)
    first = [navigate_fleet(short, *s, robots=2).min_separation for s in ((), (0,), (1,))]
    assert first[0] == first[1] != first[2]


def _reference_refresh(pos, vel, centre, reach, active, i, radius, period):
    """The renewal and the proximity test in numpy (the fleet's formulas, vectorised): due vehicles, new arrays."""
    r = radius + np.sqrt(np.einsum("ij,ij->i", vel, vel)) * period + SPHERE_QUANTUM
    dc = pos - centre
    need = ((np.sqrt(np.einsum("ij,ij->i", dc, dc)) >= SPHERE_QUANTUM) | (r > reach)) & active
    need[i] = False
    centre, reach = centre.copy(), reach.copy()
    centre[need], reach[need] = pos[need], r[need]
    return np.flatnonzero(need), centre, reach


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_sphere_renewal_and_proximity_are_the_formulas(seed):
    """renew_spheres and spheres_near against the formulas in numpy, bit for bit, over random fleets with
    vehicles at exactly the quantum from their centre, at exactly their reach, within it (slowed down), landed,
    and never seen."""
    from rrtqx.navigation.fleet import renew_spheres, spheres_near

    rng = np.random.default_rng(seed)
    for _ in range(40):
        k = int(rng.integers(1, 40))
        pos = rng.uniform(-50, 50, (k, 3))
        vel = rng.normal(0, 2, (k, 3)) * (rng.random((k, 1)) < 0.8)
        centre = pos + rng.normal(0, 0.2, (k, 3))
        edge = rng.random(k) < 0.3  # exactly the quantum away along x
        centre[edge] = pos[edge] - [SPHERE_QUANTUM, 0.0, 0.0]
        reach = 0.5 + np.sqrt(np.einsum("ij,ij->i", vel, vel)) * 0.1 + SPHERE_QUANTUM
        reach[rng.random(k) < 0.3] -= 1e-3  # outgrown
        reach[rng.random(k) < 0.2] += 1e-3  # slowed down: the larger sphere is kept
        reach[rng.random(k) < 0.1] = -np.inf  # no sphere yet
        active = rng.random(k) < 0.85
        i = int(rng.integers(k))
        want, c_ref, r_ref = _reference_refresh(pos, vel, centre, reach, active, i, 0.5, 0.1)
        got = renew_spheres(pos, vel, centre, reach, active, i, 0.5, 0.1, SPHERE_QUANTUM)
        assert np.array_equal(got, want) and np.array_equal(centre, c_ref) and np.array_equal(reach, r_ref)
        xyz, radius = rng.uniform(-50, 50, 3), float(rng.uniform(0, 30))
        dc = centre - xyz
        hit = (np.sqrt(np.einsum("ij,ij->i", dc, dc)) - reach <= radius) & active
        hit[i] = False
        assert np.array_equal(spheres_near(centre, reach, active, i, xyz, radius), np.flatnonzero(hit))


def test_the_compiled_kinodynamic_distance_in_space_is_the_float_formula():
    """(7) in space, compiled (the navigator's and the fleet's step), is the cross product's norm over the
    position's in Python floats, bit for bit (zero position included), and kinodynamic_distance gives it."""
    import math

    from rrtqx.navigation._step_kernel import kinodynamic_distance_3d
    from rrtqx.navigation.augmentation import kinodynamic_distance

    def floats(a, b):
        ax, ay, az, bx, by, bz = (float(v) for v in (*a[:3], *b[:3]))
        cross = math.sqrt((ay * bz - az * by) ** 2 + (az * bx - ax * bz) ** 2 + (ax * by - ay * bx) ** 2)
        d0 = math.sqrt(ax * ax + ay * ay + az * az)
        return cross / d0 if d0 > 0 else 0.0

    rng = np.random.default_rng(4)
    for k in range(500):
        a, b = rng.normal(0, 10 ** rng.uniform(-3, 2), 6), rng.normal(0, 10 ** rng.uniform(-3, 2), 6)
        if k % 50 == 0:
            a[:3] = 0.0
        assert kinodynamic_distance_3d(a, b) == floats(a, b) == float(kinodynamic_distance(a, b, 3))


def test_the_city_keeps_only_the_buildings_clear_of_every_endpoint():
    """clear_endpoints drops a building that comes within the radius of a start or a goal (one beside each) and
    keeps those farther off, one of them at exactly the radius (not within it)."""
    from rrtqx.planning.geometry import Box

    ends = [(np.array([0.0, 0.0, 5.0]), np.array([100.0, 0.0, 5.0]))]
    near_start = Box("a", [1.0, -1.0, 0.0], [3.0, 1.0, 10.0])     # 1 m from the start
    near_goal = Box("b", [96.0, -1.0, 0.0], [98.5, 1.0, 10.0])    # 1.5 m from the goal
    clear = Box("c", [50.0, 10.0, 0.0], [60.0, 20.0, 10.0])      # far from both
    edge = Box("d", [0.0, 2.0, 0.0], [4.0, 6.0, 10.0])           # 2 m from the start
    city = City([[-10, 110], [-30, 30], [0, 40]], {o.id: o for o in (near_start, near_goal, clear, edge)})
    out = clear_endpoints(city, ends, 2.0)
    assert sorted(out.present) == ["c", "d"] and out.requested == 2


def test_a_vehicles_velocity_is_read_from_any_state_that_has_one():
    """Fleet.move: the position is x[:3] and the velocity x[3:6] for a state of 6 entries or more (a plant with
    further states, an acceleration say, keeps its velocity there); a 3-entry state or a hover has none."""
    fleet = Fleet(2, [np.zeros(6), np.ones(6)], 0.5, 0.1)
    fleet.move(0, np.arange(9.0))
    assert fleet.pos[0].tolist() == [0.0, 1.0, 2.0] and fleet.vel[0].tolist() == [3.0, 4.0, 5.0]
    fleet.move(0, np.arange(6.0) + 1)
    assert fleet.vel[0].tolist() == [4.0, 5.0, 6.0]
    fleet.move(0, np.arange(9.0), hover=True)
    assert fleet.vel[0].tolist() == [0.0, 0.0, 0.0]
    fleet.move(1, np.array([7.0, 8.0, 9.0]))
    assert fleet.pos[1].tolist() == [7.0, 8.0, 9.0] and fleet.vel[1].tolist() == [0.0, 0.0, 0.0]

