"""``rrtqx-verify certify``: the attenuation certificate of a learned gain, beside the saddle-point
policy and zero control, with the two simulations that could break it.

The learner runs the scenario's game (``rrtqx-verify learn``'s code path) and hands over the control
actor's gain table of its last horizon. For that gain, the saddle-point gain ``K*`` and zero control,
:mod:`rrtqx_verify.certify.attenuation` gives: whether the scenario's gamma is certified, the least
certified gamma, and the worst-case cost ``1/2 x0' P_K(0) x0`` beside the saddle value. Two checks:

* **worst case reproduced**: the worst-case disturbance ``d* = gamma^-2 F' P_K x``, applied in a
  simulation of the plant (its own integrator, the cost summed along the trajectory), gives the
  predicted cost to ``WORST_CASE_RTOL``;
* **nothing sampled does worse**: admissible disturbance signals of every family
  (:mod:`rrtqx.sim.disturbance`, at the scenario's bound and at 3 and 10 times it, since the
  certificate holds for every disturbance in L2) never cost more than the predicted worst case.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.scenario import Scenario
from rrtqx.sim.disturbance import Disturbance
from rrtqx_verify.certify.attenuation import (
    GainSchedule,
    certify,
    sampled_costs,
    smallest_certified_gamma,
    worst_case_cost,
)

__all__ = ["certify_policies", "certify_learned", "signal_family", "reproduced", "WORST_CASE_RTOL", "SAMPLES"]

#: Relative agreement asked of the simulated worst case and the certificate's value.
WORST_CASE_RTOL = 1e-4
#: Admissible disturbances simulated against each certificate by default (``rrtqx-verify certify --samples``).
SAMPLES = 24
#: Scales of the sampled disturbances, in units of the scenario's bound.
SAMPLE_SCALES = (1.0, 3.0, 10.0)


def signal_family(scenario: Scenario, samples: int, seed: int) -> list:
    """``samples`` open-loop disturbance signals: every family in turn, at the scales of
    :data:`SAMPLE_SCALES` times the scenario's bound (1 when it has none), each its own draw."""
    q = scenario.problem.q
    bound = scenario.disturbance.admissible or 1.0
    kinds = ("sine", "uniform", "bangbang", "bandlimited")
    rng = np.random.default_rng(seed)
    out = []
    for k in range(samples):
        kind = kinds[k % len(kinds)]
        amp = bound * SAMPLE_SCALES[(k // len(kinds)) % len(SAMPLE_SCALES)]
        d = Disturbance(kind, q, 1, amplitude=amp, frequency=float(rng.uniform(0.2, 3.0)),
                        phase=float(rng.uniform(0, 2 * np.pi)), hold=float(rng.uniform(0.05, 1.0)),
                        rng=np.random.default_rng(rng.integers(2**32)), bandwidth=float(rng.uniform(0.5, 5.0)))
        out.append(lambda t, d=d: d(t)[0])
    return out


def reproduced(simulated: float, predicted: float) -> bool:
    """The simulated worst-case cost is the certificate's ``x0' P(0) x0`` to :data:`WORST_CASE_RTOL` of its size
    (at least 1), the tolerance included."""
    return bool(abs(simulated - predicted) <= WORST_CASE_RTOL * max(1.0, abs(predicted)))


def initial_error(scenario: Scenario) -> np.ndarray:
    """``x0 - x_r``: the state error the game starts from (every certified cost is taken from it)."""
    return np.asarray(scenario.game.x0 - scenario.game.x_r, float)


def certify_policies(scenario: Scenario, policies: dict[str, GainSchedule], samples: int = 24,
                     seed: int = 0) -> dict[str, Any]:
    """The certificate of every policy, with its two checks (see the module docstring)."""
    p = scenario.problem
    x0 = initial_error(scenario)
    signals = signal_family(scenario, samples, seed)
    out: dict[str, Any] = {}
    for name, K in policies.items():
        c = certify(p, K)
        row: dict[str, Any] = {"certified": c.certified, "escape_time": c.escape_time,
                               "smallest_certified_gamma": smallest_certified_gamma(p, K)}
        if c.certified:
            v = c.value(x0)
            sim = worst_case_cost(p, K, c, x0)
            costs = sampled_costs(p, K, p.gamma, x0, signals)
            row.update(worst_case_cost=v, worst_case_simulated=sim,
                       worst_case_reproduced=reproduced(sim, v),
                       sampled=len(costs), sampled_max_cost=float(max(costs)),
                       nothing_sampled_does_worse=bool(max(costs) <= v * (1 + 1e-9) + 1e-12))
        out[name] = row
    return out


def certify_learned(scenario: Scenario, learner: str = "consistent", episodes: int = 4, seed: int = 0,
                    samples: int = SAMPLES) -> dict[str, Any]:
    """Learn the scenario's game, then certify the learned gain beside K* and zero control.

    Returns
    -------
    dict
        ``gamma``, ``saddle_value``, ``policies`` (``learner``, ``saddle_point``, ``zero``: see
        :func:`certify_policies`), ``verdict`` (``holds`` and ``failures``).
    """
    from rrtqx.sim.game import run_game
    from rrtqx_verify.truth.riccati import solve_riccati

    if scenario.game is None or scenario.learning is None or scenario.trigger is None:
        raise ParameterError(f"{scenario.name}: certify needs the [game], [learning] and [trigger] tables")
    if samples < 1:
        raise ParameterError(f"--samples: expected a positive integer; found {samples}")
    p = scenario.problem
    run = run_game(scenario, learner=learner, episodes=episodes, seed=seed)
    grid = np.linspace(0.0, p.T, 401)
    sol = solve_riccati(p, grid)
    policies = {"saddle_point": GainSchedule(grid, np.array([p.R_inv @ p.B.T @ P for P in sol.P])),
                "zero": GainSchedule.constant(np.zeros((p.m, p.n)), p.T)}
    failures = []
    if run.status != "ok" or not run.actor_gains:
        failures.append(f"the {learner} learner gave no gain: {run.failure or 'no horizon finished'}")
    else:
        policies = {"learner": GainSchedule(np.asarray(run.actor_gain_times, float), np.asarray(run.actor_gains[-1])),
                    **policies}
    rows = certify_policies(scenario, policies, samples, seed)
    for name, r in rows.items():
        if r["certified"] and not r["worst_case_reproduced"]:
            failures.append(f"{name}: the simulated worst case costs {r['worst_case_simulated']:.6g}, the "
                            f"certificate says {r['worst_case_cost']:.6g}")
        if r["certified"] and not r["nothing_sampled_does_worse"]:
            failures.append(f"{name}: a sampled disturbance costs {r['sampled_max_cost']:.6g} > the certified "
                            f"worst case {r['worst_case_cost']:.6g}")
    if "learner" in rows and not rows["learner"]["certified"]:
        failures.append(f"the learned gain does not certify gamma = {p.gamma:g}: P_K escapes at t = "
                        f"{rows['learner']['escape_time']:.4g} s")
    return {"scenario": scenario.name, "learner": learner, "episodes": episodes, "seed": seed, "gamma": p.gamma,
            "saddle_value": sol.value(initial_error(scenario)), "policies": rows,
            "verdict": {"holds": not failures, "failures": failures}}
