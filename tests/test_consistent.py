"""The consistent learner: its replay buffer, its critic, convergence, identifiability, failures."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from rrtqx.sim.game import learner_config, run_game
from rrtqx.learning.basis import QuadraticFeatures
from rrtqx.learning.consistent import ConsistentLearner
from rrtqx.learning.excitation import ExcitationRule
from rrtqx.learning.hamiltonian import RegressionLayout, solve_critic
from rrtqx.scenario import load_scenario
from rrtqx_verify.checks.compare import compare_run
from rrtqx_verify.checks.randomgames import random_game
from rrtqx_verify.truth.riccati import solve_riccati


def true_map(problem) -> np.ndarray:
    """``vech(E) -> [vech(EA + A'E); vec(EB); vec(EF)]`` from the model (the oracle, not the learner's code)."""
    n = problem.n
    lay = RegressionLayout(n, problem.m, problem.q)
    iu, ju = np.triu_indices(n)
    out = np.zeros((lay.p, lay.nP))
    for a in range(lay.nP):
        E = np.zeros((n, n))
        E[iu[a], ju[a]] = E[ju[a], iu[a]] = 1.0
        H = E @ problem.A + problem.A.T @ E
        out[:, a] = np.concatenate([H[iu, ju], (E @ problem.B).ravel(), (E @ problem.F).ravel()])
    return out


def converged(run, sc, th=(0.10, 0.05, 0.20)) -> tuple[bool, dict]:
    sol = solve_riccati(sc.problem, np.linspace(0, sc.problem.T, 2001), backend="auto")
    c = compare_run(run, sol, "hat:400")
    ok = (run.status == "ok" and c["gain_error"] <= th[0] and c["gain_error_integrated"] <= th[1]
          and c["disturbance_gain_error"] <= th[2])
    return ok, c


@pytest.fixture(scope="module")
def vib_one():
    sc = load_scenario("paper-vi-b-game")
    return sc, run_game(sc, "consistent", 1, seed=3)


def test_replay_buffer_matches_an_independent_computation(vib_one):
    """The kernel's normal equations equal windowed sums computed here from the recorded x, u, d."""
    sc, run = vib_one
    lrn = run.learner_obj
    X, U, D, t = run.x, run.u, run.d, run.t
    h = np.diff(t)
    n = 4
    w = lrn.spw
    G = np.zeros_like(lrn.G[0])
    Hs = np.zeros_like(lrn.Hs[0])
    iu, ju = np.triu_indices(n)
    dbl = np.where(iu == ju, 1.0, 2.0)
    for a in range(0, len(U), w):
        b = min(a + w, len(U))
        xm = 0.5 * (X[a:b] + X[a + 1:b + 1])
        th = np.concatenate([0.5 * np.sum(h[a:b, None] * xm[:, iu] * xm[:, ju] * dbl, axis=0),
                             np.einsum("s,si,sj->ij", h[a:b], xm, U[a:b]).ravel(),
                             np.einsum("s,si,sj->ij", h[a:b], xm, D[a:b]).ravel()])
        dphi = 0.5 * dbl * (X[b, iu] * X[b, ju] - X[a, iu] * X[a, ju])
        c = 1.0 / np.sum(h[a:b] * np.sum(xm**2, axis=1))
        G += c * np.outer(th, th)
        Hs += c * np.outer(th, dphi)
    assert lrn.rows[0] == -(-len(U) // w)
    np.testing.assert_allclose(lrn.G[0], G, rtol=1e-10, atol=1e-12 * np.abs(G).max())
    np.testing.assert_allclose(lrn.Hs[0], Hs, rtol=1e-10, atol=1e-12 * np.abs(Hs).max())


def test_the_true_map_is_the_fixed_point_and_a_flipped_sign_is_not(vib_one):
    sc, run = vib_one
    lrn = run.learner_obj
    G, Hs, Y = lrn.G[0], lrn.Hs[0], lrn.Y[0]
    Lt = true_map(sc.problem)

    def residual(L):
        r2 = np.trace(Y) - 2 * np.sum(L * Hs) + np.sum(L * (G @ L))
        return np.sqrt(max(r2, 0.0) / np.trace(Y))

    assert residual(Lt) < 1e-5
    bad = Lt.copy()
    bad[lrn.layout.group("K")] *= -1.0  # the input enters with the wrong sign
    assert residual(bad) > 100 * max(residual(Lt), 1e-6)
    sol = lrn.solutions[0]
    assert sol.ok and np.linalg.norm(sol.Lmap - Lt) <= 1e-3 * np.linalg.norm(Lt)


@pytest.mark.parametrize("name", ["paper-vi-b-game", "rover-di-game"])
@pytest.mark.parametrize("seed", [0, 17])
def test_converges_on_the_presets(name, seed):
    sc = load_scenario(name)
    run = run_game(sc, "consistent", 8, seed=seed)
    ok, c = converged(run, sc)
    assert ok, c
    assert run.learner_obj.diagnostics()["excitation"]["active"] is False  # relaxed PE: the probe stopped


@pytest.mark.parametrize("seed", [3, 4, 11, 20, 27])
def test_converges_on_random_games(seed):
    """Pinned random games (stable and open-loop unstable, n 2-5, m 1-3, q 1-2, T not a multiple of dt)."""
    sc, info = random_game(seed)
    run = run_game(sc, "consistent", 3, seed=seed)
    ok, c = converged(run, sc)
    assert ok, (info, c)


@pytest.mark.parametrize("name", ["paper-vi-b-game", "rover-di-game"])
def test_online_protocol_learns_from_one_trajectory(name):
    from rrtqx_verify.checks.learn import learn_summary

    out = learn_summary(load_scenario(name), "consistent", 3, seed=2, protocol="online")
    assert out["verdict"]["converged"], out["verdict"]
    assert out["verdict"]["first_horizon_within_gain_threshold"] == 1
    assert max(out["end_of_horizon_gain_error"]) <= 0.10
    assert out["critic"]["solved"] and out["excitation"]["active"] is False


def test_zero_disturbance_says_L_is_not_identifiable(capsys, tmp_path):
    from rrtqx_verify.cli import main

    sc = load_scenario("rover-di-game")
    sc0 = dataclasses.replace(sc, disturbance=dataclasses.replace(sc.disturbance, kind="zero"))
    run = run_game(sc0, "consistent", 2, seed=0)
    d = run.learner_obj.diagnostics()
    assert d["critic"]["solved"]
    L = d["critic"]["groups"]["L"]
    assert L["identifiable"] is False and "zero" in L["reason"]
    text = (load_scenario("rover-di-game").source and
            open(__import__("importlib.resources").resources.files("rrtqx.presets") / "rover-di-game.toml").read())
    f = tmp_path / "rover-d0.toml"
    f.write_text(text.replace('kind = "sine"', 'kind = "zero"'))
    rc = main(["learn", str(f), "--learner", "consistent", "--episodes", "2", "--json"])
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert rc == 1 and out["identifiable"]["L"] is False and out["disturbance_gain_error"] is None
    assert "not identifiable" in cap.err and len(cap.err.strip().splitlines()) == 1


def test_without_excitation_the_critic_is_not_solved_and_says_why():
    sc = load_scenario("paper-vi-b-game")
    run = run_game(sc, "consistent", 1, seed=0, extra={"excitation": ExcitationRule(scale=0.0)})
    d = run.learner_obj.diagnostics()
    assert not d["critic"]["solved"] and "(K)" in d["critic"]["reason"]
    assert d["critic"]["groups"]["K"]["identifiable"] is False
    np.testing.assert_array_equal(run.K_actor, 0.0)  # nothing learned: the actor keeps its zero gains


def test_compiled_horizon_equals_python_stepping():
    """The compiled closed loop and a Python loop over the learner's own observe() agree sample for sample."""
    from rrtqx.sim.closed_loop import run_consistent_horizon
    from rrtqx.sim.disturbance import Disturbance
    from rrtqx.sim.plant import LinearPlant
    from rrtqx.timegrid import step_lengths

    sc, _ = random_game(5)
    sc = dataclasses.replace(sc, problem=sc.problem.with_(T=1.2345))
    cfg = learner_config(sc, extra={"solve_every": 0.3})
    p = sc.problem
    plant = LinearPlant(p.A, p.B, p.F, cfg.dt)
    x0 = (sc.game.x0 - sc.game.x_r)[None]
    tt = cfg.sample_times()
    D = np.stack([Disturbance.from_spec(sc.disturbance, p.q, 1, np.random.default_rng(1))(tk) for tk in tt[:-1]])
    a = ConsistentLearner(cfg, rng=np.random.default_rng(0))
    out = run_consistent_horizon(a, plant, x0, D)
    b = ConsistentLearner(cfg, rng=np.random.default_rng(0))
    b.reset(x0.copy(), 0.0)
    x = x0.copy()
    X = [x[0]]
    hs = step_lengths(cfg.T, cfg.dt)
    Ad, Bd, Fd = plant.Ad, plant.Bd, plant.Fd

    def step(x, u, d, h):  # the compiled loop's arithmetic, in its order (the plant is not under test)
        A_, B_, F_ = (Ad, Bd, Fd) if h == cfg.dt else plant.matrices(h)
        out = np.empty_like(x)
        for i in range(p.n):
            acc = 0.0
            for j in range(p.n):
                acc += A_[i, j] * x[0, j]
            for j in range(p.m):
                acc += B_[i, j] * u[0, j]
            for j in range(p.q):
                acc += F_[i, j] * d[0, j]
            out[0, i] = acc
        return out

    for k, h in enumerate(hs):
        u = b.control()
        x = step(x, u, D[k], h)
        b.observe(x, u, D[k], h, close=k == len(hs) - 1, t=tt[k + 1])
        X.append(x[0])
        if k < len(hs) - 1:
            b.checkpoint()
    b.end_horizon()
    np.testing.assert_array_equal(out["X"], np.array(X))
    assert a.events[0] == b.events[0] and a.rows[0] == b.rows[0] and a.solves[0] == b.solves[0]
    np.testing.assert_array_equal(a.G, b.G)
    np.testing.assert_array_equal(a.WaT, b.WaT)


def test_kernel_compiled_and_interpreted_agree():
    """consistent_observe compiled by numba and run as plain Python give the same state."""
    from rrtqx.learning._consistent_kernel import consistent_observe

    sc = load_scenario("rover-di-game")
    cfg = learner_config(sc)
    rng = np.random.default_rng(4)
    lr = [ConsistentLearner(cfg, batch=3, rng=np.random.default_rng(0)) for _ in range(2)]
    x0 = rng.normal(size=(3, 4))
    for lrn in lr:
        lrn.reset(x0.copy(), 0.0)
        lrn.WaT[:] = rng.normal(size=lrn.WaT.shape)
    rng = np.random.default_rng(5)
    xs = x0 + 0.01 * np.cumsum(rng.normal(size=(40, 3, 4)), axis=0)
    us, ds = rng.normal(size=(40, 3, 2)), rng.normal(size=(40, 3, 1))
    for k in range(40):
        for lrn, f in zip(lr, (consistent_observe, consistent_observe.py_func)):
            c, s = lrn.kernel_args()
            f(np.full(3, (k + 1) * cfg.dt), cfg.dt, k == 39, xs[k], us[k], ds[k], lrn.x_prev, *c, *s)
            lrn.x_prev = xs[k].copy()
    for name in ("G", "Hs", "Y", "rows", "events", "u_hold", "d_hat", "C", "ca", "cd", "thr_nonpos", "sd", "xh"):
        np.testing.assert_allclose(getattr(lr[0], name), getattr(lr[1], name), rtol=1e-12, atol=1e-14, err_msg=name)


def test_horizon_not_a_multiple_of_dt(tmp_path, capsys):
    from rrtqx_verify.cli import main

    text = open(__import__("importlib.resources").resources.files("rrtqx.presets") / "rover-di-game.toml").read()
    f = tmp_path / "odd.toml"
    f.write_text(text.replace("horizon = 10.0", "horizon = 6.61571"))
    rc = main(["learn", str(f), "--learner", "consistent", "--episodes", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["verdict"]["converged"] and out["samples_per_episode"] == 6616
    rc = main(["learn", str(f), "--episodes", "1", "--json"])  # the paper's learner on the same grid
    assert rc == 1 and json.loads(capsys.readouterr().out)["samples_per_episode"] == 6616


def test_divergence_is_a_finding_without_infinities(capsys):
    from rrtqx_verify.cli import main

    rc = main(["learn", "rover-di-game", "--json"])  # the paper's learner diverges on the double integrator
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert rc == 1 and out["status"] == "diverged" and out["cost"] is None and out["gain_error"] is None
    assert cap.err.strip().startswith("paper learner on rover-di-game") and "diverged in episode 1" in cap.err
    assert "Infinity" not in cap.out and "NaN" not in cap.out


def test_dwell_regularises_the_trigger():
    sc = load_scenario("paper-vi-b-game")
    a = run_game(sc, "consistent", 2, seed=0)
    b = run_game(sc, "consistent", 2, seed=0, dwell=0.05)
    assert a.threshold_nonpositive[-1] > 0 and a.min_inter_event_time[-1] < 0.05
    assert b.min_inter_event_time[-1] >= 0.05 - 1e-9 and b.events[-1] < a.events[-1]
    assert converged(b, sc)[0]


def test_critic_reports_an_escape_of_the_learned_game():
    """A gamma below gamma_T: the learned Riccati ODE escapes and the critic says so (no blown-up gains)."""
    sc = load_scenario("rover-di-game")
    lrn = run_game(sc, "consistent", 1, seed=0).learner_obj
    sol = solve_critic(lrn.G[0], lrn.Hs[0], lrn.Y[0], lrn.rows[0], lrn.layout, lrn.M, lrn.R, 0.9, lrn.P_T, 10.0,
                       lrn.nodes)
    assert not sol.ok and sol.escape_time is not None and "escapes" in sol.reason and sol.K is None


def test_quadratic_features_layout_matches_the_critic():
    lay = RegressionLayout(3, 2, 1)
    assert lay.p == 6 + 6 + 3 and list(lay.group("L")) == [12, 13, 14]
    f = QuadraticFeatures(3)
    assert f.p == lay.nP


def _at_rest_far_from_the_waypoint():
    """rover-di-game from rest at a waypoint 5.4 away, under a bounded random disturbance (|d| <= 0.3,
    held 0.2 s): the drift of the state from its last sample never reaches the threshold of (41)."""
    sc = load_scenario("rover-di-game")
    game = dataclasses.replace(sc.game, x0=np.zeros(4))
    dist = dataclasses.replace(sc.disturbance, kind="uniform", amplitude=0.3, hold=0.2)
    return dataclasses.replace(sc, game=game, disturbance=dist)


def test_a_solved_critic_reaches_the_plant_without_drift():
    # before the event after a solve, no event ever fired here: the actor stayed at zero and the
    # learner cost exactly what zero control costs (1408 against the saddle point's 160)
    from rrtqx_verify.checks.learn import learn_summary

    out = learn_summary(_at_rest_far_from_the_waypoint(), "consistent", 2, seed=0)
    b = out["baselines"]
    assert out["critic"]["solved"] and out["events"] > 0
    assert out["cost"] < 0.5 * b["zero_control_cost"], (out["cost"], b)
    assert out["verdict"]["converged"], out["verdict"]["failures"]


def test_a_solve_fires_one_event_at_the_next_sample_the_dwell_allows():
    sc = load_scenario("rover-di-game")
    cfg = dataclasses.replace(learner_config(sc), dwell=0.005)
    lrn = ConsistentLearner(cfg, batch=2, rng=np.random.default_rng(0))
    x0 = np.array([[-5.0, 2.0, 0.0, 0.0]] * 2)
    lrn.reset(x0.copy(), 0.0, probe=False)
    lrn.WaT[:] = 1.0  # a target away from the zero start, as a solve leaves it
    lrn.target_moved[:] = [True, False]
    fired = []
    for k in range(1, 12):  # the state never moves: the gap (2) stays 0
        fired.append(lrn.observe(x0.copy(), lrn.control(), np.zeros((2, 1)), t=k * cfg.dt).copy())
    fired = np.array(fired)
    assert fired[:, 0].tolist() == [False] * 4 + [True] + [False] * 6  # at t = dwell, once
    assert not fired[:, 1].any() and lrn.events.tolist() == [1, 0]
    assert np.all(lrn.u_hold[0] != 0.0) and np.all(lrn.u_hold[1] == 0.0) and not lrn.target_moved.any()


def test_mutant_without_the_event_after_a_solve_stalls(monkeypatch):
    # the stall this event removes: a solved critic, no event, the control actor at its zero start
    from rrtqx_verify.checks.learn import learn_summary

    real = ConsistentLearner.solve

    def solve_without_event(self):
        real(self)
        self.target_moved[:] = False

    monkeypatch.setattr(ConsistentLearner, "solve", solve_without_event)
    out = learn_summary(_at_rest_far_from_the_waypoint(), "consistent", 2, seed=0)
    assert out["critic"]["solved"] and out["events"] == 0
    assert out["cost"] == pytest.approx(out["baselines"]["zero_control_cost"], rel=1e-9)


def test_a_solve_keeps_the_actors_where_they_are_and_weights_are_the_kernels_gains():
    """After a solve the actors restart their relaxation from their current gains (c = 1, W0 = the gains
    they had), so neither jumps; and ``weights`` is the actor the compiled kernel applies, node by node."""
    sc = load_scenario("rover-di-game")
    lrn = run_game(sc, learner="consistent", episodes=1, seed=0).learner_obj
    assert lrn.solutions[0] is not None and lrn.solutions[0].ok
    lrn.t = 0.37 * sc.problem.T  # mid-horizon: both actors part way between W0 and their targets
    lrn.ca[:], lrn.cd[:] = 0.4, 0.3
    _, Wa, Wd = lrn.weights()
    lrn.solve()
    assert lrn.solutions[0].ok and lrn.ca[0] == 1.0 and lrn.cd[0] == 1.0
    _, Wa2, Wd2 = lrn.weights()
    assert np.allclose(Wa2, Wa, rtol=1e-12, atol=1e-12) and np.allclose(Wd2, Wd, rtol=1e-12, atol=1e-12)
    n, m = lrn.n, lrn.m
    Wk = Wa2.reshape(lrn.K, n, m)
    for k in (0, lrn.K // 3, lrn.K - 1):
        assert np.allclose(lrn.actor_gain_at(0, float(lrn.nodes[k])), Wk[k].T, rtol=1e-12, atol=1e-12)


def _schedule(probe: bool, seconds: float = 8.0):
    """The times of the critic's solves and (data seconds, adapt) at each probe-rule update, over a rover-di
    game stepped by Euler with the learner's own input (its probe on or off)."""
    sc = load_scenario("rover-di-game")
    p = sc.problem
    lrn = ConsistentLearner(learner_config(sc), rng=np.random.default_rng(0))
    times, adapts = [], []
    solve, update = lrn.solve, lrn.probes[0].update

    def recorded():
        times.append(lrn.t)
        solve()

    def recorded_update(groups, informative, adapt=True, noise_limited=False):
        adapts.append((float(lrn.rows[0]) * lrn.spw * lrn.cfg.dt, adapt))
        update(groups, informative, adapt=adapt, noise_limited=noise_limited)
    lrn.solve, lrn.probes[0].update = recorded, recorded_update
    x = (sc.game.x0 - sc.game.x_r)[None, :]
    lrn.reset(x.copy(), 0.0, probe=probe)
    Ad, Bd = np.eye(p.n) + lrn.cfg.dt * p.A, lrn.cfg.dt * p.B
    for _ in range(int(round(seconds / lrn.cfg.dt))):
        u = lrn.control()
        x = x @ Ad.T + u @ Bd.T
        lrn.observe(x, u, np.zeros((1, lrn.q)))
        lrn.checkpoint()
    return lrn, np.array(times), adapts


def test_the_critic_solves_and_the_probe_adapts_on_their_clocks():
    """Without a probe the critic never solves: it tries every first_solve_every (0.25 s) from the start, and
    the probe rule adapts exactly once per solve_every (2.5 s) of recorded windows. With the probe a critic
    is learned at one of the early solves, after which they come every solve_every."""
    lrn, times, adapts = _schedule(False)
    assert not lrn.solutions[0].ok
    np.testing.assert_allclose(times, 0.25 * np.arange(1, 33), atol=1e-9)
    assert [d for d, a in adapts if a] == pytest.approx([2.5, 5.0, 7.5], abs=1e-9)
    lrn, times, _ = _schedule(True)
    gaps = np.diff(times)
    k = int(np.argmax(gaps > 1.0))
    assert lrn.solutions[0].ok and times[0] == pytest.approx(0.25, abs=1e-9) and 0 < k < 8
    np.testing.assert_allclose(gaps[:k], 0.25, atol=1e-9)
    np.testing.assert_allclose(gaps[k:], 2.5, atol=1e-9)


def test_quadrature_bias_is_the_fastest_learned_loops_dt_squared(vib_one):
    """quadrature_bias against the model (the oracle): (omega dt)^2 / 4, omega the largest spectral radius of A and
    of A - B K(t) at every tenth node, with the learned K (the learned map's A and B are the model's to 1e-4)."""
    from rrtqx.learning.hamiltonian import quadrature_bias

    sc, run = vib_one
    lrn = run.learner_obj
    sol = lrn.solutions[0]
    assert sol is not None and sol.ok
    p, K = sc.problem, sol.K
    loops = [p.A] + [p.A - p.B @ K[k] for k in range(0, K.shape[0], max(1, K.shape[0] // 10))]
    omega = max(float(np.max(np.abs(np.linalg.eigvals(L)))) for L in loops)
    want = (omega * lrn.cfg.dt) ** 2 / 4.0
    assert quadrature_bias(sol.Lmap, lrn.layout, K, lrn.cfg.dt) == pytest.approx(want, rel=1e-3)


def test_the_kernels_saddle_value_is_the_critics_value(vib_one):
    """The Q-function kernel (20) of the learned critic: minimising over u and maximising over d (the Schur
    complement of its (u, d) block) leaves x'P x, the critic's value, at every time."""
    sc, run = vib_one
    lrn = run.learner_obj
    n = lrn.n
    for t in (0.0, 0.37 * lrn.cfg.T, lrn.cfg.T):
        Q = lrn.kernel(t)[0]
        S = Q[:n, :n] - Q[:n, n:] @ np.linalg.solve(Q[n:, n:], Q[n:, :n])
        np.testing.assert_allclose(S, lrn.value_matrix(t)[0], rtol=1e-9, atol=1e-9 * np.abs(S).max())
