"""Run independent tasks serially, on a local process pool, or on a Dask cluster.

Every task carries its own :class:`numpy.random.SeedSequence` child (spawned per trial or per
sweep chunk from one root), and results come back in task order, so the three executors give
the same results, bit for bit; only wall-clock measurements differ (the callers keep them under
a ``timing`` key).

``serial``
    A plain loop in this process.
``process`` (default)
    :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method (no fork of
    a process that holds threads or compiled state), kept for the process's later calls of the same
    size (a worker's imports and compiled kernels load once).  Each worker's BLAS gets ``cores // workers``
    threads (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``, unless the user set
    them): two workers whose BLAS each start a thread per core oversubscribe the machine (measured:
    fleet trials of uam-city ran 4.2-5.2x real time that way, 11.7-12.2x with one thread each).
``dask``
    :mod:`dask.distributed` (the optional extra ``dask``): a :class:`~dask.distributed.Client` on
    ``scheduler`` when given, else on a fresh :class:`~dask.distributed.LocalCluster` with
    ``workers`` single-threaded worker processes, closed afterwards.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from rrtqx.errors import ParameterError

__all__ = ["EXECUTORS", "map_tasks"]

EXECUTORS = ("serial", "process", "dask")


def map_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], *, executor: str = "process", workers: int = 2,
              scheduler: str | None = None, progress: Callable[[int], None] | None = None,
              done: dict[int, Any] | None = None, on_result: Callable[[int, Any], None] | None = None) -> list:
    """``[fn(t) for t in tasks]`` on the chosen executor, in task order.

    Parameters
    ----------
    fn : callable
        A module-level function (picklable).
    tasks : sequence
        Its arguments, one per task (picklable).
    executor : {"serial", "process", "dask"}
    workers : int
        Worker processes (process pool or LocalCluster), >= 1.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); only with ``"dask"``.
    progress : callable, optional
        Called with 1 every time a task finishes (and once at the start with the number of ``done``).
    done : dict, optional
        Results already known, by task index (a resumed run): those tasks are not run again.
    on_result : callable, optional
        Called with ``(index, result)`` the moment each task that runs finishes, in the order they finish
        (before ``progress``).

    Returns
    -------
    list
        The results, in the order of ``tasks``.

    Raises
    ------
    ParameterError
        Unknown executor, ``workers < 1``, a scheduler without ``"dask"``, or Dask not installed.
    """
    if executor not in EXECUTORS:
        raise ParameterError(f"--executor: expected one of {', '.join(EXECUTORS)}; found {executor!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"--workers: expected a positive integer; found {workers!r}")
    if scheduler is not None and executor != "dask":
        raise ParameterError("--scheduler: only with --executor dask")
    tasks = list(tasks)
    results: list = [None] * len(tasks)
    known = dict(done or {})
    for i, r in known.items():
        results[i] = r
    todo = [i for i in range(len(tasks)) if i not in known]
    if known and progress is not None:
        progress(len(known))

    def finished(i: int, r: Any) -> None:
        results[i] = r
        if on_result is not None:
            on_result(i, r)
        if progress is not None:
            progress(1)

    if not todo:
        return results
    if executor == "serial" or (executor == "process" and (workers == 1 or len(todo) <= 1)):
        for i in todo:
            finished(i, fn(tasks[i]))
    elif executor == "process":
        _map_process(fn, tasks, todo, workers, finished)
    else:
        _map_dask(fn, tasks, todo, workers, scheduler, finished)
    return results


def _map_process(fn, tasks, todo, workers, finished) -> None:
    n = min(workers, len(todo))
    with _blas_threads(n):  # the workers are spawned at submit time and keep this environment
        key = (n, *(os.environ.get(v) for v in _BLAS_VARS))
        pool = _pool(key)
        try:
            futs = {pool.submit(fn, tasks[i]): i for i in todo}
        except BaseException:
            _drop(key, pool)
            raise
    try:
        for f in as_completed(futs):
            finished(futs[f], f.result())
    except BaseException:
        _drop(key, pool)
        raise


def _drop(key: tuple, pool: ProcessPoolExecutor) -> None:
    """Interrupted (a time limit, Ctrl-C) or a task failed: forget the pool and stop its workers now."""
    _POOLS.pop(key, None)
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for pr in procs:
        pr.terminate()


#: the process pools of this process, by size and the BLAS threads their workers get: kept between calls,
#: so that a worker imports the package and loads its compiled kernels once per process, not once per
#: call (a report runs a dozen Monte-Carlo batches); a pool that failed or was interrupted is dropped
_POOLS: dict[tuple, ProcessPoolExecutor] = {}


def _pool(key: tuple) -> ProcessPoolExecutor:
    pool = _POOLS.get(key)
    if pool is None or getattr(pool, "_broken", False) or getattr(pool, "_shutdown_thread", False):
        pool = _POOLS[key] = ProcessPoolExecutor(max_workers=key[0], mp_context=multiprocessing.get_context("spawn"))
    return pool


#: the thread-count variables of the BLAS libraries numpy and scipy may load
_BLAS_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def _blas_threads(workers: int):
    """Give child processes started inside the block ``cores // workers`` BLAS threads (variables the
    user set are kept)."""
    per = str(max(1, (os.cpu_count() or 1) // max(1, workers)))
    set_here = [v for v in _BLAS_VARS if v not in os.environ]
    for v in set_here:
        os.environ[v] = per
    try:
        yield
    finally:
        for v in set_here:
            os.environ.pop(v, None)


def _map_dask(fn, tasks, todo, workers, scheduler, finished) -> None:
    try:
        from dask.distributed import Client, LocalCluster, as_completed as d_as_completed
    except ImportError:  # pragma: no cover - the extra is installed in the dev venv
        raise ParameterError("--executor dask: dask.distributed is not installed (pip install 'rrtqx[dask]')") from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=40)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParameterError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        # a worker that dies takes its running tasks with it: the scheduler runs them again on another worker,
        # and each future still completes once (nothing lost, nothing twice)
        futs = client.map(fn, [tasks[i] for i in todo], pure=False)
        index = {f.key: i for i, f in zip(todo, futs)}
        for f in d_as_completed(futs):
            finished(index[f.key], f.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
