"""Numerical checks of the paper's lemmas, theorems and remarks, one module per claim.

Each module exposes ``check(scenario_name=..., seed=...) -> CheckResult``; :mod:`proofs_checks.registry`
lists them. A ``FAIL`` is a finding about the paper's claim (the claim does not hold numerically
for the constants it prints), never hidden; ``WARN`` marks a claim that holds only under a reading
the check states.
"""

from proofs_checks.common import CheckResult

__all__ = ["CheckResult"]
