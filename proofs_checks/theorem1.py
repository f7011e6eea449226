"""Theorem 1: the saddle point J(u*, d) <= J(u*, d*) <= J(u, d*) and the saddle value.

Sampled perturbations: u = u* + delta_u(t) (d = d*) and d = d* + delta_d(t) (u = u*), with
delta a sum of random sinusoids. The value: (10) and the cost (3) give 1/2 x0' P(0) x0; Theorem 1
prints x0' P(0) x0. The check says which one the simulated J(u*, d*) equals.
"""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, simulate_policy, truth_for

ID = "theorem1"
REFERENCE = "Theorem 1, (10), (12), (13)"
CLAIM = "(u*, d*) of (12)-(13) is a saddle point of (3) with value x0' P(0) x0"


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0, samples: int = 8) -> CheckResult:
    """Run the check (see the module docstring)."""
    sc, sol = truth_for(scenario_name)
    p = sol.problem
    x0 = sc.game.x0 - sc.game.x_r
    rng = np.random.default_rng(seed)
    us = lambda t, x: sol.u_star(t, x)  # noqa: E731
    ds = lambda t, x: sol.d_star(t, x)  # noqa: E731
    _, _, J_star = simulate_policy(sol, x0, us, ds)
    half = 0.5 * x0 @ sol.P0 @ x0
    worst_lo = worst_hi = np.inf
    for _ in range(samples):
        w = rng.uniform(0.3, 3.0, size=3)
        a_u = rng.normal(size=(p.m, 3)) * 0.5
        a_d = rng.normal(size=(p.q, 3)) * 0.5
        du = lambda t, x, a=a_u, w=w: a @ np.sin(w * t)  # noqa: E731
        dd = lambda t, x, a=a_d, w=w: a @ np.sin(w * t)  # noqa: E731
        _, _, J_u = simulate_policy(sol, x0, lambda t, x: us(t, x) + du(t, x), ds)
        _, _, J_d = simulate_policy(sol, x0, us, lambda t, x: ds(t, x) + dd(t, x))
        worst_hi = min(worst_hi, J_u - J_star)   # should be >= 0
        worst_lo = min(worst_lo, J_star - J_d)   # should be >= 0
    rel_half = abs(J_star - half) / abs(J_star)
    rel_full = abs(J_star - 2 * half) / abs(J_star)
    ok = worst_hi >= -1e-7 * J_star and worst_lo >= -1e-7 * J_star and rel_half < 1e-5
    verdict = "PASS" if ok else "FAIL"
    if ok and rel_full > 0.1:
        verdict = "WARN"  # the saddle point holds; the printed value x0'P(0)x0 does not
    return CheckResult(
        ID, REFERENCE, CLAIM, measured={"J_star": J_star, "min J(u,d*) - J*": worst_hi, "min J* - J(u*,d)": worst_lo,
                                        "rel_diff_to_half_x0Px0": rel_half, "rel_diff_to_x0Px0": rel_full},
        threshold="both gaps >= 0; J* = value within 1e-5", verdict=verdict,
        evidence=(f"J(u*, d*) = {J_star:.8g} by simulation; 1/2 x0'P(0)x0 = {half:.8g} (relative difference {rel_half:.1e}); "
                  f"x0'P(0)x0 = {2 * half:.8g} as printed in Theorem 1 is off by a factor 2. Over {samples} perturbations "
                  f"of u, J rises by at least {worst_hi:.3g}; of d, J falls by at least {worst_lo:.3g}."))
