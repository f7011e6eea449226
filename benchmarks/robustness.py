"""Time the attenuation certificate of a gain (``rrtqx_verify.certify.attenuation``).

Cases: the saddle-point gain K*(t) of rover-di-game (n = 4, a 401-point gain table) and of the
6-state game of uam-city (n = 6), and zero control. Reported: the median over ``--repeats`` calls of one
certificate at the scenario's gamma (the closed-loop game Riccati equation over [0, T]), of the least
certified gamma (bisection), and of the two simulations that check a certificate (its worst case, and
24 sampled disturbances simulated together). The last line is ``RATIO certificate_ms=... gamma_min_ms=...``
for rover-di-game's K*.

Run: ``python benchmarks/robustness.py [--repeats 7]``.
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
    r = rows[0]
    print(f"RATIO certificate_ms={r['certificate_ms']:.2f} gamma_min_ms={r['gamma_min_ms']:.1f}")


if __name__ == "__main__":
    main()
