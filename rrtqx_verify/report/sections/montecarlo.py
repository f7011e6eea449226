"""Report section ``montecarlo``: paper-vi-b's Monte-Carlo trials (Figure 4) with static and vanishing
trees, the sweep of Figure 5, zero control and the oracle on the same worlds, and Table I."""

from __future__ import annotations

import time

import numpy as np

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Claim, Context, Report, fmt

__all__ = ["run", "NAVIGATION_SIZES"]

#: Sizes of the navigation experiments: (Monte-Carlo trials, theta steps, beta steps) per mode.
NAVIGATION_SIZES = {"quick": (4, 24, 10), "full": (30, 72, 40)}


def run(rep: Report, ctx: Context) -> None:
    """Monte-Carlo (Figure 4), the sweep (Figure 5), the baselines and Table I."""
    out_dir, seed, mode = ctx.out_dir, ctx.seed, ctx.mode
    from rrtqx.experiments.montecarlo import run_montecarlo, with_dynamic
    from rrtqx.experiments.plots import save_figure4, save_figure5
    from rrtqx.experiments.sweep import run_sweep

    trials, nth, nbe = NAVIGATION_SIZES[mode]
    sc = load_scenario("paper-vi-b")
    nav_sec = rep.sections.setdefault("navigation", {"single": None, "figures": []})
    figs = nav_sec["figures"]
    t0 = time.perf_counter()
    mc = run_montecarlo(sc, trials, seed=seed, executor="process", workers=2, keep_history=out_dir is not None)
    rep.timing["navigation.montecarlo"] = time.perf_counter() - t0
    hist = mc.pop("histories", None)
    if out_dir is not None and hist is not None:
        save_figure4(hist, out_dir / "figure4.png", mc["totals"]["min_clearance"],
                     title=f"{trials} Monte-Carlo trials, d = 0.3 sin t")
        figs.append("figure4.png")
    t0 = time.perf_counter()
    mcv = run_montecarlo(with_dynamic(sc, "vanish"), trials, seed=seed, executor="process", workers=2)
    rep.timing["navigation.montecarlo_vanish"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    sw = run_sweep(sc, theta_steps=nth, beta_steps=nbe, seed=seed, executor="process", workers=2)
    rep.timing["navigation.sweep"] = time.perf_counter() - t0
    if out_dir is not None:
        save_figure5(sw, out_dir / "figure5.png")
        figs.append("figure5.png")
    for d in (mc, mcv, sw):
        d.pop("timing", None)
    an = sw.get("analysis", {})
    nav_sec.update({"montecarlo": mc["totals"], "montecarlo_vanish": mcv["totals"],
                    "sweep": {"theta_steps": nth, "beta_steps": nbe, "analysis": an}})
    T, V = mc["totals"], mcv["totals"]
    rep.claims.append(Claim(
        id="figure4.collision_free", reference="Section VI-B, Figures 3 and 4",
        claim="all Monte-Carlo trials are collision-free with d = 0.3 sin t (30 of 30)", paper="30 / 30",
        reproduced=(f"{T['collision_free']} / {T['trials']} collision-free, {T['reached_goal']} reached; with vanishing "
                    f"trees {V['collision_free']} / {V['trials']}, {V['reached_goal']} reached; least clearance "
                    f"{T['min_clearance']:.3f} (static trees, Figure 4), {V['min_clearance']:.3f} (vanishing)"),
        verdict=("REPRODUCED" if T["collision_free"] == T["trials"] == T["reached_goal"] and V["collision_free"] == V["trials"]
                 else "NOT REPRODUCED"),
        evidence=(f"rrtqx montecarlo paper-vi-b --trials {trials} (and --dynamic vanish); the plant runs in the error "
                  f"coordinates of (1) per BVP (with the absolute dynamics the rover cannot hold a waypoint away from the "
                  f"origin: u = -B^+ A x_r is 20 per unit of position); A is Hurwitz, so the error decays even with u = 0")))
    sp = an.get("spearman_beta_vs_mean")
    ratio = an.get("ratio_top_to_bottom_quarter_beta")
    rep.claims.append(Claim(
        id="figure5.beta", reference="Section VI-C, Figure 5; Remark 6",
        claim="D_rob^kin decreases as beta approaches 1", paper="decreases",
        reproduced=f"Spearman(beta, mean over theta) = {fmt(sp)}, top/bottom quarter ratio {fmt(ratio)} ({nth} x {nbe} runs)",
        verdict=("REPRODUCED" if (sp is not None and sp <= -0.5 and ratio is not None and ratio < 0.8)
                 else "WEAK" if (sp is not None and sp < 0) else "NOT REPRODUCED"),
        evidence="rrtqx sweep fig5 (fresh random weights per run, as in VI-B)"))
    harm = an.get("theta_harmonic_power_share") or {}
    low = sum(v for k, v in harm.items() if k in ("1", "2") and v is not None)
    rep.claims.append(Claim(
        id="figure5.theta", reference="Section VI-C, Figure 5",
        claim="D_rob^kin changes periodically with theta", paper="periodic",
        reproduced=f"share of the theta-variance in harmonics 1-2: {low:.2f}; corr. with a 180-degree shift "
                   f"{fmt(an.get('corr_with_180deg_shift_beta_mean_profile'))}",
        verdict="REPRODUCED" if low > 0.5 else "NOT REPRODUCED",
        evidence="with per-run random weights the weight noise dominates the theta profile; with common weights "
                 "(rrtqx sweep fig5 --weights common) harmonics 1 and 2 carry most of it"))
    _paper_navigation_baselines(rep, sc, trials, seed, sw)
    rep.claims.append(Claim(
        id="table1.rrtqx", reference="Table I",
        claim="RRT-Q∞^X: approximate energy optimality, real-time, intermittent feedback, model-free, bounded "
              "disturbances, dynamic environments, relaxed PE",
        paper="all", reproduced=(f"model-free by construction (import wall tested); intermittent ({_single(nav_sec, 'control_updates')} "
                                 f"updates in {_single(nav_sec, 'sim_time')} s); real time: real-time factor timing.navigation.real_time_factor; "
                                 f"collision-free under d = 0.3 sin t "
                                 f"and vanishing trees; relaxed PE: see remark5; optimality: see figure2.convergence"),
        verdict="INCONSISTENT" if any(c.id == "figure2.convergence" and c.verdict == "NOT REPRODUCED" for c in rep.claims)
        else "CONSISTENT",
        evidence="the learner of Section IV does not converge to the saddle point (fixed-point residuals), and the "
                 "buffer rank of Remark 5 leaves Lambda singular, so 'approximate energy optimality' and 'relaxed PE' "
                 "do not hold for the printed learner; " + rep.sections["navigation"]["baselines_note"]))


def _single(nav_sec: dict, key: str):
    s = nav_sec.get("single")
    return "—" if not s else (f"{s[key]:.0f}" if isinstance(s[key], float) else s[key])


def _paper_navigation_baselines(rep: Report, sc, trials: int, seed: int, sw: dict) -> None:
    """paper-vi-b's navigation with zero control and the oracle beside the learner, on the same worlds."""
    from rrtqx_verify.checks.navigation import (
        CONTROLLERS,
        run_navigation_check,
        zero_control_kinodynamic_distance,
    )

    t0 = time.perf_counter()
    res = run_navigation_check(sc, CONTROLLERS, trials, seed, executor="process", workers=2)
    rep.timing["navigation.baselines"] = time.perf_counter() - t0
    T = {c: res[c]["totals"] for c in CONTROLLERS}
    zk = zero_control_kinodynamic_distance(sc, np.asarray(sw["theta_deg"], float))
    nav = rep.sections["navigation"]
    nav["baselines"] = {c: T[c] for c in CONTROLLERS}
    nav["baselines"]["zero_does_as_well"] = res.get("zero_does_as_well")
    nav["baselines"]["cost_ratio_learner_to_oracle"] = res.get("cost_ratio_learner_to_oracle")
    nav["sweep"]["zero_control_max_kinodynamic_distance"] = zk
    L, Z = T["learner"], T["zero"]
    nav["baselines_note"] = (
        f"on paper-vi-b zero control reaches the goal in {Z['reached_goal']}/{Z['trials']} trials, collision-free in "
        f"{Z['collision_free']}/{Z['trials']} (the learner: {L['reached_goal']}, {L['collision_free']}), at a game cost of "
        f"{Z['total_cost']:.4g} against the learner's {L['total_cost']:.4g}; the error plant supplies an uncounted "
        f"feed-forward input of energy {L['feedforward_energy']:.3g} against the learner's {L['input_energy']:.3g}")
    rep.claims.append(Claim(
        id="figure4.learner_needed", reference="Section VI-B, Figures 3 and 4",
        claim="the collision-free navigation is the learner's doing (the rover would not get there without it)",
        paper="implied", reproduced=(f"zero control: {Z['collision_free']}/{Z['trials']} collision-free, {Z['reached_goal']} "
                                     f"reached, game cost {Z['total_cost']:.4g} (learner {L['total_cost']:.4g})"),
        verdict="NOT REPRODUCED" if res.get("zero_does_as_well") or Z["reached_goal"] >= L["reached_goal"] else "REPRODUCED",
        evidence=(nav["baselines_note"] + f"; in Figure 5's setup zero control has D_rob^kin <= {zk:.2g} for every "
                  f"theta: the map is the learner's own deviation. rrtqx-verify navigate paper-vi-b --trials {trials}")))
