"""RRT^X, the tree and queue core: the node store, the shrinking ball (Algorithm 7), the neighbour
lists and culling (Algorithm 3), rewiring (Algorithm 4), updateLMC (Algorithm 14), the queue
(Algorithms 5, 13) and the main loop of insertion (Algorithms 2, 6).

The choices these procedures make are documented in :mod:`rrtqx.planning.rrtx`; the methods are those
of :class:`rrtqx.planning.rrtx.RRTX`, which sets up the state they share.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx.errors import DimensionError, ParameterError

_COORDS = {2: "[x, y]", 3: "[x, y, z]"}

__all__ = ["INF", "GOAL", "TreeCore", "bounds_scale_problem"]

INF = math.inf
GOAL = 0
#: admissible range of the workspace's sides and coordinates: the segment tests square distances,
#: which must neither overflow nor lose all precision to underflow
_SCALE_MIN, _SCALE_MAX = 1e-100, 1e100


def bounds_scale_problem(b: np.ndarray) -> str | None:
    """Why the finite box ``b`` (rows [min, max]) cannot be a workspace, or None when it can.

    The segment tests square distances, so every side and every coordinate must lie between
    ``1e-100`` and ``1e100`` in magnitude (sides) or below ``1e100`` (coordinates).
    """
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        ext = b[:, 1] - b[:, 0]
    if np.all(ext >= _SCALE_MIN) and np.all(ext <= _SCALE_MAX) and float(np.abs(b).max()) <= _SCALE_MAX:
        return None
    return (f"expected sides between {_SCALE_MIN:g} and {_SCALE_MAX:g} and coordinates below {_SCALE_MAX:g} "
            f"(squared distances must neither overflow nor underflow); found sides {ext.tolist()}: rescale the world")



_EMPTY_IDS = np.zeros(0, dtype=np.intp)


def _nz(mask):
    return mask.nonzero()[0]


def _unique_ids(ids: np.ndarray) -> np.ndarray:
    """Sorted unique values of an array of ids (cost in the number of ids, not in the graph's size)."""
    a = np.sort(np.asarray(ids, dtype=np.intp))
    if len(a) > 1:
        a = a[np.concatenate([[True], a[1:] != a[:-1]])]
    return a



class TreeCore:
    """The tree and queue procedures of RRT^X (a base of :class:`rrtqx.planning.rrtx.RRTX`)."""

    # ================================================================== basics
    def _check_point(self, xy, name) -> tuple[float, ...]:
        p = np.asarray(xy, dtype=float)
        if p.shape != (self.dim,) or not np.all(np.isfinite(p)):
            raise DimensionError(f"{name}: expected a finite point {_COORDS[self.dim]}; found {xy!r}")
        if not self.in_bounds(p):
            raise ParameterError(f"{name} {p.tolist()} is outside the bounds {self.bounds.tolist()}")
        if not self.obstacles.point_free(p):
            raise ParameterError(f"{name} {p.tolist()} lies inside an obstacle")
        return tuple(float(c) for c in p)

    def in_bounds(self, xy) -> bool:
        """True if the point lies in the closed workspace box."""
        b = self.bounds
        return bool(all(b[k, 0] <= xy[k] <= b[k, 1] for k in range(self.dim)))

    def _new_node(self, xy) -> int:
        v = self.n
        if v >= len(self._X):
            cap = 2 * len(self._X)
            X = np.zeros((cap, self.dim)); X[:v] = self._X[:v]; self._X = X
            g = np.full(cap, INF); g[:v] = self._g[:v]; self._g = g
            l = np.full(cap, INF); l[:v] = self._lmc[:v]; self._lmc = l
            p = np.full(cap, -1, dtype=np.intp); p[:v] = self._parent[:v]; self._parent = p
            m = np.zeros(cap); m[:v] = self._nr_max[:v]; self._nr_max = m
            o = np.zeros(cap, dtype=np.intp); o[:v] = self._off[:v]; self._off = o
            o = np.zeros(cap, dtype=np.intp); o[:v] = self._n0len[:v]; self._n0len = o
            self._index.set_coords(self._X)
        self._X[v] = xy
        self._children.append(set())
        self._n0.append(_EMPTY_IDS)
        self._nr.append([])
        self._nr_pid.append([])
        self._culled_out.append(set())
        self._culled_in.append(set())
        self._blocked.append(set())
        self.n = v + 1
        return v

    @property
    def goal(self) -> int:
        """Node id of the goal (the root)."""
        return GOAL

    @property
    def start(self) -> int | None:
        """Node id of the start, or None."""
        return self._start

    @property
    def v_bot(self) -> int | None:
        """Node id the robot currently drives to, or None without a robot."""
        return self._bot

    @property
    def robot_xy(self) -> np.ndarray | None:
        """The robot's position."""
        return None if self._robot is None else self._robot.copy()

    def xy(self, v: int) -> np.ndarray:
        """Coordinates of node v."""
        return self._X[v].copy()

    @property
    def coords(self) -> np.ndarray:
        """Coordinates of all nodes, shape (n, 2) (a copy)."""
        return self._X[:self.n].copy()

    @property
    def g(self) -> np.ndarray:
        """g of all nodes (copy)."""
        return self._g[:self.n].copy()

    @property
    def lmc(self) -> np.ndarray:
        """lmc of all nodes (copy)."""
        return self._lmc[:self.n].copy()

    @property
    def parent(self) -> np.ndarray:
        """Parent ids (-1 for none), copy."""
        return self._parent[:self.n].copy()

    @property
    def radius(self) -> float:
        """The ball radius r of the latest shrinkingBallRadius()."""
        return self._r

    def _key(self, v: int) -> tuple:
        g = self._g[v]
        l = self._lmc[v]
        return (float(g if g < l else l), float(g))

    # ================================================================== Algorithm 7
    def shrinking_ball_radius(self) -> float:
        """Algorithm 7: ``r = min(delta, gamma (log(1 + n) / n)^(1/d))``, n = |V|.

        Returns
        -------
        float
        """
        n = self.n
        r = self.ball_constant * (math.log(1.0 + n) / n) ** (1.0 / self.dim) if n > 0 else INF
        self._r = r if r < self.delta else self.delta
        return self._r

    # ================================================================== neighbour lists
    def _dist_to(self, v: int, ids: np.ndarray) -> np.ndarray:
        D = self._X[ids] - self._X[v]
        d = np.sqrt(np.einsum("ij,ij->i", D, D))
        if self._n_blocked:
            bl = self._blocked[v]
            if bl:
                for k, u in enumerate(ids.tolist()):
                    if u in bl:
                        d[k] = INF
        return d

    def out_neighbors(self, v: int) -> np.ndarray:
        """N+(v) = N0+(v) U Nr+(v) as an array of node ids."""
        n0 = self._n0[v]
        nr = self._nr[v]
        if nr:
            c = self._culled_out[v]
            if c:
                nr = [w for w in nr if w not in c]
                if not nr:
                    return n0
            return np.concatenate([n0, np.array(nr, dtype=np.intp)])
        return n0

    def in_neighbors(self, v: int) -> np.ndarray:
        """N-(v): every u with v in N+(u) (the mirror of the out-lists)."""
        n0 = self._n0[v]
        c = self._culled_in[v]
        if c:
            n0 = np.array([u for u in n0.tolist() if u not in c], dtype=np.intp)
        nr = self._nr[v]
        if nr:
            return np.concatenate([np.array(nr, dtype=np.intp), n0])
        return n0

    def running_out_neighbors(self, v: int) -> list[int]:
        """Nr+(v): the running out-neighbours (culled by cullNeighbors)."""
        c = self._culled_out[v]
        return [w for w in self._nr[v] if w not in c]

    def edge_cost(self, v: int, u: int) -> float:
        """Current d_pi(v, u): the length, or infinity while the edge is blocked."""
        if u in self._blocked[v]:
            return INF
        return float(math.dist(self._X[v], self._X[u]))

    # ================================================================== Algorithm 3
    def _cull_neighbors(self, v: int) -> None:
        """Algorithm 3: drop u from Nr+(v) when its length exceeds r (never the parent)."""
        r = self._r * (1.0 + 1e-9)  # saturated edges have length delta up to rounding
        if self._nr_max[v] <= r:
            return  # no running out-edge is longer than r
        nr = self._nr[v]
        ids = np.array(nr, dtype=np.intp)
        D = self._X[ids] - self._X[v]
        d2 = np.einsum("ij,ij->i", D, D)
        far = _nz(d2 > r * r)
        p = self._parent[v]
        c = self._culled_out[v]
        ci = self._culled_in
        if len(far):
            pc = self._pcull
            off = self._off
            n0 = self._n0
            for u in ids[far].tolist():
                if u != p and u not in c:
                    c.add(u)
                    ci[u].add(v)
                    pc[off[u] + int(_nz(n0[u] == v)[0])] = True  # the pair {u, v}, v in N0(u)
        keep = d2 <= r * r  # the kept parent edge is re-added to the bound when v changes parent
        self._nr_max[v] = math.sqrt(float(d2[keep].max())) if keep.any() else 0.0

    # ================================================================== makeParentOf
    def _make_parent_of(self, p: int, v: int) -> None:
        old = self._parent[v]
        if old >= 0:
            self._children[old].discard(v)
            # the old parent edge may be a running edge longer than r that cull kept
            X = self._X
            do = math.dist(X[v], X[old])
            if do > self._nr_max[v]:
                self._nr_max[v] = do
        self._parent[v] = p
        self._children[p].add(v)

    # ================================================================== Algorithm 13
    def _verify_queue(self, v: int) -> None:
        """Algorithm 13: insert v in Q or update its key."""
        self._Q.push(v, self._key(v))

    def _touch(self, v: int) -> None:
        if v in self._Q:
            self._Q.push(v, self._key(v))

    # ================================================================== Algorithm 4
    def _rewire_neighbors(self, v: int, ids: np.ndarray | None = None, d: np.ndarray | None = None) -> None:
        """Algorithm 4: offer v as parent to its in-neighbours when that lowers their lmc."""
        eps = self.epsilon
        g = self._g
        lmc = self._lmc
        if not (g[v] > lmc[v] + eps):
            return
        self._cull_neighbors(v)
        if ids is None:
            ids = self.in_neighbors(v)
            if not len(ids):
                return
            d = self._dist_to(v, ids)
        lv = lmc[v]
        cand = d + lv
        better = _nz(lmc[ids] > cand)
        if not len(better):
            return
        p = self._parent[v]
        Q = self._Q
        for k in better.tolist():
            u = int(ids[k])
            if u == p:
                continue
            lmc[u] = cand[k]
            self._make_parent_of(v, u)
            if g[u] > lmc[u] + eps:
                Q.push(u, self._key(u))
            elif u in Q:
                Q.push(u, self._key(u))

    # ================================================================== Algorithm 14
    def _update_lmc(self, v: int) -> None:
        """Algorithm 14: pick the best parent among N+(v) \\ V^c_T (no lmc reset; see module doc)."""
        self._cull_neighbors(v)
        ids = self.out_neighbors(v)
        if not len(ids):
            return
        d = self._dist_to(v, ids)
        cand = d + self._lmc[ids]
        cand[self._parent[ids] == v] = INF
        if self._orphan_set:
            for k, u in enumerate(ids.tolist()):
                if u in self._orphan_set:
                    cand[k] = INF
        k = int(np.argmin(cand))
        if cand[k] < self._lmc[v]:
            self._lmc[v] = cand[k]
            self._make_parent_of(int(ids[k]), v)

    # ================================================================== Algorithm 5
    def reduce_inconsistency(self, full: bool = False) -> int:
        """Algorithm 5: pop Q until v_bot is consistent (or Q is empty).

        Parameters
        ----------
        full : bool
            Drain the whole queue regardless of v_bot (always so without a robot).

        Returns
        -------
        int
            Number of pops.
        """
        Q = self._Q
        g = self._g
        lmc = self._lmc
        eps = self.epsilon
        b = self._bot
        full = full or b is None
        pops = 0
        while Q:
            if not full:
                if not (Q.top_key() < self._key(b) or lmc[b] != g[b] or g[b] == INF or b in Q):
                    break
            v = Q.pop()
            pops += 1
            if g[v] > lmc[v] + eps:
                self._update_lmc(v)
                self._rewire_neighbors(v)
            g[v] = lmc[v]
        return pops

    # ================================================================== Algorithms 2, 6
    def _extend(self, x: tuple, ids: np.ndarray, d: np.ndarray) -> int:
        """Algorithms 2 and 6: findParent over the free near set of the point ``x``, insert, record
        neighbours.

        Returns the new node id, or -1 when no parent was found.
        """
        if len(ids):
            free = self.obstacles.free_from(x, self._X[ids], float(d.max()))
            if not free.all():
                ids = ids[free]
                d = d[free]
        s = self._start
        if not self._start_indexed:
            ds = math.dist(self._X[s], x)
            if ds <= self._r and self.obstacles.free_from(x, self._X[s:s + 1], self.delta)[0]:
                ids = np.append(ids, s)
                d = np.append(d, ds)
        if not len(ids):
            return -1
        cand = d + self._lmc[ids]
        k = int(np.argmin(cand))
        if cand[k] == INF:
            return -1
        v = self._new_node(x)
        p = int(ids[k])
        self._lmc[v] = cand[k]
        self._parent[v] = p
        self._children[p].add(v)
        self._n0[v] = ids
        m = len(ids)
        k0 = self._npairs
        if k0 + m > len(self._pa):
            self._grow_pairs(k0 + m)
        self._pa[k0:k0 + m] = v
        self._pb[k0:k0 + m] = ids
        self._off[v] = k0
        self._n0len[v] = m
        self._npairs = k0 + m
        nr, nrp = self._nr, self._nr_pid
        for j, u in enumerate(ids.tolist()):
            nr[u].append(v)
            nrp[u].append(k0 + j)
        m = self._nr_max
        m[ids] = np.maximum(m[ids], d)
        self._index.add(v)
        # new node: its in-neighbours are exactly N0-(v) = ids
        self._rewire_neighbors(v, ids, d)
        self._g[v] = self._lmc[v]
        if not self._start_indexed and self._parent[s] >= 0:
            self._index.add(s)
            self._start_indexed = True
        return v

    def _grow_pairs(self, need: int) -> None:
        cap = max(need, 2 * len(self._pa))
        for name in ("_pa", "_pb", "_pblk", "_pcull"):
            old = getattr(self, name)
            new = np.zeros(cap, dtype=old.dtype)
            new[:self._npairs] = old[:self._npairs]
            setattr(self, name, new)

    def _pairs_of(self, nodes: np.ndarray) -> np.ndarray:
        """Ids of the pairs (undirected edges of the graph) with an end point in ``nodes``, sorted.

        Local: node v's pairs are its own N0 pairs (``_off[v]`` onwards) and the pairs of the
        newer nodes that chose it (``_nr_pid[v]``), so the cost is the number of edges at
        ``nodes``, whatever the size of the graph.
        """
        nodes = np.asarray(nodes, dtype=np.intp)
        if not len(nodes):
            return _EMPTY_IDS
        off, ln = self._off[nodes], self._n0len[nodes]
        tot = int(ln.sum())
        own = np.repeat(off - np.cumsum(ln) + ln, ln) + np.arange(tot) if tot else _EMPTY_IDS
        nrp = self._nr_pid
        newer = [k for v in nodes.tolist() for k in nrp[v]]
        return _unique_ids(np.concatenate([own, np.array(newer, dtype=np.intp)]))

    # ================================================================== Algorithm 1/2 main loop
    def _next_sample(self) -> tuple[int, tuple]:
        if self._blk_j >= len(self._blk_pts):
            self._index.flush()
            b = self.bounds
            self._blk_pts = self.rng.uniform(b[:, 0], b[:, 1], size=(self._block, self.dim))
            self._blk_j = 0
            self._index.prefetch(self._blk_pts, self._r)
        j = self._blk_j
        self._blk_j += 1
        return j, tuple(self._blk_pts[j].tolist())

    def step(self) -> int:
        """One iteration of Algorithm 2 (lines 4 and 11-21): sample, saturate, extend, rewire.

        Returns
        -------
        int
            The new node id, or -1 when the sample was rejected.
        """
        r = self.shrinking_ball_radius()
        j, x = self._next_sample()
        self.samples += 1
        if r > self._pf_r():
            ids, d = self._index.near(x, r)
        else:
            ids, d = self._index.near_prefetched(j, x, r)
        if not len(ids):
            nn, dn = self._index.nearest(x)
            pn = self._X[nn]
            if dn > self.delta:
                s = self.delta / dn
                x = tuple((pn + (np.asarray(x) - pn) * s).tolist())
                dn = self.delta
            ids, d = self._index.near(x, r)
            if not len(ids) or nn not in set(ids.tolist()):
                ids = np.append(ids, nn)
                d = np.append(d, math.dist(pn, x))
        if not self.obstacles.point_free(x):
            return -1
        v = self._extend(x, ids, d)
        if v >= 0:
            self.reduce_inconsistency()
        return v

    def _pf_r(self) -> float:
        return self._index.prefetch_radius

    def grow(self, n_samples: int, events=None) -> int:
        """Run ``n_samples`` iterations of the main loop.

        Parameters
        ----------
        n_samples : int
            Number of random samples to draw.
        events : callable, optional
            ``events(samples_so_far)`` called after every iteration (used by the CLI to
            apply obstacle events).

        Returns
        -------
        int
            Number of nodes inserted.
        """
        if n_samples < 0:
            raise ParameterError(f"n_samples: expected >= 0; found {n_samples}")
        before = self.n
        for _ in range(int(n_samples)):
            self.step()
            if events is not None:
                events(self.samples)
        return self.n - before

    def grow_to(self, n_nodes: int, max_samples: int | None = None) -> int:
        """Iterate until the tree has ``n_nodes`` nodes (or ``max_samples`` samples were drawn).

        Returns
        -------
        int
            Number of samples drawn.
        """
        drawn = 0
        while self.n < n_nodes and (max_samples is None or drawn < max_samples):
            self.step()
            drawn += 1
        return drawn

