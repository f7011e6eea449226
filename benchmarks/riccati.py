"""Time the game Riccati ODE (11) backends: CasADi (cvodes), scipy (DOP853), expm (Davison-Maki).

Cases: the paper-vi-b preset (n = 4) and random systems with n = 10 and n = 20, each on the
default output grid (spacing 0.01 s). Reported: the first call (CasADi builds its integrator)
and the median of repeated warm calls. The last line is ``RATIO casadi_vs_scipy=...``: the scipy
time over the CasADi time (warm, n = 4); above 1 means CasADi is faster.

Run: ``python benchmarks/riccati.py [--repeats 7]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time


sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

from rrtqx.scenario import load_scenario  # noqa: E402
from rrtqx_verify.truth.riccati import BACKENDS, _casadi_integrator, default_grid, solve_riccati  # noqa: E402
from systems import random_game  # noqa: E402


def timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    cases = [("paper-vi-b (n=4)", load_scenario("paper-vi-b").problem),
             ("random n=10", random_game(seed=10, n=10, m=3, q=2, gamma=50.0, T=10.0)),
             ("random n=20", random_game(seed=20, n=20, m=4, q=2, gamma=80.0, T=10.0))]
    rows = []
    warm_n4 = {}
    for label, p in cases:
        grid = default_grid(p.T)
        for b in BACKENDS:
            _casadi_integrator.cache_clear()
            cold = timed(lambda: solve_riccati(p, grid, backend=b, check_escape=False))
            warm = statistics.median(timed(lambda: solve_riccati(p, grid, backend=b, check_escape=False))
                                     for _ in range(args.repeats))
            rows.append((label, b, cold, warm))
            if label.startswith("paper"):
                warm_n4[b] = warm
    print(f"{'case':20s} {'backend':8s} {'first call [ms]':>16s} {'warm median [ms]':>17s}")
    for label, b, cold, warm in rows:
        print(f"{label:20s} {b:8s} {cold * 1e3:16.2f} {warm * 1e3:17.2f}")
    for label, _ in cases:
        best = min((r for r in rows if r[0] == label), key=lambda r: r[3])
        print(f"fastest warm backend for {label}: {best[1]}")
    print(f"RATIO casadi_vs_scipy={warm_n4['scipy'] / warm_n4['casadi']:.2f}")


if __name__ == "__main__":
    main()
