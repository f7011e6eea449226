"""Monte-Carlo trials on a real Dask cluster, and runs that stop half-way.

A scheduler and two workers are started here as the ``dask`` command starts them (workers without a
nanny, so that a killed worker stays dead). ``rrtqx montecarlo --executor dask --scheduler ...``
streams its rows to a results file. Killing a worker mid-run loses no trial and counts none twice;
killing the command itself mid-run and starting it again on the same file resumes it. Each gives the
JSON of the same trials run in one process (which the process pool gives too), outside ``timing``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

SCENARIO, TRIALS, SEED = "paper-vi-b", 5, 5
DASK = str(Path(sys.executable).with_name("dask"))


def _command(results: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "rrtqx.cli", "montecarlo", SCENARIO, "--trials", str(TRIALS), "--seed", str(SEED),
            "--results", str(results), "--json", *extra]


def _trial_lines(path: Path) -> list[int]:
    """The trial index of every complete row line of a results file."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text().split("\n")[1:]:
        try:
            out.append(json.loads(line)["trial"])
        except (json.JSONDecodeError, KeyError):
            pass
    return out


def _wait_for(cond, timeout: float, what: str) -> None:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


def _without_timing(out: dict) -> dict:
    out = dict(out)
    assert out.pop("timing")
    return out


@pytest.fixture(scope="module")
def reference() -> dict:
    """The same trials run one after the other in this process (no results file), as the command prints them
    (the process pool gives the same: tests/test_experiments.py)."""
    from rrtqx.experiments.montecarlo import run_montecarlo
    from rrtqx.io import dumps_json
    from rrtqx.scenario import load_scenario

    out = run_montecarlo(load_scenario(SCENARIO), TRIALS, SEED, executor="serial")
    return _without_timing(json.loads(dumps_json(out)))


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two single-threaded workers; yields (address, worker processes)."""
    from distributed import Client

    sfile = tmp_path / "scheduler.json"
    log = open(tmp_path / "cluster.log", "w")
    procs = [subprocess.Popen([DASK, "scheduler", "--scheduler-file", str(sfile), "--no-dashboard", "--port", "0"],
                              stdout=log, stderr=log, cwd=tmp_path)]
    try:
        _wait_for(lambda: sfile.exists() and sfile.stat().st_size > 0, 60, "the scheduler's file")
        workers = [subprocess.Popen([DASK, "worker", "--scheduler-file", str(sfile), "--nthreads", "1", "--no-nanny",
                                     "--no-dashboard", "--name", f"w{k}"], stdout=log, stderr=log, cwd=tmp_path)
                   for k in range(2)]
        procs += workers
        with Client(scheduler_file=str(sfile), timeout=30) as client:
            client.wait_for_workers(2, timeout=120)
            address = client.scheduler.address
        yield address, workers
    finally:
        for p in procs:  # nothing to keep: no graceful close (a worker would first finish a dead client's task)
            if p.poll() is None:
                p.kill()
            p.wait(timeout=20)
        log.close()


@pytest.mark.slow
def test_a_worker_killed_mid_run_loses_nothing_and_counts_nothing_twice(cluster, reference, tmp_path):
    address, workers = cluster
    res = tmp_path / "rows.jsonl"
    run = subprocess.Popen(_command(res, "--executor", "dask", "--scheduler", address), stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    _wait_for(lambda: len(_trial_lines(res)) >= 1 or run.poll() is not None, 300, "the first finished trial")
    at_kill = len(_trial_lines(res))
    assert at_kill < TRIALS - 1, "the run finished before a worker could be killed mid-run"
    workers[0].send_signal(signal.SIGKILL)
    workers[0].wait(timeout=20)
    out, err = run.communicate(timeout=600)
    assert run.returncode == 0, err[-2000:]
    assert _without_timing(json.loads(out)) == reference
    lines = _trial_lines(res)
    assert sorted(lines) == list(range(TRIALS))  # every trial once in the stream: nothing lost, nothing twice


@pytest.mark.slow
def test_an_interrupted_run_resumes_from_its_results_file(cluster, reference, tmp_path):
    address, _ = cluster
    res = tmp_path / "rows.jsonl"
    cmd = _command(res, "--executor", "dask", "--scheduler", address)
    run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path)
    _wait_for(lambda: len(_trial_lines(res)) >= 2 or run.poll() is not None, 300, "two finished trials")
    os.kill(run.pid, signal.SIGKILL)
    run.wait(timeout=20)
    before = _trial_lines(res)
    assert 2 <= len(before) < TRIALS, before
    with open(res, "a") as fh:  # the interruption may also cut a line short
        fh.write('{"trial": ')
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert _without_timing(json.loads(r.stdout)) == reference
    after = _trial_lines(res)
    assert after[:len(before)] == before and sorted(after) == list(range(TRIALS))  # the done trials were not run again


def test_a_results_file_of_another_run_is_refused(tmp_path):
    res = tmp_path / "rows.jsonl"
    res.write_text(json.dumps({"format": "rrtqx-trials/1", "command": "montecarlo", "scenario": SCENARIO,
                               "seed": SEED + 1}) + "\n")
    before = res.read_bytes()
    r = subprocess.run(_command(res, "--executor", "serial"), capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 2 and "--results" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert res.read_bytes() == before  # nothing of another run's file is overwritten
