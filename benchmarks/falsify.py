"""The falsifier on held-out rover-di worlds: with the augmentation off, then on.

Ten worlds (seeds ``--first`` .. ``--first + 9``; the tests use none of them), rover-di as shipped
(forest, perception, the consistent learner online, robot radius 0.5, max_time 600 s), piecewise-
constant disturbances ``|d| <= --bound`` held ``--hold`` s. With ``[planner] augmentation = false``
every world gets ``--budget-off`` simulations at most; then with the augmentation (8) on, the same
worlds get ``--budget-on``. Each search stops at its first counterexample. Printed: one row per world
and run (found, simulations, what was violated and when, the least robustness and clearance, wall
time), and last ``RATIO falsified_off=<k>/10 falsified_on=<j>/10 sims_per_s=...``.

Run: ``python benchmarks/falsify.py [--bound 2] [--budget-off 200] [--budget-on 50] [--json OUT.json]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.falsify import falsify_navigation


def _row(seed: int, aug: bool, r: dict) -> str:
    v = r["violation"]
    what = "-" if v is None else f"{v['what']} t={v['time']:.4g}"
    f = lambda x: "-" if x is None else f"{x:.4g}"  # noqa: E731
    return (f"{seed:6d} {'on' if aug else 'off':>4s} {str(r['counterexample']):>6s} {r['simulations']:>5d} "
            f"{what:>26s} {f(r['least_robustness']):>9s} {f(r['least_safety']):>9s} "
            f"{r['timing']['wall_time_s']:>8.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bound", type=float, default=2.0)
    ap.add_argument("--hold", type=float, default=2.0)
    ap.add_argument("--budget-off", type=int, default=200)
    ap.add_argument("--budget-on", type=int, default=50)
    ap.add_argument("--first", type=int, default=2100, help="the first world's seed")
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--json", default=None, help="write every result to this JSON file")
    args = ap.parse_args()
    sc = load_scenario("rover-di")
    seeds = list(range(args.first, args.first + args.worlds))
    results, sims, wall = {"off": {}, "on": {}}, 0, 0.0
    head = (f"{'seed':>6s} {'aug':>4s} {'found':>6s} {'sims':>5s} {'violation':>26s} {'least rob':>9s} "
            f"{'least clr':>9s} {'wall s':>8s}")
    print(f"rover-di, |d| <= {args.bound:g} held {args.hold:g} s, deadline {sc.navigation.max_time:g} s; budget "
          f"{args.budget_off} (augmentation off), {args.budget_on} (on)", flush=True)
    print(head, flush=True)
    for aug, budget in ((False, args.budget_off), (True, args.budget_on)):
        for seed in seeds:
            t0 = time.perf_counter()
            r = falsify_navigation(sc, args.bound, budget, seed, augmentation=aug, hold=args.hold,
                                   progress=lambda k, f: print(f"  [{seed} {'on' if aug else 'off'}] sim {k}: "
                                                               f"best {f:.4g}", file=sys.stderr, flush=True))
            wall += time.perf_counter() - t0
            sims += r["simulations"]
            results["on" if aug else "off"][seed] = r
            print(_row(seed, aug, r), flush=True)
    k = sum(r["counterexample"] for r in results["off"].values())
    j = sum(r["counterexample"] for r in results["on"].values())
    used = [r["simulations"] for r in results["off"].values() if r["counterexample"]]
    print(f"augmentation off: {k}/{len(seeds)} falsified, simulations to the counterexample: {sorted(used)}")
    print(f"augmentation on: {j}/{len(seeds)} falsified within {args.budget_on} simulations each")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({m: {str(s): r for s, r in d.items()} for m, d in results.items()}, fh)
    print(f"RATIO falsified_off={k}/{len(seeds)} falsified_on={j}/{len(seeds)} sims_per_s={sims / wall:.3g}")


if __name__ == "__main__":
    main()
