"""Shared fixtures and the hypothesis profiles (``ci``, seeded and printed, is loaded when the CI variable is set)."""

from __future__ import annotations

import os
import secrets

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

# ``ci``: random examples from one seed per run, printed (the header, or the summary under -q) and the same in
# every xdist worker, so a failing run is replayed by its seed. Hypothesis neither reads nor writes its example
# database in a run with a forced seed, so a counterexample found once is kept as an @example in its test.
# derandomize=False is explicit: under CI hypothesis' own default profile is derandomized, and a profile
# registered without it inherits that.
settings.register_profile("ci", derandomize=False, deadline=None, print_blob=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")

#: The environment variable that fixes the seed of a CI run (``--hypothesis-seed`` does the same).
SEED_VAR = "RRTQX_HYPOTHESIS_SEED"


def _ci_seed(config) -> int | None:
    """The seed of this run's random examples under the ``ci`` profile (None outside CI).

    ``--hypothesis-seed``, else ``RRTQX_HYPOTHESIS_SEED``, else one drawn in the controlling process;
    an xdist worker takes the controller's (``workerinput``).
    """
    if not os.environ.get("CI"):
        return None
    given_seed = config.getoption("hypothesis_seed", None)
    if given_seed is not None:
        return int(given_seed)
    if hasattr(config, "workerinput"):
        return config.workerinput["hypothesis_seed"]
    return int(os.environ.get(SEED_VAR) or secrets.randbits(32))


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    """Hand the seed to hypothesis' plugin as if given as ``--hypothesis-seed`` (it runs after this hook).

    The seed is also exported, so a pytest that a test starts in a subprocess draws from the same one.
    """
    config._rrtqx_hypothesis_seed = seed = _ci_seed(config)
    if seed is not None:
        config.option.hypothesis_seed = str(seed)
        os.environ[SEED_VAR] = str(seed)


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """Give each xdist worker the controller's seed."""
    node.workerinput["hypothesis_seed"] = node.config._rrtqx_hypothesis_seed


def pytest_sessionstart(session):
    """Under CI, in the controlling process, before any worker starts: compile every kernel once
    (``rrtqx-verify compile``, two processes), so that the workers, the reports and pools they start and
    the mutants' copies load machine code instead of each compiling the same kernels side by side on a
    fresh clone. ``RRTQX_COMPILE=0`` skips it. Its line goes in the summary; a failure there is only
    reported (the tests that run the same code say what broke)."""
    config = session.config
    config._rrtqx_compile_line = None
    if not os.environ.get("CI") or os.environ.get("RRTQX_COMPILE") == "0" or hasattr(config, "workerinput"):
        return
    import subprocess
    import sys
    from pathlib import Path

    r = subprocess.run([sys.executable, "-m", "rrtqx_verify.cli", "compile"], capture_output=True, text=True,
                       cwd=Path(__file__).resolve().parents[1])
    lines = (r.stdout.strip() or r.stderr.strip() or "no output").splitlines()
    config._rrtqx_compile_line = lines[-1] + ("" if r.returncode == 0 else f" (exit {r.returncode})")


def _seed_line(config) -> str:
    return (f"hypothesis seed {config._rrtqx_hypothesis_seed} (profile ci; replay: CI=1 pytest "
            f"--hypothesis-seed={config._rrtqx_hypothesis_seed})")


def pytest_report_header(config):
    """The seed, once (the controller's header)."""
    return _seed_line(config) if config._rrtqx_hypothesis_seed is not None else None


def pytest_terminal_summary(terminalreporter, config):
    """The seed at the end when -q hid the header (CI runs ``pytest -q``)."""
    if config._rrtqx_hypothesis_seed is not None and not terminalreporter.showheader:
        terminalreporter.write_line(_seed_line(config))
    if getattr(config, "_rrtqx_compile_line", None):
        terminalreporter.write_line(config._rrtqx_compile_line)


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
