"""Compile the packages' kernels into numba's on-disk cache, once, before a run that needs them.

A fresh install has no machine code: the first report compiles about 110 kernels (measured on 2 cores:
the quick report took 217 s with an empty cache and 95 s with a full one), and every process that
starts before the cache holds a kernel compiles it again: the workers of a process pool or a Dask
cluster, a test suite's workers. ``rrtqx-verify compile`` runs small workloads that reach the kernels
(navigation in the plane, with moving trees, and a fleet in the city; reach tubes; the planner's
audit; both learners, with actuator and sensor imperfections; the ground truth and a certificate),
split over ``--jobs`` processes, so that each kernel is compiled once; afterwards every process loads
it. With every kernel already cached for the sources on disk (numba's stamp, and for
:func:`rrtqx._jit.cached_njit` the sources it calls into) it runs nothing.

The workloads' own results are thrown away: a navigation of a few seconds does not reach its goal, and
that is not a failure here. An exception in a workload is one (exit 1, naming it).
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import pkgutil
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

__all__ = ["kernels", "cache_state", "needs_compile", "WORKLOADS", "compile_kernels", "main"]

PACKAGES = ("rrtqx", "rrtqx_verify", "proofs_checks")


def kernels() -> list[tuple[str, object]]:
    """Every compiled function the packages define, as ``("module.function", dispatcher)``."""
    from numba.core.registry import CPUDispatcher

    out = []
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        for info in pkgutil.walk_packages(pkg.__path__, pkg_name + "."):
            mod = importlib.import_module(info.name)
            for name, obj in vars(mod).items():
                if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == info.name:
                    out.append((f"{info.name}.{name}", obj))
    return out


def cache_state(dispatcher) -> str:
    """``"cached"``: the on-disk cache holds machine code of ``dispatcher`` for its source as it is now (an index
    whose stamp matches, with a signature); ``"stale"``: it holds an index for another version of the source or
    of the sources it calls into; ``"missing"``: no index at all."""
    try:
        cache_file = dispatcher._cache._cache_file
        if not os.path.exists(cache_file._index_path):
            return "missing"
        return "cached" if cache_file._load_index() else "stale"
    except (AttributeError, OSError, EOFError):  # another numba layout, or an unreadable index: compile
        return "stale"


def needs_compile(states: dict[str, str]) -> bool:
    """Some kernel's cache is stale, or a module has kernels and none of them cached (a fresh install). A
    kernel called only from inside other kernels is compiled into them and never gets an index of its own:
    its ``missing`` alone is no reason to run."""
    by_module: dict[str, list[str]] = {}
    for name, st in states.items():
        by_module.setdefault(name.rsplit(".", 1)[0], []).append(st)
    return any(st == "stale" for st in states.values()) or any("cached" not in v for v in by_module.values())


def _quiet(main, argv: list[str]) -> None:
    """Run a command's ``main`` with its output thrown away (its exit code too: see the module docstring)."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        main(argv)


def _navigation() -> None:
    """The plane (moving trees, a vanishing tree), the city's fleet, the reach tubes of a flight."""
    import dataclasses

    from rrtqx.cli import main
    from rrtqx.experiments.montecarlo import with_disturbance
    from rrtqx.scenario import load_scenario
    from rrtqx_verify.certify.flown import navigation_tubes

    _quiet(main, ["navigate", "rover-di", "--max-time", "4", "--dynamic", "move"])
    _quiet(main, ["navigate", "rover-di", "--max-time", "3", "--dynamic", "vanish"])
    _quiet(main, ["navigate", "uam-city", "--robots", "2", "--max-time", "3"])
    sc = with_disturbance(load_scenario("rover-di"), "bangbang", 0.05)
    navigation_tubes(dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=3.0)), 0,
                     per_family=1)


def _learning_and_truth() -> None:
    """Both learners (one on imperfect data), the ground truth, a certificate, the planner's audit."""
    from rrtqx.scenario import load_scenario
    from rrtqx_verify.certify.learned import certify_learned
    from rrtqx_verify.checks.learn import learn_summary
    from rrtqx_verify.checks.planner import planner_checks
    from rrtqx_verify.truth.summary import riccati_summary

    sc = load_scenario("rover-di-game")
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        learn_summary(sc, "paper", 1, seed=0)
        learn_summary(sc, "consistent", 1, seed=0)
        certify_learned(sc, episodes=1, samples=1)
        riccati_summary(sc)
        _sensing()
        planner_checks(0)


def _sensing() -> None:
    """The consistent learner on a saturated, delayed actuator and a plant with drag, measured with noise."""
    import dataclasses

    from rrtqx.scenario import ActuationSpec, PlantSpec, SensingSpec, load_scenario
    from rrtqx_verify.checks.learn import learn_summary

    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, sensing=SensingSpec(noise_std=0.01), actuation=ActuationSpec(u_max=1.0, delay_steps=1),
                             plant=PlantSpec(drag=0.1, drag_states=(2, 3)))
    learn_summary(sc, "consistent", 1, seed=0)


#: The workloads, each run in its own process (about equal in compile time: 60-75 s each on this machine).
WORKLOADS = {"navigation": _navigation, "learning_and_truth": _learning_and_truth}


def _run(name: str) -> float:
    """One workload in a worker process (one BLAS thread: the workloads run side by side); its wall time."""
    t0 = time.perf_counter()
    WORKLOADS[name]()
    return time.perf_counter() - t0


def compile_kernels(jobs: int = 2) -> dict:
    """Compile what the cache lacks: the workloads in ``jobs`` processes when :func:`needs_compile`.

    Returns
    -------
    dict
        ``kernels`` (how many the packages define), ``cached_before`` and ``cached_after`` (how many the cache
        holds for the current sources), ``not_cached`` (the names it still lacks), ``workloads`` (each one's
        wall time; empty when nothing needed compiling) and ``wall_time_s``.
    """
    t0 = time.perf_counter()
    ks = kernels()
    before = {name: cache_state(d) for name, d in ks}
    walls: dict[str, float] = {}
    if needs_compile(before):
        walls = _run_workloads(jobs)
    after = {name: cache_state(d) for name, d in ks} if walls else before
    return {"kernels": len(ks), "cached_before": sum(st == "cached" for st in before.values()),
            "cached_after": sum(st == "cached" for st in after.values()),
            "not_cached": sorted(n for n, st in after.items() if st != "cached"), "workloads": walls,
            "wall_time_s": time.perf_counter() - t0}


def _run_workloads(jobs: int) -> dict[str, float]:
    """Every workload, ``jobs`` at a time in fresh processes with one BLAS thread each; their wall times."""
    blas = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    saved = {v: os.environ.get(v) for v in blas}
    for v in blas:
        os.environ.setdefault(v, "1")
    try:
        with ProcessPoolExecutor(max_workers=max(1, min(jobs, len(WORKLOADS))), mp_context=get_context("spawn")) as ex:
            return dict(zip(WORKLOADS, ex.map(_run, list(WORKLOADS))))
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old


def main(jobs: int = 2) -> int:
    """``rrtqx-verify compile``: one line saying what the cache holds now and what it took; 1 when a workload
    raised."""
    try:
        r = compile_kernels(jobs)
    except Exception as exc:  # noqa: BLE001 - a workload's failure is reported, in one line
        print(f"rrtqx-verify compile: a workload failed: {type(exc).__name__}: {exc}")
        return 1
    ran = ", ".join(f"{k} {v:.0f} s" for k, v in r["workloads"].items()) or "nothing to compile"
    print(f"compile: {r['cached_after']} of {r['kernels']} kernels cached (before: {r['cached_before']}; the others "
          f"are compiled inside the kernels that call them, or called by no workload); {ran}; "
          f"{r['wall_time_s']:.1f} s in all")
    return 0
