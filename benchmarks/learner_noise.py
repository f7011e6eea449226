"""How the consistent learner degrades on imperfect data: measurement noise and input limits, random games.

Draws ``--games`` games with :func:`rrtqx_verify.checks.randomgames.random_game` (n 2-5, m 1-3, q 1-2,
stable and open-loop unstable, B over two decades) and runs the consistent learner with its defaults
for ``--episodes`` episodes on each, at measurement-noise levels of 0, 0.1 %, 1 % and 5 % of the
state's RMS (per state, the RMS of the true state over the game's exact first episode), each without
and with an input limit (``u_max``: the 90th percentile of |u_i| over the last episode of the exact run, so the
limit binds where the learner's inputs are largest). Per level it prints:

* the share of games whose control gain error (time average, against the saddle point) is within
  0.05 and within 0.10 (a critic never solved leaves the gain at zero: error 1);
* the gain-error quantiles (10, 50, 90 %);
* the reported bound's coverage: of the runs whose critic reported a finite ``gain_error_bound``, the
  share whose critic gain error is within it (a run whose critic says "not solved" claims nothing);
* sample complexity: the data (Bellman windows) after which the gain error stays within 0.10;
* the event rate, and the last episode's cost beside the saddle-point policy's and zero control's on
  the same state and disturbance.

Figures (``--figures DIR``): gain error against noise, and against data. Last line:
``RATIO converged_share_1pct=... converged_share_5pct=... bound_coverage=...`` (without input limits: the
share within 0.05 at 1 % and within 0.10 at 5 %, and the coverage over every run).

Run: ``python benchmarks/learner_noise.py [--games 50] [--episodes 8] [--workers 2] [--figures DIR]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

LEVELS = (0.0, 0.001, 0.01, 0.05)
#: Gain-error targets of the issue: at 1 % noise within 0.05, at 5 % within 0.10.
TARGETS = {0.01: 0.05, 0.05: 0.10}


def _reference(sc, seed: int, episodes: int):
    """Per-state RMS of the true state over the exact first episode, and the 90th percentile of |u_i| over
    the last episode of an exact run of ``episodes`` episodes (the learned controller's inputs)."""
    from rrtqx.sim.game import run_game
    from rrtqx_verify.checks.randomgames import state_rms

    rms = state_rms(sc, seed)
    full = run_game(sc, learner="consistent", episodes=episodes, seed=seed)
    return rms, float(np.quantile(np.abs(full.u), 0.9))


def _one(sc, seed: int, episodes: int) -> dict:
    from rrtqx_verify.checks.learn import learn_summary

    t0 = time.perf_counter()
    a = learn_summary(sc, "consistent", episodes, seed=seed)
    crit = a.get("critic") or {}
    base = a.get("baselines") or {}
    t_in = a["verdict"].get("time_within_gain_threshold")
    bw = sc.learning.bellman_window
    return {"gain_error": a["gain_error"], "critic_gain_error": a.get("critic_gain_error"),
            "bound": crit.get("gain_error_bound") if crit.get("solved") else None,
            "converged": a["verdict"]["converged"], "event_rate": a["event_rate"],
            "saturated": (a.get("imperfections") or {}).get("saturated_share"),
            "windows_to_010": None if t_in is None else t_in / bw,
            "snapshots": a.get("gain_error_snapshots") or [],
            "cost": a.get("cost"), "saddle": base.get("saddle_point_cost"), "zero": base.get("zero_control_cost"),
            "failure": "; ".join(a["verdict"]["failures"])[:160], "wall": time.perf_counter() - t0}


def run_game_levels(seed: int, episodes: int, levels: tuple) -> dict:
    """Every noise level, without and with the input limit, on random game ``seed``."""
    np.seterr(all="ignore")
    from rrtqx.scenario import ActuationSpec, SensingSpec
    from rrtqx_verify.checks.randomgames import random_game

    sc, info = random_game(seed)
    rms, u90 = _reference(sc, seed, episodes)
    out = {"seed": seed, "info": {k: info[k] for k in ("n", "m", "q", "unstable")}, "u_max": u90, "runs": {}}
    for lv in levels:
        for limited in (False, True):
            s2 = dataclasses.replace(sc, sensing=SensingSpec(noise_std=lv * rms),
                                     actuation=ActuationSpec(u_max=u90 if limited else None))
            out["runs"][(lv, limited)] = _one(s2, seed, episodes)
    return out


def _q(v: list, p: float) -> float:
    return float(np.quantile(np.asarray(v, float), p)) if v else float("nan")


def _row(lv: float, limited: bool, runs: list) -> dict:
    ge = [1.0 if r["gain_error"] is None else r["gain_error"] for r in runs]
    bounded = [r for r in runs if r["bound"] is not None and r["critic_gain_error"] is not None]
    cover = sum(r["critic_gain_error"] <= r["bound"] for r in bounded)
    win = [r["windows_to_010"] for r in runs if r["windows_to_010"] is not None]
    ratio = [r["cost"] / r["saddle"] for r in runs if r["cost"] is not None and r["saddle"]]
    zero = [r["zero"] / r["saddle"] for r in runs if r["zero"] is not None and r["saddle"]]
    return {"level": lv, "limited": limited, "n": len(runs), "within_005": sum(g <= 0.05 for g in ge) / len(ge),
            "within_010": sum(g <= 0.10 for g in ge) / len(ge), "q10": _q(ge, 0.1), "q50": _q(ge, 0.5),
            "q90": _q(ge, 0.9), "bounded": len(bounded), "covered": cover,
            "converged": sum(r["converged"] for r in runs), "windows_median": statistics.median(win) if win else None,
            "reached_010": len(win), "event_rate_max": max(r["event_rate"] for r in runs),
            "event_rate_median": statistics.median(r["event_rate"] for r in runs),
            "saturated_median": statistics.median(r["saturated"] or 0.0 for r in runs),
            "cost_ratio_median": statistics.median(ratio) if ratio else None,
            "zero_ratio_median": statistics.median(zero) if zero else None}


def _print_table(rows: list) -> None:
    print(f"\n{'noise':>6} {'u_max':>5} | {'<=0.05':>6} {'<=0.10':>6} {'conv':>5} | {'q10':>8} {'q50':>8} {'q90':>8} | "
          f"{'bound covers':>12} | {'windows to 0.10':>15} | {'events':>6} {'sat':>5} | {'cost/saddle':>11} "
          f"{'zero/saddle':>11}")
    for r in rows:
        f = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
        win = "-" if r["windows_median"] is None else f"{r['windows_median']:.0f} ({r['reached_010']}/{r['n']})"
        print(f"{r['level']:6.1%} {'yes' if r['limited'] else 'no':>5} | {r['within_005']:6.2f} {r['within_010']:6.2f} "
              f"{r['converged']:>2}/{r['n']:<2} | {r['q10']:8.2e} {r['q50']:8.2e} {r['q90']:8.2e} | "
              f"{r['covered']:>4}/{r['bounded']:<4}    | {win:>15} | {r['event_rate_max']:6.3f} "
              f"{r['saturated_median']:5.2f} | {f(r['cost_ratio_median']):>11} {f(r['zero_ratio_median']):>11}")


def _figures(results: list, levels: tuple, folder: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rrtqx.io import save_png

    os.makedirs(folder, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    xs = [max(lv, 1e-4) for lv in levels]
    for limited, style in ((False, "o-"), (True, "s--")):
        for p, lab in ((0.5, "median"), (0.9, "90 %")):
            ys = [_q([1.0 if g["runs"][(lv, limited)]["gain_error"] is None else g["runs"][(lv, limited)]["gain_error"]
                      for g in results], p) for lv in levels]
            ax.loglog(xs, ys, style, label=f"{lab}, {'u_max' if limited else 'no limit'}", alpha=1.0 if p == 0.5 else 0.5)
    ax.axhline(0.05, color="k", lw=0.6, ls=":", label="0.05 / 0.10 targets")
    ax.axhline(0.10, color="k", lw=0.6, ls=":")
    ax.set_xlabel("measurement noise (fraction of the state's RMS; 0 drawn at 1e-4)")
    ax.set_ylabel("control gain error (time average)")
    ax.set_title(f"consistent learner, {len(results)} random games")
    ax.legend(fontsize=7)
    save_png(fig, os.path.join(folder, "gain_error_vs_noise.png"))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    grid = np.linspace(0.0, 1.0, 41)
    for lv in levels:
        curves = []
        for g in results:
            sn = g["runs"][(lv, False)]["snapshots"]
            if len(sn) >= 2:
                t = np.array([s[0] for s in sn]) / sn[-1][0]
                e = np.array([1.0 if s[1] is None else s[1] for s in sn])
                curves.append(np.interp(grid, t, e))
        if curves:
            ax.semilogy(grid, np.median(np.array(curves), axis=0), label=f"noise {lv:.1%} (median)")
    ax.axhline(0.10, color="k", lw=0.6, ls=":", label="0.10")
    ax.set_xlabel("data used (fraction of the run's samples)")
    ax.set_ylabel("control gain error")
    ax.set_title("gain error against data, no input limit")
    ax.legend(fontsize=7)
    save_png(fig, os.path.join(folder, "gain_error_vs_data.png"))
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=50, help="number of random games")
    ap.add_argument("--first", type=int, default=0, help="seed of the first game")
    ap.add_argument("--episodes", type=int, default=8, help="episodes per run")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    ap.add_argument("--figures", default=None, metavar="DIR", help="write the two figures into this folder")
    args = ap.parse_args()
    t0 = time.perf_counter()
    seeds = list(range(args.first, args.first + args.games))
    with ProcessPoolExecutor(args.workers) as ex:
        results = list(ex.map(run_game_levels, seeds, [args.episodes] * len(seeds), [LEVELS] * len(seeds)))
    for g in results:
        errs = [g["runs"][(lv, False)]["gain_error"] for lv in LEVELS]
        print(f"game {g['seed']:>3} n{g['info']['n']} m{g['info']['m']} q{g['info']['q']} "
              f"{'unstable' if g['info']['unstable'] else 'stable'}: "
              + " ".join(f"{lv:.1%}: {'-' if e is None else f'{e:.1e}'}" for lv, e in zip(LEVELS, errs)))
    rows = [_row(lv, lim, [g["runs"][(lv, lim)] for g in results]) for lv in LEVELS for lim in (False, True)]
    _print_table(rows)
    every = [r for g in results for r in g["runs"].values() if r["bound"] is not None and r["critic_gain_error"] is not None]
    coverage = sum(r["critic_gain_error"] <= r["bound"] for r in every) / len(every) if every else float("nan")
    print(f"\nbound coverage over every run that reported a bound: {coverage:.3f} ({len(every)} runs); "
          f"wall {time.perf_counter() - t0:.0f} s on {args.workers} processes")
    share = {lv: next(r for r in rows if r["level"] == lv and not r["limited"]) for lv in TARGETS}
    for lv, lim in TARGETS.items():
        key = "within_005" if lim == 0.05 else "within_010"
        print(f"target at {lv:.0%} noise: gain error <= {lim:g} in {share[lv][key]:.0%} of the games")
    if args.figures:
        _figures(results, LEVELS, args.figures)
    print(f"RATIO converged_share_1pct={share[0.01]['within_005']:.3f} converged_share_5pct={share[0.05]['within_010']:.3f} "
          f"bound_coverage={coverage:.3f}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
