"""Cost of an obstacle event far from everything: RRT^X promises work in the affected region only.

World: [-50, 50]^2 with the 30 discs of the issue-4 forest (seed 1), goal (0, -40), start
(-40, 40), epsilon 0.5, the default delta.  The tree is grown to 10k, 40k and 160k nodes (one
tree, measured at each size on the way); at each size a small disc (radius 0.5) is added at
(45, 45), far from the path, and removed again, ``--repeats`` times at distinct nearby spots.
Each repeat's wall time of add + remove (``update_obstacles`` both times, the repair included)
is recorded, and the number of graph edges the addition cut (the affected region RRT^X must
touch); the medians are reported, with the cost per cut edge.  A fixed disc cuts more edges as the
graph densifies (about n log n of them lie in any fixed area), so the same event is also timed with
the disc's radius scaled with the ball radius r (an affected region of about constant size).

Usage: ``python benchmarks/rrtx_events.py [--repeats 21] [--sizes 10000,40000,160000]``.
Last line: ``RATIO event_cost_160k_over_10k=... event_ms_40k=... affected_160k_over_10k=...
per_cut_edge_cost_160k_over_10k=... scaled_event_cost_160k_over_10k=...`` (the targets: a per-cut-edge cost
ratio <= 2, i.e. flat, and event_ms_40k <= 1 ms; the repair is compiled, :mod:`rrtqx.planning._kernel_repair`).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from rrtqx.planning.geometry import Circle
from rrtqx.planning.rrtx import RRTX


def forest(seed: int = 1, n: int = 30, start=(-40.0, 40.0), goal=(0.0, -40.0)):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        c = rng.uniform(-50, 50, 2)
        r = float(rng.uniform(2, 4))
        if min(np.hypot(*(c - start)), np.hypot(*(c - goal))) < r + 1:
            continue
        out.append(Circle(f"t{len(out)}", c, r))
    return out


def event_ms(pl: RRTX, repeats: int, radius: float = 0.5) -> tuple[list[float], list[int]]:
    """Wall times (ms) of add + remove, and the edges each addition cut (the affected region)."""
    rng = np.random.default_rng(7)
    times, cut = [], []
    for k in range(repeats):
        c = np.array([45.0, 45.0]) + rng.uniform(-2, 2, 2)
        b0 = pl._n_blocked
        t0 = time.perf_counter()
        pl.add_obstacle(Circle(f"far{k}", c, radius))
        b1 = pl._n_blocked
        pl.remove_obstacle(f"far{k}")
        times.append(1e3 * (time.perf_counter() - t0))
        cut.append(b1 - b0)
    return times, cut


def measure(sizes: list[int], repeats: int, out=print) -> dict:
    """Grow one tree of the forest through ``sizes`` and time the far event at each (see the module); returns
    ``event_ms`` and ``cut`` (medians per size), the same for the scaled disc, and the ratios of the last line."""
    pl = RRTX([[-50, 50], [-50, 50]], (0.0, -40.0), (-40.0, 40.0), epsilon=0.5, rng=np.random.default_rng(0),
              obstacles=forest())
    med, aff, med_s, aff_s, r0 = {}, {}, {}, {}, None
    for n in sizes:
        t0 = time.perf_counter()
        pl.grow_to(n)
        grow = time.perf_counter() - t0
        event_ms(pl, 2)  # warm
        ms, cut = event_ms(pl, repeats)
        med[n], aff[n] = statistics.median(ms), statistics.median(cut)
        out(f"{pl.n:7d} nodes (grown in {grow:6.1f} s): add + remove of a far disc median {med[n]:7.3f} ms "
            f"(min {min(ms):.3f}, max {max(ms):.3f}), edges cut per addition median {aff[n]:.0f}, "
            f"{1e3 * med[n] / max(aff[n], 1):.2f} us per cut edge; invariant violations "
            f"{len(pl.invariant_report(check_edges=False))}")
        # the same event with the disc scaled with the ball radius: an affected region of constant size
        r0 = pl.radius if r0 is None else r0
        ms, cut = event_ms(pl, repeats, 0.5 * pl.radius / r0)
        med_s[n], aff_s[n] = statistics.median(ms), statistics.median(cut)
        out(f"        disc of radius {0.5 * pl.radius / r0:.3f} (0.5 r / r_{sizes[0] // 1000}k): median "
            f"{med_s[n]:7.3f} ms, edges cut median {aff_s[n]:.0f}")
    lo, hi = sizes[0], sizes[-1]
    mid = 40000 if 40000 in med else sizes[len(sizes) // 2]
    tag = f"{hi // 1000}k_over_{lo // 1000}k"
    return {"event_ms": med, "cut": aff, "scaled_event_ms": med_s, "scaled_cut": aff_s, "tag": tag,
            "mid": mid, "event_cost": med[hi] / med[lo], "affected": aff[hi] / max(aff[lo], 1),
            "per_cut_edge_cost": (med[hi] / max(aff[hi], 1)) / (med[lo] / max(aff[lo], 1)),
            "scaled_event_cost": med_s[hi] / med_s[lo]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--sizes", default="10000,40000,160000")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    m = measure(sizes, args.repeats, out=lambda line: print(line, flush=True))
    tag = m["tag"]
    print(f"the affected region (edges cut) grows {m['affected']:.2f}x from {sizes[0]} to {sizes[-1]} nodes")
    print(f"RATIO event_cost_{tag}={m['event_cost']:.2f} event_ms_{m['mid'] // 1000}k={m['event_ms'][m['mid']]:.3f} "
          f"affected_{tag}={m['affected']:.2f} per_cut_edge_cost_{tag}={m['per_cut_edge_cost']:.2f} "
          f"scaled_event_cost_{tag}={m['scaled_event_cost']:.2f}")


if __name__ == "__main__":
    main()
