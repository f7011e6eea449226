"""Real-time factor of fleets of four vehicles in uam-city (the issue's >= 5x for a 4-vehicle run).

Each trial flies 4 vehicles (own RRT^X, own online learner) through one random city until every one
has reached its goal; its real-time factor is simulated seconds over wall seconds for the whole fleet.
Measured one trial at a time (``serial``) and on the 2-worker process pool that ``rrtqx montecarlo``
uses by default (two trials at once on the two cores).

Usage: ``python benchmarks/fleet.py [--trials 10] [--seed 0]``.
Last line: ``RATIO fleet_min_real_time_factor=... fleet_median_real_time_factor=... fleet_pool_min_real_time_factor=...``.
"""

from __future__ import annotations

import argparse
import statistics

from rrtqx.experiments.montecarlo import run_fleet_montecarlo
from rrtqx.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    sc = load_scenario("uam-city")
    run_fleet_montecarlo(sc, 1, 4, args.seed + 1000, executor="serial")  # warm the compiled kernels
    ser = run_fleet_montecarlo(sc, args.trials, 4, args.seed, executor="serial")
    pool = run_fleet_montecarlo(sc, args.trials, 4, args.seed, executor="process", workers=2)
    for name, out in (("serial", ser), ("process x2", pool)):
        r = out["timing"]["trial_real_time_factor"]
        tt = out["totals"]
        print(f"{name:10s}: {args.trials} trials, real-time factor min {min(r):.2f} median {statistics.median(r):.2f} "
              f"max {max(r):.2f}; collision-free {tt['collision_free']}, all reached {tt['all_reached']}, "
              f"wall {out['timing']['wall_time_s']:.1f} s")
    rs, rp = ser["timing"]["trial_real_time_factor"], pool["timing"]["trial_real_time_factor"]
    print(f"RATIO fleet_min_real_time_factor={min(rs):.2f} fleet_median_real_time_factor={statistics.median(rs):.2f} "
          f"fleet_pool_min_real_time_factor={min(rp):.2f}")


if __name__ == "__main__":
    main()
