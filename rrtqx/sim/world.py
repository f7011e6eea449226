"""The simulated world of Section VI-B: random forests of convex trees, perception, schedules.

The world holds the *true* obstacles. The rover never reads them directly: it perceives the
obstacles omnidirectionally within a radius (20 in the paper), so trees "appear" as it drives
(:meth:`World.perceive`), and the truth is used only by the simulator to measure the true
clearance of the actual trajectory at every step (:meth:`World.clearance`).

Forests
    :func:`random_forest` draws ``trees`` convex polygons: centres uniform in the bounds (inset
    by the largest radius), radii uniform in ``tree_radius``, ``k`` vertices on the circle of that
    radius at jittered angles (points on a circle are in convex position, so every tree is a
    convex polygon by construction). A tree is rejected if its bounding disc comes within
    ``min_gap`` of another tree's, or within ``clear_radius`` of the start or the goal, so passages
    of at least ``min_gap`` exist between trees and the endpoints are free.
Dynamic obstacles (``dynamic``)
    ``"static"``: nothing changes. ``"vanish"``: a fraction ``dynamic_fraction`` of the trees
    alternates between present and absent with exponential holding times of means
    ``mean_present`` and ``mean_absent`` (starting present). ``"move"``: those trees jump, at
    the same kind of random times, to a new position up to ``move_distance`` away (kept in the
    bounds and clear of start and goal). Every schedule is drawn up front from the trial's
    generator, so a seed fixes the whole world history.
Appearance rule
    A tree that reappears (or lands after a move) never materialises on top of the rover:
    the change is deferred while the rover is within ``appear_margin`` of the new shape, and
    applied at the first step it is not. Without this rule a collision would measure the world,
    not the planner. Deferred changes are counted (``World.deferred``).
Clearance
    Signed distance from a point to the union of the present trees: the Euclidean distance to
    the nearest edge outside every tree, and minus the penetration depth ``min_l max_i
    (n_i . x - b_i)`` inside one. Compiled loops over the edges of all present trees (one point,
    as every simulation step asks, costs a microsecond); checked against shapely in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from rrtqx.errors import ParameterError
from rrtqx.planning.geometry import ConvexPolygon

__all__ = ["World", "random_forest", "random_tree", "EdgeSet"]


def random_tree(rng: np.random.Generator, center, radius: float, k: int, tree_id: str) -> ConvexPolygon:
    """A convex polygon with ``k`` vertices on the circle ``(center, radius)`` at jittered angles.

    Parameters
    ----------
    rng : numpy.random.Generator
    center : array_like (2,)
    radius : float
    k : int
        Number of vertices (>= 3).
    tree_id : str

    Returns
    -------
    ConvexPolygon
    """
    phase = rng.uniform(0.0, 2 * np.pi)
    ang = phase + 2 * np.pi * (np.arange(k) + rng.uniform(0.0, 0.6, size=k)) / k
    c = np.asarray(center, float)
    v = c[None, :] + radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return ConvexPolygon(tree_id, v)


class EdgeSet:
    """All edges of a set of convex polygons stacked for vectorised distance queries.

    Parameters
    ----------
    polygons : sequence of ConvexPolygon
    """

    def __init__(self, polygons):
        polygons = list(polygons)
        self.ids = [p.id for p in polygons]
        self.count = len(polygons)
        if not polygons:
            self.a = np.zeros((0, 2)); self.ab = np.zeros((0, 2)); self.inv = np.zeros(0)
            self.owner = np.zeros(0, dtype=np.intp); self.starts = np.zeros(0, dtype=np.intp)
            self.normals = np.zeros((0, 2)); self.offsets = np.zeros(0)
            return
        a = np.concatenate([p.vertices for p in polygons])
        b = np.concatenate([np.roll(p.vertices, -1, axis=0) for p in polygons])
        self.a = a
        self.ab = b - a
        self.inv = 1.0 / np.einsum("ij,ij->i", self.ab, self.ab)
        sizes = np.array([len(p.vertices) for p in polygons])
        self.owner = np.repeat(np.arange(len(polygons)), sizes)
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        self.normals = np.concatenate([p.normals for p in polygons])
        self.offsets = np.concatenate([p.offsets for p in polygons])

    def signed_distances(self, xy) -> np.ndarray:
        """Signed distance from each point (P, 2) to each polygon: (P, count); negative inside."""
        pts = np.ascontiguousarray(np.atleast_2d(np.asarray(xy, float)))
        if self.count == 0:
            return np.full((pts.shape[0], 0), np.inf)
        return _signed_distances(pts, self.a, self.ab, self.inv, self.starts, self.normals, self.offsets)

    def nearest(self, xy) -> float:
        """Signed distance from one point to the union of the polygons (inf without any)."""
        if self.count == 0:
            return math.inf
        return _nearest(float(xy[0]), float(xy[1]), self.a, self.ab, self.inv, self.starts, self.normals,
                        self.offsets)


@njit(cache=True)
def _polygon_distance(px, py, e0, e1, a, ab, inv, normals, offsets):
    """Signed distance from (px, py) to the convex polygon of edges e0..e1-1: the nearest edge's distance
    outside, minus the penetration depth ``min_l max_i (n_i . x - b_i)`` inside."""
    dist, depth = np.inf, -np.inf
    for e in range(e0, e1):
        rx, ry = px - a[e, 0], py - a[e, 1]
        t = min(max((rx * ab[e, 0] + ry * ab[e, 1]) * inv[e], 0.0), 1.0)
        dx, dy = rx - t * ab[e, 0], ry - t * ab[e, 1]
        dist = min(dist, math.sqrt(dx * dx + dy * dy))
        depth = max(depth, px * normals[e, 0] + py * normals[e, 1] - offsets[e])
    return depth if depth <= 0.0 else dist


@njit(cache=True)
def _signed_distances(pts, a, ab, inv, starts, normals, offsets):
    count, E = starts.shape[0], a.shape[0]
    out = np.empty((pts.shape[0], count))
    for p in range(pts.shape[0]):
        for c in range(count):
            e1 = starts[c + 1] if c + 1 < count else E
            out[p, c] = _polygon_distance(pts[p, 0], pts[p, 1], starts[c], e1, a, ab, inv, normals, offsets)
    return out


@njit(cache=True)
def _nearest(px, py, a, ab, inv, starts, normals, offsets):
    count, E = starts.shape[0], a.shape[0]
    best = np.inf
    for c in range(count):
        e1 = starts[c + 1] if c + 1 < count else E
        best = min(best, _polygon_distance(px, py, starts[c], e1, a, ab, inv, normals, offsets))
    return best


@dataclass
class World:
    """The true obstacles and their schedules.

    Parameters
    ----------
    bounds : ndarray (2, 2)
    trees : dict of str -> ConvexPolygon
        The initial shape of every tree (all present at t = 0).
    schedules : dict of str -> list of (float, ConvexPolygon or None)
        Sorted changes of a tree: at time t it becomes the shape (or vanishes for None).
    appear_margin : float
        A (re)appearing shape is deferred while the rover is closer than this.

    Attributes
    ----------
    present : dict of str -> ConvexPolygon
        The trees present now.
    deferred : int
        Number of changes deferred by the appearance rule.
    changes : int
        Number of schedule changes applied.
    """

    bounds: np.ndarray
    trees: dict
    schedules: dict = field(default_factory=dict)
    appear_margin: float = 3.0

    def __post_init__(self):
        self.present = dict(self.trees)
        self._queue = sorted((t, oid, i) for oid, ev in self.schedules.items() for i, (t, _) in enumerate(ev))
        self._qi = 0
        self._pending: list[tuple[str, object]] = []
        self.deferred = 0
        self.changes = 0
        self._edges = EdgeSet(self.present.values())
        self.version = 0

    # --------------------------------------------------------------------------------
    def advance(self, t: float, robot_xy) -> bool:
        """Apply the scheduled changes due by ``t``; return True when the truth changed.

        Parameters
        ----------
        t : float
            Current time.
        robot_xy : array_like (2,)
            The rover's position (for the appearance rule).
        """
        changed = False
        while self._qi < len(self._queue) and self._queue[self._qi][0] <= t:
            _, oid, i = self._queue[self._qi]
            self._qi += 1
            self._pending = [p for p in self._pending if p[0] != oid]  # a newer change wins
            self._pending.append([oid, self.schedules[oid][i][1], False])
        if self._pending:
            keep = []
            xy = np.asarray(robot_xy, float)[None]
            for item in self._pending:
                oid, shape, was_deferred = item
                if shape is not None and float(shape.distance(xy)[0]) < self.appear_margin:
                    if not was_deferred:
                        self.deferred += 1
                        item[2] = True
                    keep.append(item)
                    continue
                if shape is None:
                    self.present.pop(oid, None)
                else:
                    self.present[oid] = shape
                self.changes += 1
                changed = True
            self._pending = keep
        if changed:
            self._edges = EdgeSet(self.present.values())
            self.version += 1
        return changed

    # --------------------------------------------------------------------------------
    def clearance(self, xy) -> float:
        """Signed distance from the point ``xy`` to the nearest present tree (negative inside)."""
        return self._edges.nearest(xy)

    def clearances(self, xy) -> np.ndarray:
        """Signed distance of every point (P, 2) to the union of present trees (P,)."""
        d = self._edges.signed_distances(xy)
        if d.shape[1] == 0:
            return np.full(d.shape[0], np.inf)
        return d.min(axis=1)

    def perceive(self, xy, radius: float) -> dict:
        """The present trees within ``radius`` of ``xy`` (distance to the polygon, not its centre)."""
        if not self.present:
            return {}
        d = self._edges.signed_distances(xy)[0]
        ids = self._edges.ids
        return {ids[i]: self.present[ids[i]] for i in np.flatnonzero(d <= radius)}

    def to_json(self) -> dict:
        """Bounds and the present trees (for exports)."""
        return {"bounds": self.bounds.tolist(), "obstacles": [o.to_json() for o in self.present.values()]}


def _exp_schedule(rng, T_end, mean_present, mean_absent):
    """Alternating toggle times (present first) up to T_end."""
    times, t, present = [], 0.0, True
    while True:
        t += rng.exponential(mean_present if present else mean_absent)
        if t > T_end:
            return times
        times.append(t)
        present = not present


def random_forest(spec, start_xy, goal_xy, rng: np.random.Generator, horizon: float = 600.0,
                  appear_margin: float = 3.0) -> World:
    """Draw a random forest world from a :class:`rrtqx.scenario.WorldSpec`.

    Parameters
    ----------
    spec : WorldSpec
    start_xy, goal_xy : array_like (2,)
        Kept clear by ``spec.clear_radius``.
    rng : numpy.random.Generator
        The trial's world generator (the whole history is drawn here).
    horizon : float
        Schedules are drawn up to this time.
    appear_margin : float
        See :class:`World`.

    Returns
    -------
    World

    Raises
    ------
    ParameterError
        Start or goal outside the bounds, or fewer trees placed than ``spec.trees`` asks for.
    """
    b = np.asarray(spec.bounds, float)
    s = np.asarray(start_xy, float)[:2]
    g = np.asarray(goal_xy, float)[:2]
    for name, p in (("start", s), ("goal", g)):
        if not (b[0, 0] <= p[0] <= b[0, 1] and b[1, 0] <= p[1] <= b[1, 1]):
            raise ParameterError(f"{name} {p.tolist()}: outside the world bounds {b.tolist()}")
    r_lo, r_hi = spec.tree_radius
    k_lo, k_hi = spec.tree_vertices
    centres, radii, trees = [], [], {}
    attempts = 0
    while len(trees) < spec.trees and attempts < 200 * max(1, spec.trees):
        attempts += 1
        r = rng.uniform(r_lo, r_hi)
        c = np.array([rng.uniform(b[0, 0] + r, b[0, 1] - r), rng.uniform(b[1, 0] + r, b[1, 1] - r)])
        if min(np.hypot(*(c - s)), np.hypot(*(c - g))) < spec.clear_radius + r:
            continue
        if centres:
            dc = np.hypot(*(np.asarray(centres) - c).T) - np.asarray(radii) - r
            if dc.min() < spec.min_gap:
                continue
        k = int(rng.integers(k_lo, k_hi + 1))
        tid = f"tree{len(trees):03d}"
        trees[tid] = random_tree(rng, c, r, k, tid)
        centres.append(c); radii.append(r)
    if len(trees) < spec.trees:
        raise ParameterError(
            f"world.trees: placed {len(trees)} of {spec.trees} trees in {attempts} attempts: the forest does not fit "
            f"(tree_radius {list(spec.tree_radius)}, min_gap {spec.min_gap:g}, clear_radius {spec.clear_radius:g}, "
            f"bounds {b.tolist()})")
    schedules: dict = {}
    if spec.dynamic != "static" and trees:
        ids = list(trees)
        n_dyn = int(round(spec.dynamic_fraction * len(ids)))
        chosen = sorted(rng.choice(len(ids), size=n_dyn, replace=False).tolist()) if n_dyn else []
        for i in chosen:
            oid = ids[i]
            times = _exp_schedule(rng, horizon, spec.mean_present, spec.mean_absent)
            ev = []
            shape = trees[oid]
            for j, t in enumerate(times):
                if spec.dynamic == "vanish":
                    ev.append((t, None if j % 2 == 0 else trees[oid]))
                else:
                    c0, r0 = shape.bounding_circle
                    for _ in range(50):
                        step = rng.uniform(0.0, spec.move_distance) * np.array(
                            [math.cos(a := rng.uniform(0, 2 * np.pi)), math.sin(a)])
                        c1 = c0 + step
                        if (b[0, 0] + r0 <= c1[0] <= b[0, 1] - r0 and b[1, 0] + r0 <= c1[1] <= b[1, 1] - r0
                                and min(np.hypot(*(c1 - s)), np.hypot(*(c1 - g))) >= spec.clear_radius + r0):
                            shape = ConvexPolygon(oid, shape.vertices + step)
                            break
                    ev.append((t, shape))
            schedules[oid] = ev
    w = World(bounds=b, trees=trees, schedules=schedules, appear_margin=appear_margin)
    w.requested = int(spec.trees)
    return w
