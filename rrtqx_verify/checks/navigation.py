"""``rrtqx-verify navigate``: the same navigations with the learner, zero control and the oracle.

Every controller drives the same worlds from the same seeds (trial i uses the i-th child of
``SeedSequence(seed)``, and every controller sees the same forest, endpoints, planner samples and
disturbance), so their results stand side by side:

* reached, collisions, minimum clearance, time to goal;
* the game cost (3) accumulated per BVP (running cost over the BVP plus ``1/2 xbar'P(T)xbar`` at its
  end) and in total, the energy ``int |u|^2`` of the applied input and, with the error plant, of the
  feed-forward input ``-B^+ A x_r`` that the error coordinates supply without counting it;
* for a learner, its gain error per BVP: the control actor's gain over the game clock [0, T] at the
  end of the BVP against ``K*(t)`` of the ground truth (time-averaged relative error, as ``learn``);
* the comparison: the learner's total cost against the oracle's, and whether zero control does as
  well as the learner (said plainly when it does).

The verdict checks the learner's claims: no collision, the goal reached in at least
``min_reached_share`` of the trials, a median gain error of at most ``max_gain_error`` from BVP
``from_bvp`` on, and a total cost within ``max_cost_ratio`` of the oracle's.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.experiments.executors import map_tasks
from rrtqx.io import save_png
from rrtqx.navigation import GAIN_GRID_POINTS, navigate
from rrtqx.scenario import Scenario
from rrtqx_verify.checks.compare import gain_errors
from rrtqx_verify.truth.oracle import OracleFactory
from rrtqx_verify.truth.riccati import solve_riccati

__all__ = ["CONTROLLERS", "NavigationTargets", "run_navigation_check", "verify_trial", "plot_navigation_check"]

CONTROLLERS = ("learner", "zero", "oracle")

#: Fields of a navigation summary kept in a row.
ROW_FIELDS = ("reached_goal", "collisions", "min_clearance", "time_to_goal", "sim_time", "bvps", "bvp_timeouts",
              "total_cost", "input_energy", "feedforward_energy", "max_kinodynamic_distance", "control_updates",
              "controller", "trees_placed", "trees_requested", "status", "failure")


@dataclass(frozen=True)
class NavigationTargets:
    """What the learner's navigation must achieve (issue targets for rover-di)."""

    min_reached_share: float = 0.98
    max_gain_error: float = 0.10
    from_bvp: int = 5
    max_cost_ratio: float = 1.15


def _spec(name: str):
    if name not in CONTROLLERS:
        raise ParameterError(f"--controller: expected one of {', '.join(CONTROLLERS)}, all; found {name!r}")
    return OracleFactory() if name == "oracle" else name


def verify_trial(task: tuple) -> dict:
    """One navigation: ``task = (scenario, controller, index, seed_sequence, vary_endpoints, K_star)``.

    Returns a row with the summary fields, the cost and end of every BVP, and (learners) the gain
    error of every BVP against ``K_star`` (the truth on the gain grid).
    """
    scenario, name, index, ss, vary, K_star = task
    r = navigate(scenario, ss, vary_endpoints=vary, record=False, controller=_spec(name),
                 record_gains=name == "learner")
    s = r.summary()
    row: dict[str, Any] = {"trial": index, **{k: s[k] for k in ROW_FIELDS}}
    row["bvp_costs"] = [b["cost"] for b in r.bvp_records]
    row["bvp_ends"] = [b["end"] for b in r.bvp_records]
    if name == "learner":
        errs = []
        for b in r.bvp_records:
            G = np.asarray(b.get("gain_table"), float)
            errs.append(gain_errors(G, K_star)[0] if G.ndim == 3 and G.size else None)
        row["bvp_gain_errors"] = errs
        crit = r.learner.get("critic") if r.learner else None
        row["critic_solved"] = None if crit is None else crit["solved"]
    row["timing"] = s["timing"]
    return row


def _totals(rows: list[dict]) -> dict:
    n = len(rows)
    ttg = [r["time_to_goal"] for r in rows if r["time_to_goal"] is not None]
    return {"trials": n, "reached_goal": sum(r["reached_goal"] for r in rows),
            "diverged": sum(r["status"] == "diverged" for r in rows),
            "collision_free": sum(r["collisions"] == 0 for r in rows),
            "min_clearance": float(min(r["min_clearance"] for r in rows)),
            "mean_time_to_goal": float(np.mean(ttg)) if ttg else None,
            "total_cost": float(sum(r["total_cost"] for r in rows)),
            "input_energy": float(sum(r["input_energy"] for r in rows)),
            "feedforward_energy": float(sum(r["feedforward_energy"] for r in rows)),
            "max_kinodynamic_distance": float(max(r["max_kinodynamic_distance"] for r in rows))}


def _gain_by_bvp(rows: list[dict], from_bvp: int) -> dict:
    per: dict[int, list[float]] = {}
    for r in rows:
        for k, e in enumerate(r.get("bvp_gain_errors") or []):
            if e is not None:
                per.setdefault(k + 1, []).append(e)
    late = [e for k, v in per.items() if k >= from_bvp for e in v]
    return {"median_by_bvp": {str(k): statistics.median(v) for k, v in sorted(per.items())},
            "median_from_bvp": statistics.median(late) if late else None, "from_bvp": from_bvp,
            "bvps_counted": len(late)}


def _comparison(res: dict, th: NavigationTargets) -> dict:
    out: dict[str, Any] = {}
    L, Z, O = (res.get(k) for k in CONTROLLERS)
    if L and O:
        out["cost_ratio_learner_to_oracle"] = L["totals"]["total_cost"] / max(O["totals"]["total_cost"], 1e-300)
    if L and Z:
        lt, zt = L["totals"], Z["totals"]
        out["zero_does_as_well"] = bool(zt["reached_goal"] >= lt["reached_goal"] and zt["collision_free"] >= lt["collision_free"]
                                        and zt["total_cost"] <= 1.05 * lt["total_cost"])
        out["zero_reached_goal"] = zt["reached_goal"]
    fails: list[str] = []
    if L:
        t, n = L["totals"], L["totals"]["trials"]
        if t["diverged"]:
            fails.append(f"learner: diverged in {t['diverged']} of {n} trials")
        if t["collision_free"] < n:
            fails.append(f"learner: {n - t['collision_free']} of {n} trials collide")
        if t["reached_goal"] < th.min_reached_share * n:
            fails.append(f"learner: reached the goal in {t['reached_goal']} of {n} trials (< {th.min_reached_share:.0%})")
        g = L.get("gain_error_by_bvp", {}).get("median_from_bvp")
        if g is None:
            fails.append(f"learner: no gain to compare from BVP {th.from_bvp} on")
        elif g > th.max_gain_error:
            fails.append(f"learner: median gain error {g:.3g} > {th.max_gain_error:g} from BVP {th.from_bvp} on")
        r = out.get("cost_ratio_learner_to_oracle")
        if r is not None and r > th.max_cost_ratio:
            fails.append(f"learner: total cost {r:.3g} x the oracle's > {th.max_cost_ratio:g}")
    out["verdict"] = {"holds": not fails, "failures": fails, "targets": asdict(th)}
    return out


def run_navigation_check(scenario: Scenario, controllers=CONTROLLERS, trials: int = 1, seed: int = 0, *,
                         executor: str = "process", workers: int = 2, scheduler: str | None = None,
                         targets: NavigationTargets | None = None, progress=None, trial: int | None = None) -> dict:
    """Navigate ``trials`` seeded worlds with each controller and compare them.

    The seeding rule of every navigation command: one trial flies the root ``seed`` between the scenario's
    endpoints (as ``rrtqx navigate``); more fly trial k on :func:`~rrtqx.experiments.montecarlo.trial_seed`
    (k) with drawn endpoints (as ``rrtqx montecarlo``); ``trial = K`` flies that trial K alone.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[navigation]``, ``[learning]``, ``[trigger]``.
    controllers : sequence of {"learner", "zero", "oracle"}
        Which controllers (each on the same trials).
    trials : int
        Number of worlds (1: the root seed and the scenario's endpoints; more: Monte-Carlo with drawn endpoints).
    seed : int
        Root seed.
    executor, workers, scheduler
        See :func:`rrtqx.experiments.executors.map_tasks`.
    targets : NavigationTargets, optional
        The verdict's thresholds.
    progress : callable, optional
        Called with 1 per finished navigation.
    trial : int, optional
        Fly only this trial of a Monte-Carlo run (``trials`` is then 1).
    """
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ParameterError(f"--trials: expected a positive integer; found {trials!r}")
    th = targets or NavigationTargets()
    wall0 = time.perf_counter()
    sol = solve_riccati(scenario.problem, np.linspace(0.0, scenario.problem.T, 2001), backend="auto")
    K_star = sol.K_at(np.linspace(0.0, scenario.problem.T, GAIN_GRID_POINTS))
    from rrtqx.experiments.montecarlo import trial_seed

    if trial is not None:
        index, vary = [trial], True
    else:
        index, vary = list(range(trials)), trials > 1
    seeds = [trial_seed(seed, k) if vary else np.random.SeedSequence(seed) for k in index]
    tasks = [(scenario, c, k, ss, vary, K_star) for c in controllers for k, ss in zip(index, seeds)]
    rows = map_tasks(verify_trial, tasks, executor=executor, workers=workers, scheduler=scheduler, progress=progress)
    res: dict[str, Any] = {"scenario": scenario.name, "seed": seed, "trials": len(index), "trial_indices": index}
    timing: dict[str, Any] = {}
    for c in controllers:
        mine = [r for t, r in zip(tasks, rows) if t[1] == c]
        timing[c] = [r.pop("timing") for r in mine]
        entry: dict[str, Any] = {"totals": _totals(mine), "rows": mine}
        if c == "learner":
            entry["gain_error_by_bvp"] = _gain_by_bvp(mine, th.from_bvp)
        res[c] = entry
    res.update(_comparison(res, th))
    res["timing"] = {"wall_time_s": time.perf_counter() - wall0, "executor": executor, "workers": workers,
                     "real_time_factor": {c: [t["real_time_factor"] for t in timing[c]] for c in timing}}
    return res


def learner_targets_check(res: dict, scenario: str, reference: str, verb: str, trials: int):
    """The gating check of :func:`run_navigation_check`'s verdict on the learner (the report's rows)."""
    from rrtqx_verify.checks.result import CheckResult

    v, L = res["verdict"], res["learner"]["totals"]
    return CheckResult(
        id=f"navigation.{scenario}", reference=reference,
        claim=(f"the consistent learner {verb} {scenario} online from zero knowledge: no collision, the goal reached, "
               "gain error <= 0.10 from BVP 5, total cost within 1.15x the oracle's"),
        measured=[f"{L['collision_free']}/{L['trials']}", f"{L['reached_goal']}/{L['trials']}",
                  res["learner"]["gain_error_by_bvp"]["median_from_bvp"], res.get("cost_ratio_learner_to_oracle")],
        threshold=["all", ">= 98 %", 0.10, 1.15], verdict="PASS" if v["holds"] else "FAIL",
        evidence="; ".join(v["failures"]) or f"rrtqx-verify navigate {scenario} --trials {trials}")


def plot_navigation_check(res: dict, path: str) -> None:
    """Gain error per BVP (learner) and cost per BVP (learner and oracle, medians over trials).

    Parameters
    ----------
    res : dict
        The output of :func:`run_navigation_check`.
    path : str
        PNG file (written atomically).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    L = res.get("learner")
    if L:
        g = L["gain_error_by_bvp"]["median_by_bvp"]
        ks = [int(k) for k in g]
        ax[0].semilogy(ks, [max(g[str(k)], 1e-16) for k in ks], "o-", label="learner (median over trials)")
        ax[0].axhline(0.10, color="k", ls="--", lw=0.8, label="0.10")
        ax[0].legend()
    ax[0].set_title("gain error of the control actor per BVP")
    ax[0].set_xlabel("BVP")
    ax[0].set_ylabel("relative gain error")
    style = {"learner": dict(marker="o", ms=4, zorder=3), "zero": dict(marker=".", ms=3),
             "oracle": dict(color="k", ls="--", marker="x", ms=4, zorder=4)}
    vals = []
    for c in CONTROLLERS:
        if res.get(c):
            rows = res[c]["rows"]
            # cumulative cost along each flight, so that flights of different BVP counts compare by their
            # totals (the last point of each line is the median total cost)
            cums = [np.cumsum(r["bvp_costs"]) for r in rows if r["bvp_costs"]]
            if not cums:
                continue
            K = max(len(cu) for cu in cums)
            med = [statistics.median(cu[min(k, len(cu) - 1)] for cu in cums) for k in range(K)]
            nb = statistics.median(len(cu) for cu in cums)
            ax[1].plot(range(1, K + 1), med, label=f"{c} ({nb:g} BVPs, median over trials)", **style[c])
            vals += med
    if vals and min(vals) > 0:
        ax[1].set_yscale("log")
    elif vals:
        ax[1].set_yscale("symlog", linthresh=max(1.0, 1e-3 * max(abs(v) for v in vals)))
    ax[1].set_title("cumulative game cost along the flight")
    ax[1].set_xlabel("BVP (a flight with fewer BVPs keeps its total)")
    ax[1].set_ylabel("game cost (3) so far")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"{res['scenario']}: {res['trials']} trial(s)")
    fig.tight_layout()
    save_png(fig, path, dpi=90)


def zero_control_kinodynamic_distance(scenario: Scenario, theta_deg: np.ndarray, radius: float = 10.0,
                                      dt: float = 0.01) -> float:
    """Largest D_rob (7) with u = 0 over the single BVPs of Figure 5 (from [0, 0] to radius * [cos, sin]).

    The setup of Section VI-C (zero initial velocity, no disturbance), run with zero control: what
    the plant does on its own, beside the learner's map.
    """
    from rrtqx.navigation import kinodynamic_distance
    from rrtqx.sim.plant import LinearPlant
    from rrtqx.timegrid import step_lengths

    p = scenario.problem
    th = np.deg2rad(np.asarray(theta_deg, float))
    x = np.zeros((th.size, p.n))
    x[:, 0], x[:, 1] = -radius * np.cos(th), -radius * np.sin(th)
    x0 = x.copy()
    plant = LinearPlant(p.A, p.B, p.F, dt)
    u, d = np.zeros((th.size, p.m)), np.zeros((th.size, p.q))
    worst = 0.0
    for h in step_lengths(p.T, dt):
        x = plant.step(x, u, d, h)
        worst = max(worst, float(np.max(kinodynamic_distance(x0, x))))
    return worst
