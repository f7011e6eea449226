"""Moved balls replaced in one compiled call (``batch_balls``, the default) leave the planner exactly as
replacing them one at a time does: every node and pair array, the counters, the obstacle slots and their
order, the pairs each obstacle met, the orphans' repair and the robot's edge, bit for bit, in the plane
and in space, over random walks of the balls and the robot with other obstacles added and replaced."""

from __future__ import annotations

import numpy as np
import pytest

from rrtqx.planning.geometry import Box, Circle, ConvexPolygon, Sphere, regular_polygon
from rrtqx.planning.rrtx import RRTX
from rrtqx.planning.rrtx_core import _NODE_ARRAYS, _PAIR_ARRAYS

B2 = [[-50.0, 50.0], [-50.0, 50.0]]
B3 = [[0.0, 60.0], [0.0, 60.0], [0.0, 30.0]]


def _store(pl: RRTX) -> dict:
    """Everything the obstacle events write: the store's arrays (to their used length), counters, obstacles."""
    n, k = pl.n, pl._npairs
    out = {name: getattr(pl, name)[:n].copy() for name, _, _ in _NODE_ARRAYS}
    out.update({name: getattr(pl, name)[:k].copy() for name, _ in _PAIR_ARRAYS})
    o = pl.obstacles
    out.update(X=pl._X[:n].copy(), st=pl._st.copy(), cc=o._cc.copy(), cr=o._cr.copy(), pn=o._pn.copy())
    out["ids"] = np.array(o.ids())
    out["slots"] = np.array([o._slot[i] for i in o.ids()])
    out["met"] = sorted((i, tuple(m.tolist())) for i, m in pl._met.items())
    out["orphans"] = list(pl._orphans)
    out["edge"] = np.array([pl.robot_edge_free, pl._bot if pl._bot is not None else -1])
    return out


def _equal(x, y) -> bool:
    if isinstance(x, list):
        return x == y
    return x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind == "f")


def _same(a: RRTX, b: RRTX, step: int) -> None:
    sa, sb = _store(a), _store(b)
    for name in sa:
        assert _equal(sa[name], sb[name]), f"step {step}: {name} differs"
    pa, pb = a.path(), b.path()
    assert (pa is None) == (pb is None) and (pa is None or np.array_equal(pa, pb)), f"step {step}: paths differ"


def _ball(dim, oid, c, r):
    return (Circle if dim == 2 else Sphere)(oid, c, r)


def _other(dim, oid, c, rng):
    """A polygon (plane) or a box (space) near c: a shape the batch leaves to the one-at-a-time route."""
    if dim == 2:
        return ConvexPolygon(oid, regular_polygon(int(rng.integers(3, 7)), float(rng.uniform(2, 5))) + c)
    h = rng.uniform(1.0, 4.0, 3)
    return Box(oid, c - h, c + h)


def _walk(dim: int, seed: int, steps: int = 14, nballs: int = 6):
    bounds = np.array(B2 if dim == 2 else B3)
    lo, hi = bounds[:, 0] + 5, bounds[:, 1] - 5
    rng = np.random.default_rng(seed)
    goal, start = hi - 1.0, lo + 1.0
    kw = dict(delta=8.0 if dim == 2 else 6.0, epsilon=0.0)
    planners = [RRTX(bounds.tolist(), goal.tolist(), start.tolist(), rng=np.random.default_rng(seed), **kw)
                for _ in range(2)]
    planners[1].batch_balls = False
    for pl in planners:
        pl.grow(500 if dim == 2 else 700)
    far = lambda c: min(np.linalg.norm(c - goal), np.linalg.norm(c - start)) > 9.0  # noqa: E731
    centres = [c for c in rng.uniform(lo, hi, (40, dim)) if far(c)][:nballs]
    shapes = {f"b{i}": _ball(dim, f"b{i}", c, float(rng.uniform(2.0, 5.0))) for i, c in enumerate(centres)}
    for pl in planners:
        pl.update_obstacles(add=list(shapes.values()))
    robot = start.copy()
    return rng, planners, shapes, robot, goal, far, lo, hi


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", range(3))
def test_moved_balls_in_one_call_change_nothing(dim, seed):
    rng, planners, shapes, robot, goal, far, lo, hi = _walk(dim, seed)
    a, b = planners
    _same(a, b, -1)
    extra = 0
    for step in range(14):
        rep = []
        for oid, s in list(shapes.items()):
            if isinstance(s, (Circle, Sphere)) and rng.random() < 0.7:
                c = np.clip(s.center + rng.normal(0, 2.5, dim), lo, hi)
                if far(c):
                    shapes[oid] = _ball(dim, oid, c, float(np.clip(s.radius + rng.normal(0, 0.5), 1.0, 6.0)))
                    rep.append(shapes[oid])
        add = []
        if step % 4 == 3:  # a polytope appears, and one is replaced in the same list as the balls
            c = rng.uniform(lo, hi)
            if far(c):
                add.append(_other(dim, f"p{extra}", c, rng))
                extra += 1
        polys = [oid for oid, s in shapes.items() if not isinstance(s, (Circle, Sphere))]
        if polys and step % 5 == 4:
            oid = polys[0]
            shapes[oid] = _other(dim, oid, shapes[oid].bounding_circle[0], rng)
            rep.insert(int(rng.integers(len(rep) + 1)), shapes[oid])
        for o in add:
            shapes[o.id] = o
        for pl in planners:
            pl.update_obstacles(add=add, replace=rep)
        _same(a, b, step)
        robot = robot + (goal - robot) * 0.15 + rng.normal(0, 0.5, dim)
        robot = np.clip(robot, lo, hi)
        if all(not s.contains(robot[None])[0] for s in shapes.values()):
            for pl in planners:
                pl.update_robot(robot)
            _same(a, b, step)
        for pl in planners:
            pl.grow(60)
        _same(a, b, step)
    for pl in planners:
        pl.reduce_inconsistency(full=True)
    _same(a, b, 99)


def test_a_list_with_a_polytope_takes_the_one_at_a_time_route(monkeypatch):
    """The batch takes balls replacing balls only: a list with a polytope (or a ball replacing one) is
    left whole to the one-at-a-time route, with nothing changed."""
    pl = RRTX(B2, [40.0, 40.0], [-40.0, -40.0], delta=8.0, epsilon=0.0, rng=np.random.default_rng(0))
    pl.grow(300)
    ball, poly = Circle("b", [0.0, 0.0], 3.0), ConvexPolygon("p", regular_polygon(4, 3.0) + [10.0, 10.0])
    pl.update_obstacles(add=[ball, poly])
    before = _store(pl)
    mixed = [Circle("b", [1.0, 0.0], 3.0), ConvexPolygon("p", regular_polygon(5, 3.0) + [10.0, 10.0])]
    assert pl.obstacles.swap_balls(mixed) is None
    assert pl.obstacles.swap_balls([Circle("p", [10.0, 10.0], 2.0)]) is None
    after = _store(pl)
    assert all(_equal(before[k], after[k]) for k in before)
    calls = []
    monkeypatch.setattr(type(pl), "_cut_balls", lambda self, balls, shape: calls.append(balls))
    pl.update_obstacles(replace=mixed)
    assert not calls and pl.obstacles.get("p") is mixed[1]
    pl.update_obstacles(replace=mixed[:1])
    assert calls == [mixed[:1]]


@pytest.mark.parametrize("dim", [2, 3])
def test_the_path_is_the_parent_walk_from_the_robot(dim):
    """path() is the robot's position, v_bot when the robot is off it, then v_bot's ancestors to the goal (a
    walk up the parents here), and None when the walk ends elsewhere."""
    rng, (a, _), shapes, robot, goal, far, lo, hi = _walk(dim, 7)
    for step in range(6):
        robot = np.clip(robot + (goal - robot) * 0.2, lo, hi)
        if all(not s.contains(robot[None])[0] for s in shapes.values()):
            a.update_robot(robot)
        path = a.path()
        want = [a._robot]
        if not a._at_node:
            want.append(a._X[a._bot])
        v = a._bot
        while a._parent[v] >= 0:
            v = int(a._parent[v])
            want.append(a._X[v])
        assert v == 0 and path is not None and np.array_equal(path, np.array(want))
        assert path.shape == (len(want), dim)
    b = a._bot
    assert b != 0 and np.isfinite(a._lmc[b])
    a._parent[b] = -1  # the walk now ends at v_bot, not at the goal
    assert a.path() is None
