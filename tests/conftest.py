"""Shared fixtures and the hypothesis profiles (``ci`` is loaded when the CI variable is set)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def pytest_collection_modifyitems(session, config, items):
    """Run the longest files first, then the other files that hold slow tests (each file stays
    together, in its own order).

    The tests are spread over the workers a file at a time (``--dist loadfile``); starting the long
    files first lets the short ones fill in beside them instead of leaving one worker alone at the end.
    """
    slow_files = {item.path for item in items if item.get_closest_marker("slow") is not None}
    order = {id(item): k for k, item in enumerate(items)}

    def rank(item) -> tuple:
        heavy = LONGEST.index(item.path.name) if item.path.name in LONGEST else len(LONGEST)
        return (heavy, item.path not in slow_files, order[id(item)])
    items.sort(key=rank)


#: The longest files (minutes each: two quick reports, the mutant catalogue's halves), started first.
LONGEST = ("test_verify_cli.py", "test_mutants.py", "test_mutants_more.py")
