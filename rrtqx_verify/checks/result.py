"""The result record of every check: the proofs checks, the checks of the report, the planner's and
the navigation's."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["CheckResult", "KINDS"]


#: The two kinds of rows: a toolbox check's FAIL means our code is wrong (it gates the exit code); a
#: finding's FAIL means the paper's claim does not hold as printed (it does not gate).
KINDS = ("toolbox", "finding")


@dataclass
class CheckResult:
    """The structured result of a check.

    ``kind`` is ``"toolbox"`` (gates) or ``"finding"`` (a claim of the paper; does not gate).
    """

    id: str
    reference: str
    claim: str
    measured: Any
    threshold: Any
    verdict: str
    evidence: str = ""
    details: dict = field(default_factory=dict)
    kind: str = "toolbox"

    def as_dict(self) -> dict[str, Any]:
        """JSON form."""
        return asdict(self)

    @classmethod
    def evaluated_nothing(cls, id: str, reference: str, claim: str, reason: str, kind: str = "toolbox") -> "CheckResult":
        """A FAIL for a check that had nothing to evaluate (no events, an empty grid, no data, NaN)."""
        return cls(id, reference, claim, measured=None, threshold=None, verdict="FAIL",
                   evidence=f"evaluated nothing: {reason}", kind=kind)

    @classmethod
    def crashed(cls, id: str, reference: str, claim: str, exc: BaseException, kind: str = "toolbox") -> "CheckResult":
        """A FAIL for a check that raised: the exception is its evidence."""
        return cls(id, reference, claim, measured=None, threshold=None, verdict="FAIL",
                   evidence=f"crashed: {type(exc).__name__}: {exc}", kind="toolbox")
