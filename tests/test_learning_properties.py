"""Property tests over random systems: which laws hold the ground truth as a fixed point."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rrtqx.sim.game import run_game
from rrtqx.scenario import parse_scenario
from rrtqx_verify.checks.compare import fixed_point_residuals
from rrtqx_verify.truth.gamma import gamma_horizon
from rrtqx_verify.truth.riccati import solve_riccati
from systems import controllable_pair, spd


def random_scenario(seed: int, n: int, m: int, q: int):
    rng = np.random.default_rng(seed)
    A, B = controllable_pair(rng, n, m, shift=-0.2)
    F = rng.normal(size=(n, q))
    M, R = spd(rng, n), spd(rng, m)
    raw = {
        "system": {"A": A.tolist(), "B": B.tolist(), "F": F.tolist()},
        "cost": {"M": M.tolist(), "R": R.tolist(), "gamma": 100.0, "P_T": (0.2 * np.eye(n)).tolist(), "horizon": 2.0},
        "game": {"x0": rng.normal(size=n).tolist(), "x_r": [0.0] * n, "dt": 0.002},
        "disturbance": {"kind": "sine", "amplitude": 0.2, "frequency": 1.3},
        "learning": {"alpha_c": 20.0, "alpha_a": 0.5, "alpha_d": 1.0},
        "trigger": {"beta": 0.5, "L": 5.0, "L1": 1.0},
    }
    sc = parse_scenario(raw)
    gT = gamma_horizon(sc.problem)
    raw["cost"]["gamma"] = float(max(2.0 * gT, 0.5))  # gamma above gamma_T: a saddle point exists
    return parse_scenario(raw)


@settings(max_examples=12)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 4), m=st.integers(1, 2), q=st.integers(1, 2))
def test_truth_is_the_fixed_point_of_the_actor_laws_and_not_of_the_critic(seed, n, m, q):
    sc = random_scenario(seed, n, m, q)
    sol = solve_riccati(sc.problem, np.linspace(0, sc.problem.T, 401))
    run = run_game(sc, "paper", 1, seed=seed % 1000, init_scale=0.1)
    res = fixed_point_residuals(run, sol)
    assert res["control_actor_e_a"] < 1e-9
    assert res["disturbance_actor_e_d"] < 1e-9
    # e_c2 imposes 1/2 x'P(T)x at every t: not zero at the truth unless P(t) = P_T
    assert res["critic_e_c2"] > 1e-3
    # a flipped sign in either actor law moves the fixed point away from the truth
    bad = fixed_point_residuals(run, sol, actor_sign=-1.0, disturbance_sign=-1.0)
    assert bad["control_actor_e_a"] > 1.0
    assert bad["disturbance_actor_e_d"] > 1.0
