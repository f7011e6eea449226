"""RRT^X (rrtqx.planning) against OMPL's RRTstar (PyPI wheel) in the forest of issue 4.

World: [-50, 50]^2, 30 discs of radius U(2, 4) with centres U([-50, 50]^2) from seed 1
(a disc is redrawn if it comes within 1 of the start or the goal), start (-40, 40), goal (0, -40).
OMPL gets an exact Python motion validator (segment/disc distance, numpy over the 30 discs),
which is what a Python user of OMPL writes, and RRTstar's range is set to RRT^X's delta = 5.

Measured, in one process, each a median over repeats:
  1. 20,000 samples of RRT^X (and 100,000 at the end): wall time, nodes, path cost, gap to the exact optimum
     (rrtqx.planning.visibility: tangent segments + arcs), and the gap as samples grow.
  2. nodes/s at equal wall time: RRT^X grown for T seconds vs RRTstar.solve(T).
  3. replanning: at 10,000 nodes drop a disc on the current path; time until RRT^X again holds
     a collision-free path, vs OMPL planning from scratch (same world + disc) until its cost is
     within 2% of that path's cost (capped; a capped run counts as the cap).  20 drops.

  2b. the honest anchor: the same RRTstar in C++ with a native validator of the same exact
     predicate (``benchmarks/native/rrtstar_forest.cpp``, built here against the system's
     libompl-dev: ``apt install g++ libompl-dev``); without it the anchor is skipped, said so.

Usage:  python benchmarks/rrtx_vs_ompl.py [--quick]   (needs ``pip install ompl``)
Last line:  RATIO rrtx_vs_ompl_nodes_per_s=... rrtx_vs_ompl_replan=... [rrtx_vs_ompl_native_nodes_per_s=...]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from rrtqx.planning.geometry import Circle
from rrtqx.planning.rrtx import RRTX
from rrtqx.planning.visibility import shortest_path_among_discs

BOUNDS = [[-50.0, 50.0], [-50.0, 50.0]]
START = (-40.0, 40.0)
GOAL = (0.0, -40.0)
DELTA = 5.0


def forest(seed: int = 1, n: int = 30):
    rng = np.random.default_rng(seed)
    C, R = [], []
    while len(C) < n:
        c = rng.uniform(-50, 50, 2)
        r = rng.uniform(2, 4)
        if min(np.hypot(*(c - START)), np.hypot(*(c - GOAL))) < r + 1:
            continue
        C.append(c); R.append(r)
    return np.array(C), np.array(R)


def discs(C, R):
    return [Circle(f"t{i}", c, r) for i, (c, r) in enumerate(zip(C, R))]


def path_free(path, C, R) -> bool:
    """Exact, independent of the planner: distance from each centre to each segment > r."""
    p, q = path[:-1], path[1:]
    d = q - p
    for c, r in zip(C, R):
        w = c - p
        t = np.clip(np.einsum("ij,ij->i", w, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        if np.any(np.linalg.norm(p + t[:, None] * d - c, axis=1) <= r):
            return False
    return True


# ---------------------------------------------------------------------------------- OMPL side
def make_ompl(C, R):
    from ompl import base as ob, geometric as og

    CX, CY, R2 = C[:, 0].copy(), C[:, 1].copy(), R * R
    space = ob.RealVectorStateSpace(2)
    b = ob.RealVectorBounds(2); b.setLow(-50.0); b.setHigh(50.0); space.setBounds(b)
    si = ob.SpaceInformation(space)

    def valid(s):
        x = s[0]; y = s[1]
        return not bool(np.any((CX - x) ** 2 + (CY - y) ** 2 <= R2))

    class ExactMotionValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest):
            px = s1[0]; py = s1[1]
            dx = s2[0] - px; dy = s2[1] - py
            dd = dx * dx + dy * dy
            wx = CX - px; wy = CY - py
            t = np.clip((wx * dx + wy * dy) / dd, 0.0, 1.0) if dd > 0 else 0.0
            ex = wx - t * dx; ey = wy - t * dy
            return not bool(np.any(ex * ex + ey * ey <= R2))

    si.setStateValidityChecker(valid)
    mv = ExactMotionValidator(si)
    si.setMotionValidator(mv)
    si.setup()
    st = space.allocState(); st[0] = START[0]; st[1] = START[1]
    gl = space.allocState(); gl[0] = GOAL[0]; gl[1] = GOAL[1]
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(st, gl)
    obj = ob.PathLengthOptimizationObjective(si)
    pdef.setOptimizationObjective(obj)
    planner = og.RRTstar(si)
    planner.setRange(DELTA)
    planner.setProblemDefinition(pdef)
    planner.setup()
    keep = (space, si, mv, pdef, obj, valid, st, gl)
    return planner, pdef, obj, si, keep


def ompl_nodes(C, R, T):
    from ompl import base as ob

    planner, pdef, obj, si, keep = make_ompl(C, R)
    t0 = time.perf_counter()
    planner.solve(T)
    el = time.perf_counter() - t0
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    return pd.numVertices(), el, planner.bestCost().value()


def ompl_time_to_cost(C, R, target, cap):
    from ompl import base as ob

    planner, pdef, obj, si, keep = make_ompl(C, R)
    obj.setCostThreshold(ob.Cost(target))
    t0 = time.perf_counter()
    planner.solve(cap)
    el = time.perf_counter() - t0
    best = planner.bestCost().value()
    ok = pdef.hasExactSolution() and best <= target
    return (el if ok else cap), best, ok


# ---------------------------------------------------------------------------------- native anchor
NATIVE_SRC = Path(__file__).resolve().parent / "native" / "rrtstar_forest.cpp"


def build_native() -> tuple[Path | None, str]:
    """Compile the C++ RRTstar benchmark against the system's libompl-dev (cached by source hash)."""
    import hashlib
    import shutil
    import subprocess
    import tempfile

    cxx = shutil.which("g++") or shutil.which("c++")
    inc = sorted(Path("/usr/include").glob("ompl-*"))
    if cxx is None or not inc:
        return None, "needs a C++ compiler and OMPL's C++ library (apt install g++ libompl-dev)"
    key = hashlib.sha256(NATIVE_SRC.read_bytes() + str(inc[-1]).encode()).hexdigest()[:16]
    exe = Path(tempfile.gettempdir()) / f"rrtqx-rrtstar-forest-{key}"
    if not exe.exists():
        cmd = [cxx, "-O2", "-std=c++17", f"-I{inc[-1]}", "-I/usr/include/eigen3", str(NATIVE_SRC), "-o",
               str(exe) + ".tmp", "-lompl"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            return None, "the C++ build failed: " + (r.stderr.strip().splitlines() or ["?"])[-1]
        Path(str(exe) + ".tmp").replace(exe)
    return exe, ""


def native_nodes(exe: Path, C, R, T):
    import subprocess

    discs_txt = "\n".join(f"{c[0]!r} {c[1]!r} {r!r}" for c, r in zip(C, R))
    out = subprocess.run([str(exe), str(T), *map(str, START), *map(str, GOAL), str(DELTA)], input=discs_txt,
                         capture_output=True, text=True, check=True).stdout.split()
    return int(out[1]), float(out[3]), float(out[5])


# ---------------------------------------------------------------------------------- RRT^X side
def rrtx(C, R, seed, eps):
    return RRTX(BOUNDS, GOAL, START, delta=DELTA, epsilon=eps, rng=np.random.default_rng(seed),
                obstacles=discs(C, R))


def rrtx_nodes(C, R, T, seed, eps):
    P = rrtx(C, R, seed, eps)
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < T:
        P.grow(256)
    el = time.perf_counter() - t0
    return P.n, el, P.path_cost()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and drops (smoke run)")
    ap.add_argument("--epsilon", type=float, default=0.5)
    ap.add_argument("--cap", type=float, default=30.0, help="time cap of one OMPL replanning run (s)")
    args = ap.parse_args(argv)
    reps = 1 if args.quick else 3
    drops = 3 if args.quick else 20
    eps = args.epsilon
    C, R = forest(1)
    opt, opt_path = shortest_path_among_discs(START, GOAL, C, R)
    assert_inside = np.all((opt_path >= -50) & (opt_path <= 50))
    print(f"# forest seed 1: 30 discs, exact optimum (tangent segments + arcs) = {opt:.4f}"
          f" (path inside bounds: {bool(assert_inside)})")
    print(f"# epsilon = {eps}, delta = {DELTA}, gamma = default (107.5)")

    # 1. 20,000 samples, and the gap as samples grow
    print("\n## 1. RRT^X, 20,000 samples (median over seeds)")
    times, costs, nodes = [], [], []
    for s in range(reps):
        P = rrtx(C, R, 100 + s, eps)
        t0 = time.perf_counter()
        P.grow(20000)
        times.append(time.perf_counter() - t0)
        costs.append(P.path_cost()); nodes.append(P.n)
        assert path_free(P.path(), C, R)
    t20 = statistics.median(times)
    print(f"wall time 20000 samples: median {t20:.2f} s  (runs: {', '.join(f'{t:.2f}' for t in times)})")
    print(f"nodes: {nodes}  path costs: {[round(c, 4) for c in costs]}")
    print(f"gap to optimum: median {100 * (statistics.median(costs) / opt - 1):.3f} %")
    print("\n## gap vs samples (one growing tree per seed, epsilon as above and epsilon = 0)")
    marks = [1000, 2000, 5000, 10000, 20000, 40000]
    for e in (eps, 0.0):
        gaps = {m: [] for m in marks}
        for s in range(reps):
            P = rrtx(C, R, 200 + s, e)
            done = 0
            for m in marks:
                P.grow(m - done); done = m
                gaps[m].append(100 * (P.path_cost() / opt - 1))
        print(f"epsilon={e}: " + "  ".join(f"{m}: {statistics.median(gaps[m]):.3f}%" for m in marks))

    # 2. nodes per second at equal wall time
    print("\n## 2. nodes/s at equal wall time")
    T = max(t20, 2.0)  # long enough that OMPL's set-up is a small part of its window
    rx, om = [], []
    for s in range(reps):
        n, el, c = rrtx_nodes(C, R, T, 300 + s, eps)
        rx.append(n / el)
        n2, el2, c2 = ompl_nodes(C, R, T)
        om.append(n2 / el2)
        print(f"T={T:.2f}s  RRT^X {n} nodes in {el:.2f}s (cost {c:.3f})   OMPL RRTstar {n2} nodes in {el2:.2f}s (cost {c2:.3f})")
    ratio_nodes = statistics.median(rx) / statistics.median(om)
    print(f"median nodes/s: RRT^X {statistics.median(rx):.0f}, OMPL {statistics.median(om):.0f}, ratio {ratio_nodes:.2f}")
    print("\n## 2b. the honest anchor: OMPL RRTstar with a native C++ validator (same exact predicate)")
    exe, why = build_native()
    ratio_native = None
    if exe is None:
        print(f"native anchor skipped: {why}")
    else:
        nat = []
        for s in range(reps):
            n3, el3, c3 = native_nodes(exe, C, R, T)
            nat.append(n3 / el3)
            print(f"T={T:.2f}s  OMPL RRTstar (C++ validator) {n3} nodes in {el3:.2f}s (cost {c3:.3f})")
        ratio_native = statistics.median(rx) / statistics.median(nat)
        print(f"median nodes/s: RRT^X {statistics.median(rx):.0f}, OMPL native {statistics.median(nat):.0f}, "
              f"ratio {ratio_native:.2f}")

    # 3. replanning
    print(f"\n## 3. replanning at 10,000 nodes, {drops} drops (OMPL cap {args.cap:.0f} s)")
    P = rrtx(C, R, 400, eps)
    P.grow_to(10000)
    drng = np.random.default_rng(7)
    rt, ot, capped = [], [], 0
    for k in range(drops):
        path = P.path()
        # a point on the current path, away from the start and the goal
        seg = drng.integers(1, len(path) - 2)
        pt = path[seg] + drng.uniform(0, 1) * (path[seg + 1] - path[seg])
        rad = float(drng.uniform(2, 4))
        if min(np.hypot(*(pt - START)), np.hypot(*(pt - GOAL))) < rad + 0.5:
            pt = path[len(path) // 2]
        disc = Circle(f"drop{k}", pt, rad)
        t0 = time.perf_counter()
        P.add_obstacle(disc)
        newpath = P.path()
        t_rx = time.perf_counter() - t0
        C2 = np.vstack([C, pt]); R2 = np.append(R, rad)
        ok = newpath is not None and path_free(newpath, C2, R2)
        cost = P.path_cost()
        t_om, best, reached = ompl_time_to_cost(C2, R2, 1.02 * cost, args.cap)
        capped += not reached
        rt.append(t_rx); ot.append(t_om)
        print(f"drop {k:2d}: RRT^X {1e3 * t_rx:8.2f} ms (free path: {ok}, cost {cost:.3f})   "
              f"OMPL {t_om:6.2f} s to <= {1.02 * cost:.3f} (best {best:.3f}{'' if reached else ', CAPPED'})")
        P.remove_obstacle(disc.id)
    ratio_replan = statistics.median(ot) / statistics.median(rt)
    print(f"median replanning: RRT^X {1e3 * statistics.median(rt):.2f} ms, OMPL {statistics.median(ot):.2f} s"
          f" ({capped} capped runs counted at the cap), ratio {ratio_replan:.0f}")
    P = rrtx(C, R, 500, eps)
    t0 = time.perf_counter()
    P.grow(100_000)
    t100 = time.perf_counter() - t0
    print(f"\n20,000 samples wall time {t20:.2f} s; 100,000 samples {t100:.2f} s, {P.n} nodes (< 10 s: {t100 < 10})")
    native = "" if ratio_native is None else f" rrtx_vs_ompl_native_nodes_per_s={ratio_native:.2f}"
    print(f"RATIO rrtx_vs_ompl_nodes_per_s={ratio_nodes:.2f} rrtx_vs_ompl_replan={ratio_replan:.1f}{native}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
