"""RRT^X (Otte & Frazzoli 2016): a shortest-path tree rooted at the goal, repaired in place.

This is stage (i) of the paper's Figure 1 and its Algorithm 2.  The 14 procedures of RRT^X are
methods of :class:`RRTX` named after them (``_extend``, ``_cull_neighbors``,
``_rewire_neighbors``, ``reduce_inconsistency``, ``_find_parent``, ``shrinking_ball_radius``,
``update_obstacles``, ``_propagate_descendants``, ``_verify_orphan``, ``_remove_obstacle``,
``_add_new_obstacle``, ``_verify_queue``, ``_update_lmc``, ``_make_parent_of``).

Choices where the algorithm leaves room (see ``shared/reference/RRTX.md``)
--------------------------------------------------------------------------
Neighbour bookkeeping (I7).
    Straight edges and obstacles are symmetric, so pi(v, u) is free iff pi(u, v) is.  When v
    is inserted with the free near set U_v (Algorithm 2), ``N0+(v) = N0-(v) = U_v`` (stored
    once, never changed) and v is appended to the running lists ``Nr+(u)`` and ``Nr-(u)`` of
    every u in U_v.  The in-lists are kept as the exact *mirror* of the out-lists:
    ``u in N-(v)  <=>  v in N+(u)`` at all times.  Culling u from ``Nr+(v)`` (Algorithm 3)
    therefore also removes v from u's in-list, which for the pairing of Algorithm 2 lives in
    ``N0-(u)`` (the literal Algorithm 3 line 3 removes it from ``Nr-(u)``, where it is not);
    this is recorded in ``_culled_in[u]``.  Storage: ``_n0[v]`` (fixed array), ``_nr[v]`` (the
    newer nodes w with v in N0(w), append-only: Nr-(v) and Nr+(v) before culls) and the culled
    sets ``_culled_out[v]`` (removed from Nr+(v)) and ``_culled_in[v]`` (its mirror).  The mirror makes rewireNeighbors never give a
    node a parent that is not one of its out-neighbours, so the tree is a subgraph of the
    exported graph and g equals a Dijkstra distance on it exactly (I3, I4).
Batch repair of the orphaned region (``batch_repair = True``, the default).
    After addNewObstacle, ``propagateDescendants`` collects V^c_T (all descendants of the
    nodes whose parent edge was cut) and re-attaches it in one Dijkstra search
    (``scipy.sparse.csgraph.dijkstra``) over the orphans' out-edges, seeded with the lmc of the
    surviving boundary nodes; see :meth:`RRTX._repair_orphans` for why this is the queue-based
    repair's fixed point (epsilon = 0) and keeps every epsilon-invariant (epsilon > 0).  The
    paper's queue-based route stays available with ``batch_repair = False`` and is tested.
    The search reads the graph from a flat *pair store*: pair k is the undirected edge
    ``{a, b}`` with ``b in N0(a)`` (a newer), N0(a) being the contiguous pairs
    ``_off[a] .. _off[a] + |N0(a)|``, with flags ``_pblk`` (blocked) and ``_pcull`` (a culled
    from Nr+(b)) mirroring the sets; ``invariant_report`` checks the mirror.
Culling length.
    ``cullNeighbors`` compares the *geometric* edge length with r, not the current d_pi
    (which is infinite while blocked).  Otte's code culls blocked edges; we keep them so that
    removing an obstacle restores exactly the graph it found (the add/remove round trip).
lmc in updateLMC.
    Not reset before the loop (Otte's ``recalculateLMCMineVTwo``): lmc(v) only ever holds the
    cost through its current parent or infinity, because every rise of a parent's lmc comes
    from ``propagateDescendants``, which sets the whole subtree to infinity.
New nodes.
    After ``rewireNeighbors(v)`` of a new node, ``g(v) <- lmc(v)``: this is what
    ``reduceInconsistency`` would do on popping v (line 5), and without it g(v) would stay
    infinite, as nothing puts a fresh node on the queue.
Parent search.
    ``V_near = near(v, r) U {nearest(v)}``; the nearest is at most delta away after
    saturation (Otte: ``if U is empty, U <- {v_nearest}``), so no edge is longer than delta.
    The radius test of Algorithm 6 is not applied to the nearest node.
Start and robot.
    The start is node 1, inserted at construction like a sample whose only older node is the
    goal: when the goal is within r of it (r = delta then) and the segment is free, the start
    joins the tree through the goal at once (a start on the goal costs 0, one within delta
    costs the direct segment).  Otherwise it is a node with g = lmc = infinity and no edges,
    treated as a member of ``near(v, r)`` of every later sample v within r of it, so the first
    such sample with a free edge makes itself the start's parent through rewireNeighbors, and
    from then on the start is an ordinary indexed node.  ``v_bot`` is the node the robot
    drives to.  The robot's *current edge* runs from its position to ``v_bot``; when the robot
    leaves ``v_bot`` it heads to ``p+(v_bot)``.  If that edge is cut by a new obstacle (or
    v_bot loses its path), the robot is re-targeted to the node u within delta minimising
    ``|x_bot - u| + lmc(u)`` over free segments.
Radius.
    ``r = min(delta, gamma * (log(1 + n) / n) ** (1/2))`` with n = |V| (Otte's code) and, by
    default, ``gamma = 1.1 * (2 (1 + 1/d) mu(X) / zeta_d) ** (1/d)`` (the RRT* bound of
    Karaman & Frazzoli with OMPL's rewire factor 1.1); for [-50, 50]^2 this is 107.5, close to
    Otte's 100.
Keys.
    ``key(v) = (min(g, lmc), g)`` compared lexicographically; a queued node's key is refreshed
    whenever its g or lmc changes, so the heap is ordered by current keys (I9).

References
----------
M. Otte and E. Frazzoli, "RRT^X: Asymptotically optimal single-query sampling-based motion
planning with quick replanning", IJRR 35(7), 2016.  The paper's Algorithm 2 and Section V-A.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from rrtqx.errors import DimensionError, ParameterError
from rrtqx.planning.geometry import ObstacleSet
from rrtqx.planning.neighbors import NeighborIndex
from rrtqx.planning.queue import IndexedHeap
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["RRTX", "bounds_scale_problem"]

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


class RRTX:
    """The RRT^X planner in a bounded planar workspace with disc and convex-polygon obstacles.

    Parameters
    ----------
    bounds : array_like, shape (2, 2)
        ``[[xmin, xmax], [ymin, ymax]]``.
    goal_xy : array_like, shape (2,)
        The goal, root of the tree (node id 0).
    start_xy : array_like, shape (2,), optional
        The robot's start (node id 1).  Without it there is no robot and every
        ``reduce_inconsistency`` drains the queue.
    delta : float, optional
        Saturation distance; default ``min(xmax - xmin, ymax - ymin) / 20`` (5 for the
        [-50, 50]^2 forest, Otte's value).
    epsilon : float
        Consistency threshold (the paper's experiments use 0.5 or 1.0; 0 gives exact
        consistency).
    ball_constant : float, optional
        gamma of the shrinking radius; default as in the module docstring.
    rng : numpy.random.Generator, optional
        Source of the samples (default ``np.random.default_rng(0)``).
    obstacles : iterable of Circle or ConvexPolygon
        Initial obstacles.
    block_size : int
        Number of samples drawn and near-queried together.

    Raises
    ------
    ParameterError
        Bad bounds, delta, epsilon or ball constant; goal or start outside the bounds or in an
        obstacle.
    DimensionError
        Points that are not 2-vectors.

    References
    ----------
    The paper's Algorithm 2 (RRTX) and Otte & Frazzoli (2016), Algorithms 1-14.
    """

    def __init__(self, bounds, goal_xy, start_xy=None, *, delta: float | None = None, epsilon: float = 0.5,
                 ball_constant: float | None = None, rng: np.random.Generator | None = None,
                 obstacles: Iterable = (), block_size: int = 256):
        b = np.asarray(bounds, dtype=float)
        if b.shape != (2, 2) or not np.all(np.isfinite(b)) or not np.all(b[:, 1] > b[:, 0]):
            raise ParameterError(f"bounds: expected [[xmin, xmax], [ymin, ymax]] with min < max; found {bounds!r}")
        self.bounds = b
        problem = bounds_scale_problem(b)
        if problem:
            raise ParameterError(f"bounds: {problem}")
        ext = b[:, 1] - b[:, 0]
        mu = float(ext.prod())
        self.delta = float(delta) if delta is not None else float(ext.min()) / 20.0
        if not (self.delta > 0 and math.isfinite(self.delta)):
            raise ParameterError(f"delta: expected > 0; found {delta!r}")
        self.epsilon = float(epsilon)
        if not (self.epsilon >= 0 and math.isfinite(self.epsilon)):
            raise ParameterError(f"epsilon: expected >= 0; found {epsilon!r}")
        d = 2
        if ball_constant is None:
            ball_constant = 1.1 * (2.0 * (1.0 + 1.0 / d) * mu / math.pi) ** (1.0 / d)
        self.ball_constant = float(ball_constant)
        if not (self.ball_constant > 0 and math.isfinite(self.ball_constant)):
            raise ParameterError(f"ball_constant: expected > 0; found {ball_constant!r}")
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._block = int(block_size)
        self.obstacles = ObstacleSet(obstacles, bounds=b, reach=self.delta)

        cap = 1024
        self._X = np.zeros((cap, 2))
        self._g = np.full(cap, INF)
        self._lmc = np.full(cap, INF)
        self._parent = np.full(cap, -1, dtype=np.intp)
        self._nr_max = np.zeros(cap)  # longest running out-edge not yet culled (cull is skipped below r)
        self._children: list[set] = []
        self._n0: list[np.ndarray] = []
        self._nr: list[list] = []          # newer w with v in N0(w): Nr-(v), and Nr+(v) before culls
        self._nr_pid: list[list] = []      # the pair ids of the edges {w, v} of _nr[v], in the same order
        self._culled_out: list[set] = []   # w in _nr[v] culled from Nr+(v)
        self._culled_in: list[set] = []    # u in N0(v) with v culled from Nr+(u)
        self._blocked: list[set] = []
        self._n_blocked = 0
        # flat pair store: pair k is the undirected edge {a, b}, b in N0(a), a newer than b;
        # N0(a) occupies pairs _off[a] .. _off[a] + len(N0(a)).
        pcap = 8 * cap
        self._pa = np.zeros(pcap, dtype=np.intp)
        self._pb = np.zeros(pcap, dtype=np.intp)
        self._pblk = np.zeros(pcap, dtype=bool)   # blocked (mirror of _blocked)
        self._pcull = np.zeros(pcap, dtype=bool)  # a culled from Nr+(b) (mirror of _culled_out[b])
        self._npairs = 0
        self._off = np.zeros(cap, dtype=np.intp)
        self._n0len = np.zeros(cap, dtype=np.intp)
        self.batch_repair = True
        self.n = 0
        self._index = NeighborIndex(self._X, leaf_size=128)
        self._Q = IndexedHeap()
        self._orphans: list[int] = []
        self._orphan_set: set[int] = set()
        self.samples = 0
        self._r = self.delta
        self._blk_pts = np.zeros((0, 2))
        self._blk_j = 0

        gx, gy = self._check_point(goal_xy, "goal")
        v = self._new_node(gx, gy)
        self._g[v] = 0.0
        self._lmc[v] = 0.0
        self._index.add(v)
        self._start = None
        self._start_indexed = True
        self._bot = None
        self._robot = None
        self._at_node = True
        self._bot_edge_valid = True
        if start_xy is not None:
            sx, sy = self._check_point(start_xy, "start")
            self._robot = np.array([sx, sy])
            dg = math.hypot(sx - gx, sy - gy)
            # the goal is the one node older than the start: offer it now (Algorithm 2 for the start)
            s = self._extend(sx, sy, np.array([GOAL], dtype=np.intp), np.array([dg])) \
                if dg <= self.shrinking_ball_radius() else -1
            if s < 0:
                s = self._new_node(sx, sy)
                self._start_indexed = False
            self._start = s
            self._bot = s

    # ================================================================== basics
    def _check_point(self, xy, name):
        p = np.asarray(xy, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise DimensionError(f"{name}: expected a finite point [x, y]; found {xy!r}")
        if not self.in_bounds(p):
            raise ParameterError(f"{name} {p.tolist()} is outside the bounds {self.bounds.tolist()}")
        if not self.obstacles.point_free(float(p[0]), float(p[1])):
            raise ParameterError(f"{name} {p.tolist()} lies inside an obstacle")
        return float(p[0]), float(p[1])

    def in_bounds(self, xy) -> bool:
        """True if the point lies in the closed workspace box."""
        b = self.bounds
        return bool(b[0, 0] <= xy[0] <= b[0, 1] and b[1, 0] <= xy[1] <= b[1, 1])

    def _new_node(self, x: float, y: float) -> int:
        v = self.n
        if v >= len(self._X):
            cap = 2 * len(self._X)
            X = np.zeros((cap, 2)); X[:v] = self._X[:v]; self._X = X
            g = np.full(cap, INF); g[:v] = self._g[:v]; self._g = g
            l = np.full(cap, INF); l[:v] = self._lmc[:v]; self._lmc = l
            p = np.full(cap, -1, dtype=np.intp); p[:v] = self._parent[:v]; self._parent = p
            m = np.zeros(cap); m[:v] = self._nr_max[:v]; self._nr_max = m
            o = np.zeros(cap, dtype=np.intp); o[:v] = self._off[:v]; self._off = o
            o = np.zeros(cap, dtype=np.intp); o[:v] = self._n0len[:v]; self._n0len = o
            self._index.set_coords(self._X)
        self._X[v, 0] = x
        self._X[v, 1] = y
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
        """Algorithm 7: ``r = min(delta, gamma (log(1 + n) / n)^(1/2))``, n = |V|.

        Returns
        -------
        float
        """
        n = self.n
        r = self.ball_constant * math.sqrt(math.log(1.0 + n) / n) if n > 0 else INF
        self._r = r if r < self.delta else self.delta
        return self._r

    # ================================================================== neighbour lists
    def _dist_to(self, v: int, ids: np.ndarray) -> np.ndarray:
        P = self._X[ids]
        x, y = self._X[v]
        dx = P[:, 0] - x
        dy = P[:, 1] - y
        d = np.sqrt(dx * dx + dy * dy)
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
        return float(math.hypot(*(self._X[v] - self._X[u])))

    # ================================================================== Algorithm 3
    def _cull_neighbors(self, v: int) -> None:
        """Algorithm 3: drop u from Nr+(v) when its length exceeds r (never the parent)."""
        r = self._r * (1.0 + 1e-9)  # saturated edges have length delta up to rounding
        if self._nr_max[v] <= r:
            return  # no running out-edge is longer than r
        nr = self._nr[v]
        ids = np.array(nr, dtype=np.intp)
        P = self._X[ids]
        x, y = self._X[v]
        dx = P[:, 0] - x
        dy = P[:, 1] - y
        d2 = dx * dx + dy * dy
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
            do = math.hypot(X[v, 0] - X[old, 0], X[v, 1] - X[old, 1])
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
    def _extend(self, x: float, y: float, ids: np.ndarray, d: np.ndarray) -> int:
        """Algorithms 2 and 6: findParent over the free near set, insert, record neighbours.

        Returns the new node id, or -1 when no parent was found.
        """
        if len(ids):
            free = self.obstacles.free_from(x, y, self._X[ids], float(d.max()))
            if not free.all():
                ids = ids[free]
                d = d[free]
        s = self._start
        if not self._start_indexed:
            sx, sy = self._X[s]
            ds = math.hypot(sx - x, sy - y)
            if ds <= self._r and self.obstacles.free_from(x, y, self._X[s:s + 1], self.delta)[0]:
                ids = np.append(ids, s)
                d = np.append(d, ds)
        if not len(ids):
            return -1
        cand = d + self._lmc[ids]
        k = int(np.argmin(cand))
        if cand[k] == INF:
            return -1
        v = self._new_node(x, y)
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
        return _unique_ids(np.concatenate([own, np.array(newer, dtype=np.intp)]), self._npairs)

    # ================================================================== Algorithm 1/2 main loop
    def _next_sample(self) -> tuple[int, float, float]:
        if self._blk_j >= len(self._blk_pts):
            self._index.flush()
            b = self.bounds
            self._blk_pts = self.rng.uniform(b[:, 0], b[:, 1], size=(self._block, 2))
            self._blk_j = 0
            self._index.prefetch(self._blk_pts, self._r)
        j = self._blk_j
        self._blk_j += 1
        return j, float(self._blk_pts[j, 0]), float(self._blk_pts[j, 1])

    def step(self) -> int:
        """One iteration of Algorithm 2 (lines 4 and 11-21): sample, saturate, extend, rewire.

        Returns
        -------
        int
            The new node id, or -1 when the sample was rejected.
        """
        r = self.shrinking_ball_radius()
        j, x, y = self._next_sample()
        self.samples += 1
        if r > self._pf_r():
            ids, d = self._index.near(x, y, r)
        else:
            ids, d = self._index.near_prefetched(j, x, y, r)
        if not len(ids):
            nn, dn = self._index.nearest(x, y)
            px, py = self._X[nn]
            if dn > self.delta:
                s = self.delta / dn
                x = px + (x - px) * s
                y = py + (y - py) * s
                dn = self.delta
            ids, d = self._index.near(x, y, r)
            if not len(ids) or nn not in set(ids.tolist()):
                ids = np.append(ids, nn)
                d = np.append(d, math.hypot(px - x, py - y))
        if not self.obstacles.point_free(x, y):
            return -1
        v = self._extend(x, y, ids, d)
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

    # ================================================================== obstacles
    def _edges_near(self, obstacles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Graph edges ``{a, b}`` (as pairs: a newer than b, and the pair id) with an end point
        close enough to hit one of ``obstacles``."""
        half = 0.5 * self.delta
        parts = []
        for o in obstacles:
            c, R = o.bounding_circle
            ids, _ = self._index.near(float(c[0]), float(c[1]), R + half + 1e-9)
            parts.append(ids)
        nodes = _unique_ids(np.concatenate(parts), self.n) if parts else np.zeros(0, dtype=np.intp)
        pid = self._pairs_of(nodes)
        return self._pa[pid], self._pb[pid], pid

    def _block_edge(self, a: int, b: int, k: int) -> None:
        if b not in self._blocked[a]:
            self._blocked[a].add(b)
            self._blocked[b].add(a)
            self._pblk[k] = True
            self._n_blocked += 1

    def _unblock_edge(self, a: int, b: int, k: int) -> None:
        if b in self._blocked[a]:
            self._blocked[a].discard(b)
            self._blocked[b].discard(a)
            self._pblk[k] = False
            self._n_blocked -= 1

    def _verify_orphan(self, v: int) -> None:
        """Algorithm 10: take v off Q and put it in the orphan set V^c_T."""
        self._Q.remove(v)
        if v not in self._orphan_set:
            self._orphan_set.add(v)
            self._orphans.append(v)

    def _add_new_obstacle(self, obs, in_set: bool = False) -> None:
        """Algorithm 12: block the edges that meet ``obs``; orphan nodes whose parent edge is cut."""
        if not in_set:
            self.obstacles.add(obs)
        a, b, pid = self._edges_near([obs])
        if len(a):
            hit = obs.segments_hit(self._X[a], self._X[b])
            a, b, pid = a[hit], b[hit], pid[hit]
            new = ~self._pblk[pid]
            for u, w, k in zip(a[new].tolist(), b[new].tolist(), pid[new].tolist()):
                self._block_edge(u, w, k)
            parent = self._parent
            for u in a[parent[a] == b].tolist():
                self._verify_orphan(u)
            for w in b[parent[b] == a].tolist():
                self._verify_orphan(w)
        if self._robot is not None and not self._at_node:
            if obs.segments_hit(self._robot, self._X[self._bot])[0]:
                self._bot_edge_valid = False

    def _remove_obstacle(self, obs_id: str, replacement=None) -> None:
        """Algorithm 11: restore the edges that only ``obs`` blocked; update their end points.

        With ``replacement`` the obstacle is swapped for the new shape first, so an edge is
        restored only if neither the new shape nor any other obstacle blocks it.
        """
        obs = self.obstacles.remove(obs_id)
        if replacement is not None:
            self.obstacles.add(replacement)
        if not self._n_blocked:
            return
        a, b, pid = self._edges_near([obs])
        if not len(a):
            return
        m = self._pblk[pid]
        a, b, pid = a[m], b[m], pid[m]
        if not len(a):
            return
        hit_o = obs.segments_hit(self._X[a], self._X[b])
        a, b, pid = a[hit_o], b[hit_o], pid[hit_o]
        still = self.obstacles.segments_hit(self._X[a], self._X[b])
        for u, w, k in zip(a[~still].tolist(), b[~still].tolist(), pid[~still].tolist()):
            self._unblock_edge(u, w, k)
        touched = _unique_ids(np.concatenate([a[~still], b[~still]]), self.n)
        for v in touched.tolist():
            self._update_lmc(v)
            if self._lmc[v] != self._g[v]:
                self._verify_queue(v)
            else:
                self._touch(v)

    def _propagate_descendants(self) -> None:
        """Algorithm 9: orphan every descendant of an orphan; re-queue their out-neighbours.

        With ``batch_repair`` (the default) the orphaned region is closed over descendants by
        pointer doubling on the parent array and then re-attached in one batch, see
        :meth:`_repair_orphans`; otherwise as in the paper (the queue does the repair).
        """
        if self.batch_repair:
            if self._orphans:
                self._repair_orphans()
            return
        orphans = self._orphans
        oset = self._orphan_set
        k = 0
        while k < len(orphans):
            v = orphans[k]
            k += 1
            for c in self._children[v]:
                if c not in oset:
                    oset.add(c)
                    orphans.append(c)
                    self._Q.remove(c)
        g = self._g
        boundary: set[int] = set()
        for v in orphans:
            boundary.update(self.out_neighbors(v).tolist())
            p = int(self._parent[v])
            if p >= 0:
                boundary.add(p)
        boundary -= oset
        for u in sorted(boundary):
            g[u] = INF
            self._verify_queue(u)
        X = self._X
        for v in orphans:
            g[v] = INF
            self._lmc[v] = INF
            p = int(self._parent[v])
            if p >= 0:
                self._children[p].discard(v)
                # the old parent edge was exempt from culling: the cull bound must cover it again
                do = math.hypot(X[v, 0] - X[p, 0], X[v, 1] - X[p, 1])
                if do > self._nr_max[v]:
                    self._nr_max[v] = do
            self._parent[v] = -1
        orphans.clear()
        oset.clear()

    def _repair_orphans(self) -> None:
        """Algorithm 9 and the repair of the orphaned region V^c_T in one batch.

        1. V^c_T <- all descendants of the orphans (pointer doubling on ``p+``); orphans leave Q.
        2. Every orphan's g, lmc <- infinity and p+ <- none (lines 4-7 of Algorithm 9).
        3. The queue-based repair that follows in the paper (the boundary nodes
           ``(N+(v) U {p+(v)})`` minus V^c_T get g = infinity and are queued; each pop rewires its
           in-neighbours, and so on through V^c_T in key order) is a Dijkstra search over the
           orphans seeded with the boundary nodes' lmc.  It is run as one
           ``scipy.sparse.csgraph.dijkstra`` on the subgraph of the orphans' out-edges
           ``v -> u`` (u in N+(v), current d_pi), plus one super source joined to each boundary
           node u by an edge of weight lmc(u).  Each reached orphan v gets
           ``lmc(v) = min_{u in N+(v)} d_pi(v, u) + lmc(u)`` with the minimiser as p+(v) and
           ``g(v) = lmc(v)`` (what popping it would set), so it is consistent; the boundary nodes
           are left as they were (re-queueing them only re-offers their unchanged lmc).  With
           epsilon = 0 this is the fixed point the queue reaches (up to ties); with epsilon > 0
           every orphan is exactly consistent, and every other node is untouched.
        4. An orphan that was in Q (a decrease of its lmc not yet passed on to its in-neighbours)
           is put back on Q with g = infinity, so its pop rewires its in-neighbours as the
           queue-based repair would.
        5. The nodes the queue-based repair would pop, the boundary nodes with a finite lmc and
           the re-attached orphans, are culled (Algorithm 3) as their pops would cull them, so
           that at epsilon = 0 with the queue drained both repairs leave the same graph, tree and
           cull sets (tested over churn sequences).
        """
        n = self.n
        par = self._parent[:n]
        # 1. descendants: breadth first over the children sets (the cost is the size of V^c_T)
        children = self._children
        orphans = [v for v in self._orphans if v != GOAL]
        seen = set(orphans)
        k = 0
        while k < len(orphans):
            for c in children[orphans[k]]:
                if c not in seen:
                    seen.add(c)
                    orphans.append(c)
            k += 1
        O = np.array(sorted(orphans), dtype=np.intp)
        om = self._orphan_mask(O)
        Q = self._Q
        requeue = []
        for v in O.tolist():
            if v in Q:
                Q.remove(v)
                requeue.append(v)
        X = self._X
        g, lmc = self._g, self._lmc
        # old parent edges: the cull bound must cover them again (see _make_parent_of)
        op = par[O]
        has = op >= 0
        Oh, oph = O[has], op[has]
        dx = X[Oh, 0] - X[oph, 0]
        dy = X[Oh, 1] - X[oph, 1]
        self._nr_max[Oh] = np.maximum(self._nr_max[Oh], np.sqrt(dx * dx + dy * dy))
        for v, p in zip(Oh.tolist(), oph.tolist()):
            if not om[p]:
                children[p].discard(v)
        for v in O.tolist():
            children[v] = set()
        # 2.
        g[O] = INF
        lmc[O] = INF
        par[O] = -1
        # 3. the orphans' out-edges with their current costs
        pid = self._pairs_of(O)
        a, b = self._pa[pid], self._pb[pid]
        # the nodes the queue would pop (and cull): the boundary with a finite lmc, found before
        # the blocked edges are dropped (N+(v) counts them), and the old parents
        out = np.concatenate([b[om[a]], a[om[b] & ~self._pcull[pid]], oph])
        popped = out[~om[out] & (lmc[out] < INF)]
        keep = ~self._pblk[pid]
        pid, a, b = pid[keep], a[keep], b[keep]
        m1 = om[a]                                # b in N0+(a)
        m2 = om[b] & ~self._pcull[pid]            # a in Nr+(b)
        frm = np.concatenate([a[m1], b[m2]])      # orphan v
        to = np.concatenate([b[m1], a[m2]])       # u in N+(v)
        ok = om[to] | (lmc[to] < INF)
        frm, to = frm[ok], to[ok]
        dx = X[to, 0] - X[frm, 0]
        dy = X[to, 1] - X[frm, 1]
        w = np.sqrt(dx * dx + dy * dy)
        bnd = _unique_ids(to[~om[to]], n)
        K, B = len(O), len(bnd)
        if B:
            loc = np.empty(n, dtype=np.intp)
            loc[O] = np.arange(K)
            loc[bnd] = np.arange(K, K + B)
            S = K + B
            rows = np.concatenate([loc[to], np.full(B, S, dtype=np.intp)])
            cols = np.concatenate([loc[frm], np.arange(K, K + B)])
            data = np.concatenate([w, lmc[bnd]])
            G = csr_matrix((data, (rows, cols)), shape=(S + 1, S + 1))
            dist, pred = dijkstra(G, directed=True, indices=S, return_predecessors=True)
            dist = dist[:K]
            pred = pred[:K]
            reach = _nz(pred >= 0)
            glob = np.concatenate([O, bnd])
            v_r = O[reach]
            p_r = glob[pred[reach]]
            lmc[v_r] = dist[reach]
            g[v_r] = dist[reach]
            par[v_r] = p_r
            for v, p in zip(v_r.tolist(), p_r.tolist()):
                children[p].add(v)
            popped = np.concatenate([popped, v_r])
        # every node the queue-based repair pops is culled there (Algorithms 5, 14): so here
        for v in _unique_ids(popped, n).tolist():
            self._cull_neighbors(v)
        # 4.
        for v in requeue:
            if lmc[v] < INF:
                g[v] = INF
                Q.push(v, self._key(v))
        self._orphans.clear()
        self._orphan_set.clear()
        om[O] = False  # the mask is kept all-False between repairs

    def _orphan_mask(self, O: np.ndarray) -> np.ndarray:
        """A boolean mask over the nodes, True on ``O`` (a reused buffer: no O(n) allocation per event)."""
        m = getattr(self, "_om_buf", None)
        if m is None or len(m) < self.n:
            m = self._om_buf = np.zeros(max(self.n, 2 * len(m) if m is not None else 1024), dtype=bool)
        m[O] = True
        return m

    def update_obstacles(self, add: Iterable = (), remove: Iterable = (), replace: Iterable = ()) -> None:
        """Algorithm 8: apply vanished obstacles, then appeared ones, and repair the tree.

        Parameters
        ----------
        add : iterable of Circle or ConvexPolygon
            Obstacles that appeared.
        remove : iterable of str
            Ids of obstacles that vanished.
        replace : iterable of Circle or ConvexPolygon
            New shapes for existing ids (for example the augmentation (8) when
            ``D_rob^kin`` grows).  Only edges near the old or the new shape are rechecked:
            edges the new shape no longer blocks are restored as in removeObstacle, edges it
            newly blocks are cut as in addNewObstacle.

        Raises
        ------
        ParameterError
            Removing or replacing an unknown id, adding a duplicate id.
        """
        add = list(add)
        remove = list(remove)
        replace = list(replace)
        for oid in remove:
            if oid not in self.obstacles:
                raise ParameterError(f"remove: unknown obstacle id {oid!r}")
        for o in replace:
            if o.id not in self.obstacles:
                raise ParameterError(f"replace: unknown obstacle id {o.id!r}")
        for o in add:
            if o.id in self.obstacles and o.id not in remove:
                raise ParameterError(f"add: duplicate obstacle id {o.id!r}")
        if remove or replace:
            for oid in remove:
                self._remove_obstacle(oid)
            for o in replace:
                self._remove_obstacle(o.id, replacement=o)
            self.reduce_inconsistency()
        if add or replace:
            self._bot_edge_valid = True
            for o in add:
                self._add_new_obstacle(o)
            for o in replace:
                self._add_new_obstacle(o, in_set=True)
            self._propagate_descendants()
            if self._bot is not None:
                self._verify_queue(self._bot)
            self.reduce_inconsistency()
            if self._robot is not None and not self._bot_edge_valid:
                self._retarget()

    def add_obstacle(self, obs) -> None:
        """Add one obstacle (through :meth:`update_obstacles`)."""
        self.update_obstacles(add=[obs])

    def remove_obstacle(self, obs_id: str) -> None:
        """Remove one obstacle by id (through :meth:`update_obstacles`)."""
        self.update_obstacles(remove=[obs_id])

    def replace_obstacle(self, obs_id: str, new_obs) -> None:
        """Replace obstacle ``obs_id`` by ``new_obs`` (which must carry the same id)."""
        if new_obs.id != obs_id:
            raise ParameterError(f"replace_obstacle: new obstacle id {new_obs.id!r} != {obs_id!r}")
        self.update_obstacles(replace=[new_obs])

    # ================================================================== robot
    def update_robot(self, xy) -> None:
        """Move the robot to ``xy`` (the measured position) and repair its target.

        When the robot leaves the node ``v_bot`` it was at, it heads to ``p+(v_bot)``, which
        becomes ``v_bot``.  If the robot's current edge (position -> v_bot) is blocked or
        v_bot has no path, the robot is re-targeted (see the module docstring).

        Parameters
        ----------
        xy : array_like, shape (2,)

        Raises
        ------
        ParameterError
            Without a start (no robot), or a position outside the bounds.
        """
        if self._robot is None:
            raise ParameterError("update_robot: the planner was built without a start (no robot)")
        p = np.asarray(xy, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise DimensionError(f"update_robot: expected a finite point [x, y]; found {xy!r}")
        tol = 1e-9 * (1.0 + float(np.abs(self.bounds).max()))
        b = self._bot
        if self._at_node and math.hypot(*(p - self._X[b])) > tol and self._parent[b] >= 0:
            self._bot = int(self._parent[b])
        self._robot = p
        self._at_node = math.hypot(*(p - self._X[self._bot])) <= tol
        bad = self._lmc[self._bot] == INF
        if not self._at_node and not bad:
            bad = bool(self.obstacles.segments_hit(p, self._X[self._bot])[0])
        if bad:
            self._retarget()
        else:
            self.reduce_inconsistency()

    def _retarget(self) -> None:
        """Point v_bot at the free-reachable node within delta minimising |x_bot - u| + lmc(u)."""
        tol = 1e-9 * (1.0 + float(np.abs(self.bounds).max()))
        for _ in range(4):
            self.reduce_inconsistency()
            x, y = float(self._robot[0]), float(self._robot[1])
            ids, d = self._index.near(x, y, self.delta)
            b = self._bot
            if b not in set(ids.tolist()):
                ids = np.append(ids, b)
                d = np.append(d, math.hypot(*(self._robot - self._X[b])))
            cost = d + self._lmc[ids]
            ok = np.isfinite(cost)
            if ok.any():
                free = ~self.obstacles.segments_hit(np.broadcast_to(self._robot, (len(ids), 2)), self._X[ids])
                cost[~free] = INF
            k = int(np.argmin(cost))
            if cost[k] == INF:
                return
            nb = int(ids[k])
            changed = nb != self._bot
            self._bot = nb
            self._at_node = bool(d[k] <= tol)
            self.reduce_inconsistency()
            if not changed:
                return

    # ================================================================== results
    def path(self) -> np.ndarray | None:
        """The current path from the robot to the goal, shape (k, 2), or None.

        Follows parents from v_bot; the first point is the robot's position.
        """
        if self._bot is None:
            return None
        b = self._bot
        if self._lmc[b] == INF:
            return None
        pts = [self._robot.copy()]
        if not self._at_node:
            pts.append(self._X[b].copy())
        v = b
        for _ in range(self.n + 1):
            p = self._parent[v]
            if p < 0:
                break
            pts.append(self._X[p].copy())
            v = int(p)
        if v != GOAL:
            return None
        return np.array(pts)

    def path_cost(self) -> float | None:
        """Length of :meth:`path` (None when there is no path)."""
        p = self.path()
        if p is None:
            return None
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    def cost_to_go(self) -> float:
        """``|x_bot - v_bot| + g(v_bot)`` (infinity without a path)."""
        if self._bot is None:
            return INF
        return float(math.hypot(*(self._robot - self._X[self._bot])) + self._g[self._bot])

    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All directed out-neighbour edges v -> u of N+(v) with their current costs.

        Returns
        -------
        src, dst : ndarray of int
        cost : ndarray of float (infinity when blocked)
        """
        S, D, C = [], [], []
        for v in range(self.n):
            ids = self.out_neighbors(v)
            if len(ids):
                S.append(np.full(len(ids), v, dtype=np.intp))
                D.append(ids)
                C.append(self._dist_to(v, ids))
        if not S:
            z = np.zeros(0, dtype=np.intp)
            return z, z, np.zeros(0)
        return np.concatenate(S), np.concatenate(D), np.concatenate(C)

    def export_graph(self) -> dict:
        """The planner's graph in the issue's JSON shape (inf -> None via rrtqx.io).

        Returns
        -------
        dict
            ``{"goal", "epsilon", "nodes": [{"id", "xy", "g", "lmc", "parent"}],
            "edges": [{"from", "to", "cost"}], "obstacles": [...]}``.
        """
        nodes = []
        for v in range(self.n):
            g = float(self._g[v]); l = float(self._lmc[v]); p = int(self._parent[v])
            nodes.append({"id": v, "xy": [float(self._X[v, 0]), float(self._X[v, 1])],
                          "g": g if g < INF else None, "lmc": l if l < INF else None,
                          "parent": p if p >= 0 else None})
        s, d, c = self.edges()
        edges = [{"from": int(a), "to": int(b), "cost": (float(w) if w < INF else None)}
                 for a, b, w in zip(s.tolist(), d.tolist(), c.tolist())]
        return {"goal": GOAL, "epsilon": self.epsilon, "nodes": nodes, "edges": edges,
                "obstacles": [o.to_json() for o in self.obstacles]}

    # ================================================================== audit
    def invariant_report(self, *, check_edges: bool = True, tol: float = 1e-9) -> list[str]:
        """Check the invariants I1-I9 of ``shared/reference/RRTX.md``; return violations.

        Parameters
        ----------
        check_edges : bool
            Also check exactly that every finite-cost edge and every tree edge is
            collision-free and every blocked edge meets an obstacle (O(|E|)).
        tol : float
            Relative float tolerance.

        Returns
        -------
        list of str
            One message per violation; empty when everything holds.
        """
        errs: list[str] = []
        n = self.n
        g, lmc, par = self._g[:n], self._lmc[:n], self._parent[:n]
        eps = self.epsilon
        inQ = set(self._Q.items())

        def close(a, b):
            return a == b or abs(a - b) <= tol * (1.0 + abs(a) + abs(b))

        if g[GOAL] != 0.0 or lmc[GOAL] != 0.0 or par[GOAL] != -1:
            errs.append("goal: g, lmc must be 0 and the goal has no parent")
        # I9 heap
        errs += self._Q.check(self._key)
        if self._orphans or self._orphan_set:
            errs.append("orphan set is not empty outside updateObstacles")
        out = [set(self.out_neighbors(v).tolist()) for v in range(n)]
        inn = [self.in_neighbors(v).tolist() for v in range(n)]
        for v in range(n):
            # I1 / epsilon-consistency
            if v not in inQ:
                if eps == 0.0:
                    if not close(g[v], lmc[v]):
                        errs.append(f"I1: node {v} not in Q but g={g[v]} != lmc={lmc[v]}")
                elif g[v] > lmc[v] + eps * (1 + tol):
                    errs.append(f"eps: node {v} not in Q but g-lmc={g[v] - lmc[v]} > eps={eps}")
            # I7 mirror
            if len(inn[v]) != len(set(inn[v])):
                errs.append(f"I7: in-list of {v} has duplicates")
            for u in inn[v]:
                if v not in out[u]:
                    errs.append(f"I7: {u} in N-({v}) but {v} not in N+({u})")
            for u in out[v]:
                if u == v:
                    errs.append(f"I7: self loop at {v}")
            p = int(par[v])
            # I4
            if lmc[v] < INF and v != GOAL:
                if p < 0:
                    errs.append(f"I4: node {v} has finite lmc but no parent")
                else:
                    if p not in out[v]:
                        errs.append(f"I4: parent {p} of {v} not in N+({v})")
                    dp = self.edge_cost(v, p)
                    if dp == INF:
                        errs.append(f"I4: parent edge {v}->{p} is blocked")
                    elif eps == 0.0 and v not in inQ and p not in inQ:
                        if not close(lmc[v], dp + lmc[p]):
                            errs.append(f"I4: lmc({v})={lmc[v]} != d+lmc(parent)={dp + lmc[p]}")
                    elif lmc[v] + tol * (1 + lmc[v]) < dp + lmc[p]:
                        errs.append(f"I4: lmc({v})={lmc[v]} < d+lmc(parent)={dp + lmc[p]}")
            if lmc[v] == INF and p >= 0:
                errs.append(f"I5: node {v} has infinite lmc but a parent {p}")
            # I6
            for c in self._children[v]:
                if par[c] != v:
                    errs.append(f"I6: {c} in children({v}) but parent is {par[c]}")
            if p >= 0 and v not in self._children[p]:
                errs.append(f"I6: parent of {v} is {p} but {v} not in children({p})")
            # I2 (epsilon = 0, drained)
            if eps == 0.0 and not inQ and v != GOAL:
                ids = np.fromiter(out[v], dtype=np.intp, count=len(out[v]))
                best = float(np.min(self._dist_to(v, ids) + lmc[ids])) if len(ids) else INF
                if not close(best, lmc[v]):
                    errs.append(f"I2: lmc({v})={lmc[v]} != min over N+ = {best}")
        # I5 forest
        for v in range(n):
            u, steps = v, 0
            while par[u] >= 0 and steps <= n:
                u = int(par[u]); steps += 1
            if steps > n:
                errs.append(f"I5: cycle through node {v}")
                break
            if lmc[v] < INF and u != GOAL:
                errs.append(f"I5: parents of {v} end at {u}, not the goal")
        # blocked bookkeeping
        cnt = 0
        for v in range(n):
            for u in self._blocked[v]:
                cnt += 1
                if v not in self._blocked[u]:
                    errs.append(f"blocked: {v}-{u} not symmetric")
        if cnt != 2 * self._n_blocked:
            errs.append(f"blocked: count {self._n_blocked} != {cnt // 2}")
        # the flat pair store (used by the batch repair) mirrors N0, the blocked and culled sets
        for a in range(n):
            o, m = int(self._off[a]), int(self._n0len[a])
            if m != len(self._n0[a]) or (m and (np.any(self._pa[o:o + m] != a)
                                                or np.any(self._pb[o:o + m] != self._n0[a]))):
                errs.append(f"pairs: N0({a}) does not match the pair store")
        for k in range(self._npairs):
            a, b = int(self._pa[k]), int(self._pb[k])
            if bool(self._pblk[k]) != (b in self._blocked[a]):
                errs.append(f"pairs: blocked flag of {a}-{b} disagrees with the blocked sets")
            if bool(self._pcull[k]) != (a in self._culled_out[b]):
                errs.append(f"pairs: cull flag of {a} in Nr+({b}) disagrees with the culled sets")
        if self._npairs != sum(len(x) for x in self._n0[:n]):
            errs.append("pairs: count differs from the sum of |N0|")
        if check_edges and n > 1:
            s, d, c = self.edges()
            hit = self.obstacles.segments_hit(self._X[s], self._X[d]) if len(s) else np.zeros(0, bool)
            for a, b in zip(s[np.isfinite(c) & hit].tolist(), d[np.isfinite(c) & hit].tolist()):
                errs.append(f"edges: finite-cost edge {a}->{b} meets an obstacle")
            for a, b in zip(s[~np.isfinite(c) & ~hit].tolist(), d[~np.isfinite(c) & ~hit].tolist()):
                errs.append(f"edges: blocked edge {a}->{b} meets no obstacle")
            kids = _nz(par >= 0)
            if len(kids):
                th = self.obstacles.segments_hit(self._X[kids], self._X[par[kids]])
                for v in kids[th].tolist():
                    errs.append(f"tree: edge {v}->{par[v]} meets an obstacle")
        return errs


_EMPTY_IDS = np.zeros(0, dtype=np.intp)


def _nz(mask):
    return mask.nonzero()[0]


def _unique_ids(ids: np.ndarray, n: int) -> np.ndarray:
    """Sorted unique values of an array of ids in [0, n) (cost in the number of ids, not in n)."""
    a = np.sort(np.asarray(ids, dtype=np.intp))
    if len(a) > 1:
        a = a[np.concatenate([[True], a[1:] != a[:-1]])]
    return a
