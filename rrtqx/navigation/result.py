"""The record of one navigation: :class:`NavigationResult`, collected from a finished
:class:`~rrtqx.navigation.navigator.Navigator` by :func:`collect_result`.

Per-BVP records (``NavigationResult.bvp_records``): start, end and why it ended (``reached``,
``timeout``, ``replan``, ``max_time``), the game cost (3) of the BVP (running cost over the BVP plus
``1/2 xbar' P(T) xbar`` at its end), the energy ``int |u|^2 dt`` of the applied input, and with the
error plant the energy of the feed-forward input ``-B^+ A x_r`` that the error coordinates supply
without counting it; with ``record_gains`` the controller's gain over the game clock at the end.
With ``record_flight``, ``NavigationResult.flights[k]`` is BVP k as flown (see
:meth:`~rrtqx.navigation.navigator.Navigator._finish_flight`).

Histories (``NavigationResult.history``, with ``record``): every 0.05 s ``t``, ``x``, ``y`` (``z``),
``clearance``, ``d_rob`` and ``goal_distance``; every step ``trajectory`` and ``signals`` (arrays
``t``, ``clearance``, ``goal_distance``, ``reach_radius``: what the collision and the reach tests of
:class:`~rrtqx.navigation.navigator.Navigator` saw, the signals of the falsifier's specification).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["NavigationResult", "collect_result"]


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
    event_rate: float | None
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
    controller: str
    status: str
    failure: str | None
    robot_radius: float
    total_cost: float
    input_energy: float
    feedforward_energy: float
    trees_requested: int
    trees_placed: int
    bvp_records: list
    learner: dict
    timing: dict
    imperfections: dict | None = None
    escapes: int = 0
    history: dict = field(default_factory=dict, repr=False)
    planner: Any = field(default=None, repr=False)
    world: Any = field(default=None, repr=False)
    known: dict = field(default_factory=dict, repr=False)
    flights: list = field(default_factory=list, repr=False)

    def summary(self) -> dict:
        """The JSON-ready fields (no histories); wall-clock fields under ``timing``."""
        keys = ["reached_goal", "collisions", "collision_steps", "min_clearance", "time_to_goal", "sim_time",
                "replans", "control_updates", "event_rate", "mean_inter_event_time", "min_inter_event_time",
                "max_kinodynamic_distance", "augmentation_radius", "bvps", "bvp_timeouts", "waypoints_reached",
                "no_path_events", "escapes", "final_distance_to_goal", "obstacles_perceived", "world_changes",
                "world_deferred", "start", "goal", "dynamics", "controller", "status", "failure", "robot_radius",
                "total_cost",
                "input_energy", "feedforward_energy", "trees_requested", "trees_placed", "imperfections"]
        out = {k: getattr(self, k) for k in keys}
        out["bvps_detail"] = [{k: v for k, v in b.items() if k != "gain_table"} for b in self.bvp_records]
        out["timing"] = dict(self.timing)
        return out


def _event_rate(events: int, sim_time: float, dt: float) -> float | None:
    """Control updates per sample of the flight (None before the first sample)."""
    samples = int(round(sim_time / dt))
    return events / samples if samples > 0 else None


def collect_result(nv, reached: bool, time_to_goal, wall: float) -> NavigationResult:
    """The :class:`NavigationResult` of the finished navigator ``nv`` (reached or not, its wall time)."""
    st, ev = nv.stats, nv.stats["events"]
    recs = nv.bvp_records
    res = NavigationResult(
        reached_goal=reached, collisions=st["collisions"], collision_steps=st["collision_steps"],
        min_clearance=float(nv.min_clear), time_to_goal=time_to_goal, sim_time=float(nv.t), replans=st["replans"],
        control_updates=int(ev), event_rate=_event_rate(int(ev), float(nv.t), float(nv.nav.dt)),
        mean_inter_event_time=(st["sum_iet"] / ev if ev else None),
        min_inter_event_time=(st["min_iet"] if ev else None), max_kinodynamic_distance=float(nv.d_kin),
        augmentation_radius=float(nv.aug_r), bvps=st["bvps"], bvp_timeouts=st["timeouts"],
        waypoints_reached=st["reached"], no_path_events=st["nopath"], escapes=st["escapes"],
        final_distance_to_goal=float(np.linalg.norm(nv.x[:nv.pd] - nv.goal_xy)), obstacles_perceived=len(nv.perceived_ids),
        world_changes=nv.world.changes, world_deferred=nv.world.deferred, start=nv.x_start.tolist(),
        goal=nv.x_goal.tolist(), dynamics=nv.dyn, controller=nv.ctl.name,
        status=("ok" if nv.failure is None else "diverged" if nv.failure.startswith("diverged") else "blocked"),
        failure=nv.failure, robot_radius=float(nv.nav.robot_radius),
        total_cost=float(sum(b["cost"] for b in recs)), input_energy=float(sum(b["u_energy"] for b in recs)),
        feedforward_energy=float(sum(b["ff_energy"] for b in recs)),
        trees_requested=int(getattr(nv.world, "requested", len(nv.world.trees))), trees_placed=len(nv.world.trees),
        bvp_records=recs, learner=nv.ctl.diagnostics(), imperfections=None if nv.imp is None else nv.imp.summary(),
        timing={"wall_time_s": wall, "planning_wall_time_s": nv.plan_wall,
                "real_time_factor": (nv.t / wall if wall > 0 else None)},
        history={k_: (np.asarray(v) if k_ in ("t", "x", "y", "z", "clearance", "d_rob", "goal_distance", "trajectory")
                      else {s_: np.asarray(a) for s_, a in v.items()} if k_ == "signals" else v)
                 for k_, v in nv.hist.items()} if nv.record else {},
        planner=nv.planner if nv.record else None, world=nv.world if nv.record else None,
        known=dict(nv.known) if nv.record else {}, flights=nv.flights)
    res.history["aug_radius"] = nv.aug_r
    res.history["p_kin"] = nv.ps.p_kin
    res.history["perception_radius"] = nv.nav.perception_radius
    res.history["robot_radius"] = nv.nav.robot_radius
    return res

