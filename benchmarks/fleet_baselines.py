"""The uam-city fleet Monte-Carlo beside its baselines: the learner, zero control and the saddle-point oracle.

The same ``--trials`` fleet trials of ``--robots`` vehicles (trial i on the i-th child seed of
``--seed``: the same cities, endpoints and disturbances) are flown with each controller through
:func:`rrtqx.experiments.montecarlo.run_fleet_montecarlo`: the scenario's learner, ``u = 0``, and the
model-based saddle-point policy of the ground truth (:class:`rrtqx_verify.truth.oracle.OracleFactory`).
Per controller it prints the contact-free trials, the vehicles that reached their goals, the least
per-vehicle reach share, the least separation and building clearance, and the median time to goal
and cost per vehicle (over the vehicles that reached). ``--results DIR`` streams each controller's
rows to ``DIR/<controller>.jsonl`` (a run started again resumes there).

Run: ``python benchmarks/fleet_baselines.py [--robots 32] [--trials 20] [--workers 2] [--results DIR]``.
Last line: ``RATIO reach_learner=... reach_zero=... reach_oracle=... contact_free_learner=...`` (shares).
"""

from __future__ import annotations

import argparse
import os
import statistics

from rrtqx.experiments.montecarlo import run_fleet_montecarlo
from rrtqx.scenario import load_scenario
from rrtqx_verify.truth.oracle import OracleFactory


def _summary(out: dict) -> dict:
    tot, rows = out["totals"], out["trials"]
    veh = [v for r in rows for v in r["vehicles"]]
    reached = [v for v in veh if v["reached_goal"]]
    med = (lambda xs: statistics.median(xs) if xs else None)
    return {"contact_free": tot["collision_free"] / tot["trials"], "reached": len(reached), "vehicles": len(veh),
            "least_share": min(tot["vehicle_reach_share"]), "min_separation": tot["min_separation"],
            "min_clearance": tot["min_clearance"], "time_to_goal": med([v["time_to_goal"] for v in reached]),
            "cost": med([v["total_cost"] for v in reached]), "escapes": sum(v.get("escapes", 0) for v in veh)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=32)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--results", default=None, metavar="DIR", help="stream rows to DIR/<controller>.jsonl")
    a = ap.parse_args()
    sc = load_scenario("uam-city")
    ctls = {"learner": "learner", "zero": "zero", "oracle": OracleFactory()}
    summ = {}
    for name, ctl in ctls.items():
        res = None if a.results is None else os.path.join(a.results, f"{name}.jsonl")
        out = run_fleet_montecarlo(sc, a.trials, a.robots, a.seed, workers=a.workers, controller=ctl, results=res)
        summ[name] = s = _summary(out)
        goal = (f"median time to goal {s['time_to_goal']:.1f} s  median cost {s['cost']:.4g}" if s["reached"]
                else "no vehicle reached its goal")
        print(f"{name:8s} contact-free {s['contact_free']:.2f}  reached {s['reached']}/{s['vehicles']}  least share "
              f"{s['least_share']:.2f}  least separation {s['min_separation']:.3f} m  least clearance "
              f"{s['min_clearance']:.3f} m  {goal}  escapes {s['escapes']}", flush=True)
    print("RATIO " + " ".join(f"reach_{n}={s['reached'] / s['vehicles']:.3f}" for n, s in summ.items()) + " "
          + " ".join(f"contact_free_{n}={s['contact_free']:.3f}" for n, s in summ.items()))


if __name__ == "__main__":
    main()
