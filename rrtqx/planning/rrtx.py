"""RRT^X (Otte & Frazzoli 2016): a shortest-path tree rooted at the goal, repaired in place.

This is stage (i) of the paper's Figure 1 and its Algorithm 2.  The 14 procedures of RRT^X are
methods of :class:`RRTX` named after them (``_extend``, ``_cull_neighbors``,
``_rewire_neighbors``, ``reduce_inconsistency``, ``_find_parent``, ``shrinking_ball_radius``,
``update_obstacles``, ``_propagate_descendants``, ``_remove_obstacle``, ``_add_new_obstacle``,
``_verify_queue``, ``_update_lmc``, ``_make_parent_of``; verifyOrphan is compiled,
:func:`rrtqx.planning._kernel_repair.verify_orphan`).

The procedures live in one file per part of Otte's algorithms, as bases of :class:`RRTX`:
:mod:`~rrtqx.planning.rrtx_core` (the node store, the ball, neighbour lists, cull, rewire, updateLMC,
the queue, insertion), :mod:`~rrtqx.planning.rrtx_events` (obstacle events and the repair),
:mod:`~rrtqx.planning.rrtx_robot` (the robot's target) and :mod:`~rrtqx.planning.rrtx_audit` (path,
export and the invariant audit); this module holds the state they share and the choices below.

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
    in the store both are one flag.  Storage (flat arrays, see :mod:`rrtqx.planning._rrtx_kernel`): pair k is
    the undirected edge ``{pa[k], pb[k]}`` with ``pb in N0(pa)``; N0(v) is v's own contiguous pairs
    (never changed) and v's running list links, in insertion order, the pairs of the newer nodes that
    chose v.  One flag per pair says "pa culled from Nr+(pb)", which removes pb from N-(pa) at the same
    time, and one says "blocked".  The mirror makes rewireNeighbors never give a
    node a parent that is not one of its out-neighbours, so the tree is a subgraph of the
    exported graph and g equals a Dijkstra distance on it exactly (I3, I4).
Batch repair of the orphaned region (``batch_repair = True``, the default).
    After addNewObstacle, ``propagateDescendants`` collects V^c_T (all descendants of the
    nodes whose parent edge was cut) and re-attaches it in one Dijkstra search
    (a compiled binary-heap Dijkstra, :mod:`rrtqx.planning._kernel_repair`) over the orphans'
    out-edges, seeded with the lmc of the surviving boundary nodes; see :meth:`RRTX._repair_orphans` for why this is the queue-based
    repair's fixed point (epsilon = 0) and keeps every epsilon-invariant (epsilon > 0).  The
    paper's queue-based route stays available with ``batch_repair = False`` and is tested.
    The search reads the graph from the same pair store.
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
    ``r = min(delta, gamma * (log(1 + n) / n) ** (1/d))`` with n = |V| and d = 2 or 3 (Otte's
    code) and, by default, ``gamma = 1.1 * (2 (1 + 1/d) mu(X) / zeta_d) ** (1/d)``, zeta_d the
    volume of the unit d-ball (the RRT* bound of Karaman & Frazzoli with OMPL's rewire factor
    1.1); for [-50, 50]^2 this is 107.5, close to Otte's 100.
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

from rrtqx.errors import ParameterError
from rrtqx.planning.geometry import ObstacleSet
from rrtqx.planning.rrtx_audit import ExportAndAudit
from rrtqx.planning.rrtx_core import GOAL, INF, TreeCore, bounds_scale_problem
from rrtqx.planning.rrtx_events import ObstacleEvents
from rrtqx.planning.rrtx_robot import Robot


def _announce_compile() -> None:
    """Say once, on a terminal, that the planner's kernels compile now (the first run on a machine)."""
    from rrtqx._jit import announce_first_compile
    from rrtqx.planning import _kernel_grid, _kernel_queue, _kernel_repair, _kernel_segments, _rrtx_kernel

    announce_first_compile((_kernel_grid, _kernel_queue, _kernel_segments, _rrtx_kernel, _kernel_repair),
                           "the planner's kernels")

__all__ = ["RRTX", "bounds_scale_problem", "GOAL", "INF"]


class RRTX(TreeCore, ObstacleEvents, Robot, ExportAndAudit):
    """The RRT^X planner in a bounded box of the plane (discs, convex polygons) or of space (spheres,
    boxes, convex polytopes).

    Parameters
    ----------
    bounds : array_like, shape (d, 2)
        ``[[xmin, xmax], [ymin, ymax]]``, and ``[zmin, zmax]`` in space (d = 3).
    goal_xy : array_like, shape (d,)
        The goal, root of the tree (node id 0).
    start_xy : array_like, shape (d,), optional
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
    obstacles : iterable of Circle, ConvexPolygon (plane) or Sphere, Box, ConvexPolytope (space)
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
        if b.shape not in ((2, 2), (3, 2)) or not np.all(np.isfinite(b)) or not np.all(b[:, 1] > b[:, 0]):
            raise ParameterError(f"bounds: expected [[xmin, xmax], [ymin, ymax]] (and [zmin, zmax] in space) with "
                                 f"min < max; found {bounds!r}")
        self.bounds = b
        self.dim = d = len(b)
        _announce_compile()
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
        if ball_constant is None:
            zeta = math.pi ** (d / 2) / math.gamma(d / 2 + 1)  # volume of the unit d-ball
            ball_constant = 1.1 * (2.0 * (1.0 + 1.0 / d) * mu / zeta) ** (1.0 / d)
        self.ball_constant = float(ball_constant)
        if not (self.ball_constant > 0 and math.isfinite(self.ball_constant)):
            raise ParameterError(f"ball_constant: expected > 0; found {ball_constant!r}")
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._block = int(block_size)
        self.obstacles = ObstacleSet(obstacles, bounds=b, reach=self.delta)

        self._orphans: list[int] = []
        self._met: dict[str, np.ndarray] = {}  # per added obstacle, the pairs it met (Algorithm 11's E_O)
        self.batch_repair = True
        self.batch_balls = True  # moved balls replaced in one compiled call (else one at a time)
        self.samples = 0
        self._blk_pts = np.zeros((0, d))
        self._blk_j = 0
        self._start = None
        self._init_store(d)

        gp = self._check_point(goal_xy, "goal")
        v = self._new_node(gp)
        self._g[v] = 0.0
        self._lmc[v] = 0.0
        self._bot = None
        self._robot = None
        self._at_node = True
        self._bot_edge_valid = True
        if start_xy is not None:
            sp = self._check_point(start_xy, "start")
            self._robot = np.array(sp)
            dg = math.dist(sp, gp)
            # the goal is the one node older than the start: offer it now (Algorithm 2 for the start)
            s = self._extend(sp, np.array([GOAL], dtype=np.intp), np.array([dg])) \
                if dg <= self.shrinking_ball_radius() else -1
            if s < 0:
                s = self._new_node(sp, indexed=False)
                self._st[3] = s
                self._st[4] = 0
            self._start = s
            self._bot = s

