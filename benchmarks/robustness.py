"""Time the attenuation certificate of a gain and the reach tube of a BVP; check the tubes' soundness.

Cases: the saddle-point gain K*(t) of rover-di-game (n = 4, a 401-point gain table) and of the
6-state game of uam-city (n = 6), and zero control. Reported: the median over ``--repeats`` calls of one
certificate at the scenario's gamma (the closed-loop game Riccati equation over [0, T]), of the least
certified gamma (bisection), and of the two simulations that check a certificate (its worst case, and
24 sampled disturbances simulated together).

Reach tubes (``rrtqx_verify.certify.tube``): one navigation each of rover-di (n = 4) and uam-city
(n = 6) under a bang-bang disturbance at the paper's bound 0.3; every BVP's tube is timed, and
``--per-family`` sequences of every family (sine, uniform, band-limited, bang-bang), the flown one and the
worst one are simulated through every BVP and must stay inside (hundreds of trajectories per preset).

The last line is ``RATIO certificate_ms=... gamma_min_ms=... tube_ms_n4=... tube_ms_n6=... tube_outside=...
tube_tightness=...`` (rover-di-game's K*; the tubes' median time per BVP, the trajectories outside, the
median of bound over largest sampled).

Run: ``python benchmarks/robustness.py [--repeats 7] [--per-family 8]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from rrtqx.scenario import load_scenario
from rrtqx_verify.certify.attenuation import (GainSchedule, certify, sampled_costs, smallest_certified_gamma,
                                              worst_case_cost)
from rrtqx_verify.certify.learned import signal_family
from rrtqx_verify.truth.riccati import solve_riccati


def median_ms(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def _game(name: str):
    sc = load_scenario(name)
    if sc.game is None:  # uam-city: the game from its start to its goal
        from rrtqx.scenario import GameSpec

        nav = sc.navigation
        sc = dataclasses.replace(sc, game=GameSpec(x0=np.asarray(nav.start), x_r=np.asarray(nav.goal)))
    return sc


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-family", type=int, default=8, help="sampled sequences per family and BVP")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rows = []
    for name in ("rover-di-game", "uam-city"):
        sc = _game(name)
        p = sc.problem
        grid = np.linspace(0.0, p.T, 401)
        sol = solve_riccati(p, grid)
        x0 = sc.game.x0 - sc.game.x_r
        sig = signal_family(sc, 24, 0)
        for label, K in (("K*", GainSchedule(grid, np.array([p.R_inv @ p.B.T @ P for P in sol.P]))),
                         ("zero", GainSchedule.constant(np.zeros((p.m, p.n)), p.T))):
            c = certify(p, K)
            row = {"case": f"{name} (n={p.n}) {label}", "certified": c.certified,
                   "certificate_ms": median_ms(lambda: certify(p, K), args.repeats),
                   "gamma_min_ms": median_ms(lambda: smallest_certified_gamma(p, K), max(1, args.repeats // 3))}
            if c.certified:
                row["worst_case_ms"] = median_ms(lambda: worst_case_cost(p, K, c, x0), max(1, args.repeats // 3))
                row["sampled_24_ms"] = median_ms(lambda: sampled_costs(p, K, p.gamma, x0, sig), 1)
            rows.append(row)
    print(f"{'case':28s} {'certified':>9s} {'certificate ms':>14s} {'gamma_min ms':>12s} {'worst case ms':>13s} "
          f"{'24 sampled ms':>13s}")
    for r in rows:
        f = lambda k: f"{r[k]:.1f}" if k in r else "-"  # noqa: E731
        print(f"{r['case']:28s} {str(r['certified']):>9s} {f('certificate_ms'):>14s} {f('gamma_min_ms'):>12s} "
              f"{f('worst_case_ms'):>13s} {f('sampled_24_ms'):>13s}")
    tubes = [_tubes(name, args.per_family) for name in ("rover-di", "uam-city")]
    print(f"\n{'reach tubes':28s} {'BVPs':>5s} {'steps':>6s} {'median ms':>9s} {'max ms':>7s} {'trajectories':>12s} "
          f"{'outside':>7s} {'tightness':>9s} {'yes/no/unknown':>15s}")
    for t in tubes:
        c = t["counts"]
        print(f"{t['case']:28s} {t['bvps']:>5d} {t['steps']:>6d} {t['median_ms']:>9.2f} {t['max_ms']:>7.2f} "
              f"{t['trajectories']:>12d} {t['outside']:>7d} {t['tightness']:>9.3f} "
              f"{c['yes']:>7d}/{c['no']}/{c['unknown']}")
    r = rows[0]
    print(f"RATIO certificate_ms={r['certificate_ms']:.2f} gamma_min_ms={r['gamma_min_ms']:.1f} "
          f"tube_ms_n4={tubes[0]['median_ms']:.2f} tube_ms_n6={tubes[1]['median_ms']:.2f} "
          f"tube_outside={sum(t['outside'] for t in tubes)} tube_tightness={tubes[0]['tightness']:.3f}")


def _tubes(name: str, per_family: int) -> dict:
    """One navigation of ``name`` under a bang-bang disturbance at 0.3: every BVP's tube timed and checked."""
    from rrtqx.navigation import navigate
    from rrtqx.sim.disturbance import with_disturbance
    from rrtqx.sim.plant import LinearPlant
    from rrtqx_verify.certify.tube import reach_tube, tube_soundness, tube_verdict

    sc = with_disturbance(load_scenario(name), "bangbang", 0.3)
    p = sc.problem
    plant = LinearPlant(p.A, p.B, p.F, sc.navigation.dt)
    flights = [f for f in navigate(sc, 11, record=False, record_flight=True).flights if f is not None]
    reach_tube(plant, flights[0], 0.3)  # load the compiled kernel
    ms, checks, verdicts = [], [], []
    rng = np.random.default_rng(0)
    for fl in flights:
        ms.append(median_ms(lambda: reach_tube(plant, fl, 0.3), 3))
        checks.append(tube_soundness(plant, fl, 0.3, rng, per_family))
        verdicts.append(tube_verdict(plant, fl, 0.3)["verdict"])
    tight = [c["tightness"] for c in checks if c["tightness"] is not None]
    return {"case": f"{name} (n={p.n})", "bvps": len(flights), "steps": max(f["u"].shape[0] for f in flights),
            "median_ms": statistics.median(ms), "max_ms": max(ms),
            "trajectories": sum(c["trajectories"] for c in checks), "outside": sum(c["outside"] for c in checks),
            "tightness": statistics.median(tight), "counts": {k: verdicts.count(k) for k in ("yes", "no", "unknown")}}


if __name__ == "__main__":
    main()
