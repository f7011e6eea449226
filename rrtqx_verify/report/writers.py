"""``report.json`` for scripts and JUnit XML for CI dashboards.

Everything measured in wall time sits under the ``timing`` key of ``report.json``, so the same seed
gives the same file byte for byte outside it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import asdict
from typing import Any

from rrtqx_verify.report.model import Report, fmt, n_findings

__all__ = ["render_junit", "report_json"]


def render_junit(rep: Report) -> str:
    """JUnit XML: one test case per check (WARN as skipped with its evidence)."""
    suite = ET.Element("testsuite", name="rrtqx-verify", tests=str(len(rep.checks)),
                       failures=str(len(rep.failed)), errors="0",
                       skipped=str(sum(c.verdict == "WARN" for c in rep.checks)))
    for c in rep.checks:
        case = ET.SubElement(suite, "testcase", classname=c.id.split(".")[0], name=c.id)
        msg = f"{c.claim}: measured {fmt(c.measured)}, threshold {fmt(c.threshold)}. {c.evidence}"
        if c.verdict == "FAIL":
            ET.SubElement(case, "failure", message=msg).text = msg
        elif c.verdict == "WARN":
            ET.SubElement(case, "skipped", message=msg)
    ET.indent(suite)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suite, encoding="unicode") + "\n"


def report_json(rep: Report) -> dict[str, Any]:
    """The machine-readable report (timing kept apart)."""
    return {
        "mode": rep.mode,
        "seed": rep.seed,
        "summary": {
            "checks": len(rep.checks),
            "failed": len(rep.failed),
            "warned": sum(c.verdict == "WARN" for c in rep.checks),
            "claims": len(rep.claims),
            "findings": n_findings(rep),
        },
        "claims": [asdict(c) for c in rep.claims],
        "checks": [asdict(c) for c in rep.checks],
        "sections": rep.sections,
        "timing": rep.timing,
        "provenance": rep.provenance,
    }
