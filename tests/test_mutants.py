"""The catalogue of named mutants: each breaks one thing in a copy of the package, and the quick report must fail.

Every mutant is a textual edit of one source file in a temporary copy of ``rrtqx``,
``rrtqx_verify`` and ``proofs_checks`` (the checkout is never touched). The quick report runs on the
copy (``PYTHONPATH`` first, one numba cache that the copies share, see ``shared``) over the sections that hold the checks meant to
catch it, and must exit 1 naming at least one of them. An unmutated copy over the same kind of
sections exits 0, so a failure is the mutant's doing, not the copying's.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mutants import INTERPRETED, MUTANTS, PACKAGES, ROOT, _copy, _kept, _report, assert_caught, catalogue_half


@pytest.fixture(scope="module")
def shared(tmp_path_factory) -> Path:
    """One place for every copy, and one numba cache: a copy always lives at the same path, so the
    compiled code of the files a mutant leaves alone is reused (numba keys its cache by the source
    file's path and stamp, and ``cached_njit`` by the dependencies' sources), while the mutated
    file, and whatever declares it as a dependency, is compiled afresh."""
    return tmp_path_factory.mktemp("mutants")


@pytest.mark.slow
def test_the_unmutated_copy_passes(shared):
    """A copy is the checkout's packages byte for byte (so it can differ only by where it lives; its numba
    cache starts from the checkout's compiled kernels, which numba reuses only where the source stamps
    match), and the report's subprocess pipeline on it (PYTHONPATH, the shared numba cache) passes the sections of the
    compiled learner and planner kernels, and the planner's again with its kernels interpreted (the interpreted
    mutants' control), with the same numbers. That every section passes on the checkout itself, and gives the
    same data from another path and process, is tests/test_verify_cli.py's determinism test."""
    pkg = _copy(shared)
    for name in PACKAGES:
        src = sorted(p.relative_to(ROOT) for p in (ROOT / name).rglob("*") if p.is_file() and _kept(p))
        dst = sorted(p.relative_to(pkg) for p in (pkg / name).rglob("*") if p.is_file())
        assert src == dst, name
        assert all((ROOT / f).read_bytes() == (pkg / f).read_bytes() for f in src), name
    rc, rep, err = _report(shared, pkg, "proofs,planner")
    assert rc == 0, err[-2000:]
    assert rep["summary"]["failed"] == 0 and rep["summary"]["checks"] >= 8
    # the interpreted mutants' control: the same copy, its kernels run as Python, passes every section of
    # INTERPRETED with the compiled run's checks, number for number
    rc, rep_py, err = _report(shared, pkg, ",".join(sorted(INTERPRETED)), interpreted=True)
    assert rc == 0, err[-2000:]
    compiled = {c["id"]: c for c in rep["checks"]}
    assert len(rep_py["checks"]) >= 2 and {c["verdict"] for c in rep_py["checks"]} == {"PASS"}
    for c in rep_py["checks"]:
        assert (c["measured"], c["evidence"]) == (compiled[c["id"]]["measured"], compiled[c["id"]]["evidence"]), c["id"]
    assert any(MUTANTS[n].interpreted for n in MUTANTS) and not all(MUTANTS[n].interpreted for n in MUTANTS)


@pytest.mark.slow
@pytest.mark.parametrize("name", catalogue_half(0))
def test_mutant_is_caught_by_the_quick_report(name, shared):
    assert_caught(name, shared)
