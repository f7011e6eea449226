"""Report section ``navigation``: one navigation of paper-vi-b (Figure 3), its clearance checked
against shapely, and the Markdown of the whole navigation part (with :mod:`.montecarlo`'s rows)."""

from __future__ import annotations

import time

import numpy as np

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Check, Context, Report, figure_lines, fmt

__all__ = ["run", "markdown", "clearance_check"]


def run(rep: Report, ctx: Context) -> None:
    """One navigation of paper-vi-b (Figure 3) and its clearance against shapely."""
    out_dir, seed = ctx.out_dir, ctx.seed
    from rrtqx.experiments.plots import save_figure3
    from rrtqx.navigation import navigate

    t0 = time.perf_counter()
    nav = navigate(load_scenario("paper-vi-b"), seed=seed, record=True)
    rep.timing["navigation.single"] = time.perf_counter() - t0
    rep.checks.append(clearance_check(nav))
    rep.timing["navigation.real_time_factor"] = nav.sim_time / max(nav.timing.get("wall_time_s", 1e-9), 1e-9)
    figs = []
    if out_dir is not None:
        save_figure3(nav, out_dir / "figure3.png")
        figs.append("figure3.png")
    single = {k: getattr(nav, k) for k in ("reached_goal", "collisions", "min_clearance", "time_to_goal", "replans",
                                             "control_updates", "mean_inter_event_time", "max_kinodynamic_distance",
                                             "sim_time")}
    rep.sections["navigation"] = {"single": single, "figures": figs}


def clearance_check(nav) -> Check:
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


def _totals_text(t: dict) -> str:
    """A Monte-Carlo run's totals as a sentence."""
    return (f"{t['trials']} trials, {t['collision_free']} collision-free, {t['reached_goal']} reached the goal; least "
            f"clearance {fmt(t['min_clearance'])} m (mean over trials {fmt(t['mean_min_clearance'])} m); mean time to goal "
            f"{fmt(t['mean_time_to_goal'])} s; largest D_rob^kin {fmt(t['max_kinodynamic_distance'])}; "
            f"{t['control_updates']} control updates; {t['bvp_timeouts']} BVP timeouts; {t['world_changes']} world "
            f"changes; total game cost {fmt(t['total_cost'])}")


def markdown(nv: dict) -> list[str]:
    """The single navigation, the Monte-Carlo totals, the sweep and the baselines."""
    L = ["## Navigation (Figures 3, 4, 5)"]
    L.append("")
    if nv.get("single"):
        s = nv["single"]
        L.append(f"- One navigation of `paper-vi-b` (Figure 3): {'reached the goal' if s['reached_goal'] else 'did NOT reach the goal'}"
                 f" at t = {fmt(s['time_to_goal'])} s, {s['collisions']} collision(s), least clearance "
                 f"{fmt(s['min_clearance'])} m, {s['replans']} replans, {s['control_updates']} control updates (mean "
                 f"inter-event time {fmt(s['mean_inter_event_time'])} s), largest D_rob^kin {fmt(s['max_kinodynamic_distance'])}.")
    if "montecarlo" in nv:
        L.append(f"- Monte-Carlo (Figure 4): {_totals_text(nv['montecarlo'])}.")
        L.append(f"- Monte-Carlo, trees vanish and reappear: {_totals_text(nv['montecarlo_vanish'])}.")
        a = nv["sweep"]["analysis"]
        L.append(f"- Figure 5 sweep ({nv['sweep']['theta_steps']} x {nv['sweep']['beta_steps']}): Spearman(beta, "
                 f"mean D_kin) {fmt(a.get('spearman_beta_vs_mean'))}, top/bottom quarter "
                 f"{fmt(a.get('ratio_top_to_bottom_quarter_beta'))}, theta harmonics {a.get('theta_harmonic_power_share')}.")
    if "baselines" in nv:
        L.append("")
        L.append("| paper-vi-b, same worlds | reached | collision-free | min clearance | game cost | input energy | "
                 "uncounted feed-forward energy |")
        L.append("|---|---|---|---|---|---|---|")
        for c in ("learner", "zero", "oracle"):
            t = nv["baselines"][c]
            L.append(f"| {c} | {t['reached_goal']}/{t['trials']} | {t['collision_free']}/{t['trials']} | "
                     f"{fmt(t['min_clearance'])} | {fmt(t['total_cost'])} | {fmt(t['input_energy'])} | "
                     f"{fmt(t['feedforward_energy'])} |")
        if nv["baselines"].get("zero_does_as_well"):
            L.append("")
            L.append("**Zero control does as well as the learner on these worlds.**")
        L.append("")
        L.append(f"- {nv['baselines_note']}; in Figure 5's setup zero control has D_rob^kin <= "
                 f"{fmt(nv['sweep'].get('zero_control_max_kinodynamic_distance'))}.")
    L.append("")
    L.extend(figure_lines(nv["figures"]))
    return L
