"""RRT^X, obstacle events and the repair of the tree: Algorithms 8-12 (updateObstacles,
addNewObstacle, removeObstacle, propagateDescendants, verifyOrphan) and the batch repair of the
orphaned region, each touching only the edges near the obstacle and the orphaned subtree.

The methods are those of :class:`rrtqx.planning.rrtx.RRTX`; see its module for the choices made.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from rrtqx.errors import ParameterError
from rrtqx.planning.rrtx_core import GOAL, INF, _nz, _unique_ids

__all__ = ["ObstacleEvents"]


class ObstacleEvents:
    """Obstacle events and the repair (a base of :class:`rrtqx.planning.rrtx.RRTX`)."""

    # ================================================================== obstacles
    def _edges_near(self, obstacles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Graph edges ``{a, b}`` (as pairs: a newer than b, and the pair id) with an end point
        close enough to hit one of ``obstacles``."""
        half = 0.5 * self.delta
        parts = []
        for o in obstacles:
            c, R = o.bounding_circle
            ids, _ = self._index.near(c, R + half + 1e-9)
            parts.append(ids)
        nodes = _unique_ids(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.intp)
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
        touched = _unique_ids(np.concatenate([a[~still], b[~still]]))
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
                do = math.dist(X[v], X[p])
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
        D = X[Oh] - X[oph]
        self._nr_max[Oh] = np.maximum(self._nr_max[Oh], np.sqrt(np.einsum("ij,ij->i", D, D)))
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
            for v, p in zip(v_r.tolist(), p_r.tolist()):
                children[p].add(v)
            popped = np.concatenate([popped, v_r])
        # every node the queue-based repair pops is culled there (Algorithms 5, 14): so here
        for v in _unique_ids(popped).tolist():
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

