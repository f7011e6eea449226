"""The report's one table of sections: every row has its module, the page order is a permutation,
the command line and the crash isolation read it."""

from __future__ import annotations

import inspect

import pytest

from rrtqx_verify.report import registry
from rrtqx_verify.report.build import build_report
from rrtqx_verify.report.markdown import render_markdown
from rrtqx_verify.report.model import Report


@pytest.mark.parametrize("sec", registry.SECTIONS, ids=lambda s: s.name)
def test_every_row_has_a_module_with_run_and_markdown_where_it_has_a_page(sec):
    mod = registry.module_of(sec)
    params = [k for k, v in inspect.signature(mod.run).parameters.items() if v.default is inspect.Parameter.empty]
    assert params == (["rep", "ctx", "name"] if sec.per_scenario else ["rep", "ctx"]), params
    assert hasattr(mod, "markdown") == (sec.page is not None)


def test_pages_are_distinct_and_names_unique():
    pages = [s.page for s in registry.SECTIONS if s.page is not None]
    assert sorted(pages) == list(range(1, len(pages) + 1))
    assert len(set(registry.names())) == len(registry.SECTIONS)


def test_the_command_line_accepts_exactly_the_table(capsys):
    from rrtqx_verify.cli import build_parser, main

    helptext = next(a.help for a in build_parser()._subparsers._group_actions[0].choices["report"]._actions
                    if "--sections" in a.option_strings)
    assert all(n in helptext for n in registry.names())
    assert main(["report", "--sections", "no_such_section", "--out", "/nonexistent/x"]) == 2
    assert "no_such_section" in capsys.readouterr().err


def test_a_section_that_crashes_is_a_named_fail_and_the_others_run(monkeypatch):
    from rrtqx_verify.report.sections import planner

    def boom(rep, ctx):
        raise ZeroDivisionError("on purpose")

    monkeypatch.setattr(planner, "run", boom)
    rep = build_report("quick", 0, sections=("planner", "conditions"))
    fails = {c.id: c.evidence for c in rep.checks if c.verdict == "FAIL"}
    assert list(fails) == ["report.planner"] and "ZeroDivisionError: on purpose" in fails["report.planner"]
    assert set(rep.sections["conditions"]) == set(registry.REPORT_SCENARIOS)
    assert rep.sections["run"] == ["conditions", "planner"]


def test_markdown_follows_the_page_order():
    rep = Report(mode="quick", seed=0)
    rep.sections = {"ground_truth": {}, "proofs": [], "conditions": {}}
    md = render_markdown(rep)
    heads = [md.index(h) for h in ("## Numerical checks", "## Conditions of Theorems", "## Ground truth per scenario")]
    assert heads == sorted(heads)
