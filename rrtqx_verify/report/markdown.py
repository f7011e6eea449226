"""``report.md``: the head, the claims and the checks, then each section's part in the order of the
table (:mod:`.registry`)."""

from __future__ import annotations

import re

from rrtqx_verify.report import registry

from rrtqx_verify.report.model import Check, Report, cell, fmt, n_findings

__all__ = ["render_markdown", "render_markdown_guarded"]


_TIMING_REF = re.compile(r"`?timing\.([A-Za-z0-9_.\-]*[A-Za-z0-9_])`?")


def with_timings(text: str, timing: dict) -> str:
    """``text`` with every reference ``timing.KEY`` to a wall-clock figure of this run replaced by its value
    (report.json keeps the reference, so its data stay the same from run to run; report.md shows the number)."""
    def sub(m):
        v = timing.get(m.group(1))
        return m.group(0) if not isinstance(v, (int, float)) else f"{v:.3g} (this run's wall clock: timing.{m.group(1)})"
    return _TIMING_REF.sub(sub, text)


def _provenance(rep: Report) -> str:
    p = rep.provenance
    return (f"rrtqx {p.get('version', '?')}, commit {p.get('commit') or 'unknown'}, written {p.get('date', '?')}, "
            f"run time {fmt(rep.timing.get('total'))} s")


def render_markdown(rep: Report) -> str:
    """The person's view of the report."""
    return with_timings(_render(rep), rep.timing)


def _render(rep: Report) -> str:
    L: list[str] = []
    L.append("# RRT-Q∞^X verification report")
    L.append("")
    L.append(f"Mode `{rep.mode}`, seed {rep.seed}; {_provenance(rep)}. Regenerate with "
             f"`rrtqx-verify report --{rep.mode} --seed {rep.seed} --out DIR`.")
    L.append("")
    n_fail = len(rep.failed)
    bad_claims = sum(c.verdict not in ("CONSISTENT", "REPRODUCED") for c in rep.claims)
    proofs = [r for r in rep.sections.get("proofs", []) if r["kind"] == "finding"]
    bad_proofs = sum(r["verdict"] == "FAIL" for r in proofs)
    L.append(f"**Toolbox: {len(rep.checks)} checks, {sum(c.verdict == 'PASS' for c in rep.checks)} pass, "
             f"{n_fail} fail, {sum(c.verdict == 'WARN' for c in rep.checks)} warn. Paper: {n_findings(rep)} findings "
             f"= {bad_claims} of {len(rep.claims)} claims not consistent or not (fully) reproduced, and "
             f"{bad_proofs} of {len(proofs)} proofs checks of the paper's statements that do not hold as printed.**")
    L.append("")
    L.append("Two kinds of rows: **findings about the paper** (a claim as printed, beside what is reproduced; they never "
             "change the exit code) and **toolbox checks** (a FAIL means this toolbox is wrong; any FAIL makes the "
             "command exit 1).")
    L.append("")
    L.append("## The paper's claims (findings about the paper; they do not gate)")
    L.append("")
    L.append("| claim | reference | paper | reproduced | verdict | kind |")
    L.append("|---|---|---|---|---|---|")
    for c in rep.claims:
        L.append(f"| {cell(c.claim)} | {cell(c.reference)} | {cell(c.paper)} | {cell(c.reproduced)} | **{c.verdict}** | "
                 f"finding |")
    L.append("")
    for c in rep.claims:
        if c.verdict not in ("CONSISTENT", "REPRODUCED"):
            L.append(f"- *Finding* (`{c.id}`, {c.verdict}): {c.evidence}.")
    L.append("")
    L.append("## Checks of the toolbox (they gate: a FAIL exits 1)")
    L.append("")
    L.append("| id | reference | claim | measured | threshold | verdict | kind |")
    L.append("|---|---|---|---|---|---|---|")
    for c in rep.checks:
        L.append(f"| `{c.id}` | {cell(c.reference)} | {cell(c.claim)} | {cell(c.measured)} | {cell(c.threshold)} | "
                 f"**{c.verdict}** | toolbox |")
    L.append("")
    pages = sorted((s for s in registry.SECTIONS if s.page is not None), key=lambda s: s.page)
    for sec in pages:
        if sec.name in rep.sections:
            L.extend(registry.module_of(sec).markdown(rep.sections[sec.name]))
    return "\n".join(L)


def render_markdown_guarded(rep: Report) -> str:
    """The Markdown view; a crash while rendering is a FAIL check and a minimal view with every check."""
    try:
        return render_markdown(rep)
    except Exception as exc:  # noqa: BLE001
        rep.checks.append(Check(id="report.render", reference="the report", claim="report.md renders",
                                measured=f"{type(exc).__name__}: {exc}", threshold="no exception", verdict="FAIL",
                                evidence=f"crashed while rendering: {type(exc).__name__}: {exc}"))
        L = ["# RRT-Q∞^X verification report (minimal: the full view failed to render)", "",
             "| id | verdict | evidence |", "|---|---|---|"]
        L += [f"| `{c.id}` | **{c.verdict}** | {cell(c.evidence)} |" for c in rep.checks]
        return "\n".join(L) + "\n"
