"""The pages of docs/ held to the code: every flag of every command, every key of the scenario schema,
every obstacle kind, every report section, and every file the docs and the README name."""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _subcommands():
    from rrtqx.cli import build_parser as rrtqx_parser
    from rrtqx_verify.cli import build_parser as verify_parser

    for build in (rrtqx_parser, verify_parser):
        p = build()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        for name, sp in sub.choices.items():
            yield f"{p.prog} {name}", sp


def _sections(text: str, level: str = "## ") -> dict[str, str]:
    """Heading (without backticks) -> the text up to the next heading of the same level."""
    out, head, buf = {}, None, []
    for line in text.splitlines():
        if line.startswith(level):
            if head is not None:
                out[head] = "\n".join(buf)
            head, buf = line[len(level):].strip().strip("`"), []
        elif head is not None:
            buf.append(line)
    if head is not None:
        out[head] = "\n".join(buf)
    return out


def _documented_flags(body: str) -> set[str]:
    """The flags in the first column of a section's table."""
    return {m for row in body.splitlines() if row.startswith("| `--")
            for m in re.findall(r"--[a-z][a-z0-9-]*", row.split("|")[1])}


COMMANDS = {name: sp for name, sp in _subcommands()}


def test_every_command_has_a_section_and_no_section_is_stale():
    secs = _sections((DOCS / "commands.md").read_text())
    documented = {h for h in secs if h.startswith(("rrtqx ", "rrtqx-verify "))}
    assert documented == set(COMMANDS), (sorted(set(COMMANDS) - documented), sorted(documented - set(COMMANDS)))


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_flag_of_the_command_is_documented_and_every_documented_flag_exists(command):
    body = _sections((DOCS / "commands.md").read_text())[command]
    flags = {s for a in COMMANDS[command]._actions for s in a.option_strings
             if s.startswith("--") and not isinstance(a, argparse._HelpAction)}
    doc = _documented_flags(body)
    assert flags and flags == doc, (sorted(flags - doc), sorted(doc - flags))


def _flag_cells(command: str, column: int) -> dict[str, str]:
    """The command's table: each row's first flag and its ``column``-th cell (1: the flag, 2: the default)."""
    body = _sections((DOCS / "commands.md").read_text())[command]
    return {re.findall(r"--[a-z][a-z0-9-]*", r.split("|")[1])[0]: r.split("|")[column]
            for r in body.splitlines() if r.startswith("| `--")}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_documented_choices_are_the_parsers(command):
    rows = _flag_cells(command, 1)
    for a in COMMANDS[command]._actions:
        if a.choices and a.option_strings:
            want = "{" + ",".join(map(str, a.choices)) + "}"
            assert want in rows[a.option_strings[0]], (a.option_strings[0], want, rows[a.option_strings[0]])


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_numeric_default_of_a_flag_is_the_documented_one(command):
    """A flag with a number for its default states that number in its row's default column."""
    rows = _flag_cells(command, 2)
    for a in COMMANDS[command]._actions:
        d = a.default
        if a.option_strings and isinstance(d, (int, float)) and not isinstance(d, bool):
            cell = rows[a.option_strings[0]]
            numbers = [float(v) for v in re.findall(r"\d+(?:\.\d+)?(?:e-?\d+)?", cell)]
            assert any(math.isclose(v, d, rel_tol=1e-12) for v in numbers), (a.option_strings[0], d, cell)


def test_every_key_of_the_scenario_schema_is_documented_with_its_default():
    from rrtqx.scenario import _SCHEMA, _TOP_LEVEL

    secs = _sections((DOCS / "scenarios.md").read_text())
    assert "Top level" in secs
    for key in _TOP_LEVEL:
        assert f"| `{key}` |" in secs["Top level"], key
    for table, keys in _SCHEMA.items():
        body = secs.get(f"[{table}]")
        assert body is not None, f"docs/scenarios.md has no section [{table}]"
        rows = {r.split("|")[1].strip().strip("`"): r for r in body.splitlines() if r.startswith("| `")}
        assert set(rows) == set(keys), (table, sorted(set(keys) - set(rows)), sorted(set(rows) - set(keys)))
        for key, (_, default) in keys.items():
            cell = rows[key].split("|")[3]
            if isinstance(default, (int, float)) and not isinstance(default, bool):
                assert f"{default:g}" in cell, (table, key, default, cell)
            elif isinstance(default, str) and default:
                assert f'"{default}"' in cell, (table, key, default, cell)


def test_every_preset_is_listed():
    from rrtqx.scenario import list_presets

    body = _sections((DOCS / "scenarios.md").read_text())["The presets"]
    listed = {r.split("|")[1].strip().strip("`") for r in body.splitlines() if r.startswith("| `")}
    assert listed == set(list_presets())


def test_every_obstacle_kind_is_documented():
    from rrtqx.planning.world_io import _KINDS

    body = (DOCS / "worlds.md").read_text()
    for dim, kinds in _KINDS.items():
        for k in kinds:
            assert re.search(rf"\| `{k}` \| {dim} \|", body), (k, dim)


def test_every_report_section_is_documented_in_order():
    from rrtqx_verify.report.registry import names

    body = _sections((DOCS / "report.md").read_text())["Sections"]
    listed = [r.split("|")[1].strip().strip("`") for r in body.splitlines() if r.startswith("| `")]
    assert listed == list(names())


def test_every_file_the_docs_and_the_readme_name_exists():
    pages = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
    named = set()
    for page in pages:
        text = page.read_text()
        named |= {m for m in re.findall(r"`((?:rrtqx|rrtqx_verify|proofs_checks|tests|benchmarks|reports)/[\w./-]*)`", text)}
        for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
            if not link.startswith("http"):
                assert (page.parent / link).exists(), (page.name, link)
    written = ("reports/latest",)  # what the first command writes, not a file of the checkout
    missing = [p for p in sorted(named) if not (ROOT / p.rstrip("/")).exists()
               and "*" not in p and not p.startswith(written) and not re.search(r"/[A-Z]+\.", p)]
    assert named and not missing, missing


def test_the_readme_starts_with_the_two_commands():
    blocks = re.findall(r"```bash\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.S)
    assert "rrtqx-verify report" in blocks[0] and "pytest" in blocks[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert ".[test,dask]" in blocks[1] and ".[test,dask]" in ci and "pytest -q" in ci


def test_the_flag_check_catches_a_row_taken_out():
    body = _sections((DOCS / "commands.md").read_text())["rrtqx-verify learn"]
    cut = "\n".join(r for r in body.splitlines() if "`--dwell" not in r)
    assert "--dwell" in _documented_flags(body) and "--dwell" not in _documented_flags(cut)
