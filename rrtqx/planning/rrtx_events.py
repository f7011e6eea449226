"""RRT^X, obstacle events and the repair of the tree: Algorithms 8-12 (updateObstacles,
addNewObstacle, removeObstacle, propagateDescendants, verifyOrphan) and the batch repair of the
orphaned region, each touching only the edges near the obstacle and the orphaned subtree.

The methods are those of :class:`rrtqx.planning.rrtx.RRTX`; see its module for the choices made.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.planning import _kernel_repair as rep
from rrtqx.planning import _rrtx_kernel as kern
from rrtqx.planning.rrtx_core import INF

__all__ = ["ObstacleEvents"]


#: the polytope arrays of a ball's :func:`_single`, per dimension: empty (no element to write), so shared
_NO_POLYTOPES = {d: (np.zeros((0, 1, d)), np.zeros((0, 1)), np.zeros((0, d)), np.zeros(0)) for d in (2, 3)}
#: the pairs an initial obstacle met (none: extend never made an edge through it)
_NO_PAIRS = np.zeros(0, dtype=np.int64)


def _single(obs, d: int) -> tuple:
    """The obstacle arrays of :mod:`rrtqx.planning._rrtx_kernel` for the one shape ``obs``."""
    if hasattr(obs, "hit_radius"):
        return (np.asarray(obs.center, dtype=float).reshape(1, d), np.array([obs.hit_radius])) + _NO_POLYTOPES[d]
    c, r = obs.bounding_circle
    return (np.zeros((0, d)), np.zeros(0), np.ascontiguousarray(obs.normals, dtype=float)[None],
            np.ascontiguousarray(obs.hit_offsets, dtype=float)[None], np.asarray(c, dtype=float).reshape(1, d),
            np.array([float(r)]))


class ObstacleEvents:
    """Obstacle events and the repair (a base of :class:`rrtqx.planning.rrtx.RRTX`)."""

    # ================================================================== obstacles
    def _pairs_hit(self, obs, blocked_only: bool = False, single: tuple | None = None) -> np.ndarray:
        """Ids of the graph's edges (pairs) that ``obs`` meets: only the edges of the nodes close
        enough to reach it (within its bounding radius plus delta) are tested (``single``: its arrays,
        :func:`_single`, when the caller has them)."""
        c, R = obs.bounding_circle
        return kern.pairs_hit(self._SS, self._PP, self._G, self._st, self._prm,
                              _single(obs, self.dim) if single is None else single,
                              np.asarray(c, dtype=float), float(R), bool(blocked_only))

    def _add_new_obstacle(self, obs, in_set: bool = False) -> None:
        """Algorithm 12: block the edges that meet ``obs``; orphan nodes whose parent edge is cut
        (compiled: :func:`rrtqx.planning._kernel_repair.cut_pairs`)."""
        if not in_set:
            self.obstacles.add(obs)
        one = _single(obs, self.dim)
        pid = self._pairs_hit(obs, single=one)
        # no edge through a present obstacle is ever made, so these stay the edges it blocks until it goes
        self._met[obs.id] = pid
        if len(pid):
            self._orphans.extend(rep.cut_pairs(self._SS, self._PP, self._st, pid).tolist())
        if self._robot is not None and not self._at_node:
            if kern.segment_hits(one, self._robot, self._X[self._bot]):
                self._bot_edge_valid = False

    def _remove_obstacle(self, obs_id: str, replacement=None) -> None:
        """Algorithm 11: restore the edges that only ``obs`` blocked; update their end points
        (compiled: :func:`rrtqx.planning._kernel_repair.restore_pairs`).  E_O is the set of edges the
        obstacle met when it was added (kept per obstacle): edges are only ever made free, so none
        that meets it was made while it stood, and each of these is blocked until it goes.

        With ``replacement`` the obstacle is swapped for the new shape first, so an edge is
        restored only if neither the new shape nor any other obstacle blocks it.
        """
        self.obstacles.remove(obs_id)
        if replacement is not None:
            self.obstacles.add(replacement)
        # the edges it met when it was added (an initial obstacle meets none: extend never made one)
        pid = self._met.pop(obs_id, None)
        if pid is not None and len(pid) and self._n_blocked:
            rep.restore_pairs(self._SS, self._PP, self._st, self._prm, self._O(), pid)

    def _restore_balls(self, balls: list) -> tuple | None:
        """removeObstacle with a replacement for moved balls (each the new shape of a ball with its id), in
        one compiled call that does what :meth:`_remove_obstacle` does for each in turn
        (:func:`rrtqx.planning._kernel_repair.restore_balls`).  Returns the balls' centres and hit radii (for
        :meth:`_cut_balls`); None, with nothing done, unless every one replaces a ball (the caller then takes
        them one at a time)."""
        slots = self.obstacles.swap_balls(balls)
        if slots is None:
            return None
        met = [self._met.pop(o.id, _NO_PAIRS) for o in balls]
        off = np.zeros(len(met) + 1, dtype=np.int64)
        np.cumsum([len(m) for m in met], out=off[1:])
        shape = np.array([o.center for o in balls]), np.array([o.hit_radius for o in balls])
        rep.restore_balls(self._SS, self._PP, self._st, self._prm, self._O(), slots, *shape, np.concatenate(met), off)
        return shape

    def _cut_balls(self, balls: list, shape: tuple) -> None:
        """addNewObstacle for balls already in the set (``shape``: their centres and hit radii), in one compiled
        call that does what :meth:`_add_new_obstacle` does for each in turn
        (:func:`rrtqx.planning._kernel_repair.cut_balls`)."""
        d = self.dim
        test = self._robot is not None and not self._at_node
        robot, bot = (self._robot, self._X[self._bot]) if test else (np.zeros(d), np.zeros(d))
        met, off, orphans, hit = rep.cut_balls(self._SS, self._PP, self._G, self._st, self._prm, *shape,
                                               _NO_POLYTOPES[d], robot, bot, test)
        for i, o in enumerate(balls):
            self._met[o.id] = met[off[i]:off[i + 1]]
        self._orphans.extend(orphans.tolist())
        if hit:
            self._bot_edge_valid = False

    def _propagate_descendants(self) -> None:
        """Algorithm 9: orphan every descendant of an orphan; re-queue their out-neighbours.

        With ``batch_repair`` (the default) the orphaned region is closed over descendants
        (breadth first over the children lists) and then re-attached in one batch, see
        :meth:`_repair_orphans`; otherwise as in the paper (the queue does the repair; this route
        is the reference the batch repair is tested against).
        """
        if self.batch_repair:
            if self._orphans:
                self._repair_orphans()
            return
        orphans = self._orphans
        om = self._orph
        k = 0
        while k < len(orphans):
            v = orphans[k]
            k += 1
            for c in self.children(v):
                if not om[c]:
                    om[c] = True
                    orphans.append(c)
                    self._Q.remove(c)
        g = self._g
        boundary: set[int] = set()
        for v in orphans:
            boundary.update(self.out_neighbors(v).tolist())
            p = int(self._parent[v])
            if p >= 0:
                boundary.add(p)
        boundary = {u for u in boundary if not om[u]}
        for u in sorted(boundary):
            g[u] = INF
            self._verify_queue(u)
        O = np.array(orphans, dtype=np.int64)
        rep.release_orphans(self._SS, O)
        om[O] = False
        orphans.clear()

    def _repair_orphans(self) -> int:
        """Algorithm 9 and the repair of the orphaned region V^c_T in one batch (compiled:
        :func:`rrtqx.planning._kernel_repair.repair_orphans`); returns |V^c_T|.

        1. V^c_T <- all descendants of the orphans (breadth first over the children); orphans leave Q.
        2. Every orphan's g, lmc <- infinity and p+ <- none (lines 4-7 of Algorithm 9).
        3. The queue-based repair that follows in the paper (the boundary nodes
           ``(N+(v) U {p+(v)})`` minus V^c_T get g = infinity and are queued; each pop rewires its
           in-neighbours, and so on through V^c_T in key order) is a Dijkstra search over the
           orphans seeded with the boundary nodes' lmc.  It is run as one binary-heap Dijkstra
           (:func:`rrtqx.planning._kernel_repair.reattach`) over the orphans' out-edges
           ``v -> u`` (u in N+(v), current d_pi), each orphan seeded with its best edge to a
           boundary node u (cost ``d_pi(v, u) + lmc(u)``).  Each reached orphan v gets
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
        seeds = np.array(self._orphans, dtype=np.int64)
        self._orphans.clear()
        return int(rep.repair_orphans(self._SS, self._PP, self._st, self._prm, seeds))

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
        balls = None  # the moved balls' centres and radii, when they were replaced in one call
        if remove or replace:
            for oid in remove:
                self._remove_obstacle(oid)
            if self.batch_balls and replace:
                balls = self._restore_balls(replace)
            if balls is None:
                for o in replace:
                    self._remove_obstacle(o.id, replacement=o)
            self.reduce_inconsistency()
        if add or replace:
            self._bot_edge_valid = True
            for o in add:
                self._add_new_obstacle(o)
            if balls is not None:
                self._cut_balls(replace, balls)
            else:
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

