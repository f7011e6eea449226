"""A batch of single-game consistent learners (rrtqx.learning.batch) computes what each computes alone, bit for
bit, with a clock per game; a fleet flies the same with its learners batched or stepped one by one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rrtqx.learning.batch import LearnerBatch, batchable
from rrtqx.learning.consistent import KERNEL_STATE, ConsistentLearner
from rrtqx.scenario import load_scenario
from rrtqx.sim.game import learner_config, make_learner
from rrtqx.sim.plant import LinearPlant

K = 3


def _pairs(cfg, seeds=(0, 1, 2)):
    """Learners to step alone and their twins (the same seeds) to step in a batch."""
    alone = [ConsistentLearner(cfg, rng=np.random.default_rng(s)) for s in seeds]
    twins = [ConsistentLearner(cfg, rng=np.random.default_rng(s)) for s in seeds]
    return alone, twins, LearnerBatch(twins)


def _fly(alone, twins, batch, plant, steps, rng, skip=None):
    """Step both groups on the same data: each game on its own clock (resets at different times), some games
    sitting some steps out; returns the events of both."""
    n, dt = plant.n, alone[0].cfg.dt
    xs = rng.normal(size=(K, n))
    for a, b, x in zip(alone, twins, xs):
        a.reset(x[None]), b.reset(x[None])
    evs_a, evs_b = [], []
    for k in range(steps):
        samples = {}
        for j, (a, b) in enumerate(zip(alone, twins)):
            if k == 40 * (j + 1):  # a new horizon, for each game at its own time
                xs[j] = rng.normal(size=n)
                a.reset(xs[j][None]), b.reset(xs[j][None])
            if skip is not None and skip(j, k):
                continue
            u = a.control()[0]
            np.testing.assert_array_equal(u, b.control()[0])
            d = 0.3 * np.sin(np.full(plant.q, 0.7 * k * dt + j))
            xs[j] = plant.step(xs[j][None], u[None], d[None])[0]
            evs_a.append(bool(a.observe(xs[j][None], u[None], d[None], dt)[0]))
            samples[j] = (xs[j].copy(), u, d)
        for j, ev in batch.observe(samples, dt).items():
            evs_b.append(ev)
        for j in samples:
            alone[j].checkpoint()
            twins[j].checkpoint()
    return evs_a, evs_b


def _assert_same(alone, twins):
    for a, b in zip(alone, twins):
        assert a.t == b.t and a.solves[0] == b.solves[0]
        for name in KERNEL_STATE + ("x_prev",):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.fixture(scope="module")
def game():
    sc = load_scenario("rover-di-game")
    p, cfg = sc.problem, learner_config(sc)
    return cfg, LinearPlant(p.A, p.B, p.F, cfg.dt)


def test_a_batch_computes_what_each_learner_computes_alone(game):
    cfg, plant = game
    alone, twins, batch = _pairs(cfg)
    ea, eb = _fly(alone, twins, batch, plant, 300, np.random.default_rng(5),
                  skip=lambda j, k: j == 1 and 100 <= k < 130)  # game 1 sits 30 steps out
    assert ea == eb and sum(ea) > 0
    assert max(lr.solves[0] for lr in alone) > 0  # the critics solved: the state the batch shares was used
    _assert_same(alone, twins)


def test_a_batch_on_one_clock_is_caught(game, monkeypatch):
    """The check can fail: a batch that gives every game the first game's clock computes something else."""
    import rrtqx.learning.batch as mod

    cfg, plant = game
    alone, twins, batch = _pairs(cfg)
    kernel = mod.consistent_observe
    monkeypatch.setattr(mod, "consistent_observe", lambda t, *a: kernel(np.full_like(t, t[0]), *a))
    _fly(alone, twins, batch, plant, 200, np.random.default_rng(5))
    with pytest.raises(AssertionError):
        _assert_same(alone, twins)


def test_only_learners_of_one_game_with_equal_constants_share_a_batch(game):
    cfg, _ = game
    one = [ConsistentLearner(cfg, rng=np.random.default_rng(s)) for s in range(2)]
    assert batchable(one)
    other = ConsistentLearner(dataclasses.replace(cfg, alpha_a=0.5 * cfg.alpha_a), rng=np.random.default_rng(0))
    assert not batchable([one[0], other])
    assert not batchable(one[:1])  # one learner is no batch
    assert not batchable([one[0], ConsistentLearner(cfg, batch=2)])
    assert not batchable([one[0], make_learner("paper", cfg, batch=1, rng=np.random.default_rng(0))])
    with pytest.raises(ValueError, match="learners"):
        LearnerBatch([one[0], other])
    beta = ConsistentLearner(cfg, rng=np.random.default_rng(0), beta=0.5)  # beta is per game: it may differ
    assert batchable([one[0], beta])


def test_a_fleet_flies_the_same_with_its_learners_batched_or_alone(monkeypatch):
    from rrtqx.experiments.montecarlo import with_navigation_overrides
    from rrtqx.navigation import fleet as fl

    sc = with_navigation_overrides(load_scenario("uam-city"), max_time=6.0)
    made = []
    real = fl._learner_batch
    monkeypatch.setattr(fl, "_learner_batch", lambda navs: made.append(real(navs)) or made[-1])
    calls = []
    real_observe = LearnerBatch.observe
    monkeypatch.setattr(LearnerBatch, "observe", lambda self, s, h: calls.append(len(s)) or real_observe(self, s, h))
    together = []
    real_act = fl._FleetRows.act
    monkeypatch.setattr(fl._FleetRows, "act", lambda self, r, n: together.append(len(r)) or real_act(self, r, n))
    batched = fl.navigate_fleet(sc, 5, 4).summary()
    assert made and made[0] is not None and max(calls) == 4  # the fleet's learners were batched, all four at once
    assert max(together) == 4  # and the four stepped in one call (line 7: control, plant, cost)
    monkeypatch.setattr(fl._FleetRows, "of", classmethod(lambda cls, navs, batch: None))
    learners_only = fl.navigate_fleet(sc, 5, 4).summary()  # batched learners, each vehicle acting alone
    monkeypatch.setattr(fl, "_learner_batch", lambda navs: None)
    alone = fl.navigate_fleet(sc, 5, 4).summary()
    for s in (batched, learners_only, alone):
        s.pop("timing")
        for v in s["vehicles"]:
            v.pop("timing")
    assert batched == alone and learners_only == alone
    assert sum(v["control_updates"] for v in alone["vehicles"]) > 0


def test_the_named_constants_are_the_kernels_arguments_in_order():
    """The batch finds the per-game constant by its name; the names are the kernel's own parameters, in the
    order of its signature, so a reordering on either side fails here rather than batching the wrong value."""
    import inspect

    from rrtqx.learning import batch
    from rrtqx.learning._consistent_kernel import consistent_observe
    from rrtqx.learning.consistent import KERNEL_CONSTS, KERNEL_STATE

    params = list(inspect.signature(consistent_observe.py_func).parameters)
    start = params.index("x_prev") + 1
    assert params[start:start + len(KERNEL_CONSTS)] == list(KERNEL_CONSTS)
    assert len(params) == start + len(KERNEL_CONSTS) + len(KERNEL_STATE)
    assert [KERNEL_CONSTS[i] for i in batch._PER_GAME_CONSTS] == ["one_minus_beta2"]


def test_a_vehicle_that_diverges_fails_alike_batched_or_alone(monkeypatch):
    """A disturbance of 1e40 hits the second vehicle after 1 s: it diverges, in the fleet's one-call step as
    when it steps alone, with the same failure and the same flights for all."""
    from rrtqx.experiments.montecarlo import with_navigation_overrides
    from rrtqx.navigation import fleet as fl

    class Blow:
        def __init__(self, d):
            self.d = d

        def __getattr__(self, name):
            return getattr(self.d, name)

        def sample(self, t, t_bvp, xbar):
            out = self.d.sample(t, t_bvp, xbar)
            return out * 1e40 if t > 1.0 else out

    def run():
        built = []
        real = fl.build_parts

        def parts(*a, **kw):
            p = real(*a, **kw)
            built.append(p)
            if len(built) == 2:
                p.disturbance = Blow(p.disturbance)
            return p

        with monkeypatch.context() as m:
            m.setattr(fl, "build_parts", parts)
            s = fl.navigate_fleet(with_navigation_overrides(load_scenario("uam-city"), max_time=3.0), 2, 3).summary()
        s.pop("timing")
        for v in s["vehicles"]:
            v.pop("timing")
        return s

    batched = run()
    monkeypatch.setattr(fl, "_learner_batch", lambda navs: None)
    alone = run()
    assert "diverged" in str(batched["vehicles"][1]) and batched == alone
