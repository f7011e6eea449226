"""Sub-linear nearest and near queries over a growing point set (plane or space).

A *logarithmic method* (Bentley & Saxe 1980) over :class:`scipy.spatial.cKDTree`: the points
live in a few static kd-trees whose sizes roughly double from one to the next, plus a small
*pending* buffer of the most recent points that is scanned directly.  When the buffer fills
it becomes a new tree, and trees of similar size are merged and rebuilt, so every point is
rebuilt O(log n) times and a query visits O(log n) trees of O(log n) depth each.

RRT^X asks one near query per sample, so the planner draws its samples in blocks and asks
the trees for the whole block at once (:meth:`NeighborIndex.prefetch`): one batched
``query_ball_point`` per tree instead of one Python-level call per sample and tree.  The points
that enter during the block are in the pending buffer, which the per-sample query scans.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["NeighborIndex"]


class NeighborIndex:
    """Logarithmic set of kd-trees with a pending buffer.

    Parameters
    ----------
    coords : ndarray, shape (capacity, d)
        The planner's coordinate array; only the rows of indexed ids are read.  It may be
        replaced by a larger array with :meth:`set_coords` when the planner grows it.
    leaf_size : int
        Size of the pending buffer before it becomes a tree.
    """

    def __init__(self, coords: np.ndarray, leaf_size: int = 256):
        self._X = coords
        self._leaf = int(leaf_size)
        self._trees: list[tuple[cKDTree, np.ndarray]] = []
        self._pending: list[int] = []
        self._pend_arr = np.zeros(0, dtype=np.intp)
        self._pend_dirty = False
        self._n = 0
        # block prefetch
        self._pf_flat = None
        self._pf_off = None
        self.prefetch_radius = -math.inf

    def set_coords(self, coords: np.ndarray) -> None:
        """Point the index at a (grown) coordinate array with the same leading rows."""
        self._X = coords

    def __len__(self) -> int:
        return self._n

    def ids(self) -> np.ndarray:
        """All indexed ids."""
        parts = [ids for _, ids in self._trees] + [np.asarray(self._pending, dtype=np.intp)]
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.intp)

    def add(self, i: int) -> None:
        """Index the point with id ``i`` (its coordinates must already be in the array)."""
        self._pending.append(int(i))
        self._pend_dirty = True
        self._n += 1

    def flush(self) -> None:
        """Turn a full pending buffer into a tree and merge trees of similar size.

        Called between sample blocks (never while a prefetched block is in use, since a
        flush invalidates the prefetched tree results only by moving points out of the
        buffer, which :meth:`prefetch` accounts for by being called after it).
        """
        if len(self._pending) < self._leaf:
            return
        ids = np.asarray(self._pending, dtype=np.intp)
        self._pending = []
        self._pend_dirty = True
        while self._trees and len(self._trees[-1][1]) <= 2 * len(ids):
            _, old = self._trees.pop()
            ids = np.concatenate([old, ids])
        self._trees.append((cKDTree(self._X[ids], balanced_tree=False, compact_nodes=False), ids))

    def _pend(self) -> np.ndarray:
        if self._pend_dirty:
            self._pend_arr = np.asarray(self._pending, dtype=np.intp)
            self._pend_dirty = False
        return self._pend_arr

    # ------------------------------------------------------------------ block queries
    def prefetch(self, points: np.ndarray, r: float) -> None:
        """Ask every tree for the ids within ``r`` of each of ``points`` (one call per tree).

        Afterwards :meth:`near_prefetched` ``(j, p, r')`` with ``r' <= r`` answers the
        near query of the j-th point exactly (tree part from the prefetch, pending part by a
        direct scan).
        """
        m = len(points)
        self.prefetch_radius = float(r)
        if not self._trees:
            self._pf_flat = np.zeros(0, dtype=np.intp)
            self._pf_off = np.zeros(m + 1, dtype=np.intp)
            return
        flats, owners = [], []
        for tree, ids in self._trees:
            res = tree.query_ball_point(points, r, return_sorted=False)
            lens = np.fromiter((len(l) for l in res), dtype=np.intp, count=m)
            tot = int(lens.sum())
            if tot == 0:
                continue
            flat = np.fromiter((k for l in res for k in l), dtype=np.intp, count=tot)
            flats.append(ids[flat])
            owners.append(np.repeat(np.arange(m), lens))
        if flats:
            flat = np.concatenate(flats)
            own = np.concatenate(owners)
            order = np.argsort(own, kind="stable")
            self._pf_flat = flat[order]
            self._pf_off = np.searchsorted(own[order], np.arange(m + 1))
        else:
            self._pf_flat = np.zeros(0, dtype=np.intp)
            self._pf_off = np.zeros(m + 1, dtype=np.intp)

    def near_prefetched(self, j: int, p, r: float) -> tuple[np.ndarray, np.ndarray]:
        """Ids within ``r`` of the j-th prefetched point ``p``, and their distances.

        Returns
        -------
        ids : ndarray of int
            In a deterministic order (tree order, then insertion order).
        dist : ndarray of float
        """
        cand = self._pf_flat[self._pf_off[j]:self._pf_off[j + 1]]
        pend = self._pend()
        if len(pend):
            cand = np.concatenate([cand, pend]) if len(cand) else pend
        return self._filter(cand, p, r)

    def _filter(self, cand: np.ndarray, p, r: float):
        if not len(cand):
            return cand, np.zeros(0)
        D = self._X[cand] - p
        d = np.sqrt(np.einsum("ij,ij->i", D, D))
        m = d <= r
        return cand[m], d[m]

    # ------------------------------------------------------------------ single queries
    def near(self, p, r: float) -> tuple[np.ndarray, np.ndarray]:
        """Ids within distance ``r`` of the point ``p`` and their distances (deterministic order)."""
        parts = [ids[tree.query_ball_point(p, r, return_sorted=False)] for tree, ids in self._trees]
        parts.append(self._pend())
        parts = [q for q in parts if len(q)]
        cand = np.concatenate(parts) if parts else np.zeros(0, dtype=np.intp)
        return self._filter(cand, p, r)

    def nearest(self, p) -> tuple[int, float]:
        """Id of the indexed point nearest to ``p`` and its distance (-1, inf if empty)."""
        best, bd = -1, math.inf
        for tree, ids in self._trees:
            d, k = tree.query(p, k=1)
            if d < bd:
                bd, best = float(d), int(ids[k])
        pend = self._pend()
        if len(pend):
            D = self._X[pend] - p
            d = np.sqrt(np.einsum("ij,ij->i", D, D))
            k = int(np.argmin(d))
            if d[k] < bd:
                bd, best = float(d[k]), int(pend[k])
        return best, bd
