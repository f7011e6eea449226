"""No Zeno behaviour: the smallest inter-event time against an analytic lower bound.

For a relative threshold ``||e|| <= sigma ||x||`` and ``x' = A_c x - BK e`` with
``A_c = A - BK + FL``, the ratio ``phi = ||e||/||x||`` obeys ``phi' <= a + (a + b) phi + b phi^2``
with ``a = sup ||A_c||``, ``b = sup ||BK||`` (Tabuada 2007), so an event cannot come sooner than
``tau = int_0^sigma dphi / (a + (a + b) phi + b phi^2)``. The bound of (47) is at least
``sigma^2 = ((1 - beta^2) lmin(M) - gamma^2 sup||L*||^2) / (lmax(R) sup L(t)^2)`` times ||x||^2
(dropping its non-negative u term). Checked on the model-based loop, and reported for the paper's
learner on the same game.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for
from proofs_checks.intermittent import run_intermittent

ID = "zeno"
REFERENCE = "Section VI-A (Zeno behaviour [51]), Theorem 2"
CLAIM = "the inter-event times are bounded away from zero (no Zeno behaviour)"


def tau_lower_bound(sol, beta: float) -> tuple[float, float]:
    """(tau, sigma) of the module docstring."""
    p = sol.problem
    t = sol.t
    K = sol.K_at(t)
    Lg = sol.L_at(t)
    a = max(np.linalg.norm(p.A - p.B @ K[i] + p.F @ Lg[i], 2) for i in range(len(t)))
    b = max(np.linalg.norm(p.B @ K[i], 2) for i in range(len(t)))
    lM = np.linalg.eigvalsh(p.M)[0]
    lmaxR = np.linalg.eigvalsh(p.R)[-1]
    Lsup = max(np.linalg.norm(K[i], 2) for i in range(len(t)))
    Lstar = max(np.linalg.norm(Lg[i], 2) for i in range(len(t)))
    s2 = ((1 - beta**2) * lM - p.gamma**2 * Lstar**2) / (lmaxR * Lsup**2)
    if s2 <= 0:
        return 0.0, 0.0
    sigma = float(np.sqrt(s2))
    tau = quad(lambda ph: 1.0 / (a + (a + b) * ph + b * ph * ph), 0.0, sigma)[0]
    return float(tau), sigma


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0, dt: float = 1e-3) -> CheckResult:
    """Run the check."""
    from rrtqx.sim.game import run_game

    sc, sol = truth_for(scenario_name)
    beta = sc.trigger.beta
    tau, sigma = tau_lower_bound(sol, beta)
    r = run_intermittent(sol, sc.game.x0 - sc.game.x_r, beta, dt=dt)
    iet = np.diff(r["events"])
    if iet.size == 0:
        return CheckResult.evaluated_nothing(ID, REFERENCE, CLAIM, "the model-based intermittent loop had no event")
    measured = float(iet.min()) if iet.size else float("inf")
    run = run_game(sc, "paper", 1, seed=seed)
    paper_min = run.min_inter_event_time[0]
    if tau > 0:
        verdict = "PASS" if measured >= tau - dt else "FAIL"
    else:
        # no positive analytic bound: (47) can be non-positive along L*'s direction when u_d is small
        verdict = "WARN" if measured > dt else "FAIL"
    return CheckResult(ID, REFERENCE, CLAIM,
                       measured={"model_based_min_inter_event_time": measured, "paper_learner_min_inter_event_time": paper_min,
                                 "paper_learner_events": run.events[0]},
                       threshold={"tau_lower_bound": tau, "sigma": sigma}, verdict=verdict,
                       evidence=(f"model-based intermittent loop: smallest inter-event time {measured:.4g} s against the "
                                 f"analytic bound {tau:.4g} s (sigma = {sigma:.4g}; 0 means the bound of (47) without its u term is "
                                 f"not positive, since gamma^2 ||L*||^2 > (1 - beta^2) lmin(M)); the paper's learner on the same game: "
                                 f"{run.events[0]} events, smallest inter-event time {paper_min} s"))
