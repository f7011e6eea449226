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
from rrtqx.planning import _rrtx_kernel as K

_COORDS = {2: "[x, y]", 3: "[x, y, z]"}

__all__ = ["INF", "GOAL", "TreeCore", "CompiledQueue", "bounds_scale_problem"]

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



#: the per-node arrays of the store (see :mod:`rrtqx.planning._rrtx_kernel`), in the kernel's order
_NODE_ARRAYS = (("_g", float, INF), ("_lmc", float, INF), ("_parent", np.int64, -1), ("_nr_max", float, 0.0),
                ("_off", np.int64, 0), ("_n0len", np.int64, 0), ("_nr_head", np.int64, -1),
                ("_nr_tail", np.int64, -1), ("_ch_head", np.int64, -1), ("_ch_next", np.int64, -1),
                ("_ch_prev", np.int64, -1), ("_orph", np.bool_, False), ("_qpos", np.int64, -1),
                ("_qheap", np.int64, 0), ("_qk1", float, 0.0), ("_qk2", float, 0.0),
                ("_cell_next", np.int64, -1), ("_buf_i", np.int64, 0), ("_buf_f", float, 0.0),
                ("_buf_i2", np.int64, 0), ("_buf_f2", float, 0.0), ("_emax", float, 0.0))
_PAIR_ARRAYS = (("_pa", np.int64), ("_pb", np.int64), ("_pnext", np.int64), ("_pblk", np.bool_),
                ("_pcull", np.bool_))
#: most cells a side of the node grid (plane, space)
_GRID_SIDE = {2: 1024, 3: 128}


class CompiledQueue:
    """The queue Q of RRT^X (keys ``(min(g, lmc), g)`` compared lexicographically), a binary heap in
    the planner's store; the interface of :class:`rrtqx.planning.queue.IndexedHeap`."""

    def __init__(self, planner):
        self._p = planner

    def __len__(self) -> int:
        return int(self._p._st[2])

    def __bool__(self) -> bool:
        return bool(self._p._st[2] > 0)

    def __contains__(self, v) -> bool:
        return bool(0 <= v < self._p.n and self._p._qpos[v] >= 0)

    def items(self) -> list[int]:
        """The members, in heap (slot) order."""
        return self._p._qheap[:len(self)].tolist()

    def key(self, v) -> tuple:
        """The stored key of a member."""
        return float(self._p._qk1[v]), float(self._p._qk2[v])

    def top_key(self) -> tuple:
        return self.key(int(self._p._qheap[0]))

    def push(self, v: int, key: tuple) -> None:
        """Insert v with ``key``, or update its key (verifyQueue)."""
        p = self._p
        K.q_push(p._SS, p._st, int(v), float(key[0]), float(key[1]))

    def pop(self) -> int:
        p = self._p
        return int(K.q_pop(p._SS, p._st))

    def remove(self, v: int) -> bool:
        """Remove v if it is a member; return whether it was."""
        p = self._p
        return bool(K.q_remove(p._SS, p._st, int(v)))

    def check(self, key_of=None) -> list[str]:
        """Violations of the heap invariants (slot index, duplicates, order, stale keys)."""
        p = self._p
        errs = []
        items = self.items()
        if int((p._qpos[:p.n] >= 0).sum()) != len(items):
            errs.append(f"heap: {len(items)} slots but {int((p._qpos[:p.n] >= 0).sum())} indexed items")
        seen = set()
        for i, v in enumerate(items):
            if v in seen:
                errs.append(f"heap: item {v} appears twice")
            seen.add(v)
            if p._qpos[v] != i:
                errs.append(f"heap: item {v} in slot {i} but indexed at {p._qpos[v]}")
            if i > 0 and self.key(v) < self.key(items[(i - 1) >> 1]):
                errs.append(f"heap: order violated at slot {i}")
            if key_of is not None and tuple(key_of(v)) != self.key(v):
                errs.append(f"heap: item {v} stored key {self.key(v)} != current {key_of(v)}")
        return errs


class TreeCore:
    """The tree and queue procedures of RRT^X (a base of :class:`rrtqx.planning.rrtx.RRTX`).

    The procedures themselves are compiled (:mod:`rrtqx.planning._rrtx_kernel`); these methods
    hold the store and call them.
    """

    # ================================================================== the store
    def _init_store(self, d: int, cap: int = 1024) -> None:
        self._X = np.zeros((cap, d))
        for name, dt, fill in _NODE_ARRAYS:
            setattr(self, name, np.full(cap, fill, dtype=dt))
        for name, dt in _PAIR_ARRAYS:
            setattr(self, name, np.zeros(8 * cap, dtype=dt))
        self._st = np.zeros(10, dtype=np.int64)
        self._st[3] = -1
        self._st[4] = 1
        self._st[6] = d
        self._prm = np.zeros(8)
        b = self.bounds
        self._prm[:5] = (self.delta, self.epsilon, self.ball_constant, self.delta, 0.0)
        self._prm[5:5 + d] = b[:, 0]
        self._grid_h_min = float((b[:, 1] - b[:, 0]).max()) / _GRID_SIDE[d]
        self._set_grid(max(self.delta, self._grid_h_min))
        self._Q = CompiledQueue(self)

    def _tuples(self) -> None:
        self._SS = (self._X,) + tuple(getattr(self, name) for name, _, _ in _NODE_ARRAYS)
        self._PP = tuple(getattr(self, name) for name, _ in _PAIR_ARRAYS)

    def _O(self) -> tuple:
        o = self.obstacles
        return o._cc, o._cr, o._pn, o._pb, o._pbc, o._pbr

    def _set_grid(self, h: float) -> None:
        """(Re)build the node grid with cells of side h."""
        b = self.bounds
        d = self.dim
        self._prm[4] = h
        self._st[7:10] = 1
        self._st[7:7 + d] = np.maximum(1, np.ceil((b[:, 1] - b[:, 0]) / h)).astype(np.int64)
        self._G = np.full(int(np.prod(self._st[7:10])), -1, dtype=np.int64)
        self._tuples()
        ids = np.arange(self.n, dtype=np.int64)
        if not self._st[4]:
            ids = ids[ids != self._st[3]]
        K.grid_fill(self._SS, self._G, self._st, self._prm, ids)

    def _refine_grid(self) -> None:
        h = self._prm[4]
        if self._prm[3] < 0.5 * h and h > self._grid_h_min * 1.000001:
            self._set_grid(max(self._prm[3], self._grid_h_min))

    def _reserve(self, nodes: int, pairs: int = 0) -> None:
        """Room for ``nodes`` more nodes and ``pairs`` more pairs (arrays doubled as needed)."""
        n, k = self.n, self._npairs
        cap = len(self._g)
        if n + nodes > cap:
            new = max(2 * cap, n + nodes)
            X = np.zeros((new, self.dim)); X[:n] = self._X[:n]; self._X = X
            for name, dt, fill in _NODE_ARRAYS:
                a = np.full(new, fill, dtype=dt); a[:cap] = getattr(self, name); setattr(self, name, a)
        pcap = len(self._pa)
        if k + pairs > pcap:
            new = max(2 * pcap, k + pairs)
            for name, dt in _PAIR_ARRAYS:
                a = np.zeros(new, dtype=dt); a[:k] = getattr(self, name)[:k]; setattr(self, name, a)
        self._tuples()

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self._st[0])

    @property
    def _npairs(self) -> int:
        return int(self._st[1])

    @property
    def _n_blocked(self) -> int:
        return int(self._st[5])

    @property
    def _start_indexed(self) -> bool:
        return bool(self._st[4])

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

    def _new_node(self, xy, indexed: bool = True) -> int:
        """A node with no edges (the goal, or a start that is not yet joined)."""
        self._reserve(1)
        v = self.n
        self._X[v] = xy
        self._st[0] = v + 1
        if indexed:
            K.grid_add(self._SS, self._G, self._st, self._prm, v)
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
        """Coordinates of all nodes, shape (n, d) (a copy)."""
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
        return float(self._prm[3])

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
        return float(K.shrinking_ball_radius(self._st, self._prm))

    # ================================================================== neighbour lists
    def _near(self, p, r: float) -> tuple[np.ndarray, np.ndarray]:
        """The indexed nodes within r of the point p and their distances."""
        m = K.grid_near(self._SS, self._G, self._st, self._prm, np.asarray(p, dtype=float), float(r),
                        self._buf_i, self._buf_f)
        return self._buf_i[:m].copy(), self._buf_f[:m].copy()

    def _dist_to(self, v: int, ids: np.ndarray) -> np.ndarray:
        """d_pi(v, u) for u in ids: the lengths, infinity on blocked edges."""
        D = self._X[ids] - self._X[v]
        d = np.sqrt(np.einsum("ij,ij->i", D, D))
        if self._n_blocked and len(ids):
            blk = {int(self._pa[k]) if self._pb[k] == v else int(self._pb[k])
                   for k in self._pairs_of(np.array([v])) if self._pblk[k]}
            if blk:
                for k, u in enumerate(ids.tolist()):
                    if u in blk:
                        d[k] = INF
        return d

    def out_neighbors(self, v: int) -> np.ndarray:
        """N+(v) = N0+(v) U Nr+(v) as an array of node ids."""
        return K.out_neighbors(self._SS, self._PP, int(v))

    def in_neighbors(self, v: int) -> np.ndarray:
        """N-(v): every u with v in N+(u) (the mirror of the out-lists)."""
        return K.in_neighbors(self._SS, self._PP, int(v))

    def running_out_neighbors(self, v: int) -> list[int]:
        """Nr+(v): the running out-neighbours (culled by cullNeighbors)."""
        k = self._running_pairs(v)
        return self._pa[k[~self._pcull[k]]].tolist()

    def _running_pairs(self, v: int) -> np.ndarray:
        return K.running_pairs(self._SS, self._PP, int(v))

    def culled_out(self, v: int) -> list[int]:
        """The newer nodes culled from Nr+(v), in insertion order."""
        k = self._running_pairs(v)
        return self._pa[k[self._pcull[k]]].tolist()

    def children(self, v: int) -> list[int]:
        """The children of v in the tree."""
        return K.children_of(self._SS, int(v)).tolist()

    def edge_cost(self, v: int, u: int) -> float:
        """Current d_pi(v, u): the length, or infinity while the edge is blocked."""
        return float(self._dist_to(v, np.array([u], dtype=np.intp))[0])

    # ================================================================== Algorithms 3, 13, 4, 14, 5
    def _cull_neighbors(self, v: int) -> None:
        """Algorithm 3: drop u from Nr+(v) when its length exceeds r (never the parent)."""
        K.cull_neighbors(self._SS, self._PP, self._prm, int(v))

    def _verify_queue(self, v: int) -> None:
        """Algorithm 13: insert v in Q or update its key."""
        K.q_push_key(self._SS, self._st, int(v))

    def _rewire_neighbors(self, v: int) -> None:
        """Algorithm 4: offer v as parent to its in-neighbours when that lowers their lmc."""
        K.rewire_neighbors(self._SS, self._PP, self._st, self._prm, int(v))

    def _update_lmc(self, v: int) -> None:
        """Algorithm 14: pick the best parent among N+(v) \\ V^c_T (no lmc reset; see module doc)."""
        K.update_lmc(self._SS, self._PP, self._prm, int(v))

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
        b = -1 if self._bot is None else int(self._bot)
        return int(K.reduce_inconsistency(self._SS, self._PP, self._st, self._prm, bool(full), b))

    # ================================================================== Algorithms 2, 6
    def _extend(self, x, ids: np.ndarray, d: np.ndarray) -> int:
        """Algorithms 2 and 6: findParent over the free near set of the point ``x``, insert, record
        neighbours.  Returns the new node id, or -1 when no parent was found."""
        ids = np.asarray(ids, dtype=np.int64)
        self._reserve(2, len(ids) + 1)
        v = K.extend(self._SS, self._PP, self._G, self._O(), self._st, self._prm,
                     np.asarray(x, dtype=float), ids, np.asarray(d, dtype=float), len(ids))
        return int(v)

    def _pairs_of(self, nodes: np.ndarray) -> np.ndarray:
        """Ids of the pairs (undirected edges of the graph) with an end point in ``nodes``, sorted.

        Local: node v's pairs are its own N0 pairs and its running list, so the cost is the
        number of edges at ``nodes``, whatever the size of the graph.
        """
        nodes = np.asarray(nodes, dtype=np.int64)
        if not len(nodes):
            return _EMPTY_IDS
        return _unique_ids(K.pairs_of(self._SS, self._PP, nodes))

    # ================================================================== Algorithm 1/2 main loop
    def _next_samples(self, m: int) -> np.ndarray:
        """The next m samples of the sample blocks (blocks of ``block_size`` uniform draws)."""
        out = []
        while m > 0:
            if self._blk_j >= len(self._blk_pts):
                b = self.bounds
                self._blk_pts = self.rng.uniform(b[:, 0], b[:, 1], size=(self._block, self.dim))
                self._blk_j = 0
            j = self._blk_j
            t = min(m, len(self._blk_pts) - j)
            out.append(self._blk_pts[j:j + t])
            self._blk_j += t
            m -= t
        return np.concatenate(out) if len(out) > 1 else out[0]

    def _run(self, pts: np.ndarray) -> None:
        """The main loop over the samples pts (compiled), growing the store as it fills."""
        b = -1 if self._bot is None else int(self._bot)
        j = 0
        while j < len(pts):
            self._refine_grid()
            room = 64 * (1 + int(np.log2(2 + self.n)))
            self._reserve(min(len(pts) - j, 4096) + 2, room + 1024)
            chunk = pts[j:j + min(len(pts) - j, 4096)]
            done = int(K.grow(self._SS, self._PP, self._G, self._O(), self._st, self._prm, chunk, b, room))
            if done == 0:
                self._reserve(2, 2 * len(self._pa))
            j += done
        self.samples += len(pts)

    def step(self) -> int:
        """One iteration of Algorithm 2 (lines 4 and 11-21): sample, saturate, extend, rewire.

        Returns
        -------
        int
            The new node id, or -1 when the sample was rejected.
        """
        n0 = self.n
        self._run(self._next_samples(1))
        return n0 if self.n > n0 else -1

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
        if events is None:
            left = int(n_samples)
            while left > 0:
                t = min(left, 65536)
                self._run(self._next_samples(t))
                left -= t
        else:
            for _ in range(int(n_samples)):
                self.step()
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
            t = max(1, min(n_nodes - self.n, 4096))
            if max_samples is not None:
                t = min(t, max_samples - drawn)
            self._run(self._next_samples(t))
            drawn += t
        return drawn
