"""One repair semantics: the batch repair of the orphaned region gives the same graph and tree as
the paper's queue-based repair (culling included) at epsilon 0, over churn sequences."""

from __future__ import annotations

import numpy as np
import pytest

from rrtqx.planning.geometry import Circle, ConvexPolygon, regular_polygon
from rrtqx.planning.rrtx import RRTX

GROW = 600


def _obstacles(seed):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(10):
        c = rng.uniform(-40, 40, 2)
        if i % 3 == 2:
            out.append(ConvexPolygon(f"o{i}", regular_polygon(int(rng.integers(3, 7)), float(rng.uniform(2, 7))) + c))
        else:
            out.append(Circle(f"o{i}", c, float(rng.uniform(2, 7))))
    return out


def _state(pl: RRTX):
    """Tree, costs, cull sets and graph, read from the pair store in one pass: pair k is the edge
    {pa, pb}; pb is in N+(pa) always, pa in N+(pb) unless culled (the culled set of pb)."""
    k = pl._npairs
    pa, pb, pc = pl._pa[:k], pl._pb[:k], pl._pcull[:k]
    culled = set(zip(pb[pc].tolist(), pa[pc].tolist()))
    edges = set(zip(pa.tolist(), pb.tolist())) | set(zip(pb[~pc].tolist(), pa[~pc].tolist()))
    return pl.parent, pl.g, pl.lmc, culled, edges


def _pair(seed, robot, ball_constant=None):
    obs = _obstacles(seed)
    start = [-45.0, -45.0] if robot else None
    a, b = (RRTX([[-50, 50], [-50, 50]], [45.0, 45.0], start, epsilon=0.0, rng=np.random.default_rng(seed),
                 obstacles=obs[:3], ball_constant=ball_constant) for _ in range(2))
    b.batch_repair = False
    return obs, a, b


def _churn(obs, planners, rng, steps=10):
    """Grow every planner, then add the next pending obstacle or remove a present one in all of
    them alike; yields the step index after each event."""
    present = [o.id for o in obs[:3]]
    pending = list(obs[3:])
    for step in range(steps):
        for pl in planners:
            pl.grow(GROW)
        if pending and (rng.random() < 0.6 or not present):
            o = pending.pop(0)
            for pl in planners:
                pl.add_obstacle(o)
            present.append(o.id)
        else:
            oid = present.pop(int(rng.integers(len(present))))
            for pl in planners:
                pl.remove_obstacle(oid)
        yield step


@pytest.mark.parametrize("robot, ball_constant", [(False, None), (True, None), (False, 30.0), (True, 30.0)])
@pytest.mark.parametrize("seed", range(2))
def test_batch_and_queue_repairs_agree_at_epsilon_zero(seed, robot, ball_constant):
    """With the default ball constant r stays at delta for most of the churn; with 30 it is below delta
    from about 150 nodes on, so that culling (of edges longer than r) runs at every repair."""
    obs, a, b = _pair(seed, robot, ball_constant)
    for step in _churn(obs, (a, b), np.random.default_rng(50 + seed)):
        for pl in (a, b):
            pl.reduce_inconsistency(full=True)
        sa, sb = _state(a), _state(b)
        assert np.array_equal(sa[0], sb[0]), f"step {step}: parents differ at {np.flatnonzero(sa[0] != sb[0])[:8]}"
        assert np.allclose(sa[1], sb[1], rtol=1e-12, atol=1e-12, equal_nan=False), f"step {step}: g differs"
        assert np.allclose(sa[2], sb[2], rtol=1e-12, atol=1e-12), f"step {step}: lmc differs"
        diff = sorted(sa[3] ^ sb[3])
        assert not diff, f"step {step}: culled sets differ at (node, culled neighbour) {diff[:8]}"
        assert sa[4] == sb[4], f"step {step}: the graphs differ"


@pytest.mark.parametrize("seed", range(2))
def test_the_robot_sees_the_same_cost_without_a_full_drain(seed):
    """With a robot the queue repair stops once v_bot is consistent: g(v_bot) must already agree,
    and after growth resumes and the queues are drained the two trees must be the same."""
    obs, a, b = _pair(seed, robot=True)
    for step in _churn(obs, (a, b), np.random.default_rng(70 + seed)):
        ca, cb = a.path_cost(), b.path_cost()
        assert (ca is None) == (cb is None) and (ca is None or abs(ca - cb) <= 1e-9 * max(1.0, ca)), (step, ca, cb)
    for pl in (a, b):
        pl.reduce_inconsistency(full=True)
    sa, sb = _state(a), _state(b)
    assert np.array_equal(sa[0], sb[0]) and np.allclose(sa[1], sb[1]) and sa[3] == sb[3] and sa[4] == sb[4]
