"""RRT^X against independent geometry and an independent shortest path (toolbox checks of the report).

On a world of discs and one of convex polygons, RRT^X grows a graph and then lives through a
sequence of obstacle changes (add, remove, grow by an augmentation, add again, and remove an obstacle
whose edges another one inside it also blocks). After every change:

* its own invariants I1-I9 hold (:meth:`~rrtqx.planning.rrtx.RRTX.invariant_report`);
* every node's cost-to-goal g equals a Dijkstra distance on the exported graph whose edge costs are
  recomputed here from the node coordinates (shapely decides which edges an obstacle blocks);
* every edge the planner calls free misses every obstacle and every edge it calls blocked meets
  one, by shapely (closed sets: touching is blocking).

Nothing here shares code with the planner's geometry.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["planner_checks", "churn_world"]

BOUNDS = [[0.0, 10.0], [0.0, 10.0]]
GOAL = (1.0, 1.0)
START = (9.0, 9.0)


def churn_world(kind: str, rng: np.random.Generator):
    """Initial obstacles and a sequence of changes of one kind (``"disc"`` or ``"polygon"``)."""
    from rrtqx.planning.geometry import Circle, ConvexPolygon, regular_polygon

    def make(oid):
        while True:
            c = rng.uniform(2.0, 8.0, size=2)
            r = float(rng.uniform(0.4, 1.2))
            if min(np.hypot(*(c - GOAL)), np.hypot(*(c - START))) > r + 0.4:
                break
        if kind == "disc":
            return Circle(oid, tuple(c), r)
        v = regular_polygon(int(rng.integers(3, 7)), r, phase=float(rng.uniform(0, 6.28))) * [1.0, rng.uniform(0.5, 1)]
        return ConvexPolygon(oid, v + c)

    def around(o, oid):
        """A larger copy of ``o`` around it: every edge ``o`` blocks it blocks too."""
        if kind == "disc":
            return Circle(oid, tuple(o.center), 1.5 * o.radius)
        c = o.vertices.mean(axis=0)
        return ConvexPolygon(oid, c + 1.5 * (o.vertices - c))

    obs = [make(f"o{i}") for i in range(3)]
    inner = make("n3")
    ops = [("add", make("n0")), ("replace", "o0", 0.3), ("remove", "o1"), ("add", make("n1")), ("samples", 150),
           ("remove", "n0"), ("replace", "o2", 0.5), ("add", make("n2")),
           # an obstacle added around another and removed: the inner one's edges stay blocked
           ("add", inner), ("add", around(inner, "n4")), ("remove", "n4")]
    return obs, ops


def _independent_costs(graph: dict, obstacles) -> tuple[np.ndarray, int, int]:
    """Edge costs from coordinates (None where shapely says blocked); counts of disagreements.

    Every edge is a shapely segment (a point when its ends coincide); a disc blocks it when their distance
    is at most the radius, a polygon when they intersect (shapely's vectorised predicates, all edges at once).
    """
    import shapely

    xy = np.array([v["xy"] for v in graph["nodes"]], float)
    edges = graph["edges"]
    n = len(graph["nodes"])
    if not edges:
        return dijkstra(coo_matrix((n, n)).tocsr(), indices=graph["goal"]), 0, 0
    src = np.array([e["from"] for e in edges], int)
    dst = np.array([e["to"] for e in edges], int)
    a, b = xy[src], xy[dst]
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    same = np.all(a == b, axis=1)
    lines[same] = shapely.points(a[same])
    blocked = np.zeros(len(edges), bool)
    for o in obstacles:
        if o.kind == "circle":
            blocked |= shapely.distance(lines, shapely.Point(*o.center)) <= o.radius
        else:
            blocked |= shapely.intersects(lines, shapely.Polygon(o.vertices))
    planner_blocked = np.array([e["cost"] is None for e in edges])
    free = ~blocked
    w = np.hypot(*(b[free] - a[free]).T)
    G = coo_matrix((np.maximum(w, 1e-300), (dst[free], src[free])), shape=(n, n)).tocsr()
    return dijkstra(G, indices=graph["goal"]), int(np.sum(blocked != planner_blocked)), len(edges)


def _audit(P) -> dict:
    graph = P.export_graph()
    obstacles = list(P.obstacles)
    dist, disagree, checked = _independent_costs(graph, obstacles)
    g = np.array([np.inf if v["g"] is None else v["g"] for v in graph["nodes"]])
    fin = np.isfinite(g) | np.isfinite(dist)
    both = np.isfinite(g) & np.isfinite(dist)
    gap = float(np.max(np.abs(g[both] - dist[both]) / (1.0 + dist[both]))) if both.any() else 0.0
    return {"invariants": len(P.invariant_report()), "finite_mismatch": int(np.sum(np.isfinite(g[fin]) != np.isfinite(dist[fin]))),
            "g_vs_dijkstra": gap, "edge_disagreements": disagree, "edges": checked, "nodes": len(g)}


def planner_checks(seed: int = 0) -> list:
    """The two planner checks of the report, over a disc world and a polygon world with churn."""
    from rrtqx_verify.checks.result import CheckResult
    from rrtqx.planning.rrtx import RRTX

    audits = []
    for kind in ("disc", "polygon"):
        rng = np.random.default_rng(seed + (0 if kind == "disc" else 1))
        obs, ops = churn_world(kind, rng)
        P = RRTX(np.array(BOUNDS), GOAL, None, delta=1.5, epsilon=0.0, ball_constant=6.0, rng=rng, obstacles=obs)
        P.grow(600)
        audits.append(("grown", kind, _audit(P)))
        for op in ops:
            if op[0] == "add":
                P.add_obstacle(op[1])
            elif op[0] == "remove":
                P.remove_obstacle(op[1])
            elif op[0] == "replace":
                o = P.obstacles.get(op[1])
                P.replace_obstacle(op[1], o.inflated(op[2]) if o.kind == "circle" else o.minkowski_regular(6, op[2]))
            else:
                P.grow(op[1])
            audits.append((op[0], kind, _audit(P)))
    worst_g = max(a["g_vs_dijkstra"] for _, _, a in audits)
    inv = sum(a["invariants"] + a["finite_mismatch"] for _, _, a in audits)
    edges = sum(a["edges"] for _, _, a in audits)
    dis = sum(a["edge_disagreements"] for _, _, a in audits)
    nothing = edges == 0 or all(a["nodes"] < 10 for _, _, a in audits)
    c1 = CheckResult("planner.dijkstra", "RRT^X (Otte & Frazzoli 2016), Algorithm 2",
                     "after every obstacle change, RRT^X's invariants hold and g is the shortest distance to the goal",
                     measured={"invariant_violations": inv, "max_relative_g_gap": worst_g}, threshold={"violations": 0, "gap": 1e-9},
                     verdict="FAIL" if nothing or inv or worst_g > 1e-9 else "PASS",
                     evidence=(f"{len(audits)} states over a disc and a polygon world (add, remove, grow, sample): "
                               f"{inv} invariant violations, g against Dijkstra on coordinate costs {worst_g:.2g}"
                               + ("; evaluated nothing" if nothing else "")))
    c2 = CheckResult("planner.edges", "Algorithm 2 (collision checks)",
                     "every edge RRT^X calls free misses the obstacles and every blocked one meets one (shapely)",
                     measured={"disagreements": dis, "edges": edges}, threshold=0,
                     verdict="FAIL" if nothing or dis else "PASS",
                     evidence=f"{edges} edge checks over {len(audits)} states: {dis} disagree with shapely")
    return [c1, c2]
