"""Report section ``robustness``: what a learned gain guarantees against every disturbance, what any
admissible disturbance could have done to each BVP flown, what a search for a counterexample finds, and
the navigation under families of admissible disturbances beside the paper's sine.

Checks (they gate the report): ``robustness.certificate.worst_case`` / ``.sampled``: for the
consistent learner's gain on rover-di-game and for K*, the certificate's worst-case disturbance
reproduces the certified cost in simulation, and no sampled admissible disturbance costs more
(:mod:`rrtqx_verify.certify.learned`). The reach tubes and the falsifier are sections of their own
(:mod:`.reach_tubes`, :mod:`.falsification`, so each runs alone), and this page shows their rows.

Findings (they do not gate): the learned gain certifies the scenario's gamma (the paper's "robust"),
beside K* and zero control; rover-di flown under every family (the game's maximiser
included) at the paper's amplitude 0.3 is collision-free and reaches the goal.
"""

from __future__ import annotations

import time

from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Check, Claim, Context, Report, fmt

__all__ = ["run", "markdown", "FAMILIES", "FAMILY_TRIALS", "BOUND"]

#: The disturbance families the navigation is flown under (and the game's maximiser), and the
#: admissible bound (the paper's 0.3).
FAMILIES = ("sine", "uniform", "bandlimited", "bangbang")
BOUND = 0.3
#: Trials per family, per mode.
FAMILY_TRIALS = {"quick": 2, "full": 20}
#: The certificate's run: preset, learner horizons, sampled disturbances.
CERTIFIED = ("rover-di-game", 2, 16)


def run(rep: Report, ctx: Context) -> None:
    """The certificate of the learned gain and its checks; the families' Monte-Carlo totals."""
    from rrtqx_verify.certify.learned import certify_learned

    t0 = time.perf_counter()
    name, horizons, samples = CERTIFIED
    cert = certify_learned(load_scenario(name), "consistent", horizons, seed=ctx.seed, samples=samples)
    rep.timing["robustness.certificate"] = time.perf_counter() - t0
    _certificate_rows(rep, cert)
    sec = rep.sections.setdefault("robustness", {})
    sec["certificate"] = cert
    t0 = time.perf_counter()
    fam = sec["families"] = _families(ctx)
    rep.timing["robustness.families"] = time.perf_counter() - t0
    T = fam["totals"]
    rep.claims.append(Claim(
        id="robustness.families", reference="Section VI-B; Table I (bounded disturbances)",
        claim=f"the navigation is safe under bounded disturbances (rover-di, every family, |d_i| <= {BOUND:g})",
        paper="collision-free", reproduced="; ".join(f"{k}: {t['collision_free']}/{t['trials']} collision-free, "
                                                     f"{t['reached_goal']} reached" for k, t in T.items()),
        verdict="REPRODUCED" if fam["all_safe_and_reached"] else "NOT REPRODUCED",
        evidence=(f"{fam['trials_per_family']} trials per family, sampled (the maximiser is the game's (13) on the "
                  f"flown error state, clipped to the bound); rrtqx montecarlo rover-di --disturbance "
                  f"{','.join(FAMILIES)} --bound {BOUND:g} --trials {fam['trials_per_family'] * len(FAMILIES)}; "
                  "python benchmarks/families.py for all five")))


def _certificate_rows(rep: Report, cert: dict) -> None:
    pol = cert["policies"]
    certified = {k: v for k, v in pol.items() if v["certified"] and k in ("learner", "saddle_point")}
    for check, key, claim in (
            ("worst_case", "worst_case_reproduced",
             "the certificate's worst-case disturbance gamma^-2 F' P_K x, simulated, costs what the certificate says"),
            ("sampled", "nothing_sampled_does_worse",
             "no sampled disturbance (every family, 1-10 times the bound) costs more than the certified worst case")):
        ok = bool(certified) and all(v[key] for v in certified.values())
        measured = [v["worst_case_simulated"] if check == "worst_case" else v["sampled_max_cost"]
                    for v in certified.values()]
        rep.checks.append(Check(
            id=f"robustness.certificate.{check}", reference="Theorem 1; (11) with u = -K(t) x", claim=claim,
            measured=measured or None, threshold=[v["worst_case_cost"] for v in certified.values()] or None,
            verdict="PASS" if ok else "FAIL",
            evidence=("evaluated nothing: no gain was certified" if not certified else
                      f"measured and certified, in order: {', '.join(certified)} on {cert['scenario']} at "
                      f"gamma = {cert['gamma']:g}; "
                      f"rrtqx-verify certify {cert['scenario']} --episodes {cert['episodes']}")))
    lr = pol.get("learner")
    rep.claims.append(Claim(
        id="robustness.learned_gain_certified", reference="Section III; Theorem 3 (robust control)",
        claim=f"the learned controller attenuates every disturbance at the level gamma = {cert['gamma']:g}",
        paper="robust", reproduced=("no learned gain" if lr is None else
                                    f"certified: {'yes' if lr['certified'] else 'no'}; least certified gamma "
                                    f"{fmt(lr['smallest_certified_gamma'])} (K* {fmt(pol['saddle_point']['smallest_certified_gamma'])}, "
                                    f"zero control {fmt(pol['zero']['smallest_certified_gamma'])})"),
        verdict="REPRODUCED" if lr is not None and lr["certified"] else "NOT REPRODUCED",
        evidence=("the closed-loop game Riccati equation of the consistent learner's gain on "
                  f"{cert['scenario']} ({cert['episodes']} horizons) has no escape on [0, T]; the certificate is for "
                  "the continuous feedback -K(t) x (the held input between events and the probe are not covered)")))


def _families(ctx: Context) -> dict:
    from rrtqx.experiments.montecarlo import run_montecarlo
    from rrtqx.sim.disturbance import with_disturbance

    from rrtqx_verify.truth.adversary import MaximiserFactory

    families = FAMILIES + (MaximiserFactory(),)
    trials = FAMILY_TRIALS[ctx.mode] * len(families)
    sc = with_disturbance(load_scenario("rover-di"), None, BOUND)
    mc = run_montecarlo(sc, trials, seed=ctx.seed, executor="process", workers=2, families=families)
    fam = mc["totals_by_family"]
    ok = all(t["collision_free"] == t["trials"] == t["reached_goal"] for t in fam.values())
    return {"bound": BOUND, "trials_per_family": FAMILY_TRIALS[ctx.mode], "totals": fam, "all_safe_and_reached": ok}


def markdown(sec: dict) -> list[str]:
    """The certificates side by side, and the families' Monte-Carlo table."""
    from rrtqx_verify.report.sections.falsification import falsification_markdown
    from rrtqx_verify.report.sections.reach_tubes import tube_markdown

    L = ["## Robustness: certified for every disturbance, bounded in every BVP, falsified, sampled over families", ""]
    if "certificate" in sec:
        L += _certificate_markdown(sec["certificate"])
    if "tubes" in sec:
        L += tube_markdown(sec["tubes"])
    if "falsification" in sec:
        L += falsification_markdown(sec["falsification"])
    if "families" in sec:
        L += _families_markdown(sec["families"])
    return L


def _certificate_markdown(c: dict) -> list[str]:
    L = []
    L.append(f"Attenuation certificates on `{c['scenario']}` at gamma = {c['gamma']:g} (saddle value "
             f"{fmt(c['saddle_value'])}; the consistent learner after {c['episodes']} horizons):")
    L.append("")
    L.append("| policy | certified | least certified gamma | worst-case cost | simulated worst case | largest sampled cost |")
    L.append("|---|---|---|---|---|---|")
    for name, r in c["policies"].items():
        L.append(f"| {name} | {'yes' if r['certified'] else 'no, escape at t = ' + fmt(r['escape_time'])} | "
                 f"{fmt(r['smallest_certified_gamma'])} | {fmt(r.get('worst_case_cost'))} | "
                 f"{fmt(r.get('worst_case_simulated'))} | {fmt(r.get('sampled_max_cost'))} |")
    L.append("")
    return L


def _families_markdown(f: dict) -> list[str]:
    L = []
    L.append(f"`rover-di` under each disturbance family, |d_i| <= {f['bound']:g}, {f['trials_per_family']} trials each "
             f"(`rrtqx montecarlo rover-di --disturbance {','.join(f['totals'])} --bound {f['bound']:g}`):")
    L.append("")
    L.append("| family | reached | collision-free | min clearance | max D_rob^kin | BVP timeouts | control updates |")
    L.append("|---|---|---|---|---|---|---|")
    for k, t in f["totals"].items():
        L.append(f"| {k} | {t['reached_goal']}/{t['trials']} | {t['collision_free']}/{t['trials']} | "
                 f"{fmt(t['min_clearance'])} | {fmt(t['max_kinodynamic_distance'])} | {t['bvp_timeouts']} | "
                 f"{t['control_updates']} |")
    L.append("")
    return L
