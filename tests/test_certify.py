"""The attenuation certificate of a gain: against the game's own Riccati solution, a Lyapunov limit
computed another way, the game's threshold gamma_T, and simulations that could break it; with mutants."""

from __future__ import annotations

import importlib.util
import json
import sys

import numpy as np
import pytest
import scipy.linalg as sla

from rrtqx.scenario import load_scenario
from rrtqx_verify.certify import attenuation as att
from rrtqx_verify.certify.learned import certify_policies, signal_family
from rrtqx_verify.truth.riccati import solve_riccati


@pytest.fixture(scope="module")
def rover():
    sc = load_scenario("rover-di-game")
    p = sc.problem
    grid = np.linspace(0.0, p.T, 401)
    sol = solve_riccati(p, grid)
    Kstar = att.GainSchedule(grid, np.array([p.R_inv @ p.B.T @ P for P in sol.P]))
    return sc, sol, Kstar


def test_with_the_saddle_point_gain_it_is_the_games_riccati_equation(rover):
    sc, sol, Kstar = rover
    c = att.certify(sc.problem, Kstar)
    assert c.certified
    err = max(np.max(np.abs(c.P_at(sol.t[k]) - sol.P[k])) / np.max(np.abs(sol.P[k])) for k in range(0, sol.t.size, 40))
    assert err < 1e-6, err


def test_without_a_disturbance_it_is_the_lyapunov_equation_solved_by_a_matrix_exponential():
    rng = np.random.default_rng(3)
    n, m = 3, 1
    sc = load_scenario("rover-di-game")
    p = sc.problem.with_(A=rng.normal(size=(n, n)) - 2 * np.eye(n), B=rng.normal(size=(n, m)),
                         F=rng.normal(size=(n, 1)), M=np.eye(n), R=np.eye(m), P_T=0.3 * np.eye(n), T=2.0)
    K = rng.normal(size=(m, n))
    c = att.closed_loop_riccati(p, att.GainSchedule.constant(K, p.T), 1e7)
    AK, Q = p.A - p.B @ K, p.M + K.T @ p.R @ K
    # dP/dtau = AK' P + P AK + Q, linear: vec form with an augmented constant
    L = np.kron(np.eye(n), AK.T) + np.kron(AK.T, np.eye(n))
    Z = np.zeros((n * n + 1, n * n + 1))
    Z[:n * n, :n * n], Z[:n * n, -1] = L, Q.ravel(order="F")
    v = sla.expm(Z * p.T) @ np.concatenate([p.P_T.ravel(order="F"), [1.0]])
    P0 = v[:n * n].reshape(n, n, order="F")
    np.testing.assert_allclose(c.P_at(0.0), P0, rtol=1e-6)


def test_a_large_bounded_solution_is_no_escape():
    """Without a disturbance P cannot escape; an unstable closed loop over a long horizon grows it to 1.2e9,
    beyond 1e8 but within the escape limit ESCAPE_FACTOR max(1, |P_T|, |M| T) = 5e9: certified, with the
    closed form's P (the escape limit scales with the horizon's accumulated cost, not with |M| alone)."""
    import math

    sc = load_scenario("rover-di-game")
    al, T = 0.2, 50.0
    p = sc.problem.with_(A=np.array([[al]]), B=np.array([[1.0]]), F=np.zeros((1, 1)), M=np.eye(1), R=np.eye(1),
                         P_T=1e-3 * np.eye(1), T=T)
    K = att.GainSchedule.constant(np.zeros((1, 1)), T)
    want = (math.exp(2 * al * T) - 1.0) / (2 * al) + 1e-3 * math.exp(2 * al * T)
    assert 1e8 < want < att.ESCAPE_FACTOR * T
    for c in (att.closed_loop_riccati(p, K, 1.0, 401, 1e-8), att._closed_loop_riccati_dop853(p, K, 1.0, 401, 1e-8)):
        assert c.certified and float(c.P_at(0.0)[0, 0]) == pytest.approx(want, rel=1e-6)


def test_no_gain_certifies_below_the_games_threshold(rover):
    from rrtqx_verify.truth.gamma import gamma_horizon

    sc, sol, Kstar = rover
    gT = gamma_horizon(sc.problem)
    zero = att.GainSchedule.constant(np.zeros((sc.problem.m, sc.problem.n)), sc.problem.T)
    for K in (Kstar, zero):
        g = att.smallest_certified_gamma(sc.problem, K)
        assert g is not None and g >= gT * (1 - 1e-3)
        assert att.closed_loop_riccati(sc.problem, K, g).certified
        assert not att.closed_loop_riccati(sc.problem, K, g * (1 - 5e-3)).certified


def test_the_worst_case_is_reproduced_and_nothing_sampled_does_worse(rover):
    sc, sol, Kstar = rover
    zero = att.GainSchedule.constant(np.zeros((sc.problem.m, sc.problem.n)), sc.problem.T)
    out = certify_policies(sc, {"saddle_point": Kstar, "zero": zero}, samples=8)
    k = out["saddle_point"]
    assert k["certified"] and k["worst_case_reproduced"] and k["nothing_sampled_does_worse"], k
    assert k["sampled"] == 8 and k["sampled_max_cost"] < k["worst_case_cost"]
    x0 = sc.game.x0 - sc.game.x_r
    assert k["worst_case_cost"] == pytest.approx(0.5 * x0 @ sol.P[0] @ x0, rel=1e-6)
    assert not out["zero"]["certified"] and out["zero"]["escape_time"] > 0


def test_the_worst_case_is_reproduced_to_its_tolerance_included(rover, monkeypatch):
    """``|simulated - predicted| <= WORST_CASE_RTOL max(1, |predicted|)``: at the tolerance (exact in binary) it
    holds, a hair beyond it does not, on a cost below 1 (absolute) and of 10^4 (relative); and the report's row
    is that test's verdict."""
    from rrtqx_verify.certify import learned
    from rrtqx_verify.certify.learned import WORST_CASE_RTOL, reproduced

    assert reproduced(WORST_CASE_RTOL, 0.0) and not reproduced(WORST_CASE_RTOL * (1 + 1e-12), 0.0)
    assert reproduced(1e4 + 1.0, 1e4) and reproduced(1e4 - 1.0, 1e4) and not reproduced(1e4 + 1.0 + 1e-9, 1e4)
    sc, _, Kstar = rover
    monkeypatch.setattr(learned, "reproduced", lambda sim, v: False)
    assert not certify_policies(sc, {"saddle_point": Kstar}, samples=1)["saddle_point"]["worst_case_reproduced"]


def test_the_commands_default_sample_count_is_the_functions():
    """``rrtqx-verify certify --samples`` (documented as 24) and ``certify_learned``'s default are one number."""
    import argparse
    import inspect

    from rrtqx_verify.certify.learned import SAMPLES, certify_learned
    from rrtqx_verify.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    flag = next(a for a in sub.choices["certify"]._actions if "--samples" in a.option_strings)
    assert flag.default == SAMPLES == inspect.signature(certify_learned).parameters["samples"].default == 24


def test_the_sampled_families_are_admissible_and_varied():
    sc = load_scenario("rover-di-game")
    sig = signal_family(sc, 12, 0)
    v = np.array([[s(t) for t in np.arange(0.0, 10.0, 0.01)] for s in sig])
    assert v.shape[0] == 12 and np.max(np.abs(v)) <= 10 * sc.disturbance.admissible * (1 + 1e-12)
    assert len({round(float(np.max(np.abs(x))), 6) for x in v}) > 6


def _mutant(old: str, new: str):
    """A copy of the attenuation module with one edit (the checkout is never touched)."""
    src = open(att.__file__).read()
    assert src.count(old) == 1, old
    spec = importlib.util.spec_from_loader("attenuation_mutant", loader=None)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["attenuation_mutant"] = mod  # dataclasses look their module up while the class is made
    try:
        code = src.replace(old, new).replace("@njit(cache=True)", "@njit")  # a copy without a file: no cache
        exec(compile(code, "attenuation_mutant", "exec"), mod.__dict__)
    finally:
        sys.modules.pop("attenuation_mutant", None)
    return mod


MUTANTS = {  # edits of the compiled Runge-Kutta stage that every certificate runs through
    "disturbance_term_sign": ("out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + q + xs",
                              "out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + q - xs"),
    "input_cost_dropped": ("out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + q + xs",
                           "out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + 0.0 * q + xs"),
    "closed_loop_without_B_K": ("                s -= B[i, k] * Kt[k, j]\n", "                s -= 0.0 * B[i, k] * Kt[k, j]\n"),
}


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_a_mutant_certificate_is_caught_by_the_simulations(rover, name):
    sc, sol, Kstar = rover
    mod = _mutant(*MUTANTS[name])
    p = sc.problem
    x0 = sc.game.x0 - sc.game.x_r
    c = mod.certify(p, Kstar)
    if not c.certified:  # a certificate that fails where the true one holds is caught too
        return
    v = c.value(x0)
    sim = att.worst_case_cost(p, Kstar, att.Certificate(c.gamma, True, None, c.t, c.P), x0)
    worst_sampled = max(att.sampled_costs(p, Kstar, p.gamma, x0, signal_family(sc, 8, 0)))
    reproduced = abs(sim - v) <= 1e-4 * max(1.0, abs(v))
    assert not reproduced or worst_sampled > v, (name, v, sim, worst_sampled)


def test_the_command_certifies_the_learned_gain(capsys):
    from rrtqx_verify.cli import main

    rc = main(["certify", "rover-di-game", "--episodes", "2", "--samples", "8", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["verdict"]["holds"], out["verdict"]
    assert set(out["policies"]) == {"learner", "saddle_point", "zero"} and out["policies"]["learner"]["certified"]
    sc = load_scenario("rover-di-game")
    e0 = np.array([0.0, 3.0, 1.0, -1.0]) - np.array([5.0, 1.0, 0.0, 0.0])  # the preset's x0 - x_r
    assert np.allclose(sc.game.x0 - sc.game.x_r, e0)
    P0 = solve_riccati(sc.problem, np.linspace(0.0, sc.problem.T, 401)).P[0]
    assert out["saddle_value"] == pytest.approx(0.5 * e0 @ P0 @ e0, rel=1e-9)
    # the game's value is the saddle-point policy's worst case
    assert out["policies"]["saddle_point"]["worst_case_cost"] == pytest.approx(out["saddle_value"], rel=1e-4)
    assert main(["certify", "rover-di-game", "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err


def _scalar_escape(a, b, k, f, m, r, pT, g, T):
    """A scalar closed loop's Riccati dP/dtau = c P^2 + 2 al P + q from P(0) = pT (tau = T - t): the forward
    escape time T - tau*, with tau* = (pi/2 - phi) / w for w = sqrt(c q - al^2) > 0 (None: no escape on [0, T])."""
    import math

    c, al, q = f * f / g**2, a - b * k, m + r * k * k
    w = math.sqrt(c * q - al * al)
    tau = (math.pi / 2 - math.atan((c * pT + al) / w)) / w
    return T - tau if tau < T else None


@pytest.mark.parametrize("solver, tol", [("closed_loop_riccati", 4.0 / 400), ("_closed_loop_riccati_dop853", 2e-4)])
def test_the_escape_time_is_the_scalar_closed_form(solver, tol, monkeypatch):
    """Both integrators find a scalar game's escape where the closed form puts it, and certify a gamma
    without escape: the compiled RK4 to its step (the escape is the step where P passes the limit), the
    DOP853 fallback to its event's location. The fixed grids agree on the escape by themselves (the
    fallback is for what they cannot resolve in 2^18 steps), so the first solver never calls it."""
    if solver == "closed_loop_riccati":
        monkeypatch.setattr(att, "_closed_loop_riccati_dop853", lambda *a: pytest.fail("the fallback was needed"))
    sc = load_scenario("rover-di-game")
    a, b, k, f, m, r, pT, T = 0.3, 1.0, 0.5, 1.0, 1.0, 1.0, 0.5, 4.0
    p = sc.problem.with_(A=np.array([[a]]), B=np.array([[b]]), F=np.array([[f]]), M=np.array([[m]]),
                         R=np.array([[r]]), P_T=np.array([[pT]]), T=T)
    K = att.GainSchedule.constant(np.array([[k]]), T)
    run = getattr(att, solver)
    for g in (0.6, 0.8):
        t_esc = _scalar_escape(a, b, k, f, m, r, pT, g, T)
        assert t_esc is not None and 0.0 < t_esc < T
        c = run(p, K, g, 401, 1e-8)
        assert not c.certified and c.escape_time == pytest.approx(t_esc, abs=tol)
        # the grid runs down from T by the output step and stops at the escape
        assert c.t[0] == T and np.allclose(np.diff(c.t), -T / 400) and c.t[-1] >= c.escape_time - tol
        assert c.P.shape[0] == c.t.size
    assert run(p, K, 3.0, 401, 1e-8).certified


def test_an_escape_is_settled_by_the_first_two_passes_that_agree_on_its_step(monkeypatch):
    """The scalar games of the closed form escape at the same step (to 1 %) on 400 and on 800 steps: those two
    passes settle the escape, to within one coarse step of the closed form, without refining further (a check
    that never saw the escape step would refine until P alone agreed: 7 to 11 passes, up to 409,600 steps)."""
    sc = load_scenario("rover-di-game")
    a, b, k, f, m, r, pT, T = 0.3, 1.0, 0.5, 1.0, 1.0, 1.0, 0.5, 4.0
    p = sc.problem.with_(A=np.array([[a]]), B=np.array([[b]]), F=np.array([[f]]), M=np.array([[m]]),
                         R=np.array([[r]]), P_T=np.array([[pT]]), T=T)
    K = att.GainSchedule.constant(np.array([[k]]), T)
    real, steps = att._rk4_pass, []
    monkeypatch.setattr(att, "_rk4_pass", lambda *args: steps.append(args[3]) or real(*args))
    for g in (0.5, 0.6, 0.8, 1.0):
        steps.clear()
        c = att.closed_loop_riccati(p, K, g, 401, 1e-8)
        assert not c.certified and steps == [400, 800], (g, steps)
        assert abs(c.escape_time - _scalar_escape(a, b, k, f, m, r, pT, g, T)) <= T / 400


def _fast_feedback_game(kv: float):
    """A double integrator under the stabilising gain ``u = -(0, kv) x`` over 3 s: the closed loop's fast pole
    is -kv, the gain's norm kv, while A, B and the rest are of unit size."""
    p = load_scenario("rover-di-game").problem.with_(A=np.array([[0.0, 1.0], [0.0, 0.0]]), B=np.array([[0.0], [1.0]]),
                                                      F=np.array([[1.0], [0.0]]), M=np.eye(2), R=np.eye(1),
                                                      P_T=np.eye(2), T=3.0)
    return p, att.GainSchedule.constant(np.array([[0.0, kv]]), p.T)


def test_the_first_grid_resolves_the_closed_loops_fastest_pole(monkeypatch):
    """The first Runge-Kutta grid takes at least two steps per time constant of ``A - B K``'s fastest pole
    (``h |lambda| <= 1/2``): a gain of norm 200 on a plant of unit norm needs 1200 steps on 3 s, three times the
    401-point output grid's 400. (A first grid sized by A alone would start at 400 and refine its way up.)"""
    p, K = _fast_feedback_game(200.0)
    real, steps = att._rk4_pass, []
    monkeypatch.setattr(att, "_rk4_pass", lambda *args: steps.append(args[3]) or real(*args))
    c = att.closed_loop_riccati(p, K, 1e7)
    lam = np.max(np.abs(np.linalg.eigvals(p.A - p.B @ K.K[0])))
    assert c.certified and lam == pytest.approx(200.0)
    assert p.T / steps[0] * lam <= 0.5 and steps[0] % 400 == 0


def test_the_grids_are_refined_past_two_to_the_eighteen_steps_then_dop853_takes_over(monkeypatch):
    """With grids that never agree, the steps per output interval double while they are at most
    ``2^18 // (points - 1)``: on 64 points (63 intervals, 2^18 // 63 = 4161) from 63 steps to 63 x 8192 (the
    first grid past 2^18 steps), then the adaptive DOP853 integrates once."""
    p, K = _fast_feedback_game(1.0)
    real, steps, fallback = att._rk4_pass, [], []
    monkeypatch.setattr(att, "_rk4_pass", lambda *args: steps.append(args[3]) or real(*args))
    monkeypatch.setattr(att, "_agree", lambda *args: False)
    monkeypatch.setattr(att, "_closed_loop_riccati_dop853", lambda *args: fallback.append(args[3]) or "dop853")
    assert att.closed_loop_riccati(p, K, 1e7, points=64) == "dop853" and fallback == [64]
    assert steps == [63 * 2**k for k in range(14)] and steps[-2] <= 2**18 < steps[-1]


def test_two_grids_agree_when_the_fine_ones_richardson_error_is_within_the_tolerance():
    """Fourth order: the finer grid's error is ``|P_coarse - P_fine| / 15``; it must be within ``rtol`` of P's
    scale (at least 1). Differences of 14.9 and 15.1 times the tolerance fall on either side."""
    rtol, every, Pf = 1e-8, 2, np.full((5, 2, 2), 0.5)
    steps = (Pf.shape[0] - 1) * every
    for f, agree in ((14.9, True), (15.1, False)):
        Pc = Pf.copy()
        Pc[2, 1, 0] += f * rtol
        assert att._agree((Pc, steps // 2), (Pf, steps), every, rtol) is agree, f
    big = 4.0 * Pf  # entries of 2: P's scale is 2, and so twice the tolerance in absolute terms
    for f, agree in ((29.8, True), (30.2, False)):
        Pc = big.copy()
        Pc[1, 0, 0] += f * rtol
        assert att._agree((Pc, steps // 2), (big, steps), every, rtol) is agree, f


def test_the_stage_times_are_those_of_classical_runge_kutta():
    st = att._stage_times(1.0, 0.3).reshape(-1, 4)
    np.testing.assert_allclose(st[:, 0], [0.0, 0.3, 0.6, 0.9])
    np.testing.assert_allclose(st[:, 1], st[:, 0] + [0.15, 0.15, 0.15, 0.05])
    np.testing.assert_allclose(st[:, 2], st[:, 1])
    np.testing.assert_allclose(st[:, 3], [0.3, 0.6, 0.9, 1.0])


def _rotating_game(w: float):
    """A lightly damped rotation of ``w`` rad/s over 3 s (about 20 to 60 turns) with a constant gain and no
    disturbance to speak of (gamma 1e7): its certificate is a Lyapunov equation with a closed form, and the
    first Runge-Kutta grids are far from it (4e-4 relative at w = 40 when the first two grids are accepted)."""
    n = 2
    p = load_scenario("rover-di-game").problem.with_(A=np.array([[-0.3, w], [-w, -0.3]]), B=np.array([[0.0], [1.0]]),
                                                      F=np.array([[1.0], [0.0]]), M=np.diag([1.0, 0.1]),
                                                      R=np.eye(1), P_T=np.diag([1.0, 0.2]), T=3.0)
    K = np.array([[0.5, 0.2]])
    AK, Q = p.A - p.B @ K, p.M + K.T @ p.R @ K
    L = np.kron(np.eye(n), AK.T) + np.kron(AK.T, np.eye(n))
    Z = np.zeros((n * n + 1, n * n + 1))
    Z[:n * n, :n * n], Z[:n * n, -1] = L, Q.ravel(order="F")
    v = sla.expm(Z * p.T) @ np.concatenate([p.P_T.ravel(order="F"), [1.0]])
    return p, att.GainSchedule.constant(K, p.T), v[:n * n].reshape(n, n, order="F")


@pytest.mark.parametrize("w", [20.0, 40.0, 60.0])
def test_a_fast_closed_loop_is_certified_to_its_relative_tolerance(w):
    """The step is halved until two grids agree to 1e-8 of P's scale (the default): on a fast rotation the
    first grids are far coarser than that, so an early acceptance shows as an error far above 1e-8."""
    p, K, P0 = _rotating_game(w)
    c = att.closed_loop_riccati(p, K, 1e7)
    assert c.certified and np.max(np.abs(c.P_at(0.0) - P0)) <= 5e-8 * np.max(np.abs(P0))


def test_the_adaptive_fallback_is_the_same_solution(rover):
    """Beyond the fixed grids scipy's DOP853 integrates the same equation: the same P (symmetric) as the
    Runge-Kutta grids on the saddle-point gain, and the same closed form on a fast closed loop."""
    sc, sol, Kstar = rover
    rk = att.certify(sc.problem, Kstar)
    dp = att._closed_loop_riccati_dop853(sc.problem, Kstar, sc.problem.gamma, 401, 1e-10)
    assert dp.certified and np.max(np.abs(dp.P - rk.P)) <= 1e-6 * np.max(np.abs(rk.P))
    np.testing.assert_array_equal(dp.P, np.swapaxes(dp.P, 1, 2))
    p, K, P0 = _rotating_game(40.0)
    fast = att._closed_loop_riccati_dop853(p, K, 1e7, 401, 1e-10)
    np.testing.assert_allclose(fast.P_at(0.0), P0, rtol=1e-7)


def test_an_adaptive_solve_that_stops_short_escapes_where_it_stopped(rover, monkeypatch):
    """DOP853 stopping before the horizon without its escape event (a failed step: status -1) is an escape at
    the last time it reached, t = T - tau_last; the certificate keeps the solution up to there."""
    from types import SimpleNamespace

    sc, _, Kstar = rover
    p = sc.problem
    real = att.solve_ivp

    def short(*args, t_eval, **kw):
        sol = real(*args, t_eval=t_eval, **kw)
        return SimpleNamespace(t=sol.t[:7], y=sol.y[:, :7], status=-1, t_events=[np.zeros(0)])

    monkeypatch.setattr(att, "solve_ivp", short)
    c = att._closed_loop_riccati_dop853(p, Kstar, p.gamma, 401, 1e-8)
    tau = np.linspace(0.0, p.T, 401)
    assert not c.certified and c.escape_time == pytest.approx(p.T - tau[6], abs=1e-12)
    assert c.P.shape[0] == 7


@pytest.mark.parametrize("case", ["event_at_the_last_point", "non_finite_without_event"])
def test_an_adaptive_solve_that_escapes_on_its_full_grid_is_no_certificate(rover, monkeypatch, case):
    """The escape event firing at the grid's last point (t = 0), or a P that is not finite on a grid the solver
    completed, is an escape: each alone refuses the certificate."""
    from types import SimpleNamespace

    sc, _, Kstar = rover
    p = sc.problem
    real = att.solve_ivp

    def full(*args, **kw):
        sol = real(*args, **kw)
        y = sol.y.copy()
        if case == "event_at_the_last_point":
            return SimpleNamespace(t=sol.t, y=y, status=1, t_events=[np.array([p.T])])
        y[:, -1] = np.nan
        return SimpleNamespace(t=sol.t, y=y, status=0, t_events=[np.zeros(0)])

    monkeypatch.setattr(att, "solve_ivp", full)
    c = att._closed_loop_riccati_dop853(p, Kstar, p.gamma, 401, 1e-8)
    assert not c.certified  # escaping at t = 0: the event's time T - T, or the last time the grid reached
    assert c.escape_time == pytest.approx(0.0, abs=1e-12)


def test_two_passes_agree_on_an_escape_within_one_percent_or_two_steps_and_not_beyond():
    """_agree on two escaping passes (the fine one with twice the steps): escape steps kc, kf agree when
    |2 kc - kf| <= max(2, kf / 100), on both sides of that bound."""
    P = np.zeros((5, 1, 1))
    every = 100  # 400 fine steps
    for kc, kf, want in [(100, 200, True), (100, 202, True), (100, 203, False), (90, 200, False),
                         (150, 299, True), (150, 303, True), (150, 304, False), (120, 200, False)]:
        assert att._agree((P, kc), (P, kf), every, 1e-8) is want, (kc, kf)


def test_the_sampled_cost_is_that_of_an_independent_integration_with_a_fast_gain(rover):
    """The cost (3) of u = -K(t) x under a disturbance held over each step, against scipy's DOP853 of the
    same closed loop with its cost as a state: a gain that changes by up to 30 % per step (linear within each
    step, so classical Runge-Kutta keeps its order) tells a stage read at the wrong time."""
    from scipy.integrate import solve_ivp

    sc, _, Kstar = rover
    p = sc.problem
    dt = 0.01
    grid = np.arange(0.0, p.T + 0.5 * dt, dt)
    Kt = Kstar.sample(grid) * (1.0 + 0.8 * np.sin(40.0 * grid))[:, None, None]
    K = att.GainSchedule(grid, Kt)
    x0 = sc.game.x0 - sc.game.x_r
    sig = lambda t: np.array([0.3 * np.sin(t)])  # noqa: E731
    cost = att.sampled_costs(p, K, p.gamma, x0, [sig], dt=dt)[0]

    def rhs(t, z, d):
        x = z[:-1]
        u = -K(t) @ x
        return np.concatenate([p.A @ x + p.B @ u + p.F @ d,
                               [0.5 * (x @ p.M @ x + u @ p.R @ u - p.gamma**2 * d @ d)]])

    z = np.concatenate([x0, [0.0]])
    for a, b in zip(grid[:-1], grid[1:]):  # step by step: the disturbance is held from each step's start
        z = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-11, atol=1e-12, args=(sig(a),)).y[:, -1]
    want = z[-1] + 0.5 * z[:-1] @ p.P_T @ z[:-1]
    assert cost == pytest.approx(want, rel=2e-6)


def test_the_sampled_signals_take_every_family_at_one_scale_before_the_next():
    """Signal k is family k mod 4, at the bound times SAMPLE_SCALES[k // 4 mod 3]: the first four families
    at the bound, the next four at 3 times it, then 10 times."""
    from rrtqx_verify.certify.learned import SAMPLE_SCALES

    sc = load_scenario("rover-di-game")
    bound = sc.disturbance.admissible or 1.0
    sigs = signal_family(sc, 14, 0)
    dist = [s.__defaults__[0] for s in sigs]
    assert [d.kind for d in dist] == ["sine", "uniform", "bangbang", "bandlimited"] * 3 + ["sine", "uniform"]
    want = [bound * SAMPLE_SCALES[(k // 4) % 3] for k in range(14)]
    assert [d.amplitude for d in dist] == want


@pytest.mark.parametrize("T, dt, steps", [(4.0, 0.01, 400), (1.0, 0.1, 10), (1.05, 0.1, 11)])
def test_the_stage_times_cover_the_horizon_in_whole_steps(T, dt, steps):
    """A horizon of whole steps (T / dt an integer up to rounding) takes exactly those steps, the last stage
    at T; a horizon that is not ends with a shorter step."""
    st = att._stage_times(T, dt).reshape(-1, 4)
    assert st.shape[0] == steps and st[-1, 3] == pytest.approx(T, abs=1e-12) and np.all(np.diff(st[:, 0]) > 0)
