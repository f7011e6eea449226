"""Exact shortest path among closed discs in the plane (the visibility-graph optimum).

The shortest path between two points that avoids the interiors of a set of discs consists of
straight segments tangent to the discs and arcs of their boundary circles.  The graph here
has as nodes the start, the goal and every tangent point (point-to-circle tangents and the
four bitangents of each pair of circles), as edges every tangent segment that no disc's
interior meets and every arc between consecutive tangent points of a circle that no other
disc covers; Dijkstra on it gives the exact optimum (up to floating point).  Overlapping discs
are handled (arcs inside another disc are dropped); the corners where two circles cross are
never on a shortest path (they are notches of the free space).  The workspace box is not an
obstacle here; callers check that the returned path stays inside it.

Used to measure the asymptotic optimality of RRT^X (issue 4); it is not used by the planner.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["shortest_path_among_discs"]


def _u(a):
    return np.array([math.cos(a), math.sin(a)])


def shortest_path_among_discs(start, goal, centers, radii, *, tol: float = 1e-9,
                              arc_step: float = 0.05) -> tuple[float, np.ndarray]:
    """Length and polyline of the shortest path from ``start`` to ``goal`` around discs.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        End points (outside every disc).
    centers : array_like, shape (m, 2)
    radii : array_like, shape (m,)
    tol : float
        Tolerance of the tangency tests (a segment may touch a disc within ``tol``).
    arc_step : float
        Angular step (radians) used only to draw arcs into the returned polyline.

    Returns
    -------
    length : float
        Exact optimum (infinity if the goal cannot be reached).
    polyline : ndarray, shape (k, 2)
        The path with arcs sampled every ``arc_step`` (its length is slightly shorter than
        ``length`` because chords replace arcs).
    """
    C = np.asarray(centers, dtype=float).reshape(-1, 2)
    R = np.asarray(radii, dtype=float).reshape(-1)
    m = len(R)
    pts: list[np.ndarray] = [np.asarray(start, float), np.asarray(goal, float)]
    circ: list[int] = [-1, -1]  # circle of each node
    ang: list[float] = [0.0, 0.0]
    segs: list[tuple[int, int]] = [(0, 1)]

    def node(i, a):
        pts.append(C[i] + R[i] * _u(a))
        circ.append(i)
        ang.append(a % (2 * math.pi))
        return len(pts) - 1

    for e in (0, 1):
        P = pts[e]
        for i in range(m):
            dv = P - C[i]
            d = math.hypot(*dv)
            if d <= R[i]:
                continue
            b = math.atan2(dv[1], dv[0])
            a = math.acos(R[i] / d)
            for s in (1, -1):
                segs.append((e, node(i, b + s * a)))
    for i in range(m):
        for j in range(i + 1, m):
            dv = C[j] - C[i]
            d = math.hypot(*dv)
            psi = math.atan2(dv[1], dv[0])
            if d > abs(R[i] - R[j]):
                a = math.acos((R[i] - R[j]) / d)
                for s in (1, -1):
                    segs.append((node(i, psi + s * a), node(j, psi + s * a)))
            if d > R[i] + R[j]:
                a = math.acos((R[i] + R[j]) / d)
                for s in (1, -1):
                    segs.append((node(i, psi + s * a), node(j, psi + s * a + math.pi)))
    P = np.array(pts)
    rows, cols, w = [], [], []
    # straight edges: free of every disc interior
    A = np.array([s[0] for s in segs]); B = np.array([s[1] for s in segs])
    p, q = P[A], P[B]
    dd = q - p
    L = np.linalg.norm(dd, axis=1)
    ok = np.ones(len(segs), dtype=bool)
    for k in range(m):
        wv = C[k] - p
        t = np.clip(np.einsum("ij,ij->i", wv, dd) / np.maximum(L * L, 1e-300), 0, 1)
        dist = np.linalg.norm(p + t[:, None] * dd - C[k], axis=1)
        ok &= dist >= R[k] * (1 - tol) - tol
    for a, b, l in zip(A[ok], B[ok], L[ok]):
        rows += [a, b]; cols += [b, a]; w += [l, l]
    # arcs between consecutive tangent points of each circle, if no other disc covers them
    circ_a = np.array(circ); ang_a = np.array(ang)
    arcs = {}
    for i in range(m):
        ids = np.flatnonzero(circ_a == i)
        if len(ids) < 2:
            continue
        covered = []  # angular intervals of circle i inside another disc
        full = False
        for k in range(m):
            if k == i:
                continue
            d = math.hypot(*(C[k] - C[i]))
            if d >= R[i] + R[k]:
                continue
            if d + R[i] <= R[k]:
                full = True
                break
            if d + R[k] <= R[i]:
                continue
            phi = math.atan2(*(C[k] - C[i])[::-1])
            alpha = math.acos(max(-1.0, min(1.0, (R[i] ** 2 + d * d - R[k] ** 2) / (2 * R[i] * d))))
            covered.append((phi, alpha))
        if full:
            continue
        order = ids[np.argsort(ang_a[ids])]
        for a_id, b_id in zip(order, np.roll(order, -1)):
            a0 = ang_a[a_id]
            span = (ang_a[b_id] - a0) % (2 * math.pi)
            if span == 0:
                span = 0.0
            blocked = False
            for phi, alpha in covered:
                # does [a0, a0 + span] meet (phi - alpha, phi + alpha)?
                lo = (phi - alpha - a0) % (2 * math.pi)
                if lo < span - tol or lo + 2 * alpha > 2 * math.pi + tol:
                    blocked = True
                    break
            if blocked:
                continue
            l = R[i] * span
            rows += [a_id, b_id]; cols += [b_id, a_id]; w += [l, l]
            arcs[(a_id, b_id)] = (i, a0, span)
            arcs[(b_id, a_id)] = (i, a0, span)
    n = len(P)
    G = coo_matrix((w, (rows, cols)), shape=(n, n)).tocsr()
    dist, pred = dijkstra(G, indices=0, return_predecessors=True)
    length = float(dist[1])
    if not math.isfinite(length):
        return math.inf, np.zeros((0, 2))
    seq = [1]
    while seq[-1] != 0:
        seq.append(int(pred[seq[-1]]))
    seq = seq[::-1]
    poly = [P[seq[0]]]
    for a, b in zip(seq[:-1], seq[1:]):
        if (a, b) in arcs and circ_a[a] == circ_a[b] and circ_a[a] >= 0:
            i, a0, span = arcs[(a, b)]
            k = max(2, int(math.ceil(span / arc_step)))
            th = a0 + np.linspace(0, span, k + 1)
            arc = C[i] + R[i] * np.stack([np.cos(th), np.sin(th)], axis=1)
            if np.linalg.norm(arc[0] - P[a]) > np.linalg.norm(arc[-1] - P[a]):
                arc = arc[::-1]
            poly.extend(arc[1:])
        else:
            poly.append(P[b])
    return length, np.array(poly)
