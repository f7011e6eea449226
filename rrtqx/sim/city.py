"""A 3-D world for urban air mobility: a random city of box buildings on a street grid.

City (:func:`random_city`)
    The ground square of ``bounds`` is cut into ``blocks`` x ``blocks`` equal cells; the streets
    run between the cells (``street_width`` wide, and half of it along the border).  Each cell
    holds one building: an axis-aligned box whose footprint sides are ``footprint_fill`` (a range,
    drawn per side) times the cell's free side, placed at a uniform offset inside the cell, on the
    ground (``z = zmin``) and of a height drawn from ``building_height``.  A building that comes
    within ``clear_radius`` of the start or the goal is left out, so both are free; ``buildings``
    counts the ones placed.  Everything is drawn from the trial's generator.
Truth and perception
    The buildings never move.  :meth:`City.clearance` is the Euclidean distance from a point to
    the nearest building (0 inside one), vectorised over the buildings; :meth:`City.perceive`
    returns the buildings within a radius of the point (by that distance), as the rover's sensor
    in :mod:`rrtqx.sim.world` does for trees.  The interface is that of :class:`rrtqx.sim.world.World`
    (``present``, ``schedules``, ``advance``, ``clearance``, ``perceive``, ``to_json``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rrtqx.errors import ParameterError
from rrtqx.planning.geometry import Box

__all__ = ["City", "random_city"]


class City:
    """Static box buildings in a 3-D box of the world (see the module docstring).

    Parameters
    ----------
    bounds : ndarray (3, 2)
    buildings : dict of str -> Box
    """

    def __init__(self, bounds, buildings: dict):
        self.bounds = np.asarray(bounds, float)
        self.trees = dict(buildings)
        self.present = dict(buildings)
        self.schedules: dict = {}
        self.deferred = 0
        self.changes = 0
        self.version = 0
        ids = list(self.present)
        self._ids = ids
        self._lo = np.array([self.present[i].lo for i in ids]).reshape(-1, 3)
        self._hi = np.array([self.present[i].hi for i in ids]).reshape(-1, 3)

    def advance(self, t: float, robot_xy) -> bool:
        """Buildings never change: always False."""
        return False

    def distances(self, xyz) -> np.ndarray:
        """Distance of every point (P, 3) to every building (P, K), 0 inside."""
        return box_distances(np.ascontiguousarray(np.asarray(xyz, float).reshape(-1, 3)), self._lo, self._hi)

    def clearance(self, xyz) -> float:
        """Distance from the point to the nearest building (0 inside one; infinity without buildings)."""
        p = np.asarray(xyz, float)
        if p.shape == (3,):  # one point (every navigation step): one compiled pass
            return float(box_clearance(p, self._lo, self._hi))
        d = self.distances(xyz)
        return float(d.min()) if d.size else float("inf")

    def clearances(self, xyz) -> np.ndarray:
        """:meth:`clearance` of every point (P, 3)."""
        d = self.distances(xyz)
        return d.min(axis=1) if d.shape[1] else np.full(d.shape[0], np.inf)

    def perceive(self, xyz, radius: float) -> dict:
        """The buildings within ``radius`` of the point."""
        if not self._ids:
            return {}
        near = boxes_within(np.ascontiguousarray(np.asarray(xyz, float).reshape(3)), self._lo, self._hi, float(radius))
        return {self._ids[i]: self.present[self._ids[i]] for i in near.tolist()}

    def to_json(self) -> dict:
        """Bounds and the buildings (a WORLD file of ``rrtqx plan``)."""
        return {"bounds": self.bounds.tolist(), "obstacles": [o.to_json() for o in self.present.values()]}


def random_city(spec, start, goal, rng: np.random.Generator) -> City:
    """Draw a city from a :class:`rrtqx.scenario.WorldSpec` of ``kind = "city"``.

    Parameters
    ----------
    spec : WorldSpec
    start, goal : array_like (3,)
        Positions kept clear by ``spec.clear_radius``.
    rng : numpy.random.Generator

    Raises
    ------
    ParameterError
        Start or goal outside the bounds, or streets wider than the blocks.
    """
    b = np.asarray(spec.bounds, float)
    s, g = np.asarray(start, float)[:3], np.asarray(goal, float)[:3]
    for name, p in (("start", s), ("goal", g)):
        if not np.all((b[:, 0] <= p) & (p <= b[:, 1])):
            raise ParameterError(f"{name} {p.tolist()}: outside the world bounds {b.tolist()}")
    k = int(spec.blocks)
    cell = (b[:2, 1] - b[:2, 0]) / k
    free = cell - spec.street_width
    if np.any(free <= 0):
        raise ParameterError(f"world.street_width: expected less than the block side {float(cell.min()):g}; "
                             f"found {spec.street_width:g}")
    h_lo, h_hi = spec.building_height
    f_lo, f_hi = spec.footprint_fill
    buildings: dict = {}
    for i in range(k):
        for j in range(k):
            side = free * rng.uniform(f_lo, f_hi, 2)
            lo = b[:2, 0] + cell * (i, j) + 0.5 * spec.street_width + rng.uniform(0, 1, 2) * (free - side)
            height = min(rng.uniform(h_lo, h_hi), b[2, 1] - b[2, 0])
            box = Box(f"bldg{i:02d}{j:02d}", [lo[0], lo[1], b[2, 0]], [lo[0] + side[0], lo[1] + side[1], b[2, 0] + height])
            if min(float(box.distance(s)[0]), float(box.distance(g)[0])) < spec.clear_radius:
                continue
            buildings[box.id] = box
    city = City(b, buildings)
    city.requested = len(buildings)
    return city


@njit(cache=True)
def _box_distance(p, lo, hi, k):
    """Distance of one point p (3,) to box k: the norm of the gap ``max(lo - p, p - hi, 0)`` per axis."""
    s = 0.0
    for j in range(3):
        g = max(lo[k, j] - p[j], p[j] - hi[k, j], 0.0)
        s += g * g
    return math.sqrt(s)


@njit(cache=True)
def box_distances(p, lo, hi):
    """Distance of every point p (P, 3) to every axis-aligned box [lo_k, hi_k] (P, K), 0 inside."""
    out = np.empty((p.shape[0], lo.shape[0]))
    for a in range(p.shape[0]):
        for k in range(lo.shape[0]):
            out[a, k] = _box_distance(p[a], lo, hi, k)
    return out


@njit(cache=True)
def box_clearance(p, lo, hi):
    """The least of :func:`box_distances` of one point p (3,) over the boxes (infinity without boxes)."""
    best = np.inf
    for k in range(lo.shape[0]):
        best = min(best, _box_distance(p, lo, hi, k))
    return best


@njit(cache=True)
def boxes_within(p, lo, hi, radius):
    """The boxes whose :func:`box_distances` from one point p (3,) is at most ``radius``, ascending."""
    out = np.empty(lo.shape[0], dtype=np.int64)
    m = 0
    for k in range(lo.shape[0]):
        if _box_distance(p, lo, hi, k) <= radius:
            out[m] = k
            m += 1
    return out[:m]
