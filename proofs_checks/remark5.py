"""Remark 5: the replay buffer's rank and the positive definiteness of Lambda.

Remark 5 says recording stops once ``rank([omega_1 ... omega_Nk]) >= n + m + q`` and that Lambda is then
positive definite. Lambda is a sum of Nk rank-one matrices of size p = (n+m+q)(n+m+q+1)/2, so it is
positive definite only when the rank reaches p. Measured on the paper's learner.
"""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult
from rrtqx.scenario import load_scenario

ID = "remark5"
REFERENCE = "Remark 5, Algorithm 4, (39)"
CLAIM = "once rank([omega_1..omega_Nk]) >= n + m + q, Lambda is positive definite (relaxed PE)"


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """Run the check."""
    from rrtqx.sim.game import run_game

    sc = load_scenario(scenario_name)
    run = run_game(sc, "paper", 1, seed=seed)
    lrn = run.learner_obj
    nb = int(lrn.buf_count[0])
    if nb == 0:
        return CheckResult.evaluated_nothing(ID, REFERENCE, CLAIM, "the replay buffer recorded nothing")
    Om = lrn.buf_omega[0, :nb]
    w = 1.0 / (1.0 + np.einsum("ip,ip->i", Om, Om)) ** 2
    Lam = (Om * w[:, None]).T @ Om
    ev = np.linalg.eigvalsh(Lam)
    p = Lam.shape[0]
    N = lrn.N
    pos_def = bool(ev[0] > 1e-12 * max(ev[-1], 1e-300))
    return CheckResult(ID, REFERENCE, CLAIM,
                       measured={"records": nb, "rank": int(run.buffer_rank), "lambda_min(Lambda)": float(ev[0]),
                                 "dimension p": p},
                       threshold={"rank needed for Lambda > 0": p, "rank at which recording stops": N},
                       verdict="PASS" if pos_def else "FAIL",
                       evidence=(f"recording stopped after {nb} records at rank {run.buffer_rank} = n + m + q = {N}; Lambda is "
                                 f"{p}x{p} with rank {int(np.sum(ev > 1e-12 * ev[-1]))}, so it is "
                                 f"{'positive definite' if pos_def else 'singular (lambda_min = %.2e)' % ev[0]}: "
                                 f"the relaxed PE condition needs rank {p}, not n + m + q"))
