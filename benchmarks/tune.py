"""``rrtqx-verify tune`` with its default settings: wall time, and whether the chosen constants hold.

Runs :func:`rrtqx_verify.tune.search.tune` (consistent learner, objective events, 48 candidates x 3
seeds, 20 held-out seeds, 4 horizons, process pool of 2) on rover-di-game and paper-vi-b-game,
then on ``--games`` random well-posed games (:func:`rrtqx_verify.checks.randomgames.random_game`: n 2-5,
m 1-3, q 1-2, stable and open-loop unstable, B over two decades, random held disturbances that
change with the seed) with ``--random-trials`` candidates each. A game *succeeds* when the
chosen constants converge at >= 19/20 held-out seeds with fewer events per horizon than the
game's own constants on the same seeds (the verdict of ``tune``). Each line shows the held-out
events per horizon of the chosen constants and of the defaults, and the learner's cost beside
the saddle-point policy's and zero control's on the same seeds.

A game whose every candidate fails a condition (the threshold (41) negative along the saddle-point
trajectory for every beta, say) has no constants inside the conditions; it is counted apart.

Last line: ``RATIO tune_rover_s=... tune_vib_s=... rover_events_ratio=... vib_events_ratio=...
random_success_share=... random_success_share_inside_conditions=...``.

Run: ``python benchmarks/tune.py [--games 10] [--random-trials 24]``.
"""

from __future__ import annotations

import argparse
import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.checks.randomgames import random_game
from rrtqx_verify.tune.search import tune


def _line(name: str, out: dict, wall: float) -> str:
    f = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
    if out["chosen"] is None:
        return f"{name:18s} {wall:6.1f} s  NOTHING FEASIBLE: {out['verdict']['failures'][0]}"
    h, d = out["chosen"]["held_out"], out["defaults_held_out"]
    return (f"{name:18s} {wall:6.1f} s  held-out {h['converged']:>2d}/{h['seeds']} (defaults {d['converged']:>2d}/"
            f"{d['seeds']})  events/horizon {f(h['events_per_horizon']):>7s} (defaults {f(d['events_per_horizon']):>7s})"
            f"  gain {f(h['gain_error']):>9s}  cost {f(h['learner_cost'])} (saddle policy {f(h['saddle_point_cost'])}, "
            f"zero {f(h['zero_control_cost'])})  {'holds' if out['verdict']['holds'] else 'FAILS'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=10)
    ap.add_argument("--first", type=int, default=0, help="seed of the first random game")
    ap.add_argument("--random-trials", type=int, default=24)
    args = ap.parse_args()
    res = {}
    for name in ("rover-di-game", "paper-vi-b-game"):
        t0 = time.perf_counter()
        out = tune(load_scenario(name))
        res[name] = (out, time.perf_counter() - t0)
        print(_line(name, out, res[name][1]), flush=True)
    ok = empty = 0
    for seed in range(args.first, args.first + args.games):
        sc, info = random_game(seed)
        t0 = time.perf_counter()
        out = tune(sc, trials=args.random_trials)
        ok += out["verdict"]["holds"]
        empty += out["chosen"] is None and all(not c["conditions_hold"] for c in out["candidates"])
        tag = f"random-{seed} n{info['n']}m{info['m']}{'u' if info['unstable'] else 's'}"
        print(_line(tag, out, time.perf_counter() - t0), flush=True)

    def ratio(name: str) -> str:
        out = res[name][0]
        r = out["verdict"].get("objective_ratio_to_defaults")
        return "nan" if r is None else f"{r:.4f}"

    share = ok / args.games if args.games else float("nan")
    inside = args.games - empty
    print(f"random games: {ok}/{args.games} hold; {empty} have no constants inside the conditions (every candidate "
          f"fails one); {ok}/{inside} of those that have")
    print(f"RATIO tune_rover_s={res['rover-di-game'][1]:.1f} tune_vib_s={res['paper-vi-b-game'][1]:.1f} "
          f"rover_events_ratio={ratio('rover-di-game')} vib_events_ratio={ratio('paper-vi-b-game')} "
          f"random_success_share={share:.3f} random_success_share_inside_conditions="
          f"{ok / inside if inside else float('nan'):.3f}")


if __name__ == "__main__":
    main()
