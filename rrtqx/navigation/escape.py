"""Leaving an augmentation the vehicle stands in: :func:`escape_waypoint`.

The augmentation (8) inflates every obstacle by the robot radius plus D_rob^kin. Two vehicles that come
closer than that (each inflates the other's sphere by its own D_rob^kin) each stand inside the other's
inflated sphere without touching it. RRT^X then has no path from either (every edge from the robot starts
inside an obstacle), both hold their waypoints, and neither moves again: a deadlock. The same holds for a
vehicle whose augmentation of a tree grew over its own position.

The way out is the shortest straight flight out of every augmented obstacle that contains the vehicle,
toward a point outside all of them, along a segment that meets no augmented obstacle the vehicle is not
standing in. The candidate directions are the unit lattice directions (8 in the plane, 26 in space) and
the direction away from the centres of the augmented obstacles containing the vehicle, weighted by depth
(exactly the shortest way out of a single ball); each gives the exit distance along its ray (exact for
balls and for convex polygons and polytopes), and the shortest admissible one is taken. Two vehicles in
each other's inflated spheres leave them in opposite directions.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["escape_waypoint", "exit_distance"]

#: at most this many passes of "exit the obstacles the point still lies in" along one ray
EXIT_PASSES = 8


def exit_distance(obs, p: np.ndarray, u: np.ndarray) -> float:
    """The distance along the unit ray ``p + s u`` (s >= 0) at which it leaves the obstacle (0 if ``p`` is
    outside): exact for a ball and for a convex polygon or polytope (its half-spaces, touching tolerance
    included)."""
    if not bool(obs.contains(p[None])[0]):
        return 0.0
    if hasattr(obs, "hit_radius"):
        w = p - obs.center
        b = float(u @ w)
        return -b + math.sqrt(max(b * b - (float(w @ w) - obs.hit_radius ** 2), 0.0))
    rate = obs.normals @ u
    slack = obs.hit_offsets - obs.normals @ p
    out = rate > 1e-12
    return float(np.min(slack[out] / rate[out])) if np.any(out) else math.inf


def _directions(dim: int, away: np.ndarray | None) -> list[np.ndarray]:
    """The unit lattice directions of the dimension, and ``away`` first when given."""
    out = [np.array(v, float) / np.linalg.norm(v) for v in itertools.product((-1.0, 0.0, 1.0), repeat=dim) if any(v)]
    return ([away] if away is not None else []) + out


def _away(p: np.ndarray, inside: list) -> np.ndarray | None:
    """The depth-weighted unit direction from the centres of the containing obstacles' bounding balls to
    ``p`` (None when it vanishes)."""
    v = np.zeros(len(p))
    for o in inside:
        c, r = o.bounding_circle
        w = p - c
        nw = float(np.linalg.norm(w))
        if nw > 1e-12:
            v += (r - nw) * w / nw
    nv = float(np.linalg.norm(v))
    return v / nv if nv > 1e-12 else None


def escape_waypoint(p, obstacles: list, bounds, margin: float, window: float = 0.0) -> np.ndarray | None:
    """The nearest point outside every obstacle that contains ``p``, along a straight admissible segment.

    Parameters
    ----------
    p : array_like, shape (d,)
        The vehicle's position.
    obstacles : list
        The augmented obstacles the vehicle knows (each with ``contains``, ``segments_hit`` and
        ``bounding_circle``).
    bounds : array_like, shape (d, 2)
        The world's box; the point must lie in it.
    margin : float
        How far beyond the last exit the point lies (> 0).
    window : float
        The share of the flight's length by which its end may fall short (the terminal evaluation's
        rho, in [0, 1)): the point lies ``(exit + margin) / (1 - window)`` from ``p``, so that a flight
        that stops ``window`` times its length short of it is still ``margin`` out.

    Returns
    -------
    ndarray or None
        The point, or None when ``p`` lies in no obstacle or no direction leads out admissibly.
    """
    p = np.asarray(p, float)
    b = np.asarray(bounds, float)
    inside = [o for o in obstacles if bool(o.contains(p[None])[0])]
    if not inside:
        return None
    standing = {id(o) for o in inside}
    others = [o for o in obstacles if id(o) not in standing]
    best, best_s = None, math.inf
    for u in _directions(len(p), _away(p, inside)):
        s = 0.0
        for _ in range(EXIT_PASSES):
            q = p + s * u
            step = max((exit_distance(o, q, u) for o in inside), default=0.0)
            if step == 0.0:
                break
            s += step + 1e-9
        else:
            continue
        s = (s + margin) / (1.0 - window)
        if not math.isfinite(s) or s >= best_s:
            continue
        q = p + s * u
        if np.any(q < b[:, 0]) or np.any(q > b[:, 1]) or any(bool(o.contains(q[None])[0]) for o in obstacles):
            continue
        if any(bool(o.segments_hit(p[None], q[None])[0]) for o in others):
            continue
        best, best_s = q, s
    return best
