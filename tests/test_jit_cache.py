"""numba's on-disk cache never serves a driver compiled against an older kernel of another module."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

from mutants import _seed_cache

KERNEL = """
from numba import njit

@njit(cache=True)
def kernel(x):
    return x + {value}
"""

DRIVER = """
from numba import njit
import kern
from kern import kernel
{decorator}
def driver(x):
    return kernel(x) * 10.0
print(driver(1.0))
"""


def _run(tmp, decorator: str, value: float) -> float:
    (tmp / "kern.py").write_text(textwrap.dedent(KERNEL.format(value=value)))
    time.sleep(0.01)
    os.utime(tmp / "kern.py")
    (tmp / "drive.py").write_text(textwrap.dedent(DRIVER.format(decorator=decorator)))
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp), root]), "NUMBA_CACHE_DIR": str(tmp / "cache")}
    out = subprocess.run([sys.executable, str(tmp / "drive.py")], capture_output=True, text=True, env=env, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def test_plain_numba_cache_goes_stale(tmp_path):
    """The hazard itself: njit(cache=True) keeps the old kernel after the kernel's module is edited."""
    assert _run(tmp_path, "@njit(cache=True)", 1.0) == 20.0
    assert _run(tmp_path, "@njit(cache=True)", 2.0) == 20.0  # stale: should be 30


def test_cached_njit_recompiles_after_a_dependency_edit(tmp_path):
    deco = "from rrtqx._jit import cached_njit\n@cached_njit(deps=(kern,))"
    assert _run(tmp_path, deco, 1.0) == 20.0
    assert _run(tmp_path, deco, 2.0) == 30.0
    assert _run(tmp_path, deco, 2.0) == 30.0  # and the fresh compile is reused


def test_the_closed_loop_drivers_declare_their_kernels():
    import rrtqx.sim.closed_loop as cl
    from rrtqx._jit import source_fingerprint
    from rrtqx.learning import _consistent_kernel, _kernels, _trigger_kernel
    from rrtqx.sim import sensing

    for disp, mods in ((cl._episode, [_kernels, _trigger_kernel]),
                       (cl._consistent_chunk, [_consistent_kernel, _trigger_kernel, sensing]),
                       (_kernels.paper_observe, [_trigger_kernel]),
                       (_consistent_kernel.consistent_observe, [_trigger_kernel])):
        stamp = disp._cache._cache_file._source_stamp
        assert isinstance(stamp, tuple) and stamp[1] == source_fingerprint(mods)


def test_the_planner_kernels_declare_the_modules_they_call():
    from rrtqx._jit import source_fingerprint
    from rrtqx.planning import _kernel_grid, _kernel_queue, _kernel_segments
    from rrtqx.planning import _rrtx_kernel as K

    mods = [_kernel_queue, _kernel_grid, _kernel_segments]
    for disp in (K.grow, K.extend, K.reduce_inconsistency, K.pairs_hit, K.update_and_queue):
        stamp = disp._cache._cache_file._source_stamp
        assert isinstance(stamp, tuple) and stamp[1] == source_fingerprint(mods)


SCRIPT = """
from rrtqx.scenario import load_scenario
from rrtqx.sim.game import run_game
print(run_game(load_scenario("paper-vi-b-game"), "paper", 1, seed=0).events[0])
"""


def test_an_edited_kernel_in_a_copy_of_the_package_is_recompiled(tmp_path):
    """Warm the cache, edit the trigger kernel that the cached closed-loop driver calls, see the edit."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    import shutil

    pkg = tmp_path / "pkg"
    shutil.copytree(os.path.join(root, "rrtqx"), pkg / "rrtqx",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    # the checkout's compiled kernels, where it has them: a warm cache, as a user's is before an edit
    _seed_cache(pkg, tmp_path / "cache", ("rrtqx",))
    env = {**os.environ, "PYTHONPATH": str(pkg), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def events() -> int:
        out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, check=True,
                             cwd=tmp_path)
        return int(out.stdout.strip().splitlines()[-1])

    before = events()
    assert before > 0 and events() == before  # the second run comes from the cache
    f = pkg / "rrtqx" / "learning" / "_trigger_kernel.py"
    text = f.read_text()
    old = "ev = gap >= upper_bar * thr and (t - last_event_t[bi]) >= dwell * (1.0 - 1e-9)"
    assert text.count(old) == 1
    time.sleep(0.01)
    f.write_text(text.replace(old, "ev = False"))
    assert events() == 0
