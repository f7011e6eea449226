"""Shared fixtures and the hypothesis profiles (``ci`` is loaded when the CI variable is set)."""

from __future__ import annotations

import os

# One BLAS thread per process, in the test workers and every process they start (unless the user chose):
# the suite runs two workers on two cores, and each worker's reports, pools and clusters start more
# processes; a BLAS that starts a thread per core in each oversubscribes the machine (measured: two quick
# reports of three sections side by side took 82 s with the default threads, 52 s with one each). Set
# before numpy loads its BLAS; both runs of a determinism test see the same setting.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

# every figure a test draws is checked for axis labels and legends (rrtqx.figures); subprocesses inherit it
os.environ.setdefault("RRTQX_FIGURE_CHECK", "strict")

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)



#: The files whose tests take minutes, in the order the workers take them (``--dist loadfile
#: --no-loadscope-reorder`` hands files out in collection order). First the report's determinism test
#: (11 min on 2 cores), whose first run compiles every kernel of the checkout; on the other worker the files
#: that fly navigations, fleets, the falsifier and the tuner (1-4 min each), which compile theirs; then the
#: mutant catalogue, whose copies start from the checkout's compiled kernels (tests/mutants.py) and so
#: only compile the mutated file's. No long file starts last and runs alone while the other worker waits.
LONG_FILES = ("test_verify_cli.py", "test_experiments.py", "test_fleet.py", "test_falsify.py", "test_tune.py",
              "test_dask_cluster.py", "test_mutants_more.py", "test_mutants.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(LONG_FILES)}
    items.sort(key=lambda it: rank.get(it.path.name, len(LONG_FILES)))  # stable: each file keeps its order
