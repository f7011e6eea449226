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
                 out_dir: Path | None = None, sections: tuple[str, ...] | None = None, progress=None) -> Report:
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
    progress : callable, optional
        ``progress(done, total, name)`` before each section run (``name``) and once at the end.

    Returns
    -------
    Report
    """
    rep = Report(mode=mode, seed=seed, provenance=provenance())
    t0 = time.perf_counter()
    ctx = Context(mode=mode, seed=seed, out_dir=out_dir, scenarios=tuple(scenarios) if scenarios else None)
    order = registry.names()
    want = {"ground_truth"} if scenarios is not None else set(order if sections is None else sections)
    jobs = [(f"{sec.name}.{name}", sec, (name,)) for sec in registry.SECTIONS if sec.name in want and sec.per_scenario
            for name in ctx.scenarios or registry.REPORT_SCENARIOS]
    jobs += [(sec.name, sec, ()) for sec in registry.SECTIONS if sec.name in want and not sec.per_scenario]
    jobs.sort(key=lambda j: order.index(j[1].name))
    for k, (name, sec, args) in enumerate(jobs):
        if progress is not None:
            progress(k, len(jobs), name)
        _guarded(rep, name, sec, ctx, *args)
    if progress is not None:
        progress(len(jobs), len(jobs), "done")
    rep.sections["run"] = sorted(want, key=order.index)
    if not rep.checks:
        rep.checks.append(Check.evaluated_nothing(
            "report.checked_something", "the report", "the report checks the toolbox at least once",
            f"the sections run ({', '.join(rep.sections['run'])}) hold no toolbox check in the {mode} report"))
    rep.timing["total"] = time.perf_counter() - t0
    return rep


def provenance() -> dict:
    """The version of the package, the commit of its checkout (when it is one, and whether it has uncommitted
    changes) and the date of the run (UTC)."""
    import datetime
    import subprocess

    from rrtqx import __version__

    # the package's own folder when installed editable; else the working folder, when it is the checkout
    places = [Path(__file__).resolve().parent] + ([Path.cwd()] if (Path.cwd() / "rrtqx_verify").is_dir() else [])
    commit = None
    for here in places:
        try:
            r = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                               text=True, timeout=10)
            if r.returncode != 0:
                continue
            d = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10)
            commit = r.stdout.strip() + (" (with uncommitted changes)" if d.returncode == 0 and d.stdout.strip() else "")
            break
        except (OSError, subprocess.SubprocessError):
            continue
    return {"version": __version__, "commit": commit,
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}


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
