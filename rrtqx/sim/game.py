"""One game of Section VI-A: the plant (1) in closed loop with a learner, over several horizons.

The plant runs in the error coordinates of (1), ``xbar = x - x_r``, as the paper writes the game;
:mod:`rrtqx.navigation.navigator` states how the navigation handles the absolute dynamics. This module
is the only place where the learner meets the plant: the learner gets a
:class:`~rrtqx.learning.config.LearnerConfig` built from the scenario's design constants, and
the measurements, never A, B or F.

Two protocols:

``"episodes"`` (default)
    Every episode restarts the game at ``x0 - x_r`` at t = 0; the learner's weights and replay
    buffer carry over. With several episodes the last one is the evaluation: the consistent
    learner does not probe in it.
``"online"``
    One continuous run of the plant is the only data: no resets and no exploring starts. The
    game restarts every T seconds from wherever the state is (the game clock returns to 0, as
    Algorithm 1 does between waypoints); the consistent learner probes by its own rule and
    re-solves its critic at least once per horizon.

A horizon whose state leaves ``DIVERGENCE_FACTOR * max(1, |xbar0|_inf)`` (or turns non-finite)
stops there: the run's ``status`` is ``"diverged"`` with the episode and time, and no cost or gain
is computed from it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from collections.abc import Callable
from typing import Any

import numpy as np

from rrtqx.sim.closed_loop import DIVERGENCE_FACTOR
from rrtqx.sim.disturbance import Disturbance
from rrtqx.errors import ParameterError
from rrtqx.learning.config import LearnerConfig
from rrtqx.learning.excitation import ExcitationRule
from rrtqx.sim.plant import LinearPlant
from rrtqx.sim.sensing import Imperfections
from rrtqx.scenario import Scenario
from rrtqx.timegrid import step_lengths

__all__ = ["learner_config", "make_learner", "run_game", "GameRun", "PROTOCOLS"]

PROTOCOLS = ("episodes", "online")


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
                              L1=tr.L1, upper_bar=tr.upper_bar, dwell=tr.dwell, bellman_window=lr.bellman_window)
    if lr.time_basis:
        kw["time_basis"] = lr.time_basis
    if lr.probe_scale != ExcitationRule.scale:
        kw["extra"] = {"excitation": replace(ExcitationRule(), scale=lr.probe_scale)}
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
    """What one game's closed loop produced (the last horizon's histories, every horizon's statistics).

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times of the last horizon.
    x, u, d : ndarray
        Error state (N+1, n), applied control (N, m), measured disturbance (N, q).
    gap, threshold : ndarray (N,)
        ||e||^2 of (2) and the threshold of (41) at each sample.
    event_times : ndarray
        Times of the control updates of the last horizon (the initial sample at t = 0 excluded).
    t_w : ndarray
        Times at which the gains below were sampled.
    K_actor, K_critic, L_actor, L_critic : ndarray
        ``-W_a' mu(t)`` (control gain, u = -K x), the critic's control gain, the disturbance actor
        ``W_d' xi(t)`` and the critic's disturbance gain along the last horizon.
    kernel : ndarray
        The critic's kernel Qbar_hat(t) along the last horizon.
    Wc, Wa, Wd : ndarray
        Weight histories of the last horizon (for Figure 2 (e)-(g)).
    costs : list of float or None
        Cost (3) achieved in each horizon (with the applied u and the measured d); None after a divergence.
    events, min_inter_event_time, mean_inter_event_time, threshold_nonpositive : per-horizon lists
    actor_gains : list of ndarray
        The control actor's gain on the grid ``actor_gain_times`` at the end of each horizon (both
        protocols; in the episodes protocol it is what the next episode starts from).
    actor_gain_times : ndarray
    actor_snapshots : list of (float, ndarray)
        The control actor's gain on ``actor_gain_times[::10]``, 20 times a horizon and at its end, with
        the learning time since the run began (compiled runs).
    imperfections : dict
        What the sensing, actuation and plant were (:meth:`rrtqx.sim.sensing.Imperfections.summary`),
        with the share of samples at which an input saturated.
    status : {"ok", "diverged"}
    failure : str or None
        One line saying what went wrong ("diverged in episode 3 at t = 2.1 s: |x| > 1e+06").
    wall_time_s : float
    """

    learner: str
    episodes: int
    protocol: str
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
    threshold_nonpositive: list = field(default_factory=list)
    actor_gains: list = field(default_factory=list)
    actor_gain_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    actor_snapshots: list = field(default_factory=list)
    buffer_rank: int = 0
    buffer_size: int = 0
    status: str = "ok"
    failure: str | None = None
    wall_time_s: float = 0.0
    learner_obj: Any = None
    imperfections: dict = field(default_factory=dict)


class _History:
    """The last horizon's per-sample histories and the gain/weight snapshots."""

    def __init__(self, lrn, N: int, n: int, m: int, q: int, T: float):
        self.lrn = lrn
        self.tw, self.rows = [], {k: [] for k in ("Ka", "Kc", "La", "Lc", "Ker", "Wc", "Wa", "Wd")}
        self.X = np.zeros((N + 1, n)); self.U = np.zeros((N, m)); self.D = np.zeros((N, q))
        self.gap = np.zeros(N); self.thr = np.zeros(N); self.ev_t: list[float] = []
        self.T = T

    def snap(self, tk: float) -> None:
        lrn, r = self.lrn, self.rows
        tk = min(float(tk), self.T)
        Ga, Gd = lrn.gains(tk)
        kc, lc = lrn.critic_gains(tk)
        self.tw.append(tk)
        r["Ka"].append(-Ga[0]); r["La"].append(Gd[0]); r["Kc"].append(kc[0]); r["Lc"].append(lc[0])
        r["Ker"].append(lrn.kernel(tk)[0])
        wc, wa, wd = lrn.weights()
        r["Wc"].append(wc); r["Wa"].append(wa); r["Wd"].append(wd)

    def arrays(self) -> dict:
        r = self.rows
        return {"t_w": np.array(self.tw), **{k: np.array(v) for k, v in r.items()}}


def _actor_gain_table(lrn, tw: np.ndarray) -> np.ndarray:
    """The control gain ``K = -W_a' mu(t)`` (u = -K x) on the grid ``tw``."""
    return -lrn.actor_gain_table(tw)


def _run_python(lrn, plant, x, dist, tt, hs, hist: _History | None, stride: int) -> tuple[np.ndarray, float | None]:
    """One horizon stepped from Python (the paper's learner without the compiled loop)."""
    bound = DIVERGENCE_FACTOR * max(1.0, float(np.max(np.abs(x))))
    for k in range(tt.size - 1):
        h = hs[k]
        u = lrn.control()
        dk = dist(tt[k])
        x = plant.step(x, u, dk, h)
        if not np.all(np.abs(x) <= bound):
            return x, float(tt[k + 1])
        ev = lrn.observe(x, u, dk, h)
        if hist is not None:
            hist.X[k + 1] = x[0]; hist.U[k] = u[0]; hist.D[k] = dk[0]
            hist.gap[k] = lrn.gap[0]; hist.thr[k] = lrn.threshold[0]
            if ev[0]:
                hist.ev_t.append(float(tt[k + 1]))
            if (k + 1) % stride == 0 or k + 1 == tt.size - 1:
                hist.snap(tt[k + 1])
    return x, None


class _GainRecorder:
    """The control actor's gain on a coarse grid, recorded ``per_horizon`` times a horizon (and at its end),
    with the learning time elapsed since the run began (for the time to converge)."""

    def __init__(self, lrn, grid: np.ndarray, T: float, per_horizon: int = 20):
        self.lrn, self.grid, self.T = lrn, grid, T
        self.spacing = T / per_horizon
        self.offset = 0.0
        self.next = self.spacing
        self.rows: list[tuple[float, np.ndarray]] = []

    def start(self, horizon: int) -> None:
        self.offset = horizon * self.T
        self.next = self.spacing

    def __call__(self, t: float) -> None:
        if t >= self.next - 1e-9 or t >= self.T - 1e-9:
            self.rows.append((self.offset + float(t), _actor_gain_table(self.lrn, self.grid)))
            self.next = (np.floor(t / self.spacing + 1e-9) + 1.0) * self.spacing


def _run_compiled(kind, lrn, plant, x, Dk, tt, probe, hist: _History | None, stride: int,
                  record: _GainRecorder | None = None, imperfections=None):
    """One horizon in the compiled closed loop; returns (final x, divergence time or None)."""

    def _snap(t: float) -> None:
        if hist is not None:
            hist.snap(t)
        if record is not None:
            record(t)

    snap = None if (record is None and hist is None) else _snap
    if hist is None and record is not None:
        stride = max(1, int(round(record.spacing / lrn.cfg.dt)))
    if kind == "paper":
        from rrtqx.sim.closed_loop import run_paper_episode

        out = run_paper_episode(lrn, plant, x, Dk, t0=float(tt[0]), keep_history=hist is not None,
                                snapshot=snap, stride=stride)
        xf = out["x"]
        div = None if np.isnan(out["diverged_at"][0]) else float(out["diverged_at"][0])
    else:
        from rrtqx.sim.closed_loop import run_consistent_horizon

        out = run_consistent_horizon(lrn, plant, x, Dk, t0=float(tt[0]), probe=probe,
                                     keep_history=hist is not None, snapshot=snap, stride=stride,
                                     imperfections=imperfections)
        xf = out["x"]
        div = None if np.isnan(out["diverged_at"][0]) else float(out["diverged_at"][0])
    if hist is not None:
        hist.X[:] = out["X"]; hist.U[:] = out["U"]; hist.D[:] = Dk[:, 0, :]
        hist.gap[:] = out["gap"]; hist.thr[:] = out["threshold"]
        hist.ev_t = list(tt[1:][out["events"]])
    return xf, div


def run_game(scenario: Scenario, learner: str = "paper", episodes: int = 1, seed: int = 0,
             protocol: str = "episodes", weight_stride: float = 0.01, compiled: bool = True,
             progress: Callable[[int], None] | None = None, **options: Any) -> GameRun:
    """Run the game of a scenario's ``[game]`` table with a learner, over several horizons.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[game]``, ``[learning]`` and ``[trigger]``.
    learner : {"paper", "consistent"}
        Which learner.
    episodes : int
        Number of horizons (episodes, or horizons of the online run).
    seed : int
        Seed of the weights, the probing signal and random disturbances.
    protocol : {"episodes", "online"}
        See the module docstring.
    weight_stride : float
        Spacing of the weight/gain history (seconds).
    compiled : bool
        Run the horizons in the compiled closed loop of :mod:`rrtqx.sim.closed_loop` (default; same
        numbers as the Python loop). The consistent learner always runs compiled.
    progress : callable, optional
        Called with 1 after every horizon (a progress display).
    **options
        :class:`LearnerConfig` fields to override (``extra`` for learner-specific options).

    Returns
    -------
    GameRun
    """
    if scenario.game is None:
        raise ParameterError(f"scenario {scenario.name}: running a game needs the [game] table")
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise ParameterError(f"episodes: expected a positive integer; found {episodes!r}")
    if protocol not in PROTOCOLS:
        raise ParameterError(f"protocol: expected one of {', '.join(PROTOCOLS)}; found {protocol!r}")
    t_start = time.perf_counter()
    ss = np.random.SeedSequence(seed)
    rng_learn, rng_dist, rng_noise = (np.random.default_rng(s) for s in ss.spawn(3))
    cfg = learner_config(scenario, episodes=int(episodes), **options)
    p = scenario.problem
    plant = LinearPlant(p.A, p.B, p.F, cfg.dt)
    imp = Imperfections(scenario, plant, 1, rng_noise)
    if not imp.exact and learner != "consistent":
        raise ParameterError(f"learner: noisy sensing, input limits, delay and drag ([sensing], [actuation], [plant]) "
                             f"are simulated with the consistent learner; found learner {learner!r}")
    lrn = make_learner(learner, cfg, batch=1, rng=rng_learn)
    dist = Disturbance.from_spec(scenario.disturbance, p.q, 1, rng_dist)
    tt = cfg.sample_times()
    N = tt.size - 1
    stride = max(1, int(round(weight_stride / cfg.dt)))
    tw_grid = np.unique(np.concatenate([tt[::stride], tt[-1:]]))
    x = (scenario.game.x0 - scenario.game.x_r)[None, :].astype(float)
    run: dict[str, Any] = {"costs": [], "events": [], "min_iet": [], "mean_iet": [], "nonpos": [], "actor": []}
    record = _GainRecorder(lrn, tw_grid[::10], cfg.T) if compiled or learner == "consistent" else None
    status, failure, hist = "ok", None, None
    clock = 0.0
    for ep in range(int(episodes)):
        last = ep == episodes - 1
        if protocol == "episodes":
            x = (scenario.game.x0 - scenario.game.x_r)[None, :].astype(float)
        hist = _History(lrn, N, p.n, p.m, p.q, cfg.T) if last else None
        if hist is not None:
            hist.X[0] = x[0]
            hist.snap(0.0)
        # game time in an episode; the plant's clock (continuous across horizons) in an online run
        Dk = np.stack([dist(clock + tk) for tk in tt[:-1]])
        probe = not (protocol == "episodes" and last and episodes > 1)
        if learner == "consistent" or compiled:
            record.start(ep)
            x_new, div = _run_compiled(learner, lrn, plant, x, Dk, tt, probe, hist, stride, record, imp)
        else:
            lrn.reset(x.copy(), 0.0)
            x_new, div = _run_python(lrn, plant, x, lambda tk: Dk[int(round(tk / cfg.dt))], tt,
                                     step_lengths(cfg.T, cfg.dt), hist, stride)
            if hasattr(lrn, "end_horizon"):
                lrn.end_horizon()
        clock += cfg.T if protocol == "online" else 0.0
        run["events"].append(int(lrn.events[0]))
        run["min_iet"].append(float(lrn.min_iet[0]) if lrn.events[0] else None)
        run["mean_iet"].append(float(lrn.sum_iet[0] / lrn.events[0]) if lrn.events[0] else None)
        run["nonpos"].append(int(lrn.thr_nonpos[0]))
        if div is not None:
            status = "diverged"
            failure = (f"diverged in episode {ep + 1} at t = {div:.4g} s: |x| > {DIVERGENCE_FACTOR:.0e} "
                       f"max(1, |x(0)|)")
            run["costs"].append(None)
            break
        run["costs"].append(float(lrn.C[0] + 0.5 * x_new[0] @ cfg.P_T @ x_new[0]))
        run["actor"].append(_actor_gain_table(lrn, tw_grid))
        x = x_new
        if progress is not None:
            progress(1)
    arr = hist.arrays() if hist is not None else None
    if arr is None or arr["t_w"].size == 0:  # diverged before the last horizon: empty histories
        z = np.zeros((0, p.m, p.n))
        arr = {"t_w": np.zeros(0), "Ka": z, "Kc": z, "La": np.zeros((0, p.q, p.n)), "Lc": np.zeros((0, p.q, p.n)),
               "Ker": np.zeros((0, cfg.N, cfg.N)), "Wc": np.zeros((0, 1)), "Wa": np.zeros((0, 1)), "Wd": np.zeros((0, 1))}
        hist = hist or _History(lrn, N, p.n, p.m, p.q, cfg.T)
    rank = int(lrn.buffer_rank()[0]) if hasattr(lrn, "buffer_rank") else 0
    size = int(lrn.buf_count[0]) if hasattr(lrn, "buf_count") else 0
    return GameRun(learner=learner, episodes=len(run["events"]), protocol=protocol, t=tt, x=hist.X, u=hist.U,
                   d=hist.D, gap=hist.gap, threshold=hist.thr, event_times=np.array(hist.ev_t), t_w=arr["t_w"],
                   K_actor=arr["Ka"], K_critic=arr["Kc"], L_actor=arr["La"], L_critic=arr["Lc"], kernel=arr["Ker"],
                   Wc=arr["Wc"], Wa=arr["Wa"], Wd=arr["Wd"], costs=run["costs"], events=run["events"],
                   min_inter_event_time=run["min_iet"], mean_inter_event_time=run["mean_iet"],
                   threshold_nonpositive=run["nonpos"], actor_gains=run["actor"], actor_gain_times=tw_grid,
                   actor_snapshots=record.rows if record is not None else [],
                   buffer_rank=rank,
                   buffer_size=size, status=status, failure=failure, wall_time_s=time.perf_counter() - t_start,
                   learner_obj=lrn, imperfections=imp.summary())
