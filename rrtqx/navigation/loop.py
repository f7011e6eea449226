"""Algorithm 1 run once: :func:`navigate` builds the parts, steps the navigator until the goal, a
failure or ``max_time``, and collects the result."""

from __future__ import annotations

import math
import time
from typing import Callable

from rrtqx.errors import ParameterError
from rrtqx.navigation.navigator import Navigator
from rrtqx.navigation.parts import as_seedseq, build_parts
from rrtqx.navigation.result import NavigationResult, collect_result
from rrtqx.scenario import Scenario

__all__ = ["navigate"]


def navigate(scenario: Scenario, seed=0, *, vary_endpoints: bool = False, start=None, goal=None,
             world=None, dynamics: str | None = None, record: bool = True,
             progress: Callable[[float], None] | None = None, controller="learner",
             record_gains: bool = False, disturbance=None, record_flight: bool = False) -> NavigationResult:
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
    world : rrtqx.sim.world.World or rrtqx.sim.city.City, optional
        A given world (default: a random forest drawn from the world generator).
    dynamics : {"error", "absolute"}, optional
        Override ``[navigation] dynamics`` (see :mod:`rrtqx.navigation.navigator`).
    record : bool
        Keep histories (trajectory, clearance, D_rob) and the planner for plots.
    progress : callable, optional
        Called with the simulated seconds advanced (progress bars).
    controller : {"learner", "zero"} or callable
        The scenario's learner, zero control, or a factory ``f(scenario, config, rng)`` returning a
        :class:`~rrtqx.controllers.Controller` (the verification wing's oracle).
    record_gains : bool
        Keep the controller's gain table at the end of every BVP (``bvp_records[k]["gain_table"]``).
    disturbance : callable, optional
        A factory ``f(scenario, rng)`` of the disturbance, an object whose ``sample(t, t_bvp, xbar)``
        gives each step's d, shape (1, q) (the verification wing's feedback adversary); default the
        scenario's ``[disturbance]`` (:class:`rrtqx.sim.disturbance.Disturbance`).
    record_flight : bool
        Keep every BVP's flight as flown in ``NavigationResult.flights``: its error states, inputs,
        the held part of each input, the disturbance, and the steps and gains of the control updates
        (what the verification wing's reach tubes need; None for a controller that cannot say).

    Returns
    -------
    NavigationResult

    Raises
    ------
    ParameterError
        A scenario without ``[navigation]``, start/goal outside the bounds, a bad seed, a world
        request that cannot be met.

    References
    ----------
    Algorithm 1, equations (5)-(8) of the paper.
    """
    wall0 = time.perf_counter()
    if scenario.navigation is None:
        raise ParameterError(f"scenario {scenario.name}: navigation needs the [navigation] table")
    dyn = scenario.navigation.dynamics if dynamics is None else dynamics
    if dyn not in ("error", "absolute"):
        raise ParameterError(f"dynamics: expected 'error' or 'absolute'; found {dyn!r}")
    parts = build_parts(scenario, as_seedseq(seed), vary_endpoints=vary_endpoints, start=start, goal=goal,
                        world=world, controller=controller, disturbance=disturbance)
    nv = Navigator(parts, dynamics=dyn, record=record, record_gains=record_gains, record_flight=record_flight)
    nv.plan_wall += time.perf_counter() - wall0
    reached, time_to_goal, prog = False, None, 0.0
    for _ in range(int(math.ceil(scenario.navigation.max_time / nv.dt))):
        if nv.step():
            reached, time_to_goal = True, nv.t
            break
        if nv.failure is not None:
            break
        if progress is not None:
            prog += nv.dt
            if prog >= 1.0:
                progress(prog)
                prog = 0.0
    if nv.bvp is not None:
        nv.close_bvp("failed" if nv.failure else "max_time")
    if progress is not None and prog:
        progress(prog)
    return collect_result(nv, reached, time_to_goal, time.perf_counter() - wall0)
