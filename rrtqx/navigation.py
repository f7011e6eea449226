"""Algorithm 1 (RRT-Q-infinity-X): RRT^X waypoints as a sequence of BVPs solved by the learner.

The loop joins stage (i) (RRT^X, :mod:`rrtqx.planning.rrtx`), (ii) the robust intermittent
Q-learner (:mod:`rrtqx.learning`), (iii) the obstacle augmentation (7)-(8) and (iv) the terminal
state evaluation ``D <= rho D_0``, around the simulated rover (:class:`rrtqx.plant.LinearPlant`)
in a forest (:mod:`rrtqx.world`) it perceives within a radius.

Design choices (the paper leaves them open or states them loosely)
-------------------------------------------------------------------
Plant across BVPs (``[navigation] dynamics``).
    (1) writes the game in error coordinates ``xbar = x - x_r``. For the rover (44) ``A x_r != 0``
    (the spring term -0.5 on position), so the error dynamics ``xbar' = A xbar + B u + F d`` and
    the absolute dynamics ``x' = A x + B u + F d`` differ by ``A x_r``. Holding the absolute
    rover at a waypoint ``x_r = [p, 0, 0]`` needs ``u = -B^+ A x_r = 20 p`` (B = 0.025, so 800 per
    axis at p = 40), far beyond the learned gains (|u| <~ 30 here), and the absolute rover is
    pulled toward the origin. ``"error"`` (default, what the paper simulated): each BVP k runs
    the plant (1) in its own error coordinates, ``xbar' = A xbar + B u + F d`` from
    ``xbar_0,k = x - x_r,k``, and the absolute state is carried across BVP switches as
    ``x = xbar + x_r,k``. ``"absolute"`` integrates ``x' = A x + B u + F d`` and gives the
    learner ``xbar = x - x_r,k``; it is kept to measure the consequence. A is Hurwitz
    (eigenvalues -0.5625 +- 0.43j), so in error coordinates ``xbar`` decays to 0 even with
    ``u = 0``: reaching the waypoints is largely the plant's own stability (the input matrix
    B = 0.025 makes the learned control a small correction), which weakens what a successful
    navigation says about the learner.
Kinodynamic distance (7).
    ``D_rob = |xbar_0,k x xbar| / D_0,k`` with the 2-D cross product of the *position* components
    (x1, y1) of ``xbar_0,k`` and ``xbar`` and ``D_0,k`` the position norm of ``xbar_0,k``: the
    distance in the plane from the current position to the line of the straight BVP segment.
    ``D_rob^kin`` is the running maximum over the whole navigation (Algorithm 1 lines 8-12).
Augmentation (8).
    The disc of radius ``D_rob^kin`` is replaced by a regular ``p_kin``-gon circumscribing it
    (:meth:`~rrtqx.planning.geometry.ConvexPolygon.minkowski_regular`), so each augmented tree
    contains the exact Minkowski sum. To keep RRT^X repairs bounded, the augmentation radius is
    ``D_rob^kin + augmentation_margin`` rounded *up* to a multiple of ``augmentation_step``
    (it always contains the paper's set); every increase becomes one ``update_obstacles(replace=...)``
    of all known trees (growth by augmentation: only affected edges are rechecked).
Terminal evaluation (5)-(6).
    ``D = ||xbar||`` and ``D_0 = ||xbar_0,k||`` with the *full* state norm, as (5)-(6) print
    them (waypoints have zero velocity; at a switch the rover keeps its velocity, which enters
    ``D_0`` of the next BVP).
Waypoints and BVPs.
    The waypoint of BVP k is the next vertex of the RRT^X path from the rover's position
    (``path()[1]``, the planner's ``v_bot``), with zero velocity. At ``D <= rho D_0`` the planner
    is told the rover reached ``v_bot`` and the next vertex becomes the waypoint. If RRT^X changes
    ``v_bot`` (a replan after a perceived or augmented obstacle), a new BVP starts from the
    current state to the new waypoint. Each BVP gets fresh random weights (``init_scale``), as
    in VI-B, unless ``keep_weights``.
Horizon elapsed.
    Under d = 0.3 sin t the error state has a floor of ~0.35 (measured: a 1-unit BVP never gets
    below 0.34 D_0, a 2-unit one reaches 0.17 D_0), so a short edge may never meet
    ``rho D_0``. When T elapses the k-th game is over and the rover proceeds to BVP k+1 (counted
    in ``bvp_timeouts``); for the goal a new BVP to the goal starts from the current state, and
    the goal's admissible window is ``rho * max(D_0, delta)`` (at least the window of a full
    RRT^X edge) so that a short last edge cannot trap the rover.
Replanning.
    RRT^X repairs its tree on every change (perceived trees appear or vanish, augmented trees
    grow); ``replans`` counts the changes after which the path from the rover differed.
Perception.
    Every ``perception_period`` s the rover perceives the present trees within
    ``perception_radius`` (distance to the polygon), adds new ones, replaces moved ones and
    removes known ones it sees are gone; it also moves the planner's robot and draws
    ``samples_per_second * perception_period`` new samples.
True clearance.
    Every step, the signed distance of the actual position to the true present trees
    (:meth:`rrtqx.world.World.clearance`); a step with clearance <= 0 is a collision, counted
    (``collision_steps``, and ``collisions`` the number of entries), never hidden.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from rrtqx.disturbance import Disturbance
from rrtqx.errors import ParameterError
from rrtqx.game import learner_config, make_learner
from rrtqx.plant import LinearPlant
from rrtqx.planning.rrtx import RRTX
from rrtqx.scenario import Scenario
from rrtqx.world import World, random_forest

__all__ = ["kinodynamic_distance", "augmentation_radius", "augment", "navigate", "NavigationResult",
           "absolute_hold_input"]


def kinodynamic_distance(xbar0, xbar) -> np.ndarray:
    """The kinodynamic distance (7), ``|xbar_0 x xbar| / D_0`` on the position components.

    Parameters
    ----------
    xbar0 : array_like (..., n)
        Error state at the start of the BVP (n >= 2; components 0, 1 are the positions).
    xbar : array_like (..., n)
        Current error state.

    Returns
    -------
    ndarray
        Distance in the plane from the position to the line through ``x_r`` along ``xbar0``
        (0 where ``xbar0`` has zero position).

    References
    ----------
    Equation (7) of the paper.
    """
    a = np.asarray(xbar0, float)
    b = np.asarray(xbar, float)
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    d0 = np.hypot(a[..., 0], a[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d0 > 0, np.abs(cross) / np.where(d0 > 0, d0, 1.0), 0.0)


def augmentation_radius(d_kin: float, step: float, margin: float = 0.0) -> float:
    """``D_rob^kin + margin`` rounded up to a multiple of ``step`` (0 stays 0).

    Parameters
    ----------
    d_kin : float
        Maximum kinodynamic distance.
    step : float
        Quantum (> 0).
    margin : float
        Added safety margin (0 in the paper).
    """
    need = float(d_kin) + float(margin)
    if need <= 0:
        return 0.0
    return math.ceil(need / step - 1e-12) * step


def augment(obstacle, radius: float, p_kin: int):
    """The augmented obstacle (8): Minkowski sum with a ``p_kin``-gon circumscribing the disc.

    Parameters
    ----------
    obstacle : ConvexPolygon
    radius : float
        Augmentation radius (>= D_rob^kin).
    p_kin : int
        Vertices of the regular polygon.
    """
    if radius <= 0:
        return obstacle
    return obstacle.minkowski_regular(p_kin, radius, circumscribed=True)


def absolute_hold_input(A, B, x_r) -> np.ndarray:
    """``u = -B^+ A x_r``: the input that holds the absolute plant at rest at ``x_r``."""
    return -np.linalg.pinv(np.asarray(B, float)) @ (np.asarray(A, float) @ np.asarray(x_r, float))


@dataclass
class NavigationResult:
    """Outcome of one navigation (see :func:`navigate`); :meth:`summary` is the JSON row."""

    reached_goal: bool
    collisions: int
    collision_steps: int
    min_clearance: float
    time_to_goal: float | None
    sim_time: float
    replans: int
    control_updates: int
    mean_inter_event_time: float | None
    min_inter_event_time: float | None
    max_kinodynamic_distance: float
    augmentation_radius: float
    bvps: int
    bvp_timeouts: int
    waypoints_reached: int
    no_path_events: int
    final_distance_to_goal: float
    obstacles_perceived: int
    world_changes: int
    world_deferred: int
    start: list
    goal: list
    dynamics: str
    timing: dict
    history: dict = field(default_factory=dict, repr=False)
    planner: Any = field(default=None, repr=False)
    world: Any = field(default=None, repr=False)
    known: dict = field(default_factory=dict, repr=False)

    def summary(self) -> dict:
        """The JSON-ready fields (no histories); wall-clock fields under ``timing``."""
        keys = ["reached_goal", "collisions", "collision_steps", "min_clearance", "time_to_goal", "sim_time",
                "replans", "control_updates", "mean_inter_event_time", "min_inter_event_time",
                "max_kinodynamic_distance", "augmentation_radius", "bvps", "bvp_timeouts", "waypoints_reached",
                "no_path_events", "final_distance_to_goal", "obstacles_perceived", "world_changes",
                "world_deferred", "start", "goal", "dynamics"]
        out = {k: getattr(self, k) for k in keys}
        out["timing"] = dict(self.timing)
        return out


def _as_seedseq(seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed: expected a non-negative integer; found {seed!r}")
    return np.random.SeedSequence(int(seed))


def navigate(scenario: Scenario, seed=0, *, vary_endpoints: bool = False, start=None, goal=None,
             world: World | None = None, dynamics: str | None = None, record: bool = True,
             progress: Callable[[float], None] | None = None) -> NavigationResult:
    """Run Algorithm 1 once: plan, drive BVP after BVP, augment, replan, until the goal or ``max_time``.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[navigation]``, ``[learning]`` and ``[trigger]``; ``[world]`` and ``[planner]``
        have defaults.
    seed : int or numpy.random.SeedSequence
        Root of the run's generators (world, planner samples, learner weights, disturbance,
        endpoints), spawned in that order.
    vary_endpoints : bool
        Move start and goal by up to ``world.endpoint_jitter`` (Monte-Carlo trials).
    start, goal : array_like, optional
        Override the scenario's start and goal states (length n).
    world : World, optional
        A given world (default: a random forest drawn from the world generator).
    dynamics : {"error", "absolute"}, optional
        Override ``[navigation] dynamics`` (see the module docstring).
    record : bool
        Keep histories (trajectory, clearance, D_rob) and the planner for plots.
    progress : callable, optional
        Called with the simulated seconds advanced (progress bars).

    Returns
    -------
    NavigationResult

    Raises
    ------
    ParameterError
        A scenario without ``[navigation]``, start/goal outside the bounds, a bad seed.

    References
    ----------
    Algorithm 1, equations (5)-(8) of the paper.
    """
    wall0 = time.perf_counter()
    nav = scenario.navigation
    if nav is None:
        raise ParameterError(f"scenario {scenario.name}: navigation needs the [navigation] table")
    dyn = nav.dynamics if dynamics is None else dynamics
    if dyn not in ("error", "absolute"):
        raise ParameterError(f"dynamics: expected 'error' or 'absolute'; found {dyn!r}")
    ss = _as_seedseq(seed)
    rng_world, rng_plan, rng_learn, rng_dist, rng_end = (np.random.default_rng(s) for s in ss.spawn(5))
    p = scenario.problem
    ws, ps = scenario.world, scenario.planner
    n = p.n
    x_start = np.array(nav.start if start is None else start, float)
    x_goal = np.array(nav.goal if goal is None else goal, float)
    if vary_endpoints and ws.endpoint_jitter > 0:
        for x in (x_start, x_goal):
            r = ws.endpoint_jitter * math.sqrt(rng_end.uniform())
            a = rng_end.uniform(0, 2 * math.pi)
            x[:2] += r * np.array([math.cos(a), math.sin(a)])
    goal_xy = x_goal[:2].copy()
    dt = nav.dt
    T = p.T
    if world is None:
        world = random_forest(ws, x_start[:2], goal_xy, rng_world, horizon=nav.max_time)
    bounds = np.asarray(world.bounds, float)

    plant = LinearPlant(p.A, p.B, p.F, dt)
    bw = max(scenario.learning.bellman_window if scenario.learning else dt, dt)
    cfg = learner_config(scenario, dt=dt, init_scale=nav.init_scale, bellman_window=bw)
    lrn = make_learner(scenario.learning.learner, cfg, batch=1, rng=rng_learn)
    dist = Disturbance.from_spec(scenario.disturbance, p.q, 1, rng_dist)

    # ------------------------------------------------------------------ planning (line 20)
    known: dict = dict(world.perceive(x_start[:2], nav.perception_radius))
    aug_r = augmentation_radius(0.0, ps.augmentation_step, ps.augmentation_margin)
    planner = RRTX(bounds, goal_xy, x_start[:2], delta=ps.delta, epsilon=ps.epsilon, rng=rng_plan,
                   obstacles=[augment(o, aug_r, ps.p_kin) for o in known.values()])
    planner.grow_to(ps.initial_nodes)
    extra = 0
    while planner.path() is None and extra < 4 * ps.initial_nodes:
        planner.grow(256)
        extra += 256

    # ------------------------------------------------------------------ state
    x = x_start.copy()
    x_r = np.zeros(n)
    xbar = x - x_r
    xbar0 = xbar.copy()
    D0 = 1.0
    target_goal = False
    t = 0.0
    t_bvp = 0.0
    stats = dict(events=0, sum_iet=0.0, min_iet=math.inf, bvps=0, timeouts=0, reached=0, replans=0, nopath=0,
                 collisions=0, collision_steps=0)
    d_kin = 0.0
    min_clear = math.inf
    in_collision = False
    perceived_ids = set(known)
    hist: dict[str, list] = {"t": [], "x": [], "y": [], "clearance": [], "d_rob": [], "paths": [],
                             "bvp_starts": []}
    rec_stride = max(1, int(round(0.05 / dt)))
    last_path = planner.path()
    if record and last_path is not None:
        hist["paths"].append((0.0, last_path.copy()))
    hist["initial_path"] = None if last_path is None else last_path.copy()

    def close_bvp() -> None:
        if stats["bvps"]:
            stats["events"] += int(lrn.events[0])
            stats["sum_iet"] += float(lrn.sum_iet[0])
            if lrn.events[0]:
                stats["min_iet"] = min(stats["min_iet"], float(lrn.min_iet[0]))

    def start_bvp(target_xy, keep_d0: bool = False) -> None:
        nonlocal x_r, xbar, xbar0, D0, t_bvp, target_goal
        close_bvp()
        x_r = np.zeros(n)
        x_r[:2] = target_xy
        xbar = x - x_r
        xbar0 = xbar.copy()
        if not keep_d0:
            D0 = float(np.linalg.norm(xbar0))
        target_goal = bool(np.allclose(target_xy, goal_xy, atol=1e-12))
        t_bvp = 0.0
        if not nav.keep_weights:
            lrn.init_weights()
        lrn.reset(xbar[None, :], 0.0)
        stats["bvps"] += 1
        if record:
            hist["bvp_starts"].append((t, x[0], x[1], float(target_xy[0]), float(target_xy[1])))

    def robot_xy() -> np.ndarray:
        return np.clip(x[:2], bounds[:, 0], bounds[:, 1])

    def sync_target(force: bool = False) -> None:
        """After a planner change: count a replan, start a new BVP if v_bot moved."""
        nonlocal last_path
        path = planner.path()
        if path is None:
            stats["nopath"] += 1
            last_path = None
            return
        if last_path is None or path.shape != last_path.shape or not np.allclose(path[1:], last_path[1:]):
            if not force:
                stats["replans"] += 1
            if record:
                hist["paths"].append((t, path.copy()))
        last_path = path
        if len(path) < 2:
            return
        if force or not np.allclose(path[1], x_r[:2], atol=1e-12):
            start_bvp(path[1])

    if last_path is not None:
        sync_target(force=True)
    next_perception = nav.perception_period
    samples_per_tick = ps.samples_per_second * nav.perception_period
    sample_credit = 0.0
    plan_wall = time.perf_counter() - wall0
    reached = False
    time_to_goal = None
    steps = int(math.ceil(nav.max_time / dt))
    goal_window_floor = ps.delta
    prog_acc = 0.0
    for k in range(steps):
        u = lrn.control()
        d = dist(t)
        if dyn == "error":
            xbar = plant.step(xbar[None, :], u, d)[0]
            x = xbar + x_r
        else:
            x = plant.step(x[None, :], u, d)[0]
            xbar = x - x_r
        lrn.observe(xbar[None, :], u, d)
        t = (k + 1) * dt
        t_bvp += dt
        # truth: scheduled world changes and the true clearance (every step)
        world.advance(t, x[:2])
        c = world.clearance(x[:2])
        if c < min_clear:
            min_clear = c
        if c <= 0.0:
            stats["collision_steps"] += 1
            if not in_collision:
                stats["collisions"] += 1
            in_collision = True
        else:
            in_collision = False
        # (iii) kinodynamic distance (7) and augmentation (8), lines 8-13
        drob = float(kinodynamic_distance(xbar0, xbar)) if stats["bvps"] else 0.0
        if drob > d_kin:
            d_kin = drob
            r_new = augmentation_radius(d_kin, ps.augmentation_step, ps.augmentation_margin)
            if r_new > aug_r:
                aug_r = r_new
                if known:
                    t0 = time.perf_counter()
                    planner.update_obstacles(replace=[augment(o, aug_r, ps.p_kin) for o in known.values()])
                    planner.update_robot(robot_xy())
                    sync_target()
                    plan_wall += time.perf_counter() - t0
        # perception, robot update, continued sampling (line 20)
        if t >= next_perception - 1e-12:
            next_perception += nav.perception_period
            t0 = time.perf_counter()
            xy = robot_xy()
            seen = world.perceive(xy, nav.perception_radius)
            add, rep, rem = [], [], []
            for oid, shape in seen.items():
                if oid not in known:
                    add.append(shape)
                elif known[oid] is not shape:
                    rep.append(shape)
            if known:
                truth = world.present
                for oid, shape in known.items():
                    if oid in seen:
                        continue
                    if truth.get(oid) is not shape and float(shape.distance(xy[None])[0]) <= nav.perception_radius:
                        rem.append(oid)
            for s_ in add + rep:
                known[s_.id] = s_
                perceived_ids.add(s_.id)
            for oid in rem:
                del known[oid]
            if add or rep or rem:
                planner.update_obstacles(add=[augment(o, aug_r, ps.p_kin) for o in add],
                                         replace=[augment(o, aug_r, ps.p_kin) for o in rep], remove=rem)
            planner.update_robot(xy)
            sample_credit += samples_per_tick
            ns = int(sample_credit)
            if ns:
                sample_credit -= ns
                planner.grow(ns)
            sync_target(force=last_path is None and planner.path() is not None)
            plan_wall += time.perf_counter() - t0
        if record and (k + 1) % rec_stride == 0:
            hist["t"].append(t); hist["x"].append(x[0]); hist["y"].append(x[1])
            hist["clearance"].append(c); hist["d_rob"].append(drob)
        # (iv) terminal-state evaluation, lines 14-18
        if stats["bvps"]:
            D = float(np.linalg.norm(xbar))
            window = nav.rho * (max(D0, goal_window_floor) if target_goal else D0)
            if D <= window:
                if target_goal:
                    reached = True
                    time_to_goal = t
                    break
                stats["reached"] += 1
                _advance_waypoint(planner, x_r[:2], robot_xy())
                sync_target(force=True)
            elif t_bvp >= T - 1e-12:
                stats["timeouts"] += 1
                if target_goal:
                    start_bvp(x_r[:2].copy(), keep_d0=True)
                else:
                    _advance_waypoint(planner, x_r[:2], robot_xy())
                    sync_target(force=True)
                    if t_bvp > 0.0:  # no path to proceed on: a new BVP to the same waypoint
                        start_bvp(x_r[:2].copy(), keep_d0=True)
        if progress is not None:
            prog_acc += dt
            if prog_acc >= 1.0:
                progress(prog_acc)
                prog_acc = 0.0
    close_bvp()
    if progress is not None and prog_acc:
        progress(prog_acc)
    wall = time.perf_counter() - wall0
    ev = stats["events"]
    res = NavigationResult(
        reached_goal=reached, collisions=stats["collisions"], collision_steps=stats["collision_steps"],
        min_clearance=float(min_clear), time_to_goal=time_to_goal, sim_time=float(t), replans=stats["replans"],
        control_updates=int(ev), mean_inter_event_time=(stats["sum_iet"] / ev if ev else None),
        min_inter_event_time=(stats["min_iet"] if ev else None), max_kinodynamic_distance=float(d_kin),
        augmentation_radius=float(aug_r), bvps=stats["bvps"], bvp_timeouts=stats["timeouts"],
        waypoints_reached=stats["reached"], no_path_events=stats["nopath"],
        final_distance_to_goal=float(np.hypot(*(x[:2] - goal_xy))), obstacles_perceived=len(perceived_ids),
        world_changes=world.changes, world_deferred=world.deferred, start=x_start.tolist(), goal=x_goal.tolist(),
        dynamics=dyn,
        timing={"wall_time_s": wall, "planning_wall_time_s": plan_wall,
                "real_time_factor": (t / wall if wall > 0 else None)},
        history={k_: (np.asarray(v) if k_ in ("t", "x", "y", "clearance", "d_rob") else v)
                 for k_, v in hist.items()} if record else {},
        planner=planner if record else None, world=world if record else None,
        known=dict(known) if record else {})
    res.history["aug_radius"] = aug_r
    res.history["p_kin"] = ps.p_kin
    res.history["perception_radius"] = nav.perception_radius
    return res


def _advance_waypoint(planner: RRTX, waypoint_xy, robot_xy) -> None:
    """Tell RRT^X the rover reached ``v_bot`` (so it heads to ``p+(v_bot)``), then where it is."""
    if planner.v_bot is not None and np.allclose(planner.xy(planner.v_bot), waypoint_xy, atol=1e-12):
        planner.update_robot(np.asarray(waypoint_xy, float))
    planner.update_robot(robot_xy)
