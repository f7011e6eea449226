"""Run the report's sections (:mod:`.registry`), each isolated: a crash or a hang inside one is a
FAIL check naming it, and the report goes on."""

from __future__ import annotations

import time
import traceback
from pathlib import Path

from rrtqx._timelimit import time_limit
from rrtqx_verify.report import registry
from rrtqx_verify.report.model import Check, Context, Report

__all__ = ["build_report"]


def build_report(mode: str = "quick", seed: int = 0, scenarios: list[str] | None = None,
                 out_dir: Path | None = None, sections: tuple[str, ...] | None = None) -> Report:
    """Run the sections of the report and collect their claims and checks.

    Parameters
    ----------
    mode : {"quick", "full"}
        The full report adds the long experiments.
    seed : int
        Seed of every random choice.
    scenarios : list of str, optional
        Restrict the ground-truth section to these scenarios (and run no other section).
    out_dir : pathlib.Path, optional
        Where the figures go (none are drawn without it).
    sections : tuple of str, optional
        Run only these sections of :data:`~rrtqx_verify.report.registry.SECTIONS` (default all).

    Returns
    -------
    Report
    """
    rep = Report(mode=mode, seed=seed)
    t0 = time.perf_counter()
    ctx = Context(mode=mode, seed=seed, out_dir=out_dir, scenarios=tuple(scenarios) if scenarios else None)
    order = registry.names()
    want = {"ground_truth"} if scenarios is not None else set(order if sections is None else sections)
    for sec in registry.SECTIONS:
        if sec.name not in want:
            continue
        if sec.per_scenario:
            for name in ctx.scenarios or registry.REPORT_SCENARIOS:
                _guarded(rep, f"{sec.name}.{name}", sec, ctx, name)
        else:
            _guarded(rep, sec.name, sec, ctx)
    rep.sections["run"] = sorted(want, key=order.index)
    rep.timing["total"] = time.perf_counter() - t0
    return rep


def _guarded(rep: Report, name: str, sec: registry.Section, ctx: Context, *args) -> None:
    """Run one section; a crash inside it, or a run past the time limit, is a FAIL check naming the
    exception, and the report goes on."""
    try:
        with time_limit(registry.SECTION_TIME_LIMIT[rep.mode], f"the section {name}"):
            registry.module_of(sec).run(rep, ctx, *args)
    except Exception as exc:  # noqa: BLE001
        where = traceback.extract_tb(exc.__traceback__)[-1]
        rep.checks.append(Check(
            id=f"report.{name}", reference="the report", claim=f"the section {name} runs to its end",
            measured=f"{type(exc).__name__}: {exc}", threshold="no exception", verdict="FAIL",
            evidence=f"crashed in {Path(where.filename).name}:{where.lineno} ({where.name}): {type(exc).__name__}: {exc}"))
