"""Report section ``sensing``: the consistent learner on imperfect data, beside the error bound it reports.

Checks:

* ``sensing.rover-di-game.noise``: rover-di-game measured with white noise of standard deviation
  ``ROVER_NOISE`` on every state (``[sensing] noise_std``), 8 episodes: the learner converges (the
  thresholds of ``learn``), and the critic's reported ``gain_error_bound`` covers its true gain error.
* ``sensing.random_games.bound``: random well-posed games (:mod:`rrtqx_verify.checks.randomgames`)
  measured with noise of ``RANDOM_NOISE`` of each state's RMS: of the runs whose critic reports a
  bound (a run that says "not solved" claims nothing), every one is covered by it, and at least one
  run reports one (a check that evaluated nothing fails). The gain errors are listed beside zero
  control's and the saddle-point policy's costs.

``benchmarks/learner_noise.py`` measures the same over 50 games and four noise levels.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from rrtqx.scenario import SensingSpec, load_scenario
from rrtqx_verify.report.model import Check, Context, Report, fmt

__all__ = ["run", "markdown", "ROVER_NOISE", "RANDOM_NOISE", "RANDOM_GAMES"]

#: Standard deviation of the rover's measurement noise (metres and metres per second).
ROVER_NOISE = 0.002
#: The random games' noise, as a fraction of each state's RMS over the exact first episode.
RANDOM_NOISE = 0.001
#: Random games per mode.
RANDOM_GAMES = {"quick": 2, "full": 6}


def _row(out: dict[str, Any]) -> dict[str, Any]:
    crit = out.get("critic") or {}
    bound = crit.get("gain_error_bound") if crit.get("solved") else None
    err = out.get("critic_gain_error")
    base = out.get("baselines") or {}
    return {"converged": out["verdict"]["converged"], "gain_error": out["gain_error"], "critic_gain_error": err,
            "bound": bound, "covered": None if bound is None or err is None else bool(err <= bound),
            "event_rate": out["event_rate"], "cost": out.get("cost"), "saddle": base.get("saddle_point_cost"),
            "zero": base.get("zero_control_cost"), "failures": out["verdict"]["failures"]}


def _random_game_rows(seed: int, games: int) -> list[dict[str, Any]]:
    from rrtqx_verify.checks.learn import learn_summary
    from rrtqx_verify.checks.randomgames import random_game, state_rms

    rows = []
    for s in range(seed, seed + games):
        sc, info = random_game(s)
        std = RANDOM_NOISE * state_rms(sc, s)
        out = learn_summary(dataclasses.replace(sc, sensing=SensingSpec(noise_std=std)), "consistent", 8, seed=s)
        rows.append({"seed": s, **{k: info[k] for k in ("n", "m", "q", "unstable")}, **_row(out)})
    return rows


def _rover_evidence(rd: dict[str, Any]) -> str:
    if rd["covered"] is False:
        head = f"critic gain error {fmt(rd['critic_gain_error'])} > reported bound {fmt(rd['bound'])}"
    else:
        head = "; ".join(rd["failures"]) or f"critic gain error {fmt(rd['critic_gain_error'])} <= bound {fmt(rd['bound'])}"
    return head + f"; events at {rd['event_rate']:.1%} of the samples"


def run(rep: Report, ctx: Context) -> None:
    """The noisy rover game and the noisy random games."""
    from rrtqx_verify.checks.learn import learn_summary

    t0 = time.perf_counter()
    rover = dataclasses.replace(load_scenario("rover-di-game"), sensing=SensingSpec(noise_std=ROVER_NOISE))
    rd = _row(learn_summary(rover, "consistent", 8, ctx.seed))
    rand = _random_game_rows(ctx.seed, RANDOM_GAMES[ctx.mode])
    rep.timing["sensing"] = time.perf_counter() - t0
    rep.sections["sensing"] = {"rover_noise": ROVER_NOISE, "random_noise": RANDOM_NOISE, "rover-di-game": rd,
                               "random_games": rand}
    ok = rd["converged"] and rd["covered"] is True
    rep.checks.append(Check(
        id="sensing.rover-di-game.noise", reference="Section IV (our consistent learner) on imperfect data",
        claim=(f"with measurement noise of std {ROVER_NOISE:g} on every state, the consistent learner learns the "
               "saddle point (8 episodes) and its reported gain-error bound covers its critic's true gain error"),
        measured=[rd["gain_error"], rd["critic_gain_error"], rd["bound"]], threshold="converged; error <= bound",
        verdict="PASS" if ok else "FAIL",
        evidence=_rover_evidence(rd)))
    bounded = [r for r in rand if r["covered"] is not None]
    covered = sum(r["covered"] for r in bounded)
    rep.checks.append(Check(
        id="sensing.random_games.bound", reference="Section IV (our consistent learner) on imperfect data",
        claim=(f"on random games measured with noise of {RANDOM_NOISE:.1%} of the state's RMS, every reported "
               "gain-error bound covers the true error"),
        measured=f"{covered}/{len(bounded)} covered ({len(rand)} runs)", threshold="all, and at least one bound",
        verdict="PASS" if bounded and covered == len(bounded) else "FAIL",
        evidence="; ".join(f"seed {r['seed']} ({r['n']}x{r['m']}x{r['q']}): error {fmt(r['critic_gain_error'])}, "
                           f"bound {fmt(r['bound'])}" for r in rand) + ("" if bounded else "; no run reported a bound")))


def markdown(data: dict) -> list[str]:
    """One table: the noisy runs, their errors and bounds, beside the baselines."""
    L = ["## Learning on imperfect data", "",
         f"The consistent learner with measurement noise: rover-di-game with noise of std {data['rover_noise']:g}, "
         f"random games with noise of {data['random_noise']:.1%} of each state's RMS (8 episodes each). The bound is "
         "what the learner reports about its own critic (jackknife over blocks of windows plus the quadrature's bias); "
         "beside each cost, the saddle-point policy's and zero control's on the same disturbance.", "",
         "| run | learned | gain error | critic gain error | reported bound | covered | events / sample | cost | "
         "saddle-point policy | zero control |", "|---|---|---|---|---|---|---|---|---|---|"]
    rows = [("rover-di-game", data["rover-di-game"])] + [
        (f"random-{r['seed']} ({r['n']}x{r['m']}x{r['q']})", r) for r in data["random_games"]]
    for name, r in rows:
        cov = "—" if r["covered"] is None else "yes" if r["covered"] else "**no**"
        L.append(f"| {name} | {'yes' if r['converged'] else 'no'} | {fmt(r['gain_error'])} | {fmt(r['critic_gain_error'])} | "
                 f"{fmt(r['bound'])} | {cov} | {r['event_rate']:.3f} | {fmt(r['cost'])} | {fmt(r['saddle'])} | "
                 f"{fmt(r['zero'])} |")
    L.append("")
    for name, r in rows:
        if r["zero"] is not None and r["saddle"] is not None and r["zero"] <= r["saddle"] + 0.05 * abs(r["saddle"]):
            L.append(f"- `{name}`: zero control does as well as the saddle-point policy ({fmt(r['zero'])} against "
                     f"{fmt(r['saddle'])}).")
        if not r["converged"]:
            L.append(f"- `{name}`: " + "; ".join(r["failures"]) + ".")
    L.append("")
    return L
