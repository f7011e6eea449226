"""``rrtqx-verify learn``: one game learned online, measured against the ground truth (Figure 2).

The summary compares the learned gains with the saddle point and ends in a ``verdict``: the
learner converged when the control actor's gain error is within ``max_gain_error`` (time
average) and ``max_integrated_error`` (integrated), and the disturbance actor's within
``max_disturbance_error``. Everything that keeps a run from that is a finding listed in
``verdict.failures`` with one line each: a threshold missed, a gain the data cannot identify, a
critic not solved yet, a divergence, a game without saddle point. Beside the learner's cost of
the last horizon, ``baselines`` gives what zero control and the saddle-point policy achieve from
the same state under the same disturbance (:mod:`rrtqx_verify.truth.baselines`).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rrtqx.errors import NoSaddlePoint
from rrtqx.sim.game import GameRun, learner_config, run_game
from rrtqx.io import save_png
from rrtqx.scenario import Scenario
from rrtqx_verify.truth.baselines import baseline_costs
from rrtqx_verify.checks.compare import compare_run, gain_errors
from rrtqx_verify.truth.riccati import solve_riccati

__all__ = ["learn_summary", "plot_figure2", "PAPER_FIGURE2", "Thresholds", "verdict_line"]

#: What Section VI-A prints for Figure 2.
PAPER_FIGURE2 = {"events": 61, "min_inter_event_time": 0.11, "mean_inter_event_time": 0.24}


@dataclass(frozen=True)
class Thresholds:
    """What counts as having learned the saddle point."""

    max_gain_error: float = 0.10
    max_integrated_error: float = 0.05
    max_disturbance_error: float = 0.20
    #: Events per sample above which a run is not called intermittent (the trigger (41) then updates the
    #: control at a large share of the samples, which is sampled-data control, not event-triggered).
    max_event_rate: float = 0.20


def _run_record(run: GameRun, scenario: Scenario, learner: str, protocol: str) -> dict[str, Any]:
    basis = run.learner_obj.basis
    basis_spec = {"constant": "constant", "legendre": f"legendre:{basis.K}", "hat": f"hat:{basis.K - 1}"}[basis.kind]
    ok = run.status == "ok"
    out: dict[str, Any] = {
        "scenario": scenario.name, "learner": learner, "protocol": protocol, "episodes": int(run.episodes),
        "status": run.status, "failure": run.failure,
        "events": run.events[-1], "events_per_episode": run.events,
        "min_inter_event_time": run.min_inter_event_time[-1], "mean_inter_event_time": run.mean_inter_event_time[-1],
        "min_inter_event_time_per_episode": run.min_inter_event_time,
        "threshold_nonpositive_samples": run.threshold_nonpositive[-1],
        "threshold_nonpositive_per_episode": run.threshold_nonpositive,
        "samples_per_episode": int(run.t.size - 1),
        "event_rate": run.events[-1] / max(int(run.t.size - 1), 1),
        "event_rate_per_episode": [e / max(int(run.t.size - 1), 1) for e in run.events],
        "imperfections": run.imperfections,
        "dwell": float(run.learner_obj.dwell),
        "cost": run.costs[-1] if ok else None, "costs_per_episode": run.costs,
        "time_basis": basis_spec, "buffer_rank": run.buffer_rank, "buffer_size": run.buffer_size,
    }
    if hasattr(run.learner_obj, "diagnostics"):
        diag = run.learner_obj.diagnostics()
        out["critic"] = diag["critic"]
        out["excitation"] = diag["excitation"]
        out["identifiable"] = {g: v["identifiable"] for g, v in diag["critic"]["groups"].items()}
        out["buffer_columns"] = diag["buffer_columns"]
    return out


def _compare(run: GameRun, sol, out: dict[str, Any]) -> None:
    keys = ("gain_error", "gain_error_integrated", "critic_gain_error", "critic_gain_error_integrated",
            "disturbance_gain_error", "disturbance_gain_error_integrated", "critic_kernel_error", "projection_floor",
            "projection_floor_integrated", "projection_floor_disturbance", "fixed_point_residuals")
    if sol is None or run.status != "ok" or run.t_w.size == 0:
        out.update({k: None for k in keys})
        return
    out.update(compare_run(run, sol, out["time_basis"]))
    if out.get("identifiable", {}).get("L") is False:  # nothing was learned of L: do not print an error for it
        out["disturbance_gain_error"] = out["disturbance_gain_error_integrated"] = None
    if run.actor_gains:
        Ks = sol.K_at(run.actor_gain_times)
        out["end_of_horizon_gain_error"] = [gain_errors(G, Ks)[0] for G in run.actor_gains]
    if run.actor_snapshots:
        Kc = sol.K_at(run.actor_gain_times[::10])
        out["gain_error_snapshots"] = [[t, gain_errors(G, Kc)[0]] for t, G in run.actor_snapshots]


def _verdict(out: dict[str, Any], th: Thresholds) -> dict[str, Any]:
    fails: list[str] = []
    if out.get("note"):
        fails.append(out["note"])
    if out["status"] != "ok":
        fails.append(out["failure"])
    crit = out.get("critic")
    if crit is not None and not crit["solved"]:
        fails.append(f"the critic is not solved: {crit['reason']}")
    if out.get("identifiable", {}).get("L") is False and "L" in (crit or {}).get("dropped", ["L"]):
        fails.append("the disturbance gain is not identifiable from the data: " + crit["groups"]["L"]["reason"])
    rate = out.get("event_rate")
    intermittent = rate is None or rate <= th.max_event_rate
    if not fails:
        for key, lim in (("gain_error", th.max_gain_error), ("gain_error_integrated", th.max_integrated_error),
                         ("disturbance_gain_error", th.max_disturbance_error)):
            v = out.get(key)
            if v is not None and v > lim:
                fails.append(f"{key} {v:.3g} > {lim:g}")
    if not intermittent:
        fails.append(f"not intermittent: events at {rate:.1%} of the samples (> {th.max_event_rate:.0%}); "
                     f"a dwell (--dwell) bounds the rate by dt/dwell")
    res = {"converged": not fails, "failures": fails, "thresholds": asdict(th), "intermittent": intermittent}
    per = out.get("end_of_horizon_gain_error")
    if per is not None:
        hits = [i + 1 for i, v in enumerate(per) if v <= th.max_gain_error]
        res["first_horizon_within_gain_threshold"] = hits[0] if hits else None
    snaps = out.get("gain_error_snapshots")
    if snaps is not None:
        res["time_within_gain_threshold"] = settling_time(snaps, th.max_gain_error)
    return res


def settling_time(snapshots: list, threshold: float) -> float | None:
    """The learning time after which the gain error stays at or below ``threshold`` (the first snapshot
    of the last run of snapshots within it), None when the last snapshot is above it."""
    t_in = None
    for t, v in snapshots:
        if v is None or v > threshold:
            t_in = None
        elif t_in is None:
            t_in = t
    return t_in


def verdict_line(out: dict[str, Any]) -> str:
    """One line saying whether the learner learned the saddle point, and if not, why."""
    head = f"{out['learner']} learner on {out['scenario']} ({out['protocol']}, {out['episodes']} horizon(s))"
    v = out["verdict"]
    if v["converged"]:
        dist = out["disturbance_gain_error"]
        return (f"{head}: learned the saddle point (gain error {out['gain_error']:.3g}, integrated "
                f"{out['gain_error_integrated']:.3g}, disturbance {'-' if dist is None else f'{dist:.3g}'})")
    return f"{head}: did not learn the saddle point: " + "; ".join(v["failures"])


def learn_summary(scenario: Scenario, learner: str = "paper", episodes: int = 1, seed: int = 0,
                  plot: str | None = None, protocol: str = "episodes", thresholds: Thresholds | None = None,
                  progress=None, **options: Any) -> dict[str, Any]:
    """Run the learner on the scenario's game and compare it with the truth.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[game]``, ``[learning]``, ``[trigger]``.
    learner : {"paper", "consistent"}
        Which learner.
    episodes : int
        Number of horizons (episodes, or horizons of the online run).
    seed : int
        Seed of every random choice.
    plot : str, optional
        Write Figure 2 (a)-(g) to this PNG file.
    protocol : {"episodes", "online"}
        See :mod:`rrtqx.sim.game`.
    thresholds : Thresholds, optional
        What counts as converged (default :class:`Thresholds`).
    progress : callable, optional
        Called with 1 after every horizon.
    **options
        :class:`~rrtqx.learning.config.LearnerConfig` fields to override (``dwell``, ...).
    """
    th = thresholds or Thresholds()
    t0 = time.perf_counter()
    run = run_game(scenario, learner=learner, episodes=episodes, seed=seed, protocol=protocol, progress=progress,
                   **options)
    t_learn = time.perf_counter() - t0
    cfg = learner_config(scenario)
    out = _run_record(run, scenario, learner, protocol)
    if scenario.name == "paper-vi-a":
        out["paper"] = dict(PAPER_FIGURE2)
    sol = None
    try:
        sol = solve_riccati(scenario.problem, np.linspace(0.0, scenario.problem.T, 2001), backend="auto")
    except NoSaddlePoint as exc:
        out["saddle_value"] = None
        _compare(run, None, out)
        out["note"] = (f"no ground truth: {exc}. The learner ran and its trigger statistics are reported; "
                       f"there is no saddle point to converge to")
    else:
        out["saddle_value"] = sol.value(scenario.game.x0 - scenario.game.x_r)
        _compare(run, sol, out)
        if run.status == "ok":
            out["baselines"] = baseline_costs(sol, run.x[0], run.d, run.t, cfg.dt)
    out["verdict"] = _verdict(out, th)
    out["timing"] = {"wall_time_s": time.perf_counter() - t0, "learning_wall_time_s": t_learn,
                     "simulated_s_per_wall_s": run.episodes * cfg.T / max(t_learn, 1e-9)}
    if plot:
        plot_figure2(run, sol, plot, title=f"{scenario.name}, learner {learner}")
    return out


def plot_figure2(run: GameRun, sol, path: str, title: str = "") -> None:
    """Figure 2 (a)-(g), and (h) the critic's gain: states, controls, error gap vs threshold, inter-event
    times, weights and gains (dashed: the saddle point, when ``sol`` is given).

    Samples where the threshold (41) is not positive are drawn as red ticks along the bottom of
    panel (c) (and counted in its legend), never clipped onto the curve.

    Parameters
    ----------
    run : GameRun
        The recorded game (last episode).
    sol : RiccatiSolution or None
        Ground truth; its gains are drawn beside the learned ones when given.
    path : str
        PNG file (written atomically).
    title : str
        Figure title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(4, 2, figsize=(11, 12))
    ax = ax.ravel()
    t = run.t
    for i in range(run.x.shape[1]):
        ax[0].plot(t, run.x[:, i], label=f"x_{i + 1} - x_r,{i + 1}")
    ax[0].set_title("(a) states x - x_r")
    ax[0].set_ylabel("state")
    for j in range(run.u.shape[1]):
        ax[1].plot(t[1:], run.u[:, j], label=f"u_{j + 1}")
    ax[1].set_title("(b) controls u")
    ax[1].set_ylabel("input")
    for a_ in ax[:2]:
        a_.legend(fontsize=7, ncol=2)
    pos = run.threshold > 0
    gap = np.where(run.gap > 0, run.gap, np.nan)
    ax[2].semilogy(t[1:], gap, label="||e||^2 (2)")
    ax[2].semilogy(t[1:], np.where(pos, run.threshold, np.nan), label="threshold (41)")
    if (~pos).any():
        lo = np.nanmin(np.concatenate([gap[np.isfinite(gap)], run.threshold[pos], [1.0]]))
        ax[2].plot(t[1:][~pos], np.full(int((~pos).sum()), lo), "|", color="red", ms=8,
                   label=f"threshold <= 0 ({int((~pos).sum())} samples)")
    ax[2].legend(fontsize=7)
    ax[2].set_title("(c) error gap and threshold")
    ax[2].set_ylabel("||e||^2 and threshold")
    ev = run.event_times
    if ev.size:
        iet = np.diff(np.concatenate([[0.0], ev]))
        ax[3].stem(ev, iet)
    ax[3].set_title(f"(d) inter-event times ({ev.size} events)")
    ax[3].set_ylabel("time since the last event [s]")
    nw = len(run.t_w)
    truth = sol is not None and nw > 0
    if nw:
        ax[4].plot(run.t_w, run.Wc.reshape(nw, -1), lw=0.7)
        ax[5].plot(run.t_w, run.K_actor.reshape(nw, -1), lw=0.9)
        ax[6].plot(run.t_w, run.L_actor.reshape(nw, -1), lw=0.9)
        ax[7].plot(run.t_w, run.K_critic.reshape(nw, -1), lw=0.9)
        if truth:
            for a_, G in ((ax[5], sol.K_at(run.t_w)), (ax[6], sol.L_at(run.t_w)), (ax[7], sol.K_at(run.t_w))):
                a_.plot(run.t_w, G.reshape(nw, -1), "k--", lw=0.8)
    ax[4].set_title("(e) critic weights W_c")
    ax[4].set_ylabel("weight (one line per entry)")
    for a_, head, star, what in ((ax[5], "(f) control actor gain -W_a' mu", "K*", "learned gain entries"),
                                  (ax[6], "(g) disturbance actor gain W_d' xi", "L*", "learned gain entries"),
                                  (ax[7], "(h) control gain read off the critic", "K*", "critic's gain entries")):
        a_.set_title(head + (f" (dashed: {star})" if truth else ""))
        a_.set_ylabel("gain entry")
        handles = [Line2D([], [], color="tab:blue", lw=0.9, label=f"{what} (one colour each)")]
        if truth:
            handles.append(Line2D([], [], color="black", ls="--", lw=0.8, label=f"{star}, the saddle point"))
        a_.legend(handles=handles, fontsize=7)
    for a in ax:
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    save_png(fig, path, dpi=90)
