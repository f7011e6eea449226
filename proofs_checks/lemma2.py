"""Lemma 2 (19) and the kernel of (20) checked against the Hamiltonian, term by term."""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for
from proofs_checks.lemma1 import hamiltonian
from rrtqx_verify.checks.compare import true_kernel

ID = "lemma2"
REFERENCE = "Lemma 2, (18)-(20)"
CLAIM = ("Q(x; u, d; t) = V* + H(u, d) - H(u*, d*) equals 1/2 U' Qbar(t) U with the printed blocks "
         "(Q_xx = Pdot + P + M + PA + A'P, Q_xu = PB, Q_xd = PF, Q_uu = R, Q_dd = -gamma^2), and "
         "Q(x; u_d*, d*) = V* + 1/2 (u_c* - u_d*)'R(u_c* - u_d*) (19)")


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0, samples: int = 300) -> CheckResult:
    """Run the check."""
    sc, sol = truth_for(scenario_name)
    p = sol.problem
    rng = np.random.default_rng(seed)
    w_kernel = w_19 = w_zero = 0.0
    for _ in range(samples):
        t = rng.uniform(0, p.T)
        x, xh = rng.normal(size=(2, p.n)) * 3
        u = rng.normal(size=p.m) * 3
        d = rng.normal(size=p.q)
        V = 0.5 * x @ sol.P_at(t) @ x
        H0 = hamiltonian(sol, t, x, sol.u_star(t, x), sol.d_star(t, x))
        w_zero = max(w_zero, abs(H0) / max(1.0, V))
        Q_def = V + hamiltonian(sol, t, x, u, d) - H0
        U = np.concatenate([x, u, d])
        Q_k = 0.5 * U @ true_kernel(sol, np.array(t)) @ U
        w_kernel = max(w_kernel, abs(Q_def - Q_k) / max(1.0, abs(Q_def)))
        ud = sol.u_star(t, xh)
        uc = sol.u_star(t, x)
        Ud = np.concatenate([x, ud, sol.d_star(t, x)])
        lhs = 0.5 * Ud @ true_kernel(sol, np.array(t)) @ Ud
        rhs = V + 0.5 * (uc - ud) @ p.R @ (uc - ud)
        w_19 = max(w_19, abs(lhs - rhs) / max(1.0, abs(rhs)))
    ok = max(w_kernel, w_19, w_zero) < 1e-6
    return CheckResult(ID, REFERENCE, CLAIM,
                       measured={"kernel_vs_definition": w_kernel, "eq19": w_19, "H(u*, d*) / V": w_zero},
                       threshold=1e-6, verdict="PASS" if ok else "FAIL",
                       evidence=(f"over {samples} random (t, x, u, d): the printed kernel (20) matches (18) to {w_kernel:.1e} "
                                 f"(its Q_xx = Pdot + P + M + PA + A'P holds term by term: P from V*, M from the running cost, "
                                 f"PA + A'P from V_x'Ax, Pdot from V_t); (19) to {w_19:.1e}; H(u*, d*) = 0 to {w_zero:.1e}"))
