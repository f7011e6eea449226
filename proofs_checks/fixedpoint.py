"""Each update law holding the ground truth as its fixed point: critic (35), control actor (36), disturbance actor (37)."""

from __future__ import annotations

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for
from rrtqx_verify.compare import fixed_point_residuals

#: Relative residual below which a law is taken to hold the truth.
TOL = 1e-6


def _run(scenario_name: str, seed: int):
    from rrtqx.game import run_game

    sc, sol = truth_for(scenario_name)
    return sc, sol, run_game(sc, "paper", 1, seed=seed)


def check_critic(scenario_name: str = DEFAULT_GAME, seed: int = 0, actor_sign: float = 1.0,
                 disturbance_sign: float = 1.0) -> CheckResult:
    """The critic law (35): e_c1, e_c2, e_buff with the truth plugged in."""
    sc, sol, run = _run(scenario_name, seed)
    r = fixed_point_residuals(run, sol, actor_sign, disturbance_sign)
    worst = max(r["critic_e_c1"], r["critic_e_c2"], r["critic_e_buff"])
    return CheckResult("fixedpoint.critic", "(35), (26), (27), (31)", "the critic law (35) holds the truth as its fixed point",
                       measured={k: r[k] for k in ("critic_e_c1", "critic_e_c2", "critic_e_buff")}, threshold=TOL,
                       verdict="PASS" if worst < TOL else "FAIL",
                       evidence=("relative RMS residuals at the truth along the recorded game: e_c1 (the integral Bellman "
                                 "equation holds for Q* only along u = u*, d = d*) %.3g, e_c2 (1/2 x'P(T)x imposed at every t) "
                                 "%.3g, e_buff (dQ*/dx in place of dV*/dx) %.3g" % (r["critic_e_c1"], r["critic_e_c2"], r["critic_e_buff"])))


def check_control_actor(scenario_name: str = DEFAULT_GAME, seed: int = 0, actor_sign: float = 1.0) -> CheckResult:
    """The control actor law (36): e_a with the truth plugged in."""
    sc, sol, run = _run(scenario_name, seed)
    r = fixed_point_residuals(run, sol, actor_sign=actor_sign)
    v = r["control_actor_e_a"]
    return CheckResult("fixedpoint.control_actor", "(36), (21)", "the control actor law (36) holds the truth as its fixed point",
                       measured=v, threshold=TOL, verdict="PASS" if v < TOL else "FAIL",
                       evidence=f"relative RMS of e_a with W_a' mu = -K*(t) and the critic Qbar*(t): {v:.3g}")


def check_disturbance_actor(scenario_name: str = DEFAULT_GAME, seed: int = 0, disturbance_sign: float = 1.0) -> CheckResult:
    """The disturbance actor law (37): e_d with the truth plugged in."""
    sc, sol, run = _run(scenario_name, seed)
    r = fixed_point_residuals(run, sol, disturbance_sign=disturbance_sign)
    v = r["disturbance_actor_e_d"]
    return CheckResult("fixedpoint.disturbance_actor", "(37), (22)",
                       "the disturbance actor law (37) holds the truth as its fixed point",
                       measured=v, threshold=TOL, verdict="PASS" if v < TOL else "FAIL",
                       evidence=f"relative RMS of e_d with W_d' xi = L*(t) and the critic Qbar*(t): {v:.3g}")
