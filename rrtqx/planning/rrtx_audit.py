"""RRT^X, results, export and audit: the path and its cost, the graph as JSON, and the check of the
invariants I1-I9 of ``shared/reference/RRTX.md``.

The methods are those of :class:`rrtqx.planning.rrtx.RRTX`; see its module for the choices made.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx.planning import _rrtx_kernel as K
from rrtqx.planning.rrtx_core import GOAL, INF, _nz

__all__ = ["ExportAndAudit"]


class ExportAndAudit:
    """Path, export and the invariant audit (a base of :class:`rrtqx.planning.rrtx.RRTX`)."""

    # ================================================================== results
    def path(self) -> np.ndarray | None:
        """The current path from the robot to the goal, shape (k, d), or None.

        Follows parents from v_bot; the first point is the robot's position. Its first edge may be blocked
        when no free one leads from the robot (it stands in an obstacle): :attr:`robot_edge_free` says.
        """
        if self._bot is None:
            return None
        b = self._bot
        if self._lmc[b] == INF:
            return None
        chain = K.parent_chain(self._parent, b, self.n + 1)
        if chain[-1] != GOAL:
            return None
        first = (self._robot[None],) if self._at_node else (self._robot[None], self._X[b][None])
        return np.concatenate(first + (self._X[chain[1:]],))

    @property
    def robot_edge_free(self) -> bool:
        """Whether the robot's edge to v_bot was free at the last update (False: no free edge leads from the
        robot, which stands in an obstacle, and :meth:`path` starts with the blocked edge)."""
        return bool(self._bot_edge_valid)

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
        return float(math.dist(self._robot, self._X[self._bot]) + self._g[self._bot])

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
            nodes.append({"id": v, "xy" if self.dim == 2 else "xyz": self._X[v].tolist(),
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
        if self._orphans or self._orph[:n].any():
            errs.append("orphan set is not empty outside updateObstacles")
        out = [set(self.out_neighbors(v).tolist()) for v in range(n)]
        kids = [set(self.children(v)) for v in range(n)]
        if sum(len(c) for c in kids) != int((par >= 0).sum()):
            errs.append(f"I6: {sum(len(c) for c in kids)} children listed but {int((par >= 0).sum())} nodes have a parent")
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
            for c in kids[v]:
                if par[c] != v:
                    errs.append(f"I6: {c} in children({v}) but parent is {par[c]}")
            if p >= 0 and v not in kids[p]:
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
        # the pair store: N0(a) is a's own pairs, the running lists hold each pair once
        k_all = self._npairs
        if int(self._pblk[:k_all].sum()) != self._n_blocked:
            errs.append(f"blocked: count {self._n_blocked} != {int(self._pblk[:k_all].sum())} blocked pairs")
        if int(self._n0len[:n].sum()) != k_all:
            errs.append("pairs: count differs from the sum of |N0|")
        seen = np.zeros(k_all, dtype=np.int64)
        for a in range(n):
            o, m = int(self._off[a]), int(self._n0len[a])
            if m and np.any(self._pa[o:o + m] != a):
                errs.append(f"pairs: N0({a}) does not match the pair store")
            for k in self._running_pairs(a):
                seen[k] += 1
                if self._pb[k] != a:
                    errs.append(f"pairs: pair {k} in the running list of {a} but it joins {self._pb[k]}")
        if np.any(seen != 1):
            errs.append(f"pairs: {int(np.sum(seen != 1))} pairs not exactly once in a running list")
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


