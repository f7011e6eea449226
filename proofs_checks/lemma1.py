"""Lemma 1: H(x; u_d*, d*) = 1/2 (u_c* - u_d*)' R (u_c* - u_d*)  (17), and the bound (16)."""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for

ID = "lemma1"
REFERENCE = "Lemma 1, (15)-(17)"
CLAIM = "the intermittent Hamiltonian equals 1/2 (u_c* - u_d*)'R(u_c* - u_d*) and is below lmax(R)/2 L^2 ||e||^2"


def hamiltonian(sol, t, x, u, d):
    """(15) with the true V* = 1/2 x'P(t)x."""
    p = sol.problem
    P, Pd = sol.P_at(t), sol.Pdot_at(t)
    return (0.5 * (x @ p.M @ x + u @ p.R @ u - p.gamma**2 * d @ d) + (P @ x) @ (p.A @ x + p.B @ u + p.F @ d)
            + 0.5 * x @ Pd @ x)


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0, samples: int = 500) -> CheckResult:
    """Run the check."""
    sc, sol = truth_for(scenario_name)
    p = sol.problem
    rng = np.random.default_rng(seed)
    worst_id = worst_bound = 0.0
    for _ in range(samples):
        t = rng.uniform(0, p.T)
        x, xh = rng.normal(size=(2, p.n)) * 3
        uc, ud = sol.u_star(t, x), sol.u_star(t, xh)
        H = hamiltonian(sol, t, x, ud, sol.d_star(t, x))
        rhs = 0.5 * (uc - ud) @ p.R @ (uc - ud)
        worst_id = max(worst_id, abs(H - rhs) / max(1.0, abs(rhs)))
        Lt = np.linalg.norm(sol.K_at(t), 2)
        bound = 0.5 * np.linalg.eigvalsh(p.R)[-1] * Lt**2 * np.sum((x - xh) ** 2)
        worst_bound = max(worst_bound, abs(H) / bound)
    ok = worst_id < 1e-6 and worst_bound <= 1 + 1e-9
    return CheckResult(ID, REFERENCE, CLAIM, measured={"identity_rel_err": worst_id, "max |H| / bound": worst_bound},
                       threshold={"identity_rel_err": 1e-6, "max |H| / bound": 1.0}, verdict="PASS" if ok else "FAIL",
                       evidence=f"over {samples} random (t, x, xhat): (17) holds to {worst_id:.1e}; |H| / bound (16) <= {worst_bound:.4f}")
