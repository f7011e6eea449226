"""Benchmark: real-time factor of one paper-vi-b navigation and throughput of the Figure 5 sweep.

Real-time factor = simulated seconds / wall seconds of one navigation (planning included),
median over seeds 0, 1, 2 in this process. Sweep throughput = single-BVP runs per wall second
of ``run_sweep`` (process pool, 2 workers; a 72 x 10 grid unless ``--full``).

    python benchmarks/navigation.py [--full]

Last line: ``RATIO realtime_factor=... sweep_runs_per_s=...``.
"""

from __future__ import annotations

import statistics
import sys

from rrtqx.experiments.sweep import run_sweep
from rrtqx.navigation import navigate
from rrtqx.scenario import load_scenario


def main() -> None:
    sc = load_scenario("paper-vi-b")
    navigate(sc, 0, record=False)  # warm the compiled kernels
    rtf = []
    print(f"{'seed':>4} {'sim s':>8} {'wall s':>8} {'plan s':>8} {'RTF':>7} reached")
    for seed in (0, 1, 2):
        r = navigate(sc, seed, record=False)
        t = r.timing
        rtf.append(t["real_time_factor"])
        print(f"{seed:>4} {r.sim_time:8.1f} {t['wall_time_s']:8.2f} {t['planning_wall_time_s']:8.2f} "
              f"{t['real_time_factor']:7.1f} {r.reached_goal}")
    beta_steps = 40 if "--full" in sys.argv else 10
    out = run_sweep(sc, 72, beta_steps, 0, executor="process", workers=2)
    rps = out["timing"]["runs_per_s"]
    print(f"sweep: {out['settings']['runs']} runs in {out['timing']['wall_time_s']:.1f} s "
          f"(process pool, 2 workers): {rps:.1f} runs/s")
    print(f"RATIO realtime_factor={statistics.median(rtf):.2f} sweep_runs_per_s={rps:.1f}")


if __name__ == "__main__":
    main()
