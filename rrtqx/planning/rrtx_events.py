"""RRT^X, obstacle events and the repair of the tree: Algorithms 8-12 (updateObstacles,
addNewObstacle, removeObstacle, propagateDescendants, verifyOrphan) and the batch repair of the
orphaned region, each touching only the edges near the obstacle and the orphaned subtree.

The methods are those of :class:`rrtqx.planning.rrtx.RRTX`; see its module for the choices made.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from rrtqx.errors import ParameterError
from rrtqx.planning import _rrtx_kernel as kern
from rrtqx.planning.rrtx_core import GOAL, INF, _nz, _unique_ids

__all__ = ["ObstacleEvents"]


def _single(obs, d: int) -> tuple:
    """The obstacle arrays of :mod:`rrtqx.planning._rrtx_kernel` for the one shape ``obs``."""
    if hasattr(obs, "hit_radius"):
        return (np.asarray(obs.center, dtype=float).reshape(1, d), np.array([obs.hit_radius]),
                np.zeros((0, 1, d)), np.zeros((0, 1)), np.zeros((0, d)), np.zeros(0))
    c, r = obs.bounding_circle
    return (np.zeros((0, d)), np.zeros(0), np.ascontiguousarray(obs.normals, dtype=float)[None],
            np.ascontiguousarray(obs.hit_offsets, dtype=float)[None], np.asarray(c, dtype=float).reshape(1, d),
            np.array([float(r)]))


class ObstacleEvents:
    """Obstacle events and the repair (a base of :class:`rrtqx.planning.rrtx.RRTX`)."""

    # ================================================================== obstacles
    def _pairs_hit(self, obs, blocked_only: bool = False) -> np.ndarray:
        """Ids of the graph's edges (pairs) that ``obs`` meets: only the edges at the nodes close
        enough to reach it (within its bounding radius plus delta / 2) are tested."""
        c, R = obs.bounding_circle
        return kern.pairs_hit(self._SS, self._PP, self._G, self._st, self._prm, _single(obs, self.dim),
                              np.asarray(c, dtype=float), float(R + 0.5 * self.delta + 1e-9), bool(blocked_only))

    def _block_edge(self, k: int) -> None:
        if not self._pblk[k]:
            self._pblk[k] = True
            self._st[5] += 1

    def _unblock_edge(self, k: int) -> None:
        if self._pblk[k]:
            self._pblk[k] = False
            self._st[5] -= 1

    def _verify_orphan(self, v: int) -> None:
        """Algorithm 10: take v off Q and put it in the orphan set V^c_T."""
        self._Q.remove(v)
        if not self._orph[v]:
            self._orph[v] = True
            self._orphans.append(v)

    def _add_new_obstacle(self, obs, in_set: bool = False) -> None:
        """Algorithm 12: block the edges that meet ``obs``; orphan nodes whose parent edge is cut."""
        if not in_set:
            self.obstacles.add(obs)
        pid = self._pairs_hit(obs)
        if len(pid):
            a, b = self._pa[pid], self._pb[pid]
            for k in pid[~self._pblk[pid]].tolist():
                self._block_edge(k)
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
        pid = self._pairs_hit(obs, blocked_only=True)
        if not len(pid):
            return
        still = kern.pairs_hit_any(self._SS, self._PP, self._O(), pid)
        freed = pid[~still]
        for k in freed.tolist():
            self._unblock_edge(k)
        touched = _unique_ids(np.concatenate([self._pa[freed], self._pb[freed]]))
        kern.update_and_queue(self._SS, self._PP, self._st, self._prm, touched.astype(np.int64))

    def _propagate_descendants(self) -> None:
        """Algorithm 9: orphan every descendant of an orphan; re-queue their out-neighbours.

        With ``batch_repair`` (the default) the orphaned region is closed over descendants
        (breadth first over the children lists) and then re-attached in one batch, see
        :meth:`_repair_orphans`; otherwise as in the paper (the queue does the repair).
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
        self._release_orphans(O)
        g[O] = INF
        self._lmc[O] = INF
        om[O] = False
        orphans.clear()

    def _release_orphans(self, O: np.ndarray) -> None:
        """Lines 4-7 of Algorithm 9 on the links: the orphans leave the tree (p+ <- none); their old
        parent edges were exempt from culling, so the cull bound must cover them again."""
        op = self._parent[O]
        has = op >= 0
        Oh = O[has]
        D = self._X[Oh] - self._X[op[has]]
        self._nr_max[Oh] = np.maximum(self._nr_max[Oh], np.sqrt(np.einsum("ij,ij->i", D, D)))
        kern.detach_orphans(self._SS, O)

    def _repair_orphans(self) -> None:
        """Algorithm 9 and the repair of the orphaned region V^c_T in one batch.

        1. V^c_T <- all descendants of the orphans (breadth first over the children); orphans leave Q.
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
        # 1. descendants: breadth first over the children lists (the cost is the size of V^c_T)
        om = self._orph
        orphans = [v for v in self._orphans if v != GOAL]
        k = 0
        while k < len(orphans):
            for c in self.children(orphans[k]):
                if not om[c]:
                    om[c] = True
                    orphans.append(c)
            k += 1
        O = np.array(sorted(orphans), dtype=np.int64)
        om[O] = True
        Q = self._Q
        requeue = []
        for v in O.tolist():
            if v in Q:
                Q.remove(v)
                requeue.append(v)
        X = self._X
        g, lmc = self._g, self._lmc
        op = par[O].copy()
        oph = op[op >= 0]
        # 2.
        self._release_orphans(O)
        g[O] = INF
        lmc[O] = INF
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
        D = X[to] - X[frm]
        w = np.sqrt(np.einsum("ij,ij->i", D, D))
        bnd = _unique_ids(to[~om[to]])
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
            kern.attach(self._SS, v_r.astype(np.int64), p_r.astype(np.int64))
            popped = np.concatenate([popped, v_r])
        # every node the queue-based repair pops is culled there (Algorithms 5, 14): so here
        kern.cull_many(self._SS, self._PP, self._prm, _unique_ids(popped).astype(np.int64))
        # 4.
        for v in requeue:
            if lmc[v] < INF:
                g[v] = INF
                Q.push(v, self._key(v))
        om[np.array(self._orphans, dtype=np.int64)] = False
        om[O] = False  # the mask is kept all-False between repairs
        self._orphans.clear()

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

