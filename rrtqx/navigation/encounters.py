"""Scripted encounters in uam-city: flights built to end in a collision unless the vehicle avoids.

A check that only watches fleets fly can pass because their vehicles never happen to meet. Here
each encounter is built to cause the accident. The vehicle under test (its own RRT^X and online
learner, as in a fleet) flies along one street through a central street crossing C of a random
city, from 30 m before C to 30 m past it at 10 m height. A non-cooperative intruder of the same
radius flies a straight line at constant speed, scripted to be where the vehicle would be at the
moment it passes C had it not seen the intruder:

1. the vehicle flies once blind to the intruder (its perception of other vehicles off; its flight
   does not depend on the intruder then): the time t* at which it comes closest to C and its
   position p* there;
2. the intruder's script is ``p(t) = p* + v (t - t*) u``, with u along the street against the
   vehicle (*head-on*), across it along the other street through C (*crossing*), or along the
   vehicle's direction at a lower speed, so that the vehicle catches up (*overtaking*);
3. the blind flight against that script is the control: its least separation is ``-2 r`` at t*
   (the encounter is real);
4. the vehicle flies again, perceiving the intruder as it perceives any other vehicle (the
   sphere of :class:`~rrtqx.navigation.fleet.FleetView`), until ``AFTER`` seconds past t* or its goal.

The intruder is seen as any other vehicle of a fleet is: only within the perception radius, its
sphere renewed by the same quantum. Intruder speeds are stated per encounter
(:data:`ENCOUNTERS`); the vehicle's own speed along a street is about 1.5 m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrtqx.navigation.fleet import Fleet, FleetView, clear_endpoints
from rrtqx.navigation.navigator import Navigator
from rrtqx.navigation.parts import as_seedseq, build_parts
from rrtqx.scenario import Scenario
from rrtqx.sim.city import random_city

__all__ = ["Encounter", "ENCOUNTERS", "AVOIDED_SPEED", "central_crossing", "blind_flight", "fly_encounter",
           "encounter_rows"]

#: (kind, intruder speed in m/s) by name. The vehicle must avoid intruders up to ``AVOIDED_SPEED``; the faster
#: ones measure where its reactive avoidance (spheres around the others' current positions, no prediction of
#: their motion) stops holding: over seeds 0-2 of uam-city it kept 0.7-5.2 m at 1 m/s and 0.5 m/s overtaking,
#: and touched in 1 of 6 encounters at 2 m/s and 3 of 4 at 3 m/s.
ENCOUNTERS = {
    "head-on at 1 m/s": ("head-on", 1.0),
    "crossing at 1 m/s": ("crossing", 1.0),
    "overtaking at 0.5 m/s": ("overtaking", 0.5),
    "head-on at 2 m/s": ("head-on", 2.0),
    "crossing at 2 m/s": ("crossing", 2.0),
}
#: the fastest intruder the vehicle must avoid (the check's gate); the faster encounters are measured and reported
AVOIDED_SPEED = 1.0
#: the vehicle's route: this far before and past the crossing, at this height
LEG, HEIGHT = 30.0, 10.0
#: seconds flown past t* with the intruder perceived
AFTER = 15.0


@dataclass(frozen=True)
class Encounter:
    """One scripted intruder: ``p(t) = p_star + speed (t - t_star) direction``."""

    name: str
    kind: str
    speed: float
    t_star: float
    p_star: np.ndarray
    direction: np.ndarray

    def at(self, t: float) -> np.ndarray:
        """The intruder's state (position, velocity) at time t."""
        v = self.speed * self.direction
        return np.concatenate([self.p_star + (t - self.t_star) * v, v])


def central_crossing(scenario: Scenario) -> np.ndarray:
    """The street crossing nearest the centre of the city (the first of the nearest)."""
    w = scenario.world
    b = np.asarray(w.bounds, float)
    cell = (b[:2, 1] - b[:2, 0]) / w.blocks
    pts = np.array([(b[0, 0] + i * cell[0], b[1, 0] + j * cell[1]) for i in range(1, w.blocks)
                    for j in range(1, w.blocks)])
    return pts[int(np.argmin(np.linalg.norm(pts - b[:2].mean(axis=1), axis=1)))]


def _route(scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = scenario.problem.n
    c = central_crossing(scenario)
    start, goal = np.zeros(n), np.zeros(n)
    start[:3] = (c[0] - LEG, c[1], HEIGHT)
    goal[:3] = (c[0] + LEG, c[1], HEIGHT)
    return start, goal, c


def _setup(scenario: Scenario, seed):
    s_world, s_vehicle = as_seedseq(seed).spawn(2)
    start, goal, c = _route(scenario)
    city = clear_endpoints(random_city(scenario.world, start[:3], goal[:3], np.random.default_rng(s_world)),
                            [(start, goal)], scenario.world.clear_radius)
    return city, start, goal, c, s_vehicle


def _fly(scenario: Scenario, seed, intruder: Encounter | None, see: bool, t_end: float | None) -> dict:
    """Fly the vehicle with the intruder (None: far away and unseen); positions and times of every step."""
    nav = scenario.navigation
    city, start, goal, c, s_vehicle = _setup(scenario, seed)
    far = np.r_[np.asarray(scenario.world.bounds, float)[:, 1] + 1e3, np.zeros(3)]
    fleet = Fleet(2, [start, far], nav.robot_radius, nav.perception_period)
    state = (lambda t: intruder.at(t)) if intruder is not None else (lambda t: far)
    parts = build_parts(scenario, s_vehicle, start=start, goal=goal,
                        world=FleetView(city, fleet, 0, see_others=see), controller="learner")
    nv = Navigator(parts, dynamics=nav.dynamics, record=False, record_gains=False)
    t_end = nav.max_time if t_end is None else min(t_end, nav.max_time)
    ts, xs, seps = [0.0], [start[:3].copy()], []
    reached = False
    t = 0.0
    fleet.move(1, state(0.0))
    while t < t_end - 1e-9 and nv.failure is None and not reached:
        reached = nv.step()
        t = nv.t
        fleet.move(0, nv.x)
        fleet.move(1, state(t))
        ts.append(t)
        xs.append(nv.x[:3].copy())
        seps.append(float(np.linalg.norm(nv.x[:3] - state(t)[:3])) - 2.0 * nav.robot_radius)
    if nv.bvp is not None:
        nv.close_bvp("reached" if reached else ("failed" if nv.failure else "max_time"))
    return {"t": np.array(ts), "x": np.array(xs), "min_separation": min(seps, default=np.inf),
            "building_collisions": int(nv.stats["collisions"]), "min_clearance": float(nv.min_clear),
            "reached": bool(reached), "failure": nv.failure, "crossing": c}


def blind_flight(scenario: Scenario, seed) -> dict:
    """The vehicle's flight blind to other vehicles, with t* and p* (closest to the crossing)."""
    r = _fly(scenario, seed, None, see=False, t_end=None)
    k = int(np.argmin(np.linalg.norm(r["x"][:, :2] - r["crossing"], axis=1)))
    r["t_star"], r["p_star"] = float(r["t"][k]), r["x"][k].copy()
    return r


def _intruder(name: str, blind: dict) -> Encounter:
    kind, speed = ENCOUNTERS[name]
    k = int(np.searchsorted(blind["t"], blind["t_star"]))
    lo, hi = max(k - 50, 0), min(k + 50, len(blind["t"]) - 1)
    heading = blind["x"][hi] - blind["x"][lo]
    heading[2] = 0.0
    heading /= max(float(np.linalg.norm(heading)), 1e-12)
    across = np.array([-heading[1], heading[0], 0.0])
    u = {"head-on": -heading, "crossing": across, "overtaking": heading}[kind]
    return Encounter(name, kind, speed, blind["t_star"], blind["p_star"], u)


def _control_separation(blind: dict, enc: Encounter, radius: float) -> float:
    """The blind flight against the script (its path does not depend on the intruder)."""
    pos = np.array([enc.at(t)[:3] for t in blind["t"]])
    return float(np.min(np.linalg.norm(blind["x"] - pos, axis=1))) - 2.0 * radius


def fly_encounter(scenario: Scenario, seed, name: str, blind: dict | None = None) -> dict:
    """One encounter (see the module docstring): the control's and the perceiving flight's least separations."""
    blind = blind_flight(scenario, seed) if blind is None else blind
    enc = _intruder(name, blind)
    r = _fly(scenario, seed, enc, see=True, t_end=enc.t_star + AFTER)
    return {"encounter": name, "kind": enc.kind, "intruder_speed": enc.speed, "t_star": enc.t_star,
            "p_star": [float(v) for v in enc.p_star],
            "control_min_separation": _control_separation(blind, enc, scenario.navigation.robot_radius),
            "min_separation": float(r["min_separation"]), "building_collisions": r["building_collisions"],
            "min_clearance": r["min_clearance"], "failure": r["failure"],
            "must_avoid": enc.speed <= AVOIDED_SPEED}


def _encounter_task(args) -> dict:
    return fly_encounter(*args)


def encounter_rows(scenario: Scenario, seeds, names=None, executor: str = "serial", workers: int = 2) -> list[dict]:
    """Every named encounter (all of :data:`ENCOUNTERS` by default) in the city of each seed, each seed's
    blind flight flown once; the perceiving flights on ``executor``. Each row holds its ``seed``."""
    from rrtqx.experiments.executors import map_tasks

    names = list(names or ENCOUNTERS)
    tasks = []
    for seed in seeds:
        blind = blind_flight(scenario, seed)
        tasks += [(scenario, seed, nm, blind) for nm in names]
    rows = map_tasks(_encounter_task, tasks, executor=executor, workers=workers)
    for (_, seed, _, _), row in zip(tasks, rows):
        row["seed"] = seed
    return rows
