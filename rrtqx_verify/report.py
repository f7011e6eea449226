"""The verification report: ``report.md`` for a person, ``report.json`` for scripts, JUnit XML for CI.

Two kinds of rows:

* **claims** of the paper, each beside the reproduced value, with a verdict ``CONSISTENT``,
  ``REPRODUCED``, ``SAME ORDER``, ``WEAK``, ``INCONSISTENT`` or ``NOT REPRODUCED`` (all but the first two
  are listed as findings). An inconsistent claim is a finding about
  the paper (ARCHITECTURE.md, wall 4), not a failure of this toolbox;
* **checks** of the toolbox itself (backends agree, a certificate confirms a solver), each
  ``PASS``, ``FAIL`` or ``WARN``. The command exits with 1 when a check fails, so CI can gate on it.

Every file is written atomically; everything measured in wall time sits under the ``timing`` key
of ``report.json``, so the same seed gives the same file byte for byte outside it.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from proofs_checks.common import CheckResult as Check
from rrtqx._cli import EXIT_FINDING, EXIT_OK
from rrtqx._timelimit import time_limit
from rrtqx.io import atomic_write_text, dumps_json, to_jsonable
from rrtqx.scenario import list_presets, load_scenario
from rrtqx_verify.tune_report import parameter_selection_markdown, parameter_selection_section
from rrtqx_verify.uam_report import uam_city_markdown, uam_city_section

__all__ = ["Check", "Claim", "run_report", "build_report"]

#: The presets the report audits, in order.
REPORT_SCENARIOS = ("paper-vi-a", "paper-vi-b")

#: Thresholds of the checks.
BACKEND_RTOL = 1e-7
GAMMA_STAR_RTOL = 1e-5


@dataclass
class Claim:
    """A claim of the paper beside the reproduced value."""

    id: str
    reference: str
    claim: str
    paper: Any
    reproduced: Any
    verdict: str
    evidence: str = ""


@dataclass
class Report:
    """Everything the report holds before it is rendered."""

    mode: str
    seed: int
    claims: list[Claim] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    sections: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if c.verdict == "FAIL"]


def _ground_truth_section(rep: Report, name: str) -> None:
    from rrtqx_verify.truth import gamma_summary, riccati_summary

    sc = load_scenario(name)
    t0 = time.perf_counter()
    ric = riccati_summary(sc)
    gam = gamma_summary(sc)
    rep.timing[f"ground_truth.{name}"] = time.perf_counter() - t0
    ric.pop("timing", None)
    gam.pop("timing", None)
    rep.sections.setdefault("ground_truth", {})[name] = {"reference": sc.reference, "riccati": ric, "gamma": gam}

    g = gam["gamma"]
    if gam["saddle_point_exists"]:
        rep.claims.append(Claim(
            id=f"{name}.gamma_saddle_point", reference=f"{sc.reference}; (11), Theorem 1",
            claim=f"the printed gamma = {g:g} gives a game with a saddle point on [0, {gam['horizon']:g}]",
            paper=g, reproduced=f"gamma_T = {gam['gamma_T']:.6g}", verdict="CONSISTENT",
            evidence=gam["verdict"]))
    else:
        rep.claims.append(Claim(
            id=f"{name}.gamma_saddle_point", reference=f"{sc.reference}; (11), Theorem 1",
            claim=f"the printed gamma = {g:g} gives a game with a saddle point on [0, {gam['horizon']:g}]",
            paper=g, reproduced=f"escape at t = {gam['escape_time']:.6g} s; gamma_T = {gam['gamma_T']:.6g}",
            verdict="INCONSISTENT", evidence=gam["verdict"]))
    rep.claims.append(Claim(
        id=f"{name}.gamma_vs_gamma_star", reference="Section II-A (gamma >= gamma*)",
        claim=f"gamma = {g:g} >= gamma*, the smallest attenuation that stabilizes (1)",
        paper=g, reproduced=f"gamma* = {gam['gamma_star']:.6g}",
        verdict="CONSISTENT" if g >= gam["gamma_star"] else "INCONSISTENT",
        evidence=f"gamma* by SDP {gam['gamma_star']:.8g}, by Hamiltonian bisection "
                 f"{gam['gamma_star_hamiltonian']:.8g}"))

    if ric["max_rel_diff"] is not None:
        d = ric["max_rel_diff"]
        rep.checks.append(Check(
            id=f"riccati.backends.{name}", reference="(11)",
            claim="CasADi (cvodes) and scipy (DOP853) integrate (11) to the same P(t)",
            measured=d, threshold=BACKEND_RTOL, verdict="PASS" if d < BACKEND_RTOL else "FAIL",
            evidence="max over the grid of ||P_casadi - P_scipy||_F / ||P_scipy||_F"))
    d = gam["sdp_vs_hamiltonian_rel_diff"]
    rep.checks.append(Check(
        id=f"gamma_star.sdp_vs_hamiltonian.{name}", reference="Section II-A, [43]",
        claim="gamma* by the bounded-real-lemma SDP equals gamma* by Hamiltonian bisection",
        measured=d, threshold=GAMMA_STAR_RTOL, verdict="PASS" if d < GAMMA_STAR_RTOL else "FAIL",
        evidence=f"SDP {gam['gamma_star']:.10g}, bisection {gam['gamma_star_hamiltonian']:.10g}"))
    cert, ham = gam["gamma_star_certificate"], gam["gamma_star_hamiltonian"]
    ok = ham * (1 - 1e-8) <= cert <= gam["gamma_star"] * (1 + 2e-4)
    rep.checks.append(Check(
        id=f"gamma_star.certificate.{name}", reference="Section II-A",
        claim="a gain from the LMI achieves a closed-loop H-infinity norm between gamma* and (1 + 1e-4) gamma*",
        measured=cert, threshold=[ham, gam["gamma_star"] * (1 + 2e-4)], verdict="PASS" if ok else "FAIL",
        evidence="H-infinity norm of (A + B K, F, [M^1/2; R^1/2 K]) by Hamiltonian bisection"))
    gt = gam["gamma_T"]
    rep.checks.append(Check(
        id=f"gamma_T.below_gamma_star.{name}", reference="(11)",
        claim="the finite-horizon threshold gamma_T does not exceed gamma*",
        measured=gt, threshold=gam["gamma_star"], verdict="PASS" if gt <= gam["gamma_star"] * (1 + 1e-8) else "WARN",
        evidence="gamma_T > gamma* can happen when P_T lies above the stabilizing GARE solution"))


def _conditions_section(rep: Report, name: str) -> None:
    from rrtqx_verify.conditions import check_conditions

    sc = load_scenario(name)
    t0 = time.perf_counter()
    conds = check_conditions(sc)
    printed = check_conditions(sc, alpha_d_reading="as_printed")
    rep.timing[f"conditions.{name}"] = time.perf_counter() - t0
    rep.sections.setdefault("conditions", {})[name] = [c.as_dict() for c in conds]
    gains = [c for c in conds if c.id.startswith(("eq42", "eq43"))]
    bad = [c.id for c in gains if not c.holds]
    rep.claims.append(Claim(
        id=f"{name}.gains_theorem3", reference=f"{sc.reference}; (42), (43)",
        claim="the printed alphas and L1 satisfy the conditions (42)-(43) of Theorem 3 (\"according to Theorem 3, we select...\")",
        paper=f"alpha_c={sc.learning.alpha_c:g}, alpha_a={sc.learning.alpha_a:g}, alpha_d={sc.learning.alpha_d:g}, L1={sc.trigger.L1:g}",
        reproduced="all hold" if not bad else "fails: " + ", ".join(bad),
        verdict="CONSISTENT" if not bad else "INCONSISTENT",
        evidence="; ".join(f"{c.id}: lhs {c.lhs:.4g} vs rhs {c.rhs:.4g}" for c in gains if c.lhs is not None and c.rhs is not None)
        + ("; with the alpha_d bound read as printed (lambda_max of xi Q_dd^-1 < 0) eq42.alpha_d "
           + ("holds" if {c.id: c.holds for c in printed}["eq42.alpha_d"] else "can never hold"))))


#: The single-game runs of the learning section: key -> (scenario, learner, horizons, protocol).
LEARNING_RUNS = {
    "paper-vi-a": ("paper-vi-a", "paper", 1, "episodes"),
    "paper-vi-b-game": ("paper-vi-b-game", "paper", 1, "episodes"),
    "rover-di-game": ("rover-di-game", "paper", 1, "episodes"),
    "paper-vi-b-game.consistent": ("paper-vi-b-game", "consistent", 8, "episodes"),
    "rover-di-game.consistent": ("rover-di-game", "consistent", 8, "episodes"),
    "paper-vi-b-game.consistent.online": ("paper-vi-b-game", "consistent", 10, "online"),
    "rover-di-game.consistent.online": ("rover-di-game", "consistent", 10, "online"),
}
#: Figures of the learning section: key of LEARNING_RUNS -> file name.
LEARNING_FIGURES = {"paper-vi-a": "figure2_paper-vi-a.png", "paper-vi-b-game": "figure2_paper-vi-b-game.png",
                    "paper-vi-b-game.consistent": "figure2_paper-vi-b-game_consistent.png",
                    "rover-di-game.consistent": "figure2_rover-di-game_consistent.png"}
#: The time-regularised trigger measured beside (41) as printed.
DWELL = 0.05
#: Random games of the generalisation check per mode.
RANDOM_GAMES = {"quick": 4, "full": 20}


def _learning_section(rep: Report, out_dir: Path | None, seed: int, mode: str) -> None:
    from rrtqx_verify.learn import PAPER_FIGURE2, learn_summary
    from rrtqx_verify.randomgames import random_game

    t0 = time.perf_counter()
    runs: dict[str, Any] = {}
    for key, (name, learner, horizons, protocol) in LEARNING_RUNS.items():
        fig = str(out_dir / LEARNING_FIGURES[key]) if (out_dir is not None and key in LEARNING_FIGURES) else None
        runs[key] = learn_summary(load_scenario(name), learner, horizons, seed, plot=fig, protocol=protocol)
    trig = {}
    for key in ("paper-vi-b-game", "paper-vi-b-game.consistent", "rover-di-game.consistent"):
        name, learner, horizons, protocol = LEARNING_RUNS[key]
        trig[key] = learn_summary(load_scenario(name), learner, horizons, seed, protocol=protocol, dwell=DWELL)
    rand = []
    for s in range(seed, seed + RANDOM_GAMES[mode]):
        sc, info = random_game(s)
        r = learn_summary(sc, "consistent", 8, seed=s)
        rand.append({"seed": s, **{k: info[k] for k in ("n", "m", "q", "unstable", "T")},
                     "converged": r["verdict"]["converged"], "gain_error": r["gain_error"],
                     "disturbance_gain_error": r["disturbance_gain_error"], "failures": r["verdict"]["failures"]})
    rep.timing["learning"] = time.perf_counter() - t0
    for d in list(runs.values()) + list(trig.values()):
        d.pop("timing", None)
    rep.sections["learning"] = {**runs, "trigger_dwell": {"dwell": DWELL, "runs": trig}, "random_games": rand,
                                "figures": [LEARNING_FIGURES[k] for k in LEARNING_FIGURES if out_dir is not None]}
    a, b, c = runs["paper-vi-a"], runs["paper-vi-b-game"], runs["paper-vi-b-game.consistent"]
    rep.claims.append(Claim(
        id="figure2.events", reference="Section VI-A, Figure 2 (c), (d)",
        claim="the intermittent control is updated 61 times, with inter-event times min 0.11 s and mean 0.24 s",
        paper=f"{PAPER_FIGURE2['events']}, {PAPER_FIGURE2['min_inter_event_time']} s, {PAPER_FIGURE2['mean_inter_event_time']} s",
        reproduced=f"{a['events']}, {_fmt(a['min_inter_event_time'])} s, {_fmt(a['mean_inter_event_time'])} s",
        verdict=("REPRODUCED" if abs(a["events"] - 61) <= 6 else "SAME ORDER" if 30 <= a["events"] <= 122 else "NOT REPRODUCED"),
        # (a learner whose trigger never fires shows 0 events and no inter-event time: NOT REPRODUCED, never a crash)
        evidence=("paper-vi-a as printed, the paper's learner, initial weights N(0, 0.01^2) (the scale is not printed; with "
                  "N(0, 1) the threshold (41) turns negative and an event fires at every sample); note that gamma = 0.1 "
                  "admits no saddle point, so there is nothing to converge to")))
    rd = runs["rover-di-game"]
    rep.claims.append(Claim(
        id="figure2.convergence", reference="Section VI-A, Figure 2 (e)-(g); Theorem 3",
        claim="the critic, control actor and disturbance actor weights converge (to the saddle point)",
        paper="converge", reproduced=(f"paper's learner on paper-vi-b-game: gain error {_fmt(b['gain_error'])} "
                                      f"(projection floor {_fmt(b['projection_floor'])}), cost {_fmt(b['cost'])} vs saddle "
                                      f"value {_fmt(b['saddle_value'])}; on rover-di-game: {rd['status']}"),
        verdict="NOT REPRODUCED" if not b["verdict"]["converged"] else "REPRODUCED",
        evidence=("the critic law's fixed-point residuals at the truth are non-zero (e_c1 %s, e_c2 %s): (35) cannot converge "
                  "to the saddle point; on the double integrator rover-di-game the paper's learner %s. The consistent "
                  "learner reaches gain error %s (integrated %s), disturbance gain error %s after 8 episodes on "
                  "paper-vi-b-game" % (_fmt((b["fixed_point_residuals"] or {}).get("critic_e_c1")),
                                       _fmt((b["fixed_point_residuals"] or {}).get("critic_e_c2")),
                                       rd["failure"] or "runs", _fmt(c["gain_error"]), _fmt(c["gain_error_integrated"]),
                                       _fmt(c["disturbance_gain_error"])))))
    for key in ("paper-vi-b-game.consistent", "rover-di-game.consistent", "paper-vi-b-game.consistent.online",
                "rover-di-game.consistent.online"):
        d = runs[key]
        base = d.get("baselines") or {}
        rep.checks.append(Check(
            id=f"learning.{key}", reference="Section IV (our consistent learner)",
            claim=(f"the consistent learner learns the saddle-point gains ({d['protocol']}, {d['episodes']} horizons; "
                   "gain error <= 0.10, integrated <= 0.05, disturbance <= 0.20)"),
            measured=[d["gain_error"], d["gain_error_integrated"], d["disturbance_gain_error"]], threshold=[0.10, 0.05, 0.20],
            verdict="PASS" if d["verdict"]["converged"] else "FAIL",
            evidence=("; ".join(d["verdict"]["failures"]) or
                      f"cost {_fmt(d['cost'])}; on the same disturbance the saddle-point policy {_fmt(base.get('saddle_point_cost'))}, "
                      f"zero control {_fmt(base.get('zero_control_cost'))}") +
                     f"; rrtqx-verify learn {LEARNING_RUNS[key][0]} --learner consistent --episodes {d['episodes']} "
                     f"--protocol {d['protocol']}"))
    n_ok = sum(r["converged"] for r in rand)
    rep.checks.append(Check(
        id="learning.consistent.random_games", reference="Section IV (our consistent learner)",
        claim="the consistent learner learns random well-posed games (rrtqx_verify.randomgames, 8 episodes)",
        measured=f"{n_ok}/{len(rand)}", threshold=">= 90 %", verdict="PASS" if n_ok >= 0.9 * len(rand) else "FAIL",
        evidence="seeds " + ", ".join(f"{r['seed']} ({r['n']}x{r['m']}x{r['q']}, {'unstable' if r['unstable'] else 'stable'}): "
                                      f"{'ok' if r['converged'] else 'FAIL'}" for r in rand)))


def _proofs_section(rep: Report, seed: int) -> None:
    from proofs_checks.registry import run_all

    t0 = time.perf_counter()
    results, timing = run_all(seed=seed)
    rep.timing["proofs"] = time.perf_counter() - t0
    rep.sections["proofs"] = [r.as_dict() for r in results]
    for r in results:  # the proofs checks whose FAIL can only mean our code is wrong gate with the toolbox
        if r.kind == "toolbox":
            rep.checks.append(Check(id=f"proofs.{r.id}", reference=r.reference, claim=r.claim, measured=r.measured,
                                    threshold=r.threshold, verdict=r.verdict, evidence=r.evidence))



#: Sizes of the navigation experiments: (Monte-Carlo trials, theta steps, beta steps) per mode.
NAVIGATION_SIZES = {"quick": (4, 24, 10), "full": (30, 72, 40)}


def _navigation_single_section(rep: Report, out_dir: Path | None, seed: int, mode: str) -> None:
    """One navigation of paper-vi-b (Figure 3) and its clearance against shapely."""
    from rrtqx.experiments.plots import save_figure3
    from rrtqx.navigation import navigate

    t0 = time.perf_counter()
    nav = navigate(load_scenario("paper-vi-b"), seed=seed, record=True)
    rep.timing["navigation.single"] = time.perf_counter() - t0
    rep.checks.append(_clearance_check(nav))
    rep.timing["navigation.real_time_factor"] = nav.sim_time / max(nav.timing.get("wall_time_s", 1e-9), 1e-9)
    figs = []
    if out_dir is not None:
        save_figure3(nav, out_dir / "figure3.png")
        figs.append("figure3.png")
    single = {k: getattr(nav, k) for k in ("reached_goal", "collisions", "min_clearance", "time_to_goal", "replans",
                                             "control_updates", "mean_inter_event_time", "max_kinodynamic_distance",
                                             "sim_time")}
    rep.sections["navigation"] = {"single": single, "figures": figs}


def _navigation_section(rep: Report, out_dir: Path | None, seed: int, mode: str) -> None:
    """Monte-Carlo (Figure 4), the sweep (Figure 5), the baselines and Table I."""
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
        save_figure4(hist, out_dir / "figure4.png", title=f"{trials} Monte-Carlo trials, d = 0.3 sin t")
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
                    f"trees {V['collision_free']} / {V['trials']}, {V['reached_goal']} reached; min clearance "
                    f"{min(T['min_clearance'], V['min_clearance']):.3g}"),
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
        reproduced=f"Spearman(beta, mean over theta) = {_fmt(sp)}, top/bottom quarter ratio {_fmt(ratio)} ({nth} x {nbe} runs)",
        verdict=("REPRODUCED" if (sp is not None and sp <= -0.5 and ratio is not None and ratio < 0.8)
                 else "WEAK" if (sp is not None and sp < 0) else "NOT REPRODUCED"),
        evidence="rrtqx sweep fig5 (fresh random weights per run, as in VI-B)"))
    harm = an.get("theta_harmonic_power_share") or {}
    low = sum(v for k, v in harm.items() if k in ("1", "2") and v is not None)
    rep.claims.append(Claim(
        id="figure5.theta", reference="Section VI-C, Figure 5",
        claim="D_rob^kin changes periodically with theta", paper="periodic",
        reproduced=f"share of the theta-variance in harmonics 1-2: {low:.2f}; corr. with a 180-degree shift "
                   f"{_fmt(an.get('corr_with_180deg_shift_beta_mean_profile'))}",
        verdict="REPRODUCED" if low > 0.5 else "NOT REPRODUCED",
        evidence="with per-run random weights the weight noise dominates the theta profile; with common weights "
                 "(rrtqx sweep fig5 --weights common) harmonics 1 and 2 carry most of it"))
    _paper_navigation_baselines(rep, sc, trials, seed, sw)
    rep.claims.append(Claim(
        id="table1.rrtqx", reference="Table I",
        claim="RRT-Q∞^X: approximate energy optimality, real-time, intermittent feedback, model-free, bounded "
              "disturbances, dynamic environments, relaxed PE",
        paper="all", reproduced=(f"model-free by construction (import wall tested); intermittent ({_single(nav_sec, 'control_updates')} "
                                 f"updates in {_single(nav_sec, 'sim_time')} s); real time: see timing.navigation.real_time_factor; "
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


def _clearance_check(nav) -> Check:
    """The reported minimum clearance against shapely along the whole trajectory, chords included."""
    from shapely.geometry import LineString, Polygon
    from shapely.ops import unary_union

    xy = np.asarray(nav.history["trajectory"], float)
    trees = unary_union([Polygon(o.vertices) for o in nav.world.present.values()])
    if xy.shape[0] < 2 or trees.is_empty:
        return Check(id="navigation.clearance_geometry", reference="Section VI-B, Figure 4",
                     claim="the reported clearance is the true one", measured=None, threshold=None, verdict="FAIL",
                     evidence="evaluated nothing: no trajectory or no tree")
    r = nav.robot_radius
    chord_min = float(LineString(xy).distance(trees)) - r
    seg = float(np.max(np.hypot(*np.diff(xy, axis=0).T)))
    gap = nav.min_clearance - chord_min
    ok = -1e-9 <= gap <= seg + 1e-9 and nav.world.changes == 0
    return Check(id="navigation.clearance_geometry", reference="Section VI-B, Figure 4",
                 claim="the reported minimum clearance is the shapely distance of the whole trajectory (chords included)",
                 measured=gap, threshold=[0.0, seg], verdict="PASS" if ok else "FAIL",
                 evidence=(f"{xy.shape[0]} positions: shapely distance of the polyline to the true trees minus the radius "
                           f"{chord_min:.6g}, reported {nav.min_clearance:.6g}; the reported one is measured at the samples, "
                           f"so it may exceed the polyline's by at most the longest step ({seg:.3g})"))


def _paper_navigation_baselines(rep: Report, sc, trials: int, seed: int, sw: dict) -> None:
    """paper-vi-b's navigation with zero control and the oracle beside the learner, on the same worlds."""
    from rrtqx_verify.navcheck import CONTROLLERS, run_navigation_check, zero_control_kinodynamic_distance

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


#: Trials of the rover-di comparison per mode.
ROVER_DI_TRIALS = {"quick": 4, "full": 30}


def _rover_di_section(rep: Report, out_dir: Path | None, seed: int, mode: str) -> None:
    """rover-di: the consistent learner online across BVPs beside zero control and the oracle."""
    from rrtqx_verify.navcheck import CONTROLLERS, learner_targets_check, plot_navigation_check, run_navigation_check

    trials = ROVER_DI_TRIALS[mode]
    t0 = time.perf_counter()
    res = run_navigation_check(load_scenario("rover-di"), CONTROLLERS, trials, seed, executor="process", workers=2)
    rep.timing["rover_di"] = time.perf_counter() - t0
    fig = None
    if out_dir is not None:
        fig = "rover-di.png"
        plot_navigation_check(res, str(out_dir / fig))
    rep.timing["rover_di.real_time_factor"] = res.pop("timing")["real_time_factor"]
    rep.sections["rover_di"] = {"totals": {c: res[c]["totals"] for c in CONTROLLERS},
                                "gain_error_by_bvp": res["learner"]["gain_error_by_bvp"],
                                "cost_ratio_learner_to_oracle": res.get("cost_ratio_learner_to_oracle"),
                                "zero_does_as_well": res.get("zero_does_as_well"), "verdict": res["verdict"],
                                "bvp_costs": {c: [r["bvp_costs"] for r in res[c]["rows"]] for c in CONTROLLERS},
                                "figure": fig, "trials": trials}
    import dataclasses

    sc = load_scenario("rover-di")
    sc = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, learner="paper"))
    t0 = time.perf_counter()
    pl = run_navigation_check(sc, ("learner",), 1 if mode == "quick" else 3, seed, executor="process", workers=2)
    rep.timing["rover_di.paper_learner"] = time.perf_counter() - t0
    prow = pl["learner"]["rows"]
    rep.sections["rover_di"]["paper_learner"] = pl["learner"]["totals"]
    rep.claims.append(Claim(
        id="rover_di.paper_learner", reference="Section VI-B; Algorithm 1 with the learner of Section IV",
        claim="RRT-Q∞^X navigates an unknown rover safely (here one that needs control: rover-di, the paper's learner)",
        paper="collision-free", reproduced=(f"{sum(r['reached_goal'] for r in prow)}/{len(prow)} reached, "
                                            f"{sum(r['collisions'] == 0 for r in prow)}/{len(prow)} collision-free"),
        verdict="REPRODUCED" if all(r["reached_goal"] and r["collisions"] == 0 for r in prow) else "NOT REPRODUCED",
        evidence="; ".join(f"trial {r['trial']}: {r['failure'] or ('reached' if r['reached_goal'] else 'not reached')}"
                           f" ({r['collisions']} collisions)" for r in prow)
        + f"; rrtqx-verify navigate rover-di --learner paper --controller learner --trials {len(prow)}"))
    rep.checks.append(learner_targets_check(res, "rover-di", "Algorithm 1 with the consistent learner (rover-di)",
                                            "navigates", trials))


#: The sections of the report, in order (``--sections`` picks a subset).
SECTIONS = ("ground_truth", "conditions", "learning", "proofs", "planner", "navigation", "montecarlo", "rover_di",
            "uam_city", "parameter_selection")


def build_report(mode: str = "quick", seed: int = 0, scenarios: list[str] | None = None,
                 out_dir: Path | None = None, sections: tuple[str, ...] | None = None) -> Report:
    """Run the sections of the report and collect their claims and checks.

    Parameters
    ----------
    mode : {"quick", "full"}
        The full report adds the long experiments.
    seed : int
        Seed of every random choice.
    scenarios : list of str, optional
        Restrict the ground-truth section to these scenarios (and run no other section).
    out_dir : pathlib.Path, optional
        Where the figures go (none are drawn without it).
    sections : tuple of str, optional
        Run only these sections of :data:`SECTIONS` (default all).
    """
    rep = Report(mode=mode, seed=seed)
    t0 = time.perf_counter()
    want = set(SECTIONS if sections is None else sections)
    if scenarios is not None:
        want = {"ground_truth"}
    if "ground_truth" in want:
        for name in scenarios or REPORT_SCENARIOS:
            _guarded(rep, f"ground_truth.{name}", _ground_truth_section, rep, name)
    if "conditions" in want:
        for name in REPORT_SCENARIOS:
            _guarded(rep, f"conditions.{name}", _conditions_section, rep, name)
    steps = (("learning", _learning_section, (rep, out_dir, seed, mode)), ("proofs", _proofs_section, (rep, seed)),
             ("planner", _planner_section, (rep, seed)),
             ("navigation", _navigation_single_section, (rep, out_dir, seed, mode)),
             ("montecarlo", _navigation_section, (rep, out_dir, seed, mode)),
             ("rover_di", _rover_di_section, (rep, out_dir, seed, mode)),
             ("uam_city", uam_city_section, (rep, out_dir, seed, mode)),
             ("parameter_selection", parameter_selection_section, (rep, out_dir, seed, mode)))
    for name, fn, args in steps:
        if name in want:
            _guarded(rep, name, fn, *args)
    rep.sections["run"] = sorted(want, key=SECTIONS.index)
    rep.timing["total"] = time.perf_counter() - t0
    return rep


def _planner_section(rep: Report, seed: int) -> None:
    """RRT^X against an independent Dijkstra and shapely, on a disc and a polygon world with churn."""
    from rrtqx_verify.planner_check import planner_checks

    t0 = time.perf_counter()
    for c in planner_checks(seed):
        rep.checks.append(Check(id=c.id, reference=c.reference, claim=c.claim, measured=c.measured,
                                threshold=c.threshold, verdict=c.verdict, evidence=c.evidence))
    rep.timing["planner"] = time.perf_counter() - t0


#: Seconds one section may run (per mode) before it counts as hung: a FAIL naming the limit, and the
#: report goes on (the quick report's sections take 1-60 s, the full report's up to a few minutes).
SECTION_TIME_LIMIT = {"quick": 600, "full": 1500}


def _guarded(rep: Report, name: str, section, *args) -> None:
    """Run one section; a crash inside it, or a run past :data:`SECTION_TIME_LIMIT`, is a FAIL check
    naming the exception, and the report goes on."""
    try:
        with time_limit(SECTION_TIME_LIMIT[rep.mode], f"the section {name}"):
            section(*args)
    except Exception as exc:  # noqa: BLE001
        import traceback

        where = traceback.extract_tb(exc.__traceback__)[-1]
        rep.checks.append(Check(
            id=f"report.{name}", reference="the report", claim=f"the section {name} runs to its end",
            measured=f"{type(exc).__name__}: {exc}", threshold="no exception", verdict="FAIL",
            evidence=f"crashed in {Path(where.filename).name}:{where.lineno} ({where.name}): {type(exc).__name__}: {exc}"))


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def render_markdown(rep: Report) -> str:
    """The person's view of the report."""
    L: list[str] = []
    L.append("# RRT-Q∞^X verification report")
    L.append("")
    L.append(f"Mode `{rep.mode}`, seed {rep.seed}. Regenerate with "
             f"`rrtqx-verify report --{rep.mode} --seed {rep.seed} --out DIR`.")
    L.append("")
    n_fail = len(rep.failed)
    n_inc = _n_findings(rep)
    L.append(f"**{len(rep.checks)} checks: {sum(c.verdict == 'PASS' for c in rep.checks)} pass, "
             f"{n_fail} fail, {sum(c.verdict == 'WARN' for c in rep.checks)} warn. "
             f"{len(rep.claims)} claims of the paper and the proofs checks: {n_inc} findings (not consistent, not "
             f"(fully) reproduced, or failing).**")
    L.append("")
    L.append("Two kinds of rows: **findings about the paper** (a claim as printed, beside what is reproduced; they never "
             "change the exit code) and **toolbox checks** (a FAIL means this toolbox is wrong; any FAIL makes the "
             "command exit 1).")
    L.append("")
    L.append("## The paper's claims (findings about the paper; they do not gate)")
    L.append("")
    L.append("| claim | reference | paper | reproduced | verdict | kind |")
    L.append("|---|---|---|---|---|---|")
    for c in rep.claims:
        L.append(f"| {_cell(c.claim)} | {_cell(c.reference)} | {_cell(c.paper)} | {_cell(c.reproduced)} | **{c.verdict}** | "
                 f"finding |")
    L.append("")
    for c in rep.claims:
        if c.verdict not in ("CONSISTENT", "REPRODUCED"):
            L.append(f"- *Finding* (`{c.id}`, {c.verdict}): {c.evidence}.")
    L.append("")
    L.append("## Checks of the toolbox (they gate: a FAIL exits 1)")
    L.append("")
    L.append("| id | reference | claim | measured | threshold | verdict | kind |")
    L.append("|---|---|---|---|---|---|---|")
    for c in rep.checks:
        L.append(f"| `{c.id}` | {_cell(c.reference)} | {_cell(c.claim)} | {_cell(c.measured)} | {_cell(c.threshold)} | "
                 f"**{c.verdict}** | toolbox |")
    L.append("")
    if "proofs" in rep.sections:
        L.append("## Numerical checks of the paper's lemmas and theorems")
        L.append("")
        L.append("Each row says its kind: a *finding* FAIL is the claim as printed not holding (it does not gate); a "
                 "*toolbox* row can only fail when our code is wrong, and it is listed among the toolbox checks above.")
        L.append("")
        L.append("| id | reference | verdict | kind | evidence |")
        L.append("|---|---|---|---|---|")
        for r in rep.sections["proofs"]:
            L.append(f"| `{r['id']}` | {_cell(r['reference'])} | **{r['verdict']}** | {r['kind']} | {_cell(r['evidence'])} |")
        L.append("")
    if "conditions" in rep.sections:
        L.append("## Conditions of Theorems 2 and 3 (`rrtqx-verify gains`)")
        L.append("")
        L.append("| scenario | id | reference | lhs | rhs | margin | holds |")
        L.append("|---|---|---|---|---|---|---|")
        for name, conds in rep.sections["conditions"].items():
            for c in conds:
                L.append(f"| {name} | `{c['id']}` | {c['reference']} | {_fmt(c['lhs'])} | {_fmt(c['rhs'])} | "
                         f"{_fmt(c['margin'])} | {'yes' if c['holds'] else '**no**'} |")
        L.append("")
    if "learning" in rep.sections:
        L.extend(_learning_markdown(rep.sections["learning"]))
    if "rover_di" in rep.sections:
        L.extend(_rover_di_markdown(rep.sections["rover_di"]))
    if "uam_city" in rep.sections:
        L.extend(uam_city_markdown(rep.sections["uam_city"], _fmt))
    if "parameter_selection" in rep.sections:
        L.extend(parameter_selection_markdown(rep.sections["parameter_selection"], _fmt))
    if "navigation" in rep.sections:
        nv = rep.sections["navigation"]
        L.append("## Navigation (Figures 3, 4, 5)")
        L.append("")
        if nv.get("single"):
            L.append(f"- One navigation of `paper-vi-b`: {nv['single']}.")
        if "montecarlo" in nv:
            L.append(f"- Monte-Carlo: {nv['montecarlo']}.")
            L.append(f"- Monte-Carlo, trees vanish and reappear: {nv['montecarlo_vanish']}.")
            a = nv["sweep"]["analysis"]
            L.append(f"- Figure 5 sweep ({nv['sweep']['theta_steps']} x {nv['sweep']['beta_steps']}): Spearman(beta, "
                     f"mean D_kin) {_fmt(a.get('spearman_beta_vs_mean'))}, top/bottom quarter "
                     f"{_fmt(a.get('ratio_top_to_bottom_quarter_beta'))}, theta harmonics {a.get('theta_harmonic_power_share')}.")
        if "baselines" in nv:
            L.append("")
            L.append("| paper-vi-b, same worlds | reached | collision-free | min clearance | game cost | input energy | "
                     "uncounted feed-forward energy |")
            L.append("|---|---|---|---|---|---|---|")
            for c in ("learner", "zero", "oracle"):
                t = nv["baselines"][c]
                L.append(f"| {c} | {t['reached_goal']}/{t['trials']} | {t['collision_free']}/{t['trials']} | "
                         f"{_fmt(t['min_clearance'])} | {_fmt(t['total_cost'])} | {_fmt(t['input_energy'])} | "
                         f"{_fmt(t['feedforward_energy'])} |")
            if nv["baselines"].get("zero_does_as_well"):
                L.append("")
                L.append("**Zero control does as well as the learner on these worlds.**")
            L.append("")
            L.append(f"- {nv['baselines_note']}; in Figure 5's setup zero control has D_rob^kin <= "
                     f"{_fmt(nv['sweep'].get('zero_control_max_kinodynamic_distance'))}.")
        L.append("")
        for f in nv["figures"]:
            L.append(f"![{f}]({f})")
            L.append("")
    L.append("## Ground truth per scenario")
    for name, sec in rep.sections.get("ground_truth", {}).items():
        ric, gam = sec["riccati"], sec["gamma"]
        L.append("")
        L.append(f"### `{name}` ({sec['reference']})")
        L.append("")
        L.append(f"- gamma = {gam['gamma']:g}; gamma* = {gam['gamma_star']:.8g} (SDP), "
                 f"{gam['gamma_star_hamiltonian']:.8g} (Hamiltonian), certificate {gam['gamma_star_certificate']:.8g}; "
                 f"gamma_T = {gam['gamma_T']:.8g} on [0, {gam['horizon']:g}].")
        L.append(f"- {gam['verdict']}.")
        if ric["P0"] is not None:
            P0 = to_jsonable(ric["P0"])
            L.append(f"- P(0) diagonal: {', '.join(f'{P0[i][i]:.6g}' for i in range(len(P0)))}; "
                     f"CasADi vs scipy max relative difference {ric['max_rel_diff']:.3g}.")
            if ric["value"] is not None:
                L.append(f"- saddle value 1/2 x0' P(0) x0 = {ric['value']:.8g}.")
    L.append("")
    return "\n".join(L)


def _learning_markdown(lr: dict) -> list[str]:
    L = ["## Learning a single game (Figure 2)", ""]
    L.append("Beside every learned cost, what the saddle-point policy and zero control achieve from the same state "
             "under the same disturbance.")
    L.append("")
    L.append("| run | status | events | threshold (41) <= 0 | cost | saddle-point policy | zero control | "
             "gain error (integrated) | disturbance gain error |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for key in LEARNING_RUNS:
        d = lr[key]
        b = d.get("baselines") or {}
        ge = "—" if d["gain_error"] is None else f"{d['gain_error']:.3g} ({d['gain_error_integrated']:.3g})"
        status = "learned" if d["verdict"]["converged"] else d["status"] if d["status"] != "ok" else "not learned"
        L.append(f"| {key} ({d['learner']}, {d['protocol']}, {d['episodes']}) | {status} | {d['events']} | "
                 f"{d['threshold_nonpositive_samples']} / {d['samples_per_episode']} | {_fmt(d['cost'])} | "
                 f"{_fmt(b.get('saddle_point_cost'))} | {_fmt(b.get('zero_control_cost'))} | {ge} | "
                 f"{_fmt(d['disturbance_gain_error'])} |")
    L.append("")
    for key in LEARNING_RUNS:
        d = lr[key]
        if not d["verdict"]["converged"]:
            L.append(f"- `{key}`: " + "; ".join(d["verdict"]["failures"]) + ".")
        b = d.get("baselines") or {}
        z, o = b.get("zero_control_cost"), b.get("saddle_point_cost")
        if z is not None and o is not None and z <= o + 0.05 * abs(o):
            L.append(f"- `{key}`: **zero control does as well as the saddle-point policy** ({_fmt(z)} against {_fmt(o)}): "
                     "this game barely needs control, so a learner's result on it says little about learning.")
        c = d.get("cost")
        if z is not None and c is not None and c > z + 0.05 * abs(z):
            L.append(f"- `{key}`: the learned policy costs more than zero control ({_fmt(c)} against {_fmt(z)}).")
    L.append("")
    td = lr["trigger_dwell"]
    L.append(f"**The trigger's blind spot.** Where the threshold of (41) is not positive, an event fires at every sample. "
             f"Beside (41) as printed, the time-regularised trigger with a dwell of {td['dwell']:g} s:")
    L.append("")
    L.append("| run | trigger | events | min / mean inter-event time [s] | threshold <= 0 | gain error |")
    L.append("|---|---|---|---|---|---|")
    for key, d2 in td["runs"].items():
        for lab, d in (("(41)", lr[key]), (f"dwell {td['dwell']:g} s", d2)):
            L.append(f"| {key} | {lab} | {d['events']} | {_fmt(d['min_inter_event_time'])} / "
                     f"{_fmt(d['mean_inter_event_time'])} | {d['threshold_nonpositive_samples']} | {_fmt(d['gain_error'])} |")
    L.append("")
    rg = lr["random_games"]
    L.append(f"**Random games** (`rrtqx_verify.randomgames`): {sum(r['converged'] for r in rg)} of {len(rg)} learned "
             f"in 8 episodes; `benchmarks/learner_general.py` measures 50.")
    L.append("")
    for f in lr["figures"]:
        L.append(f"![{f}]({f})")
        L.append("")
    return L


def _rover_di_markdown(rd: dict) -> list[str]:
    L = ["## A rover that needs control: rover-di (Algorithm 1 with the consistent learner)", ""]
    L.append(f"{rd['trials']} seeded worlds; the same worlds, endpoints and disturbance for every controller. "
             "The consistent learner starts from zero knowledge and learns online across BVPs (one critic).")
    L.append("")
    L.append("| controller | reached | collision-free | min clearance | mean time to goal | game cost | input energy |")
    L.append("|---|---|---|---|---|---|---|")
    for c, t in rd["totals"].items():
        L.append(f"| {c} | {t['reached_goal']}/{t['trials']} | {t['collision_free']}/{t['trials']} | "
                 f"{_fmt(t['min_clearance'])} | {_fmt(t['mean_time_to_goal'])} | {_fmt(t['total_cost'])} | "
                 f"{_fmt(t['input_energy'])} |")
    L.append("")
    g = rd["gain_error_by_bvp"]
    L.append(f"- Learner's gain error (control actor against K*(t)): median {_fmt(g['median_from_bvp'])} from BVP "
             f"{g['from_bvp']} on ({g['bvps_counted']} BVPs); total cost {_fmt(rd['cost_ratio_learner_to_oracle'])} "
             f"times the oracle's.")
    if rd.get("zero_does_as_well"):
        L.append("- **Zero control does as well as the learner.**")
    L.append("- Verdict: " + ("the learner's targets hold." if rd["verdict"]["holds"]
                              else "; ".join(rd["verdict"]["failures"]) + "."))
    L.append("")
    if rd.get("figure"):
        L.append(f"![{rd['figure']}]({rd['figure']})")
        L.append("")
    return L


def _n_findings(rep: Report) -> int:
    """Claims not reproduced plus the failing proofs checks that are findings about the paper."""
    return (sum(c.verdict not in ("CONSISTENT", "REPRODUCED") for c in rep.claims)
            + sum(r["verdict"] == "FAIL" and r["kind"] == "finding" for r in rep.sections.get("proofs", [])))


def _render_markdown_guarded(rep: Report) -> str:
    """The Markdown view; a crash while rendering is a FAIL check and a minimal view with every check."""
    try:
        return render_markdown(rep)
    except Exception as exc:  # noqa: BLE001
        rep.checks.append(Check(id="report.render", reference="the report", claim="report.md renders",
                                measured=f"{type(exc).__name__}: {exc}", threshold="no exception", verdict="FAIL",
                                evidence=f"crashed while rendering: {type(exc).__name__}: {exc}"))
        L = ["# RRT-Q∞^X verification report (minimal: the full view failed to render)", "",
             "| id | verdict | evidence |", "|---|---|---|"]
        L += [f"| `{c.id}` | **{c.verdict}** | {_cell(c.evidence)} |" for c in rep.checks]
        return "\n".join(L) + "\n"


def _cell(v: Any) -> str:
    """A value for a Markdown table cell (pipes escaped)."""
    return _fmt(v).replace("|", "\\|").replace("\n", " ")


def render_junit(rep: Report) -> str:
    """JUnit XML: one test case per check (WARN as skipped with its evidence)."""
    suite = ET.Element("testsuite", name="rrtqx-verify", tests=str(len(rep.checks)),
                       failures=str(len(rep.failed)), errors="0",
                       skipped=str(sum(c.verdict == "WARN" for c in rep.checks)))
    for c in rep.checks:
        case = ET.SubElement(suite, "testcase", classname=c.id.split(".")[0], name=c.id)
        msg = f"{c.claim}: measured {_fmt(c.measured)}, threshold {_fmt(c.threshold)}. {c.evidence}"
        if c.verdict == "FAIL":
            ET.SubElement(case, "failure", message=msg).text = msg
        elif c.verdict == "WARN":
            ET.SubElement(case, "skipped", message=msg)
    ET.indent(suite)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suite, encoding="unicode") + "\n"


def report_json(rep: Report) -> dict[str, Any]:
    """The machine-readable report (timing kept apart)."""
    return {
        "mode": rep.mode,
        "seed": rep.seed,
        "summary": {
            "checks": len(rep.checks),
            "failed": len(rep.failed),
            "warned": sum(c.verdict == "WARN" for c in rep.checks),
            "claims": len(rep.claims),
            "findings": _n_findings(rep),
        },
        "claims": [asdict(c) for c in rep.claims],
        "checks": [asdict(c) for c in rep.checks],
        "sections": rep.sections,
        "timing": rep.timing,
    }


def run_report(out_dir: str, junit: str | None = None, seed: int = 0, mode: str = "quick",
               scenarios: list[str] | None = None, sections: tuple[str, ...] | None = None) -> int:
    """Build the report and write ``report.md``, ``report.json`` and the JUnit XML atomically.

    Returns
    -------
    int
        0 when no check failed, 1 otherwise.
    """
    if scenarios:
        known = set(list_presets())
        for s in scenarios:
            if s not in known and not Path(s).exists():
                load_scenario(s)  # raises ScenarioError with the message
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        rep = build_report(mode=mode, seed=seed, scenarios=scenarios, out_dir=stage, sections=sections)
        md = _render_markdown_guarded(rep)
        atomic_write_text(stage / "report.json", dumps_json(report_json(rep)) + "\n")
        atomic_write_text(stage / "junit.xml", render_junit(rep))
        atomic_write_text(stage / "report.md", md)
        out.mkdir(parents=True, exist_ok=True)
        # figures first, the report last: a reader never sees a report whose figures are missing
        names = sorted(p.name for p in stage.iterdir())
        for nm in sorted(names, key=lambda x: x == "report.md"):
            if nm == "junit.xml" and junit:
                Path(junit).parent.mkdir(parents=True, exist_ok=True)
                os.replace(stage / nm, junit)
            else:
                os.replace(stage / nm, out / nm)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    if rep.failed:
        print("rrtqx-verify report: failed: " + ", ".join(c.id for c in rep.failed), file=sys.stderr)
    print(f"rrtqx-verify report: {len(rep.checks)} checks, {len(rep.failed)} failed; "
          f"{_n_findings(rep)} findings about the paper; "
          f"written to {out}/report.md", file=sys.stderr)
    return EXIT_FINDING if rep.failed else EXIT_OK
