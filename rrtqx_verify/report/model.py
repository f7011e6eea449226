"""What a report holds before it is rendered: claims of the paper, checks of the toolbox, sections.

Two kinds of rows:

* **claims** of the paper (:class:`Claim`), each beside the reproduced value, with a verdict
  ``CONSISTENT``, ``REPRODUCED``, ``SAME ORDER``, ``WEAK``, ``INCONSISTENT`` or ``NOT REPRODUCED``
  (all but the first two are listed as findings). An inconsistent claim is a finding about the
  paper (ARCHITECTURE.md, wall 4), not a failure of this toolbox;
* **checks** of the toolbox itself (:class:`Check`: backends agree, a certificate confirms a
  solver), each ``PASS``, ``FAIL`` or ``WARN``. A failed check makes the report exit 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rrtqx_verify.checks.result import CheckResult as Check

__all__ = ["Check", "Claim", "Report", "Context", "fmt", "cell", "n_findings", "controller_table", "figure_lines"]


@dataclass
class Claim:
    """A claim of the paper beside the reproduced value."""

    id: str
    reference: str
    claim: str
    paper: Any
    reproduced: Any
    verdict: str
    evidence: str = ""


@dataclass
class Report:
    """Everything the report holds before it is rendered."""

    mode: str
    seed: int
    claims: list[Claim] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    sections: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    #: version, commit and date of the run (the head of report.md and report.json; not data)
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> list[Check]:
        """The checks whose verdict is FAIL."""
        return [c for c in self.checks if c.verdict == "FAIL"]


@dataclass(frozen=True)
class Context:
    """What every section is given: the mode, the seed, where figures go, the scenarios asked for."""

    mode: str = "quick"
    seed: int = 0
    out_dir: Path | None = None
    scenarios: tuple[str, ...] | None = None


def fmt(v: Any) -> str:
    """A value as report text: 6 significant digits for floats, yes/no for booleans, lists and arrays element
    by element, mappings as ``key value`` pairs, None as a dash; numpy scalars as the Python values they hold
    (the report never shows a repr such as ``np.float64(...)``)."""
    if isinstance(v, np.generic):
        v = v.item()
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "; ".join(f"{k} {fmt(x)}" for k, x in v.items())
    return str(v)


def cell(v: Any) -> str:
    """A value for a Markdown table cell (pipes escaped)."""
    return fmt(v).replace("|", "\\|").replace("\n", " ")


def n_findings(rep: Report) -> int:
    """Claims not reproduced plus the failing proofs checks that are findings about the paper."""
    return (sum(c.verdict not in ("CONSISTENT", "REPRODUCED") for c in rep.claims)
            + sum(r["verdict"] == "FAIL" and r["kind"] == "finding" for r in rep.sections.get("proofs", [])))


def controller_table(totals: dict) -> list[str]:
    """The controllers side by side on the same worlds: reach, collisions, clearance, time, cost, energy."""
    L = ["| controller | reached | collision-free | min clearance | mean time to goal | game cost | input energy |",
         "|---|---|---|---|---|---|---|"]
    for c, t in totals.items():
        L.append(f"| {c} | {t['reached_goal']}/{t['trials']} | {t['collision_free']}/{t['trials']} | "
                 f"{fmt(t['min_clearance'])} | {fmt(t['mean_time_to_goal'])} | {fmt(t['total_cost'])} | "
                 f"{fmt(t['input_energy'])} |")
    return L


def figure_lines(files) -> list[str]:
    """Each figure as a Markdown image, a blank line after each."""
    return [line for f in files for line in (f"![{f}]({f})", "")]
