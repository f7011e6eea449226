"""Lines 1-4 of Algorithm 1: everything one navigation is made of, built once from the scenario.

:func:`build_parts` reads the scenario and returns :class:`NavigationParts`: the endpoints, the
world (a forest, :mod:`rrtqx.sim.world`, or a city, :mod:`rrtqx.sim.city`), the simulated rover
(:class:`rrtqx.sim.plant.LinearPlant`), the controller (:mod:`rrtqx.controllers`), the disturbance
(:mod:`rrtqx.sim.disturbance`) and the planner's generator. The stages of
:class:`~rrtqx.navigation.navigator.Navigator` then receive these parts and the three tables they
read (``[game]``'s problem, ``[navigation]``, ``[planner]``); the scenario itself goes no further.

Controllers: the scenario's learner (``[learning] learner``), zero control, or any controller
factory (the verification wing's saddle-point oracle) drive the same loop. The paper's learner
draws fresh random weights per BVP (VI-B) unless ``keep_weights``; the consistent learner keeps one
critic and one replay buffer for the whole navigation (every BVP is the same game in error
coordinates) and re-solves at least once per BVP.

Imperfect data (``[sensing]``, ``[actuation]``, ``[plant]``; :mod:`rrtqx.sim.sensing`): the
controller is given the measured state and the plant gets the delayed, clipped input; the clearance,
the cost and the collisions are the true state's.

Seeds: the run's seed spawns six generators, in this order: world, planner samples, learner
weights, disturbance, endpoints, measurement noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rrtqx.controllers import Controller, ZeroController, make_controller
from rrtqx.errors import ParameterError
from rrtqx.problem import GameProblem
from rrtqx.scenario import NavigationSpec, PlannerSpec, Scenario
from rrtqx.sim.city import random_city
from rrtqx.sim.disturbance import Disturbance
from rrtqx.sim.game import learner_config
from rrtqx.sim.plant import LinearPlant
from rrtqx.sim.sensing import Imperfections
from rrtqx.sim.world import random_forest

__all__ = ["NavigationParts", "build_parts", "as_seedseq", "absolute_hold_input"]


@dataclass
class NavigationParts:
    """What a :class:`~rrtqx.navigation.navigator.Navigator` runs on (see :func:`build_parts`)."""

    problem: GameProblem
    nav: NavigationSpec
    planner: PlannerSpec
    x_start: np.ndarray
    x_goal: np.ndarray
    world: Any
    plant: LinearPlant
    controller: Controller
    disturbance: Disturbance
    rng_plan: np.random.Generator
    imperfections: Any = None  #: :class:`rrtqx.sim.sensing.Imperfections` (None: exact sensing and actuators)


def as_seedseq(seed) -> np.random.SeedSequence:
    """``seed`` (a non-negative integer or a SeedSequence) as a SeedSequence.

    Raises
    ------
    ParameterError
        A seed that is not a non-negative integer.
    """
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed: expected a non-negative integer; found {seed!r}")
    return np.random.SeedSequence(int(seed))


def absolute_hold_input(A, B, x_r) -> np.ndarray:
    """``u = -B^+ A x_r``: the input that holds the absolute plant at rest at ``x_r``."""
    return -np.linalg.pinv(np.asarray(B, float)) @ (np.asarray(A, float) @ np.asarray(x_r, float))


def _controller(spec, scenario: Scenario, cfg, rng) -> Controller:
    """The controller of a navigation: ``"learner"`` (the scenario's), ``"zero"``, or a factory."""
    nav = scenario.navigation
    if spec is None or spec == "learner":
        return make_controller(scenario.learning.learner, cfg, rng, fresh_weights=not nav.keep_weights)
    if spec == "zero":
        return ZeroController(scenario.problem.m, scenario.problem.n)
    if isinstance(spec, str):
        raise ParameterError(f"controller: expected 'learner' or 'zero' (or a controller factory); found {spec!r}")
    return spec(scenario, cfg, rng)


def _endpoints(scenario: Scenario, start, goal, vary: bool, rng) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal states: the scenario's (or the given ones), moved by up to ``endpoint_jitter``."""
    nav = scenario.navigation
    x_start = np.array(nav.start if start is None else start, float)
    x_goal = np.array(nav.goal if goal is None else goal, float)
    if vary and scenario.world.endpoint_jitter > 0:
        for x in (x_start, x_goal):
            r = scenario.world.endpoint_jitter * math.sqrt(rng.uniform())
            a = rng.uniform(0, 2 * math.pi)
            x[:2] += r * np.array([math.cos(a), math.sin(a)])
    return x_start, x_goal


def _world(scenario: Scenario, world, x_start: np.ndarray, x_goal: np.ndarray, rng):
    """The given world, or a random city or forest clear of the endpoints."""
    if world is not None:
        return world
    pd = len(scenario.world.bounds)
    if scenario.world.kind == "city":
        return random_city(scenario.world, x_start[:pd], x_goal[:pd], rng)
    return random_forest(scenario.world, x_start[:2], x_goal[:pd], rng, horizon=scenario.navigation.max_time)


def build_parts(scenario: Scenario, ss: np.random.SeedSequence, *, vary_endpoints: bool = False, start=None,
                goal=None, world=None, controller="learner", disturbance=None) -> NavigationParts:
    """Build the parts of one navigation (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        With ``[navigation]``.
    ss : numpy.random.SeedSequence
        The run's root seed.
    vary_endpoints : bool
        Move start and goal by up to ``world.endpoint_jitter``.
    start, goal : array_like, optional
        Override the scenario's start and goal states.
    world : optional
        A given world (default: drawn from the world generator).
    controller : {"learner", "zero"} or callable
        See :func:`rrtqx.navigation.navigate`.
    disturbance : callable, optional
        See :func:`rrtqx.navigation.navigate` (default: the scenario's ``[disturbance]``).

    Returns
    -------
    NavigationParts
    """
    rng_world, rng_plan, rng_learn, rng_dist, rng_end, rng_noise = (np.random.default_rng(s) for s in ss.spawn(6))
    nav, p = scenario.navigation, scenario.problem
    x_start, x_goal = _endpoints(scenario, start, goal, vary_endpoints, rng_end)
    the_world = _world(scenario, world, x_start, x_goal, rng_world)
    bw = max(scenario.learning.bellman_window if scenario.learning else nav.dt, nav.dt)
    cfg = learner_config(scenario, dt=nav.dt, init_scale=nav.init_scale, bellman_window=bw)
    plant = LinearPlant(p.A, p.B, p.F, nav.dt)
    imp = Imperfections(scenario, plant, 1, rng_noise)
    return NavigationParts(
        problem=p, nav=nav, planner=scenario.planner, x_start=x_start, x_goal=x_goal, world=the_world,
        plant=plant, controller=_controller(controller, scenario, cfg, rng_learn),
        disturbance=_disturbance(disturbance, scenario, rng_dist), rng_plan=rng_plan,
        imperfections=None if imp.exact else imp)


def _disturbance(spec, scenario: Scenario, rng):
    """The scenario's disturbance, or the one a factory ``f(scenario, rng)`` builds."""
    if spec is None:
        return Disturbance.from_spec(scenario.disturbance, scenario.problem.q, 1, rng)
    if not callable(spec):
        raise ParameterError(f"disturbance: expected a factory f(scenario, rng) (or None); found {spec!r}")
    return spec(scenario, rng)
