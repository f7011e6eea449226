"""The registry of the proofs checks: id, paper reference, function, what it claims."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from proofs_checks import (fact1, fixedpoint, laws, lemma1, lemma2, remark2, remark5, theorem1, theorem2, theorem3,
                           truth, zeno)
from proofs_checks.common import CheckResult
from rrtqx._timelimit import time_limit

__all__ = ["Entry", "REGISTRY", "run_all"]


@dataclass(frozen=True)
class Entry:
    """One registered check: its ``kind`` says whether a FAIL is our bug (toolbox) or the paper's (finding)."""

    id: str
    reference: str
    claim: str
    func: Callable[..., CheckResult]
    kind: str
    why: str


_T, _F = "toolbox", "finding"

REGISTRY: tuple[Entry, ...] = (
    Entry("truth.closed_form", "(11)", "every backend integrates (11) to its closed form on scalar games",
          truth.check_closed_form, _T, "the truth against closed forms written independently"),
    Entry("truth.care_limit", "(11), T -> infinity", "P(0) tends to the algebraic game Riccati solution",
          truth.check_care_limit, _T, "the truth against scipy's CARE solver"),
    Entry("truth.gamma_T", "(11), Theorem 1", "gamma_T is where (11) stops escaping", truth.check_gamma_T, _T,
          "gamma_T against an independent integration of (11)"),
    Entry(theorem1.ID, theorem1.REFERENCE, theorem1.CLAIM, theorem1.check, _T,
          "the saddle inequalities and 1/2 x0'P(0)x0 hold for any correct ground truth"),
    Entry("theorem1.printed_value", theorem1.REFERENCE, "the saddle value is x0' P(0) x0 as printed",
          theorem1.check_printed_value, _F, "the printed value against the simulated one"),
    Entry(fact1.ID, fact1.REFERENCE, fact1.CLAIM, fact1.check, _F, "the printed constant L against the truth"),
    Entry(lemma1.ID, lemma1.REFERENCE, lemma1.CLAIM, lemma1.check, _T, "an identity of (9), (15) and the truth"),
    Entry(lemma2.ID, lemma2.REFERENCE, lemma2.CLAIM, lemma2.check, _T, "the kernel (20) against its definition (18)"),
    Entry(theorem2.ID, theorem2.REFERENCE, theorem2.CLAIM, theorem2.check, _F, "the theorem's decrease claim"),
    Entry(zeno.ID, zeno.REFERENCE, zeno.CLAIM, zeno.check, _F, "a claim of Section VI-A"),
    Entry(theorem3.ID, theorem3.REFERENCE, theorem3.CLAIM, theorem3.check, _F, "the theorem's Lyapunov claim along its learner"),
    Entry(remark2.ID, remark2.REFERENCE, remark2.CLAIM, remark2.check, _F, "a claim of the paper"),
    Entry(remark5.ID, remark5.REFERENCE, remark5.CLAIM, remark5.check, _F, "the paper's relaxed-PE condition"),
    Entry("laws.paper", "(2), (35)-(37), (41)", "one sample of the paper's kernel gives what the printed laws give",
          laws.check_paper_step, _T, "the real kernel against the laws recomputed independently"),
    Entry("laws.consistent", "rrtqx.learning.hamiltonian", "the consistent learner's buffer and its fixed point",
          laws.check_consistent_buffer, _T, "the real kernel against windowed sums; the true map as the fixed point"),
    Entry("fixedpoint.critic", "(35)", "the critic law (35) holds the truth as its fixed point", fixedpoint.check_critic,
          _F, "the printed critic law moves the truth"),
    Entry("fixedpoint.control_actor", "(36)", "the control actor law (36) holds the truth as its fixed point",
          fixedpoint.check_control_actor, _T, "the printed law holds the truth; a residual is our implementation's"),
    Entry("fixedpoint.disturbance_actor", "(37)", "the disturbance actor law (37) holds the truth as its fixed point",
          fixedpoint.check_disturbance_actor, _T, "the printed law holds the truth; a residual is our implementation's"),
)


#: Seconds a single check may run before it counts as hung (a FAIL with the timeout as evidence).
CHECK_TIME_LIMIT = 300


def _time_limit(seconds: float):
    return time_limit(seconds, "the check")


def run_all(scenario_name: str | None = None, seed: int = 0) -> tuple[list[CheckResult], dict[str, float]]:
    """Run every registered check; returns the results and the wall time of each.

    A check that raises, or runs longer than ``CHECK_TIME_LIMIT`` seconds, becomes a toolbox FAIL
    with the exception as its evidence.

    Parameters
    ----------
    scenario_name : str, optional
        The game to check on (default: each check's own, ``paper-vi-b-game``).
    seed : int
        Seed of the random samples.
    """
    out, timing = [], {}
    for e in REGISTRY:
        t0 = time.perf_counter()
        kw = {"seed": seed}
        if scenario_name is not None:
            kw["scenario_name"] = scenario_name
        try:
            with _time_limit(CHECK_TIME_LIMIT):
                r = e.func(**kw)
            r.kind = e.kind
        except Exception as exc:  # noqa: BLE001 - a crash (or a hang) is that check's FAIL, never the report's end
            r = CheckResult.crashed(e.id, e.reference, e.claim, exc)
        out.append(r)
        timing[e.id] = time.perf_counter() - t0
    return out, timing
