"""Asymptotic optimality in practice (issue 4): the forest of the benchmark.

The exact optimum comes from ``rrtqx.planning.visibility`` (tangent segments and arcs around
the discs); it is itself checked against an independent polygon visibility graph built with
shapely (inscribed and circumscribed polygons bracket the disc optimum).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from conftest import shapely_path_free

from rrtqx.planning.geometry import Circle
from rrtqx.planning.rrtx import RRTX
from rrtqx.planning.visibility import shortest_path_among_discs

START, GOAL = (-40.0, 40.0), (0.0, -40.0)


def forest(seed=1, n=30):
    rng = np.random.default_rng(seed)
    C, R = [], []
    while len(C) < n:
        c = rng.uniform(-50, 50, 2); r = rng.uniform(2, 4)
        if min(np.hypot(*(c - START)), np.hypot(*(c - GOAL))) < r + 1:
            continue
        C.append(c); R.append(r)
    return np.array(C), np.array(R)


def polygon_visibility(start, goal, polys):
    """Shortest path among polygons (vertex visibility graph, shapely for visibility)."""
    union = unary_union(polys)
    interior = union.buffer(-1e-7)
    nodes = [start, goal] + [p for P in polys for p in list(P.exterior.coords)[:-1]]
    nodes = [p for p in nodes if not interior.contains(Point(p))]
    rows, cols, w = [], [], []
    for i, j in itertools.combinations(range(len(nodes)), 2):
        s = LineString([nodes[i], nodes[j]])
        if not s.intersects(interior):
            rows += [i, j]; cols += [j, i]; w += [s.length] * 2
    G = coo_matrix((w, (rows, cols)), shape=(len(nodes),) * 2).tocsr()
    return float(dijkstra(G, indices=0)[1])


@pytest.mark.parametrize("seed", [3, 4])
def test_exact_optimum_is_bracketed_by_polygon_graphs(seed):
    rng = np.random.default_rng(seed)
    C = rng.uniform(-6, 6, (5, 2)); R = rng.uniform(0.8, 2.0, 5)
    s, g = (-9.0, -9.0), (9.0, 9.0)
    exact, poly = shortest_path_among_discs(s, g, C, R)
    k = 24
    inner = [Polygon(c + r * np.stack([np.cos(a), np.sin(a)], 1))
             for c, r in zip(C, R) for a in [np.linspace(0, 2 * np.pi, k, endpoint=False)]]
    outer = [Polygon(c + r / math.cos(math.pi / k) * np.stack([np.cos(a), np.sin(a)], 1))
             for c, r in zip(C, R) for a in [np.linspace(0, 2 * np.pi, k, endpoint=False)]]
    lo, hi = polygon_visibility(s, g, inner), polygon_visibility(s, g, outer)
    assert lo - 1e-9 <= exact <= hi + 1e-9
    assert hi - lo < 0.05 * exact
    shrunk = [Circle(str(i), c, r * (1 - 1e-6)) for i, (c, r) in enumerate(zip(C, R))]
    assert shapely_path_free(poly, shrunk)


@pytest.mark.slow
def test_rrtx_gap_within_one_percent_and_shrinking():
    """Path cost within 1% of the optimum at 20,000 samples; the gap shrinks with samples."""
    C, R = forest(1)
    opt, _ = shortest_path_among_discs(START, GOAL, C, R)
    obs = [Circle(f"t{i}", c, r) for i, (c, r) in enumerate(zip(C, R))]
    P = RRTX([[-50, 50], [-50, 50]], GOAL, START, delta=5.0, epsilon=0.0, rng=np.random.default_rng(5),
             obstacles=obs)
    gaps = []
    done = 0
    for m in (2000, 5000, 20000):
        P.grow(m - done); done = m
        c = P.path_cost()
        assert c is not None and c >= opt * (1 - 1e-9)
        assert shapely_path_free(P.path(), obs)
        gaps.append(c / opt - 1)
    assert gaps[-1] < 0.01, gaps
    assert gaps[0] > gaps[1] > gaps[2], gaps
