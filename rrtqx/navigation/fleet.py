"""Several vehicles sharing the sky: k copies of Algorithm 1 in one world, each with its own RRT^X and
its own online learner, each seeing the others as moving obstacles.

Endpoints (:func:`fleet_endpoints`)
    The street crossings of the city (the corners of its blocks, the border ones excluded) at a
    cruising height drawn per vehicle from ``FLEET_ALTITUDE``; vehicle i flies from one crossing to
    another at least ``MIN_TRIP`` apart horizontally, no two vehicles share a start or a goal, and
    starts and goals are ``SEPARATION_FACTOR`` robot radii apart or more. A fleet with more endpoints
    than crossings (up to ``MAX_ROBOTS`` vehicles) stacks them over the crossings, that far apart.
Perception of the others (:class:`FleetView`)
    Every vehicle's world is a view of the one city: the buildings as they are, and each other
    vehicle j within the perception radius as a sphere around its current position of radius
    ``r_j + |v_j| T_p + q``: its radius, the distance it can cover in one perception period T_p at
    its current speed, and the quantum q by which the sphere's centre is updated (a sphere moves
    only once j has moved q or more, so the planner repairs for motion, not for rounding).  A
    vehicle's own planner adds its radius and D_rob^kin (the augmentation (8)) on top.  Spheres of
    vehicles that left the perception radius are dropped as the navigation drops vanished obstacles
    it can see are gone. A vehicle that reached its goal lands there and leaves the sky (an arriving
    aircraft leaves a traffic simulation; ``arrived="hover"`` keeps it hovering as an obstacle instead:
    endpoints stacked ``SEPARATION_FACTOR`` radii apart then lie within the neighbours' inflated
    spheres, and a hovering vehicle can swallow another's goal for good). Two
    vehicles closer than that augmentation stand in each other's inflated spheres and have no path:
    each flies straight out (the navigator's escape) instead of waiting for the other.
Truth and traffic
    The buildings' clearance as in the single run, and every step the distance between every
    two vehicles' centres minus both radii (one compiled pass over the pairs, :func:`separations`):
    a step with a non-positive separation is a vehicle-vehicle collision, counted
    (``fleet_collisions``), never hidden. For density studies, ``conflicts`` counts the times a pair
    comes closer than ``CONFLICT_SEPARATION``, and :func:`fleet_delays` each vehicle's delay against
    flying alone in the same city.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from rrtqx.controllers import LearnerController
from rrtqx.errors import ParameterError
from rrtqx.learning.batch import LearnerBatch, batchable
from rrtqx.navigation._fleet_kernel import act_rows
from rrtqx.navigation.navigator import Navigator
from rrtqx.navigation.parts import as_seedseq, build_parts
from rrtqx.navigation.result import collect_result
from rrtqx.planning.geometry import Sphere
from rrtqx.scenario import Scenario
from rrtqx.sim.city import City, random_city

__all__ = ["FleetView", "FleetResult", "fleet_endpoints", "navigate_fleet", "fleet_delays", "separations",
           "clear_endpoints", "CONFLICT_SEPARATION", "MAX_ROBOTS"]

#: cruising heights of the endpoints, drawn per vehicle
FLEET_ALTITUDE = (6.0, 14.0)
#: least horizontal distance between a vehicle's start and its goal
MIN_TRIP = 40.0
#: endpoints of different vehicles at least this many robot radii apart
SEPARATION_FACTOR = 6.0
#: the quantum of the others' sphere centres
SPHERE_QUANTUM = 0.25
#: a conflict: two vehicles whose surfaces come closer than this (metres; the loss of separation a traffic
#: study counts, four robot radii of uam-city), counted once per pair each time it begins
CONFLICT_SEPARATION = 2.0
#: the most vehicles of one fleet
MAX_ROBOTS = 64


def fleet_endpoints(scenario: Scenario, k: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """k (start, goal) states at street crossings (see the module docstring).

    While the crossings outnumber the endpoints (2k), every endpoint has a crossing of its own at a height
    drawn from ``FLEET_ALTITUDE``. A denser sky stacks ``L = ceil(2k / crossings)`` endpoints over each
    crossing, at heights ``FLEET_ALTITUDE[0] + l s`` (l < L, s the endpoints' separation), below the
    ceiling by ``s`` at least.
    """
    w, n = scenario.world, scenario.problem.n
    b = np.asarray(w.bounds, float)
    cell = (b[:2, 1] - b[:2, 0]) / w.blocks
    xs = [b[0, 0] + i * cell[0] for i in range(1, w.blocks)]
    ys = [b[1, 0] + j * cell[1] for j in range(1, w.blocks)]
    crossings = np.array([(x, y) for x in xs for y in ys])
    sep = SEPARATION_FACTOR * scenario.navigation.robot_radius
    layers = max(1, math.ceil(2 * k / max(1, len(crossings))))
    heights = FLEET_ALTITUDE[0] + sep * np.arange(layers)
    if len(crossings) < 2 or (layers > 1 and heights[-1] > b[2, 1] - sep):
        raise ParameterError(f"--robots: {k} vehicles need {2 * k} endpoints; the city's {len(crossings)} street "
                             f"crossings hold {len(crossings) * int((b[2, 1] - sep - FLEET_ALTITUDE[0]) // sep + 1)} "
                             f"stacked {sep:g} apart below its ceiling")
    sites = np.repeat(crossings, layers, axis=0)  # site a: crossing a // layers, layer a % layers
    pairs = _trips(sites, k, rng)
    out = []
    for i, j in pairs:
        x0, x1 = np.zeros(n), np.zeros(n)
        x0[:2], x1[:2] = sites[i], sites[j]
        if layers == 1:
            x0[2], x1[2] = rng.uniform(*FLEET_ALTITUDE, size=2)
        else:
            x0[2], x1[2] = heights[i % layers], heights[j % layers]
        out.append((x0, x1))
    pts = np.array([p[:3] for pair in out for p in pair])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(len(pts)) * 1e9
    if d.min() < sep * (1 - 1e-12):  # pragma: no cover - distinct crossings are a block apart, layers s apart
        raise ParameterError("--robots: two endpoints closer than the vehicles' separation")
    return out


def _trips(sites: np.ndarray, k: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """k (start, goal) pairs of distinct sites at least ``MIN_TRIP`` apart horizontally."""
    for _ in range(1000):
        order = rng.permutation(len(sites))
        pairs, used = [], set()
        for i in order:
            if len(pairs) == k:
                break
            far = [j for j in order if j not in used and j != i
                   and np.linalg.norm(sites[j] - sites[i]) >= MIN_TRIP]
            if i in used or not far:
                continue
            used.update((i, far[0]))
            pairs.append((i, far[0]))
        if len(pairs) == k:
            return pairs
    raise ParameterError(f"--robots: no {k} trips of at least {MIN_TRIP:g} between distinct street crossings")


class FleetView:
    """Vehicle ``i``'s view of the city: the buildings and the other vehicles' spheres (none with
    ``see_others`` false: the control of an encounter, a vehicle blind to the others)."""

    def __init__(self, city: City, fleet: "Fleet", i: int, see_others: bool = True):
        self.city, self.fleet, self.i, self.see_others = city, fleet, i, bool(see_others)
        self.bounds = city.bounds
        self.trees = city.trees
        self.deferred = 0
        self.changes = 0
        self.schedules = {f"vehicle{j}": () for j in np.flatnonzero(fleet.active) if j != i}  # they move: never "static"

    @property
    def present(self) -> dict:
        out = dict(self.city.present)
        if self.see_others:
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
        if self.see_others:
            seen.update(self.fleet.near(self.i, xyz, radius))
        return seen

    def to_json(self) -> dict:
        return self.city.to_json()


class Fleet:
    """The vehicles' positions and the spheres the others see (updated by the quantum).

    A sphere is renewed when another vehicle looks at it and only then (as before: lazily), once its
    vehicle has moved ``SPHERE_QUANTUM`` from its centre or outgrown its radius; the test runs over all
    vehicles at once, and :meth:`near` finds the spheres within a distance of a point in one vectorised
    pass over the centres (no Python loop over the fleet). Vehicles not ``active`` (a vehicle flying
    alone in its fleet's city) are nobody's obstacle.
    """

    def __init__(self, k: int, starts: list[np.ndarray], radius: float, period: float, active=None):
        self.k, self.radius, self.period = k, radius, period
        self.pos = np.array([np.asarray(s, float)[:3] for s in starts])
        self.vel = np.zeros((k, 3))
        self.active = np.ones(k, bool) if active is None else np.isin(np.arange(k), list(active))
        self.centre = self.pos.copy()
        self.reach = np.full(k, -np.inf)  # no sphere yet
        self._sphere: list = [None] * k

    def move(self, j: int, x: np.ndarray, hover: bool = False) -> None:
        """Vehicle j is at state ``x`` (position, then velocity when it has one); ``hover``: it stopped there
        (velocity zero, and it stays an obstacle)."""
        self.pos[j] = np.asarray(x[:3], float)
        self.vel[j] = np.asarray(x[3:6], float) if len(x) >= 6 and not hover else 0.0

    def _refresh(self, i: int) -> None:
        """Renew the spheres of the active vehicles other than ``i`` that moved by the quantum or outgrew theirs."""
        for j in renew_spheres(self.pos, self.vel, self.centre, self.reach, self.active, i, self.radius, self.period,
                               SPHERE_QUANTUM).tolist():
            self._sphere[j] = Sphere(f"vehicle{j}", self.pos[j].copy(), float(self.reach[j]))

    def spheres(self, i: int) -> dict:
        """Every other active vehicle's sphere, by obstacle id."""
        self._refresh(i)
        return {f"vehicle{j}": self._sphere[j] for j in np.flatnonzero(self.active) if j != i}

    def near(self, i: int, xyz, radius: float) -> dict:
        """The other active vehicles' spheres within ``radius`` of the point (surface distance)."""
        self._refresh(i)
        hit = spheres_near(self.centre, self.reach, self.active, i, np.asarray(xyz, float), float(radius))
        return {f"vehicle{j}": self._sphere[j] for j in hit.tolist()}

    def land(self, j: int) -> None:
        """Vehicle j reached its goal and landed: it leaves the sky, nobody's obstacle from now on."""
        self.active[j] = False


@njit(cache=True)
def _sq3(a, j, b=None):
    """``|a[j]|^2`` (``|a[j] - b|^2`` with ``b``) summed as ``(x^2 + z^2) + y^2``: the order in which numpy's
    einsum sums three products on this project's machines, kept so that the fleets fly as they were
    measured and fixed from now on by this code, not by numpy's dispatch."""
    e0, e1, e2 = (a[j, 0], a[j, 1], a[j, 2]) if b is None else (a[j, 0] - b[0], a[j, 1] - b[1], a[j, 2] - b[2])
    return (e0 * e0 + e2 * e2) + e1 * e1


@njit(cache=True)
def renew_spheres(pos, vel, centre, reach, active, i, radius, period, quantum):
    """The active vehicles other than ``i`` whose sphere is due (moved ``quantum`` from its centre, or its reach
    ``radius + |v| period + quantum`` grew), in ascending order; their centres and reaches are renewed."""
    k = pos.shape[0]
    out = np.empty(k, dtype=np.int64)
    m = 0
    for j in range(k):
        r = radius + math.sqrt(_sq3(vel, j)) * period + quantum
        if (math.sqrt(_sq3(pos, j, centre[j])) >= quantum or r > reach[j]) and active[j] and j != i:
            centre[j, :] = pos[j, :]
            reach[j] = r
            out[m] = j
            m += 1
    return out[:m]


@njit(cache=True)
def spheres_near(centre, reach, active, i, xyz, radius):
    """The active vehicles other than ``i`` whose sphere's surface is within ``radius`` of the point, ascending."""
    k = centre.shape[0]
    out = np.empty(k, dtype=np.int64)
    m = 0
    for j in range(k):
        if math.sqrt(_sq3(centre, j, xyz)) - reach[j] <= radius and active[j] and j != i:
            out[m] = j
            m += 1
    return out[:m]


@njit(cache=True)
def separations(pos, radius, conflict, in_conflict, airborne):
    """The least surface distance ``|p_i - p_j| - 2 r`` over the pairs of vehicles both ``airborne``, and the
    pairs that have just come closer than ``conflict`` (``in_conflict`` (k, k) holds each pair's state and is
    updated; an empty one counts nothing). Returns (least separation, new conflicts, pairs closer than zero)."""
    k = pos.shape[0]
    least, new, touching = np.inf, 0, 0
    track = in_conflict.shape[0] == k
    for i in range(k):
        for j in range(i + 1, k):
            if not (airborne[i] and airborne[j]):
                if track:
                    in_conflict[i, j] = False
                continue
            dx, dy, dz = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2]
            sep = math.sqrt(dx * dx + dy * dy + dz * dz) - 2.0 * radius
            least = min(least, sep)
            touching += sep <= 0.0
            if track:
                now = sep < conflict
                new += now and not in_conflict[i, j]
                in_conflict[i, j] = now
    return least, new, touching


@dataclass
class FleetResult:
    """Outcome of one fleet run: one :class:`~rrtqx.navigation.NavigationResult` per vehicle and the
    vehicle-vehicle traffic: the least separation, contacts (``fleet_collisions``: steps at which two
    vehicles touch begin an episode) and conflicts (a pair closer than ``CONFLICT_SEPARATION``, once per
    pair per episode)."""

    vehicles: list
    fleet_collisions: int
    min_separation: float
    sim_time: float
    conflicts: int
    timing: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)

    def summary(self) -> dict:
        rows = [v.summary() for v in self.vehicles]
        return {"robots": len(rows), "all_reached": all(r["reached_goal"] for r in rows),
                "reached": sum(r["reached_goal"] for r in rows),
                "building_collisions": sum(r["collisions"] for r in rows),
                "fleet_collisions": self.fleet_collisions, "min_separation": self.min_separation,
                "conflicts": self.conflicts, "conflict_separation": CONFLICT_SEPARATION,
                "min_clearance": min(r["min_clearance"] for r in rows), "sim_time": self.sim_time,
                "vehicles": rows, "timing": self.timing}


def navigate_fleet(scenario: Scenario, seed=0, robots: int = 4, *, controller="learner",
                   record: bool = False, endpoints=None, alone: int | None = None,
                   arrived: str = "land") -> FleetResult:
    """Fly ``robots`` vehicles of the scenario through one random city (see the module docstring).

    Every vehicle has its own seed (a child of the run's), RRT^X and learner; all step together with
    the scenario's ``dt`` until every one has reached its goal, failed, or ``max_time`` passed.
    ``endpoints`` (a list of (start, goal) states, one per vehicle) replaces the drawn ones. ``alone = j``
    flies vehicle j of this fleet by itself: the same city, endpoints and seeds, the others absent (the
    reference of its delay, :func:`fleet_delays`); the result then holds that one vehicle. ``arrived``: a
    vehicle at its goal lands and leaves the sky (``"land"``) or hovers there, an obstacle to the others
    (``"hover"``).

    Raises
    ------
    ParameterError
        A scenario that is not a city, fewer than 2 or more than ``MAX_ROBOTS`` vehicles.
    """
    wall0 = time.perf_counter()
    if scenario.world.kind != "city" or scenario.navigation is None:
        raise ParameterError(f"--robots: expected a city scenario with [navigation] (uam-city); found {scenario.name}")
    if arrived not in ("land", "hover"):
        raise ParameterError(f"arrived: expected 'land' or 'hover'; found {arrived!r}")
    if not 2 <= int(robots) <= MAX_ROBOTS:
        raise ParameterError(f"--robots: expected 2 to {MAX_ROBOTS} vehicles; found {robots}")
    k, nav = int(robots), scenario.navigation
    if alone is not None and not 0 <= int(alone) < k:
        raise ParameterError(f"alone: expected a vehicle of the fleet (0 to {k - 1}); found {alone}")
    ss = as_seedseq(seed)
    s_world, s_ends, *s_veh = ss.spawn(2 + k)
    ends = fleet_endpoints(scenario, k, np.random.default_rng(s_ends)) if endpoints is None else \
        [(np.asarray(a, float), np.asarray(b, float)) for a, b in endpoints]
    if len(ends) != k:
        raise ParameterError(f"endpoints: expected {k} (start, goal) pairs; found {len(ends)}")
    city = clear_endpoints(random_city(scenario.world, ends[0][0][:3], ends[0][1][:3], np.random.default_rng(s_world)),
                            ends, scenario.world.clear_radius)
    flying = list(range(k)) if alone is None else [int(alone)]
    fleet = Fleet(k, [e[0] for e in ends], nav.robot_radius, nav.perception_period, active=flying)
    navs = {}
    for j in flying:
        parts = build_parts(scenario, s_veh[j], start=ends[j][0], goal=ends[j][1], world=FleetView(city, fleet, j),
                            controller=controller)
        navs[j] = Navigator(parts, dynamics=nav.dynamics, record=record, record_gains=False)
    reached_t, traffic = _fly(navs, fleet, nav, record, arrived)
    wall = time.perf_counter() - wall0
    results = []
    for j, nv in navs.items():
        if nv.bvp is not None:
            nv.close_bvp("failed" if nv.failure else "max_time")
        results.append(collect_result(nv, reached_t[j] is not None, reached_t[j], wall))
    t = traffic.pop("t")
    return FleetResult(vehicles=results, sim_time=t, **traffic,
                       timing={"wall_time_s": wall, "real_time_factor": t / wall if wall > 0 else None})


def _fly(navs: dict, fleet: Fleet, nav, record: bool, arrived: str = "land") -> tuple[dict, dict]:
    """Step every vehicle together until all are done; returns the times they reached their goals and the
    traffic (least separation, contacts, conflicts, the separation history when recording). A vehicle that
    reached its goal lands (``arrived = "land"``: it leaves the sky and the traffic) or hovers there as an
    obstacle (``"hover"``); one that failed hovers where it stopped."""
    done = {j: False for j in navs}
    reached_t = {j: None for j in navs}
    flying = np.flatnonzero(fleet.active)
    airborne = np.ones(len(flying), np.bool_)
    slot = {int(j): a for a, j in enumerate(flying)}
    in_conflict = np.zeros((len(flying),) * 2, np.bool_)
    min_sep, _, _ = separations(fleet.pos[flying], fleet.radius, CONFLICT_SEPARATION, in_conflict, airborne)
    t, collisions, conflicts, in_coll = 0.0, 0, 0, False
    hist: dict = {"t": [], "separation": []}
    stride = max(1, int(round(0.05 / nav.dt)))
    batch = _learner_batch(navs)
    rows = _FleetRows.of(navs, batch)
    for _ in range(int(math.ceil(nav.max_time / nav.dt))):
        acted = _act_together(navs, done, batch, rows) if batch is not None else {}
        for j, nv in navs.items():
            if done[j]:
                continue
            if nv.finish_step(acted[j]) if j in acted else nv.step():
                done[j], reached_t[j] = True, nv.t
            elif nv.failure is not None:
                done[j] = True
            fleet.move(j, nv.x, hover=done[j])
            if reached_t[j] is not None and arrived == "land":
                fleet.land(j)
                airborne[slot[j]] = False
        t += nav.dt
        sep, new, touching = separations(fleet.pos[flying], fleet.radius, CONFLICT_SEPARATION, in_conflict, airborne)
        min_sep = min(min_sep, sep)
        conflicts += new
        collisions += 1 if touching and not in_coll else 0
        in_coll = touching > 0
        if record and len(hist["t"]) * stride <= int(round(t / nav.dt)) - stride:
            hist["t"].append(t)
            hist["separation"].append(sep)
        if all(done.values()):
            break
    return reached_t, {"t": t, "min_separation": float(min_sep), "fleet_collisions": collisions,
                       "conflicts": int(conflicts), "history": hist if record else {}}


def _learner_batch(navs: dict):
    """One :class:`~rrtqx.learning.batch.LearnerBatch` of the vehicles' learners, when they all are consistent
    learners with the same constants (None otherwise: every vehicle then steps alone)."""
    ctls = [nv.ctl for nv in navs.values()]
    if not all(isinstance(c, LearnerController) for c in ctls) or not batchable([c.lrn for c in ctls]):
        return None
    return LearnerBatch([c.lrn for c in ctls])


class _FleetRows:
    """The arrays of :func:`~rrtqx.navigation._fleet_kernel.act_rows` for a fleet whose learners share ``batch``:
    every vehicle's plant and cost matrices (fixed for the flight), and room for its step. None-like
    (:meth:`of`) unless every vehicle runs its batched learner without actuator or sensor imperfections on
    the error dynamics and records no flight: the only step of :meth:`Navigator.act` the kernel repeats."""

    def __init__(self, nvs: list, batch):
        self.batch = batch
        n, m, q = nvs[0].p.n, nvs[0].p.m, nvs[0].p.q
        self.Ad, self.Bd, self.Fd = (np.ascontiguousarray(np.stack([getattr(nv.plant, a) for nv in nvs]))
                                     for a in ("Ad", "Bd", "Fd"))
        self.M, self.R = np.stack([nv._M for nv in nvs]), np.stack([nv._R for nv in nvs])
        self.g2, self.bound = np.array([nv._g2 for nv in nvs]), np.array([nv.bound for nv in nvs])
        city = nvs[0].world.city
        self.lo, self.hi = city._lo, city._hi
        K = len(nvs)
        self.t, self.D, self.XB, self.XR = np.zeros(K), np.zeros((K, q)), np.zeros((K, n)), np.zeros((K, n))
        self.XB0, self.U, self.X, self.XN = np.zeros((K, n)), np.zeros((K, m)), np.zeros((K, n)), np.zeros((K, n))
        self.ok, self.cost, self.energy = np.zeros(K, np.bool_), np.zeros(K), np.zeros(K)
        self.dist, self.drob = np.zeros(K), np.zeros(K)

    @classmethod
    def of(cls, navs: dict, batch):
        nvs = list(navs.values())
        if batch is None or not all(type(nv.ctl) is LearnerController and nv.imp is None and nv.dyn == "error"
                                    and not nv.record_flight and nv.dt == nvs[0].dt and nv.pd == 3
                                    and type(nv.world) is FleetView and nv.world.city is nvs[0].world.city
                                    for nv in nvs):
            return None
        return cls(nvs, batch)

    def act(self, rows: list, nvs: list) -> list:
        """Line 7 of the vehicles ``nvs`` (their rows ``rows``): each one's disturbance in the fleet's order,
        then every control and step in one call. Returns, per vehicle, what its learner observes (or None)
        as :meth:`Navigator.act` would, and the distances its :meth:`Navigator.finish_step` measures."""
        for a, nv in zip(rows, nvs):
            self.D[a] = nv.dist.sample(nv.t, nv.t_bvp, nv.xbar)[0]
            self.XB[a], self.XR[a], self.XB0[a], self.t[a] = nv.xbar, nv.x_r, nv.xbar0, nv.ctl.lrn.t
        b = self.batch
        act_rows(np.array(rows, dtype=np.int64), self.t, b._u_hold, b._amp, b._omega, b._phase, self.D, self.XB,
                 self.XR, self.XB0, self.Ad, self.Bd, self.Fd, self.M, self.R, self.g2, nvs[0].dt, self.bound,
                 self.lo, self.hi, self.U, self.X, self.XN, self.ok, self.cost, self.energy, self.dist, self.drob)
        out = []
        for a, nv in zip(rows, nvs):
            nv.x = self.X[a].copy()
            out.append((nv.stepped(self.XN[a].copy(), self.U[a].copy(), self.D[a].copy(), bool(self.ok[a]),
                                   float(self.cost[a]), float(self.energy[a])),
                        (float(self.dist[a]), float(self.drob[a]))))
        return out


def _act_together(navs: dict, done: dict, batch, rows: "_FleetRows | None" = None) -> dict:
    """Line 7 of every flying vehicle with a BVP: each acts (:meth:`Navigator.act`, or all in one call with
    ``rows``: :meth:`_FleetRows.act`), the batch of learners observes all their samples in one call, each
    learner's controller and navigator take the result (:meth:`Navigator.learned`). Returns the vehicles
    that acted, each with the distances its kernel measured (None without ``rows``): their step goes on
    with :meth:`Navigator.finish_step`, in the fleet's order, as a step of each alone would.

    Acting first changes nothing a vehicle computes: line 7 reads only the vehicle's own state, and the
    others' positions, which it does not read, are moved in the fleet's order after each one's step."""
    live = [(a, j, nv) for a, (j, nv) in enumerate(navs.items()) if not done[j] and nv.bvp is not None]
    if rows is not None and live:
        acts = rows.act([a for a, _, _ in live], [nv for _, _, nv in live])
    else:
        acts = [(nv.act(), None) for _, _, nv in live]
    samples = {a: sample for (a, _, _), (sample, _) in zip(live, acts) if sample is not None}
    slot = {a: j for a, j, _ in live}
    if samples:
        h = next(iter(navs.values())).dt
        for a, ev in batch.observe(samples, h).items():
            nv = navs[slot[a]]
            nv.learned(nv.ctl.observed(ev, h))
    return {j: measured for (_, j, _), (_, measured) in zip(live, acts)}


def fleet_delays(scenario: Scenario, seed, robots: int, result: FleetResult, controller="learner") -> list:
    """Each vehicle's delay: its time to goal in the fleet minus its time flying alone in the same city
    (same endpoints and seeds, :func:`navigate_fleet` with ``alone``); None where either did not reach."""
    out = []
    for j, v in enumerate(result.vehicles):
        solo = navigate_fleet(scenario, seed, robots, controller=controller, alone=j).vehicles[0]
        out.append(v.time_to_goal - solo.time_to_goal
                   if v.time_to_goal is not None and solo.time_to_goal is not None else None)
    return out


def clear_endpoints(city: City, ends, clear_radius: float) -> City:
    """The city without the buildings that come within ``clear_radius`` of any vehicle's start or goal."""
    pts = [p[:3] for pair in ends for p in pair]
    keep = {oid: o for oid, o in city.present.items()
            if min(float(o.distance(p)[0]) for p in pts) >= clear_radius}
    out = City(city.bounds, keep)
    out.requested = len(keep)
    return out
