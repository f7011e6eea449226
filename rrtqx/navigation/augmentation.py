"""Stage (iii) of Algorithm 1: the kinodynamic distance (7) and the obstacle augmentation (8).

Kinodynamic distance (7).
    ``D_rob = |xbar_0,k x xbar| / D_0,k`` with the 2-D cross product of the *position* components
    (x1, y1) of ``xbar_0,k`` and ``xbar`` and ``D_0,k`` the position norm of ``xbar_0,k``: the
    distance in the plane from the current position to the line of the straight BVP segment (in
    space, the norm of the 3-D cross product). ``D_rob^kin`` is the running maximum over the whole
    navigation (Algorithm 1 lines 8-12, :meth:`rrtqx.navigation.navigator.Navigator.augment_obstacles`).
Augmentation (8).
    The disc of radius ``D_rob^kin`` is replaced by a regular ``p_kin``-gon circumscribing it
    (:meth:`~rrtqx.planning.geometry.ConvexPolygon.minkowski_regular`), so each augmented tree
    contains the exact Minkowski sum. To keep RRT^X repairs bounded, the augmentation radius is
    ``D_rob^kin + augmentation_margin`` rounded *up* to a multiple of ``augmentation_step``
    (it always contains the paper's set); every increase becomes one ``update_obstacles(replace=...)``
    of all known trees (growth by augmentation: only affected edges are rechecked).
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx.navigation._step_kernel import kinodynamic_distance_3d
from rrtqx.planning.geometry import grown

__all__ = ["kinodynamic_distance", "augmentation_radius", "augment"]


def kinodynamic_distance(xbar0, xbar, dim: int = 2) -> np.ndarray:
    """The kinodynamic distance (7), ``|xbar_0 x xbar| / D_0`` on the position components.

    Parameters
    ----------
    xbar0 : array_like (..., n)
        Error state at the start of the BVP (n >= dim; components 0 .. dim-1 are the positions).
    xbar : array_like (..., n)
        Current error state.
    dim : {2, 3}
        Positions in the plane or in space.

    Returns
    -------
    ndarray
        Distance from the position to the line through ``x_r`` along ``xbar0`` (the norm of the
        cross product in space), 0 where ``xbar0`` has zero position.

    References
    ----------
    Equation (7) of the paper.
    """
    a = np.asarray(xbar0, float)
    b = np.asarray(xbar, float)
    if a.ndim == 1 and b.ndim == 1:  # one state (every navigation step): plain floats, no array temporaries
        return np.float64(_one_distance(a, b, dim))
    if dim == 3:
        cross = np.linalg.norm(np.cross(a[..., :3], b[..., :3]), axis=-1)
        d0 = np.linalg.norm(a[..., :3], axis=-1)
    else:
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        d0 = np.hypot(a[..., 0], a[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d0 > 0, np.abs(cross) / np.where(d0 > 0, d0, 1.0), 0.0)


def _one_distance(a: np.ndarray, b: np.ndarray, dim: int) -> float:
    """(7) for one pair of states, in floats (in space compiled: the fleet's step uses the same routine)."""
    if dim == 3:
        return kinodynamic_distance_3d(a, b)
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    cross = abs(ax * by - ay * bx)
    d0 = math.hypot(ax, ay)
    return cross / d0 if d0 > 0 else 0.0


def augmentation_radius(d_kin: float, step: float, margin: float = 0.0) -> float:
    """``D_rob^kin + margin`` rounded up to a multiple of ``step`` (0 stays 0).

    Parameters
    ----------
    d_kin : float
        Maximum kinodynamic distance.
    step : float
        Quantum (> 0).
    margin : float
        Added safety margin (0 in the paper).
    """
    need = float(d_kin) + float(margin)
    if need <= 0:
        return 0.0
    return math.ceil(need / step - 1e-12) * step


def augment(obstacle, radius: float, p_kin: int):
    """The augmented obstacle (8): in the plane the Minkowski sum with a ``p_kin``-gon circumscribing
    the disc; in space a shape that contains the sum with the ball (a box grown by the radius on
    every side, :func:`rrtqx.planning.geometry.grown`).

    Parameters
    ----------
    obstacle : ConvexPolygon, or Box (and the other shapes of space)
    radius : float
        Augmentation radius (>= D_rob^kin).
    p_kin : int
        Vertices of the regular polygon (the plane).
    """
    if radius <= 0:
        return obstacle
    if hasattr(obstacle, "minkowski_regular"):
        return obstacle.minkowski_regular(p_kin, radius, circumscribed=True)
    return grown(obstacle, radius)

