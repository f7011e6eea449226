"""The other half of the mutant catalogue (``tests/mutants.py``): each mutant breaks one thing in a
copy of the package, and the quick report on the sections that hold its checks must exit 1 naming one."""

from __future__ import annotations

from pathlib import Path

import pytest
from mutants import assert_caught, catalogue_half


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
    assert_caught(name, shared)
