"""The registry of the proofs checks: id, paper reference, function, what it claims."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from proofs_checks import fact1, fixedpoint, lemma1, lemma2, remark2, remark5, theorem1, theorem2, theorem3, zeno
from proofs_checks.common import CheckResult

__all__ = ["Entry", "REGISTRY", "run_all"]


@dataclass(frozen=True)
class Entry:
    """One registered check."""

    id: str
    reference: str
    claim: str
    func: Callable[..., CheckResult]


REGISTRY: tuple[Entry, ...] = (
    Entry(theorem1.ID, theorem1.REFERENCE, theorem1.CLAIM, theorem1.check),
    Entry(fact1.ID, fact1.REFERENCE, fact1.CLAIM, fact1.check),
    Entry(lemma1.ID, lemma1.REFERENCE, lemma1.CLAIM, lemma1.check),
    Entry(lemma2.ID, lemma2.REFERENCE, lemma2.CLAIM, lemma2.check),
    Entry(theorem2.ID, theorem2.REFERENCE, theorem2.CLAIM, theorem2.check),
    Entry(zeno.ID, zeno.REFERENCE, zeno.CLAIM, zeno.check),
    Entry(theorem3.ID, theorem3.REFERENCE, theorem3.CLAIM, theorem3.check),
    Entry(remark2.ID, remark2.REFERENCE, remark2.CLAIM, remark2.check),
    Entry(remark5.ID, remark5.REFERENCE, remark5.CLAIM, remark5.check),
    Entry("fixedpoint.critic", "(35)", "the critic law (35) holds the truth as its fixed point", fixedpoint.check_critic),
    Entry("fixedpoint.control_actor", "(36)", "the control actor law (36) holds the truth as its fixed point",
          fixedpoint.check_control_actor),
    Entry("fixedpoint.disturbance_actor", "(37)", "the disturbance actor law (37) holds the truth as its fixed point",
          fixedpoint.check_disturbance_actor),
)


def run_all(scenario_name: str | None = None, seed: int = 0) -> tuple[list[CheckResult], dict[str, float]]:
    """Run every registered check; returns the results and the wall time of each.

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
        out.append(e.func(**kw))
        timing[e.id] = time.perf_counter() - t0
    return out, timing
