"""Each update law holding the ground truth as its fixed point: critic (35), control actor (36), disturbance actor (37).

Through the paper learner's own compiled kernel with the truth loaded as its weights
(:mod:`proofs_checks.laws`): the actor laws must leave the truth where it is (toolbox checks);
the critic law moves it (a finding about the printed (35)).
"""

from __future__ import annotations

from proofs_checks.common import DEFAULT_GAME, CheckResult
from proofs_checks.laws import check_actor_fixed_points, check_critic_fixed_point

__all__ = ["check_critic", "check_control_actor", "check_disturbance_actor"]


def check_critic(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """The critic law (35) at the truth (a finding: it does not hold it)."""
    return check_critic_fixed_point(scenario_name, seed)


def check_control_actor(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """The control actor law (36) at the truth."""
    return check_actor_fixed_points(scenario_name, seed)[0]


def check_disturbance_actor(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """The disturbance actor law (37) at the truth."""
    return check_actor_fixed_points(scenario_name, seed)[1]
