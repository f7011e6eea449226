"""Theorem 2: V* decreases along the intermittent closed loop while the gap condition (47) holds.

Where the right-hand side of (47) is negative (gamma^2 |d*|^2 larger than the rest) the condition cannot
hold even right after an event; those samples are outside the theorem and are excluded (and counted).

(46) with (47) gives dV*/dt <= -1/2 beta^2 lmin(M) ||x||^2. Measured: the largest value of
``(dV*/dt + 1/2 beta^2 lmin(M) |x|^2) / |x|^2`` along the simulated loop (must be <= 0).
"""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for
from proofs_checks.intermittent import run_intermittent

ID = "theorem2"
REFERENCE = "Theorem 2, (45)-(47)"
CLAIM = "dV*/dt <= -1/2 beta^2 lmin(M) ||x||^2 <= 0 along the intermittent loop (14) while (47) holds"


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """Run the check."""
    sc, sol = truth_for(scenario_name)
    beta = sc.trigger.beta
    r = run_intermittent(sol, sc.game.x0 - sc.game.x_r, beta)
    xx = np.einsum("si,si->s", r["x"], r["x"])
    excess = (r["Vdot"] + 0.5 * beta**2 * r["lmin_M"] * xx) / np.maximum(xx, 1e-300)
    h = r["holds"]
    if not h.any() or not np.all(np.isfinite(excess)):
        return CheckResult.evaluated_nothing(ID, REFERENCE, CLAIM, "no sample where (47) holds, or a non-finite V*")
    worst = float(np.max(excess[h]))
    plain = float(np.max(r["Vdot"] / np.maximum(xx, 1e-300)))
    ok = worst <= 1e-6
    return CheckResult(ID, REFERENCE, CLAIM, measured={"max (Vdot + beta^2 lmin(M)|x|^2/2)/|x|^2": worst,
                                                       "max Vdot/|x|^2": plain, "events": int(len(r["events"]) - 1)},
                       threshold=0.0, verdict="PASS" if ok else "FAIL",
                       evidence=(f"{len(r['events']) - 1} events over [0, {sc.problem.T:g}] with beta = {beta:g}; where (47) holds "
                                 f"({100 * h.mean():.1f} % of the samples) the largest normalised excess of dV*/dt over the bound is "
                                 f"{worst:.3g} (dV*/dt/|x|^2 at most {plain:.3g} over the whole run)"))
