"""``rrtqx-verify report``: build the report and write its three files atomically, figures first."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

from rrtqx._cli import EXIT_FINDING, EXIT_OK, progress_bar
from rrtqx.io import atomic_write_text, dumps_json
from rrtqx.scenario import list_presets, load_scenario
from rrtqx_verify.report.build import build_report
from rrtqx_verify.report.markdown import render_markdown_guarded
from rrtqx_verify.report.model import n_findings
from rrtqx_verify.report.writers import render_junit, report_json

__all__ = ["run_report"]


def run_report(out_dir: str, junit: str | None = None, seed: int = 0, mode: str = "quick",
               scenarios: list[str] | None = None, sections: tuple[str, ...] | None = None) -> int:
    """Build the report and write ``report.md``, ``report.json`` and the JUnit XML atomically.

    Returns
    -------
    int
        0 when no check failed, 1 otherwise.
    """
    if scenarios:
        known = set(list_presets())
        for s in scenarios:
            if s not in known and not Path(s).exists():
                load_scenario(s)  # raises ScenarioError with the message
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        with progress_bar(None, "section", f"report ({mode})") as bar:
            def show(done, total, name):
                bar.total = total
                bar.n = done
                bar.set_postfix_str(name)

            rep = build_report(mode=mode, seed=seed, scenarios=scenarios, out_dir=stage, sections=sections,
                               progress=show)
        md = render_markdown_guarded(rep)
        atomic_write_text(stage / "report.json", dumps_json(report_json(rep)) + "\n")
        atomic_write_text(stage / "junit.xml", render_junit(rep))
        atomic_write_text(stage / "report.md", md)
        out.mkdir(parents=True, exist_ok=True)
        # figures first, the report last: a reader never sees a report whose figures are missing
        names = sorted(p.name for p in stage.iterdir())
        for nm in sorted(names, key=lambda x: x == "report.md"):
            if nm == "junit.xml" and junit:
                Path(junit).parent.mkdir(parents=True, exist_ok=True)
                os.replace(stage / nm, junit)
            else:
                os.replace(stage / nm, out / nm)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    if rep.failed:
        print("rrtqx-verify report: failed: " + ", ".join(c.id for c in rep.failed), file=sys.stderr)
    print(f"rrtqx-verify report: {len(rep.checks)} checks, {len(rep.failed)} failed; "
          f"{n_findings(rep)} findings about the paper; "
          f"written to {out}/report.md", file=sys.stderr)
    return EXIT_FINDING if rep.failed else EXIT_OK
