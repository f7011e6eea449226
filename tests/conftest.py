"""Shared fixtures and the hypothesis profiles (``ci`` is loaded when the CI variable is set)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# every figure a test draws is checked for axis labels and legends (rrtqx.figures); subprocesses inherit it
os.environ.setdefault("RRTQX_FIGURE_CHECK", "strict")

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)

