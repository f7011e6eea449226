"""The game's maximiser as a disturbance (rrtqx_verify.truth.adversary): against the saddle-point
gain it attains the saddle value (Theorem 1) and no sampled admissible disturbance costs more; a
navigation hands it the BVP's clock and error state; Monte-Carlo trials draw it beside the
open-loop families."""

from __future__ import annotations

import numpy as np
import pytest

from rrtqx.errors import ParameterError
from rrtqx.experiments.montecarlo import run_montecarlo
from rrtqx.navigation import navigate
from rrtqx.scenario import load_scenario
from rrtqx.sim.disturbance import Disturbance, with_disturbance
from rrtqx.sim.plant import LinearPlant
from rrtqx_verify.truth.adversary import MaximiserDisturbance, MaximiserFactory
from rrtqx_verify.truth.riccati import NoSaddlePoint, solve_riccati

DT = 0.01


@pytest.fixture(scope="module")
def game():
    p = load_scenario("rover-di-game").problem
    return p, solve_riccati(p, np.linspace(0.0, p.T, 2001))


def _cost_under_saddle_gain(p, sol, dist, x0, sign=1.0):
    """The cost (3) of u = -K* x against ``dist``, stepped as the navigation steps (trapezoid cost)."""
    plant, x, J, t = LinearPlant(p.A, p.B, p.F, DT), x0.copy(), 0.0, 0.0
    for _ in range(int(round(p.T / DT))):
        u = -sol.K_at(min(t, p.T)) @ x
        d = sign * dist.sample(t, t, x)[0]
        xn = plant.step(x[None], u[None], d[None])[0]
        xm = 0.5 * (x + xn)
        J += 0.5 * DT * (xm @ p.M @ xm + u @ p.R @ u - p.gamma**2 * d @ d)
        x, t = xn, t + DT
    return J + 0.5 * x @ p.P_T @ x


def test_the_unclipped_maximiser_is_13_and_the_clipped_one_stays_in_the_box(game):
    p, sol = game
    x = np.array([3.0, -2.0, 0.5, 0.1])
    free, boxed = MaximiserDisturbance(sol, 1e9, DT), MaximiserDisturbance(sol, 0.05, DT)
    for t in (0.0, 2.5, p.T):
        assert np.allclose(free.sample(0.0, t, x)[0], sol.d_star(t, x), rtol=1e-6, atol=1e-9)
        d = boxed.sample(0.0, t, 100 * x)[0]
        assert np.all(np.abs(d) <= 0.05) and np.allclose(np.abs(d), 0.05)
        assert np.all(np.sign(d) == np.sign(sol.d_star(t, x)))


@pytest.mark.parametrize("bound", [1e9, 0.3])
def test_against_the_saddle_gain_it_attains_the_value_and_nothing_sampled_costs_more(game, bound):
    p, sol = game
    x0 = np.array([3.0, -2.0, 0.5, 0.0])
    V = sol.value(x0)
    m = MaximiserDisturbance(sol, bound, DT)
    J = _cost_under_saddle_gain(p, sol, m, x0)
    assert abs(J - V) <= 1e-3 * V
    amp = min(bound, 0.3)
    for kind in ("sine", "uniform", "bangbang", "bandlimited", "zero"):
        for s in range(2):
            dist = Disturbance(kind, p.q, 1, amplitude=amp, hold=0.2, rng=np.random.default_rng(s))
            assert _cost_under_saddle_gain(p, sol, dist, x0) <= J + 1e-9
    # mutant: the maximiser with its sign flipped is caught (it no longer attains the value)
    assert _cost_under_saddle_gain(p, sol, m, x0, sign=-1.0) < V - 0.1


def test_a_navigation_hands_the_adversary_its_bvp_clock_and_error_state():
    sc = load_scenario("rover-di")
    seen = []

    class Spy:
        kind = "spy"

        def sample(self, t, t_bvp, xbar):
            seen.append((t, t_bvp, np.array(xbar)))
            return np.zeros((1, 1))

    r = navigate(dataclass_short(sc), 3, disturbance=lambda scenario, rng: Spy(), record=False)
    assert r.summary()["bvps"] >= 1 and len(seen) > 100
    t, tb, xb = zip(*seen)
    assert np.all(np.diff(t) > 0) and min(tb) == 0.0 and max(tb) <= sc.problem.T + 1e-9
    assert np.linalg.norm(xb[0]) > 1.0  # the first error state is the distance to the first waypoint


def dataclass_short(sc, max_time=8.0):
    import dataclasses
    return dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=max_time))


def test_monte_carlo_draws_the_maximiser_beside_the_open_loop_families():
    sc = with_disturbance(dataclass_short(load_scenario("rover-di"), 6.0), None, 0.3)
    out = run_montecarlo(sc, 2, seed=5, executor="serial", families=("sine", MaximiserFactory()))
    assert [r["disturbance"] for r in out["trials"]] == ["sine", "maximiser"]
    assert set(out["totals_by_family"]) == {"sine", "maximiser"}
    assert all(v["trials"] == 1 for v in out["totals_by_family"].values())


def test_bad_bound_and_a_game_without_saddle_point_are_refused():
    with pytest.raises(ParameterError, match="bound"):
        MaximiserFactory(-1.0)
    with pytest.raises(ParameterError, match="bound"):
        MaximiserFactory(float("nan"))
    with pytest.raises(NoSaddlePoint):
        MaximiserFactory(0.3)(load_scenario("paper-vi-a"))
