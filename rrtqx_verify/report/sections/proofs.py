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


def _result(r: dict) -> str:
    """A toolbox row's verdict; a finding's as what it says of the paper."""
    if r["kind"] != "finding":
        return r["verdict"]
    return {"PASS": "holds as printed", "FAIL": "does not hold as printed", "WARN": "holds with a caveat"}.get(
        r["verdict"], r["verdict"])


def markdown(data: list) -> list[str]:
    """One row per proofs check, with its kind."""
    L = ["## Numerical checks of the paper's lemmas and theorems"]
    L.append("")
    L.append("Each row says its kind. A *finding* is about the paper: the statement as printed holds, or it does not "
             "(a finding; it does not gate). A *toolbox* row can only fail when our code is wrong: PASS or FAIL, listed "
             "among the toolbox checks above.")
    L.append("")
    L.append("| id | reference | result | kind | evidence |")
    L.append("|---|---|---|---|---|")
    for r in data:
        L.append(f"| `{r['id']}` | {cell(r['reference'])} | **{_result(r)}** | {r['kind']} | {cell(r['evidence'])} |")
    L.append("")
    return L
