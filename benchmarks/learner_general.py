"""How the consistent learner generalises: random well-posed games, two protocols, with baselines.

Draws ``--games`` games with :func:`rrtqx_verify.checks.randomgames.random_game` (n 2-5, m 1-3, q 1-2,
stable and open-loop unstable, B scaled over two decades, T not a multiple of dt, gamma 1.5-3 x
max(gamma_T, gamma*), a disturbance that excites L) and runs the consistent learner with its
defaults on each:

* ``episodes``: at most ``--episodes`` episodes from x0; converged when the control actor's gain
  error is <= 0.10 (time average) and <= 0.05 (integrated) and the disturbance actor's <= 0.20;
* ``online``: one continuous run of ``--horizons`` horizons without resets; the first horizon whose
  actor gain error is <= 0.10.

Beside each learned cost: the saddle-point policy and zero control from the same state under the
same disturbance (:mod:`rrtqx_verify.truth.baselines`). Last line: ``RATIO converged_share=...
online_share=...``.

Run: ``python benchmarks/learner_general.py [--games 50] [--episodes 8] [--horizons 10]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from rrtqx_verify.checks.learn import learn_summary
from rrtqx_verify.checks.randomgames import random_game


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=50)
    ap.add_argument("--first", type=int, default=0, help="seed of the first game")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--horizons", type=int, default=10)
    args = ap.parse_args()
    conv = online = 0
    walls, rows = [], []
    print(f"{'seed':>4} {'n':>2} {'m':>2} {'q':>2} {'plant':>8} {'T':>6} | {'gain':>8} {'integr':>8} {'dist':>8} "
          f"{'ok':>3} | {'online':>6} | {'cost':>9} {'saddle':>9} {'zero u':>9} | {'wall s':>6}")
    for seed in range(args.first, args.first + args.games):
        sc, info = random_game(seed)
        t0 = time.perf_counter()
        a = learn_summary(sc, "consistent", args.episodes, seed=seed)
        walls.append(time.perf_counter() - t0)
        b = learn_summary(sc, "consistent", args.horizons, seed=seed, protocol="online")
        ok = a["verdict"]["converged"]
        first = b["verdict"].get("first_horizon_within_gain_threshold")
        conv += ok
        online += first is not None
        base = a.get("baselines") or {}
        f = lambda v: "-" if v is None else f"{v:.2e}"  # noqa: E731
        g = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
        print(f"{seed:>4} {info['n']:>2} {info['m']:>2} {info['q']:>2} {'unstable' if info['unstable'] else 'stable':>8} "
              f"{info['T']:6.2f} | {f(a['gain_error']):>8} {f(a['gain_error_integrated']):>8} "
              f"{f(a['disturbance_gain_error']):>8} {'yes' if ok else 'NO':>3} | {str(first):>6} | {g(a['cost']):>9} "
              f"{g(base.get('saddle_point_cost')):>9} {g(base.get('zero_control_cost')):>9} | {walls[-1]:6.2f}")
        if not ok:
            print("      " + "; ".join(a["verdict"]["failures"]))
        rows.append(a)
    n = args.games
    errs = [r["gain_error"] for r in rows if r["gain_error"] is not None]
    print(f"\nconverged (episodes <= {args.episodes}): {conv}/{n}; online within {args.horizons} horizons: {online}/{n}")
    if errs:
        print(f"gain error: median {statistics.median(errs):.2e}, max {max(errs):.2e}; "
              f"wall per {args.episodes}-episode run: median {statistics.median(walls):.2f} s")
    zero_close = sum(1 for r in rows if r.get("baselines") and r["cost"] is not None
                     and r["baselines"]["zero_control_cost"] is not None
                     and r["baselines"]["zero_control_cost"] <= 1.05 * r["cost"])
    print(f"games where zero control costs within 5% of the learned policy: {zero_close}/{n}")
    print(f"RATIO converged_share={conv / n:.3f} online_share={online / n:.3f}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
