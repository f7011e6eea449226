"""numba's on-disk cache never serves a driver compiled against an older kernel of another module."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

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
    import rrtqx.closed_loop as cl
    from rrtqx._jit import source_fingerprint
    from rrtqx.learning import _consistent_kernel, _kernels, _trigger_kernel

    for disp, mods in ((cl._episode, [_kernels, _trigger_kernel]),
                       (cl._consistent_chunk, [_consistent_kernel, _trigger_kernel]),
                       (_kernels.paper_observe, [_trigger_kernel]),
                       (_consistent_kernel.consistent_observe, [_trigger_kernel])):
        stamp = disp._cache._cache_file._source_stamp
        assert isinstance(stamp, tuple) and stamp[1] == source_fingerprint(mods)
