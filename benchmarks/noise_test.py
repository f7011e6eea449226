"""Does the consistent learner tell measurement noise from the quadrature's misfit? Random games, a chosen dt.

A failed critic solve counts as noise-limited (``CriticSolution.noise_limited``, which raises the probe
once and restarts the replay buffer) when its residual is above ``NOISE_RESIDUAL`` and the measured
state's second-difference ratio is below ``SMOOTH_RATIO`` (:mod:`rrtqx.learning.hamiltonian`). This
runs the learner with its defaults on ``--games`` random games
(:func:`rrtqx_verify.checks.randomgames.random_game`) at the sampling step ``--dt``, with exact data and
with measurement noise of 0.1 % and 1 % of the state's RMS, and prints per level:

* ``boosted``: the games whose probe was raised for noise (on exact data every one is a false alarm:
  the misfit of a coarse quadrature taken for noise, which sends a probe up to 100 times larger);
* ``learned``: the games whose control gain error (time average, against the saddle point) is within
  0.10, beside what zero control and the saddle-point policy cost on the same games and seeds;
* the second-difference ratio of the final solve's data (quantiles), and per game that boosted on exact
  data or did not learn with noise, the residual and ratio of the solve that boosted.

Last line: ``RATIO false_boost_exact=... boosted_noisy=... learned_exact=... learned_noisy=...`` (the
noisy figures over both noise levels).

Run: ``python benchmarks/noise_test.py [--dt 0.01] [--games 20] [--episodes 3] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor

import numpy as np

LEVELS = (0.0, 0.001, 0.01)


def run_one(seed: int, dt: float, episodes: int, level: float, smooth_ratio: float | None = None) -> dict:
    """One random game at step ``dt`` and noise ``level`` (a fraction of the state's RMS); ``smooth_ratio``
    replaces ``SMOOTH_RATIO`` (inf: the residual alone decides, as before the ratio existed)."""
    np.seterr(all="ignore")
    if smooth_ratio is not None:
        from rrtqx.learning import hamiltonian
        hamiltonian.SMOOTH_RATIO = smooth_ratio
    from rrtqx.scenario import SensingSpec
    from rrtqx_verify.checks.learn import learn_summary
    from rrtqx_verify.checks.randomgames import random_game, state_rms

    sc, info = random_game(seed)
    sc = dataclasses.replace(sc, game=dataclasses.replace(sc.game, dt=dt))
    if level > 0:
        sc = dataclasses.replace(sc, sensing=SensingSpec(noise_std=level * state_rms(sc, seed)))
    a = learn_summary(sc, "consistent", episodes, seed=seed)
    hist = (a.get("excitation") or {}).get("history") or []
    boost = next((h for h in hist if "boost" in h), None)
    base = a.get("baselines") or {}
    return {"seed": seed, "level": level, "n": info["n"], "unstable": info["unstable"],
            "boosted": boost is not None, "gain_error": a["gain_error"],
            "ratio": (a.get("critic") or {}).get("difference_ratio"),
            "boost_ratio": None if boost is None else boost.get("difference_ratio"),
            "boost_residual": None if boost is None else boost.get("residual"), "cost": a.get("cost"),
            "saddle": base.get("saddle_point_cost"), "zero": base.get("zero_control_cost")}


def _learned(r: dict) -> bool:
    return r["gain_error"] is not None and r["gain_error"] <= 0.10


def _summary(rows: list, level: float) -> dict:
    rs = [r for r in rows if r["level"] == level]
    ratios = [r["ratio"] for r in rs if r["ratio"] is not None]
    q = (lambda p: float(np.quantile(ratios, p)) if ratios else float("nan"))
    costs = [(r["cost"], r["saddle"], r["zero"]) for r in rs if r["cost"] is not None and r["saddle"]]
    return {"games": len(rs), "boosted": sum(r["boosted"] for r in rs), "learned": sum(_learned(r) for r in rs),
            "ratio_q10": q(0.1), "ratio_q50": q(0.5), "ratio_q90": q(0.9),
            "cost_over_saddle": float(np.median([c / s for c, s, _ in costs])) if costs else float("nan"),
            "zero_over_saddle": float(np.median([z / s for _, s, z in costs if z is not None])) if costs else
            float("nan")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=0.01, help="sampling step (s)")
    ap.add_argument("--games", type=int, default=20, help="number of random games")
    ap.add_argument("--first", type=int, default=0, help="seed of the first game")
    ap.add_argument("--episodes", type=int, default=3, help="episodes per run")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    ap.add_argument("--smooth-ratio", type=float, default=None,
                    help="replace SMOOTH_RATIO (inf: the residual alone decides)")
    a = ap.parse_args()
    jobs = [(s, a.dt, a.episodes, lv, a.smooth_ratio) for lv in LEVELS for s in range(a.first, a.first + a.games)]
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(run_one, *zip(*jobs)))
    print(f"dt = {a.dt:g} s, {a.games} random games from seed {a.first}, {a.episodes} episodes")
    print(f"{'noise':>7} {'games':>5} {'boosted':>7} {'learned':>7} {'ratio q10':>9} {'q50':>7} {'q90':>7} "
          f"{'cost/saddle':>11} {'zero/saddle':>11}")
    summ = {lv: _summary(rows, lv) for lv in LEVELS}
    for lv, s in summ.items():
        print(f"{lv:7.3%} {s['games']:5d} {s['boosted']:7d} {s['learned']:7d} {s['ratio_q10']:9.3g} "
              f"{s['ratio_q50']:7.3g} {s['ratio_q90']:7.3g} {s['cost_over_saddle']:11.4g} {s['zero_over_saddle']:11.4g}")
    for r in rows:
        if (r["level"] == 0.0 and r["boosted"]) or (r["level"] > 0 and not _learned(r)):
            print(f"  seed {r['seed']} noise {r['level']:.1%}: boosted {r['boosted']} (residual "
                  f"{r['boost_residual']}, ratio {r['boost_ratio']}), gain error {r['gain_error']:.3g}, final ratio "
                  f"{r['ratio']}")
    noisy = [s for lv, s in summ.items() if lv > 0]
    n_noisy = sum(s["games"] for s in noisy)
    print(f"RATIO false_boost_exact={summ[0.0]['boosted'] / summ[0.0]['games']:.3f} "
          f"boosted_noisy={sum(s['boosted'] for s in noisy) / n_noisy:.3f} "
          f"learned_exact={summ[0.0]['learned'] / summ[0.0]['games']:.3f} "
          f"learned_noisy={sum(s['learned'] for s in noisy) / n_noisy:.3f}")


if __name__ == "__main__":
    main()
