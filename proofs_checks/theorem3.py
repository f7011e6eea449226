"""Theorem 3: the Lyapunov function (48) along learning, with the constants of (42)-(43).

``L = V*(x; t) + V*(xhat; t) + 1/2 |W_c~|^2 + 1/2 tr(W_a~'W_a~) + 1/2 tr(W_d~'W_d~)`` with the weight
errors against the truth at each t (the critic's against the weights of Qbar*(t) of (20), the
actors' against -K*(t)' and L*(t)'). Measured along the paper's learner on the game: the largest
increase of L over the run, relative to L(0), and whether (42)-(43) hold.
"""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for
from rrtqx.learning.basis import QuadraticFeatures
from rrtqx_verify.checks.compare import true_kernel
from rrtqx_verify.truth.conditions import check_conditions

ID = "theorem3"
REFERENCE = "Theorem 3, (42), (43), (48)"
CLAIM = "with (41)-(43), the Lyapunov function (48) does not increase along the learning closed loop"


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """Run the check."""
    from rrtqx.sim.game import run_game

    sc, sol = truth_for(scenario_name)
    p = sol.problem
    run = run_game(sc, "paper", 1, seed=seed)
    t = run.t_w
    if run.status != "ok" or t.size < 2:
        return CheckResult.evaluated_nothing(ID, REFERENCE, CLAIM, run.failure or "no weight history was recorded")
    qf = QuadraticFeatures(p.n + p.m + p.q)
    Wc_star = qf.kernel_to_weights(true_kernel(sol, t))
    Wc = run.Wc.reshape(len(t), -1)
    idx = np.clip(np.round(t / (run.t[1] - run.t[0])).astype(int), 0, len(run.x) - 1)
    x = run.x[idx]
    P = sol.P_at(t)
    V = 0.5 * np.einsum("si,sij,sj->s", x, P, x)
    Ka = run.K_actor - sol.K_at(t)
    La = run.L_actor - sol.L_at(t)
    Lyap = V + V + 0.5 * np.sum((Wc_star - Wc) ** 2, axis=1) + 0.5 * np.sum(Ka**2, axis=(1, 2)) + 0.5 * np.sum(La**2, axis=(1, 2))
    rise = float(np.max(Lyap[1:] - np.minimum.accumulate(Lyap)[:-1]))  # largest rise above the running minimum
    rel = rise / max(Lyap[0], 1e-300)
    conds = {c.id: c.holds for c in check_conditions(sc) if c.id.startswith(("eq42", "eq43"))}
    # L1 bounds the actor's error ||W_a~' mu(t)|| (proof of Theorem 3): check it against the learned actor
    actor_err = float(max(np.linalg.norm(Ka[i], 2) for i in range(len(t))))
    L1 = sc.trigger.L1
    ok = rel <= 1e-6
    return CheckResult(ID, REFERENCE, CLAIM, measured={"max_rise_over_L0": rel, "L0": float(Lyap[0]), "L_T": float(Lyap[-1]),
                                                       "conditions_42_43": conds,
                                                       "max_t ||W_a~' mu||": actor_err, "L1": L1},
                       threshold=0.0, verdict="PASS" if ok else "FAIL",
                       evidence=(f"along the paper's learner on {sc.name}: L rises by up to {rel:.3g} L(0) above its running "
                                 f"minimum (L(0) = {Lyap[0]:.4g}, L(T) = {Lyap[-1]:.4g}); (42)-(43) hold: {all(conds.values())}; "
                                 f"the learned actor's error max_t ||W_a~' mu|| = {actor_err:.3g} against L1 = {L1:g} "
                                 f"({'within' if actor_err <= L1 else 'ABOVE'} the Lipschitz bound the proof assumes)"))
