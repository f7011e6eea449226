"""Monte-Carlo trials of Section VI-B: N navigations in different forests with different endpoints.

Trial i runs :func:`rrtqx.navigation.navigate` with the i-th child of
``numpy.random.SeedSequence(seed).spawn(N)``: its own forest (and obstacle schedules), its own
start and goal (the scenario's, moved by up to ``[world] endpoint_jitter``), RRT^X samples,
learner weights and disturbance draws. Results are gathered in trial order, so every executor
(:mod:`rrtqx.experiments.executors`) gives the same JSON outside ``timing``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Callable

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.experiments.executors import map_tasks
from rrtqx.navigation import navigate
from rrtqx.scenario import Scenario
from rrtqx.sim.disturbance import with_disturbance

__all__ = ["run_trial", "run_montecarlo", "run_fleet_trial", "run_fleet_montecarlo", "with_dynamic",
           "family_name", "with_navigation_overrides", "fleet_row"]

#: Fields of a navigation summary kept in a trial row.
ROW_FIELDS = ("reached_goal", "collisions", "collision_steps", "min_clearance", "time_to_goal", "replans",
              "control_updates", "mean_inter_event_time", "max_kinodynamic_distance", "augmentation_radius",
              "bvps", "bvp_timeouts", "escapes", "final_distance_to_goal", "obstacles_perceived", "world_changes",
              "world_deferred", "start", "goal", "controller", "status", "failure", "robot_radius", "total_cost", "input_energy",
              "feedforward_energy", "trees_placed", "trees_requested")


def with_dynamic(scenario: Scenario, dynamic: str | None) -> Scenario:
    """The scenario with ``[world] dynamic`` replaced (None keeps it)."""
    if dynamic is None:
        return scenario
    if dynamic not in ("static", "vanish", "move"):
        raise ParameterError(f"--dynamic: expected static, vanish or move; found {dynamic!r}")
    return dataclasses.replace(scenario, world=dataclasses.replace(scenario.world, dynamic=dynamic))


def with_navigation_overrides(scenario, *, max_time=None, augmentation=None):
    """The scenario with another ``[navigation] max_time`` and ``[planner] augmentation`` (None keeps each).

    Raises
    ------
    ParameterError
        A max_time that is not a positive finite number, a scenario without ``[navigation]``.
    """
    if max_time is not None:
        if not (math.isfinite(max_time) and max_time > 0):
            raise ParameterError(f"--max-time: expected a positive number of seconds; found {max_time}")
        if scenario.navigation is None:
            raise ParameterError(f"--max-time: scenario {scenario.name} has no [navigation] table")
        scenario = dataclasses.replace(scenario, navigation=dataclasses.replace(scenario.navigation,
                                                                                max_time=float(max_time)))
    if augmentation is not None:
        scenario = dataclasses.replace(scenario, planner=dataclasses.replace(scenario.planner,
                                                                             augmentation=bool(augmentation)))
    return scenario


def trial_seed(seed: int, k: int) -> np.random.SeedSequence:
    """The seed of trial ``k`` of every Monte-Carlo run with root ``seed``: the k-th child of
    ``SeedSequence(seed)`` (the same whatever the number of trials), with the endpoints drawn from it.
    ``rrtqx navigate --seed S --trial K`` and ``rrtqx-verify navigate --seed S --trial K`` fly it alone."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ParameterError(f"--trial: expected an integer >= 0; found {k!r}")
    return np.random.SeedSequence(seed).spawn(k + 1)[k]


def _trial_seeds(trials, seed) -> list:
    """The trials' seed sequences, ``SeedSequence(seed).spawn(trials)`` (ParameterError on bad input)."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ParameterError(f"--trials: expected a positive integer; found {trials!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"--seed: expected a non-negative integer; found {seed!r}")
    return np.random.SeedSequence(seed).spawn(trials)


def family_name(family) -> str:
    """The name of a disturbance family: a kind of :data:`rrtqx.sim.disturbance.KINDS`, or a factory's ``name``."""
    return family if isinstance(family, str) else str(getattr(family, "name", type(family).__name__))


def run_trial(task: tuple) -> dict:
    """One trial: ``task = (scenario, index, seed_sequence, keep_history[, controller[, disturbance]])``.

    ``disturbance`` is None (the scenario's) or a factory (see :func:`rrtqx.navigation.navigate`).

    The row holds the navigation summary fields, the trial's wall time under ``timing`` and,
    with ``keep_history``, the clearance history (``t``, ``clearance``, every 0.5 s) for Figure 4.
    """
    scenario, index, ss, keep = task[:4]
    controller = task[4] if len(task) > 4 else "learner"
    dist = task[5] if len(task) > 5 else None
    r = navigate(scenario, ss, vary_endpoints=True, record=keep, controller=controller, disturbance=dist)
    s = r.summary()
    row: dict[str, Any] = {"trial": index}
    row.update({k: s[k] for k in ROW_FIELDS})
    row["disturbance"] = scenario.disturbance.kind if dist is None else family_name(dist)
    row["timing"] = s["timing"]
    if keep:
        h = r.history
        stride = max(1, int(round(0.5 / 0.05)))
        row["history"] = {"t": h["t"][::stride].tolist(), "clearance": h["clearance"][::stride].tolist()}
    return row


def run_montecarlo(scenario: Scenario, trials: int, seed: int = 0, *, executor: str = "process", workers: int = 2,
                   scheduler: str | None = None, keep_history: bool = False,
                   progress: Callable[[int], None] | None = None, controller="learner",
                   families: tuple[str, ...] | None = None, results=None) -> dict:
    """Run ``trials`` navigations and gather per-trial rows and totals.

    Parameters
    ----------
    scenario : Scenario
    trials : int
        Number of trials (>= 1).
    seed : int
        Root seed; trial i uses ``SeedSequence(seed).spawn(trials)[i]``.
    executor, workers, scheduler
        See :func:`rrtqx.experiments.executors.map_tasks`.
    keep_history : bool
        Keep each trial's clearance history (for Figure 4) in ``histories``.
    progress : callable, optional
        Called with 1 per finished trial.
    controller : {"learner", "zero"} or picklable factory
        See :func:`rrtqx.navigation.navigate`.
    families : tuple, optional
        Disturbance families drawn in turn: trial i flies under ``families[i % len(families)]``
        inside the scenario's bound (default: the scenario's). Each is a kind of
        :data:`rrtqx.sim.disturbance.KINDS` or a picklable disturbance factory with a ``name`` (the
        verification wing's maximiser, :mod:`rrtqx_verify.truth.adversary`).
    results : str or Path, optional
        A ``.jsonl`` file that receives every trial's row as it finishes, and from which a run started
        again resumes (:mod:`rrtqx.experiments.results`).

    Returns
    -------
    dict
        ``trials`` (rows, each with its ``disturbance``), ``totals`` (``trials``, ``collision_free``,
        ``reached_goal``, ``min_clearance``, ...), with ``families`` also ``totals_by_family``,
        ``timing``; ``histories`` when kept.
    """
    children = _trial_seeds(trials, seed)
    wall0 = time.perf_counter()
    fam = tuple(families) if families else (None,)
    tasks = [_family_task(scenario, fam[i % len(fam)], i, children[i], keep_history, controller)
             for i in range(trials)]
    header = {"command": "montecarlo", **_run_header(scenario, trials, seed, controller),
              "families": [family_name(f) for f in fam if f is not None], "keep_history": bool(keep_history)}
    rows = _streamed(run_trial, tasks, results, header, executor=executor, workers=workers, scheduler=scheduler,
                     progress=progress)
    trial_timing = [r.pop("timing") for r in rows]
    histories = [r.pop("history") for r in rows] if keep_history else None
    totals = _totals(rows)
    wall = time.perf_counter() - wall0
    sim = sum(r["time_to_goal"] or 0.0 for r in rows)
    out = {"scenario": scenario.name, "seed": seed, "dynamic": scenario.world.dynamic, "totals": totals,
           "trials": rows,
           "timing": {"wall_time_s": wall, "executor": executor, "workers": workers,
                      "trial_wall_time_s": [t["wall_time_s"] for t in trial_timing],
                      "trial_real_time_factor": [t["real_time_factor"] for t in trial_timing],
                      "simulated_s_per_wall_s": sim / wall if wall > 0 else None}}
    if families:
        names = dict.fromkeys(family_name(f) for f in fam)
        out["totals_by_family"] = {f: _totals([r for r in rows if r["disturbance"] == f]) for f in names
                                   if any(r["disturbance"] == f for r in rows)}
    if histories is not None:
        out["histories"] = histories
    return out


def _run_header(scenario: Scenario, trials: int, seed: int, controller) -> dict:
    """What identifies a run in its results file (:class:`~rrtqx.experiments.results.ResultsFile`)."""
    from rrtqx.experiments.results import scenario_digest

    name = controller if isinstance(controller, str) else getattr(controller, "name", type(controller).__name__)
    return {"scenario": scenario.name, "scenario_sha256": scenario_digest(scenario), "seed": int(seed),
            "trials": int(trials), "controller": str(name)}


def _streamed(fn, tasks: list, results, header: dict, done: dict | None = None, **run) -> list:
    """:func:`map_tasks`, each row appended to the ``results`` file as it finishes and the rows already
    there kept (a resumed run); without a file, :func:`map_tasks` alone (with the rows ``done``)."""
    if results is None:
        return map_tasks(fn, tasks, done=done, **run)
    from rrtqx.experiments.results import ResultsFile

    store = ResultsFile(results, header)
    known = {**(done or {}), **store.load()}
    store.open()
    try:
        return map_tasks(fn, tasks, done=known, on_result=store.append, **run)
    finally:
        store.close()


def _family_task(scenario: Scenario, family, index: int, ss, keep: bool, controller) -> tuple:
    """The task of trial ``index`` under ``family`` (a kind, a factory, or None for the scenario's)."""
    if family is None or isinstance(family, str):
        return (with_disturbance(scenario, family), index, ss, keep, controller, None)
    return (scenario, index, ss, keep, controller, family)


def _totals(rows: list[dict]) -> dict:
    """Counts and extremes over trial rows."""
    clear = [r["min_clearance"] for r in rows]
    ttg = [r["time_to_goal"] for r in rows if r["time_to_goal"] is not None]
    return {
        "trials": len(rows),
        "collision_free": sum(1 for r in rows if r["collisions"] == 0),
        "reached_goal": sum(1 for r in rows if r["reached_goal"]),
        "min_clearance": float(min(clear)),
        "mean_min_clearance": float(np.mean(clear)),
        "mean_time_to_goal": float(np.mean(ttg)) if ttg else None,
        "max_kinodynamic_distance": float(max(r["max_kinodynamic_distance"] for r in rows)),
        "control_updates": int(sum(r["control_updates"] for r in rows)),
        "bvp_timeouts": int(sum(r["bvp_timeouts"] for r in rows)),
        "world_changes": int(sum(r["world_changes"] for r in rows)),
        "total_cost": float(sum(r["total_cost"] for r in rows)),
    }


#: Fields of a fleet summary kept in a fleet trial row.
FLEET_FIELDS = ("robots", "all_reached", "reached", "building_collisions", "fleet_collisions", "min_separation",
                "min_clearance", "sim_time")


def run_fleet_trial(task: tuple) -> dict:
    """One fleet trial: ``task = (scenario, index, seed_sequence, robots, controller)``; returns a row with
    the fleet's fields and the per-vehicle rows (``vehicles``)."""
    from rrtqx.navigation.fleet import navigate_fleet

    scenario, index, ss, robots, controller = task
    return fleet_row(index, navigate_fleet(scenario, ss, robots, controller=controller))


def fleet_row(index: int, result) -> dict:
    """The row of fleet trial ``index`` from its :class:`~rrtqx.navigation.fleet.FleetResult`."""
    s = result.summary()
    row: dict[str, Any] = {"trial": index}
    row.update({k: s[k] for k in FLEET_FIELDS})
    row["vehicles"] = [{k: v[k] for k in ROW_FIELDS} for v in s["vehicles"]]
    row["timing"] = s["timing"]
    return row


def run_fleet_montecarlo(scenario: Scenario, trials: int, robots: int, seed: int = 0, *, executor: str = "process",
                         workers: int = 2, scheduler: str | None = None,
                         progress: Callable[[int], None] | None = None, controller="learner", results=None,
                         done: dict | None = None) -> dict:
    """``trials`` fleet runs (:func:`rrtqx.navigation.fleet.navigate_fleet`), trial i on the i-th child seed;
    ``results`` streams the rows to a file and resumes from it (see :func:`run_montecarlo`); ``done`` holds
    rows already flown (:func:`fleet_row`, by trial index), which are kept and not flown again.

    Returns
    -------
    dict
        ``trials`` (rows), ``totals``: ``trials``, ``collision_free`` (no vehicle-building and no
        vehicle-vehicle collision), ``all_reached`` (every vehicle reached its goal),
        ``vehicle_reach_share`` (per vehicle index, the share of trials in which it reached its goal),
        ``min_separation``, ``min_clearance``; and ``timing`` (wall times, real-time factors per trial and
        their least, ``min_real_time_factor``).
    """
    children = _trial_seeds(trials, seed)
    wall0 = time.perf_counter()
    tasks = [(scenario, i, children[i], robots, controller) for i in range(trials)]
    header = {"command": "montecarlo-fleet", **_run_header(scenario, trials, seed, controller), "robots": int(robots)}
    rows = _streamed(run_fleet_trial, tasks, results, header, executor=executor, workers=workers, scheduler=scheduler,
                     progress=progress, done=done)
    timing = [r.pop("timing") for r in rows]
    totals = {
        "trials": trials, "robots": robots,
        "collision_free": sum(1 for r in rows if r["building_collisions"] == 0 and r["fleet_collisions"] == 0),
        "all_reached": sum(1 for r in rows if r["all_reached"]),
        "vehicle_reach_share": [sum(r["vehicles"][j]["reached_goal"] for r in rows) / trials for j in range(robots)],
        "building_collisions": int(sum(r["building_collisions"] for r in rows)),
        "fleet_collisions": int(sum(r["fleet_collisions"] for r in rows)),
        "min_separation": float(min(r["min_separation"] for r in rows)),
        "min_clearance": float(min(r["min_clearance"] for r in rows)),
    }
    return {"scenario": scenario.name, "seed": seed, "robots": robots, "totals": totals, "trials": rows,
            "timing": {"wall_time_s": time.perf_counter() - wall0, "executor": executor, "workers": workers,
                       "min_real_time_factor": float(min(t["real_time_factor"] for t in timing)),
                       "trial_wall_time_s": [t["wall_time_s"] for t in timing],
                       "trial_real_time_factor": [t["real_time_factor"] for t in timing]}}
