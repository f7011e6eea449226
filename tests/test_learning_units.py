"""Unit checks of the learners' smaller pieces, each against an independent formula: the probe
signals (compiled and Python), the paper learner's Q-structure matrix and its probed input, the
consistent learner's kernel (20) and its critic gains against the ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from rrtqx.sim.game import run_game
from rrtqx.learning._consistent_kernel import actor_gain, probe_into
from rrtqx.learning.excitation import initial_amplitude, probe_value
from rrtqx.learning.paper import PaperLearner
from rrtqx.scenario import load_scenario
from rrtqx_verify.truth.riccati import solve_riccati

from test_learning import tiny_config


def test_the_compiled_probe_is_the_documented_multisine():
    rng = np.random.default_rng(0)
    B, m, H = 3, 2, 5
    omega = rng.uniform(0.5, 9.0, (B, m, H))
    phase = rng.uniform(0, 2 * np.pi, (B, m, H))
    amp = np.array([0.0, 0.7, 2.5])
    u_hold = rng.normal(size=(B, m))
    for t in (0.0, 0.37, 4.2):
        u = np.empty((B, m))
        probe_into(u, u_hold, amp, omega, phase, t)
        want = u_hold + np.array([probe_value(amp[b], omega[b], phase[b], t) for b in range(B)])
        indep = u_hold + amp[:, None] * np.sqrt(2.0 / H) * np.sin(omega * t + phase).sum(axis=-1)
        assert np.allclose(u, want, rtol=1e-13, atol=1e-13) and np.allclose(want, indep, rtol=1e-13, atol=1e-13)


def test_the_probe_is_rms_amplitude_per_channel():
    rng = np.random.default_rng(1)
    omega = rng.uniform(1, 30, (1, 8))
    phase = rng.uniform(0, 2 * np.pi, (1, 8))
    t = np.linspace(0, 400, 200001)
    v = np.array([probe_value(1.7, omega, phase, s)[0] for s in t[::50]])
    assert np.sqrt(np.mean(v**2)) == pytest.approx(1.7, rel=0.08)


def test_the_cost_balanced_amplitude():
    M, R = np.diag([10.0, 2.0]), np.diag([0.5, 1.5])
    x = np.array([1.0, -3.0])
    assert initial_amplitude(M, R, x) == pytest.approx(np.sqrt((10 + 18) / 2.0))
    assert initial_amplitude(M, R, np.zeros(2)) == 0.0


def test_actor_gain_interpolates_on_the_hat_basis():
    rng = np.random.default_rng(2)
    K, n, m, T = 5, 3, 2, 2.0
    W0, WT = rng.normal(size=(K, n, m)), rng.normal(size=(K, n, m))
    nodes = np.linspace(0, T, K)
    for c in (0.0, 0.3, 1.0):
        W = WT + c * (W0 - WT)
        for t in (0.0, 0.61, 1.5, T):
            out = np.empty((m, n))
            actor_gain(W0, WT, c, t, T, out)
            want = np.array([[np.interp(t, nodes, W[:, i, j]) for i in range(n)] for j in range(m)])
            assert np.allclose(out, want, rtol=1e-12, atol=1e-12)


def test_paper_structure_matrix_and_probed_input():
    cfg = tiny_config(n=2, m=1, q=1, M=np.diag([2.0, 3.0]), R=np.array([[0.5]]), P_T=np.eye(2) * 0.4,
                      probe_amplitude=0.8)
    lr = PaperLearner(cfg, batch=2, rng=np.random.default_rng(5))
    D = np.zeros((4, 4))
    D[:2, :2], D[2, 2], D[3, 3] = cfg.M, 0.5, -9.0
    assert np.array_equal(lr.D, D)
    lr.reset(np.array([[1.0, -1.0], [0.5, 2.0]]))
    lr.recording[:] = np.array([True, False])
    lr.t = 0.37
    u = lr.control()
    probe = 0.8 * np.sin(lr.probe_w * 0.37 + lr.probe_phi).sum(axis=-1) / 2.0
    assert np.allclose(u[0], lr.u_hold[0] + probe[0]) and np.allclose(u[1], lr.u_hold[1])


@pytest.fixture(scope="module")
def learned():
    sc = load_scenario("rover-di-game")
    run = run_game(sc, "consistent", 8, seed=1)
    return sc, run.learner_obj


def test_the_q_kernel_has_the_structure_of_20(learned):
    sc, lr = learned
    g2 = sc.problem.gamma**2
    n, m, q = sc.problem.n, sc.problem.m, sc.problem.q
    for t in (0.0, 3.3, 9.0):
        Q = lr.kernel(t)[0]
        K, L = (g[0] for g in lr.critic_gains(t))
        assert np.allclose(Q, Q.T)
        assert np.allclose(Q[n + m:, n + m:], -g2 * np.eye(q)) and np.allclose(Q[n:n + m, n:n + m], sc.problem.R)
        assert np.allclose(np.linalg.solve(Q[n:n + m, n:n + m], Q[n:n + m, :n]), K)
        assert np.allclose(-np.linalg.solve(Q[n + m:, n + m:], Q[n + m:, :n]), L)


def test_the_critic_gains_are_the_saddle_point_gains(learned):
    sc, lr = learned
    sol = solve_riccati(sc.problem, np.linspace(0, sc.problem.T, 401), backend="auto")
    for t in (0.5, 4.0, 8.0):
        K, L = (g[0] for g in lr.critic_gains(t))
        Ks, Ls = sol.K_at(t), sol.L_at(t)
        assert np.linalg.norm(K - Ks) <= 0.02 * np.linalg.norm(Ks)
        assert np.linalg.norm(L - Ls) <= 0.05 * np.linalg.norm(Ls)


def test_the_real_kernels_pass_the_law_checks():
    """The gating law checks of the report, run here too: one step of each real kernel against an
    independent step, and the consistent learner's replay buffer against windowed sums."""
    from proofs_checks import laws

    for check in (laws.check_paper_step, laws.check_consistent_buffer):
        r = check()
        assert r.verdict == "PASS", (r.id, r.evidence)


def test_the_compiled_trigger_is_41_as_documented():
    """The shared kernel against the documented Python law (41) and the gap (2), sample by sample."""
    from rrtqx.learning._trigger_kernel import trigger_fires
    from rrtqx.learning.trigger import TriggerConstants, error_gap_sq, trigger_threshold

    rng = np.random.default_rng(9)
    B, n, m, q = 64, 3, 2, 1
    M, R = np.diag([2.0, 3.0, 5.0]), np.diag([0.5, 1.5])
    beta = rng.uniform(0, 0.95, B)
    c = TriggerConstants(M, R, 2.0, beta, 1.3, 0.7, 0.8)
    assert c.lmin_M == 2.0 and c.lmin_R == 0.5 and c.lmax_R == 1.5 and c.gamma2 == 4.0
    assert c.denominator == pytest.approx(4 * 1.5 * (1.3**2 + 0.7**2))
    x, xhat = rng.normal(size=(B, n)), rng.normal(size=(B, n))
    u, d = rng.normal(size=(B, m)), 0.3 * rng.normal(size=(B, q))
    last = rng.uniform(-1, 1, B)
    nonpos, gap, thr, ev = np.zeros(B, np.int64), np.zeros(B), np.zeros(B), np.zeros(B, np.bool_)
    for dwell in (0.0, 0.5):
        fired = np.array([trigger_fires(b, 1.0, x, xhat, u, d, c.lmin_M, c.lmin_R, c.gamma2, c.one_minus_beta2,
                                        c.denominator, c.upper_bar, dwell, last, nonpos, gap, thr, ev) for b in range(B)])
        want_thr = trigger_threshold(c, (x**2).sum(1), (u**2).sum(1), (d**2).sum(1))
        want_gap = error_gap_sq(xhat, x)
        assert np.allclose(thr, want_thr) and np.allclose(gap, want_gap)
        want = (want_gap >= 0.8 * want_thr) & (1.0 - last >= dwell * (1 - 1e-9))
        assert np.array_equal(fired, want) and np.array_equal(ev, want) and 0 < want.sum() < B
    assert nonpos.sum() == 2 * int((want_thr <= 0).sum())


@pytest.mark.parametrize("blocks", ["known", "learned"])
def test_paper_critic_gains_read_the_kernel_blocks(blocks):
    """A critic holding the kernel of known gains K0, L0 gives K0, L0 back, whichever blocks are learned."""
    from rrtqx.learning.basis import QuadraticFeatures

    n, m, q, g = 2, 1, 1, 3.0
    cfg = tiny_config(n=n, m=m, q=q, M=np.diag([2.0, 3.0]), R=np.array([[0.5]]), P_T=np.eye(2) * 0.4,
                      time_basis="constant", blocks=blocks, gamma=g)
    lr = PaperLearner(cfg, batch=1, rng=np.random.default_rng(6))
    K0, L0 = np.array([[0.7, -1.2]]), np.array([[0.3, 0.25]])
    Q = np.zeros((4, 4))
    Q[:2, :2] = np.eye(2) * 5.0
    Q[2, 2], Q[3, 3] = 0.5, -g**2
    Q[2, :2] = Q[:2, 2] = 0.5 * K0[0]
    Q[3, :2] = Q[:2, 3] = g**2 * L0[0]
    lr.Wc[0, 0] = QuadraticFeatures(4).kernel_to_weights(Q)
    assert np.allclose(lr.kernel(1.0)[0], Q)
    K, L = lr.critic_gains(1.0)
    assert np.allclose(K[0], K0) and np.allclose(L[0], L0)


def test_the_disturbance_actor_output_is_its_gain_times_the_state(learned):
    """d_hat (25) after the last sample = the disturbance actor's gain at that time times the state,
    and that gain is the saddle point's L* (the actor has followed the critic)."""
    sc, lr = learned
    K = lr.K
    Wc, Wa, Wd = lr.weights(0)
    Wd = Wd.reshape(K, sc.problem.n, sc.problem.q)
    nodes = np.linspace(0, sc.problem.T, K)
    t = min(lr.t, sc.problem.T)
    Gd = np.array([[np.interp(t, nodes, Wd[:, i, j]) for i in range(sc.problem.n)] for j in range(sc.problem.q)])
    assert np.allclose(lr.d_hat[0], Gd @ lr.x_prev[0], rtol=1e-9, atol=1e-12)
    Ls = solve_riccati(sc.problem, np.linspace(0, sc.problem.T, 401), backend="auto").L_at(t)
    assert np.linalg.norm(Gd - Ls) <= 0.05 * np.linalg.norm(Ls)


def test_the_probe_rule_grows_on_a_stall_and_stops_at_the_quadrature_floor():
    """ProbeState.update over a sequence of predicted errors: an improving error (<= stall_ratio times the last)
    keeps the amplitude, a stalled one doubles it; stall_limit stalls of an identifiable game stop the probe."""
    from rrtqx.learning.excitation import ExcitationRule, ProbeState

    rule = ExcitationRule()
    pr = ProbeState(rule)
    pr.arm(np.eye(2), np.eye(1), np.array([1.0, 0.0]))
    a0 = pr.amplitude

    def groups(err):
        return {g: {"predicted_error": err, "identifiable": True} for g in ("P", "K", "L")}

    pr.update(groups(1.0), False)
    assert pr.amplitude == a0 and pr.stalls == 1  # no earlier error: not improving, nothing to grow from yet
    pr.update(groups(0.5), False)  # 0.5 <= 0.8 * 1.0: improving
    assert pr.amplitude == a0 and pr.stalls == 0
    pr.update(groups(0.45), False)  # 0.45 > 0.8 * 0.5: a stall
    assert pr.amplitude == pytest.approx(rule.growth * a0) and pr.stalls == 1
    for _ in range(rule.stall_limit - 1):
        pr.update(groups(0.44), False)
    assert not pr.active and pr.floor_reached and "quadrature floor" in pr.reason


def test_the_stiff_fallback_finds_a_scalar_escape_and_integrates_what_does_not_escape():
    """scipy's LSODA path of (11) on dv/dtau = c v^2 + 2 al v + q from v(0) = v0: the escape at
    tau* = (pi/2 - atan((c v0 + al) / w)) / w, w = sqrt(c q - al^2), reported as the forward time T - tau*;
    with c = 0 no escape, and the dense solution is the linear ODE's closed form."""
    import math

    from rrtqx.learning.hamiltonian import _lsoda

    c, al, q, v0, T = 1.0, 0.3, 2.0, 0.5, 3.0
    w = math.sqrt(c * q - al * al)
    tau_star = (math.pi / 2 - math.atan((c * v0 + al) / w)) / w
    assert tau_star < T
    dense, esc = _lsoda(lambda _t, v: c * v * v + 2 * al * v + q, np.array([v0]), T, 1.0)
    assert dense is None and esc == pytest.approx(T - tau_star, abs=1e-4)
    dense, esc = _lsoda(lambda _t, v: 2 * al * v + q, np.array([v0]), T, 1.0)
    assert esc is None
    tau = 1.2
    exact = (v0 + q / (2 * al)) * math.exp(2 * al * tau) - q / (2 * al)
    assert float(np.ravel(dense(T - tau))[0]) == pytest.approx(exact, rel=1e-6)


def test_paper_record_data_rows_are_algorithm_4_recomputed():
    """Each recorded buffer row, recomputed from Algorithm 4 with the sample's own U = [x; u; d]:
    ``omega = d/dt(nu) phi(U) + nu grad_x phi(U) xdot`` with xdot = (x_k - x_{k-w}) / span (28), the constant
    ``1/2 U' blkdiag(M, R, -gamma^2 I) U - 1/2 (u_c - u_d)' R (u_c - u_d)`` and the weight 1 / (1 + |omega|^2)^2."""
    cfg = tiny_config(n=2, m=1, q=1, M=np.diag([2.0, 1.0]), P_T=0.4 * np.eye(2), bellman_window=0.03,
                      record_every=0.02, time_basis="legendre:3")
    lr = PaperLearner(cfg, batch=1, rng=np.random.default_rng(7))
    rng = np.random.default_rng(8)
    xs = [np.array([[1.0, -0.5]])]
    lr.reset(xs[0])
    w, N, n = lr.w, lr.N, lr.n
    checked = 0
    for k in range(1, 30):
        u, d = rng.normal(size=(1, 1)), rng.normal(size=(1, 1))
        x = xs[-1] + 0.01 * rng.normal(size=(1, 2))
        c0, u_hold, Wa = int(lr.buf_count[0]), lr.u_hold.copy(), lr.Wa.copy()
        lr.observe(x, u, d)
        xs.append(x)
        if lr.buf_count[0] == c0:
            continue
        t = lr.t
        U = np.r_[x[0], u[0], d[0]]
        dU = np.zeros(N)
        dU[:n] = (x[0] - xs[k - w][0]) / ((w - 1) * cfg.dt + cfg.dt)
        i, j, s = lr.feat.i, lr.feat.j, lr.feat.feature_scale
        phi = U[i] * U[j] * s
        dphi = (dU[i] * U[j] + U[i] * dU[j]) * s
        b, db = lr.basis(t), lr.basis.derivative(t)
        omega = np.concatenate([db[kk] * phi + b[kk] * dphi for kk in range(lr.K)])
        Ga = np.einsum("k,kij->ji", b, Wa[0])
        duc = Ga @ x[0] - u_hold[0]
        const = 0.5 * U @ lr.D @ U - 0.5 * duc @ lr.R @ duc
        np.testing.assert_allclose(lr.buf_omega[0, c0], omega, rtol=1e-12, atol=1e-14)
        assert lr.buf_const[0, c0] == pytest.approx(const, rel=1e-12)
        assert lr.buf_norm[0, c0] == pytest.approx(1.0 / (1.0 + omega @ omega) ** 2, rel=1e-12)
        checked += 1
    assert checked >= 3


# -- pieces of the learners, each against an independent computation --------------------------------------------

def test_hat_derivative_is_each_hats_slope():
    """On a cell of hat:N the two hats that are nonzero fall and rise at N / T, the others are flat: the basis'
    derivative is the difference quotient of the basis itself (exact for piecewise linear functions)."""
    from rrtqx.learning.basis import parse_time_basis

    T, N = 7.0, 14
    b = parse_time_basis(f"hat:{N}", T)
    t = np.array([0.1, 2.3, 4.9, 6.95])  # inside cells, away from the nodes
    h = 1e-4
    db = b.derivative(t)
    np.testing.assert_allclose(db, (b(t + h) - b(t - h)) / (2 * h), rtol=1e-9, atol=1e-9)
    k = np.floor(t / T * N).astype(int)
    for r, kk in enumerate(k):
        assert db[r, kk] == pytest.approx(-N / T, rel=1e-12) and db[r, kk + 1] == pytest.approx(N / T, rel=1e-12)
        assert np.count_nonzero(db[r]) == 2


@pytest.mark.parametrize("T, dt, decades, want_hi", [
    (10.0, 1e-3, 2.0, "decades"),   # the band's top is decades above its bottom
    (10.0, 0.2, 2.0, "nyquist"),    # ... unless the sampling caps it
    (1.0, 0.5, 2.0, "bottom"),      # a cap below the bottom: one frequency, the bottom
])
def test_probe_frequencies_fill_the_rules_band(T, dt, decades, want_hi):
    """draw_probe: log-uniform frequencies from 4 pi / T (two periods per horizon) to the lower of
    ``decades`` above it and ``nyquist_fraction`` of the Nyquist frequency pi / dt, never below the bottom."""
    from rrtqx.learning.excitation import ExcitationRule, draw_probe

    rule = ExcitationRule(components=4000, decades=decades)
    lo = 4.0 * np.pi / T
    hi = {"decades": lo * 10.0**decades, "nyquist": rule.nyquist_fraction * np.pi / dt, "bottom": lo}[want_hi]
    omega, phase = draw_probe(np.random.default_rng(0), 2, T, dt, rule)
    assert omega.shape == phase.shape == (2, 4000)
    assert np.all(omega >= lo * (1 - 1e-12)) and np.all(omega <= hi * (1 + 1e-12))
    assert omega.min() <= lo * (hi / lo) ** 0.01 and omega.max() >= hi * (lo / hi) ** 0.01  # it spans the band
    assert np.all((phase >= 0) & (phase < 2 * np.pi))


def test_paper_buffer_rank_counts_singular_values_above_its_floor():
    """Remark 5's rank: singular values above 1e-9 max(1, s_max) of the recorded rows (a relative floor for large
    rows, an absolute one for small rows)."""
    cfg = tiny_config()
    lr = PaperLearner(cfg, batch=2, rng=np.random.default_rng(0))
    cols = lr.buf_omega.shape[2]
    rng = np.random.default_rng(1)
    for bi, sv in enumerate(([1e3, 1.0, 5e-7], [0.5, 2e-9, 8e-10])):  # floors 1e-6 and 1e-9: rank 2 both
        U, _ = np.linalg.qr(rng.normal(size=(6, 3)))
        V, _ = np.linalg.qr(rng.normal(size=(cols, 3)))
        lr.buf_omega[bi, :6] = U @ np.diag(sv) @ V.T
        lr.buf_count[bi] = 6
    assert lr.buffer_rank().tolist() == [2, 2]


def _block_sums(rng, J=6, rows=40, p=7, nP=3, noise=0.05):
    """Least-squares sums of J blocks of a noisy linear regression ``dphi = theta' f + e`` (and the rows)."""
    theta = rng.normal(size=(p, nP))
    Gb, Hb, Yb, data = np.zeros((J, p, p)), np.zeros((J, p, nP)), np.zeros((J, nP, nP)), []
    for j in range(J):
        F = rng.normal(size=(rows, p))
        D = F @ theta + noise * rng.normal(size=(rows, nP))
        Gb[j], Hb[j], Yb[j] = F.T @ F, F.T @ D, D.T @ D
        data.append((F, D))
    return (Gb, Hb, Yb), data


def test_jackknife_errors_are_the_delete_one_block_spread():
    """jackknife_errors against the delete-one-block jackknife computed here from the rows by lstsq: per group,
    t_975(J-1) sqrt((J-1)/J sum_j |theta_(j) - mean|^2) / |theta|."""
    from scipy import stats

    from rrtqx.learning.hamiltonian import GROUPS, RegressionLayout, _fit, jackknife_errors

    lay = RegressionLayout(2, 1, 1)  # nP = 3, p = 3 + 2 + 2
    blocks, data = _block_sums(np.random.default_rng(2), p=lay.p, nP=lay.nP)
    cols = np.arange(lay.p)
    got = jackknife_errors(blocks, cols, lay, _fit)
    J = len(data)
    F = np.vstack([f for f, _ in data]); D = np.vstack([d for _, d in data])
    full = np.linalg.lstsq(F, D, rcond=None)[0]
    loo = np.array([np.linalg.lstsq(np.vstack([f for i, (f, _) in enumerate(data) if i != j]),
                                    np.vstack([d for i, (_, d) in enumerate(data) if i != j]), rcond=None)[0]
                    for j in range(J)])
    for g in GROUPS:
        idx = lay.group(g)
        dev = loo[:, idx] - loo[:, idx].mean(axis=0)
        want = stats.t.ppf(0.975, J - 1) * np.sqrt((J - 1) / J * np.sum(dev**2)) / np.linalg.norm(full[idx])
        assert got[g] == pytest.approx(want, rel=1e-8), g


def test_relative_residual_is_the_weighted_misfit_of_the_rows():
    """_relative_residual from the sums against sqrt(sum c |dphi - theta' f|^2 / sum c |dphi|^2) over the rows."""
    from rrtqx.learning.hamiltonian import _relative_residual

    rng = np.random.default_rng(3)
    F, D, c = rng.normal(size=(50, 7)), rng.normal(size=(50, 3)), rng.uniform(0.5, 2.0, 50)
    L = rng.normal(size=(7, 3)) * 0.1
    G, H, Y = F.T @ (c[:, None] * F), F.T @ (c[:, None] * D), D.T @ (c[:, None] * D)
    want = np.sqrt(np.sum(c[:, None] * (D - F @ L) ** 2) / np.sum(c[:, None] * D**2))
    assert _relative_residual(G, H, Y, L) == pytest.approx(want, rel=1e-10)
    assert _relative_residual(G, H, np.zeros_like(Y), L) is None  # no data: no residual


def test_instruments_pair_each_window_with_the_one_two_before():
    """The IV sums (compiled _flush): window k adds c_k z f_k' with z the regressor of window k - 2; the first two
    windows add nothing (no instrument yet), the third adds c_3 f_1 f_3'."""
    from rrtqx.learning._consistent_kernel import _flush

    n, p = 2, 7  # nP = 3 features of x in R^2, the regressor's p columns and the intercept
    fi, fj, fs = np.array([0, 0, 1]), np.array([0, 1, 1]), np.array([1.0, 2.0, 1.0])
    rng = np.random.default_rng(4)
    z = lambda *s: np.zeros(s)
    wtheta, wxx, wxa, wcount = z(1, p), z(1), z(1, n), np.zeros(1, np.int64)
    Gi, Hi, Y, rows, wlen = z(1, p + 1, p + 1), z(1, p + 1, 3), z(1, 3, 3), np.zeros(1, np.int64), z(1)
    zprev, zn, Zi, Hz = z(1, 2, p + 1), np.zeros(1, np.int64), z(1, p + 1, p + 1), z(1, p + 1, 3)
    Gb, Hb, Yb = z(1, 8, p + 1, p + 1), z(1, 8, p + 1, 3), z(1, 8, 3, 3)
    fs_, cs = [], []
    for k in range(3):
        f = rng.normal(size=p + 1)
        wtheta[0], wlen[0], wxx[0], wcount[0] = f[:p], f[p], 1.0 / (k + 2.0), 1
        wxa[0] = rng.normal(size=n)
        _flush(0, rng.normal(size=n), fi, fj, fs, wtheta, wxx, wxa, wcount, Gi, Hi, Y, rows, wlen, zprev, zn, Zi, Hz,
               Gb, Hb, Yb)
        fs_.append(f)
        cs.append(k + 2.0)
        if k < 2:
            assert not Zi.any() and not Hz.any()
    np.testing.assert_allclose(Zi[0], cs[2] * np.outer(fs_[0], fs_[2]), rtol=1e-12)
    assert rows[0] == 3 and zn[0] == 3


def test_second_differences_start_at_the_first_step():
    """The noise test's history (compiled): from a fresh start the first step's start x_0 is the oldest sample,
    so after four steps the energies are |x_3 - 2 x_2 + x_1|^2 (lag 1) and |x_4 - 2 x_2 + x_0|^2 (lag 2)."""
    from rrtqx.learning._consistent_kernel import _second_differences

    rng = np.random.default_rng(6)
    xs = rng.normal(size=(6, 3))
    xh, nh, sd = np.zeros((1, 4, 3)), np.zeros(1, np.int64), np.zeros((1, 2))
    for k in range(1, 5):
        _second_differences(0, xs[k - 1][None], xs[k][None], xh, nh, sd)
    assert sd[0, 0] == pytest.approx(np.sum((xs[3] - 2 * xs[2] + xs[1]) ** 2), rel=1e-12)
    assert sd[0, 1] == pytest.approx(np.sum((xs[4] - 2 * xs[2] + xs[0]) ** 2), rel=1e-12)
    _second_differences(0, xs[4][None], xs[5][None], xh, nh, sd)
    assert sd[0, 0] == pytest.approx(np.sum((xs[3] - 2 * xs[2] + xs[1]) ** 2 + (xs[4] - 2 * xs[3] + xs[2]) ** 2),
                                     rel=1e-12)


def test_a_new_horizon_reports_no_gap_and_no_threshold_yet():
    """After a reset the trigger's reported gap and threshold are those of no sample: zero."""
    from rrtqx.learning.consistent import ConsistentLearner

    cfg = tiny_config()
    lr = ConsistentLearner(cfg, rng=np.random.default_rng(0))
    lr.reset(np.ones((1, 1)))
    for _ in range(5):
        lr.observe(np.full((1, 1), 0.5), np.ones((1, 1)), np.ones((1, 1)))
    assert lr.gap[0] != 0.0 and lr.threshold[0] != 0.0
    lr.reset(np.ones((1, 1)))
    assert lr.gap[0] == 0.0 and lr.threshold[0] == 0.0


def test_the_boost_raises_the_probe_to_the_cost_balanced_amplitude_once():
    """ProbeState.boost: amplitude a0 / scale (capped at max_growth a0), once; never without a start amplitude."""
    from rrtqx.learning.excitation import ExcitationRule, ProbeState

    rule = ExcitationRule(scale=0.01)
    pr = ProbeState(rule)
    pr.arm(np.eye(1), np.eye(1), np.array([1.23]))
    a0 = pr.a0
    assert a0 == pytest.approx(0.0123) and pr.amplitude == pytest.approx(a0)
    assert pr.boost() and pr.amplitude == pytest.approx(a0 / 0.01, rel=1e-12)  # 1.23, not its floor
    assert not pr.boost()  # once
    idle = ProbeState(rule)
    idle.arm(np.eye(1), np.eye(1), np.zeros(1))  # x = 0: no start amplitude
    assert idle.a0 == 0.0 and not idle.boost() and not idle.boosted


@pytest.mark.parametrize("name", ["doubling", "final_error", "final_error_sign", "blocks", "critic_disturbance",
                                  "rank_target"])
def test_every_paper_option_is_checked(name):
    from rrtqx.errors import ParameterError

    with pytest.raises(ParameterError, match=f"learner.{name}"):
        tiny_config(**{name: "bogus"})


def test_the_paper_kernels_rank_counts_singular_values_above_its_floor():
    """The compiled rank of the paper learner's recorded rows: above 1e-9 max(1, s_max), as buffer_rank."""
    from rrtqx.learning._kernels import _rank

    rng = np.random.default_rng(1)
    for sv, want in (([1e3, 1.0, 5e-7], 2), ([0.5, 2e-9, 8e-10], 2), ([0.5, 0.2, 0.1], 3)):
        U, _ = np.linalg.qr(rng.normal(size=(6, 3)))
        V, _ = np.linalg.qr(rng.normal(size=(9, 3)))
        Om = np.zeros((10, 9))
        Om[:6] = U @ np.diag(sv) @ V.T
        assert _rank(Om, 6) == want
    assert _rank(np.zeros((4, 9)), 0) == 0


def _unit_gram(blocks):
    """A scaled normal matrix with these diagonal blocks (unit diagonal after scaling) and no cross terms."""
    from scipy.linalg import block_diag

    G = block_diag(*blocks)
    d = np.sqrt(np.diag(G))
    return G / np.outer(d, d), G


def test_group_diagnostics_report_each_groups_spectrum():
    """Without cross terms a group's Schur complement is its own block: rank, smallest scaled singular value and
    condition number are its block's; the default active columns are the non-empty ones."""
    from rrtqx.learning.hamiltonian import RegressionLayout, group_diagnostics

    lay = RegressionLayout(2, 1, 1)  # P: 3 columns, K: 2, L: 2
    rng = np.random.default_rng(7)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    P = Q @ np.diag([1.6, 1.0, 0.4]) @ Q.T  # unit diagonal wanted: rescale to a correlation matrix
    dP = np.sqrt(np.diag(P))
    P = P / np.outer(dP, dP)
    Gs = np.eye(lay.p)
    Gs[:3, :3] = P
    ev = np.linalg.eigvalsh(P)
    out = group_diagnostics(Gs, lay, 1e-6)
    assert out == group_diagnostics(Gs, lay, 1e-6, active=np.diag(Gs) > 0)
    assert out["P"]["rank"] == 3 and out["P"]["min_scaled_sv"] == pytest.approx(np.sqrt(ev[0]), rel=1e-10)
    assert out["P"]["condition"] == pytest.approx(np.sqrt(ev[-1] / ev[0]), rel=1e-10)
    assert out["K"]["condition"] == pytest.approx(1.0) and out["K"]["identifiable"]
    # coupled groups: each group's spectrum is its Schur complement's, the other (default: non-empty) columns fitted
    A = rng.normal(size=(40, lay.p))
    Gc = A.T @ A
    Gc /= np.outer(np.sqrt(np.diag(Gc)), np.sqrt(np.diag(Gc)))
    out = group_diagnostics(Gc, lay, 1e-6)
    for g in ("P", "K", "L"):
        i = lay.group(g)
        o = np.setdiff1d(np.arange(lay.p), i)
        S = Gc[np.ix_(i, i)] - Gc[np.ix_(i, o)] @ np.linalg.solve(Gc[np.ix_(o, o)], Gc[np.ix_(o, i)])
        assert out[g]["min_scaled_sv"] == pytest.approx(np.sqrt(np.linalg.eigvalsh(S)[0]), rel=1e-8), g


def test_collinear_disturbance_channels_are_named():
    """_disturbance_reason: two channels driven by one signal are named as collinear, an independent one is not."""
    from rrtqx.learning.hamiltonian import RegressionLayout, _disturbance_reason

    n, q, N = 2, 3, 400
    lay = RegressionLayout(n, 1, q)
    rng = np.random.default_rng(8)
    x, s = rng.normal(size=(N, n)), rng.normal(size=N)
    for same, want in (((0, 1), "d1 and d2"), ((1, 2), "d2 and d3"), ((0, 2), "d1 and d3")):
        d = rng.normal(size=(N, q))
        d[:, same[1]] = 2.0 * d[:, same[0]]  # one signal drives both
        cols = np.stack([x[:, i] * d[:, j] for i in range(n) for j in range(q)], axis=1)
        GL = cols.T @ cols
        dd = np.sqrt(np.diag(GL))
        msg = _disturbance_reason("why", np.ones(n * q, bool), GL / np.outer(dd, dd), lay)
        assert f"channels {want} are collinear" in msg and msg.count(" and d") == 1, msg
    cols = np.stack([x[:, i] * s * (j + 1) + rng.normal(size=N) for i in range(n) for j in range(q)], axis=1)
    GL = cols.T @ cols
    dd = np.sqrt(np.diag(GL))
    assert "collinear" not in _disturbance_reason("why", np.ones(n * q, bool), GL / np.outer(dd, dd), lay)


def test_the_paper_buffer_stops_at_its_capacity():
    """Data that never reach the rank target (a state at rest) fill the paper learner's buffer to its capacity and
    no further."""
    lr = PaperLearner(tiny_config(), batch=1, rng=np.random.default_rng(0))
    lr.reset(np.ones((1, 1)))
    for _ in range(3000):
        lr.observe(np.ones((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    assert lr.buf_count[0] == lr.buffer_cap and lr.buffer_rank()[0] < lr.rank_target


def test_paper_critic_gains_are_the_kernels_blocks():
    """critic_gains (known blocks): K = R^-1 Q_ux and L = Q_dx / gamma^2, the rows of u and of d in the kernel."""
    cfg = tiny_config()
    lr = PaperLearner(cfg, batch=2, rng=np.random.default_rng(3))
    lr.Wc[:] = np.random.default_rng(4).normal(size=lr.Wc.shape)
    Q = lr.kernel(0.3)
    n, m = cfg.n, cfg.m
    Kc, Lc = lr.critic_gains(0.3)
    rows_u, rows_d = list(range(n, n + m)), list(range(n + m, n + m + cfg.q))
    np.testing.assert_allclose(Kc, np.linalg.inv(cfg.R) @ Q[:, rows_u][:, :, :n], rtol=1e-12)
    np.testing.assert_allclose(Lc, Q[:, rows_d][:, :, :n] / cfg.gamma**2, rtol=1e-12)


def test_the_first_solves_interval_doubles_with_each_noisy_failure():
    """_solve_interval: first_solve_every 2^k after k solves that failed on noise alone, at most solve_every."""
    from rrtqx.learning.consistent import ConsistentLearner

    lr = ConsistentLearner(tiny_config(), rng=np.random.default_rng(0))
    first, every = lr.first_solve_every, lr.solve_every
    assert every / first >= 8
    for k in range(6):
        lr.noisy_fails = k
        assert lr._solve_interval() == pytest.approx(min(every, first * 2.0**k), rel=1e-12)


def test_the_instrumental_fit_recovers_an_exact_map():
    """_fit_iv with instruments that make it least squares (Z = G): the map of exact data, zero residual."""
    from rrtqx.learning.hamiltonian import RESIDUAL_FLOOR, _fit_iv

    rng = np.random.default_rng(9)
    F, theta = rng.normal(size=(60, 7)), rng.normal(size=(7, 3))
    D = F @ theta
    G, H, Y = F.T @ F, F.T @ D, D.T @ D
    L, rel = _fit_iv(G, H, Y, G, H, np.arange(7))
    np.testing.assert_allclose(L, theta, rtol=1e-9, atol=1e-10)
    assert rel == pytest.approx(RESIDUAL_FLOOR, abs=1e-7)


def test_a_noisy_residual_needs_a_rough_signal():
    """_noisy_residual: a residual above NOISE_RESIDUAL is noise's only when the second-difference ratio is below
    SMOOTH_RATIO (or unmeasured)."""
    from rrtqx.learning.hamiltonian import NOISE_RESIDUAL, SMOOTH_RATIO, _noisy_residual

    big = 10 * NOISE_RESIDUAL
    assert _noisy_residual(big, 1.0) and _noisy_residual(big, None) and _noisy_residual(big, 0.99 * SMOOTH_RATIO)
    assert not _noisy_residual(big, 16.0) and not _noisy_residual(big, SMOOTH_RATIO)
    assert not _noisy_residual(0.5 * NOISE_RESIDUAL, 1.0) and not _noisy_residual(None, 1.0)


def test_a_jackknifed_gain_bound_carries_the_quadrature_bias(monkeypatch):
    """On noisy windows whose group errors pass JACKKNIFE_GAIN_FROM, the reported bound of the control gain is
    its own jackknife error through the Riccati ODE (11) plus the quadrature's bias bound, the two added."""
    import rrtqx.learning.hamiltonian as ham

    rng = np.random.default_rng(0)
    lay = ham.RegressionLayout(1, 1, 1)
    theta = np.array([[-0.6], [1.0], [0.5]])  # a scalar game's map with a saddle point at gamma = 3
    J, rows = 8, 50
    Gb, Hb, Yb = np.zeros((J, 3, 3)), np.zeros((J, 3, 1)), np.zeros((J, 1, 1))
    for j in range(J):
        F = rng.normal(size=(rows, 3))
        D = F @ theta + 0.02 * rng.normal(size=(rows, 1))
        Gb[j], Hb[j], Yb[j] = F.T @ F, F.T @ D, D.T @ D
    seen = []
    real = ham._jackknife_gain
    monkeypatch.setattr(ham, "_jackknife_gain", lambda *a: seen.append(real(*a)) or seen[-1])
    sol = ham.solve_critic(Gb.sum(0), Hb.sum(0), Yb.sum(0), J * rows, lay, np.eye(1), np.eye(1), 3.0,
                           0.4 * np.eye(1), 2.0, np.linspace(0.0, 2.0, 21), blocks=(Gb, Hb, Yb), dt=0.01)
    assert sol.ok and len(seen) == 1 and max(sol.groups[g]["predicted_error"] for g in "PK") > ham.JACKKNIFE_GAIN_FROM
    assert sol.quadrature_bias > 0 and sol.gain_error_bound == pytest.approx(seen[0] + sol.quadrature_bias, rel=1e-12)


def test_a_paper_learner_without_a_batch_size_is_one_game():
    from test_learning import tiny_config

    from rrtqx.learning.paper import PaperLearner

    assert PaperLearner(tiny_config()).B == 1


def test_the_learners_default_window_is_the_scenarios():
    """LearnerConfig's Bellman window defaults to the scenario's default, 0.01 s (two places, one value)."""
    import dataclasses

    from rrtqx.learning.config import LearnerConfig
    from rrtqx.scenario import LearningSpec

    def default(cls):
        return {f.name: f.default for f in dataclasses.fields(cls)}["bellman_window"]

    assert default(LearnerConfig) == default(LearningSpec) == 0.01
