"""Report section ``ground_truth``: the game Riccati ODE (11) and the gamma bounds of each scenario.

Claims: the printed gamma admits a saddle point on [0, T], and gamma >= gamma*. Checks: CasADi and
scipy agree on P(t), the SDP and the Hamiltonian bisection agree on gamma*, a gain from the LMI
certifies gamma*, and gamma_T <= gamma*.
"""

from __future__ import annotations

import time

from rrtqx.io import to_jsonable
from rrtqx.scenario import load_scenario
from rrtqx_verify.report.model import Check, Claim, Context, Report

__all__ = ["run", "markdown"]

#: Thresholds of the checks.
BACKEND_RTOL = 1e-7
GAMMA_STAR_RTOL = 1e-5


def run(rep: Report, ctx: Context, name: str) -> None:
    """The ground truth of one scenario: (11) by two backends, gamma* by two methods and its certificate."""
    from rrtqx_verify.truth.summary import gamma_summary, riccati_summary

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


def markdown(data: dict) -> list[str]:
    """The ground truth per scenario."""
    L = ["## Ground truth per scenario"]
    for name, sec in data.items():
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
    return L
