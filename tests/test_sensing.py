"""Imperfect sensing and actuation, the drag plant, and what the critic says about noisy data."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rrtqx.errors import ParameterError, ScenarioError
from rrtqx.learning.hamiltonian import _disturbance_reason, RegressionLayout
from rrtqx.scenario import load_scenario
from rrtqx.sim.game import run_game
from rrtqx.sim.sensing import DRAG_SUBSTEPS, Imperfections, MeasurementNoise, drag_step
from rrtqx_verify.checks.learn import learn_summary, settling_time

PRESET = pathlib.Path(__file__).resolve().parents[1] / "rrtqx" / "presets" / "rover-di-game.toml"


def _scenario(tmp_path, extra: str, name: str = "s"):
    p = tmp_path / f"{name}.toml"
    p.write_text(PRESET.read_text() + "\n" + extra)
    return load_scenario(p)


@pytest.mark.parametrize("extra, key", [
    ("[sensing]\nnoise_std = -0.1\n", "sensing.noise_std"),
    ("[sensing]\nnoise_std = [0.1, 0.2]\n", "sensing.noise_std"),
    ("[sensing]\nnoise_bandwidth = 0\n", "sensing.noise_bandwidth"),
    ("[actuation]\nu_max = 0\n", "actuation.u_max"),
    ("[actuation]\ndelay_steps = -1\n", "actuation.delay_steps"),
    ("[actuation]\ndelay_steps = 1.5\n", "actuation.delay_steps"),
    ("[plant]\ndrag = -1\n", "plant.drag"),
    ("[plant]\ndrag = 0.1\ndrag_states = [4]\n", "plant.drag_states"),
    ("[plant]\ndrag_states = [1, 1]\n", "plant.drag_states"),
    ("[sensing]\nnoise = 0.1\n", "sensing.noise"),
])
def test_bad_tables_name_the_key(tmp_path, extra, key):
    with pytest.raises(ScenarioError) as e:
        _scenario(tmp_path, extra)
    assert f"scenario.{key}:" in str(e.value) and "\n" not in str(e.value)


def test_the_tables_parse(tmp_path):
    sc = _scenario(tmp_path, "[sensing]\nnoise_std = [0.1, 0.1, 0.0, 0.0]\nnoise_bandwidth = 5.0\n"
                             "[actuation]\nu_max = 2.0\ndelay_steps = 3\n[plant]\ndrag = 0.2\n")
    assert not sc.sensing.exact and sc.sensing.noise_bandwidth == 5.0
    assert sc.actuation.u_max == 2.0 and sc.actuation.delay_steps == 3
    assert sc.plant.drag_states == (2, 3)  # the second half of the state: the velocities


def test_delay_then_saturation():
    sc = load_scenario("rover-di-game")
    import dataclasses

    from rrtqx.scenario import ActuationSpec
    from rrtqx.sim.plant import LinearPlant

    sc = dataclasses.replace(sc, actuation=ActuationSpec(u_max=1.0, delay_steps=2))
    p = sc.problem
    imp = Imperfections(sc, LinearPlant(p.A, p.B, p.F, 1e-3), 1, np.random.default_rng(0))
    cmds = [np.array([[0.5, -3.0]]), np.array([[2.0, 0.1]]), np.array([[0.2, 0.3]]), np.array([[0.0, 0.0]])]
    out = [imp.apply(u) for u in cmds]
    assert np.array_equal(out[0], [[0.0, 0.0]]) and np.array_equal(out[1], [[0.0, 0.0]])
    assert np.array_equal(out[2], [[0.5, -1.0]]) and np.array_equal(out[3], [[1.0, 0.1]])
    assert imp.saturated_share == 0.5


def test_noise_keeps_its_std_white_and_coloured():
    from rrtqx.scenario import SensingSpec

    for fc in (None, 2.0):
        v = MeasurementNoise(SensingSpec(noise_std=[0.1, 0.0, 0.3], noise_bandwidth=fc), 3, 1, 1e-3,
                             np.random.default_rng(1)).draw(400_000)[:, 0]
        assert np.allclose(v.std(axis=0), [0.1, 0.0, 0.3], rtol=0.05, atol=1e-12)
        lag = np.corrcoef(v[1:, 0], v[:-1, 0])[0, 1]
        assert (abs(lag) < 0.01) if fc is None else (lag > 0.9)


def test_drag_step_matches_an_ode_solver():
    rng = np.random.default_rng(3)
    A, B, F = rng.normal(size=(4, 4)) * 0.5, rng.normal(size=(4, 2)), rng.normal(size=(4, 1))
    mask = np.array([False, False, True, True])
    x, u, d = rng.normal(size=4), rng.normal(size=2), rng.normal(size=1)

    def f(_t, z):
        return A @ z + B @ u + F @ d - 0.7 * np.where(mask, np.abs(z) * z, 0.0)

    ref = solve_ivp(f, (0.0, 0.01), x, rtol=1e-12, atol=1e-14).y[:, -1]
    out = np.empty(4)
    drag_step(A, B, F, 0.7, mask, x, u, d, 0.01, DRAG_SUBSTEPS, out)
    assert np.allclose(out, ref, rtol=0, atol=1e-11)
    drag_step(A, B, F, 0.0, mask, x, u, d, 0.01, DRAG_SUBSTEPS, out)  # no drag: the linear plant
    assert not np.allclose(out, ref, atol=1e-6)


def test_exact_tables_change_nothing(tmp_path):
    a = run_game(load_scenario("rover-di-game"), "consistent", 2, seed=4)
    b = run_game(_scenario(tmp_path, "[sensing]\nnoise_std = 0.0\n[actuation]\ndelay_steps = 0\n"), "consistent", 2,
                 seed=4)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.K_actor, b.K_actor) and a.costs == b.costs


def test_the_plant_gets_the_saturated_input_and_the_learner_sees_it(tmp_path):
    run = run_game(_scenario(tmp_path, "[actuation]\nu_max = 1.5\ndelay_steps = 2\n"), "consistent", 2, seed=0)
    assert np.max(np.abs(run.u)) <= 1.5 + 1e-12
    assert run.imperfections["saturated_share"] > 0.01 and run.imperfections["delay_steps"] == 2


def test_the_paper_learner_refuses_imperfect_data(tmp_path):
    with pytest.raises(ParameterError, match="consistent learner"):
        run_game(_scenario(tmp_path, "[sensing]\nnoise_std = 0.01\n"), "paper", 1)


@pytest.mark.slow
def test_small_noise_is_learned_and_the_bound_covers_the_error(tmp_path):
    """0.002 (about 0.1 % of the state's RMS): the critic converges, its gain bound covers its true error,
    and the error is the noise's (far above the exact-data error), so the bound is not covering by luck
    of a noiseless run."""
    sc = _scenario(tmp_path, "[sensing]\nnoise_std = 0.002\n")
    out = learn_summary(sc, "consistent", 8, seed=0)
    c = out["critic"]
    assert out["verdict"]["converged"], out["verdict"]
    assert out["critic_gain_error"] <= c["gain_error_bound"] <= 0.1
    assert out["critic_gain_error"] > 1e-4  # the noise shows: it is not the exact-data error (~5e-8)
    assert out["imperfections"]["noise_std"] == 0.002
    assert 0.0 < out["event_rate"] < 1.0


def test_collinear_disturbance_channels_are_named():
    lay = RegressionLayout(2, 1, 2)
    GL = np.ones((4, 4))  # x_i d_1 and x_i d_2 parallel for every i: one signal drives both channels
    msg = _disturbance_reason("r", np.ones(4, dtype=bool), GL, lay)
    assert "d1 and d2 are collinear" in msg
    GL = np.eye(4)
    assert "collinear" not in _disturbance_reason("r", np.ones(4, dtype=bool), GL, lay)
    assert "zero" in _disturbance_reason("r", np.zeros(4, dtype=bool), GL, lay)


def test_settling_time_is_the_time_after_which_it_stays_below():
    snaps = [[1.0, 0.5], [2.0, 0.05], [3.0, 0.2], [4.0, 0.05], [5.0, 0.01]]
    assert settling_time(snaps, 0.1) == 4.0
    assert settling_time(snaps[:3], 0.1) is None
    assert settling_time([[1.0, 0.01]], 0.1) == 1.0
    assert math.isclose(settling_time(snaps, 1.0), 1.0)


def test_default_dwell_is_eight_samples_for_the_consistent_learner_and_zero_for_the_papers():
    from rrtqx.learning.consistent import ConsistentLearner
    from rrtqx.learning.paper import PaperLearner
    from rrtqx.learning.trigger import DEFAULT_DWELL_SAMPLES
    from rrtqx.sim.game import learner_config

    sc = load_scenario("rover-di-game")
    cfg = learner_config(sc)
    assert cfg.dwell is None
    assert ConsistentLearner(cfg).dwell == pytest.approx(DEFAULT_DWELL_SAMPLES * cfg.dt)
    assert PaperLearner(cfg).dwell == 0.0
    assert ConsistentLearner(learner_config(sc, dwell=0.0)).dwell == 0.0


def test_a_trigger_that_fires_at_most_samples_fails_the_verdict_and_the_default_dwell_keeps_it_intermittent():
    """random-2 with (41) as printed fires at about 60 % of the samples (measured 0.62): not intermittent,
    so the verdict fails although the gains are learned; with the default dwell the rate is <= 1/8."""
    from rrtqx_verify.checks.randomgames import random_game

    sc, _ = random_game(2)
    printed = learn_summary(sc, "consistent", 8, seed=2, dwell=0.0)
    assert printed["event_rate"] > 0.2 and printed["gain_error"] < 1e-3
    assert not printed["verdict"]["intermittent"] and not printed["verdict"]["converged"]
    assert any(f.startswith("not intermittent") for f in printed["verdict"]["failures"])
    default = learn_summary(sc, "consistent", 8, seed=2)
    assert default["event_rate"] <= 1 / 8 + 1e-9 and default["verdict"]["converged"]
    assert default["gain_error"] == pytest.approx(printed["gain_error"], rel=1e-3)


def test_a_critic_that_fails_on_noise_alone_backs_off_and_says_so(tmp_path):
    sc = _scenario(tmp_path, "[sensing]\nnoise_std = 0.05\n")
    run = run_game(sc, learner="consistent", episodes=2, seed=0)
    lrn = run.learner_obj
    sol = lrn.solutions[0]
    assert not sol.ok and sol.noise_limited and sol.summary()["noise_limited"]
    # first_solve_every = T/40 would give about 80 solves over two horizons; the back-off far fewer
    assert lrn.solves[0] < 30


def test_navigation_applies_the_limit_and_delay_and_the_controller_sees_the_measurement(tmp_path):
    """The navigation's plant gets the clipped input and the controller the measured state; the exact
    tables leave a navigation as it was (the noise has its own generator, spawned after the others)."""
    import dataclasses

    from navsmall import small_scenario
    from rrtqx.navigation import navigate
    from rrtqx.scenario import ActuationSpec, SensingSpec

    sc, _ = small_scenario(tmp_path)
    seen = []

    class Spy:
        def __call__(self, scenario, config, rng):
            from rrtqx_verify.truth.oracle import OracleFactory

            ctl = OracleFactory()(scenario, config, rng)
            inner = ctl.observe

            def observe(xbar, u, d, h):
                seen.append((np.array(xbar), np.array(u)))
                return inner(xbar, u, d, h)

            ctl.observe = observe
            return ctl

    exact = navigate(sc, seed=1, controller=Spy()).summary()
    assert exact["imperfections"] is None
    seen.clear()
    imp = dataclasses.replace(sc, sensing=SensingSpec(noise_std=0.05), actuation=ActuationSpec(u_max=0.3, delay_steps=2))
    res = navigate(imp, seed=1, controller=Spy(), record_flight=True)
    noisy = res.summary()
    assert noisy["imperfections"]["saturated_share"] > 0.0 and noisy["imperfections"]["delay_steps"] == 2
    true_x = np.asarray(res.flights[0]["x"])[1:]  # the true error states of the first BVP, after each step
    meas = np.array([x for x, _ in seen[:len(true_x)]])
    assert 0.03 < float(np.std(meas - true_x)) < 0.07  # the controller saw x + v, v of std 0.05
    us = np.array([u for _, u in seen])
    assert np.max(np.abs(us)) <= 0.3 + 1e-12 and np.allclose(us[:2], 0.0)  # clipped, and nothing for two samples
    again = navigate(sc, seed=1, controller=Spy()).summary()
    assert again["total_cost"] == exact["total_cost"] and again["min_clearance"] == exact["min_clearance"]


def test_the_probe_boost_raises_to_the_cost_balanced_amplitude_once_and_the_buffer_restarts(tmp_path):
    from rrtqx.learning.excitation import ExcitationRule, ProbeState

    pr = ProbeState(ExcitationRule())
    M, R, x0 = np.eye(2), np.eye(1), np.array([1.0, 0.0])
    pr.arm(M, R, x0)
    small = pr.amplitude
    assert pr.boost() and pr.amplitude == pytest.approx(small / ExcitationRule().scale)
    assert not pr.boost()  # once
    sc = _scenario(tmp_path, "[sensing]\nnoise_std = 0.05\n")
    run = run_game(sc, learner="consistent", episodes=2, seed=0)
    hist = run.learner_obj.probes[0].history
    assert sum("boost" in h for h in hist) == 1


def test_drag_acts_on_the_drag_states(tmp_path):
    """The true plant's drag slows exactly the drag states (the velocities): from rest at a position, the
    drag plant and the linear plant agree; with a velocity, the drag plant's speed is the smaller."""
    from rrtqx.sim.plant import LinearPlant

    sc = _scenario(tmp_path, "[plant]\ndrag = 0.5\n")
    p = sc.problem
    imp = Imperfections(sc, LinearPlant(p.A, p.B, p.F, 0.01), 1, np.random.default_rng(0))
    assert imp.mask.tolist() == [i in sc.plant.drag_states for i in range(p.n)] and imp.mask.any()
    u, d = np.zeros((1, p.m)), np.zeros((1, p.q))
    rest = np.array([[1.0, -2.0, 0.0, 0.0]])
    assert np.allclose(imp.step(rest, u, d), imp.plant.step(rest, u, d), atol=1e-9)
    moving = np.array([[0.0, 0.0, 2.0, -1.0]])
    v_drag, v_lin = imp.step(moving, u, d)[0, 2:], imp.plant.step(moving, u, d)[0, 2:]
    assert np.linalg.norm(v_drag) < np.linalg.norm(v_lin) - 1e-4


def _ratio_of(xs: np.ndarray, starts: dict | None = None) -> float:
    """The learner's second-difference ratio after observing the states ``xs`` (N, n) through the compiled
    kernel; ``starts[k]`` replaces the step's start before sample k (a new horizon)."""
    from rrtqx.learning._consistent_kernel import difference_ratio
    from rrtqx.learning.consistent import ConsistentLearner
    from rrtqx.sim.game import learner_config

    lrn = ConsistentLearner(learner_config(load_scenario("rover-di-game")), rng=np.random.default_rng(0))
    lrn.reset(xs[:1].copy(), 0.0, probe=False)
    u, d = np.zeros((1, lrn.m)), np.zeros((1, lrn.q))
    for k in range(1, len(xs)):
        if starts and k in starts:
            lrn.x_prev = starts[k][None, :].copy()
        lrn.observe(xs[k][None, :], u, d)
    return difference_ratio(lrn.sd[0])


def test_second_difference_ratio_tells_noise_from_smooth_and_kinked_signals():
    """Smooth: 16 cos^4(omega h / 2); kinks (inputs that jump): 6; white noise: 1 (both lags 6 sigma^2)."""
    h, N = 1e-3, 3000
    t = h * np.arange(N)
    w = np.array([2.0, 3.0, 5.0, 7.0])
    smooth = np.sin(np.outer(t, w) + 0.3)
    assert _ratio_of(smooth) == pytest.approx(16.0 * np.cos(w[-1] * h / 2) ** 4, rel=1e-3)
    slopes = np.repeat(np.random.default_rng(0).normal(size=(N // 50, 4)), 50, axis=0)
    kinks = h * np.cumsum(slopes, axis=0)  # straight lines whose slope jumps every 50 samples
    assert _ratio_of(kinks) == pytest.approx(6.0, rel=0.05)
    noise = np.random.default_rng(1).normal(size=(N, 4))
    assert _ratio_of(noise) == pytest.approx(1.0, abs=0.1)
    assert _ratio_of(1e-2 * smooth + 1e-4 * noise) < 3.0  # noise far above the signal's curvature counts


def test_second_differences_restart_at_a_new_horizon():
    """A jump of the state between two horizons is no difference of the signal (a step alone gives about 2)."""
    h = 1e-3
    t = h * np.arange(2000)
    a = np.sin(np.outer(t, [2.0, 3.0, 5.0, 7.0]))
    b = a + 1.0
    xs = np.vstack([a[:1000], b[1000:]])
    assert _ratio_of(xs, starts={1000: b[999]}) == pytest.approx(16.0, rel=1e-3)
    assert _ratio_of(xs) < 3.0  # mutant: the same jump read as part of the signal


def _coarse_game(seed: int, level: float = 0.0):
    import dataclasses

    from rrtqx.scenario import SensingSpec
    from rrtqx_verify.checks.randomgames import random_game, state_rms

    sc, _ = random_game(seed)
    sc = dataclasses.replace(sc, game=dataclasses.replace(sc.game, dt=0.01))
    if level:
        sc = dataclasses.replace(sc, sensing=SensingSpec(noise_std=level * state_rms(sc, seed)))
    return sc


def _boosts(sc, seed: int) -> list:
    run = run_game(sc, learner="consistent", episodes=3, seed=seed)
    return [h for h in run.learner_obj.probes[0].history if "boost" in h], run


def test_exact_data_at_a_coarse_step_are_not_taken_for_noise(monkeypatch):
    """random-14 at dt = 0.01: the quadrature's misfit leaves a residual of 0.011 (above NOISE_RESIDUAL),
    but its measured state is smooth (ratio 8.2), so the probe is not boosted; the residual alone
    (SMOOTH_RATIO = inf, the mutant) boosts it."""
    from rrtqx.learning import hamiltonian

    sc = _coarse_game(14)
    boosts, run = _boosts(sc, 14)
    assert boosts == [] and run.learner_obj.solutions[0].ok
    monkeypatch.setattr(hamiltonian, "SMOOTH_RATIO", math.inf)
    boosts, _ = _boosts(sc, 14)
    assert len(boosts) == 1 and boosts[0]["residual"] > hamiltonian.NOISE_RESIDUAL
    assert boosts[0]["difference_ratio"] > 3.0


def test_noise_at_a_coarse_step_is_still_recognised():
    """random-1 at dt = 0.01 with noise of 0.1 % of the state's RMS: the failed solve's data have ratio
    below 1, and the probe is boosted."""
    from rrtqx.learning.hamiltonian import NOISE_RESIDUAL, SMOOTH_RATIO

    boosts, _ = _boosts(_coarse_game(1, 0.001), 1)
    assert len(boosts) == 1 and boosts[0]["residual"] > NOISE_RESIDUAL
    assert boosts[0]["difference_ratio"] < SMOOTH_RATIO


def test_the_summary_lists_per_state_noise_only_when_it_differs():
    import dataclasses

    from rrtqx.scenario import SensingSpec
    from rrtqx.sim.plant import LinearPlant

    sc = load_scenario("rover-di-game")
    p = sc.problem
    for std, want in (([0.1, 0.2, 0.0, 0.0], [0.1, 0.2, 0.0, 0.0]), ([0.3] * 4, 0.3), (0.05, 0.05), (0.0, 0.0)):
        s2 = dataclasses.replace(sc, sensing=SensingSpec(noise_std=std))
        imp = Imperfections(s2, LinearPlant(p.A, p.B, p.F, 1e-3), 1, np.random.default_rng(0))
        assert imp.summary()["noise_std"] == want, std
