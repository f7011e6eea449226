"""Navigation under every disturbance family at one bound: rover-di and paper-vi-b, N trials each.

For each preset and family (the paper's sine, bounded random, band-limited random, bang-bang and the
game's maximiser, :mod:`rrtqx_verify.truth.adversary`) the same N trials (trial i: the i-th child of
``SeedSequence(seed)``: its own forest, endpoints, planner samples and learner weights) are flown
inside ``|d| <= bound``, and the table gives collision-free and reached counts, stalled trials (no
input applied at all: zero input energy), BVP timeouts, the least clearance and the largest kinodynamic distance.
The baselines fly the sine and the maximiser on the first ``--baseline-trials`` of the same worlds:
zero control (which on rover-di never leaves its start, so it runs to ``max_time``) and the
saddle-point oracle (the model-based optimum, :mod:`rrtqx_verify.truth.oracle`).

    python benchmarks/families.py [--trials 100] [--baseline-trials 10] [--bound 0.3] [--seed 7] [--json out.json]

Last line: ``RATIO <preset>_<family>_reached=k/N ...`` for every preset and family.
"""

from __future__ import annotations

import argparse
import json
import time

from rrtqx.experiments.montecarlo import run_montecarlo
from rrtqx.scenario import load_scenario
from rrtqx.sim.disturbance import with_disturbance
from rrtqx_verify.truth.adversary import MaximiserFactory
from rrtqx_verify.truth.oracle import OracleFactory

PRESETS = ("rover-di", "paper-vi-b")
OPEN_LOOP = ("sine", "uniform", "bandlimited", "bangbang")


def family_rows(preset: str, trials: int, bound: float, seed: int, label: str, families) -> list[dict]:
    """One row per family: the same ``trials`` worlds flown under each by the controller ``label``."""
    controller = OracleFactory() if label == "oracle" else label
    sc = with_disturbance(load_scenario(preset), None, bound)
    rows = []
    for fam in families:
        t0 = time.perf_counter()
        mc = run_montecarlo(sc, trials, seed=seed, families=(fam,), controller=controller)
        name = next(iter(mc["totals_by_family"]))
        tr = mc["trials"]
        rows.append({"preset": preset, "controller": label, "family": name, "trials": trials,
                     "collision_free": mc["totals"]["collision_free"], "reached": mc["totals"]["reached_goal"],
                     "stalled": sum(1 for r in tr if not r["input_energy"] > 0.0),
                     "bvp_timeouts": sum(r["bvp_timeouts"] for r in tr),
                     "min_clearance": mc["totals"]["min_clearance"],
                     "max_kinodynamic_distance": max(r["max_kinodynamic_distance"] for r in tr),
                     "failed_trials": [{"trial": r["trial"], "collisions": r["collisions"],
                                        "min_clearance": r["min_clearance"], "reached_goal": r["reached_goal"],
                                        "status": r["status"]}
                                       for r in tr if r["collisions"] or not r["reached_goal"]],
                     "wall_s": time.perf_counter() - t0})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--baseline-trials", type=int, default=10)
    ap.add_argument("--bound", type=float, default=0.3)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--presets", default=",".join(PRESETS))
    ap.add_argument("--families", default=",".join(OPEN_LOOP + ("maximiser",)),
                    help="families of the learner's rows (the baselines fly sine and maximiser)")
    ap.add_argument("--baselines", default="oracle,zero", help="baseline controllers ('' for none)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    rows = []
    for preset in args.presets.split(","):
        fams = tuple(MaximiserFactory() if f == "maximiser" else f for f in args.families.split(","))
        rows += family_rows(preset, args.trials, args.bound, args.seed, "learner", fams)
        for base in filter(None, args.baselines.split(",")):
            rows += family_rows(preset, args.baseline_trials, args.bound, args.seed, base, ("sine", MaximiserFactory()))
    head = (f"{'preset':11s} {'controller':10s} {'family':11s} {'collision-free':>14s} {'reached':>8s} {'stalled':>7s} "
            f"{'BVP timeouts':>12s} {'min clear':>9s} {'max D_kin':>9s} {'wall s':>7s}")
    print(f"bound |d| <= {args.bound:g}, {args.trials} trials per row, seed {args.seed}")
    print(head)
    for r in rows:
        n = r["trials"]
        print(f"{r['preset']:11s} {r['controller']:10s} {r['family']:11s} {r['collision_free']:>10d}/{n:<3d} "
              f"{r['reached']:>4d}/{n:<3d} {r['stalled']:>7d} {r['bvp_timeouts']:>12d} {r['min_clearance']:>9.3f} "
              f"{r['max_kinodynamic_distance']:>9.3f} {r['wall_s']:>7.0f}")
    for r in rows:
        for f in r["failed_trials"]:
            print(f"  {r['preset']} {r['controller']} {r['family']}: trial {f['trial']} collisions {f['collisions']} "
                  f"min clearance {f['min_clearance']:.3f} reached {f['reached_goal']} status {f['status']}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    print("RATIO " + " ".join(f"{r['preset'].replace('-', '_')}_{r['controller']}_{r['family']}_reached="
                              f"{r['reached']}/{r['trials']}" for r in rows))


if __name__ == "__main__":
    main()
