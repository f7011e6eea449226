"""The registry of equivalent mutants (benchmarks/mutation_equivalent.toml) stays true to the code: every
entry names a line its file still holds, a mutant that differs from it, and why the two agree."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _benchmark():
    spec = importlib.util.spec_from_file_location("mutation_benchmark", ROOT / "benchmarks" / "mutation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_entry_names_a_line_its_file_holds():
    b = _benchmark()
    reg = b.load_equivalent()
    assert reg, "the registry is empty or missing"
    assert b.stale_equivalent(reg) == []
    for (file, line, mutant), why in reg.items():
        assert line != mutant and why.strip(), (file, line)


def test_an_edited_line_makes_its_entry_stale(tmp_path):
    """The mutant of the staleness check: a registry whose line is not in the file is reported."""
    b = _benchmark()
    (tmp_path / "m.py").write_text("x = 1\n")
    reg = {("m.py", "x = 1", "x = 2"): "a", ("m.py", "y = 1", "y = 2"): "b", ("gone.py", "x = 1", "x = 0"): "c"}
    assert sorted(b.stale_equivalent(reg, tmp_path)) == [("gone.py", "x = 1", "x = 0"), ("m.py", "y = 1", "y = 2")]
