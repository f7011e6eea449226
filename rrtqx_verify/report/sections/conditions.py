"""Report section ``conditions``: the conditions of Theorems 2 and 3 on each scenario (``rrtqx-verify gains``)."""

from __future__ import annotations

import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Claim, Context, Report, fmt

__all__ = ["run", "markdown"]


def run(rep: Report, ctx: Context, name: str) -> None:
    """The conditions (41)-(43), Fact 1 and the gamma bounds on one scenario; the claim on (42)-(43)."""
    from rrtqx_verify.truth.conditions import check_conditions

    sc = load_scenario(name)
    t0 = time.perf_counter()
    conds = check_conditions(sc)
    printed = check_conditions(sc, alpha_d_reading="as_printed")
    rep.timing[f"conditions.{name}"] = time.perf_counter() - t0
    rep.sections.setdefault("conditions", {})[name] = [c.as_dict() for c in conds]
    gains = [c for c in conds if c.id.startswith(("eq42", "eq43"))]
    bad = [c.id for c in gains if not c.holds]
    rep.claims.append(Claim(
        id=f"{name}.gains_theorem3", reference=f"{sc.reference}; (42), (43)",
        claim="the printed alphas and L1 satisfy the conditions (42)-(43) of Theorem 3 (\"according to Theorem 3, we select...\")",
        paper=f"alpha_c={sc.learning.alpha_c:g}, alpha_a={sc.learning.alpha_a:g}, alpha_d={sc.learning.alpha_d:g}, L1={sc.trigger.L1:g}",
        reproduced="all hold" if not bad else "fails: " + ", ".join(bad),
        verdict="CONSISTENT" if not bad else "INCONSISTENT",
        evidence="; ".join(f"{c.id}: {c.lhs:.4g} {c.relation} {c.rhs:.4g}" for c in gains if c.lhs is not None and c.rhs is not None)
        + ("; with the alpha_d bound read as printed (lambda_max of xi Q_dd^-1 < 0) eq42.alpha_d "
           + ("holds" if {c.id: c.holds for c in printed}["eq42.alpha_d"] else "can never hold"))))


def markdown(data: dict) -> list[str]:
    """The table of every condition of every scenario."""
    L = ["## Conditions of Theorems 2 and 3 (`rrtqx-verify gains`)"]
    L.append("")
    L.append("Each condition as the paper writes it: left side, relation, right side. The margin is the relative slack of "
             "the side that must be larger, (larger - smaller) / |larger|: positive when the condition holds.")
    L.append("")
    L.append("| scenario | id | reference | left side | relation | right side | margin | holds |")
    L.append("|---|---|---|---|---|---|---|---|")
    for name, conds in data.items():
        for c in conds:
            rel = c.get("relation", "<").replace("<", "&lt;").replace(">", "&gt;")
            L.append(f"| {name} | `{c['id']}` | {c['reference']} | {fmt(c['lhs'])} | {rel} | {fmt(c['rhs'])} | "
                     f"{fmt(c['margin'])} | {'yes' if c['holds'] else '**no**'} |")
    L.append("")
    return L
