"""Report section ``rover_di``: a rover that needs control (rover-di), Algorithm 1 with the consistent
learner beside zero control and the saddle-point oracle on the same worlds, and the paper's learner."""

from __future__ import annotations

import dataclasses
import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Claim, Context, Report, controller_table, fmt

__all__ = ["run", "markdown", "ROVER_DI_TRIALS"]


#: Trials of the rover-di comparison per mode.
ROVER_DI_TRIALS = {"quick": 4, "full": 30}


def run(rep: Report, ctx: Context) -> None:
    """rover-di: the consistent learner online across BVPs beside zero control and the oracle."""
    out_dir, seed, mode = ctx.out_dir, ctx.seed, ctx.mode
    from rrtqx_verify.checks.navigation import (
        CONTROLLERS,
        learner_targets_check,
        plot_navigation_check,
        run_navigation_check,
    )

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


def markdown(rd: dict) -> list[str]:
    """The controllers side by side on the same worlds, the gain error per BVP, the verdict."""
    L = ["## A rover that needs control: rover-di (Algorithm 1 with the consistent learner)", ""]
    L.append(f"{rd['trials']} seeded worlds; the same worlds, endpoints and disturbance for every controller. "
             "The consistent learner starts from zero knowledge and learns online across BVPs (one critic).")
    L.append("")
    L.extend(controller_table(rd["totals"]))
    L.append("")
    g = rd["gain_error_by_bvp"]
    L.append(f"- Learner's gain error (control actor against K*(t)): median {fmt(g['median_from_bvp'])} from BVP "
             f"{g['from_bvp']} on ({g['bvps_counted']} BVPs); total cost {fmt(rd['cost_ratio_learner_to_oracle'])} "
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
