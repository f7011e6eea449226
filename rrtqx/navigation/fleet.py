"""Several vehicles sharing the sky: k copies of Algorithm 1 in one world, each with its own RRT^X and
its own online learner, each seeing the others as moving obstacles.

Endpoints (:func:`fleet_endpoints`)
    The street crossings of the city (the corners of its blocks, the border ones excluded) at a
    cruising height drawn per vehicle from ``FLEET_ALTITUDE``; vehicle i flies from one crossing to
    another at least ``MIN_TRIP`` apart horizontally, no two vehicles share a start or a goal, and
    starts and goals are ``SEPARATION_FACTOR`` robot radii apart or more.
Perception of the others (:class:`FleetView`)
    Every vehicle's world is a view of the one city: the buildings as they are, and each other
    vehicle j within the perception radius as a sphere around its current position of radius
    ``r_j + |v_j| T_p + q``: its radius, the distance it can cover in one perception period T_p at
    its current speed, and the quantum q by which the sphere's centre is updated (a sphere moves
    only once j has moved q or more, so the planner repairs for motion, not for rounding).  A
    vehicle's own planner adds its radius and D_rob^kin (the augmentation (8)) on top.  Spheres of
    vehicles that left the perception radius are dropped as the navigation drops vanished obstacles
    it can see are gone; a vehicle that reached its goal hovers there and stays an obstacle.
Truth
    The buildings' clearance as in the single run, and every step the distance between every
    two vehicles' centres minus both radii: a step with a non-positive separation is a
    vehicle-vehicle collision, counted (``fleet_collisions``), never hidden.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.navigation.navigator import Navigator
from rrtqx.navigation.parts import as_seedseq, build_parts
from rrtqx.navigation.result import collect_result
from rrtqx.planning.geometry import Sphere
from rrtqx.scenario import Scenario
from rrtqx.sim.city import City, random_city

__all__ = ["FleetView", "FleetResult", "fleet_endpoints", "navigate_fleet"]

#: cruising heights of the endpoints, drawn per vehicle
FLEET_ALTITUDE = (6.0, 14.0)
#: least horizontal distance between a vehicle's start and its goal
MIN_TRIP = 40.0
#: endpoints of different vehicles at least this many robot radii apart
SEPARATION_FACTOR = 6.0
#: the quantum of the others' sphere centres
SPHERE_QUANTUM = 0.25


def fleet_endpoints(scenario: Scenario, k: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """k (start, goal) states at street crossings (see the module docstring)."""
    w, n = scenario.world, scenario.problem.n
    b = np.asarray(w.bounds, float)
    cell = (b[:2, 1] - b[:2, 0]) / w.blocks
    xs = [b[0, 0] + i * cell[0] for i in range(1, w.blocks)]
    ys = [b[1, 0] + j * cell[1] for j in range(1, w.blocks)]
    crossings = np.array([(x, y) for x in xs for y in ys])
    if len(crossings) < 2 * k:
        raise ParameterError(f"--robots: {k} vehicles need {2 * k} street crossings; the city has {len(crossings)}")
    sep = SEPARATION_FACTOR * scenario.navigation.robot_radius
    for _ in range(1000):
        order = rng.permutation(len(crossings))
        starts, goals, used = [], [], set()
        for i in order:
            if len(starts) == k:
                break
            far = [j for j in order if j not in used and j != i
                   and np.linalg.norm(crossings[j] - crossings[i]) >= MIN_TRIP]
            if i in used or not far:
                continue
            j = far[0]
            used.update((i, j))
            starts.append(i); goals.append(j)
        if len(starts) == k:
            break
    else:  # pragma: no cover - the crossings of a 5 x 5 city always allow 4 trips
        raise ParameterError(f"--robots: no {k} trips of at least {MIN_TRIP:g} between distinct street crossings")
    out = []
    for i, j in zip(starts, goals):
        x0, x1 = np.zeros(n), np.zeros(n)
        x0[:2], x1[:2] = crossings[i], crossings[j]
        x0[2], x1[2] = rng.uniform(*FLEET_ALTITUDE, size=2)
        out.append((x0, x1))
    pts = np.array([p[:3] for pair in out for p in pair])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(len(pts)) * 1e9
    if d.min() < sep:  # pragma: no cover - distinct crossings are a block apart
        raise ParameterError("--robots: two endpoints closer than the vehicles' separation")
    return out


class FleetView:
    """Vehicle ``i``'s view of the city: the buildings and the other vehicles' spheres."""

    def __init__(self, city: City, fleet: "Fleet", i: int):
        self.city, self.fleet, self.i = city, fleet, i
        self.bounds = city.bounds
        self.trees = city.trees
        self.deferred = 0
        self.changes = 0
        self.schedules = {f"vehicle{j}": () for j in range(fleet.k) if j != i}  # they move: never "static"

    @property
    def present(self) -> dict:
        out = dict(self.city.present)
        out.update(self.fleet.spheres(self.i))
        return out

    def advance(self, t: float, robot_xy) -> bool:
        return False

    def clearance(self, xyz) -> float:
        return self.city.clearance(xyz)

    def clearances(self, xyz) -> np.ndarray:
        return self.city.clearances(xyz)

    def perceive(self, xyz, radius: float) -> dict:
        seen = self.city.perceive(xyz, radius)
        for oid, s in self.fleet.spheres(self.i).items():
            if float(s.distance(np.asarray(xyz, float)[None])[0]) <= radius:
                seen[oid] = s
        return seen

    def to_json(self) -> dict:
        return self.city.to_json()


class Fleet:
    """The vehicles' positions and the spheres the others see (updated by the quantum)."""

    def __init__(self, k: int, starts: list[np.ndarray], radius: float, period: float):
        self.k, self.radius, self.period = k, radius, period
        self.pos = [np.asarray(s, float)[:3].copy() for s in starts]
        self.vel = [np.zeros(3) for _ in range(k)]
        self._sphere: list = [None] * k
        self._centre = [None] * k

    def move(self, j: int, x: np.ndarray) -> None:
        self.pos[j] = np.asarray(x[:3], float).copy()
        self.vel[j] = np.asarray(x[3:6], float).copy() if len(x) >= 6 else np.zeros(3)

    def sphere(self, j: int) -> Sphere:
        c, s = self._centre[j], self._sphere[j]
        reach = self.radius + float(np.linalg.norm(self.vel[j])) * self.period + SPHERE_QUANTUM
        if s is None or np.linalg.norm(self.pos[j] - c) >= SPHERE_QUANTUM or reach > s.radius:
            self._centre[j] = self.pos[j].copy()
            self._sphere[j] = s = Sphere(f"vehicle{j}", self.pos[j], reach)
        return s

    def spheres(self, i: int) -> dict:
        return {f"vehicle{j}": self.sphere(j) for j in range(self.k) if j != i}

    def min_separation(self) -> float:
        P = np.array(self.pos)
        d = np.linalg.norm(P[:, None] - P[None], axis=2)
        np.fill_diagonal(d, math.inf)
        return float(d.min()) - 2.0 * self.radius


@dataclass
class FleetResult:
    """Outcome of one fleet run: one :class:`~rrtqx.navigation.NavigationResult` per vehicle and the
    vehicle-vehicle separation."""

    vehicles: list
    fleet_collisions: int
    min_separation: float
    sim_time: float
    timing: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)

    def summary(self) -> dict:
        rows = [v.summary() for v in self.vehicles]
        return {"robots": len(rows), "all_reached": all(r["reached_goal"] for r in rows),
                "reached": sum(r["reached_goal"] for r in rows),
                "building_collisions": sum(r["collisions"] for r in rows),
                "fleet_collisions": self.fleet_collisions, "min_separation": self.min_separation,
                "min_clearance": min(r["min_clearance"] for r in rows), "sim_time": self.sim_time,
                "vehicles": rows, "timing": self.timing}


def navigate_fleet(scenario: Scenario, seed=0, robots: int = 4, *, controller="learner",
                   record: bool = False, endpoints=None) -> FleetResult:
    """Fly ``robots`` vehicles of the scenario through one random city (see the module docstring).

    Every vehicle has its own seed (a child of the run's), RRT^X and learner; all step together with
    the scenario's ``dt`` until every one has reached its goal, failed, or ``max_time`` passed.
    ``endpoints`` (a list of (start, goal) states, one per vehicle) replaces the drawn ones.

    Raises
    ------
    ParameterError
        A scenario that is not a city, fewer than 2 or more than 8 vehicles.
    """
    wall0 = time.perf_counter()
    if scenario.world.kind != "city" or scenario.navigation is None:
        raise ParameterError(f"--robots: expected a city scenario with [navigation] (uam-city); found {scenario.name}")
    if not 2 <= int(robots) <= 8:
        raise ParameterError(f"--robots: expected 2 to 8 vehicles; found {robots}")
    k, nav = int(robots), scenario.navigation
    ss = as_seedseq(seed)
    s_world, s_ends, *s_veh = ss.spawn(2 + k)
    ends = fleet_endpoints(scenario, k, np.random.default_rng(s_ends)) if endpoints is None else \
        [(np.asarray(a, float), np.asarray(b, float)) for a, b in endpoints]
    if len(ends) != k:
        raise ParameterError(f"endpoints: expected {k} (start, goal) pairs; found {len(ends)}")
    city = _clear_endpoints(random_city(scenario.world, ends[0][0][:3], ends[0][1][:3], np.random.default_rng(s_world)),
                            ends, scenario.world.clear_radius)
    fleet = Fleet(k, [e[0] for e in ends], nav.robot_radius, nav.perception_period)
    navs = []
    for j in range(k):
        parts = build_parts(scenario, s_veh[j], start=ends[j][0], goal=ends[j][1], world=FleetView(city, fleet, j),
                            controller=controller)
        navs.append(Navigator(parts, dynamics=nav.dynamics, record=record, record_gains=False))
    done = [False] * k
    reached_t = [None] * k
    t, collisions, in_coll, min_sep = 0.0, 0, False, fleet.min_separation()
    hist: dict = {"t": [], "separation": []}
    stride = max(1, int(round(0.05 / nav.dt)))
    for _ in range(int(math.ceil(nav.max_time / nav.dt))):
        for j, nv in enumerate(navs):
            if done[j]:
                continue
            if nv.step():
                done[j], reached_t[j] = True, nv.t
            elif nv.failure is not None:
                done[j] = True
            fleet.move(j, nv.x)
            if done[j]:
                fleet.vel[j][:] = 0.0  # it hovers where it stopped
        t += nav.dt
        sep = fleet.min_separation()
        min_sep = min(min_sep, sep)
        collisions += 1 if sep <= 0.0 and not in_coll else 0
        in_coll = sep <= 0.0
        if record and len(hist["t"]) * stride <= int(round(t / nav.dt)) - stride:
            hist["t"].append(t)
            hist["separation"].append(sep)
        if all(done):
            break
    wall = time.perf_counter() - wall0
    results = []
    for j, nv in enumerate(navs):
        if nv.bvp is not None:
            nv.close_bvp("failed" if nv.failure else "max_time")
        results.append(collect_result(nv, reached_t[j] is not None, reached_t[j], wall))
    return FleetResult(vehicles=results, fleet_collisions=collisions, min_separation=min_sep, sim_time=t,
                       timing={"wall_time_s": wall, "real_time_factor": t / wall if wall > 0 else None},
                       history=hist if record else {})


def _clear_endpoints(city: City, ends, clear_radius: float) -> City:
    """The city without the buildings that come within ``clear_radius`` of any vehicle's start or goal."""
    pts = [p[:3] for pair in ends for p in pair]
    keep = {oid: o for oid, o in city.present.items()
            if min(float(o.distance(p)[0]) for p in pts) >= clear_radius}
    out = City(city.bounds, keep)
    out.requested = len(keep)
    return out
