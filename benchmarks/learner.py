"""Time the learners: one episode of the paper's learner on paper-vi-b-game, a batch, the consistent learner.

Reported (median of repeats, after a warm-up that compiles the numba kernel):

* one 10 s episode of the paper's learner at dt = 1e-3 (the closed loop: plant + learner, compiled,
  and stepped from Python), and its real-time factor (simulated seconds per wall second);
* a batch of 256 games stepping together in the compiled loop (the Figure 5 sweep's mode);
* the consistent learner: ``rrtqx-verify learn paper-vi-b-game --learner consistent --episodes 8``
  (the whole command's work: 8 episodes, the critic solves, the comparison with the truth), warm,
  median of repeats; and a batch of 64 games of 8 episodes each in its compiled loop.

The last line is ``RATIO episode_realtime_factor=... consistent_8ep_s=...`` (10 s over the paper
learner's episode wall time; the consistent learner's 8-episode ``learn`` wall time).

Run: ``python benchmarks/learner.py [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from rrtqx.sim.closed_loop import run_paper_episode
from rrtqx.sim.disturbance import Disturbance
from rrtqx.sim.game import learner_config, run_game
from rrtqx.learning.paper import PaperLearner
from rrtqx.sim.plant import LinearPlant
from rrtqx.scenario import load_scenario


def _setup(sc, batch: int, seed: int):
    """The pieces of one episode: config, plant, learner, disturbance, initial states."""
    cfg = learner_config(sc)
    p = sc.problem
    plant = LinearPlant(p.A, p.B, p.F, cfg.dt)
    lrn = PaperLearner(cfg, batch=batch, rng=np.random.default_rng(seed))
    dist = Disturbance.from_spec(sc.disturbance, p.q, batch)
    x = np.tile(sc.game.x0 - sc.game.x_r, (batch, 1))
    return cfg, plant, lrn, dist, x


def episode_compiled(sc, batch: int, seed: int) -> float:
    """Wall time of one episode of ``batch`` games in the compiled closed loop (no histories)."""
    cfg, plant, lrn, dist, x = _setup(sc, batch, seed)
    t0 = time.perf_counter()
    D = np.stack([dist(k * cfg.dt) for k in range(cfg.steps)])
    run_paper_episode(lrn, plant, x, D, keep_history=False)
    return time.perf_counter() - t0


def episode(sc, batch: int, seed: int) -> float:
    """Wall time of one episode of ``batch`` games, stepped from Python (no histories kept)."""
    cfg, plant, lrn, dist, x = _setup(sc, batch, seed)
    t0 = time.perf_counter()
    lrn.reset(x.copy())
    for k in range(cfg.steps):
        u = lrn.control()
        d = dist(k * cfg.dt)
        x = plant.step(x, u, d)
        lrn.observe(x, u, d)
    return time.perf_counter() - t0


def consistent_learn(sc, seed: int) -> float:
    """Wall time of ``rrtqx-verify learn SC --learner consistent --episodes 8`` (in process)."""
    from rrtqx_verify.checks.learn import learn_summary

    t0 = time.perf_counter()
    learn_summary(sc, "consistent", 8, seed=seed)
    return time.perf_counter() - t0


def consistent_batch(sc, batch: int, seed: int) -> float:
    """Wall time of 8 episodes of ``batch`` games of the consistent learner in its compiled loop."""
    from rrtqx.sim.closed_loop import run_consistent_horizon
    from rrtqx.learning.consistent import ConsistentLearner

    cfg = learner_config(sc)
    p = sc.problem
    plant = LinearPlant(p.A, p.B, p.F, cfg.dt)
    lrn = ConsistentLearner(cfg, batch=batch, rng=np.random.default_rng(seed))
    dist = Disturbance.from_spec(sc.disturbance, p.q, batch)
    x = np.tile(sc.game.x0 - sc.game.x_r, (batch, 1))
    t0 = time.perf_counter()
    D = np.stack([dist(k * cfg.dt) for k in range(cfg.steps)])
    for ep in range(8):
        run_consistent_horizon(lrn, plant, x, D, probe=ep < 7, keep_history=False)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    sc = load_scenario("paper-vi-b-game")
    episode(sc, 1, 0)  # warm-up (numba compile / cache load)
    episode_compiled(sc, 1, 0)
    one = statistics.median(episode_compiled(sc, 1, s) for s in range(args.repeats))
    one_py = statistics.median(episode(sc, 1, s) for s in range(args.repeats))
    hist = statistics.median(run_game(sc, "paper", 1, seed=s).wall_time_s for s in range(args.repeats))
    batch = statistics.median(episode_compiled(sc, 256, s) for s in range(max(1, args.repeats // 2)))
    consistent_learn(sc, 0)  # warm-up
    cons = statistics.median(consistent_learn(sc, s) for s in range(args.repeats))
    consistent_batch(sc, 2, 0)
    cons_b = statistics.median(consistent_batch(sc, 64, s) for s in range(max(1, args.repeats // 2)))
    T = sc.problem.T
    print(f"{'case':58s} {'wall [s]':>9s} {'sim s / wall s':>15s}")
    print(f"{'paper learner, one 10 s episode (compiled closed loop)':58s} {one:9.3f} {T / one:15.1f}")
    print(f"{'paper learner, one 10 s episode (stepped from Python)':58s} {one_py:9.3f} {T / one_py:15.1f}")
    print(f"{'paper learner, one episode with Figure 2 histories':58s} {hist:9.3f} {T / hist:15.1f}")
    print(f"{'paper learner, 256 games in one batch':58s} {batch:9.3f} {256 * T / batch:15.1f}")
    print(f"{'consistent learner, learn --episodes 8 (run, solves, truth)':58s} {cons:9.3f} {8 * T / cons:15.1f}")
    print(f"{'consistent learner, 64 games x 8 episodes in one batch':58s} {cons_b:9.3f} {64 * 8 * T / cons_b:15.1f}")
    print(f"RATIO episode_realtime_factor={T / one:.1f} consistent_8ep_s={cons:.3f}")


if __name__ == "__main__":
    main()
