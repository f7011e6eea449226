"""Every query path of ObstacleSet (grid prefilter, vectorised, per-obstacle) against shapely and
against each other, through additions and removals (slots reused, polygons of more vertices)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from rrtqx.errors import DimensionError, ParameterError
from rrtqx.planning import _rrtx_kernel as K
from rrtqx.planning.geometry import TOUCH_TOL, Circle, ConvexPolygon, ObstacleSet, regular_polygon

BOUNDS = [[-30.0, 20.0], [-10.0, 40.0]]  # not at the origin: a sign error in the grid shows


def _shape(o):
    return Point(o.center).buffer(o.radius, quad_segs=64) if isinstance(o, Circle) else Polygon(o.vertices)


def _random_obstacles(rng, n, tag):
    out = []
    for i in range(n):
        c = rng.uniform([-28, -8], [18, 38])
        if rng.random() < 0.5:
            out.append(Circle(f"{tag}{i}", c, float(rng.uniform(0.5, 4))))
        else:
            k = int(rng.integers(3, 11))
            out.append(ConvexPolygon(f"{tag}{i}", regular_polygon(k, float(rng.uniform(0.5, 4)),
                                                                  phase=float(rng.uniform(0, 1))) * [1.0, 0.6] + c))
    return out


def _exact_hit(obs, p, q):
    return np.array([any(o.segments_hit(p[i], q[i])[0] for o in obs) for i in range(len(p))], dtype=bool)


def _check_all_paths(S: ObstacleSet, obs, rng, reach):
    pts = rng.uniform([-30, -10], [20, 40], (300, 2))
    inside = np.array([any(o.contains(x)[0] for o in obs) for x in pts])
    assert np.array_equal(S.points_in(pts), inside)
    assert np.array_equal(np.array([not S.point_free((float(x), float(y))) for x, y in pts]), inside)
    # shapely agrees away from the boundary band
    shapes = [_shape(o) for o in obs]
    inner = [sh.buffer(-1e-3) for sh in shapes]
    for x, flag in zip(pts[:100], inside):
        d = min((sh.distance(Point(x)) for sh in shapes), default=np.inf)
        if d > 1e-3:
            assert not flag
        elif any(sh.contains(Point(x)) for sh in inner):
            assert flag
    p = pts[:150]
    q = p + rng.normal(0, reach / 2, (150, 2))
    exact = _exact_hit(obs, p, q)
    assert np.array_equal(S.segments_hit(p, q), exact)
    # the planner's compiled tests read the same arrays and agree
    O = (S._cc, S._cr, S._pn, S._pb, S._pbc, S._pbr)
    assert np.array_equal(np.array([K.segment_hits(O, p[i], q[i]) for i in range(len(p))]), exact)
    assert np.array_equal(np.array([K.point_in(O, x) for x in pts]), inside)
    assert np.array_equal(S.segments_hit(p, q, only=obs), exact)
    for i in range(len(p)):
        ln = float(np.hypot(*(q[i] - p[i])))
        assert S.free_from(p[i], q[i:i + 1], max(ln, 1e-12))[0] == (not exact[i])
        if i < 50:
            seg = LineString([p[i], q[i]])
            d = min((sh.distance(seg) for sh in shapes), default=np.inf)
            if d > 0.05:
                assert not exact[i]
    # many targets from one point, the planner's call
    x0 = pts[0]
    tg = x0 + rng.normal(0, reach / 3, (60, 2))
    mx = float(np.hypot(*(tg - x0).T).max())
    want = ~_exact_hit(obs, np.repeat(x0[None], 60, 0), tg)
    assert np.array_equal(S.free_from(x0, tg, mx), want)


@pytest.mark.parametrize("seed", range(4))
def test_every_query_path_agrees_through_churn(seed):
    rng = np.random.default_rng(seed)
    reach = 3.0
    obs = _random_obstacles(rng, 12, "a")
    S = ObstacleSet(obs, bounds=BOUNDS, reach=reach)
    _check_all_paths(S, obs, rng, reach)
    for step in range(6):
        for o in list(obs)[: int(rng.integers(1, 4))]:
            S.remove(o.id)
            obs.remove(o)
        new = _random_obstacles(rng, int(rng.integers(1, 5)), f"s{step}_")
        for o in new:
            S.add(o)
        obs.extend(new)
        assert sorted(S.ids()) == sorted(o.id for o in obs) and len(S) == len(obs)
        _check_all_paths(S, obs, rng, reach)
    # a set without a grid answers the same
    _check_all_paths(ObstacleSet(obs), obs, rng, reach)


def test_ids_and_errors():
    a, b = Circle("a", [0, 0], 1), ConvexPolygon("b", [[2, 2], [3, 2], [3, 3]])
    S = ObstacleSet([a, b], bounds=BOUNDS, reach=2.0)
    assert "a" in S and S.get("b") is b and S.ids() == ["a", "b"] and list(S) == [a, b]
    with pytest.raises(ParameterError, match="duplicate"):
        S.add(Circle("a", [5, 5], 1))
    with pytest.raises(ParameterError, match="duplicate"):
        ObstacleSet([a, Circle("a", [5, 5], 1)])
    assert S.remove("a") is a and "a" not in S
    with pytest.raises(KeyError):
        S.remove("a")
    assert not S.segments_hit(np.zeros((0, 2)), np.zeros((0, 2))).size
    with pytest.raises(DimensionError):
        S.points_in(np.zeros((2, 3)))
    assert S.points_in([2.5, 2.2]).shape == (1,) and S.points_in([2.5, 2.2])[0]


def test_polygon_orientation_and_convexity():
    sq = [[0, 0], [1, 0], [1, 1], [0, 1]]
    ccw, cw = ConvexPolygon("a", sq), ConvexPolygon("b", sq[::-1])
    assert {tuple(v) for v in ccw.vertices.tolist()} == {tuple(v) for v in cw.vertices.tolist()}
    for P in (ccw, cw):  # outward normals, offsets of a unit square
        assert np.allclose(np.sort(P.offsets), [0, 0, 1, 1])
        assert P.contains([0.5, 0.5])[0] and not P.contains([1.5, 0.5])[0]
    ConvexPolygon("collinear", [[0, 0], [0.5, 0], [1, 0], [1, 1], [0, 1]])
    with pytest.raises(ParameterError, match="convex"):
        ConvexPolygon("dent", [[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]])
    with pytest.raises(ParameterError, match="convex"):
        ConvexPolygon("bowtie", [[0, 0], [4, 0], [0, 2], [1, 3]])
    with pytest.raises(ParameterError, match="degenerate"):
        ConvexPolygon("flat", [[0, 0], [1, 1], [2, 2]])


@pytest.mark.parametrize("k", [3, 4, 7, 16])
def test_regular_polygons_inscribed_and_circumscribed(k):
    ins = regular_polygon(k, 2.0)
    out = regular_polygon(k, 2.0, circumscribed=True)
    assert np.allclose(np.hypot(*ins.T), 2.0)
    assert np.allclose(np.hypot(*out.T), 2.0 / np.cos(np.pi / k))
    P = ConvexPolygon("o", out)
    # the circumscribed polygon's edges touch the circle: distance from the centre to every edge = 2
    assert np.allclose(P.offsets, 2.0)
    assert Polygon(out).contains(Point(0, 0).buffer(2.0 * (1 - 1e-9), quad_segs=64))


def test_tolerance_scales_with_the_obstacle():
    c = Circle("c", [1e6, 0], 1.0)
    assert c.hit_radius == pytest.approx(1.0 + TOUCH_TOL * (1.0 + 1e6))
    assert c.segments_hit([1e6 - 2, 1.0 + 1e-4], [1e6 + 2, 1.0 + 1e-4])[0]  # within 1e-3: the band
    assert not c.segments_hit([1e6 - 2, 1.0 + 1e-2], [1e6 + 2, 1.0 + 1e-2])[0]
    assert c.distance([[1e6, 2.0]])[0] == pytest.approx(1.0)


def test_bounding_circles_contain_and_fit_the_obstacle():
    rng = np.random.default_rng(5)
    for _ in range(50):
        P = _random_obstacles(rng, 1, "b")[0]
        c, r = P.bounding_circle
        pts = P.vertices if isinstance(P, ConvexPolygon) else P.center + P.radius * np.array([[1.0, 0.0]])
        far = float(np.hypot(*(pts - c).T).max())
        assert far <= r <= far * (1 + 1e-6) + 1e-6


@pytest.mark.parametrize("D", [0.0, 0.5, 3.0])
def test_an_inflated_disc_is_the_exact_minkowski_sum(D):
    c = Circle("c", [3.0, -2.0], 1.5).inflated(D)
    assert c.radius == 1.5 + D and np.allclose(c.center, [3.0, -2.0]) and c.id == "c"
    assert Circle("c", [0, 0], 1).inflated(D, new_id="k").id == "k"
    with pytest.raises(ParameterError):
        Circle("c", [0, 0], 1).inflated(-1.0)


def test_a_reused_slot_forgets_the_larger_polygon_it_held():
    S = ObstacleSet([ConvexPolygon("big", regular_polygon(10, 3.0) + [10, 20])], bounds=BOUNDS, reach=3.0)
    S.remove("big")
    tri = ConvexPolygon("tri", [[8, 18], [14, 18], [11, 24]])
    S.add(tri)  # takes the freed slot; its padded half-planes must never bind
    inside = np.array([[11.0, 20.0], [9.0, 18.5], [13.0, 18.5]])
    assert S.points_in(inside).all() and not S.point_free((11.0, 20.0))
    assert S.segments_hit([[0.0, 20.0]], [[20.0, 20.0]])[0]
    assert not S.free_from((11.0, 17.0), np.array([[11.0, 19.0]]), 2.0)[0]


def test_queries_from_outside_the_grid_take_the_exact_path():
    S = ObstacleSet([Circle("c", [19.0, 0.0], 1.0)], bounds=BOUNDS, reach=3.0)
    assert not S.free_from((21.5, 0.0), np.array([[19.5, 0.0]]), 2.0)[0]  # from outside the bounds
    assert S.free_from((21.5, 5.0), np.array([[21.5, 7.0]]), 2.0)[0]
    assert not S.point_free((19.0, 0.5)) and S.point_free((25.0, 0.0))


@pytest.mark.parametrize("scale", [1.0, 50.0, 1e4])
def test_a_slightly_reflex_polygon_is_refused_at_every_scale(scale):
    """A square whose one vertex is pushed inward by 1e-4 of its side is not convex, however large it is;
    the square itself is."""
    sq = scale * np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, 1.0], [0.0, 1.0]])
    ConvexPolygon("ok", sq)
    bent = sq.copy()
    bent[3, 1] -= 1e-4 * scale
    with pytest.raises(ParameterError, match="convex"):
        ConvexPolygon("bent", bent)
