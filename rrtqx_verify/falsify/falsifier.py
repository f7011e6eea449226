"""``falsify_navigation``: search admissible disturbances for a violation of the navigation's specification.

What is falsified: on the scenario's navigation (the whole closed loop: RRT^X, the learner, the
augmentation, replanning, perception) with a fixed seed, the specification of
:mod:`rrtqx_verify.falsify.spec` over ``[0, T]``, against every piecewise-constant disturbance inside
``|d_i| <= bound`` (:mod:`rrtqx_verify.falsify.signals`), searched by :mod:`rrtqx_verify.falsify.search`.
A counterexample is saved as a replay file that ``rrtqx navigate`` flies again sample for sample. No
counterexample within the budget is not a proof: the search samples a space it cannot cover.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.scenario import Scenario
from rrtqx.sim.replay import save_replay
from rrtqx_verify.falsify.search import SearchSettings, objective, search
from rrtqx_verify.falsify.signals import PiecewiseConstant
from rrtqx_verify.falsify.simulate import falsification_scenario, simulate
from rrtqx_verify.falsify.spec import SPECIFICATION

__all__ = ["falsify_navigation", "replay_command", "DEFAULT_HOLD"]

#: Seconds each value of a candidate disturbance holds (default of ``--hold``).
DEFAULT_HOLD = 2.0


def _finite(v: float) -> float | None:
    """A float for JSON (None for an infinite robustness)."""
    return float(v) if math.isfinite(v) else None


def replay_command(scenario: Scenario, seed: int, file: str, bound: float, deadline: float,
                   augmentation: bool) -> str:
    """The ``rrtqx navigate`` command line that flies a saved counterexample again.

    Parameters
    ----------
    scenario : Scenario
        The scenario as loaded (a preset's name or a file).
    seed : int
        The navigation's seed.
    file : str
        The replay file.
    bound, deadline : float
        ``--bound`` and ``--max-time`` (written to the last digit).
    augmentation : bool
        False adds ``--no-augmentation``.
    """
    name = scenario.source.removeprefix("preset:") if scenario.source else scenario.name
    cmd = (f"rrtqx navigate {name} --seed {seed} --disturbance {file} --bound {float(bound)!r} "
           f"--max-time {float(deadline)!r}")
    return cmd + ("" if augmentation else " --no-augmentation")


def _check_seed(seed) -> None:
    """The search's seed is a non-negative integer (the bound, hold and deadline: :class:`PiecewiseConstant`)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"--seed: expected a non-negative integer; found {seed!r}")


def falsify_navigation(scenario: Scenario, bound: float, budget: int, seed: int, *, augmentation: bool | None = None,
                       hold: float = DEFAULT_HOLD, deadline: float | None = None, out: str | Path | None = None,
                       starts: int = 4, progress: Callable[[int, float], None] | None = None) -> dict:
    """Search for an admissible disturbance that violates the navigation's specification.

    Parameters
    ----------
    scenario : Scenario
        With ``[navigation]``.
    bound : float
        The admissible set ``|d_i| <= bound`` (> 0).
    budget : int
        Closed-loop simulations at most (>= 1); the search stops at the first counterexample.
    seed : int
        The navigation's seed (world, planner samples, learner weights), the same in every simulation,
        and the search's.
    augmentation : bool, optional
        Override ``[planner] augmentation`` (None keeps the scenario's; False flies the planner with
        trees inflated by the robot radius only).
    hold : float
        Seconds each value of a candidate holds.
    deadline : float, optional
        T of the reach conjunct and the end of every simulation (default: ``[navigation] max_time``).
    out : str or path-like, optional
        Where to save a counterexample (atomically, a replay file); without it the values are returned.
    starts : int
        Vertices of the box simulated before CMA-ES (the constant pushes, then bang-bang signals).
    progress : callable, optional
        Called after every simulation with (simulations so far, best objective so far).

    Returns
    -------
    dict
        JSON-ready: ``counterexample`` (bool), ``least_robustness``, ``least_safety`` (the closest
        approach to a tree), ``history`` (the specification's robustness per simulation),
        ``objective_history`` and ``best_so_far`` (what the optimiser minimised), ``simulations``,
        ``violation`` (what, when, one line; None), ``values`` and ``hold`` of the counterexample,
        ``replay_file``, ``replay_command``, the navigation's own verdict of it (``replayed``), the
        settings, and wall times under ``timing``.

    Raises
    ------
    ParameterError
        A bound, deadline or hold that is not a positive number, a budget that is not a positive
        integer, a bad seed, a scenario without ``[navigation]``.
    """
    if scenario.navigation is None:
        raise ParameterError(f"scenario {scenario.name}: falsify needs the [navigation] table")
    T = float(scenario.navigation.max_time if deadline is None else deadline)
    _check_seed(seed)
    space = PiecewiseConstant(scenario.problem.q, bound, hold, T)  # checks the bound, hold and deadline
    settings = SearchSettings(budget=budget, starts=starts)
    sc = falsification_scenario(scenario, bound=float(bound), deadline=T, augmentation=augmentation)
    t0 = time.perf_counter()
    log = search(lambda z: simulate(sc, int(seed), space.signal(z), T), space.dim, settings, int(seed),
                 progress=progress)
    wall = time.perf_counter() - t0
    robs = [s.robustness for s in log.sims]
    found = bool(robs and robs[-1].violated)
    best = len(robs) - 1 if found else int(np.argmin(log.f))
    res = {
        "scenario": scenario.name, "seed": int(seed), "specification": SPECIFICATION, "deadline": T,
        "bound": float(bound), "hold": float(hold), "augmentation": bool(sc.planner.augmentation),
        "dimension": space.dim, "budget": int(budget), "simulations": len(robs), "counterexample": found,
        "least_robustness": _finite(min(r.value for r in robs)),
        "least_safety": _finite(min(r.safety for r in robs)),
        "history": [_finite(r.value) for r in robs],
        "safety_history": [_finite(r.safety) for r in robs],
        "objective_history": [_finite(objective(r)) for r in robs],
        "best_so_far": [_finite(v) for v in np.minimum.accumulate(log.f)],
        "phases": list(log.phase),
        "best": {"index": best, "robustness": _finite(robs[best].value), "safety": _finite(robs[best].safety),
                 "navigation": log.sims[best].summary},
        "violation": robs[-1].violation if found else None,
        "values": space.values(log.z[best]).tolist() if found else None,
        "replay_file": None, "replay_command": None,
        "timing": {"wall_time_s": wall, "sims_per_s": len(robs) / wall if wall > 0 else None,
                   "simulation_wall_s": [s.wall for s in log.sims]},
    }
    if found:
        file = str(out) if out is not None else "CE.json"
        if out is not None:
            save_replay(out, space.hold, space.values(log.z[best]))
            res["replay_file"] = file
        res["replay_command"] = replay_command(scenario, int(seed), file, bound, T, sc.planner.augmentation)
    return res
