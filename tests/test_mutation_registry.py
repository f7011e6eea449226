"""The registry of equivalent mutants (benchmarks/mutation_equivalent.toml) stays true to the code: every
entry names a line its file still holds, a mutant that differs from it, and why the two agree."""

from __future__ import annotations

import importlib.util
import sys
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
    for (file, func, line, mutant), why in reg.items():
        assert line != mutant and why.strip(), (file, line)


def test_an_edited_line_makes_its_entry_stale(tmp_path):
    """The mutant of the staleness check: a registry whose line is not in the file is reported."""
    b = _benchmark()
    (tmp_path / "m.py").write_text("x = 1\n")
    reg = {("m.py", None, "x = 1", "x = 2"): "a", ("m.py", None, "y = 1", "y = 2"): "b",
           ("gone.py", None, "x = 1", "x = 0"): "c"}
    assert sorted(b.stale_equivalent(reg, tmp_path), key=str) == [("gone.py", None, "x = 1", "x = 0"),
                                                                 ("m.py", None, "y = 1", "y = 2")]


def test_an_entry_of_one_function_covers_that_function_only(tmp_path):
    """Two functions share a line: an entry naming one of them classifies the survivors there only, and is
    stale once its function no longer holds the line (the other one still does)."""
    b = _benchmark()
    code = ("import numba\n"
            "@numba.njit\n"
            "def f(k):\n"
            "    while k >= 0:\n"
            "        k -= 1\n"
            "class C:\n"
            "    def g(self, k):\n"
            "        while k >= 0:\n"
            "            k -= 2\n")
    assert [b.enclosing_function(code, i) for i in range(1, 10)] == [None, "f", "f", "f", "f", None, "C.g", "C.g", "C.g"]
    reg = {("m.py", "f", "while k >= 0:", "while k > 0:"): "f's k never reaches 0"}
    assert b.registered_why(reg, ("m.py", "f", "while k >= 0:", "while k > 0:")) == "f's k never reaches 0"
    assert b.registered_why(reg, ("m.py", "C.g", "while k >= 0:", "while k > 0:")) is None
    reg[("m.py", None, "k -= 1", "k -= 2")] = "anywhere"
    assert b.registered_why(reg, ("m.py", "C.g", "k -= 1", "k -= 2")) == "anywhere"
    (tmp_path / "m.py").write_text(code)
    assert b.stale_equivalent(reg, tmp_path) == []
    (tmp_path / "m.py").write_text(code.replace("    while k >= 0:\n        k -= 1", "    while k > 1:\n        k -= 1"))
    assert b.stale_equivalent(reg, tmp_path) == [("m.py", "f", "while k >= 0:", "while k > 0:")]


def test_a_mutant_inside_a_postponed_annotation_is_recognised():
    """Only the annotation's own span counts, and only where annotations are postponed: a default value
    beside it, the body, and a module that evaluates its annotations are not exempt."""
    b = _benchmark()
    code = ("from __future__ import annotations\n"
            "def f(x: int | None = 1 | 2, *, y: dict[str, int | None] = None) -> list | None:\n"
            "    z: int | None = 3 | 4\n"
            "    return x | y\n")
    line2 = code.splitlines()[1]
    assert b.in_annotation(code, (2, line2.index("|")))
    assert not b.in_annotation(code, (2, line2.index("1 | 2") + 2))
    assert b.in_annotation(code, (2, line2.rindex("int | None") + 4))
    assert b.in_annotation(code, (2, line2.rindex("|")))
    assert b.in_annotation(code, (3, 11)) and not b.in_annotation(code, (3, 22))
    assert not b.in_annotation(code, (4, 13))
    eager = code.split("\n", 1)[1]
    assert not b.in_annotation(eager, (1, eager.splitlines()[0].index("|")))


def test_a_subset_that_fails_without_a_mutant_is_reported_not_scored(tmp_path):
    """Every mutant would count as killed by tests that fail anyway: the benchmark runs the subset on the
    unmutated copy first and names the failure instead of scoring."""
    b = _benchmark()
    (tmp_path / "test_ok.py").write_text("def test_ok():\n    assert True\n")
    (tmp_path / "test_bad.py").write_text("def test_bad():\n    open('docs/missing.md').read()\n")
    run = f"{sys.executable} -m pytest -q -p no:cacheprovider -n 0"
    assert b.baseline_failure(tmp_path, f"{run} test_ok.py", 120) is None
    why = b.baseline_failure(tmp_path, f"{run} test_bad.py", 120)
    assert why is not None and "failed" in why


def test_the_copy_holds_what_the_tests_read(tmp_path):
    """The documents the tests open (docs/, the README) are copied with the packages and the tests."""
    b = _benchmark()
    b._copy_checkout(tmp_path)
    for name in ("rrtqx", "rrtqx_verify", "proofs_checks", "tests", "docs/navigation.md", "README.md",
                 "pyproject.toml"):
        assert (tmp_path / name).exists(), name


def test_the_baseline_runs_in_the_environment_of_the_mutants(tmp_path):
    """The unmutated subset and each mutant see the same copy, cache and settings: a test of the copy that
    reads them passes the baseline only when the environment is the mutants' one."""
    b = _benchmark()
    env = b._copy_env(tmp_path, {"OPENBLAS_NUM_THREADS": "2", "HOME": "/h"})
    assert env["PYTHONPATH"] == str(tmp_path) and env["NUMBA_CACHE_DIR"] == str(tmp_path / ".numba-cache")
    assert env["RRTQX_COMPILE"] == "0" and env["OPENBLAS_NUM_THREADS"] == "2" and env["HOME"] == "/h"
    assert b._copy_env(tmp_path, {})["OPENBLAS_NUM_THREADS"] == "1"
    (tmp_path / "test_env.py").write_text(
        "import os\n"
        "def test_env():\n"
        f"    assert os.environ['NUMBA_CACHE_DIR'] == {str(tmp_path / '.numba-cache')!r}\n"
        "    assert os.environ['RRTQX_COMPILE'] == '0'\n")
    run = f"{sys.executable} -m pytest -q -p no:cacheprovider -n 0"
    assert b.baseline_failure(tmp_path, f"{run} test_env.py", 120) is None
