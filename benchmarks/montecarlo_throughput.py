"""Monte-Carlo throughput in trials per minute: the process pool against a Dask cluster on this machine.

Starts a Dask scheduler and ``--workers`` single-threaded workers as the ``dask`` command does (the
set-up a cluster user has), runs ``rrtqx montecarlo SCENARIO --trials N`` on it with its rows streamed
to a results file, runs the same trials on the process pool with as many workers, and checks that the
two JSON outputs agree outside ``timing``. Both runs start with the compiled kernels cached (one warm-up
trial first).

Usage: ``python benchmarks/montecarlo_throughput.py [--scenario rover-di] [--trials 20] [--workers 2]``.
Last line: ``RATIO trials_per_min_process=... trials_per_min_dask=... same_json=...``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DASK = str(Path(sys.executable).with_name("dask"))


def _run(cmd: list[str], cwd: Path) -> tuple[dict, float]:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        sys.exit(f"montecarlo_throughput: {' '.join(cmd[3:])} failed: {r.stderr.strip().splitlines()[-1]}")
    return json.loads(r.stdout), wall


def _cluster(tmp: Path, workers: int) -> tuple[str, list]:
    sfile = tmp / "scheduler.json"
    log = open(tmp / "cluster.log", "w")
    procs = [subprocess.Popen([DASK, "scheduler", "--scheduler-file", str(sfile), "--no-dashboard", "--port", "0"],
                              stdout=log, stderr=log)]
    while not (sfile.exists() and sfile.stat().st_size):
        time.sleep(0.1)
    procs += [subprocess.Popen([DASK, "worker", "--scheduler-file", str(sfile), "--nthreads", "1", "--no-dashboard"],
                               stdout=log, stderr=log) for _ in range(workers)]
    from distributed import Client

    with Client(scheduler_file=str(sfile), timeout=30) as c:
        c.wait_for_workers(workers, timeout=120)
        return c.scheduler.address, procs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="rover-di")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    base = [sys.executable, "-m", "rrtqx.cli", "montecarlo", args.scenario, "--seed", str(args.seed), "--json",
            "--workers", str(args.workers)]
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        _run(base[:-2] + ["--trials", "1", "--executor", "serial"], tmp)  # warm the compiled kernels
        pool, wall_p = _run(base + ["--trials", str(args.trials)], tmp)
        address, procs = _cluster(tmp, args.workers)
        try:
            dask, wall_d = _run(base + ["--trials", str(args.trials), "--executor", "dask", "--scheduler", address,
                                        "--results", str(tmp / "rows.jsonl")], tmp)
        finally:
            for p in procs:
                p.kill()
    same = {k: v for k, v in pool.items() if k != "timing"} == {k: v for k, v in dask.items() if k != "timing"}
    rp, rd = 60 * args.trials / wall_p, 60 * args.trials / wall_d
    for name, out, wall, rate in (("process", pool, wall_p, rp), ("dask", dask, wall_d, rd)):
        tt = out["totals"]
        print(f"{name:8s}: {args.trials} trials of {args.scenario} on {args.workers} workers in {wall:.1f} s "
              f"(command wall, start-up included): {rate:.1f} trials/min; reached {tt['reached_goal']}, "
              f"collision-free {tt['collision_free']}")
    print(f"the two outputs {'agree' if same else 'DIFFER'} outside timing")
    print(f"RATIO trials_per_min_process={rp:.2f} trials_per_min_dask={rd:.2f} same_json={int(same)}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
