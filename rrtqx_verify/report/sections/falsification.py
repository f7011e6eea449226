"""Report section ``falsification`` (its part is in the robustness page): the falsifier on rover-di
(:mod:`rrtqx_verify.falsify`).

Check (gates): ``robustness.falsifier.finds_collision``: with the augmentation switched off the
falsifier finds a collision, and the saved counterexample flown again reproduces it (it must be able to
find one). Finding: ``robustness.falsification``, what it finds with the augmentation on at the
paper's bound.
"""

from __future__ import annotations

import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Check, Claim, Context, Report, cell, figure_lines, fmt
from rrtqx_verify.report.sections.robustness import BOUND

__all__ = ["run", "falsification_markdown", "FALSIFY_OFF_BOUND", "FALSIFY_BUDGET"]

#: The falsifier's bound with the augmentation off: at 0.3 the damped rover drifts ~0.1 from its
#: segment and 23 searched signals found no collision even without the augmentation (seed 1000), so the
#: check that the falsifier can find one uses a larger admissible set.
FALSIFY_OFF_BOUND = 2.0
#: Simulations the falsifier may use, per mode: augmentation off (the gate), on (the finding).
FALSIFY_BUDGET = {"quick": (8, 1), "full": (200, 25)}


def run(rep: Report, ctx: Context) -> None:
    """Both searches, the check and the finding, under ``rep.sections["robustness"]["falsification"]``."""
    t0 = time.perf_counter()
    rep.sections.setdefault("robustness", {})["falsification"] = _falsification(rep, ctx)
    rep.timing["robustness.falsification"] = time.perf_counter() - t0


def _falsification(rep: Report, ctx: Context) -> dict:
    """The falsifier with the augmentation off (it must find a collision) and on (what it finds)."""
    import tempfile
    from pathlib import Path

    from rrtqx_verify.falsify import falsify_navigation
    from rrtqx_verify.falsify.output import plot_robustness

    off_budget, on_budget = FALSIFY_BUDGET[ctx.mode]
    sc = load_scenario("rover-di")
    with tempfile.TemporaryDirectory() as tmp:
        ce = Path(ctx.out_dir if ctx.out_dir is not None else tmp) / "counterexample.json"
        off = falsify_navigation(sc, FALSIFY_OFF_BOUND, off_budget, ctx.seed, augmentation=False, out=ce)
        off["replay"] = _replayed(sc, off, ce) if off["counterexample"] else None
    off["undisturbed"] = _undisturbed(sc, off)
    on = falsify_navigation(sc, BOUND, on_budget, ctx.seed, augmentation=True)
    figures = []
    if ctx.out_dir is not None:
        for tag, res in (("off", off), ("on", on)):
            plot_robustness(res, ctx.out_dir / f"falsifier-{tag}.png")
            figures.append(f"falsifier-{tag}.png")
    for tag, res in (("off", off), ("on", on)):  # wall clock out of the deterministic data; the file by name
        rep.timing[f"robustness.falsification_{tag}"] = res.pop("timing")
        if res["replay_file"] is not None:
            res["replay_command"] = res["replay_command"].replace(res["replay_file"], ce.name)
            res["replay_file"] = ce.name if ctx.out_dir is not None else None
    _falsifier_check(rep, off, ctx)
    _falsification_claim(rep, on, ctx)
    return {"augmentation_off": off, "augmentation_on": on, "figures": figures}


def _replayed(sc, res: dict, path) -> dict:
    """The counterexample flown again from its replay file, as ``rrtqx navigate --disturbance FILE`` flies it."""
    from rrtqx.navigation import navigate
    from rrtqx.sim.disturbance import with_disturbance
    from rrtqx_verify.falsify.simulate import falsification_scenario

    fsc = falsification_scenario(sc, bound=res["bound"], deadline=res["deadline"], augmentation=res["augmentation"])
    s = navigate(with_disturbance(fsc, str(path)), res["seed"], record=False).summary()
    b = res["best"]["navigation"]
    same = s["collisions"] == b["collisions"] and s["min_clearance"] == b["min_clearance"]
    return {"collisions": s["collisions"], "min_clearance": s["min_clearance"], "identical": bool(same)}


def _undisturbed(sc, res: dict) -> dict:
    """The same navigation with d = 0: a collision there would not be the disturbance's doing."""
    from rrtqx.navigation import navigate
    from rrtqx.sim.disturbance import with_disturbance
    from rrtqx_verify.falsify.simulate import falsification_scenario

    fsc = falsification_scenario(sc, bound=res["bound"], deadline=res["deadline"], augmentation=res["augmentation"])
    s = navigate(with_disturbance(fsc, "zero"), res["seed"], record=False).summary()
    return {"collisions": s["collisions"], "min_clearance": s["min_clearance"]}


def _falsifier_check(rep: Report, off: dict, ctx: Context) -> None:
    v, r, u = off["violation"] or {}, off.get("replay") or {}, off["undisturbed"]
    ok = bool(off["counterexample"] and v.get("what") == "collision" and r.get("identical") and r["collisions"] > 0
              and u["collisions"] == 0)
    rep.checks.append(Check(
        id="robustness.falsifier.finds_collision", reference="Section IV; the augmentation (8) switched off",
        claim="with the augmentation switched off, the falsifier finds a collision on rover-di that the undisturbed "
              "run does not have, and the saved counterexample flown again reproduces it",
        measured=[off["simulations"], r.get("min_clearance"), u["min_clearance"]], threshold=[off["budget"], 0.0, 0.0],
        verdict="PASS" if ok else "FAIL",
        evidence=(f"|d| <= {off['bound']:g}, hold {off['hold']:g} s, seed {off['seed']}: "
                  + (v.get("line", "no counterexample") if off["counterexample"] else
                     f"no counterexample in {off['simulations']} simulations (least clearance "
                     f"{fmt(off['least_safety'])})")
                  + f"; measured: simulations, the replay's least clearance, the undisturbed run's "
                    f"({u['collisions']} collisions); rrtqx-verify falsify rover-di --bound {off['bound']:g} --budget {off['budget']} "
                    f"--seed {ctx.seed} --no-augmentation")))


def _falsification_claim(rep: Report, on: dict, ctx: Context) -> None:
    found = on["counterexample"]
    rep.claims.append(Claim(
        id="robustness.falsification", reference="Section VI-B (safe under bounded disturbances)",
        claim=f"no admissible disturbance (|d_i| <= {on['bound']:g}, piecewise constant) makes rover-di collide or "
              "miss the goal", paper="safe",
        reproduced=(f"counterexample in simulation {on['simulations']}: {on['violation']['line']}" if found else
                    f"no counterexample in {on['simulations']} simulations (least clearance "
                    f"{fmt(on['least_safety'])}); not a proof"),
        verdict="NOT REPRODUCED" if found else "REPRODUCED",
        evidence=(f"CMA-ES over {on['dimension']} values held {on['hold']:g} s, the whole closed loop per simulation; "
                  f"rrtqx-verify falsify rover-di --bound {on['bound']:g} --budget {on['budget']} --seed {ctx.seed}")))


def falsification_markdown(f: dict) -> list[str]:
    """Both searches in a table, the undisturbed run, the figures."""
    L = ["Falsification of \"always clearance > 0, and reach the goal by T\" (STL, rtamt), CMA-ES over "
         "piecewise-constant admissible disturbances, the whole closed loop per simulation:", "",
         "| augmentation | bound | simulations | counterexample | least robustness | least clearance | replayed |",
         "|---|---|---|---|---|---|---|"]
    for tag, key in (("off", "augmentation_off"), ("on", "augmentation_on")):
        r = f[key]
        rp = r.get("replay")
        L.append(f"| {tag} | {r['bound']:g} | {r['simulations']}/{r['budget']} | "
                 f"{cell(r['violation']['line']) if r['counterexample'] else 'none (not a proof)'} | "
                 f"{fmt(r['least_robustness'])} | {fmt(r['least_safety'])} | "
                 f"{'—' if rp is None else ('identical' if rp['identical'] else 'DIFFERENT')} |")
    u = f["augmentation_off"].get("undisturbed")
    if u is not None:
        L += ["", f"The same navigation undisturbed (d = 0, augmentation off): {u['collisions']} collisions, least "
                  f"clearance {fmt(u['min_clearance'])}."]
    L.append("")
    return L + figure_lines(f["figures"])
