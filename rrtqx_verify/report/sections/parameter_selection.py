"""Report section ``parameter_selection`` (full mode): ``rrtqx-verify tune`` on the presets.

For each of :data:`TUNE_PRESETS`, the consistent learner is tuned with the command's defaults and
the paper's learner is searched with the same budget. Checks (they gate the report):

- ``tune.<preset>``: the chosen constants hold every condition of ``gains`` (checked again here on
  the scenario written from the TOML, through :func:`~rrtqx_verify.truth.conditions.check_conditions`),
  converge at >= 19/20 held-out seeds, and fire fewer events per horizon than the preset's own
  constants on the same seeds;
- ``tune.<preset>.toml``: the scenario written from the printed TOML, run through ``learn`` at the
  first held-out seed, gives the events and gain error recorded for that seed (what is printed is
  what was measured).

Finding (does not gate): ``tune.<preset>.paper_learner``, the best the paper's learner reaches
inside the conditions (Theorems 2-3 claim it converges there).
"""

from __future__ import annotations

import math
import time
import tomllib

from rrtqx.scenario import load_scenario, parse_scenario
from rrtqx_verify.report.model import Check, Claim, Context, Report, fmt

__all__ = ["TUNE_PRESETS", "TUNE_BUDGET", "run", "markdown"]

TUNE_PRESETS = ("rover-di-game", "paper-vi-b-game")
#: the search budget per mode (None: the section does not run in that mode); the full report uses
#: the command's defaults
TUNE_BUDGET: dict[str, dict | None] = {"quick": None, "full": {}}
#: the held-out share the check asks for (19 of 20)
MIN_SHARE = 0.95


def _toml_check(preset: str, out: dict, text: str) -> Check:
    """Re-run the printed constants through ``learn`` at the first held-out seed."""
    from rrtqx_verify.checks.learn import learn_summary
    from rrtqx_verify.tune.space import scenario_constants

    row = out["chosen"]["held_out"]["rows"][0]
    sc = parse_scenario(tomllib.loads(text), origin=f"tuned {preset}")
    got = learn_summary(sc, learner=out["learner"], episodes=out["horizons"], seed=row["seed"],
                        protocol=out["protocol"])
    ev = float(sum(got["events_per_episode"]) / len(got["events_per_episode"]))
    written = scenario_constants(sc, out["learner"])
    differ = sorted(k for k, v in out["chosen"]["constants"].items() if written.get(k) != v)
    same = not differ and ev == row["events_per_horizon"] and got["gain_error"] == row["gain_error"]
    return Check(id=f"tune.{preset}.toml", reference="rrtqx-verify tune",
                 claim="the scenario written from the printed TOML holds the chosen constants and reproduces what "
                       "the search measured",
                 measured=(f"events per horizon {ev:.6g}, gain error {got['gain_error']}"
                           + (f"; constants that differ: {', '.join(differ)}" if differ else "")),
                 threshold=f"recorded: {row['events_per_horizon']:.6g}, {row['gain_error']}; the same constants",
                 verdict="PASS" if same else "FAIL",
                 evidence=f"rrtqx-verify learn TUNED.toml --learner {out['learner']} --episodes {out['horizons']} "
                          f"--seed {row['seed']}")


def _chosen_check(preset: str, out: dict, text: str) -> Check:
    from rrtqx_verify.truth.conditions import check_conditions

    cid, ref = f"tune.{preset}", "rrtqx-verify tune; Theorems 2-3 (42)-(43), Fact 1"
    claim = (f"constants chosen by simulation inside every condition converge at >= {MIN_SHARE:.0%} of "
             f"held-out seeds with fewer events per horizon than the preset's")
    if out["chosen"] is None:
        return Check(id=cid, reference=ref, claim=claim, measured="no feasible candidate", threshold=claim,
                     verdict="FAIL", evidence="; ".join(out["verdict"]["failures"]))
    conds = check_conditions(parse_scenario(tomllib.loads(text), origin=f"tuned {preset}"))
    bad = [c.id for c in conds if not c.holds]
    h, d = out["chosen"]["held_out"], out["defaults_held_out"]
    ok = not bad and h["convergence_share"] >= MIN_SHARE and h["events_per_horizon"] < d["events_per_horizon"]
    return Check(id=cid, reference=ref, claim=claim,
                 measured=(f"{h['converged']}/{h['seeds']} converged, {h['events_per_horizon']:.4g} events per horizon "
                           f"(defaults {d['converged']}/{d['seeds']}, {d['events_per_horizon']:.4g}); conditions "
                           + ("all hold" if not bad else "fail: " + ", ".join(bad))),
                 threshold=f">= {math.ceil(MIN_SHARE * h['seeds'])}/{h['seeds']}, fewer events, every condition",
                 verdict="PASS" if ok else "FAIL",
                 evidence=f"rrtqx-verify tune {preset} (seed {out['seed']}, {out['drawn']} candidates)")


def _paper_claim(preset: str, out: dict):
    b = out.get("best_reached")
    conv = out["chosen"] is not None and out["verdict"]["holds"]
    if b is None and out["chosen"] is None:
        got = "no run produced a gain to compare"
    elif out["chosen"] is not None:
        h = out["chosen"]["held_out"]
        got = f"converged at {h['converged']}/{h['seeds']} held-out seeds, gain error {h['gain_error']:.3g}"
    else:
        s = b["score"]
        got = (f"best of {out['drawn']} candidates: gain error {s['gain_error']:.3g} (integrated "
               f"{s['gain_error_integrated']:.3g}), converged at {s['converged']}/{s['seeds']} seeds")
    return Claim(id=f"tune.{preset}.paper_learner", reference="Theorems 2-3; Section IV",
                 claim="with constants inside the conditions (42)-(43), the paper's learner learns the saddle point",
                 paper="converges", reproduced=got, verdict="REPRODUCED" if conv else "NOT REPRODUCED",
                 evidence=f"rrtqx-verify tune {preset} --learner paper: " + "; ".join(out["verdict"]["failures"]))


def run(rep: Report, ctx: Context, budget: dict | None = None, presets: tuple[str, ...] = TUNE_PRESETS,
        paper: bool = True) -> None:
    """Tune the presets and record checks, the finding and the numbers in ``rep.sections``.

    ``budget`` replaces :data:`TUNE_BUDGET` (keyword arguments of :func:`~rrtqx_verify.tune.search.tune`);
    ``paper=False`` skips the paper's learner (the tests' mutants).
    """
    from rrtqx_verify.tune.output import plot_pareto, tuned_scenario_text
    from rrtqx_verify.tune.search import tune

    out_dir, seed = ctx.out_dir, ctx.seed
    kw = TUNE_BUDGET[ctx.mode] if budget is None else budget
    if kw is None:
        return
    sec = {}
    for preset in presets:
        t0 = time.perf_counter()
        out = tune(load_scenario(preset), seed=seed, min_share=MIN_SHARE, **kw)
        text = tuned_scenario_text(preset, out["chosen"]["constants"], "consistent") if out["chosen"] else ""
        rep.checks.append(_chosen_check(preset, out, text))
        if out["chosen"] is not None:
            rep.checks.append(_toml_check(preset, out, text))
        pap = tune(load_scenario(preset), learner="paper", seed=seed, min_share=MIN_SHARE, **kw) if paper else None
        if pap is not None:
            rep.claims.append(_paper_claim(preset, pap))
        rep.timing[f"parameter_selection.{preset}"] = time.perf_counter() - t0
        fig = None
        if out_dir is not None:
            fig = f"tune-{preset}.png"
            plot_pareto(out, str(out_dir / fig))
        sec[preset] = {"consistent": _slim(out), "paper": _slim(pap) if pap else None, "figure": fig}
    rep.sections["parameter_selection"] = sec


def _slim(out: dict) -> dict:
    """The result without the per-candidate list (the front and the chosen point stay)."""
    keep = {c["index"]: c for c in out["candidates"] if c["index"] in out["pareto_front"]}
    return {**{k: v for k, v in out.items() if k not in ("candidates", "timing")},
            "front": [keep.get(i, out["defaults"]) for i in out["pareto_front"]]}


def markdown(sec: dict) -> list[str]:
    """The section in report.md."""
    L = ["## Parameter selection: `rrtqx-verify tune` on the presets", ""]
    for preset, s in sec.items():
        c, p = s["consistent"], s["paper"]
        L.append(f"### `{preset}`")
        L.append("")
        if c["chosen"] is None:
            L.append(f"- Consistent learner: nothing feasible. {'; '.join(c['verdict']['failures'])}")
        else:
            h, d = c["chosen"]["held_out"], c["defaults_held_out"]
            L.append(f"- Consistent learner, {c['drawn']} candidates, {c['feasible']} feasible; on {h['seeds']} held-out "
                     f"seeds: chosen {h['converged']}/{h['seeds']} converged, {fmt(h['events_per_horizon'])} events per "
                     f"horizon, gain error {fmt(h['gain_error'])}, cost {fmt(h['learner_cost'])}; the preset's constants "
                     f"{d['converged']}/{d['seeds']}, {fmt(d['events_per_horizon'])} events, cost "
                     f"{fmt(d['learner_cost'])}; saddle-point policy {fmt(h['saddle_point_cost'])}, zero control "
                     f"{fmt(h['zero_control_cost'])}.")
            if c["chosen"].get("zero_does_as_well"):
                L.append("- **Zero control does as well as the tuned learner on these seeds.**")
            L.append("")
            L.append("```toml")
            L.append(c["chosen"]["toml"].rstrip())
            L.append("```")
        if p is not None:
            L.append(f"- Paper's learner: {'; '.join(p['verdict']['failures']) or 'converged'}.")
        L.append("")
        if s.get("figure"):
            L.append(f"![{s['figure']}]({s['figure']})")
            L.append("")
    return L
