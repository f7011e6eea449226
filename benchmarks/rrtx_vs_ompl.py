"""RRT^X (rrtqx.planning) against OMPL's RRTstar (PyPI wheel) in the forest of issue 4.

World: [-50, 50]^2, 30 discs of radius U(2, 4) with centres U([-50, 50]^2) from seed 1
(a disc is redrawn if it comes within 1 of the start or the goal), start (-40, 40), goal (0, -40).
OMPL gets an exact Python motion validator (segment/disc distance, numpy over the 30 discs),
which is what a Python user of OMPL writes, and RRTstar's range is set to RRT^X's delta = 5.

Measured, in one process, each a median over repeats:
  1. 20,000 samples of RRT^X (and 100,000 at the end): wall time, nodes, path cost, gap to the exact optimum
     (rrtqx.planning.visibility: tangent segments + arcs), and the gap as samples grow.
  2. nodes/s at equal wall time: RRT^X grown for T seconds vs RRTstar.solve(T).
  2b. the honest anchor: the same RRTstar in C++ with a native validator of the same exact
     predicate (``benchmarks/native/rrtstar_forest.cpp``, built here against the system's
     libompl-dev: ``apt install g++ libompl-dev``); without it the anchor is skipped, said so.
  3. replanning: at 10,000 nodes drop a disc on the current path (``--drops``, default 50; after one
     event off the path, which loads the compiled repair); the time until RRT^X again holds a
     collision-free path, p50 and p99 over the drops; for the first
     ``--ompl-drops`` of them OMPL plans from scratch (same world + disc) until its cost is within 2 % of
     that path's cost (capped; a capped run counts as the cap).
  3b. an obstacle event far from the path (``benchmarks/rrtx_events.py``): add + remove of a small disc at
     10k, 40k and 160k nodes, the median of 21; the time at 40k nodes and the cost per cut edge, 160k over 10k.
  4. moving discs (``--moving-trials`` seeds per speed): Scenario 1 of the moving-obstacle benchmark of
     Shen, Wilson, Gupta and Harvey, "SMART: Self-Morphing Adaptive Replanning Tree", IEEE RA-L 8(11),
     2023 (DOI 10.1109/LRA.2023.3315210), which compares replanners including RRT^X: a 32 m x 32 m
     space, start (2, 2), goal (30, 30), 15 discs of radius 1 m (the robot a point, its radius in the
     discs') starting at the paper's 15 positions, each moving at a constant speed to random waypoints
     (distance U(0, 10) m, heading U(0, 2 pi), inside the space, none within 4 + 1 m of the goal, a
     waypoint reached within 0.5 m); the robot moves at 4 m/s along the RRT^X path, steps of 0.1 s.
     Here at disc speeds 1, 2, 3 and 4 m/s (4 m/s is the paper's Scenario 1; {1, 2, 3, 4} its Scenario
     2's set).  Each step every disc moves and RRT^X gets them all as ``update_obstacles(replace=...)``,
     planning around each disc grown by the distance it covers in 0.4 s (the paper's obstacle hazard
     zone, TOH = 0.4 s) unless the robot is already inside that zone; the robot follows the repaired
     path (``update_robot``) while the planner keeps sampling (``--moving-samples`` per step).  A trial
     succeeds when the robot reaches the goal within 60 s without entering a disc (checked on every
     step's swept segment, against the discs' true radius).  Printed: success rate per speed and the
     replanning latency (the ``update_obstacles`` + ``update_robot`` calls of a step), p50 and p99.

Usage:  python benchmarks/rrtx_vs_ompl.py [--quick] [--drops 50] [--ompl-drops 20] [--moving-trials 12]
(needs ``pip install ompl``, in a venv of its own).
Last line:  RATIO rrtx_vs_ompl_nodes_per_s=... rrtx_vs_ompl_replan=... [rrtx_vs_ompl_native_nodes_per_s=...]
rrtx_replan_p50_ms=... rrtx_replan_p99_ms=... replan_drops=... moving_success=... moving_replan_p50_ms=...
moving_replan_p99_ms=... event_ms_40k=... per_cut_edge_cost_160k_over_10k=...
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


# ---------------------------------------------------------------------------------- moving discs (SMART, Scenario 1)
MOV_SIDE = 32.0
MOV_START = (2.0, 2.0)
MOV_GOAL = (30.0, 30.0)
MOV_RADIUS = 1.0
MOV_ROBOT_SPEED = 4.0
MOV_DT = 0.1
MOV_HAZARD_S = 0.4   # TOH: the planner avoids the ground a disc covers in this time
MOV_TIME_LIMIT = 60.0
#: the 15 initial disc positions of the paper's Scenario 1
MOV_DISCS0 = np.array([[16, 6], [26, 6], [16, 16], [26, 16], [16, 26], [26, 26], [6, 6], [6, 16], [6, 26], [6, 21],
                       [16, 11], [26, 11], [6, 11], [16, 21], [26, 21]], dtype=float)


def _waypoint(rng, c):
    """A new waypoint of a disc at c: distance U(0, 10), heading U(0, 2 pi), inside the space, away from the goal."""
    while True:
        d, h = rng.uniform(0.0, 10.0), rng.uniform(0.0, 2 * np.pi)
        w = c + d * np.array([np.cos(h), np.sin(h)])
        inside = np.all(w > MOV_RADIUS) and np.all(w < MOV_SIDE - MOV_RADIUS)
        if inside and np.hypot(*(w - MOV_GOAL)) >= 4.0 + MOV_RADIUS:
            return w


def _segment_hits_discs(p, q, C, r) -> bool:
    """Whether the segment [p, q] comes within r of a centre of C (independent of the planner)."""
    d = q - p
    dd = float(d @ d)
    t = np.clip(((C - p) @ d) / dd, 0.0, 1.0) if dd > 0 else np.zeros(len(C))
    return bool(np.any(np.linalg.norm(p + t[:, None] * d - C, axis=1) < r))


def _planning_discs(C, speed, robot):
    """The discs as the planner sees them: grown by the hazard zone unless the robot is inside it."""
    out = []
    for i, c in enumerate(C):
        r = MOV_RADIUS + MOV_HAZARD_S * speed
        dr = float(np.hypot(*(robot - c)))
        if dr <= r + 1e-6:
            r = max(MOV_RADIUS, dr - 1e-3)
        out.append(Circle(f"m{i}", c, r))
    return out


def _advance_robot(P, pos, step):
    """Move the robot ``step`` along the RRT^X path (passing vertices tells the planner); returns the new position."""
    left = step
    while left > 1e-12:
        path = P.path()
        if path is None or len(path) < 2:
            break  # no path: wait
        nxt = path[1]
        d = float(np.hypot(*(nxt - pos)))
        if d <= left:
            pos, left = nxt.copy(), left - d
            P.update_robot(pos)
            if np.allclose(pos, MOV_GOAL):
                break
        else:
            pos = pos + (nxt - pos) * (left / d)
            left = 0.0
            P.update_robot(pos)
    return pos


def moving_trial(seed: int, speed: float, eps: float, nodes: int, samples: int) -> tuple[bool, str, list[float]]:
    """One run of the moving-disc scenario; (success, outcome, per-step replanning latencies in seconds)."""
    rng = np.random.default_rng(seed)
    C = MOV_DISCS0.copy()
    W = np.array([_waypoint(rng, c) for c in C])
    pos = np.array(MOV_START)
    P = RRTX([[0.0, MOV_SIDE], [0.0, MOV_SIDE]], MOV_GOAL, MOV_START, epsilon=eps,
             rng=np.random.default_rng(10_000 + seed), obstacles=_planning_discs(C, speed, pos))
    P.grow_to(nodes)
    lat = []
    t = 0.0
    while t < MOV_TIME_LIMIT:
        step = speed * MOV_DT
        for i in range(len(C)):
            d = W[i] - C[i]
            dn = float(np.hypot(*d))
            C[i] = W[i] if dn <= step else C[i] + d * (step / dn)
            if np.hypot(*(W[i] - C[i])) <= 0.5:
                W[i] = _waypoint(rng, C[i])
        t0 = time.perf_counter()
        P.update_obstacles(replace=_planning_discs(C, speed, pos))
        P.update_robot(pos)
        lat.append(time.perf_counter() - t0)
        if np.hypot(*(pos - C).T).min() < MOV_RADIUS:
            return False, "collision", lat
        new = _advance_robot(P, pos, MOV_ROBOT_SPEED * MOV_DT)
        if _segment_hits_discs(pos, new, C, MOV_RADIUS):
            return False, "collision", lat
        pos = new
        t += MOV_DT
        if np.allclose(pos, MOV_GOAL):
            return True, "reached", lat
        if samples:
            P.grow(samples)
    return False, "timeout", lat


def quantile_ms(x, q) -> float:
    return 1e3 * float(np.quantile(np.asarray(x), q))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and drops (smoke run)")
    ap.add_argument("--epsilon", type=float, default=0.5)
    ap.add_argument("--cap", type=float, default=30.0, help="time cap of one OMPL replanning run (s)")
    ap.add_argument("--drops", type=int, default=50, help="discs dropped on the path for RRT^X's replanning (>= 50)")
    ap.add_argument("--ompl-drops", type=int, default=20, help="of those, how many OMPL replans from scratch")
    ap.add_argument("--moving-trials", type=int, default=12, help="seeds per disc speed of the moving-disc scenario")
    ap.add_argument("--moving-nodes", type=int, default=5000, help="nodes grown before the robot starts")
    ap.add_argument("--moving-samples", type=int, default=50, help="samples RRT^X draws per step while moving")
    ap.add_argument("--event-sizes", default="10000,40000,160000",
                    help="tree sizes of the far event (benchmarks/rrtx_events.py; --quick: 10000,40000)")
    args = ap.parse_args(argv)
    reps = 1 if args.quick else 3
    drops = args.drops
    ompl_drops = min(drops, 3 if args.quick else args.ompl_drops)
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
    print(f"\n## 3. replanning at 10,000 nodes, {drops} drops (OMPL from scratch on the first {ompl_drops}, "
          f"cap {args.cap:.0f} s)")
    P = rrtx(C, R, 400, eps)
    P.grow_to(10000)
    # one event off the path first: the process's first event loads the repair's machine code from numba's cache
    P.add_obstacle(Circle("warm", (45.0, 45.0), 0.5))
    P.remove_obstacle("warm")
    drng = np.random.default_rng(7)
    rt, ot, rt_o, capped, bad = [], [], [], 0, 0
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
        bad += not ok
        cost = P.path_cost()
        rt.append(t_rx)
        line = f"drop {k:2d}: RRT^X {1e3 * t_rx:8.2f} ms (free path: {ok}, cost {cost:.3f})"
        if k < ompl_drops:
            t_om, best, reached = ompl_time_to_cost(C2, R2, 1.02 * cost, args.cap)
            capped += not reached
            ot.append(t_om); rt_o.append(t_rx)
            line += (f"   OMPL {t_om:6.2f} s to <= {1.02 * cost:.3f} (best {best:.3f}{'' if reached else ', CAPPED'})")
        print(line)
        P.remove_obstacle(disc.id)
    p50, p99 = quantile_ms(rt, 0.5), quantile_ms(rt, 0.99)
    print(f"RRT^X replanning over {drops} drops: p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {1e3 * max(rt):.2f} ms; "
          f"{drops - bad}/{drops} paths collision-free")
    ratio_replan = statistics.median(ot) / statistics.median(rt_o)
    print(f"OMPL from scratch over the first {ompl_drops}: p50 {statistics.median(ot):.2f} s, "
          f"p99 {float(np.quantile(ot, 0.99)):.2f} s ({capped} capped runs counted at the cap); "
          f"median ratio on those drops {ratio_replan:.0f}")

    # 3b. an event far from the path, against the tree's size (benchmarks/rrtx_events.py)
    from rrtx_events import measure as measure_events

    sizes = [10000, 40000] if args.quick else [int(v) for v in args.event_sizes.split(",")]
    print(f"\n## 3b. add + remove of a far disc (benchmarks/rrtx_events.py) at {', '.join(map(str, sizes))} nodes, "
          "21 repeats each")
    ev = measure_events(sizes, 21, out=lambda line: print(line, flush=True))
    ev_ms = ev["event_ms"][ev["mid"]]
    print(f"event at {ev['mid']} nodes: median {ev_ms:.3f} ms; per cut edge {sizes[-1]} over {sizes[0]} nodes "
          f"{ev['per_cut_edge_cost']:.2f} (flat: <= 2)")

    # 4. moving discs
    speeds = (1.0, 2.0, 3.0, 4.0)
    trials = 2 if args.quick else args.moving_trials
    print(f"\n## 4. moving discs (SMART Scenario 1: 15 discs of 1 m, robot 4 m/s, dt 0.1 s), {trials} seeds per speed, "
          f"{args.moving_nodes} nodes before the start, {args.moving_samples} samples per step")
    wins, lat_all = 0, []
    for v in speeds:
        res = [moving_trial(s, v, eps, args.moving_nodes, args.moving_samples) for s in range(trials)]
        w = sum(r[0] for r in res)
        wins += w
        lat = [x for r in res for x in r[2]]
        lat_all += lat
        why = {o: sum(r[1] == o for r in res) for o in ("collision", "timeout")}
        print(f"disc speed {v:.0f} m/s: success {w}/{trials} ({why['collision']} collisions, {why['timeout']} timeouts); "
              f"replanning per step p50 {quantile_ms(lat, 0.5):.2f} ms, p99 {quantile_ms(lat, 0.99):.2f} ms "
              f"over {len(lat)} steps", flush=True)
    mov_rate = wins / (trials * len(speeds))
    mov50, mov99 = quantile_ms(lat_all, 0.5), quantile_ms(lat_all, 0.99)
    print(f"moving discs, all speeds: success {wins}/{trials * len(speeds)} ({100 * mov_rate:.0f} %), "
          f"replanning p50 {mov50:.2f} ms, p99 {mov99:.2f} ms over {len(lat_all)} steps")
    P = rrtx(C, R, 500, eps)
    t0 = time.perf_counter()
    P.grow(100_000)
    t100 = time.perf_counter() - t0
    print(f"\n20,000 samples wall time {t20:.2f} s; 100,000 samples {t100:.2f} s, {P.n} nodes (< 10 s: {t100 < 10})")
    native = "" if ratio_native is None else f" rrtx_vs_ompl_native_nodes_per_s={ratio_native:.2f}"
    print(f"RATIO rrtx_vs_ompl_nodes_per_s={ratio_nodes:.2f} rrtx_vs_ompl_replan={ratio_replan:.1f}{native} "
          f"rrtx_replan_p50_ms={p50:.2f} rrtx_replan_p99_ms={p99:.2f} replan_drops={drops} "
          f"moving_success={mov_rate:.2f} moving_replan_p50_ms={mov50:.2f} moving_replan_p99_ms={mov99:.2f} "
          f"event_ms_{ev['mid'] // 1000}k={ev_ms:.3f} per_cut_edge_cost_{ev['tag']}={ev['per_cut_edge_cost']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
