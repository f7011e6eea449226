"""Theorem 1: the saddle point J(u*, d) <= J(u*, d*) <= J(u, d*) and the saddle value.

Sampled perturbations: u = u* + delta_u(t) (d = d*) and d = d* + delta_d(t) (u = u*), with
delta a sum of random sinusoids. The value: (10) and the cost (3) give 1/2 x0' P(0) x0; Theorem 1
prints x0' P(0) x0. The check says which one the simulated J(u*, d*) equals.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, simulate_policy, truth_for

ID = "theorem1"
REFERENCE = "Theorem 1, (10), (12), (13)"
CLAIM = "(u*, d*) of (12)-(13) is a saddle point of (3) with value x0' P(0) x0"


@lru_cache(maxsize=8)
def _measure(scenario_name: str, seed: int, samples: int):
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
    return J_star, half, worst_hi, worst_lo, rel_half, rel_full


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0, samples: int = 8) -> CheckResult:
    """The saddle inequalities and the value 1/2 x0'P(0)x0 on the ground truth (a toolbox check)."""
    J_star, half, worst_hi, worst_lo, rel_half, rel_full = _measure(scenario_name, seed, samples)
    ok = worst_hi >= -1e-7 * J_star and worst_lo >= -1e-7 * J_star and rel_half < 1e-5
    return CheckResult(
        ID, REFERENCE, "(u*, d*) of (12)-(13) is a saddle point of (3) with value 1/2 x0' P(0) x0 (the ground truth)",
        measured={"J_star": J_star, "min J(u,d*) - J*": worst_hi, "min J* - J(u*,d)": worst_lo,
                  "rel_diff_to_half_x0Px0": rel_half}, threshold="both gaps >= 0; J* = 1/2 x0'P(0)x0 within 1e-5",
        verdict="PASS" if ok else "FAIL",
        evidence=(f"J(u*, d*) = {J_star:.8g} by simulation; 1/2 x0'P(0)x0 = {half:.8g} (relative difference {rel_half:.1e}); "
                  f"x0'P(0)x0 = {2 * half:.8g} as printed in Theorem 1 is off by a factor 2. Over {samples} perturbations "
                  f"of u, J rises by at least {worst_hi:.3g}; of d, J falls by at least {worst_lo:.3g}."))


def check_printed_value(scenario_name: str = DEFAULT_GAME, seed: int = 0, samples: int = 8) -> CheckResult:
    """Theorem 1 as printed: the saddle value x0'P(0)x0 (a finding about the paper)."""
    J_star, half, _, _, _, rel_full = _measure(scenario_name, seed, samples)
    return CheckResult(
        "theorem1.printed_value", REFERENCE, "the saddle-point value is x0' P(0) x0 (Theorem 1 as printed)",
        measured={"J_star": J_star, "x0'P(0)x0": 2 * half, "rel_diff": rel_full}, threshold=1e-5,
        verdict="PASS" if rel_full < 1e-5 else "FAIL",
        evidence=(f"J(u*, d*) = {J_star:.8g} by simulation against x0'P(0)x0 = {2 * half:.8g}: the printed value is "
                  f"{'right' if rel_full < 1e-5 else 'off by a factor 2 (the cost (3) and (10) carry 1/2)'}"))
