"""Report section ``proofs``: the numerical checks of the paper's lemmas and theorems (:mod:`proofs_checks`)."""

from __future__ import annotations

import time

from rrtqx_verify.report.model import Check, Context, Report, cell

__all__ = ["run", "markdown"]


def run(rep: Report, ctx: Context) -> None:
    """Every registered numerical check of a lemma, theorem or remark; the toolbox kind gates."""
    from proofs_checks.registry import run_all

    t0 = time.perf_counter()
    results, timing = run_all(seed=ctx.seed)
    rep.timing["proofs"] = time.perf_counter() - t0
    rep.sections["proofs"] = [r.as_dict() for r in results]
    for r in results:  # the proofs checks whose FAIL can only mean our code is wrong gate with the toolbox
        if r.kind == "toolbox":
            rep.checks.append(Check(id=f"proofs.{r.id}", reference=r.reference, claim=r.claim, measured=r.measured,
                                    threshold=r.threshold, verdict=r.verdict, evidence=r.evidence))


def markdown(data: list) -> list[str]:
    """One row per proofs check, with its kind."""
    L = ["## Numerical checks of the paper's lemmas and theorems"]
    L.append("")
    L.append("Each row says its kind: a *finding* FAIL is the claim as printed not holding (it does not gate); a "
             "*toolbox* row can only fail when our code is wrong, and it is listed among the toolbox checks above.")
    L.append("")
    L.append("| id | reference | verdict | kind | evidence |")
    L.append("|---|---|---|---|---|")
    for r in data:
        L.append(f"| `{r['id']}` | {cell(r['reference'])} | **{r['verdict']}** | {r['kind']} | {cell(r['evidence'])} |")
    L.append("")
    return L
