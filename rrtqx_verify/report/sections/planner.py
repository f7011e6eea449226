"""Report section ``planner``: RRT^X against an independent Dijkstra and shapely (toolbox checks only)."""

from __future__ import annotations

import time

from rrtqx_verify.report.model import Check, Context, Report

__all__ = ["run"]


def run(rep: Report, ctx: Context) -> None:
    """RRT^X against an independent Dijkstra and shapely, on a disc and a polygon world with churn."""
    from rrtqx_verify.checks.planner import planner_checks

    t0 = time.perf_counter()
    for c in planner_checks(ctx.seed):
        rep.checks.append(Check(id=c.id, reference=c.reference, claim=c.claim, measured=c.measured,
                                threshold=c.threshold, verdict=c.verdict, evidence=c.evidence))
    rep.timing["planner"] = time.perf_counter() - t0
