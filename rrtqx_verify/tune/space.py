"""The design constants ``rrtqx-verify tune`` searches, placed inside the conditions by construction.

Each constant is drawn as a fraction of the bound that the conditions of ``gains``
(:mod:`rrtqx_verify.truth.conditions`) put on it, so a candidate satisfies (42), (43) and Fact 1 before
it is simulated (every candidate is still checked by :func:`~rrtqx_verify.truth.conditions.check_conditions`,
the real code path; the threshold (41) along the saddle-point trajectory depends on beta and is
only checked there). The bounds use the model: this is the verification wing, which may; the
constants it finds are handed to a learner that stays model-free.

========================  =======================================================================
constant                  drawn as
========================  =======================================================================
``beta``                  uniform in [0.05, 0.99]
``L1``                    ``f * beta sqrt(lmin(M) / (2 lmax(R)))`` (the (42) bound), f log-uniform
                          in [0.01, 0.99]
``alpha_d``               ``f * (beta^2 lmin(M) - 2 lmax(R) L1^2) gamma^2`` ((42), eta = 1), f
                          log-uniform in [1e-4, 0.99]
``alpha_a``               ``f * (8 lmax(R) - 2) / (lmax(R) + 2)`` ((43)), f uniform in [0.05, 0.99]
``alpha_c``               consistent learner (which does not use it): ``max(scenario's, 10.1
                          alpha_a)``; the paper's: ``r alpha_a``, r log-uniform in [10, 1000]
``L``                     ``r max_t ||R^-1 B'P(t)||`` (Fact 1), r log-uniform in [1, 10]
``dwell``                 log-uniform in [dt, T / 20]
``bellman_window``        ``k dt``, k in {5, 10, 20, 50} (windows shorter than T)
``time_basis``            consistent: ``hat:N``, N in {25, 50, 100, 200, 400} (N <= T / dt); the
                          paper's: ``constant``, ``legendre:2``, ``legendre:3``
``probe_scale``           consistent only: log-uniform in [1e-3, 1]
========================  =======================================================================

Every constant is rounded to four significant digits before it is simulated, so the TOML that is
printed is exactly what was measured.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from rrtqx.errors import ParameterError
from rrtqx.learning.trigger import default_dwell
from rrtqx.scenario import Scenario
from rrtqx_verify.truth.conditions import ALPHA_RATIO, ConditionTruth

__all__ = ["LEARNERS", "SearchSpace", "round_sig", "with_constants", "scenario_constants"]

LEARNERS = ("consistent", "paper")
#: the keys of [learning] and [trigger] a candidate sets
LEARNING_KEYS = ("alpha_c", "alpha_a", "alpha_d", "bellman_window", "time_basis", "probe_scale", "learner")
TRIGGER_KEYS = ("beta", "L", "L1", "upper_bar", "dwell")


def round_sig(v: float, digits: int = 4) -> float:
    """``v`` rounded to ``digits`` significant digits (0 stays 0)."""
    if v == 0 or not math.isfinite(v):
        return float(v)
    return float(f"{v:.{digits - 1}e}")


@dataclass(frozen=True)
class SearchSpace:
    """The box of :mod:`rrtqx_verify.tune.space` for one scenario and learner.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[game]``, ``[learning]``, ``[trigger]``.
    truth : ConditionTruth
        The model-side quantities of the conditions (:func:`~rrtqx_verify.truth.conditions.condition_truth`).
    learner : {"consistent", "paper"}
    """

    scenario: Scenario
    truth: ConditionTruth
    learner: str

    def __post_init__(self) -> None:
        if self.learner not in LEARNERS:
            raise ParameterError(f"--learner: expected one of {', '.join(LEARNERS)}; found {self.learner!r}")
        if self.truth.K_norm is None:
            raise ParameterError(f"scenario {self.scenario.name}: gamma = {self.truth.gamma:g} admits no saddle point "
                                 f"on [0, T], so Fact 1 bounds no L and there is nothing to tune")

    @property
    def dt(self) -> float:
        return self.scenario.game.dt

    @property
    def T(self) -> float:
        return self.scenario.problem.T

    def windows(self) -> list[int]:
        """Bellman windows in steps of dt (shorter than the horizon)."""
        return [k for k in (5, 10, 20, 50) if k * self.dt < self.T] or [1]

    def hat_intervals(self) -> list[int]:
        """Hat intervals of the consistent learner's actors (at most one per step)."""
        steps = max(1, int(round(self.T / self.dt)))
        return [n for n in (25, 50, 100, 200, 400) if n <= steps] or [steps]

    def sample(self, trial) -> dict[str, Any]:
        """Draw one candidate's constants from an Optuna trial (rounded; see the module docstring)."""
        tt = self.truth
        beta = trial.suggest_float("beta", 0.05, 0.99)
        l1_cap = beta * math.sqrt(tt.lmin_M / (2.0 * tt.lmax_R))
        L1 = trial.suggest_float("L1_fraction", 0.01, 0.99, log=True) * l1_cap
        d_cap = (beta**2 * tt.lmin_M - 2.0 * tt.lmax_R * L1**2) * tt.gamma**2
        alpha_d = trial.suggest_float("alpha_d_fraction", 1e-4, 0.99, log=True) * d_cap
        a_cap = (8.0 * tt.lmax_R - 2.0) / (tt.lmax_R + 2.0)
        alpha_a = trial.suggest_float("alpha_a_fraction", 0.05, 0.99) * a_cap
        L = trial.suggest_float("L_over_K", 1.0, 10.0, log=True) * tt.K_norm * 1.0001
        dwell = trial.suggest_float("dwell", self.dt, self.T / 20.0, log=True)
        window = trial.suggest_categorical("bellman_window_steps", self.windows()) * self.dt
        c: dict[str, Any] = {"beta": beta, "L1": L1, "alpha_d": alpha_d, "alpha_a": alpha_a, "L": L, "dwell": dwell,
                             "bellman_window": window}
        if self.learner == "consistent":
            c["alpha_c"] = max(float(self.scenario.learning.alpha_c), 1.01 * ALPHA_RATIO * alpha_a)
            c["time_basis"] = f"hat:{trial.suggest_categorical('hat_intervals', self.hat_intervals())}"
            c["probe_scale"] = trial.suggest_float("probe_scale", 1e-3, 1.0, log=True)
        else:
            c["alpha_c"] = trial.suggest_float("alpha_c_over_alpha_a", 1.01 * ALPHA_RATIO, 1000.0, log=True) * alpha_a
            c["time_basis"] = trial.suggest_categorical("time_basis", ["constant", "legendre:2", "legendre:3"])
        return _rounded(c)


def _rounded(c: dict[str, Any]) -> dict[str, Any]:
    """Round to four digits, rounding the capped constants down so they stay inside their bounds."""
    out = {}
    for k, v in c.items():
        if not isinstance(v, float):
            out[k] = v
            continue
        r = round_sig(v)
        if k in ("beta", "L1", "alpha_d", "alpha_a") and r > v:
            r = round_sig(v * (1 - 1e-3))
        if k in ("L", "alpha_c") and r < v:
            r = round_sig(v * (1 + 1e-3))
        out[k] = r
    return out


def scenario_constants(scenario: Scenario, learner: str) -> dict[str, Any]:
    """The scenario's own constants (the defaults a tuned point is compared with)."""
    lr, tr = scenario.learning, scenario.trigger
    return {"alpha_c": lr.alpha_c, "alpha_a": lr.alpha_a, "alpha_d": lr.alpha_d, "bellman_window": lr.bellman_window,
            "time_basis": lr.time_basis, "probe_scale": lr.probe_scale, "beta": tr.beta, "L": tr.L, "L1": tr.L1,
            "dwell": _effective_dwell(scenario, learner), "learner": learner}


def _effective_dwell(scenario: Scenario, learner: str) -> float:
    """The scenario's dwell, or the learner's default when it sets none (8 samples for the consistent learner,
    0 for the paper's: :func:`rrtqx.learning.trigger.default_dwell`), at the step the learner samples: the
    game's, or the navigation's in a scenario without a game.

    Raises
    ------
    ParameterError
        A consistent learner's default dwell in a scenario with neither a game nor a navigation.
    """
    dwell = scenario.trigger.dwell
    if dwell is not None or learner != "consistent":
        return float(dwell or 0.0)
    step = scenario.game if scenario.game is not None else scenario.navigation
    if step is None:
        raise ParameterError(f"{scenario.name}: the learner's default dwell needs the sampling step of a [game] or "
                             f"a [navigation]")
    return default_dwell(None, step.dt)


def with_constants(scenario: Scenario, constants: dict[str, Any], learner: str) -> Scenario:
    """The scenario with a candidate's constants in its ``[learning]`` and ``[trigger]`` tables."""
    lr = dataclasses.replace(scenario.learning, learner=learner,
                             **{k: v for k, v in constants.items() if k in LEARNING_KEYS and k != "learner"})
    tr = dataclasses.replace(scenario.trigger, **{k: v for k, v in constants.items() if k in TRIGGER_KEYS})
    return dataclasses.replace(scenario, learning=lr, trigger=tr)
