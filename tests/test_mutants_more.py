"""The other half of the mutant catalogue (``tests/mutants.py``): each mutant breaks one thing in a
copy of the package, and the quick report on the sections that hold its checks must exit 1 naming one."""

from __future__ import annotations

from pathlib import Path

import pytest
from mutants import MUTANTS, _copy, _report, catalogue_half


@pytest.fixture(scope="module")
def shared(tmp_path_factory) -> Path:
    """One place for every copy, and one numba cache: a copy always lives at the same path, so the
    compiled code of the files a mutant leaves alone is reused (numba keys its cache by the source
    file's path and stamp, and ``cached_njit`` by the dependencies' sources), while the mutated
    file, and whatever declares it as a dependency, is compiled afresh."""
    return tmp_path_factory.mktemp("mutants")


@pytest.mark.slow
@pytest.mark.parametrize("name", catalogue_half(1))
def test_mutant_is_caught_by_the_quick_report(name, shared):
    m = MUTANTS[name]
    pkg = _copy(shared)
    f = pkg / m.path
    text = f.read_text()
    assert text.count(m.old) == 1, f"{name}: the mutated text must occur exactly once in {m.path}"
    f.write_text(text.replace(m.old, m.new))
    rc, rep, err = _report(shared, pkg, m.sections, m.interpreted)
    failed = {c["id"] for c in rep.get("checks", []) if c["verdict"] == "FAIL"}
    assert rc == 1, (name, err[-2000:])
    assert failed & set(m.caught_by), (name, sorted(failed))
    assert "failed: " in err  # the report names the failing checks in one line
