"""Property tests of the theory across random controllable systems (n 2-6, m 1-3, q 1-2, gamma above gamma_T)."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from proofs_checks.intermittent import run_intermittent
from proofs_checks.lemma1 import hamiltonian
from proofs_checks.zeno import tau_lower_bound
from rrtqx_verify.truth.riccati import solve_riccati
from test_learning_properties import random_scenario

systems = st.tuples(st.integers(0, 2**31 - 1), st.integers(2, 6), st.integers(1, 3), st.integers(1, 2))


@settings(max_examples=15)
@given(s=systems, beta=st.sampled_from([0.0, 0.5, 0.9]))
@example(s=(11, 2, 1, 2), beta=0.5)  # a time-varying gain over a long inter-event interval: (14) uses K(t), not K(r_j)
def test_theorem2_lyapunov_decrease_and_no_zeno(s, beta):
    seed, n, m, q = s
    sc = random_scenario(seed, n, m, q)
    sol = solve_riccati(sc.problem, np.linspace(0, sc.problem.T, 401))
    dt = 1e-3
    r = run_intermittent(sol, sc.game.x0, beta, dt=dt)
    xx = np.einsum("si,si->s", r["x"], r["x"])
    excess = (r["Vdot"] + 0.5 * beta**2 * r["lmin_M"] * xx) / xx
    h = r["holds"]
    # Theorem 2: wherever (47) holds, dV*/dt <= -1/2 beta^2 lmin(M) |x|^2
    assert np.all(excess[h] <= 1e-6)
    # no Zeno: the inter-event times are positive and at least the analytic bound (when it is positive)
    iet = np.diff(r["events"])
    if iet.size:
        assert iet.min() >= dt * (1 - 1e-9)
        tau, _ = tau_lower_bound(sol, beta)
        if tau > 0 and h.all():
            assert iet.min() >= tau - dt


@settings(max_examples=15)
@given(s=systems)
def test_lemma1_identity(s):
    seed, n, m, q = s
    sc = random_scenario(seed, n, m, q)
    sol = solve_riccati(sc.problem, np.linspace(0, sc.problem.T, 401))
    p = sol.problem
    rng = np.random.default_rng(seed)
    for _ in range(20):
        t = rng.uniform(0, p.T)
        x, xh = rng.normal(size=(2, n))
        uc, ud = sol.u_star(t, x), sol.u_star(t, xh)
        H = hamiltonian(sol, t, x, ud, sol.d_star(t, x))
        rhs = 0.5 * (uc - ud) @ p.R @ (uc - ud)
        assert abs(H - rhs) <= 1e-7 * max(1.0, abs(rhs), 0.5 * x @ sol.P_at(t) @ x)
        Lt = np.linalg.norm(sol.K_at(t), 2)
        assert H <= 0.5 * np.linalg.eigvalsh(p.R)[-1] * Lt**2 * np.sum((x - xh) ** 2) * (1 + 1e-9) + 1e-12
