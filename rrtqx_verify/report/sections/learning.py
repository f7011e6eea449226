"""Report section ``learning``: single games learned online against the saddle point (Figure 2).

Claims: Figure 2's event count and inter-event times, and the convergence of the paper's learner.
Checks: the consistent learner learns the saddle-point gains of paper-vi-b-game and rover-di-game
in both protocols, and random well-posed games (:mod:`rrtqx_verify.checks.randomgames`), and the
error bound it reports about its critic covers the critic's true error in every one of those runs.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Check, Claim, Context, Report, figure_lines, fmt

__all__ = ["run", "markdown", "LEARNING_RUNS", "LEARNING_FIGURES"]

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
#: The time-regularised trigger measured beside (41) as printed, for the paper's learner (which runs (41) as
#: printed by default); the consistent learner's default dwell (8 samples) is measured beside dwell 0.
DWELL = 0.05
#: Random games of the generalisation check per mode.
RANDOM_GAMES = {"quick": 4, "full": 20}
#: The bound check's coarsely sampled copies of the first random games (dt = COARSE_DT): there the
#: quadrature's bias is what the reported bound must cover (a bound without it fell short on random games
#: 0, 3 and 4 at dt = 0.01).
COARSE_GAMES, COARSE_DT = 4, 0.01


def run(rep: Report, ctx: Context) -> None:
    """The single-game runs, the dwell trigger beside (41), and the random games."""
    out_dir, seed, mode = ctx.out_dir, ctx.seed, ctx.mode
    from rrtqx_verify.checks.learn import PAPER_FIGURE2, learn_summary
    from rrtqx_verify.checks.randomgames import random_game

    t0 = time.perf_counter()
    runs: dict[str, Any] = {}
    for key, (name, learner, horizons, protocol) in LEARNING_RUNS.items():
        fig = str(out_dir / LEARNING_FIGURES[key]) if (out_dir is not None and key in LEARNING_FIGURES) else None
        runs[key] = learn_summary(load_scenario(name), learner, horizons, seed, plot=fig, protocol=protocol)
    trig = {}
    for key in ("paper-vi-b-game", "paper-vi-b-game.consistent", "rover-di-game.consistent"):
        name, learner, horizons, protocol = LEARNING_RUNS[key]
        trig[key] = learn_summary(load_scenario(name), learner, horizons, seed, protocol=protocol,
                                  dwell=DWELL if learner == "paper" else 0.0)
    rand = []
    for s in range(seed, seed + RANDOM_GAMES[mode]):
        sc, info = random_game(s)
        r = learn_summary(sc, "consistent", 8, seed=s)
        rand.append({"seed": s, **{k: info[k] for k in ("n", "m", "q", "unstable", "T")},
                     "converged": r["verdict"]["converged"], "gain_error": r["gain_error"],
                     "disturbance_gain_error": r["disturbance_gain_error"], "failures": r["verdict"]["failures"],
                     "critic_gain_error": r["critic_gain_error"],
                     "gain_error_bound": (r.get("critic") or {}).get("gain_error_bound")})
    coarse = []
    for s in range(seed, seed + COARSE_GAMES):
        sc, _ = random_game(s)
        sc = dataclasses.replace(sc, game=dataclasses.replace(sc.game, dt=COARSE_DT))
        r = learn_summary(sc, "consistent", 8, seed=s)
        coarse.append({"seed": s, "critic_gain_error": r["critic_gain_error"],
                       "gain_error_bound": (r.get("critic") or {}).get("gain_error_bound"),
                       "converged": r["verdict"]["converged"]})
    rep.timing["learning"] = time.perf_counter() - t0
    for d in list(runs.values()) + list(trig.values()):
        d.pop("timing", None)
    rep.sections["learning"] = {**runs, "trigger_dwell": {"dwell": DWELL, "runs": trig}, "random_games": rand,
                                "random_games_coarse": coarse, "figures": [LEARNING_FIGURES[k] for k in LEARNING_FIGURES if out_dir is not None]}
    a, b, c = runs["paper-vi-a"], runs["paper-vi-b-game"], runs["paper-vi-b-game.consistent"]
    rep.claims.append(Claim(
        id="figure2.events", reference="Section VI-A, Figure 2 (c), (d)",
        claim="the intermittent control is updated 61 times, with inter-event times min 0.11 s and mean 0.24 s",
        paper=f"{PAPER_FIGURE2['events']}, {PAPER_FIGURE2['min_inter_event_time']} s, {PAPER_FIGURE2['mean_inter_event_time']} s",
        reproduced=f"{a['events']}, {fmt(a['min_inter_event_time'])} s, {fmt(a['mean_inter_event_time'])} s",
        verdict=("REPRODUCED" if abs(a["events"] - 61) <= 6 else "SAME ORDER" if 30 <= a["events"] <= 122 else "NOT REPRODUCED"),
        # (a learner whose trigger never fires shows 0 events and no inter-event time: NOT REPRODUCED, never a crash)
        evidence=("paper-vi-a as printed, the paper's learner, initial weights N(0, 0.01^2) (the scale is not printed; with "
                  "N(0, 1) the threshold (41) turns negative and an event fires at every sample); note that gamma = 0.1 "
                  "admits no saddle point, so there is nothing to converge to")))
    rd = runs["rover-di-game"]
    rep.claims.append(Claim(
        id="figure2.convergence", reference="Section VI-A, Figure 2 (e)-(g); Theorem 3",
        claim="the critic, control actor and disturbance actor weights converge (to the saddle point)",
        paper="converge", reproduced=(f"paper's learner on paper-vi-b-game: gain error {fmt(b['gain_error'])} "
                                      f"(projection floor {fmt(b['projection_floor'])}), cost {fmt(b['cost'])} vs saddle "
                                      f"value {fmt(b['saddle_value'])}; on rover-di-game: {rd['status']}"),
        verdict="NOT REPRODUCED" if not b["verdict"]["converged"] else "REPRODUCED",
        evidence=("the critic law's fixed-point residuals at the truth are non-zero (e_c1 %s, e_c2 %s): (35) cannot converge "
                  "to the saddle point; on the double integrator rover-di-game the paper's learner %s. The consistent "
                  "learner reaches gain error %s (integrated %s), disturbance gain error %s after 8 episodes on "
                  "paper-vi-b-game" % (fmt((b["fixed_point_residuals"] or {}).get("critic_e_c1")),
                                       fmt((b["fixed_point_residuals"] or {}).get("critic_e_c2")),
                                       rd["failure"] or "runs", fmt(c["gain_error"]), fmt(c["gain_error_integrated"]),
                                       fmt(c["disturbance_gain_error"])))))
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
                      f"cost {fmt(d['cost'])}; on the same disturbance the saddle-point policy {fmt(base.get('saddle_point_cost'))}, "
                      f"zero control {fmt(base.get('zero_control_cost'))}") +
                     f"; rrtqx-verify learn {LEARNING_RUNS[key][0]} --learner consistent --episodes {d['episodes']} "
                     f"--protocol {d['protocol']}"))
    _bound_check(rep, runs, rand, coarse)
    n_ok = sum(r["converged"] for r in rand)
    rep.checks.append(Check(
        id="learning.consistent.random_games", reference="Section IV (our consistent learner)",
        claim="the consistent learner learns random well-posed games (rrtqx_verify.checks.randomgames, 8 episodes)",
        measured=f"{n_ok}/{len(rand)}", threshold=">= 90 %", verdict="PASS" if n_ok >= 0.9 * len(rand) else "FAIL",
        evidence="seeds " + ", ".join(f"{r['seed']} ({r['n']}x{r['m']}x{r['q']}, {'unstable' if r['unstable'] else 'stable'}): "
                                      f"{'ok' if r['converged'] else 'FAIL'}" for r in rand)))


def _bound_check(rep: Report, runs: dict[str, Any], rand: list[dict[str, Any]], coarse: list[dict[str, Any]]) -> None:
    """The consistent learner's reported gain-error bound covers its critic's true gain error, exact data."""
    pairs = [(k, d["critic_gain_error"], (d.get("critic") or {}).get("gain_error_bound")) for k, d in runs.items()
             if d["learner"] == "consistent"] + [(f"random-{r['seed']}", r["critic_gain_error"], r["gain_error_bound"])
                                                 for r in rand] + [
        (f"random-{r['seed']} at dt {COARSE_DT:g}", r["critic_gain_error"], r["gain_error_bound"]) for r in coarse]
    judged = [(k, e, b) for k, e, b in pairs if e is not None and b is not None]
    missed = [f"{k}: {fmt(e)} > {fmt(b)}" for k, e, b in judged if e > b]
    rep.checks.append(Check(
        id="learning.consistent.bound_covers", reference="Section IV (our consistent learner)",
        claim="the consistent learner's reported gain_error_bound covers its critic's true gain error (exact data)",
        measured=f"{len(judged) - len(missed)}/{len(judged)}", threshold="all, and at least one bound",
        verdict="PASS" if judged and not missed else "FAIL",
        evidence=("; ".join(missed) if missed else
                  "; ".join(f"{k}: {fmt(e)} <= {fmt(b)}" for k, e, b in judged) if judged else "no run reported a bound")))


def markdown(lr: dict) -> list[str]:
    """The table of the single-game runs beside the baselines, the trigger's blind spot, the random games."""
    L = ["## Learning a single game (Figure 2)", ""]
    L.append("Beside every learned cost, what the saddle-point policy and zero control achieve from the same state "
             "under the same disturbance. A cost is the game's (3) over the last horizon, "
             "int x'Mx + u'Ru - gamma^2 |d|^2 dt plus the terminal term: the disturbance's term is subtracted, so "
             "a cost is negative where the disturbance's energy outweighs the state's and the input's (as in an "
             "online horizon that starts near the reference).")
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
                 f"{d['threshold_nonpositive_samples']} / {d['samples_per_episode']} | {fmt(d['cost'])} | "
                 f"{fmt(b.get('saddle_point_cost'))} | {fmt(b.get('zero_control_cost'))} | {ge} | "
                 f"{fmt(d['disturbance_gain_error'])} |")
    L.append("")
    for key in LEARNING_RUNS:
        d = lr[key]
        if not d["verdict"]["converged"]:
            L.append(f"- `{key}`: " + "; ".join(d["verdict"]["failures"]) + ".")
        b = d.get("baselines") or {}
        z, o = b.get("zero_control_cost"), b.get("saddle_point_cost")
        if z is not None and o is not None and z <= o + 0.05 * abs(o):
            L.append(f"- `{key}`: **zero control does as well as the saddle-point policy** ({fmt(z)} against {fmt(o)}): "
                     "this game barely needs control, so a learner's result on it says little about learning.")
        c = d.get("cost")
        if z is not None and c is not None and c > z + 0.05 * abs(z):
            L.append(f"- `{key}`: the learned policy costs more than zero control ({fmt(c)} against {fmt(z)}).")
    L.append("")
    td = lr["trigger_dwell"]
    L.append(f"**The trigger's blind spot.** Where the threshold of (41) is not positive, an event fires at every sample. "
             f"Beside (41) as printed (dwell 0), the time-regularised trigger: a dwell of {td['dwell']:g} s for the "
             f"paper's learner, the default dwell of 8 samples for the consistent one:")
    L.append("")
    L.append("| run | trigger | events | events / sample | min / mean inter-event time [s] | threshold <= 0 | gain error |")
    L.append("|---|---|---|---|---|---|---|")
    for key, d2 in td["runs"].items():
        pair = ((("(41)", lr[key]), (f"dwell {td['dwell']:g} s", d2)) if lr[key]["learner"] == "paper" else
                (("(41), dwell 0", d2), (f"default dwell {fmt(lr[key]['dwell'])} s", lr[key])))
        for lab, d in pair:
            L.append(f"| {key} | {lab} | {d['events']} | {d['event_rate']:.3f} | {fmt(d['min_inter_event_time'])} / "
                     f"{fmt(d['mean_inter_event_time'])} | {d['threshold_nonpositive_samples']} | {fmt(d['gain_error'])} |")
    L.append("")
    rg = lr["random_games"]
    L.append(f"**Random games** (`rrtqx_verify.checks.randomgames`): {sum(r['converged'] for r in rg)} of {len(rg)} learned "
             f"in 8 episodes; `benchmarks/learner_general.py` measures 50.")
    L.append("")
    L.extend(figure_lines(lr["figures"]))
    return L
