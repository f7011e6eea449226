"""Obstacles of the planar workspace and exact, vectorised segment tests.

The obstacle space of the paper (Section II, below (6)) is a finite union of closed sets
:math:`\\mathcal{X}_{obs} = \\cup_l \\mathcal{X}_{obs,l}`; the free space is its open complement.
Here an obstacle is a closed disc (:class:`Circle`) or a closed convex polygon
(:class:`ConvexPolygon`).  A straight edge of RRT^X is *blocked* when the closed segment meets
the closed obstacle (touching counts as a collision).  Touching must never be called free, so
the tests are conservative by a documented tolerance: every obstacle is tested as if it were
larger by ``TOUCH_TOL`` times its scale (a disc of radius r centred at c by
``TOUCH_TOL * (r + |c|_inf)``, a polygon's half-planes by ``TOUCH_TOL * max |vertex|_inf``), which
covers the rounding of the exact tests (a few ulps of the coordinates) with a margin of about
10^6: a segment that touches, or passes closer than that, is blocked; one that passes farther
is free.  The tests themselves are exact: segment/disc by the distance from the centre to the
segment, segment/polygon by Cyrus-Beck clipping of the segment against the polygon's
half-planes.  Nothing is sampled along the segment.  Distances (:meth:`Circle.distance`,
:meth:`ConvexPolygon.distance`) are exact, without the tolerance.

:class:`ObstacleSet` keeps the obstacles in flat numpy arrays and answers many segment queries
at once; a coarse grid of the workspace lists, per cell, the obstacles that a short segment
starting in that cell can reach, so that most queries of the planner touch no obstacle at all.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from rrtqx.errors import DimensionError, ParameterError

__all__ = [
    "Ball",
    "Box",
    "Circle",
    "ConvexPolygon",
    "ConvexPolytope",
    "Sphere",
    "ObstacleSet",
    "convex_hull",
    "regular_polygon",
    "minkowski_sum",
    "segments_hit_disc",
    "segments_hit_polygon",
    "TOUCH_TOL",
    "grown",
]

#: relative tolerance by which the collision tests are conservative (see the module docstring)
TOUCH_TOL = 1e-9

_EPS_AREA = 1e-12
#: most cells a side of the obstacle prefilter grid
_GRID_SIDE = 512


def _as_points(arr, name: str, dim: int = 2) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.ndim == 1:
        a = a.reshape(1, -1)
    if a.ndim != 2 or a.shape[1] != dim:
        raise DimensionError(f"{name}: expected points of shape (n, {dim}); found {np.shape(arr)}")
    return a


def _tolerant_faces(vertices: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, float]]:
    """A polygon's or polytope's half-plane offsets pushed out by the touching tolerance, and a
    bounding ball (centroid, farthest vertex plus the tolerance) that contains the pushed-out shape."""
    tol = TOUCH_TOL * float(np.abs(vertices).max())
    c = vertices.mean(axis=0)
    return offsets + tol, (c, float(np.max(np.linalg.norm(vertices - c, axis=1))) + 2.0 * tol)


def segments_hit_disc(p: np.ndarray, q: np.ndarray, center, radius: float) -> np.ndarray:
    """Exact test of closed segments ``[p_i, q_i]`` against one closed disc (or ball, in any dimension).

    Parameters
    ----------
    p, q : ndarray, shape (n, d)
        Segment end points.
    center : array_like, shape (d,)
        Disc centre.
    radius : float
        Disc radius (>= 0).

    Returns
    -------
    ndarray of bool, shape (n,)
        True where the segment meets the disc (distance from the centre <= radius).
    """
    c = np.asarray(center, dtype=float)
    d = q - p
    w = c - p
    dd = np.einsum("ij,ij->i", d, d)
    t = np.einsum("ij,ij->i", w, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(dd > 0.0, t / dd, 0.0)
    t = np.clip(t, 0.0, 1.0)
    e = p + t[:, None] * d - c
    return np.einsum("ij,ij->i", e, e) <= radius * radius


def segments_hit_polygon(p: np.ndarray, q: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Exact test of closed segments against one closed convex polygon {x : n_k . x <= b_k} (or polytope, any d).

    Cyrus-Beck clipping: the segment ``x(t) = p + t (q - p)``, ``t in [0, 1]``, meets the
    polygon iff the interval of ``t`` left by every half-plane is non-empty.

    Parameters
    ----------
    p, q : ndarray, shape (n, 2)
        Segment end points.
    normals : ndarray, shape (k, 2)
        Outward edge normals.
    offsets : ndarray, shape (k,)
        Offsets ``b_k``.

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    d = q - p
    num = offsets[None, :] - p @ normals.T  # (n, k): b - n.p
    den = d @ normals.T  # (n, k): n.d
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = num / den  # a near-parallel edge gives +-inf, which the interval reads rightly
    lower = np.where(den < 0.0, ratio, -np.inf).max(axis=1)
    upper = np.where(den > 0.0, ratio, np.inf).min(axis=1)
    parallel_out = ((den == 0.0) & (num < 0.0)).any(axis=1)
    t_lo = np.maximum(lower, 0.0)
    t_hi = np.minimum(upper, 1.0)
    return (t_lo <= t_hi) & ~parallel_out


class Ball:
    """A closed ball obstacle of the class's dimension: :class:`Circle` in the plane, :class:`Sphere` in space.

    Parameters
    ----------
    id : str
        Identifier, unique within a world.
    center : array_like, shape (dim,)
        Centre.
    radius : float
        Radius, >= 0.

    Raises
    ------
    ParameterError
        If the radius is negative or not finite.
    DimensionError
        If the centre is not a point of the class's dimension.
    """

    kind = "ball"
    dim = 2

    def __init__(self, id: str, center, radius: float):
        c = np.array(center, dtype=float)  # a copy: the caller may reuse its array
        if c.shape != (self.dim,) or not np.isfinite(c).all():
            coords = "[x, y]" if self.dim == 2 else "[x, y, z]"
            raise DimensionError(f"{self.kind} {id!r}: expected a finite centre {coords}; found {center!r}")
        r = float(radius)
        if not math.isfinite(r) or r < 0.0:
            raise ParameterError(f"{self.kind} {id!r}: expected a radius >= 0; found {radius!r}")
        c.flags.writeable = False  # an obstacle never moves: a moved one is a new obstacle
        self._set(str(id), c, r, max(abs(v) for v in c.tolist()))  # reach: the largest coordinate's modulus

    def _set(self, id: str, center: np.ndarray, radius: float, reach: float) -> None:
        """Fill the fields from a checked, read-only centre and a checked radius."""
        self.id, self.center, self.radius, self._reach = id, center, radius, reach
        #: the radius the collision tests use: larger by the touching tolerance
        self.hit_radius = radius + TOUCH_TOL * (radius + reach)

    # bounding circle used by the spatial prefilter
    @property
    def bounding_circle(self) -> tuple[np.ndarray, float]:
        """Centre and radius of a disc that contains the obstacle (touching tolerance included)."""
        return self.center, self.hit_radius

    def contains(self, xy) -> np.ndarray:
        """True for points in the closed disc, touching tolerance included (vectorised over (n, 2) points)."""
        pts = _as_points(xy, "xy", self.dim)
        d = pts - self.center
        return np.einsum("ij,ij->i", d, d) <= self.hit_radius * self.hit_radius

    def segments_hit(self, p, q) -> np.ndarray:
        """Exact segment test; see :func:`segments_hit_disc`."""
        return segments_hit_disc(_as_points(p, "p", self.dim), _as_points(q, "q", self.dim), self.center,
                                 self.hit_radius)

    def distance(self, xy) -> np.ndarray:
        """Euclidean distance from points to the disc (0 inside)."""
        pts = _as_points(xy, "xy", self.dim)
        return np.maximum(np.linalg.norm(pts - self.center, axis=1) - self.radius, 0.0)

    def inflated(self, D: float, new_id: str | None = None) -> "Circle":
        """The Minkowski sum with a disc of radius ``D`` (exact: a disc of radius r + D).

        Parameters
        ----------
        D : float
            Inflation radius (the maximum kinodynamic distance of (8)), >= 0.
        new_id : str, optional
            Identifier of the result (default: the same id).

        Returns
        -------
        Circle
        """
        if D < 0:
            raise ParameterError(f"circle {self.id!r}: inflation radius must be >= 0; found {D}")
        r = self.radius + float(D)
        if not math.isfinite(r):
            return type(self)(self.id if new_id is None else new_id, self.center, r)  # which refuses it
        out = object.__new__(type(self))  # the centre is checked and read-only: the grown ball shares it
        out._set(self.id if new_id is None else str(new_id), self.center, r, self._reach)
        return out

    def to_json(self) -> dict:
        """The WORLD-file representation ``{"id", "circle": {"center", "radius"}}``."""
        return {"id": self.id, self.kind: {"center": self.center.tolist(), "radius": self.radius}}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.id!r}, center={self.center.tolist()}, radius={self.radius})"


class Circle(Ball):
    """A closed disc obstacle: a :class:`Ball` with a centre ``[x, y]``."""

    kind = "circle"
    dim = 2

    def shapely(self, resolution: int = 64):
        """A shapely polygon approximating the disc (for plots and independent checks)."""
        from shapely.geometry import Point

        return Point(*self.center).buffer(self.radius, quad_segs=resolution)


class Sphere(Ball):
    """A closed ball obstacle in space: a :class:`Ball` with a centre ``[x, y, z]``."""

    kind = "sphere"
    dim = 3


class ConvexPolygon:
    """A closed convex polygon obstacle.

    Parameters
    ----------
    id : str
        Identifier, unique within a world.
    vertices : array_like, shape (k, 2)
        Vertices in order (clockwise or counter-clockwise, stored counter-clockwise), k >= 3.
        Collinear vertices are allowed; repeated consecutive vertices are not.

    Raises
    ------
    ParameterError
        If there are fewer than 3 vertices, the polygon is degenerate (zero area) or not
        convex (including self-intersecting vertex orders).
    """

    kind = "polygon"
    dim = 2

    def __init__(self, id: str, vertices):
        v = np.array(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2:
            raise DimensionError(f"polygon {id!r}: expected vertices [[x, y], ...]; found shape {v.shape}")
        if v.shape[0] < 3:
            raise ParameterError(f"polygon {id!r}: expected at least 3 vertices; found {v.shape[0]}")
        if not np.all(np.isfinite(v)):
            raise ParameterError(f"polygon {id!r}: vertices must be finite")
        e = np.roll(v, -1, axis=0) - v
        if np.any(np.einsum("ij,ij->i", e, e) == 0.0):
            raise ParameterError(f"polygon {id!r}: repeated consecutive vertices")
        area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        scale = float(np.max(np.abs(v - v.mean(axis=0)))) or 1.0
        if abs(area2) <= _EPS_AREA * scale * scale:
            raise ParameterError(f"polygon {id!r}: degenerate (zero area)")
        if area2 < 0:
            v = v[::-1].copy()
            e = np.roll(v, -1, axis=0) - v
        cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        tol = 1e-12 * scale * scale
        # convex and simple: every turn is a left turn (or straight), total turning 2*pi
        ang = np.arctan2(cross, np.einsum("ij,ij->i", e, np.roll(e, -1, axis=0)))
        if np.any(cross < -tol) or abs(float(ang.sum()) - 2 * math.pi) > 1e-6:
            raise ParameterError(f"polygon {id!r}: vertices do not form a convex polygon")
        self.id = str(id)
        self.vertices = v
        n = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward for CCW
        n /= np.linalg.norm(n, axis=1)[:, None]
        self.normals = n
        self.offsets = np.einsum("ij,ij->i", n, v)
        #: the offsets the collision tests use: every half-plane pushed out by the touching tolerance
        self.hit_offsets, self._bc = _tolerant_faces(v, self.offsets)

    @property
    def bounding_circle(self) -> tuple[np.ndarray, float]:
        """Centre and radius of a disc that contains the obstacle."""
        return self._bc

    def contains(self, xy) -> np.ndarray:
        """True for points in the closed polygon, touching tolerance included (vectorised over (n, 2) points)."""
        pts = _as_points(xy, "xy")
        return np.all(pts @ self.normals.T <= self.hit_offsets[None, :], axis=1)

    def segments_hit(self, p, q) -> np.ndarray:
        """Exact segment test; see :func:`segments_hit_polygon`."""
        return segments_hit_polygon(_as_points(p, "p"), _as_points(q, "q"), self.normals, self.hit_offsets)

    def distance(self, xy) -> np.ndarray:
        """Euclidean distance from points to the polygon (0 inside)."""
        pts = _as_points(xy, "xy")
        a = self.vertices
        b = np.roll(a, -1, axis=0)
        ab = b - a
        t = np.einsum("nkj,kj->nk", pts[:, None, :] - a[None], ab) / np.einsum("kj,kj->k", ab, ab)
        t = np.clip(t, 0.0, 1.0)
        closest = a[None] + t[..., None] * ab[None]
        d = np.linalg.norm(pts[:, None, :] - closest, axis=2).min(axis=1)
        inside = np.all(pts @ self.normals.T <= self.offsets[None, :], axis=1)
        return np.where(inside, 0.0, d)

    def minkowski_regular(self, p: int, radius: float, *, circumscribed: bool = True,
                          new_id: str | None = None) -> "ConvexPolygon":
        """Minkowski sum with a regular ``p``-gon, the augmentation (8) of the paper.

        Parameters
        ----------
        p : int
            Number of vertices of the regular polygon (>= 3).
        radius : float
            ``D_rob^kin`` of (8), >= 0.
        circumscribed : bool
            If True (default) the p-gon circumscribes the disc of radius ``radius`` (its
            vertices lie at ``radius / cos(pi / p)``), so the result contains the exact
            Minkowski sum with the disc of (8) (conservative).  If False the p-gon is
            inscribed (vertices on the circle; the result is contained in the exact sum).
        new_id : str, optional
            Identifier of the result (default: the same id).

        Returns
        -------
        ConvexPolygon
            The convex hull of all pairwise vertex sums.

        References
        ----------
        Equation (8) of the paper: X_obs^aug = X_obs (+) X_kin.
        """
        return ConvexPolygon(self.id if new_id is None else new_id,
                             minkowski_sum(self.vertices, regular_polygon(p, radius, circumscribed=circumscribed)))

    def to_json(self) -> dict:
        """The WORLD-file representation ``{"id", "polygon": [[x, y], ...]}``."""
        return {"id": self.id, "polygon": self.vertices.tolist()}

    def shapely(self, resolution: int = 64):
        """The shapely polygon (for plots and independent checks)."""
        from shapely.geometry import Polygon

        return Polygon(self.vertices)

    def __repr__(self) -> str:
        return f"ConvexPolygon({self.id!r}, vertices={self.vertices.tolist()})"


class ConvexPolytope:
    """A closed convex polytope obstacle in space, given by its vertices (their convex hull).

    Its faces are the hull's facets as half-spaces ``{x : n_k . x <= b_k}`` (unit outward
    normals; coplanar facets merged), so the segment test is the same Cyrus-Beck clipping as the
    polygon's (:func:`segments_hit_polygon` works in any dimension).

    Parameters
    ----------
    id : str
    vertices : array_like, shape (k, 3)
        At least 4 points not all in one plane.

    Raises
    ------
    ParameterError
        Fewer than 4 vertices, non-finite ones, or a flat (zero-volume) hull.
    """

    kind = "polytope"
    dim = 3

    def __init__(self, id: str, vertices):
        from scipy.spatial import ConvexHull, QhullError

        v = np.array(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 3:
            raise DimensionError(f"{self.kind} {id!r}: expected vertices [[x, y, z], ...]; found shape {v.shape}")
        if v.shape[0] < 4 or not np.all(np.isfinite(v)):
            raise ParameterError(f"{self.kind} {id!r}: expected at least 4 finite vertices; found {v.shape[0]}")
        try:
            hull = ConvexHull(v)
        except QhullError:
            raise ParameterError(f"{self.kind} {id!r}: degenerate (the vertices span no volume)") from None
        scale = float(np.max(np.abs(v - v.mean(axis=0)))) or 1.0
        if hull.volume <= _EPS_AREA * scale**3:
            raise ParameterError(f"{self.kind} {id!r}: degenerate (the vertices span no volume)")
        eq = np.round(hull.equations, 12)
        eq = hull.equations[np.unique(eq, axis=0, return_index=True)[1]]
        self.id = str(id)
        self.vertices = v[hull.vertices]
        self.normals = eq[:, :3]
        self.offsets = -eq[:, 3]
        self.hit_offsets, self._bc = _tolerant_faces(self.vertices, self.offsets)

    @property
    def bounding_circle(self) -> tuple[np.ndarray, float]:
        """Centre and radius of a ball that contains the obstacle (touching tolerance included)."""
        return self._bc

    def contains(self, xyz) -> np.ndarray:
        """True for points in the closed polytope, touching tolerance included (vectorised over (n, 3))."""
        pts = _as_points(xyz, "xyz", 3)
        return np.all(pts @ self.normals.T <= self.hit_offsets[None, :], axis=1)

    def segments_hit(self, p, q) -> np.ndarray:
        """Exact segment test; see :func:`segments_hit_polygon`."""
        return segments_hit_polygon(_as_points(p, "p", 3), _as_points(q, "q", 3), self.normals, self.hit_offsets)

    def grown(self, radius: float, new_id: str | None = None) -> "ConvexPolytope":
        """A polytope that contains the Minkowski sum with a ball of ``radius``: the vertices
        summed with those of a cube circumscribing the ball (conservative by up to sqrt(3) R)."""
        cube = radius * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        return ConvexPolytope(self.id if new_id is None else new_id,
                              (self.vertices[:, None, :] + cube[None]).reshape(-1, 3))

    def to_json(self) -> dict:
        """The WORLD-file representation ``{"id", "polytope": [[x, y, z], ...]}``."""
        return {"id": self.id, "polytope": self.vertices.tolist()}

    def __repr__(self) -> str:
        return f"ConvexPolytope({self.id!r}, vertices={self.vertices.tolist()})"


#: a box's face normals in the order of its hull's equations (see :class:`Box`), shared and read-only
_BOX_NORMALS = np.array([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0],
                         [1.0, 0.0, 0.0]])
_BOX_NORMALS.flags.writeable = False


class Box(ConvexPolytope):
    """A closed axis-aligned box (a building): ``min <= x <= max`` componentwise."""

    kind = "box"

    def __init__(self, id: str, lo, hi):
        lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
        if lo.shape != (3,) or hi.shape != (3,) or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise DimensionError(f"box {id!r}: expected finite corners min [x, y, z] and max [x, y, z]")
        if not np.all(hi > lo):
            raise ParameterError(f"box {id!r}: expected min < max on every axis; found {lo.tolist()}, {hi.tolist()}")
        corners = np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])])
        scale = float(np.max(np.abs(corners - corners.mean(axis=0)))) or 1.0
        if float(np.prod(hi - lo)) <= _EPS_AREA * scale**3:
            raise ParameterError(f"{self.kind} {id!r}: degenerate (the vertices span no volume)")
        # the hull's own faces without computing it: -e_i . x <= -lo_i and e_i . x <= hi_i in the lexicographic
        # order of their equations (n, -offset), and the eight corners in input order as its vertices: what
        # scipy's hull gives for an axis-aligned box, bit for bit
        self.id = str(id)
        self.vertices = corners
        self.normals = _BOX_NORMALS
        self.offsets = np.array([-lo[0], -lo[1], -lo[2], hi[2], hi[1], hi[0]])
        self.hit_offsets, self._bc = _tolerant_faces(self.vertices, self.offsets)
        self.lo, self.hi = lo, hi

    def distance(self, xyz) -> np.ndarray:
        """Euclidean distance from points to the box (0 inside)."""
        pts = _as_points(xyz, "xyz", 3)
        return np.linalg.norm(np.maximum(np.maximum(self.lo - pts, pts - self.hi), 0.0), axis=1)

    def grown(self, radius: float, new_id: str | None = None) -> "Box":
        """The box grown by ``radius`` on every side (contains the Minkowski sum with the ball)."""
        return Box(self.id if new_id is None else new_id, self.lo - radius, self.hi + radius)

    def to_json(self) -> dict:
        """The WORLD-file representation ``{"id", "box": {"min": [...], "max": [...]}}``."""
        return {"id": self.id, "box": {"min": self.lo.tolist(), "max": self.hi.tolist()}}

    def __repr__(self) -> str:
        return f"Box({self.id!r}, min={self.lo.tolist()}, max={self.hi.tolist()})"


#: vertices of the regular polygon that circumscribes the robot's disc when a polygon is grown
ROBOT_POLYGON_VERTICES = 16


def grown(obs, radius: float):
    """The obstacle as the centre of a disc robot of ``radius`` sees it (configuration space).

    A disc or sphere grows exactly (radius + R); a convex polygon grows by the Minkowski sum with a
    regular :data:`ROBOT_POLYGON_VERTICES`-gon that circumscribes the robot's disc, a convex polygon
    that contains the exact sum (conservative by at most ``R (1 / cos(pi / 16) - 1)``, 2 % of R); a
    box grows by R on every side, a polytope by the sum with a cube circumscribing the ball.

    Raises
    ------
    ParameterError
        A negative or non-finite radius.
    """
    if not (math.isfinite(radius) and radius >= 0):
        raise ParameterError(f"robot radius: expected a finite number >= 0; found {radius!r}")
    if radius == 0:
        return obs
    if isinstance(obs, Ball):
        return obs.inflated(radius)
    if isinstance(obs, ConvexPolytope):
        return obs.grown(radius)
    return obs.minkowski_regular(ROBOT_POLYGON_VERTICES, radius, circumscribed=True)


def convex_hull(points) -> np.ndarray:
    """Convex hull of planar points (Andrew's monotone chain), counter-clockwise.

    Parameters
    ----------
    points : array_like, shape (n, 2)

    Returns
    -------
    ndarray, shape (h, 2)
        Hull vertices without collinear points, counter-clockwise.
    """
    pts = np.unique(_as_points(points, "points"), axis=0)
    if len(pts) < 3:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(seq):
        out: list[np.ndarray] = []
        for pt in seq:
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                if (a[0] - o[0]) * (pt[1] - o[1]) - (a[1] - o[1]) * (pt[0] - o[0]) <= 0:
                    out.pop()
                else:
                    break
            out.append(pt)
        return out

    lower = half(pts)
    upper = half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def regular_polygon(p: int, radius: float, *, circumscribed: bool = False, phase: float = 0.0) -> np.ndarray:
    """Vertices of a regular ``p``-gon centred at the origin.

    Parameters
    ----------
    p : int
        Number of vertices, >= 3.
    radius : float
        Radius of the circle the p-gon approximates, >= 0.
    circumscribed : bool
        If True the p-gon contains the circle (vertex radius ``radius / cos(pi/p)``);
        otherwise its vertices lie on the circle.
    phase : float
        Angle of the first vertex.

    Returns
    -------
    ndarray, shape (p, 2)
    """
    if int(p) != p or p < 3:
        raise ParameterError(f"regular polygon: expected p >= 3 vertices; found {p}")
    if radius < 0:
        raise ParameterError(f"regular polygon: expected radius >= 0; found {radius}")
    R = radius / math.cos(math.pi / p) if circumscribed else radius
    a = phase + 2 * math.pi * np.arange(int(p)) / p
    return np.stack([R * np.cos(a), R * np.sin(a)], axis=1)


def minkowski_sum(a, b) -> np.ndarray:
    """Minkowski sum of two convex polygons: the convex hull of all pairwise vertex sums.

    Parameters
    ----------
    a, b : array_like, shape (n, 2) and (m, 2)

    Returns
    -------
    ndarray, shape (h, 2)
        Counter-clockwise vertices of the sum.
    """
    A = _as_points(a, "a")
    B = _as_points(b, "b")
    return convex_hull((A[:, None, :] + B[None, :, :]).reshape(-1, 2))


class ObstacleSet:
    """A mutable set of obstacles with vectorised exact queries.

    Parameters
    ----------
    obstacles : iterable of Circle, ConvexPolygon (2-D) or Sphere, Box, ConvexPolytope (3-D)
        Initial obstacles (ids must be unique, all of the set's dimension).
    bounds : array_like, shape (d, 2), optional
        ``[[xmin, xmax], [ymin, ymax]]`` (and ``[zmin, zmax]`` in space); in the plane it enables
        the per-cell prefilter for short segments.
    reach : float
        Longest segment the per-cell prefilter must cover (the planner's saturation
        distance delta).
    dim : int, optional
        2 or 3; default the rows of ``bounds``, else 2.
    """

    def __init__(self, obstacles: Iterable = (), *, bounds=None, reach: float = 0.0, dim: int | None = None):
        self._obs: dict[str, object] = {}
        self._bounds = None if bounds is None else np.asarray(bounds, dtype=float)
        self.dim = int(dim if dim is not None else (len(self._bounds) if self._bounds is not None else 2))
        self._reach = float(reach)
        for o in obstacles:
            self._check(o)
            self._obs[o.id] = o
        self._rebuild()

    def _check(self, o) -> None:
        if o.id in self._obs:
            raise ParameterError(f"duplicate obstacle id {o.id!r}")
        if getattr(o, "dim", 2) != self.dim:
            raise DimensionError(f"obstacle {o.id!r}: a {o.dim}-D {o.kind} in a {self.dim}-D world")

    # ------------------------------------------------------------------ bookkeeping
    def __contains__(self, obs_id) -> bool:
        return obs_id in self._obs

    def __len__(self) -> int:
        return len(self._obs)

    def __iter__(self):
        return iter(list(self._obs.values()))

    def get(self, obs_id):
        """The obstacle with this id (KeyError if absent)."""
        return self._obs[obs_id]

    def ids(self) -> list[str]:
        """Obstacle ids in insertion order."""
        return list(self._obs)

    def add(self, obs) -> None:
        """Add an obstacle (ParameterError on a duplicate id); the cost is the obstacle's grid cells."""
        self._check(obs)
        self._obs[obs.id] = obs
        self._insert(obs)

    def remove(self, obs_id: str):
        """Remove and return the obstacle with this id (KeyError if absent)."""
        o = self._obs.pop(obs_id)
        kind, k = self._slot.pop(obs_id)
        if kind == 0:
            self._circles[k] = None
            self._cc[k] = np.nan
            self._cr[k] = np.nan
            self._cpy[k] = (math.nan, math.nan, math.nan)
            self._free_c.append(k)
        else:
            self._polys[k] = None
            self._pn[k] = 0.0
            self._pb[k] = np.nan
            self._pbc[k] = np.nan
            self._pbr[k] = np.nan
            self._free_p.append(k)
        self._grid_cells(o, k, kind, add=False)
        return o

    def swap_balls(self, balls) -> np.ndarray | None:
        """The slots of ``balls``, each the new shape of a ball of the set with its id, swapped in place of
        the old one: the set's objects and grid now hold the new balls, and the caller writes their centres
        and hit radii into the slot arrays (:func:`rrtqx.planning._kernel_repair.restore_balls`, one ball
        after another).  None, with nothing changed, unless every one is a ball of the set's dimension
        replacing a ball (then :meth:`remove` and :meth:`add` do it)."""
        slots = np.empty(len(balls), dtype=np.int64)
        for i, o in enumerate(balls):
            old = self._slot.get(o.id)
            if old is None or old[0] != 0 or not isinstance(o, Ball) or o.dim != self.dim:
                return None
            slots[i] = old[1]
        for o, k in zip(balls, slots.tolist()):
            self._grid_cells(self._obs.pop(o.id), k, 0, add=False)
            self._obs[o.id] = o  # last, as remove and add would place it
            self._circles[k] = o
            self._cpy[k] = (float(o.center[0]), float(o.center[1]), o.hit_radius)
            self._grid_cells(o, k, 0, add=True)
        return slots

    # Obstacles live in stable slots of flat arrays (a removed obstacle leaves a NaN slot that the
    # next addition reuses; NaN compares false, so a free slot never hits), and the grid lists
    # slots per cell: adding or removing one obstacle touches its own cells only.
    def _rebuild(self) -> None:
        self._circles: list = []
        self._polys: list = []
        self._slot: dict[str, tuple[int, int]] = {}
        self._free_c: list[int] = []
        self._free_p: list[int] = []
        d = self.dim
        self._cc = np.zeros((0, d))
        self._cr = np.zeros(0)
        self._cpy: list[tuple[float, float, float]] = []
        self._pn = np.zeros((0, 3, d))
        self._pb = np.zeros((0, 3))
        self._pbc = np.zeros((0, d))
        self._pbr = np.zeros(0)
        self._grid = None
        if self._bounds is not None and self._reach > 0 and d == 2:
            self._init_grid()
        for o in self._obs.values():
            self._insert(o)

    def _insert(self, o) -> None:
        if isinstance(o, Ball):
            k = self._free_c.pop() if self._free_c else len(self._circles)
            if k == len(self._circles):
                self._circles.append(None)
                self._cpy.append(None)
                self._cc = np.vstack([self._cc, np.zeros((1, self.dim))])
                self._cr = np.append(self._cr, 0.0)
            self._circles[k] = o
            self._cc[k] = o.center
            self._cr[k] = o.hit_radius
            self._cpy[k] = (float(o.center[0]), float(o.center[1]), o.hit_radius)  # the planar grid's copy
            self._slot[o.id] = (0, k)
            self._grid_cells(o, k, 0, add=True)
            return
        nv = len(o.normals)
        if nv > self._pn.shape[1]:  # widen the padded half-plane arrays (0.x <= 1 never binds)
            P, kmax = self._pn.shape[0], nv
            pn, pb = np.zeros((P, kmax, self.dim)), np.ones((P, kmax))
            pn[:, :self._pn.shape[1]] = self._pn
            pb[:, :self._pb.shape[1]] = self._pb
            self._pn, self._pb = pn, pb
        k = self._free_p.pop() if self._free_p else len(self._polys)
        if k == len(self._polys):
            self._polys.append(None)
            self._pn = np.concatenate([self._pn, np.zeros((1,) + self._pn.shape[1:])])
            self._pb = np.concatenate([self._pb, np.ones((1, self._pb.shape[1]))])
            self._pbc = np.vstack([self._pbc, np.zeros((1, self.dim))])
            self._pbr = np.append(self._pbr, 0.0)
        self._polys[k] = o
        self._pn[k] = 0.0
        self._pb[k] = 1.0
        self._pn[k, :nv] = o.normals
        self._pb[k, :nv] = o.hit_offsets
        c, r = o.bounding_circle
        self._pbc[k] = c
        self._pbr[k] = r
        self._slot[o.id] = (1, k)
        self._grid_cells(o, k, 1, add=True)

    def _init_grid(self) -> None:
        (x0, x1), (y0, y1) = self._bounds
        # cells of side >= reach (any side is correct: obstacles are listed in every cell within
        # reach of them); at most _GRID_SIDE cells a side, so a tiny delta cannot blow the grid up
        h = max(self._reach, max(x1 - x0, y1 - y0) / _GRID_SIDE)
        self._gh = h
        self._gx0, self._gy0 = x0, y0
        self._gnx = max(1, int(math.ceil((x1 - x0) / h)))
        self._gny = max(1, int(math.ceil((y1 - y0) / h)))
        self._grid: dict[int, tuple[list[int], list[int]]] = {}

    def _grid_cells(self, o, k: int, kind: int, *, add: bool) -> None:
        """List (or unlist) slot k in every cell from which a segment of length <= reach can meet o."""
        if self._grid is None:
            return
        c, r = o.bounding_circle
        h, L, nx, ny = self._gh, self._reach, self._gnx, self._gny
        i0 = max(0, int(math.floor((c[0] - r - L - self._gx0) / h)))
        i1 = min(nx - 1, int(math.floor((c[0] + r + L - self._gx0) / h)))
        j0 = max(0, int(math.floor((c[1] - r - L - self._gy0) / h)))
        j1 = min(ny - 1, int(math.floor((c[1] + r + L - self._gy0) / h)))
        grid = self._grid
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                key = i * ny + j
                if add:
                    grid.setdefault(key, ([], []))[kind].append(k)
                else:
                    cell = grid[key]
                    cell[kind].remove(k)
                    if not cell[0] and not cell[1]:
                        del grid[key]

    def _cell_candidates(self, x: float, y: float):
        """Obstacle indices (circles, polygons) that a segment of length <= reach from (x, y) can hit,
        or None when the point is outside the grid."""
        i = int(math.floor((x - self._gx0) / self._gh))
        j = int(math.floor((y - self._gy0) / self._gh))
        if i < 0 or j < 0 or i >= self._gnx or j >= self._gny:
            return None
        return self._grid.get(i * self._gny + j, _EMPTY)

    # ------------------------------------------------------------------ queries
    def point_free(self, p) -> bool:
        """True if the point ``p`` ((x, y), or (x, y, z) in space) lies in no obstacle."""
        if self._grid is not None:
            x, y = float(p[0]), float(p[1])
            cand = self._cell_candidates(x, y)
            if cand is not None:
                ci, pi = cand
                cpy = self._cpy
                for k in ci:
                    cx, cy, r = cpy[k]
                    if (cx - x) * (cx - x) + (cy - y) * (cy - y) <= r * r:
                        return False
                if len(pi):
                    if np.any(np.all(self._pn[pi] @ np.array([x, y]) <= self._pb[pi], axis=1)):
                        return False
                return True
        return not bool(self.points_in(np.asarray(p, dtype=float)[None, :])[0])

    def points_in(self, pts) -> np.ndarray:
        """True for points in some obstacle (vectorised over (n, d) points)."""
        pts = _as_points(pts, "pts", self.dim)
        out = np.zeros(len(pts), dtype=bool)
        if len(self._cr):
            d = pts[:, None, :] - self._cc[None]
            out |= (np.einsum("nkj,nkj->nk", d, d) <= self._cr[None] ** 2).any(axis=1)
        if len(self._polys):
            s = np.einsum("pkj,nj->npk", self._pn, pts)
            out |= np.all(s <= self._pb[None], axis=2).any(axis=1)
        return out

    def free_from(self, p0, targets: np.ndarray, max_len: float) -> np.ndarray:
        """Exact test of the segments from ``p0`` to each target point.

        Parameters
        ----------
        p0 : sequence of float, length d
            Common start point of the segments.
        targets : ndarray, shape (n, d)
            End points.
        max_len : float
            An upper bound of the segment lengths (selects the fast per-cell prefilter
            when it does not exceed the reach given at construction).

        Returns
        -------
        ndarray of bool, shape (n,)
            True where the segment is collision-free.
        """
        n = len(targets)
        if self._grid is not None and max_len <= self._reach:
            x, y = float(p0[0]), float(p0[1])
            cand = self._cell_candidates(x, y)
            if cand is not None:
                ci, pi = cand
                hit = None
                if len(ci):
                    cpy = self._cpy
                    dx = dy = dd = None
                    for k in ci:
                        cx, cy, r = cpy[k]
                        wx, wy = cx - x, cy - y
                        if math.sqrt(wx * wx + wy * wy) - r > max_len:
                            continue  # farther than the longest segment
                        if dx is None:
                            dx = targets[:, 0] - x
                            dy = targets[:, 1] - y
                            dd = np.maximum(dx * dx + dy * dy, 1e-300)
                        t = np.clip((wx * dx + wy * dy) / dd, 0.0, 1.0)
                        ex = wx - t * dx
                        ey = wy - t * dy
                        h = ex * ex + ey * ey <= r * r
                        hit = h if hit is None else (hit | h)
                if len(pi):
                    p = np.broadcast_to(np.array([x, y]), (n, 2))
                    for k in pi:
                        c, r = self._pbc[k], self._pbr[k]
                        if math.hypot(c[0] - x, c[1] - y) - r > max_len:
                            continue
                        h = segments_hit_polygon(p, targets, self._pn[k], self._pb[k])
                        hit = h if hit is None else (hit | h)
                if hit is None:
                    return np.ones(n, dtype=bool)
                return ~hit
        p = np.broadcast_to(np.asarray(p0, dtype=float), (n, self.dim))
        return ~self.segments_hit(p, targets)

    def segments_hit(self, p, q, only=None) -> np.ndarray:
        """Exact test of segments ``[p_i, q_i]`` against the obstacles.

        Parameters
        ----------
        p, q : ndarray, shape (n, 2)
        only : iterable of obstacle, optional
            Test only against these obstacles (default: all in the set).

        Returns
        -------
        ndarray of bool, shape (n,)
            True where the segment meets some obstacle.
        """
        p = _as_points(p, "p", self.dim)
        q = _as_points(q, "q", self.dim)
        hit = np.zeros(len(p), dtype=bool)
        if len(p) == 0:
            return hit
        lo = np.minimum(p, q)
        hi = np.maximum(p, q)
        if only is not None:
            for o in only:
                c, r = o.bounding_circle
                m = np.flatnonzero(np.all((lo <= c + r) & (hi >= c - r), axis=1))
                if len(m):
                    hit[m] |= o.segments_hit(p[m], q[m])
            return hit
        for k in range(len(self._cr)):
            c, r = self._cc[k], self._cr[k]
            m = np.flatnonzero(np.all((lo <= c + r) & (hi >= c - r), axis=1) & ~hit)
            if len(m):
                hit[m] |= segments_hit_disc(p[m], q[m], c, r)
        for k in range(len(self._polys)):
            c, r = self._pbc[k], self._pbr[k]
            m = np.flatnonzero(np.all((lo <= c + r) & (hi >= c - r), axis=1) & ~hit)
            if len(m):
                hit[m] |= segments_hit_polygon(p[m], q[m], self._pn[k], self._pb[k])
        return hit


_EMPTY: tuple[list[int], list[int]] = ([], [])
