"""RRT^X, the robot: its current edge, v_bot, and re-targeting when the edge is cut (Algorithm 1's
updateRobot as the paper's navigation uses it).

The methods are those of :class:`rrtqx.planning.rrtx.RRTX`; see its module for the choices made.
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx.errors import DimensionError, ParameterError
from rrtqx.planning import _rrtx_kernel as K
from rrtqx.planning.rrtx_core import INF

__all__ = ["Robot"]


class Robot:
    """The robot's target on the tree (a base of :class:`rrtqx.planning.rrtx.RRTX`)."""

    # ================================================================== robot
    def update_robot(self, xy) -> None:
        """Move the robot to ``xy`` (the measured position) and repair its target.

        When the robot leaves the node ``v_bot`` it was at, it heads to ``p+(v_bot)``, which
        becomes ``v_bot``.  If the robot's current edge (position -> v_bot) is blocked or
        v_bot has no path, the robot is re-targeted (see the module docstring); when no free edge
        leads from the robot to the tree, :attr:`robot_edge_free` is False.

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
        if p.shape != (self.dim,) or not np.all(np.isfinite(p)):
            raise DimensionError(f"update_robot: expected a finite point of {self.dim} coordinates; found {xy!r}")
        tol = 1e-9 * (1.0 + float(np.abs(self.bounds).max()))
        b = self._bot
        if self._at_node and math.dist(p, self._X[b]) > tol and self._parent[b] >= 0:
            self._bot = int(self._parent[b])
        self._robot = p
        self._at_node = math.dist(p, self._X[self._bot]) <= tol
        bad = self._lmc[self._bot] == INF
        if not self._at_node and not bad:
            bad = bool(K.segment_hits(self._O(), p, self._X[self._bot]))  # compiled: 0.6 ms -> 2 us a call
        if bad:
            self._retarget()
        else:
            self._bot_edge_valid = True
            self.reduce_inconsistency()

    def _retarget(self) -> None:
        """Point v_bot at the free-reachable node within delta minimising |x_bot - u| + lmc(u).

        Without one (the robot stands in an obstacle, or every edge from it is blocked) v_bot stays, and the
        robot's edge is marked blocked (:attr:`robot_edge_free`) until an update frees it."""
        tol = 1e-9 * (1.0 + float(np.abs(self.bounds).max()))
        for _ in range(4):
            self.reduce_inconsistency()
            ids, d = self._near(self._robot, self.delta)
            b = self._bot
            if b not in set(ids.tolist()):
                ids = np.append(ids, b)
                d = np.append(d, math.dist(self._robot, self._X[b]))
            cost = d + self._lmc[ids]
            O, X = self._O(), self._X
            for i, u in enumerate(ids):
                if cost[i] < INF and K.segment_hits(O, self._robot, X[u]):
                    cost[i] = INF
            k = int(np.argmin(cost))
            if cost[k] == INF:
                self._bot_edge_valid = self._at_node or not K.segment_hits(self._O(), self._robot, self._X[b])
                return
            self._bot_edge_valid = True
            nb = int(ids[k])
            changed = nb != self._bot
            self._bot = nb
            self._at_node = bool(d[k] <= tol)
            self.reduce_inconsistency()
            if not changed:
                return

