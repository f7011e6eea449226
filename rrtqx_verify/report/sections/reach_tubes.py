"""Report section ``reach_tubes`` (its part is in the robustness page): the reach tube of every BVP of
one rover-di navigation at the paper's bound (:mod:`rrtqx_verify.certify.flown`).

Check (gates): ``robustness.tube.soundness``: every simulated trajectory (the flown disturbance,
sampled families, the worst one) stays inside its BVP's tube, and the worst one attains the tube's
bound. Finding: ``robustness.tube.certified_share``, the share of BVPs whose tube stays inside the
augmentation the planner used.
"""

from __future__ import annotations

import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Check, Claim, Context, Report, figure_lines, fmt
from rrtqx_verify.report.sections.robustness import BOUND

__all__ = ["run", "tube_markdown", "TUBES"]

#: The reach tubes' navigation: preset, family, sampled sequences per family and BVP.
TUBES = ("rover-di", "bangbang", 4)


def run(rep: Report, ctx: Context) -> None:
    """The tubes, their check and their finding, under ``rep.sections["robustness"]["tubes"]``."""
    t0 = time.perf_counter()
    rep.sections.setdefault("robustness", {})["tubes"] = _tubes(rep, ctx)
    rep.timing["robustness.tubes"] = time.perf_counter() - t0


def _tubes(rep: Report, ctx: Context) -> dict:
    """One rover-di navigation at the paper's bound: every BVP's tube, its verdict, its soundness."""
    from rrtqx.sim.disturbance import with_disturbance
    from rrtqx_verify.certify.flown import navigation_tubes, save_tube_figure

    name, family, per = TUBES
    sc = with_disturbance(load_scenario(name), family, BOUND)
    out = navigation_tubes(sc, ctx.seed, per_family=per, keep=ctx.out_dir is not None)
    rep.timing["robustness.tube_ms"] = out.pop("tube_ms")  # wall clock: out of the deterministic data
    if ctx.out_dir is not None:
        save_tube_figure(out, ctx.out_dir / "tubes.png")
        out.pop("result"), out.pop("plant")
        out["figure"] = "tubes.png"
    s, c = out["soundness"], out["counts"]
    ok = s["trajectories"] > 0 and s["outside"] == 0 and (s["worst_attains_min"] or 0.0) >= 1.0 - 1e-9
    cmd = f"rrtqx-verify tube {name} --seed {ctx.seed} --disturbance {family} --bound {BOUND:g} --samples {per}"
    rep.checks.append(Check(
        id="robustness.tube.soundness", reference="(7)-(8); the reach tube of each BVP as flown",
        claim="the recorded flight is reproduced by its schedule, and every simulated trajectory (flown, sampled "
              "families, the worst) stays inside its BVP's reach tube, the worst disturbance attaining the tube's bound",
        measured=[s["outside"], s["worst_attains_min"]], threshold=[0, 1.0], verdict="PASS" if ok else "FAIL",
        evidence=("evaluated nothing: no BVP had a schedule" if not s["trajectories"] else
                  f"{s['trajectories']} trajectories through {s['bvps']} BVPs of {name} under {family} at "
                  f"|d| <= {BOUND:g}; measured: trajectories outside, least share of the bound attained; {cmd}")))
    first = out["bvps"][0] if out["bvps"] else {}
    rep.claims.append(Claim(
        id="robustness.tube.certified_share", reference="Section IV; (7)-(8): the augmentation covers the deviation",
        claim=f"the augmentation (8) the planner used covers every deviation an admissible disturbance "
              f"(|d_i| <= {BOUND:g}) could cause in each BVP flown",
        paper="safe under bounded disturbances",
        reproduced=(f"{c['yes']} of {sum(c.values())} BVPs certified (no {c['no']}, unknown {c['unknown']}); "
                    f"BVP 1: tube bound {fmt(first.get('kinodynamic_bound'))} against an allowance of "
                    f"{fmt(first.get('allowed'))}"),
        verdict="REPRODUCED" if c["no"] == 0 and c["unknown"] == 0 else "NOT REPRODUCED",
        evidence=("the first BVP is planned before any kinodynamic distance was measured, so its augmentation is "
                  "the robot's radius alone; exact tubes for the flown update schedule, gains and probe, so a 'no' is "
                  "a counterexample for the controller as it acted (another disturbance would move its events); "
                  + cmd)))
    return out


def tube_markdown(t: dict) -> list[str]:
    """The tubes' paragraph, the first BVPs' verdicts and the figure."""
    c, s, n = t["counts"], t["soundness"], t["navigation"]
    L = [f"Reach tubes of every BVP of one `{t['scenario']}` navigation (seed {t['seed']}, |d_i| <= {t['bound']:g}, "
         f"exact for the update schedule, gains and probe as flown): {c['yes']} of {sum(c.values())} BVPs stay inside "
         f"the augmentation the planner used (no {c['no']}, unknown {c['unknown']}); {s['trajectories']} simulated "
         f"trajectories, {s['outside']} outside; tightness (bound over the largest sampled) median "
         f"{fmt(s['tightness_median'])}, max {fmt(s['tightness_max'])}. "
         f"The flight: reached {n['reached_goal']}, collisions {n['collisions']}, largest D_rob^kin "
         f"{fmt(n['max_kinodynamic_distance'])}.", ""]
    L.append("| BVP | steps | tube bound on (7) | flown | allowed (augmentation minus robot radius) | verdict |")
    L.append("|---|---|---|---|---|---|")
    for v in t["bvps"][:6]:
        L.append(f"| {v.get('index', -1) + 1} | {v.get('steps', '—')} | {fmt(v.get('kinodynamic_bound'))} | "
                 f"{fmt(v.get('flown'))} | {fmt(v.get('allowed'))} | {v['verdict']} |")
    if len(t["bvps"]) > 6:
        L.append(f"| ... {len(t['bvps']) - 6} more | | | | | |")
    L.append("")
    return L + (figure_lines([t["figure"]]) if t.get("figure") else [])
