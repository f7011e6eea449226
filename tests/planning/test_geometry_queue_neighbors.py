"""Exact geometry against shapely, the indexed heap against a reference, the index against brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from rrtqx.errors import ParameterError
from rrtqx.planning.geometry import Circle, ConvexPolygon, ObstacleSet, regular_polygon
from rrtqx.planning.queue import IndexedHeap

coord = st.floats(-10, 10, allow_nan=False).map(lambda v: round(v, 6))


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, coord, coord, st.floats(0.1, 5))
def test_segment_disc_matches_shapely(x0, y0, x1, y1, cx, cy, r):
    d = LineString([(x0, y0), (x1, y1)]).distance(Point(cx, cy)) if (x0, y0) != (x1, y1) else np.hypot(x0 - cx, y0 - cy)
    if abs(d - r) < 1e-7:
        return  # tangency: decided by rounding
    got = Circle("c", (cx, cy), r).segments_hit([[x0, y0]], [[x1, y1]])[0]
    assert got == (d <= r)


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, coord, coord, st.floats(0.5, 5), st.integers(3, 9), st.floats(0, 6.3))
def test_segment_polygon_matches_shapely(x0, y0, x1, y1, cx, cy, r, k, ph):
    v = regular_polygon(k, r, phase=ph) + [cx, cy]
    poly = Polygon(v)
    seg = LineString([(x0, y0), (x1, y1)]) if (x0, y0) != (x1, y1) else Point(x0, y0)
    if abs(seg.distance(poly.exterior)) < 1e-7:
        return
    assert ConvexPolygon("p", v).segments_hit([[x0, y0]], [[x1, y1]])[0] == seg.intersects(poly)
    # the ObstacleSet fast path agrees with the general path
    S = ObstacleSet([ConvexPolygon("p", v)], bounds=[[-10, 10], [-10, 10]], reach=30.0)
    assert S.free_from((x0, y0), np.array([[x1, y1]]), 30.0)[0] == (not seg.intersects(poly))


def test_near_parallel_segment_is_exact_and_silent():
    """A segment almost parallel to an edge makes ``(b - n.p) / n.d`` overflow to +-inf; the clip reads it rightly."""
    from rrtqx.planning.geometry import segments_hit_polygon

    p, q = np.array([[-1.0, 0.0]]), np.array([[2.0, 1e-310]])  # n.d is subnormal: 1 / n.d overflows
    got = []
    for y0, y1 in [(1.0, 2.0), (-1.0, 1.0), (0.0, 1.0), (-2.0, -1.0)]:  # above, across, touching, below
        sq = ConvexPolygon("s", [[0, y0], [1, y0], [1, y1], [0, y1]])
        with np.errstate(all="raise"):
            got.append(bool(segments_hit_polygon(p, q, sq.normals, sq.offsets)[0]))
    assert got == [False, True, True, False]


def test_polygon_validation():
    with pytest.raises(ParameterError, match="convex"):
        ConvexPolygon("a", [[0, 0], [4, 0], [2, 1], [4, 4], [0, 4]])
    with pytest.raises(ParameterError, match="at least 3"):
        ConvexPolygon("a", [[0, 0], [1, 0]])
    with pytest.raises(ParameterError, match="convex|degenerate"):
        ConvexPolygon("a", [[0, 0], [1, 1], [1, 0], [0, 1]])  # self-intersecting bow tie
    with pytest.raises(ParameterError, match="convex"):
        ConvexPolygon("a", [[0, 0], [3, 2], [3, 0], [0, 1]])  # bow tie with non-zero signed area
    with pytest.raises(ParameterError):
        Circle("c", (0, 0), -1)
    cw = ConvexPolygon("cw", [[0, 0], [0, 1], [1, 1], [1, 0]])  # clockwise input is stored CCW
    v = cw.vertices
    assert np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]) > 0


def test_distance_and_contains_match_shapely():
    rng = np.random.default_rng(0)
    sq = ConvexPolygon("s", [[0, 0], [2, 0], [2, 1], [0, 1]])
    c = Circle("c", (5, 5), 1.5)
    pts = rng.uniform(-3, 8, size=(200, 2))
    assert np.allclose(sq.distance(pts), [Polygon(sq.vertices).distance(Point(*p)) for p in pts])
    assert np.allclose(c.distance(pts), [max(0, Point(*p).distance(Point(5, 5)) - 1.5) for p in pts])
    assert np.array_equal(sq.contains(pts), [Polygon(sq.vertices).covers(Point(*p)) for p in pts])


@settings(max_examples=50, deadline=None)
@given(st.integers(3, 8), st.floats(0.0, 2.0), st.integers(3, 16))
def test_minkowski_sum_with_regular_polygon(k, D, p):
    base = ConvexPolygon("b", regular_polygon(k, 1.0, phase=0.3) * [1.0, 0.6])
    aug = base.minkowski_regular(p, D)
    A = Polygon(aug.vertices)
    # circumscribed p-gon: the sum contains the exact disc augmentation (8), up to rounding
    assert A.buffer(1e-9).covers(Polygon(base.vertices).buffer(D, quad_segs=64).buffer(-1e-6))
    # and it is within the p-gon's vertex radius of the base
    R = D / np.cos(np.pi / p)
    assert Polygon(base.vertices).buffer(R * (1 + 1e-3) + 1e-9, quad_segs=64).covers(A)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["push", "pop", "remove"]), st.integers(0, 20), st.floats(0, 10)), max_size=80))
def test_heap_against_reference(ops):
    h, ref = IndexedHeap(), {}
    for op, item, k in ops:
        if op == "push":
            h.push(item, (k, -k)); ref[item] = (k, -k)
        elif op == "remove":
            assert h.remove(item) == (item in ref); ref.pop(item, None)
        elif ref:
            top = h.pop()
            assert ref[top] == min(ref.values())
            del ref[top]
        assert h.check(key_of=lambda i: ref[i]) == []
        assert len(h) == len(ref)
