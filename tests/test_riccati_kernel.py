"""The compiled integration of the learned game Riccati ODE (11) (rrtqx.learning._riccati_kernel).

The reference is scipy's DOP853 (an eighth-order pair) at rtol 1e-12 on a right-hand side written here from (11) in numpy
(shared with the kernel only through the map's layout). Random learned maps of several sizes, stable
and unstable, finite and escaping; the escape time of a scalar game against its closed form; a stiff
map against the stiff fallback. Named mutants: each edits the kernel's source in a copy that
``_integrate`` then runs, and the accuracy check must fail.
"""

from __future__ import annotations

import functools
import importlib.util
import inspect
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rrtqx.learning._riccati_kernel as rk
import rrtqx.learning.hamiltonian as ham
from rrtqx.learning.basis import QuadraticFeatures


def _reference_rhs(Lmap, layout, feat, M, R, gamma2):
    n, m, q, nP = layout.n, layout.m, layout.q, layout.nP
    Lx, Lu, Ld = Lmap[:nP], Lmap[nP:nP + n * m], Lmap[nP + n * m:]
    R_inv = np.linalg.inv(R)

    def rhs(_tau, v):
        Gu = (Lu @ v).reshape(n, m)
        Gd = (Ld @ v).reshape(n, q)
        S = Gd @ Gd.T / gamma2 - Gu @ R_inv @ Gu.T
        return Lx @ v + M[feat.i, feat.j] + S[feat.i, feat.j]

    return rhs


def _game(rng):
    """A learned map as a learner would hold one: the exact map of a random game (A with eigenvalues of
    either sign at one of three speeds, n in 1..6, m in 1..3, q in 1..2) with a 1 % relative error on every
    entry; gamma from 0.3 to 10 times |F|, so that some games escape."""
    n, m, q = int(rng.integers(1, 7)), int(rng.integers(1, 4)), int(rng.integers(1, 3))
    layout, feat = ham.RegressionLayout(n, m, q), QuadraticFeatures(n, "features")
    A = rng.normal(size=(n, n)) * rng.choice([0.3, 1.0, 3.0]) / np.sqrt(n)
    B, F = rng.normal(size=(n, m)), rng.normal(size=(n, q))
    Lmap = np.zeros((layout.p, layout.nP))
    for b in range(layout.nP):
        E = np.zeros((n, n))
        E[feat.i[b], feat.j[b]] = E[feat.j[b], feat.i[b]] = 1.0
        Lmap[:, b] = np.concatenate([(A.T @ E + E @ A)[feat.i, feat.j], (E @ B).ravel(), (E @ F).ravel()])
    Lmap *= 1.0 + 0.01 * rng.normal(size=Lmap.shape)
    gamma = float(np.linalg.norm(F, 2) * rng.uniform(0.3, 10.0))
    M = np.eye(n) * rng.uniform(0.1, 10)
    R = np.eye(m) * rng.uniform(0.5, 2)
    return Lmap, layout, feat, M, R, gamma**2, np.eye(n) * rng.uniform(0, 3), float(rng.uniform(1, 10))


@functools.lru_cache(maxsize=None)
def _references(games: int, seed: int) -> tuple:
    """The games, each with its times (the nodes, then random ones) and Radau's solution there (None when
    it escapes, with the escape time)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(games):
        args = _game(rng)
        Lmap, layout, feat, M, R, g2, P_T, T = args
        scale = float(np.linalg.norm(P_T) + np.linalg.norm(M) * T + 1.0)
        escape = lambda _t, v: 1e10 * scale - np.max(np.abs(v))  # noqa: E731
        escape.terminal = True
        ref = solve_ivp(_reference_rhs(Lmap, layout, feat, M, R, g2), (0.0, T), P_T[feat.i, feat.j],
                        method="DOP853", rtol=1e-12, atol=1e-14 * scale, dense_output=True, events=escape)
        t_all = np.concatenate([np.linspace(0.0, T, 201), rng.uniform(0.0, T, 400)])
        if ref.status == 1:
            out.append((args, t_all, None, T - float(ref.t_events[0][0])))
        else:
            out.append((args, t_all, ref.sol(T - t_all).T, None))
    return tuple(out)





def _worst_error(kernel, games: int = 24, seed: int = 3) -> tuple[float, float, int]:
    """The worst relative error of ``_integrate`` (with ``kernel``) on the random games (at the nodes and at
    random times; for an escaping game, of the escape time relative to T); that on the linear equations
    (:func:`_linear_error`); and the number of games integrated to the end (the others escape)."""
    worst, finite = 0.0, 0
    orig = ham._rk
    ham._rk = kernel
    try:
        for args, t_all, V_ref, t_esc in _references(games, seed):
            P, K, L, dense, esc = ham._integrate(*args, t_all[:201])
            if V_ref is None:  # the reference escapes: so must the kernel, at the same time
                worst = max(worst, math.inf if esc is None else abs(esc - t_esc) / args[-1])
                continue
            finite += 1
            if P is None:
                return math.inf, math.inf, finite
            big = max(1.0, float(np.max(np.abs(V_ref))))
            feat = args[2]
            worst = max(worst, float(np.max(np.abs(dense(t_all).T - V_ref))) / big,
                        float(np.max(np.abs(P[:, feat.i, feat.j] - V_ref[:201]))) / big)
    finally:
        ham._rk = orig
    return worst, _linear_error(kernel), finite


def _linear_error(kernel) -> float:
    """The worst relative error of ``_integrate`` (with ``kernel``) on the linear scalar equations
    ``dv/dtau = lambda v + c`` (no quadratic term), whose solution is closed-form, at 500 random times:
    the continuous extension's accuracy between the steps (a cubic Hermite interpolant alone leaves
    about (lambda h)^4 / 384 there)."""
    layout, feat = ham.RegressionLayout(1, 1, 1), QuadraticFeatures(1, "features")
    rng = np.random.default_rng(0)
    orig, worst = ham._rk, 0.0
    ham._rk = kernel
    try:
        for lam in (-3.0, -0.5, 0.5, 2.0):
            c, v0, T = 1.5, 0.7, 4.0
            t = rng.uniform(0.0, T, 500)
            dense = ham._integrate(np.array([[lam], [0.0], [0.0]]), layout, feat, np.eye(1) * c, np.eye(1), 1.0,
                                   np.eye(1) * v0, T, t)[3]
            tau = T - t
            exact = (v0 + c / lam) * np.exp(lam * tau) - c / lam
            worst = max(worst, float(np.max(np.abs(dense(t)[0] - exact)) / np.max(np.abs(exact))))
    finally:
        ham._rk = orig
    return worst


def test_matches_the_reference_on_random_learned_maps():
    worst, linear, finite = _worst_error(rk)
    assert 12 <= finite < 24  # the sample holds finite solutions and escapes
    assert worst <= 3e-7  # measured 8.7e-8 (rtol 1e-9, 24 games of seed 3)
    assert linear <= LINEAR_TOL  # between the steps as good as at them


def test_scalar_escape_time_matches_the_closed_form():
    # -dP/dt = 2 a P + M + c P^2 with c = f^2/gamma^2 - b^2/r > 0: P escapes at tau* from the closed form
    a, b, f, r, g2, Mv, PT, T = 0.3, 1.0, 2.0, 1.0, 1.0, 1.0, 0.5, 20.0
    c = f * f / g2 - b * b / r
    layout, feat = ham.RegressionLayout(1, 1, 1), QuadraticFeatures(1, "features")
    Lmap = np.array([[2 * a], [b], [f]])
    disc = math.sqrt(c * Mv - a * a)
    tau_star = (math.pi / 2 - math.atan((c * PT + a) / disc)) / disc
    out = ham._integrate(Lmap, layout, feat, np.eye(1) * Mv, np.eye(1) * r, g2, np.eye(1) * PT, T, np.array([0.0]))
    assert out[0] is None and out[4] == pytest.approx(T - tau_star, rel=1e-8)


@pytest.mark.parametrize("ratio", [1.5, 3.0])
def test_an_escape_inside_a_long_step_is_timed_on_that_steps_extension(ratio):
    """The scalar game of the closed form, stopped when |P| reaches ``ratio`` P_T: the threshold is crossed
    inside a step of normal length (0.014 and 0.008 s), where the bisection runs on that step's continuous
    extension, and the time it finds is the closed form's to 2e-8 (measured: 2.3e-9 and 3e-10; with the
    first step's extension coefficients instead of the last one's, 2.3e-7 and 9.2e-8)."""
    a, b, f, r, g2, Mv, PT, T = 0.3, 1.0, 2.0, 1.0, 1.0, 1.0, 0.5, 20.0
    c = f * f / g2 - b * b / r
    disc = math.sqrt(c * Mv - a * a)
    thr = ratio * PT
    tau_thr = (math.atan((c * thr + a) / disc) - math.atan((c * PT + a) / disc)) / disc
    consts = (np.array([[2 * a]]), np.array([[b]]), np.array([[f]]), np.array([Mv]), np.array([[1.0 / r]]), 1.0 / g2,
              np.array([0]), np.array([0]))
    out = rk.dopri_backward(np.array([PT]), T, ham.RTOL, ham.ATOL, thr, ham.MAX_RHS_CALLS, *consts)
    assert out[0] == rk.ESCAPE and out[5] >= 3  # several steps before the crossing, not the first one
    assert out[6] == pytest.approx(tau_thr, rel=2e-8)


def test_a_stiff_map_goes_to_the_stiff_solver_and_stays_right():
    rng = np.random.default_rng(11)
    args = _game(rng)
    Lmap, layout, feat, M, R, g2, P_T, T = args
    Lmap = Lmap.copy()
    Lmap[:layout.nP] = -2e4 * np.eye(layout.nP)  # a closed loop at 2e4 rad/s: explicit steps stay near 1e-4 s
    nP = layout.nP
    consts = (np.ascontiguousarray(Lmap[:nP]), np.ascontiguousarray(Lmap[nP:nP + layout.n * layout.m]),
              np.ascontiguousarray(Lmap[nP + layout.n * layout.m:]), np.ascontiguousarray(M[feat.i, feat.j]),
              np.linalg.inv(R), 1.0 / g2, feat.i, feat.j)
    scale = float(np.linalg.norm(P_T) + np.linalg.norm(M) * T + 1.0)
    for budget in (ham.MAX_RHS_CALLS, ham.MAX_RHS_CALLS + 1, 1001):  # any budget, not one the calls hit exactly
        out = rk.dopri_backward(np.ascontiguousarray(P_T[feat.i, feat.j]), T, ham.RTOL, ham.ATOL * scale,
                                1e10 * scale, budget, *consts)
        assert out[0] == rk.STIFF and out[-1] <= budget
    nodes = np.linspace(0.0, T, 51)
    P = ham._integrate(Lmap, layout, feat, M, R, g2, P_T, T, nodes)[0]
    ref = solve_ivp(_reference_rhs(Lmap, layout, feat, M, R, g2), (0.0, T), P_T[feat.i, feat.j], method="Radau",
                    rtol=1e-12, atol=1e-14 * scale, dense_output=True)
    V = ref.sol(T - nodes).T
    assert np.max(np.abs(P[:, feat.i, feat.j] - V)) <= 1e-6 * max(1.0, np.max(np.abs(V)))


#: The closed-form linear equations' tolerance between the steps (see ``_linear_error``).
LINEAR_TOL = 5e-9  # measured 1.6e-9; with the extension dropped 3.1e-8

#: name -> (the kernel's source text, its replacement); each must make the accuracy check fail
KERNEL_MUTANTS = {
    "continuous_extension_dropped": ("acc += _D[r] * k[r, i]", "acc += 0.0 * k[r, i]"),
    "error_estimate_ignored": ("or en > 1.0:", "or en > 1e300:"),
    "disturbance_term_sign": ("s += inv_gamma2 * Gd[i, k] * Gd[j, k]", "s -= inv_gamma2 * Gd[i, k] * Gd[j, k]"),
    "stage_weight": ("[44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0]", "[44 / 45, -56 / 15, 31 / 9, 0.0, 0.0, 0.0]"),
}


def _mutated_kernel(tmp_path, name):
    old, new = KERNEL_MUTANTS[name]
    src = inspect.getsource(rk)
    assert src.count(old) == 1, name
    path = tmp_path / f"_riccati_kernel_{name}.py"
    path.write_text(src.replace(old, new))
    spec = importlib.util.spec_from_file_location(f"_riccati_kernel_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", sorted(KERNEL_MUTANTS))
def test_kernel_mutant_is_caught(name, tmp_path):
    worst, linear, _ = _worst_error(_mutated_kernel(tmp_path, name))
    assert worst > 3e-7 or linear > LINEAR_TOL, f"mutant {name} survived ({worst:.2g}, {linear:.2g})"


def test_the_tableau_is_dormand_princes():
    """The kernel's Butcher tableau satisfies the order conditions of the pair: each row of a sums to its node c,
    the fifth-order weights b integrate t^k exactly for k < 5 (and b c a c = 1/24 ...: one of the 5th order trees
    checked beside), the fourth-order weights b - e for k < 4, and the last stage is b (first same as last)."""
    from rrtqx.learning import _riccati_kernel as rk

    A, c, e = rk._A, rk._C, rk._E
    np.testing.assert_allclose(A.sum(axis=1), c[:A.shape[0]], atol=1e-15)
    b = A[-1]
    b7 = np.r_[b, 0.0]
    bh = b7 - e
    for k in range(5):
        assert b @ c[:6] ** k == pytest.approx(1.0 / (k + 1), abs=1e-14), k
    for k in range(4):
        assert bh @ c ** k == pytest.approx(1.0 / (k + 1), abs=1e-14), k
    assert b @ (A[:6, :6] @ c[:6]) == pytest.approx(1.0 / 6.0, abs=1e-14)
    assert b @ (c[:6] * (A[:6, :6] @ c[:6])) == pytest.approx(1.0 / 8.0, abs=1e-14)
    assert b @ (A[:6, :6] @ (A[:6, :6] @ c[:6])) == pytest.approx(1.0 / 24.0, abs=1e-14)
    assert abs(bh @ c ** 4 - 0.2) > 1e-6  # the embedded pair is of order 4, not 5
    # the continuous extension's correction theta^2 (1 - theta)^2 h sum d_i k_i: it must leave the cubic
    # Hermite interpolant exact for polynomial slopes of degree < 3 (sum d_i c_i^k = 0 for k < 3) and carry
    # the fourth-order term (sum d_i c_i^3 = 1/4), as the rational coefficients do exactly
    d = rk._D
    for k, want in enumerate((0.0, 0.0, 0.0, 0.25)):
        assert d @ c ** k == pytest.approx(want, abs=1e-14), k
