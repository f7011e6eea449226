"""One game of Section VI-A: the plant (1) in closed loop with a learner, over one or more episodes.

The plant runs in the error coordinates of (1), ``xbar = x - x_r``, as the paper writes the game;
:mod:`rrtqx.navigation` states how the navigation handles the absolute dynamics. This module
is the only place where the learner meets the plant: the learner gets a
:class:`~rrtqx.learning.config.LearnerConfig` built from the scenario's design constants, and
the measurements, never A, B or F.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rrtqx.disturbance import Disturbance
from rrtqx.errors import ParameterError
from rrtqx.learning.config import LearnerConfig
from rrtqx.plant import LinearPlant
from rrtqx.scenario import Scenario

__all__ = ["learner_config", "make_learner", "run_game", "GameRun"]


def learner_config(scenario: Scenario, **overrides: Any) -> LearnerConfig:
    """The design constants of a scenario as a :class:`LearnerConfig` (no plant matrices).

    Parameters
    ----------
    scenario : Scenario
        Needs the ``[learning]`` and ``[trigger]`` tables.
    **overrides
        Fields of :class:`LearnerConfig` to replace (options, episodes, ...).

    Raises
    ------
    ParameterError
        The scenario lacks ``[learning]`` or ``[trigger]``.
    """
    if scenario.learning is None or scenario.trigger is None:
        raise ParameterError(f"scenario {scenario.name}: the learner needs the [learning] and [trigger] tables")
    p = scenario.problem
    lr, tr = scenario.learning, scenario.trigger
    dt = scenario.game.dt if scenario.game is not None else 1e-3
    kw: dict[str, Any] = dict(n=p.n, m=p.m, q=p.q, M=p.M, R=p.R, gamma=p.gamma, P_T=p.P_T, T=p.T, dt=dt,
                              alpha_c=lr.alpha_c, alpha_a=lr.alpha_a, alpha_d=lr.alpha_d, beta=tr.beta, L=tr.L,
                              L1=tr.L1, upper_bar=tr.upper_bar, bellman_window=lr.bellman_window)
    kw.update(overrides)
    return LearnerConfig(**kw)


def make_learner(kind: str, config: LearnerConfig, batch: int = 1, rng: np.random.Generator | None = None,
                 beta=None):
    """Build a learner by name (``"paper"`` or ``"consistent"``).

    Parameters
    ----------
    kind : str
        Learner name.
    config : LearnerConfig
        Its design constants.
    batch : int
        Number of games stepping together.
    rng : numpy.random.Generator, optional
        Random source.
    beta : float or ndarray, optional
        Per-run bandwidth parameters.
    """
    if kind == "paper":
        from rrtqx.learning.paper import PaperLearner

        return PaperLearner(config, batch=batch, rng=rng, beta=beta)
    if kind == "consistent":
        from rrtqx.learning.consistent import ConsistentLearner

        return ConsistentLearner(config, batch=batch, rng=rng, beta=beta)
    raise ParameterError(f"learner: expected 'paper' or 'consistent'; found {kind!r}")


@dataclass
class GameRun:
    """What one game's closed loop produced (the last episode's histories, all episodes' statistics).

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times of the last episode.
    x, u, d : ndarray
        Error state (N+1, n), applied control (N, m), measured disturbance (N, q).
    gap, threshold : ndarray (N,)
        ||e||^2 of (2) and the threshold of (41) at each sample.
    event_times : ndarray
        Times of the control updates of the last episode (the initial sample at t = 0 excluded).
    t_w : ndarray
        Times at which the gains below were sampled.
    K_actor, K_critic, L_actor : ndarray
        ``-W_a' mu(t)`` (control gain, u = -K x), the critic's ``Qhat_uu^-1 Qhat_ux`` and the
        disturbance actor ``W_d' xi(t)`` along the last episode.
    kernel : ndarray
        The critic's kernel Qbar_hat(t) along the last episode.
    Wc, Wa, Wd : ndarray
        Weight histories of the last episode (for Figure 2 (e)-(g)).
    costs : list of float
        Cost (3) achieved in each episode (with the applied u and the measured d).
    events, min_inter_event_time, mean_inter_event_time : per-episode lists
    wall_time_s : float
    """

    learner: str
    episodes: int
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    d: np.ndarray
    gap: np.ndarray
    threshold: np.ndarray
    event_times: np.ndarray
    t_w: np.ndarray
    K_actor: np.ndarray
    K_critic: np.ndarray
    L_actor: np.ndarray
    L_critic: np.ndarray
    kernel: np.ndarray
    Wc: np.ndarray
    Wa: np.ndarray
    Wd: np.ndarray
    costs: list = field(default_factory=list)
    events: list = field(default_factory=list)
    min_inter_event_time: list = field(default_factory=list)
    mean_inter_event_time: list = field(default_factory=list)
    buffer_rank: int = 0
    buffer_size: int = 0
    wall_time_s: float = 0.0
    learner_obj: Any = None


def run_game(scenario: Scenario, learner: str = "paper", episodes: int = 1, seed: int = 0,
             weight_stride: float = 0.01, start_spread: float | None = None, explore_time: str = "odd",
             explore_t_lo: float = 0.1, compiled: bool = True, **options: Any) -> GameRun:
    """Run the game of a scenario's ``[game]`` table with a learner, for one or more episodes.

    Each episode starts at ``x0 - x_r`` at t = 0 and runs to T; the learner's weights carry over
    between episodes. Histories are kept for the last episode.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[game]``, ``[learning]`` and ``[trigger]``.
    learner : {"paper", "consistent"}
        Which learner.
    episodes : int
        Number of episodes.
    seed : int
        Seed of the weights, the probing signal and random disturbances.
    weight_stride : float
        Spacing of the weight/gain history (seconds).
    explore_time : {"odd", "all"}
        Which exploring episodes also start at a random time in ``[explore_t_lo, 0.95] T``
        (every second one by default), so that the data hold large states near T.
    explore_t_lo : float
        Lower end of that start-time range, as a fraction of T.
    compiled : bool
        Run the paper's learner in the compiled closed loop of :mod:`rrtqx.closed_loop`
        (default; same numbers as the Python loop, about ten times faster).
    start_spread : float, optional
        Exploring starts: every episode but the last starts at ``xbar0 + spread * |xbar0| * N(0, I)/sqrt(n)``
        (default 0 for the paper's learner, 1 for the consistent learner, whose critic needs
        states in several directions at each time to identify P(t)).
    **options
        :class:`LearnerConfig` fields to override.

    Returns
    -------
    GameRun
    """
    if scenario.game is None:
        raise ParameterError(f"scenario {scenario.name}: running a game needs the [game] table")
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise ParameterError(f"episodes: expected a positive integer; found {episodes!r}")
    t0 = time.perf_counter()
    ss = np.random.SeedSequence(seed)
    rng_learn, rng_dist, rng_start = (np.random.default_rng(s) for s in ss.spawn(3))
    if start_spread is None:
        start_spread = 1.0 if learner == "consistent" else 0.0
    cfg = learner_config(scenario, episodes=int(episodes), **options)
    p = scenario.problem
    plant = LinearPlant(p.A, p.B, p.F, cfg.dt)
    lrn = make_learner(learner, cfg, batch=1, rng=rng_learn)
    dist = Disturbance.from_spec(scenario.disturbance, p.q, 1, rng_dist)
    N = cfg.steps
    dt = cfg.dt
    stride = max(1, int(round(weight_stride / dt)))
    xbar0 = (scenario.game.x0 - scenario.game.x_r)[None, :]
    run: dict[str, Any] = {"costs": [], "events": [], "min_iet": [], "mean_iet": []}
    for ep in range(int(episodes)):
        last = ep == episodes - 1
        x = xbar0.copy()
        t_start = 0.0
        if not last and start_spread > 0:
            x = x + start_spread * np.linalg.norm(xbar0) / np.sqrt(p.n) * rng_start.standard_normal(x.shape)
            if ep % 2 == 1 or explore_time == "all":  # exploring starts in time: large states near T
                t_start = float(np.round(rng_start.uniform(explore_t_lo, 0.95) * p.T / dt) * dt)
        lrn.reset(x.copy(), t_start)
        k0 = int(round(t_start / dt))
        if last:
            X = np.empty((N + 1, p.n)); X[0] = x[0]
            Uh = np.empty((N, p.m)); Dh = np.empty((N, p.q))
            gap = np.empty(N); thr = np.empty(N)
            ev_t: list[float] = []
            n_w = N // stride + 1
            tw = np.empty(n_w); Ka = np.empty((n_w, p.m, p.n)); Kc = np.empty((n_w, p.m, p.n))
            La = np.empty((n_w, p.q, p.n)); Lc = np.empty((n_w, p.q, p.n))
            Ker = np.empty((n_w, cfg.N, cfg.N))
            w0 = lrn.weights()
            Wc = np.empty((n_w,) + w0[0].shape); Wa = np.empty((n_w,) + w0[1].shape)
            Wd = np.empty((n_w,) + w0[2].shape)
            iw = 0

            def snap(tk: float) -> None:
                nonlocal iw
                Ga, Gd = lrn.gains(tk)
                kc, lc = lrn.critic_gains(tk)
                tw[iw] = tk; Ka[iw] = -Ga[0]; La[iw] = Gd[0]; Kc[iw] = kc[0]; Lc[iw] = lc[0]
                Ker[iw] = lrn.kernel(tk)[0]
                Wc[iw], Wa[iw], Wd[iw] = lrn.weights()
                iw += 1

            snap(0.0)
        if learner == "paper" and compiled:
            from rrtqx.closed_loop import run_paper_episode

            Dk = np.stack([dist(k * dt) for k in range(k0, N)]) if N > k0 else np.zeros((0, 1, p.q))
            out = run_paper_episode(lrn, plant, x, Dk, t0=t_start, keep_history=last,
                                    snapshot=(lambda tk: snap(tk)) if last else None, stride=stride)
            x = out["x"]
            if last:
                X[:] = out["X"]; Uh[:] = out["U"]; Dh[:] = Dk[:, 0, :]
                gap[:] = out["gap"]; thr[:] = out["threshold"]
                ev_t = list((np.nonzero(out["events"])[0] + 1) * dt)
        else:
            for k in range(k0, N):
                tk = k * dt
                u = lrn.control()
                dk = dist(tk)
                x = plant.step(x, u, dk)
                ev = lrn.observe(x, u, dk)
                if last:
                    X[k + 1] = x[0]; Uh[k] = u[0]; Dh[k] = dk[0]
                    gap[k] = lrn.gap[0]; thr[k] = lrn.threshold[0]
                    if ev[0]:
                        ev_t.append((k + 1) * dt)
                    if (k + 1) % stride == 0:
                        snap((k + 1) * dt)
        if hasattr(lrn, "end_episode"):  # the consistent learner solves its critic between episodes
            lrn.end_episode()
        cost = float(lrn.C[0] + 0.5 * x[0] @ cfg.P_T @ x[0])
        run["costs"].append(cost)
        run["events"].append(int(lrn.events[0]))
        run["min_iet"].append(float(lrn.min_iet[0]) if lrn.events[0] else None)
        run["mean_iet"].append(float(lrn.sum_iet[0] / lrn.events[0]) if lrn.events[0] else None)
    rank = int(lrn.buffer_rank()[0]) if hasattr(lrn, "buffer_rank") else 0
    size = int(lrn.buf_count[0]) if hasattr(lrn, "buf_count") else 0
    return GameRun(learner=learner, episodes=int(episodes), t=np.arange(N + 1) * dt, x=X, u=Uh, d=Dh, gap=gap,
                   threshold=thr, event_times=np.array(ev_t), t_w=tw[:iw], K_actor=Ka[:iw], K_critic=Kc[:iw],
                   L_actor=La[:iw], L_critic=Lc[:iw], kernel=Ker[:iw], Wc=Wc[:iw], Wa=Wa[:iw], Wd=Wd[:iw],
                   costs=run["costs"], events=run["events"], min_inter_event_time=run["min_iet"],
                   mean_inter_event_time=run["mean_iet"], buffer_rank=rank, buffer_size=size,
                   wall_time_s=time.perf_counter() - t0, learner_obj=lrn)
