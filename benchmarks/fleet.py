"""Real-time factor of fleets in uam-city against their size K (2, 4, 8, 16, 32, 64 vehicles).

Each K flies one fleet (own RRT^X and own online learner per vehicle) through one random city of
uam-city, one process, after a warm-up flight that loads the compiled kernels. The real-time factor
is simulated seconds over wall seconds for the whole fleet; the flight is cut at ``--max-time``
simulated seconds (default 30: every vehicle is still flying then, the costliest part of a flight).
Beside it: the wall time per vehicle per simulated second, the least separation and the conflicts,
and the contacts (which must be none).

``--repeat R`` flies each K R times and reports the median real-time factor (this machine's speed drifts
by a third between minutes: one flight says little).

Usage: ``python benchmarks/fleet.py [--ks 2,4,8,16,32,64] [--max-time 30] [--seed 0] [--repeat 1] [--plot fleet.png]``.
Last line: ``RATIO rtf_2=... rtf_4=... rtf_8=... rtf_16=... rtf_32=... rtf_64=...``.
"""

from __future__ import annotations

import argparse

import numpy as np

from rrtqx.experiments.montecarlo import with_navigation_overrides
from rrtqx.navigation.fleet import navigate_fleet
from rrtqx.scenario import load_scenario


def _plot(ks: list[int], rtf: list[float], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rrtqx.io import save_png

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.loglog(ks, rtf, "o-", label="measured (one process)")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="real time")
    ax.plot([16, 32], [4, 2], "rv", label="targets (16: 4x, 32: 2x)")
    ax.set_xlabel("vehicles K")
    ax.set_ylabel("real-time factor (simulated s / wall s)")
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    ax.set_xticks(ks, [str(k) for k in ks])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_title("uam-city fleets: real-time factor against K")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    save_png(fig, path)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ks", default="2,4,8,16,32,64")
    ap.add_argument("--max-time", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--plot", default=None)
    args = ap.parse_args()
    ks = [int(k) for k in args.ks.split(",")]
    sc = with_navigation_overrides(load_scenario("uam-city"), max_time=args.max_time)
    navigate_fleet(with_navigation_overrides(sc, max_time=2.0), args.seed + 1000, 2)  # load the compiled kernels
    rtf = []
    for k in ks:
        runs = [navigate_fleet(sc, args.seed, k).summary() for _ in range(max(1, args.repeat))]
        factors = [r["timing"]["real_time_factor"] for r in runs]
        s = runs[int(np.argsort(factors)[len(factors) // 2])]  # the median flight (all fly the same: only time differs)
        t = s["timing"]
        rtf.append(t["real_time_factor"])
        spread = f" (of {', '.join(f'{f:.2f}' for f in factors)})" if len(runs) > 1 else ""
        print(f"K = {k:2d}: {s['sim_time']:.1f} simulated s in {t['wall_time_s']:.1f} wall s: real-time factor "
              f"{t['real_time_factor']:.2f}{spread}, {t['wall_time_s'] / s['sim_time'] / k * 1e3:.1f} ms of wall per vehicle per "
              f"simulated s; reached {s['reached']}/{k}, contacts {s['fleet_collisions']}, building collisions "
              f"{s['building_collisions']}, least separation {s['min_separation']:.2f}, conflicts {s['conflicts']}",
              flush=True)
    if args.plot:
        _plot(ks, rtf, args.plot)
    print("RATIO " + " ".join(f"rtf_{k}={r:.3f}" for k, r in zip(ks, rtf)))


if __name__ == "__main__":
    main()
