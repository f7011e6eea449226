"""One closed-loop simulation of a candidate disturbance: the whole navigation, monitored.

Every simulation of a search is :func:`rrtqx.navigation.navigate` on the same scenario and seed (the
seed fixes the world, the planner's samples and the learner's weights), with only the disturbance
changed: the candidate, flown as a replay signal. The scenario is prepared once
(:func:`falsification_scenario`) exactly as ``rrtqx navigate SCENARIO --seed S --disturbance FILE
--bound D --max-time T [--no-augmentation]`` prepares it, so that command replays a counterexample
sample for sample.

No simulation is cut short: the robustness is a minimum over the whole trace (a deeper collision can
follow the first), and the search stops after the first violated simulation anyway.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from rrtqx.errors import ParameterError
from rrtqx.experiments.montecarlo import with_navigation_overrides
from rrtqx.navigation import navigate
from rrtqx.scenario import Scenario
from rrtqx.sim.disturbance import with_disturbance
from rrtqx.sim.replay import ReplaySignal
from rrtqx_verify.falsify.spec import Robustness, Trace, robustness

__all__ = ["falsification_scenario", "with_signal", "Simulation", "simulate"]


def falsification_scenario(scenario: Scenario, *, bound: float, deadline: float,
                           augmentation: bool | None = None) -> Scenario:
    """The scenario a search flies: the admissible set, ``max_time = deadline``, the augmentation switch.

    Parameters
    ----------
    scenario : Scenario
        With ``[navigation]``.
    bound : float
        ``|d_i| <= bound`` (as ``--bound``).
    deadline : float
        T (as ``--max-time``).
    augmentation : bool, optional
        Override ``[planner] augmentation`` (None keeps the scenario's).

    Raises
    ------
    ParameterError
        A scenario without ``[navigation]``, a bad bound or deadline.
    """
    if scenario.navigation is None:
        raise ParameterError(f"scenario {scenario.name}: falsify needs the [navigation] table")
    sc = with_disturbance(scenario, None, bound)
    return with_navigation_overrides(sc, max_time=deadline, augmentation=augmentation)


def with_signal(scenario: Scenario, signal: ReplaySignal, file: str = "") -> Scenario:
    """The scenario with the replay disturbance ``signal`` (what ``--disturbance FILE`` loads)."""
    return dataclasses.replace(scenario, disturbance=dataclasses.replace(scenario.disturbance, kind="replay",
                                                                         file=file, replay=signal))


@dataclass
class Simulation:
    """One simulated candidate: its robustness and the navigation's own verdict."""

    robustness: Robustness
    summary: dict
    wall: float


def simulate(scenario: Scenario, seed: int, signal: ReplaySignal, deadline: float) -> Simulation:
    """Fly ``signal`` through the whole closed loop and monitor the specification on ``[0, deadline]``.

    Parameters
    ----------
    scenario : Scenario
        Prepared by :func:`falsification_scenario`.
    seed : int
        The navigation's seed.
    signal : ReplaySignal
        The candidate disturbance.
    deadline : float
        T.

    Returns
    -------
    Simulation
    """
    t0 = time.perf_counter()
    res = navigate(with_signal(scenario, signal), seed, record=True)
    trace = Trace.from_history(res.history, scenario.navigation.dt, deadline)
    rob = robustness(trace, deadline)
    s = res.summary()
    summary = {k: s[k] for k in ("reached_goal", "time_to_goal", "collisions", "collision_steps", "min_clearance",
                                 "max_kinodynamic_distance", "augmentation_radius", "replans", "status", "failure",
                                 "sim_time")}
    return Simulation(rob, summary, time.perf_counter() - t0)
