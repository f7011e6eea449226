"""RRT^X in space: spheres, boxes and convex polytopes, checked by independent geometry.

The independent distance from a segment to an obstacle is computed without the planner's
predicate: for a sphere and a box by minimising the point-to-obstacle distance along the
segment (a convex function of the segment parameter, scipy's bounded scalar minimiser), for a
polytope by a small second-order cone program in cvxpy (the closest pair of a point of the segment
and a point of the polytope's hull of vertices).  Edge lengths are recomputed from coordinates and
the reference distances come from scipy's Dijkstra.
"""

from __future__ import annotations

import json

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from rrtqx.cli import main
from rrtqx.errors import DimensionError
from rrtqx.planning.geometry import TOUCH_TOL, Box, Circle, ConvexPolytope, ObstacleSet, Sphere
from rrtqx.planning.rrtx import RRTX

BOUNDS3 = [[0.0, 60.0], [0.0, 60.0], [0.0, 30.0]]


def seg_dist_ball(p, q, c, r):
    f = lambda t: max(np.linalg.norm(p + t * (q - p) - c) - r, 0.0)  # noqa: E731
    res = minimize_scalar(f, bounds=(0, 1), method="bounded", options={"xatol": 1e-12})
    return min(res.fun, f(0.0), f(1.0))


def seg_dist_box(p, q, lo, hi):
    f = lambda t: float(np.linalg.norm(np.maximum(np.maximum(lo - (p + t * (q - p)), p + t * (q - p) - hi), 0)))  # noqa: E731
    res = minimize_scalar(f, bounds=(0, 1), method="bounded", options={"xatol": 1e-12})
    return min(res.fun, f(0.0), f(1.0))


def seg_dist_hull(p, q, V):
    t = cp.Variable()
    lam = cp.Variable(len(V), nonneg=True)
    prob = cp.Problem(cp.Minimize(cp.norm(p + t * (q - p) - V.T @ lam)), [cp.sum(lam) == 1, t >= 0, t <= 1])
    prob.solve(solver=cp.CLARABEL)
    return float(prob.value)


def indep_dist(o, p, q):
    if isinstance(o, Box):
        return seg_dist_box(p, q, o.lo, o.hi)
    if isinstance(o, Sphere):
        return seg_dist_ball(p, q, o.center, o.radius)
    return seg_dist_hull(p, q, o.vertices)


def _city(rng, n=8):
    out = []
    for i in range(n):
        kind = i % 3
        c = rng.uniform([8, 8, 0], [52, 52, 20])
        if kind == 0:
            w = rng.uniform(3, 8, 2)
            out.append(Box(f"b{i}", [c[0] - w[0], c[1] - w[1], 0.0], [c[0] + w[0], c[1] + w[1], rng.uniform(8, 25)]))
        elif kind == 1:
            out.append(Sphere(f"s{i}", c, float(rng.uniform(2, 6))))
        else:
            out.append(ConvexPolytope(f"p{i}", c + rng.normal(0, 4, (7, 3))))
    return out


@pytest.mark.parametrize("seed", range(2))
def test_segment_tests_in_space_agree_with_independent_distances(seed):
    rng = np.random.default_rng(seed)
    obs = _city(rng, 6)
    for o in obs:
        p = rng.uniform([0, 0, 0], [60, 60, 30], (25, 3))
        q = p + rng.normal(0, 8, (25, 3))
        hit = o.segments_hit(p, q)
        scale = (o.radius + np.abs(o.center).max()) if isinstance(o, Sphere) else np.abs(o.vertices).max()
        for i in range(len(p)):
            d = indep_dist(o, p[i], q[i])
            if d <= 1e-9:
                assert hit[i], (o, p[i], q[i], d)
            elif d > 1e-6 * scale:
                assert not hit[i], (o, p[i], q[i], d)


def test_touching_a_box_or_a_sphere_in_space_is_never_free():
    b = Box("b", [10, 10, 0], [20, 30, 15])
    # along a face, along an edge, ending on a corner, grazing the top
    for p, q in (([5, 10, 5], [25, 10, 5]), ([5, 10, 15], [25, 10, 15]), ([0, 0, 0], [10, 10, 0]),
                 ([12, 5, 15], [12, 40, 15])):
        assert b.segments_hit(p, q)[0], (p, q)
    assert not b.segments_hit([5, 10 - 1e-3, 5], [25, 10 - 1e-3, 5])[0]
    rng = np.random.default_rng(4)
    for _ in range(2000):  # exactly tangent lines to random spheres
        c, r = rng.uniform(0, 50, 3), float(rng.uniform(0.5, 8))
        u = rng.normal(size=3); u /= np.linalg.norm(u)
        t = np.cross(u, rng.normal(size=3)); t /= np.linalg.norm(t)
        touch = c + r * u
        assert Sphere("s", c, r).segments_hit(touch - 3 * t, touch + 2 * t)[0]
        gap = 1e3 * TOUCH_TOL * (r + np.abs(c).max())
        assert not Sphere("s", c, r).segments_hit(touch + gap * u - 3 * t, touch + gap * u + 2 * t)[0]


def test_polytope_faces_and_validation():
    P = ConvexPolytope("p", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.1, 0.1, 0.1]])
    assert len(P.vertices) == 4 and len(P.normals) == 4  # the interior point is dropped
    assert np.allclose(np.linalg.norm(P.normals, axis=1), 1.0)
    assert P.contains([0.2, 0.2, 0.2])[0] and not P.contains([0.6, 0.6, 0.6])[0]
    with pytest.raises(Exception, match="degenerate"):
        ConvexPolytope("flat", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    with pytest.raises(DimensionError):
        ObstacleSet([Circle("c", [0, 0], 1)], bounds=BOUNDS3)


def _indep_g(pl, obs):
    X = pl.coords
    s, d, _ = pl.edges()
    free = np.array([all(indep_dist(o, X[a], X[b]) > 1e-7 for o in obs) for a, b in zip(s, d)], dtype=bool)
    w = np.maximum(np.linalg.norm(X[s] - X[d], axis=1), 1e-300)[free]
    G = coo_matrix((w, (d[free], s[free])), shape=(pl.n, pl.n)).tocsr()
    return dijkstra(G, indices=pl.goal)


def test_planner_in_space_keeps_its_invariants_and_dijkstra_through_churn():
    rng = np.random.default_rng(7)
    obs = [o for o in _city(rng, 6) if not isinstance(o, ConvexPolytope)]  # the cvxpy reference is slow
    pl = RRTX(BOUNDS3, [55.0, 55.0, 5.0], None, delta=6.0, epsilon=0.0, rng=np.random.default_rng(1),
              obstacles=obs[:2])
    pl.grow(700)
    present = list(obs[:2])
    for step, o in enumerate(obs[2:]):
        pl.add_obstacle(o)
        present.append(o)
        if step == 1:
            pl.remove_obstacle(present.pop(0).id)
        pl.grow(100)
        pl.reduce_inconsistency(full=True)
        assert not pl.invariant_report(), pl.invariant_report()[:3]
        ref, g = _indep_g(pl, present), pl.g
        fin = np.isfinite(ref)
        assert np.array_equal(fin, np.isfinite(g))
        assert np.allclose(g[fin], ref[fin], rtol=1e-9, atol=1e-9)


def test_the_path_in_space_is_free_and_near_the_straight_line_when_nothing_is_in_the_way():
    pl = RRTX(BOUNDS3, [50.0, 50.0, 20.0], [10.0, 10.0, 10.0], delta=5.0, epsilon=0.0, rng=np.random.default_rng(3))
    pl.grow(6000)
    direct = float(np.linalg.norm([40, 40, 10]))
    assert direct <= pl.path_cost() <= 1.08 * direct
    obs = [Box("b", [25, 25, 0], [35, 35, 30])]
    pl2 = RRTX(BOUNDS3, [50.0, 50.0, 20.0], [10.0, 10.0, 10.0], delta=5.0, rng=np.random.default_rng(3), obstacles=obs)
    pl2.grow(6000)
    path = pl2.path()
    assert path is not None and all(indep_dist(obs[0], a, b) > 0 for a, b in zip(path[:-1], path[1:]))
    assert pl2.path_cost() > direct


def test_plan_cli_in_space(capsys, tmp_path):
    world = {"bounds": BOUNDS3,
             "obstacles": [{"id": "b1", "box": {"min": [20, 20, 0], "max": [40, 40, 25]}},
                           {"id": "s1", "sphere": {"center": [45, 15, 10], "radius": 5}},
                           {"id": "p1", "polytope": [[10, 40, 0], [20, 40, 0], [15, 50, 0], [15, 45, 15]]}]}
    w = tmp_path / "city.json"
    w.write_text(json.dumps(world))
    ev = tmp_path / "ev.json"
    ev.write_text(json.dumps([{"after_samples": 300, "add": {"id": "s2", "sphere": {"center": [30, 50, 15],
                                                                                     "radius": 4}}},
                              {"after_samples": 600, "remove": "s1"}]))
    out_g, out_p = tmp_path / "g.json", tmp_path / "p.png"
    code = main(["plan", str(w), "--start", "5", "5", "5", "--goal", "55", "55", "10", "--samples", "2500",
                 "--delta", "5", "--events", str(ev), "--export", str(out_g), "--plot", str(out_p), "--json",
                 "--robot-radius", "1"])
    res = json.loads(capsys.readouterr().out)
    assert code == 0 and res["events_applied"] == 2 and len(res["path"][0]) == 3
    G = json.loads(out_g.read_text())
    assert set(G["nodes"][0]) == {"id", "xyz", "g", "lmc", "parent"}
    assert {o["id"] for o in G["obstacles"]} == {"b1", "p1", "s2"}
    assert out_p.stat().st_size > 10000
    # the robot radius: the path keeps 1 from the true box
    box = Box("b1", [20, 20, 0], [40, 40, 25])
    path = np.array(res["path"])
    assert all(seg_dist_box(a, b, box.lo, box.hi) >= 1 - 1e-9 for a, b in zip(path[:-1], path[1:]))
    for argv, field in ((["--start", "5", "5"], "--start"), (["--start", "5", "5", "5", "5"], "--start")):
        code = main(["plan", str(w), *argv, "--goal", "55", "55", "10", "--samples", "10"])
        assert code == 2 and field in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"bounds": BOUNDS3, "obstacles": [{"id": "c", "circle": {"center": [1, 1], "radius": 1}}]}))
    code = main(["plan", str(bad), "--start", "5", "5", "5", "--goal", "55", "55", "10", "--samples", "10"])
    err = capsys.readouterr().err
    assert code == 2 and "circle in a 3-D world" in err and err.count("\n") == 1


def test_shapes_refuse_the_other_dimension():
    with pytest.raises(DimensionError):
        Circle("c", [0.0, 0.0, 0.0], 1.0)
    with pytest.raises(DimensionError):
        Sphere("s", [0.0, 0.0], 1.0)
    with pytest.raises(DimensionError):
        Box("b", [0, 0], [1, 1])
    with pytest.raises(DimensionError):
        ConvexPolytope("p", [[0, 0], [1, 0], [0, 1], [1, 1]])
    with pytest.raises(DimensionError):
        Sphere("s", [0, 0, 0], 1).segments_hit([[0, 0]], [[1, 1]])


def test_box_distance_is_the_distance_to_its_nearest_point():
    """Box.distance against the projection onto the box (0 inside), random boxes and points."""
    from rrtqx.planning.geometry import Box

    rng = np.random.default_rng(5)
    for _ in range(20):
        lo = rng.uniform(-5, 5, 3)
        hi = lo + rng.uniform(0.1, 4, 3)
        pts = rng.uniform(-10, 10, (50, 3))
        want = np.linalg.norm(pts - np.clip(pts, lo, hi), axis=1)
        assert np.allclose(Box("b", lo, hi).distance(pts), want, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-500, 500), min_size=3, max_size=3), st.lists(st.floats(1e-3, 100), min_size=3, max_size=3))
def test_a_box_has_the_faces_of_its_corners_hull(lo, size):
    """A box writes its faces without computing the hull: they are the hull's (scipy's, through
    ConvexPolytope) bit for bit, in the same order, and so are its vertices, tolerant offsets and bounding ball."""
    lo = np.array(lo)
    hi = lo + np.array(size)
    b = Box("b", lo, hi)
    h = ConvexPolytope("b", np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]))
    for f in ("vertices", "normals", "offsets", "hit_offsets"):
        np.testing.assert_array_equal(getattr(b, f), getattr(h, f))
    np.testing.assert_array_equal(b.bounding_circle[0], h.bounding_circle[0])
    assert b.bounding_circle[1] == h.bounding_circle[1]
