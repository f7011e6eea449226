"""``rrtqx-verify learn``: one game learned online, measured against the ground truth (Figure 2)."""

from __future__ import annotations

import io
import time
from typing import Any

import numpy as np

from rrtqx.errors import NoSaddlePoint
from rrtqx.game import GameRun, learner_config, run_game
from rrtqx.io import atomic_write_bytes
from rrtqx.scenario import Scenario
from rrtqx_verify.compare import compare_run
from rrtqx_verify.riccati import solve_riccati

__all__ = ["learn_summary", "plot_figure2", "PAPER_FIGURE2"]

#: What Section VI-A prints for Figure 2.
PAPER_FIGURE2 = {"events": 61, "min_inter_event_time": 0.11, "mean_inter_event_time": 0.24}


def learn_summary(scenario: Scenario, learner: str = "paper", episodes: int = 1, seed: int = 0,
                  plot: str | None = None) -> dict[str, Any]:
    """Run the learner on the scenario's game and compare it with the truth.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[game]``, ``[learning]``, ``[trigger]``.
    learner : {"paper", "consistent"}
        Which learner.
    episodes : int
        Number of episodes (weights carried over).
    seed : int
        Seed of every random choice.
    plot : str, optional
        Write Figure 2 (a)-(g) to this PNG file.
    """
    t0 = time.perf_counter()
    run = run_game(scenario, learner=learner, episodes=episodes, seed=seed)
    t_learn = time.perf_counter() - t0
    cfg = learner_config(scenario)
    basis = run.learner_obj.basis
    basis_spec = "constant" if basis.kind == "constant" else f"legendre:{basis.K}"
    out: dict[str, Any] = {
        "scenario": scenario.name,
        "learner": learner,
        "episodes": int(episodes),
        "events": run.events[-1],
        "events_per_episode": run.events,
        "min_inter_event_time": run.min_inter_event_time[-1],
        "mean_inter_event_time": run.mean_inter_event_time[-1],
        "cost": run.costs[-1],
        "costs_per_episode": run.costs,
        "time_basis": basis_spec,
        "buffer_rank": run.buffer_rank,
        "buffer_size": run.buffer_size,
    }
    if scenario.name == "paper-vi-a":
        out["paper"] = dict(PAPER_FIGURE2)
    sol = None
    keys = ("gain_error", "gain_error_integrated", "critic_gain_error", "disturbance_gain_error",
            "critic_kernel_error", "projection_floor", "fixed_point_residuals")
    try:
        sol = solve_riccati(scenario.problem, np.linspace(0.0, scenario.problem.T, 2001))
    except NoSaddlePoint as exc:
        out["saddle_value"] = None
        for k in keys:
            out[k] = None
        out["note"] = (f"no ground truth: {exc}. The learner ran and its trigger statistics are reported; "
                       f"there is no saddle point to converge to.")
    else:
        out["saddle_value"] = sol.value(scenario.game.x0 - scenario.game.x_r)
        out.update(compare_run(run, sol, basis_spec))
    out["timing"] = {"wall_time_s": time.perf_counter() - t0, "learning_wall_time_s": t_learn,
                     "simulated_s_per_wall_s": episodes * cfg.T / max(t_learn, 1e-9)}
    if plot:
        plot_figure2(run, sol, plot, title=f"{scenario.name}, learner {learner}")
    return out


def plot_figure2(run: GameRun, sol, path: str, title: str = "") -> None:
    """Figure 2 (a)-(g): states, controls, error gap vs threshold, inter-event times, weights.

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

    fig, ax = plt.subplots(4, 2, figsize=(11, 12))
    ax = ax.ravel()
    t = run.t
    ax[0].plot(t, run.x)
    ax[0].set_title("(a) states x - x_r")
    ax[1].plot(t[1:], run.u)
    ax[1].set_title("(b) controls u")
    ax[2].semilogy(t[1:], np.maximum(run.gap, 1e-12), label="||e||^2 (2)")
    ax[2].semilogy(t[1:], np.maximum(run.threshold, 1e-12), label="threshold (41)")
    ax[2].legend()
    ax[2].set_title("(c) error gap and threshold")
    ev = run.event_times
    if ev.size:
        iet = np.diff(np.concatenate([[0.0], ev]))
        ax[3].stem(ev, iet)
    ax[3].set_title(f"(d) inter-event times ({ev.size} events)")
    ax[4].plot(run.t_w, run.Wc.reshape(len(run.t_w), -1), lw=0.7)
    ax[4].set_title("(e) critic weights W_c")
    kd = run.K_actor.reshape(len(run.t_w), -1)
    ax[5].plot(run.t_w, kd, lw=0.9)
    if sol is not None:
        ax[5].plot(run.t_w, sol.K_at(run.t_w).reshape(len(run.t_w), -1), "k--", lw=0.8)
    ax[5].set_title("(f) control actor gain -W_a' mu (dashed: K*)")
    ax[6].plot(run.t_w, run.L_actor.reshape(len(run.t_w), -1), lw=0.9)
    if sol is not None:
        ax[6].plot(run.t_w, sol.L_at(run.t_w).reshape(len(run.t_w), -1), "k--", lw=0.8)
    ax[6].set_title("(g) disturbance actor gain W_d' xi (dashed: L*)")
    ax[7].plot(run.t_w, run.Wa.reshape(len(run.t_w), -1), lw=0.7)
    ax[7].set_title("control actor weights W_a")
    for a in ax:
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
