"""The stages of Algorithm 1 (RRT-Q-infinity-X) on one vehicle: :class:`Navigator`.

The loop (:func:`rrtqx.navigation.navigate`) joins stage (i) (RRT^X, :mod:`rrtqx.planning.rrtx`),
(ii) the robust intermittent Q-learner (:mod:`rrtqx.learning`, behind :mod:`rrtqx.controllers`),
(iii) the obstacle augmentation (7)-(8) (:mod:`rrtqx.navigation.augmentation`) and (iv) the
terminal state evaluation ``D <= rho D_0``, around the simulated rover
(:class:`rrtqx.sim.plant.LinearPlant`) in a world it perceives within a radius. The navigator is
given its parts, built once (:mod:`rrtqx.navigation.parts`).

The stages, as the lines of Algorithm 1 (methods of :class:`Navigator`, each a screen or less):

=====================  =============================================================================
Algorithm 1            here
=====================  =============================================================================
lines 1-4              :func:`~rrtqx.navigation.parts.build_parts`, ``Navigator.__init__`` and
                       ``plan``: the controller, the world, the first RRT^X tree on the perceived
                       (augmented) trees, the first BVP
line 7                 ``act_and_learn``: the controller's input, the plant (1), the learner's
                       observation, the BVP's cost; ``measure_truth``: the true clearance
lines 8-13             ``augment_obstacles``: D_rob (7), D_rob^kin, the augmentation (8) and replan
lines 14-18            ``evaluate_rho``: ``D <= rho D_0`` (or the horizon elapsed) -> ``switch_bvp``
line 20                ``perceive_and_replan``: perception, RRT^X's robot and samples, ``sync_target``
=====================  =============================================================================

Failures: a state beyond ``DIVERGENCE_FACTOR`` times the world's extent (or not finite) ends the
navigation there with ``status = "diverged"``, and a kinodynamic distance whose augmentation would
exceed the world's extent (the inflated trees cover the world), or that grows a tree that never
moves over the goal (the augmentation never shrinks, so no path can reach the goal again), with
``status = "blocked"``; both with a one-line ``failure``. Costs are those of the steps before; no number is computed from the
diverged state.

Robot radius (``[navigation] robot_radius``): the planner inflates the trees by the radius plus
D_rob^kin (one augmentation; with ``[planner] augmentation = false`` by the radius only, D_rob^kin
still measured), the reported clearance is the distance minus the radius, and a step with
clearance <= 0 is a collision.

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
Terminal evaluation (5)-(6).
    ``D = ||xbar||`` and ``D_0 = ||xbar_0,k||`` with the *full* state norm, as (5)-(6) print
    them (waypoints have zero velocity; at a switch the rover keeps its velocity, which enters
    ``D_0`` of the next BVP).
Waypoints and BVPs.
    The waypoint of BVP k is the next vertex of the RRT^X path from the rover's position
    (``path()[1]``, the planner's ``v_bot``), with zero velocity. At ``D <= rho D_0`` the planner
    is told the rover reached ``v_bot`` and the next vertex becomes the waypoint. If RRT^X changes
    ``v_bot`` (a replan after a perceived or augmented obstacle), a new BVP starts from the
    current state to the new waypoint. Until RRT^X has a path the rover waits at rest.
No path, standing in an augmentation.
    The rover may stand in an augmented tree (8) without touching the tree itself: the augmentation
    is there to absorb its deviation, and it flies on along its edge. Two cases are different. When
    RRT^X has no path at all from it (v_bot lost its path, e.g. two vehicles closer than the radius
    plus D_rob^kin by which each inflates the other's sphere), holding the waypoint is a deadlock
    (neither moves again); and when the edge it flies crosses another vehicle's sphere (no free edge
    leads from it, :attr:`~rrtqx.planning.rrtx.RRTX.robot_edge_free`), flying on meets that vehicle.
    In both the rover flies a BVP straight out of every augmented obstacle it stands in, to the
    nearest point outside them all (:mod:`rrtqx.navigation.escape`; counted in ``escapes``), and
    plans again from there.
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
    (:meth:`rrtqx.sim.world.World.clearance`); a step with clearance <= 0 is a collision, counted
    (``collision_steps``, and ``collisions`` the number of entries), never hidden.
Signals of the specification.
    With ``record``, every step appends to ``history["signals"]`` the time, the true clearance, the
    goal distance and the reach radius of :meth:`Navigator.goal_signal`: the navigation is reached
    at the first step with ``goal_distance <= reach_radius`` and collides at every step with
    ``clearance <= 0``, so a monitor of these signals sees exactly what the navigation decided
    (:mod:`rrtqx_verify.falsify`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from rrtqx.navigation.augmentation import (
    augment,
    augmentation_radius,
    kinodynamic_distance,
)
from rrtqx.navigation._step_kernel import norm, stage
from rrtqx.navigation.escape import escape_waypoint
from rrtqx.navigation.parts import NavigationParts, absolute_hold_input
from rrtqx.planning.rrtx import RRTX
from rrtqx.sim.closed_loop import DIVERGENCE_FACTOR

__all__ = ["Navigator", "GAIN_GRID_POINTS"]

#: Game-time grid of the gain tables recorded at the end of every BVP (for the verification wing).
GAIN_GRID_POINTS = 101


class Navigator:
    """The state of one navigation and the stages of Algorithm 1 (see :func:`rrtqx.navigation.navigate`)."""

    def __init__(self, parts: NavigationParts, *, dynamics: str, record: bool, record_gains: bool,
                 record_flight: bool = False):
        nav = self.nav = parts.nav
        self.p, self.ps, self.dyn, self.record, self.record_gains = parts.problem, parts.planner, dynamics, record, \
            record_gains
        self.x_start, self.x_goal, self.world = parts.x_start, parts.x_goal, parts.world
        self.pd = pd = len(self.world.bounds)
        self.goal_xy = self.x_goal[:pd].copy()
        self.plant, self.ctl, self.dist = parts.plant, parts.controller, parts.disturbance
        self.imp = parts.imperfections
        self.bounds = np.asarray(self.world.bounds, float)
        self.dt = nav.dt
        self._M, self._R = np.ascontiguousarray(self.p.M, float), np.ascontiguousarray(self.p.R, float)
        self._g2 = float(self.p.gamma) ** 2
        self.rec_stride = max(1, int(round(0.05 / self.dt)))
        self.x = self.x_start.copy()
        self.x_r = np.zeros(self.p.n)
        self.xbar = self.x.copy()
        self.xbar0 = self.xbar.copy()
        self.D0, self.t, self.t_bvp, self.target_goal = 1.0, 0.0, 0.0, False
        self.d_kin, self.min_clear, self.in_collision = 0.0, math.inf, False
        self.stats = dict(events=0, sum_iet=0.0, min_iet=math.inf, bvps=0, timeouts=0, reached=0, replans=0,
                          nopath=0, escapes=0, collisions=0, collision_steps=0)
        self.bvp = None
        self.held = self.escaping = False  # the waypoint is reached and held (no path on); the BVP is an escape
        self.bvp_records: list[dict] = []
        self.record_flight, self.flight, self.flights = record_flight, None, []
        self.failure: str | None = None
        self.bound = DIVERGENCE_FACTOR * max(1.0, float(np.max(np.abs(self.bounds))))
        self.extent = float(np.linalg.norm(self.bounds[:, 1] - self.bounds[:, 0]))
        self.hist: dict[str, list] = {"t": [], "x": [], "y": [], "clearance": [], "d_rob": [], "goal_distance": [],
                                      "paths": [], "bvp_starts": [], "trajectory": [self.x_start[:pd].copy()],
                                      "signals": {"t": [], "clearance": [], "goal_distance": [], "reach_radius": []}}
        if pd == 3:
            self.hist["z"] = []
        self.plan_wall = 0.0
        self.plan(parts.rng_plan)

    # -- line 20: RRT^X plans on the augmented obstacles -------------------------------------------
    def _inflation(self) -> float:
        """Augmentation (8) radius: robot radius + D_rob^kin (+ margin), rounded up to the step.

        With ``[planner] augmentation = false`` D_rob^kin is left out (it is still measured): the
        robot radius (+ margin), rounded up to the step.
        """
        ps = self.ps
        d_kin = self.d_kin if ps.augmentation else 0.0
        return augmentation_radius(d_kin + self.nav.robot_radius, ps.augmentation_step, ps.augmentation_margin)

    def plan(self, rng_plan) -> None:
        """Lines 1-4: the first RRT^X tree on the perceived, augmented trees, and the first BVP."""
        nav, ps = self.nav, self.ps
        self.known: dict = dict(self.world.perceive(self.x_start[:self.pd], nav.perception_radius))
        self.perceived_ids = set(self.known)
        self.aug_r = self._inflation()
        self.planner = RRTX(self.bounds, self.goal_xy, self.x_start[:self.pd], delta=ps.delta, epsilon=ps.epsilon,
                            rng=rng_plan, obstacles=[augment(o, self.aug_r, ps.p_kin) for o in self.known.values()])
        self.planner.grow_to(ps.initial_nodes)
        extra = 0
        while self.planner.path() is None and extra < 4 * ps.initial_nodes:
            self.planner.grow(256)
            extra += 256
        self.last_path = self.planner.path()
        if self.record and self.last_path is not None:
            self.hist["paths"].append((0.0, self.last_path.copy()))
        self.hist["initial_path"] = None if self.last_path is None else self.last_path.copy()
        self.next_perception = nav.perception_period
        self.sample_credit = 0.0
        if self.last_path is not None:
            self.sync_target(force=True, reason="start")

    def robot_xy(self) -> np.ndarray:
        """The rover's position, clipped to the world (the planner's robot)."""
        return np.clip(self.x[:self.pd], self.bounds[:, 0], self.bounds[:, 1])

    def sync_target(self, force: bool = False, reason: str = "replan") -> None:
        """After a planner change: count a replan, and switch the BVP when v_bot moved (``reason`` ends the old one)."""
        path = self.planner.path()
        if path is not None and not self.planner.robot_edge_free and self._in_a_mover():
            path = None  # the first edge crosses another vehicle's sphere: no path to fly
        if path is None:
            self.stats["nopath"] += 1
            self.last_path = None
            self.escape()
            return
        lp = self.last_path
        if lp is None or path.shape != lp.shape or not _close(path[1:], lp[1:]):
            if not force:
                self.stats["replans"] += 1
            if self.record:
                self.hist["paths"].append((self.t, path.copy()))
        self.last_path = path
        if len(path) >= 2 and (force or not _close(path[1], self.x_r[:self.pd], atol=1e-12)):
            self.switch_bvp(path[1], reason)

    def _in_a_mover(self) -> bool:
        """The rover stands in the augmentation of a moving obstacle (another vehicle's sphere)."""
        p = self.robot_xy()[None]
        movers = self.world.schedules
        return any(o.id in movers and bool(o.contains(p)[0]) for o in self.planner.obstacles)

    def escape(self) -> None:
        """No path: when the rover stands in an augmented tree, a BVP straight out of every one it stands in
        (:func:`~rrtqx.navigation.escape.escape_waypoint`); a running escape is kept while its end is free."""
        p, pd = self.robot_xy(), self.pd
        near = [o for o in self.planner.obstacles
                if float(np.linalg.norm(o.bounding_circle[0] - p)) - o.bounding_circle[1] <= self.nav.perception_radius]
        if self.bvp is not None and self.escaping and not any(bool(o.contains(self.x_r[None, :pd])[0]) for o in near):
            return
        q = escape_waypoint(p, near, self.bounds, self.ps.augmentation_step, self.nav.rho)
        if q is not None:
            self.stats["escapes"] += 1
            self.switch_bvp(q, "escape")
            self.escaping = True

    def perceive_and_replan(self) -> None:
        """Every perception period: perceive, update RRT^X, move its robot, draw new samples."""
        if self.t < self.next_perception - 1e-12:
            return
        nav, ps = self.nav, self.ps
        self.next_perception += nav.perception_period
        t0 = time.perf_counter()
        xy = self.robot_xy()
        seen = self.world.perceive(xy, nav.perception_radius)
        add = [s_ for oid, s_ in seen.items() if oid not in self.known]
        rep = [s_ for oid, s_ in seen.items() if oid in self.known and self.known[oid] is not s_]
        unseen = [oid for oid in self.known if oid not in seen]
        truth = self.world.present if unseen else {}  # (built only when a known tree went unseen)
        rem = [oid for oid in unseen if truth.get(oid) is not self.known[oid]
               and float(self.known[oid].distance(xy[None])[0]) <= nav.perception_radius]
        for s_ in add + rep:
            self.known[s_.id] = s_
            self.perceived_ids.add(s_.id)
        for oid in rem:
            del self.known[oid]
        if add or rep or rem:
            self.planner.update_obstacles(add=[augment(o, self.aug_r, ps.p_kin) for o in add],
                                          replace=[augment(o, self.aug_r, ps.p_kin) for o in rep], remove=rem)
        self.planner.update_robot(xy)
        self.sample_credit += ps.samples_per_second * nav.perception_period
        ns = int(self.sample_credit)
        if ns:
            self.sample_credit -= ns
            self.planner.grow(ns)
        self.sync_target(force=self.last_path is None and self.planner.path() is not None)
        self.plan_wall += time.perf_counter() - t0

    # -- line 7: the controller acts and learns ----------------------------------------------------
    def act_and_learn(self) -> None:
        """One step: the controller's input, the plant (1), the learner's observation, the BVP's cost."""
        sample = self.act()
        if sample is not None:
            self.learned(self.ctl.observe(*sample, self.dt))

    def act(self):
        """The first half of :meth:`act_and_learn`: the input, the plant (1), the BVP's cost; returns what the
        learner observes, ``(xbar measured, u, d)``, or None when the state diverged (``failure`` says so)."""
        u = self.ctl.control()
        if self.imp is not None:
            u = self.imp.apply(u[None])[0]  # what the actuators apply: delayed, clipped
        d = self.dist.sample(self.t, self.t_bvp, self.xbar)[0]
        fl = self.flight
        if fl is not None:
            fl["u"].append(u.copy())
            fl["v"].append(self.ctl.held()[0])
            fl["d"].append(np.array(d, float))
        h = self.dt
        u, d = np.asarray(u, float), np.asarray(d, float)
        src = self.xbar if self.dyn == "error" else self.x
        if self.imp is None:
            new = np.empty(self.p.n)
            self.plant.step_into(src, u, d, new)
        else:
            new = self.imp.step(src[None], u[None], d[None])[0]
        if self.dyn == "error":
            xbar = new
            self.x = xbar + self.x_r
        else:
            self.x = new
            xbar = self.x - self.x_r
        return self.stepped(xbar, u, d,
                            *stage(self.x, self.xbar, xbar, u, d, self._M, self._R, self._g2, h, self.bound))

    def stepped(self, xbar, u, d, ok: bool, cost: float, energy: float):
        """The end of :meth:`act` once the plant stepped to ``self.x`` (error state ``xbar``) under ``u`` and ``d``
        with the step's check and running cost (:func:`~rrtqx.navigation._step_kernel.stage`): the BVP's cost,
        and what the learner observes (None when the state diverged)."""
        h = self.dt
        if not ok:
            self.failure = (f"diverged in BVP {self.bvp['index'] + 1} at t = {self.t + h:.4g} s: |x| > "
                            f"{DIVERGENCE_FACTOR:.0e} times the world's extent")
            return None
        b = self.bvp
        b["cost"] += cost
        b["u_energy"] += energy
        b["ff_energy"] += h * self.ff_sq
        self.xbar = xbar
        return (xbar if self.imp is None else self.imp.measure(xbar[None])[0]), u, d

    def learned(self, event: bool) -> None:
        """The second half of :meth:`act_and_learn`, once the learner has observed: the flight's record, the clocks."""
        fl = self.flight
        if fl is not None:
            fl["x"].append(self.xbar.copy())
            if event:
                fl["events"].append((len(fl["u"]), self.ctl.held()[1]))
        self.t += self.dt
        self.t_bvp += self.dt

    def measure_truth(self, distance: float | None = None) -> float:
        """The world's scheduled changes, and the true clearance (distance minus the robot radius; ``distance``:
        the world's distance, already measured at this state)."""
        self.world.advance(self.t, self.x[:self.pd])
        if distance is None:
            distance = self.world.clearance(self.x[:self.pd])
        c = distance - self.nav.robot_radius
        self.min_clear = min(self.min_clear, c)
        if c <= 0.0:
            self.stats["collision_steps"] += 1
            self.stats["collisions"] += 0 if self.in_collision else 1
        self.in_collision = c <= 0.0
        return c

    # -- lines 8-13: kinodynamic distance (7) and augmentation (8) ---------------------------------
    def augment_obstacles(self, drob: float | None = None) -> float:
        """Update D_rob^kin; when the augmentation radius grows, inflate every known tree and replan (``drob``:
        the kinodynamic distance (7), already measured at this state)."""
        if drob is None:
            drob = float(kinodynamic_distance(self.xbar0, self.xbar, self.pd))
        if drob > self.d_kin:
            self.d_kin = drob
            r_new = self._inflation()
            if r_new > self.extent:
                self.failure = (f"D_rob^kin = {drob:.4g} exceeds the world's extent {self.extent:.4g} in BVP "
                                f"{self.bvp['index'] + 1} at t = {self.t:.4g} s: the augmentation (8) covers the world")
                return drob
            if r_new > self.aug_r:
                self.aug_r = r_new
                if self.known:
                    t0 = time.perf_counter()
                    grown_known = [augment(o, r_new, self.ps.p_kin) for o in self.known.values()]
                    enclosing = [a.id for a in grown_known if a.id not in self.world.schedules
                                 and a.contains(self.goal_xy)[0]]
                    if enclosing:  # a static tree grown over the goal: the augmentation never shrinks
                        self.failure = (f"the augmentation (8) of radius {r_new:.4g} (D_rob^kin = {drob:.4g}) grows "
                                        f"tree {enclosing[0]} over the goal in BVP {self.bvp['index'] + 1} at t = "
                                        f"{self.t:.4g} s: no path can reach it again")
                        return drob
                    self.planner.update_obstacles(replace=grown_known)
                    self.planner.update_robot(self.robot_xy())
                    self.sync_target()
                    self.plan_wall += time.perf_counter() - t0
        return drob

    # -- lines 14-18: terminal evaluation D <= rho D_0 ----------------------------------------------
    def terminal_test(self) -> tuple[float, float]:
        """``(D, window)`` of the terminal evaluation: ``D = ||xbar||`` and ``rho D_0`` (the goal's: ``rho max(D_0, delta)``)."""
        D = float(norm(self.xbar))
        window = self.nav.rho * (max(self.D0, self.ps.delta) if self.target_goal else self.D0)
        return D, window

    def goal_signal(self) -> tuple[float, float]:
        """The goal distance and the reach radius of this step, consistent with :meth:`evaluate_rho`.

        In the goal's BVP, ``(D, window)`` of :meth:`terminal_test` (``D <= window`` is exactly the
        test that ends the navigation as reached); before it, the full-state distance to the goal at
        rest and 0 (the goal cannot be declared reached from another BVP).
        """
        if self.bvp is not None and self.target_goal:
            return self.terminal_test()
        g = self.x.copy()
        g[:self.pd] -= self.goal_xy
        return float(np.linalg.norm(g)), 0.0

    def evaluate_rho(self) -> bool:
        """The waypoint is reached (next BVP) or the horizon elapsed; True when the goal is reached."""
        D, window = self.terminal_test()
        if D <= window:
            if self.target_goal:
                self.close_bvp("reached")
                return True
            self.stats["reached"] += 0 if self.held else 1  # once: a waypoint held for want of a path stays reached
            self.held = True
            _advance_waypoint(self.planner, self.x_r[:self.pd], self.robot_xy())
            self.sync_target(force=True, reason="reached")
        elif self.t_bvp >= self.p.T - 1e-9:
            self.stats["timeouts"] += 1
            if self.target_goal:
                self.switch_bvp(self.x_r[:self.pd].copy(), "timeout", keep_d0=True)
            else:
                before = self.bvp["index"]
                _advance_waypoint(self.planner, self.x_r[:self.pd], self.robot_xy())
                self.sync_target(force=True, reason="timeout")
                if self.bvp["index"] == before:  # no path to proceed on: a new BVP to the same waypoint
                    self.switch_bvp(self.x_r[:self.pd].copy(), "timeout", keep_d0=True)
        return False

    # -- switch BVP -----------------------------------------------------------------------------------
    def close_bvp(self, reason: str) -> None:
        """End the running BVP: the controller's end, and the BVP's record."""
        b = self.bvp
        if b is None:
            return
        self.ctl.end_bvp()
        st = self.ctl.bvp_stats()
        self.stats["events"] += st["events"]
        self.stats["sum_iet"] += st["sum_iet"]
        self.stats["min_iet"] = min(self.stats["min_iet"], st["min_iet"])
        b.update(t_end=self.t, duration=self.t_bvp, end=reason, events=st["events"],
                 cost=float(b["cost"] + 0.5 * self.xbar @ self.p.P_T @ self.xbar),
                 distance_ratio=float(np.linalg.norm(self.xbar) / max(self.D0, 1e-300)))
        if self.record_gains:
            g = self.ctl.gain_table(np.linspace(0.0, self.p.T, GAIN_GRID_POINTS))
            b["gain_table"] = None if g is None else g.tolist()
        self.bvp_records.append(b)
        if self.record_flight:
            self.flights.append(self._finish_flight(b))
        self.bvp = None

    def _start_flight(self) -> None:
        """With ``record_flight``: the BVP's flight as flown starts (None when the controller cannot say)."""
        held = self.ctl.held() if self.record_flight else None
        if held is None or held[1] is None:
            self.flight = None
            return
        zero_m, zero_q = np.zeros((1, self.p.m)), np.zeros((1, self.p.q))
        offset = (self.plant.step(self.x_r[None], zero_m, zero_q)[0] - self.x_r) if self.dyn == "absolute" \
            else np.zeros(self.p.n)  # the absolute plant's drift of the error coordinates: (Ad - I) x_r
        self.flight = {"xbar0": self.xbar0.copy(), "augmentation_radius": float(self.aug_r), "offset": offset,
                       "x": [self.xbar0.copy()], "u": [], "v": [], "d": [], "events": [(0, held[1])]}

    def _finish_flight(self, b: dict) -> dict | None:
        """The flight of BVP ``b`` as arrays: error states (N+1, n), inputs, held parts, d (N, .), updates."""
        fl, self.flight = self.flight, None
        if fl is None:
            return None
        m, q = self.p.m, self.p.q
        return {"index": b["index"], "xbar0": fl["xbar0"], "augmentation_radius": fl["augmentation_radius"],
                "offset": fl["offset"], "dim": self.pd, "robot_radius": float(self.nav.robot_radius), "x": np.array(fl["x"]), "u": np.array(fl["u"]).reshape(-1, m), "v": np.array(fl["v"]).reshape(-1, m),
                "d": np.array(fl["d"]).reshape(-1, q), "events": [(int(k), np.array(K, float)) for k, K in fl["events"]]}

    def switch_bvp(self, target_xy, reason: str, keep_d0: bool = False) -> None:
        """Close the running BVP and start the next one toward ``target_xy`` (zero velocity)."""
        self.close_bvp(reason)
        n = self.p.n
        self.x_r = np.zeros(n)
        self.x_r[:self.pd] = target_xy
        self.xbar = self.x - self.x_r
        self.xbar0 = self.xbar.copy()
        if not keep_d0:
            self.D0 = float(np.linalg.norm(self.xbar0))
        self.target_goal = _close(target_xy, self.goal_xy, atol=1e-12)
        self.t_bvp = 0.0
        self.held = self.escaping = False
        self.ctl.begin_bvp(self.xbar if self.imp is None else self.imp.measure(self.xbar[None])[0])
        self._start_flight()
        uff = absolute_hold_input(self.p.A, self.p.B, self.x_r) if self.dyn == "error" else np.zeros(self.p.m)
        self.ff_sq = float(uff @ uff)
        self.bvp = {"index": self.stats["bvps"], "t_start": self.t, "target": [float(v) for v in target_xy],
                    "cost": 0.0, "u_energy": 0.0, "ff_energy": 0.0}
        self.stats["bvps"] += 1
        if self.record:
            self.hist["bvp_starts"].append((self.t, *self.x[:self.pd].tolist(), *map(float, target_xy)))

    def step(self) -> bool:
        """Lines 5-20 once; True when the goal is reached."""
        if self.bvp is None:
            self.t += self.dt  # no path yet: the rover waits, RRT^X keeps sampling
            self.perceive_and_replan()
            return False
        self.act_and_learn()
        return self.finish_step()

    def finish_step(self, measured: tuple | None = None) -> bool:
        """Lines 8-20 of a step whose line 7 has run (:meth:`act_and_learn`, or :meth:`act`, a batch of
        learners and :meth:`learned`); True when the goal is reached. ``measured``: the world's distance and
        the kinodynamic distance (7) at the state line 7 reached, when a fleet measured them with its step."""
        if self.failure is not None:
            return False
        distance, drob = (None, None) if measured is None else measured
        c = self.measure_truth(distance)
        drob = self.augment_obstacles(drob)
        if self.failure is not None:
            return False
        self.perceive_and_replan()
        if self.record:
            self.hist["trajectory"].append(self.x[:self.pd].copy())
            g, r = self.goal_signal()
            for k_, v in (("t", self.t), ("clearance", c), ("goal_distance", g), ("reach_radius", r)):
                self.hist["signals"][k_].append(v)
        if self.record and int(round(self.t / self.dt)) % self.rec_stride == 0:
            for k_, v in (("t", self.t), ("x", self.x[0]), ("y", self.x[1]), ("clearance", c), ("d_rob", drob),
                          ("goal_distance", g)):
                self.hist[k_].append(v)
            if self.pd == 3:
                self.hist["z"].append(self.x[2])
        if self.bvp is None:
            return False
        return self.evaluate_rho()


def _advance_waypoint(planner: RRTX, waypoint_xy, robot_xy) -> None:
    """Tell RRT^X the rover reached ``v_bot`` (so it heads to ``p+(v_bot)``), then where it is."""
    if planner.v_bot is not None and _close(planner.xy(planner.v_bot), waypoint_xy, atol=1e-12):
        planner.update_robot(np.asarray(waypoint_xy, float))
    planner.update_robot(robot_xy)


def _close(a, b, atol: float = 1e-8, rtol: float = 1e-5) -> bool:
    """``numpy.allclose`` on finite arrays (``|a - b| <= atol + rtol |b|`` everywhere), without its
    generality's cost (it runs several times a perception period)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return bool(np.all(np.abs(a - b) <= atol + rtol * np.abs(b)))
