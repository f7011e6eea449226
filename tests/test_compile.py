"""``rrtqx-verify compile``: what it reads of numba's cache, when it runs its workloads, what it says."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import rrtqx_verify.compile as co

PROBE = """
import sys
from numba import njit
from rrtqx_verify.compile import cache_state

@njit(cache=True)
def kernel(x):
    return x + {value}

print(cache_state(kernel))
if sys.argv[1] == "call":
    kernel(1.0)
    print(cache_state(kernel))
"""


def _probe(tmp, value: float, call: bool) -> list[str]:
    path = tmp / "probe_kernel.py"
    path.write_text(textwrap.dedent(PROBE.format(value=value)))
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp), root]), "NUMBA_CACHE_DIR": str(tmp / "cache")}
    out = subprocess.run([sys.executable, str(path), "call" if call else "look"], capture_output=True, text=True,
                         env=env, check=True)
    return out.stdout.split()


def test_a_kernel_is_missing_then_cached_then_stale_after_an_edit(tmp_path):
    assert _probe(tmp_path, 1.0, True) == ["missing", "cached"]
    assert _probe(tmp_path, 1.0, False) == ["cached"]
    os.utime(tmp_path / "probe_kernel.py", (1, 1))  # another source stamp: numba's index no longer matches
    assert _probe(tmp_path, 2.0, False) == ["stale"]


def test_it_runs_on_a_fresh_install_and_after_an_edit_and_not_for_a_kernel_inlined_into_others():
    fresh = {"a.k1": "missing", "a.k2": "missing", "b.k": "missing"}
    warm = {"a.k1": "cached", "a.inlined": "missing", "b.k": "cached"}
    assert co.needs_compile(fresh) and not co.needs_compile(warm)
    assert co.needs_compile({**warm, "b.k": "stale"})
    assert co.needs_compile({**warm, "c.new": "missing"})  # a new module's kernels, none cached yet


def test_the_scan_finds_the_packages_kernels():
    names = [n for n, _ in co.kernels()]
    assert len(names) == len(set(names)) >= 100
    for k in ("rrtqx.planning._rrtx_kernel.grow", "rrtqx.learning._consistent_kernel.consistent_observe",
              "rrtqx_verify.certify.attenuation._riccati_rk4", "rrtqx.navigation._fleet_kernel.act_rows"):
        assert k in names


def test_nothing_runs_when_the_cache_holds_everything_and_a_failing_workload_is_exit_1(monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(co, "kernels", lambda: [("m.k", object())])
    monkeypatch.setattr(co, "cache_state", lambda d: "cached")
    monkeypatch.setattr(co, "_run_workloads", lambda jobs: ran.append(jobs) or {})
    assert co.main(2) == 0 and ran == []
    assert "1 of 1 kernels cached" in capsys.readouterr().out
    monkeypatch.setattr(co, "cache_state", lambda d: "stale")

    def boom(jobs):
        raise RuntimeError("the navigation diverged")

    monkeypatch.setattr(co, "_run_workloads", boom)
    assert co.main(2) == 1
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and "navigation diverged" in out[0]
