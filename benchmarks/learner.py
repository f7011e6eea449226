"""Time the learners: one episode of the paper's learner on paper-vi-b-game, a batch, the consistent learner.

Reported (median of repeats, after a warm-up that compiles the numba kernel):

* one 10 s episode of the paper's learner at dt = 1e-3 (the closed loop: plant + learner, compiled,
  and stepped from Python), and its real-time factor (simulated seconds per wall second);
* a batch of 256 games stepping together in the compiled loop (the Figure 5 sweep's mode);
* ``rrtqx-verify learn paper-vi-b-game --learner consistent --episodes 8`` (one run).

The last line is ``RATIO episode_realtime_factor=...`` (10 s over the episode's wall time).

Run: ``python benchmarks/learner.py [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from rrtqx.closed_loop import run_paper_episode
from rrtqx.disturbance import Disturbance
from rrtqx.game import learner_config, run_game
from rrtqx.learning.paper import PaperLearner
from rrtqx.plant import LinearPlant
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
    t0 = time.perf_counter()
    run_game(sc, "consistent", 8, seed=0)
    cons = time.perf_counter() - t0
    T = sc.problem.T
    print(f"{'case':58s} {'wall [s]':>9s} {'sim s / wall s':>15s}")
    print(f"{'paper learner, one 10 s episode (compiled closed loop)':58s} {one:9.3f} {T / one:15.1f}")
    print(f"{'paper learner, one 10 s episode (stepped from Python)':58s} {one_py:9.3f} {T / one_py:15.1f}")
    print(f"{'paper learner, one episode with Figure 2 histories':58s} {hist:9.3f} {T / hist:15.1f}")
    print(f"{'paper learner, 256 games in one batch':58s} {batch:9.3f} {256 * T / batch:15.1f}")
    print(f"{'consistent learner, 8 episodes (learn + solve)':58s} {cons:9.3f} {8 * T / cons:15.1f}")
    print(f"RATIO episode_realtime_factor={T / one:.1f}")


if __name__ == "__main__":
    main()
