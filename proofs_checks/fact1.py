"""Fact 1: ||u_c* - u_d*|| <= ||R^-1 B' P(t)|| ||e|| <= L ||e|| with the printed L."""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for

ID = "fact1"
REFERENCE = "Fact 1"
CLAIM = "L(t) >= ||R^-1 B' P(t)|| over [0, T] for the printed L"


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """Run the check."""
    sc, sol = truth_for(scenario_name)
    Kn = np.array([np.linalg.norm(sol.K_at(t), 2) for t in sol.t])
    L = sc.trigger.L
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(200):  # the inequality itself on random x, xhat, t
        t = rng.uniform(0, sol.problem.T)
        x, xh = rng.normal(size=(2, sol.problem.n))
        lhs = np.linalg.norm(sol.u_star(t, x) - sol.u_star(t, xh))
        worst = max(worst, lhs / (np.linalg.norm(sol.K_at(t), 2) * np.linalg.norm(x - xh)))
    ok = Kn.max() <= L and worst <= 1 + 1e-12
    return CheckResult(ID, REFERENCE, CLAIM, measured=float(Kn.max()), threshold=L, verdict="PASS" if ok else "FAIL",
                       evidence=f"max_t ||R^-1 B'P(t)||_2 = {Kn.max():.6g} against L = {L:g}; the Lipschitz ratio over 200 "
                                f"random (x, xhat, t) is at most {worst:.12f}")
