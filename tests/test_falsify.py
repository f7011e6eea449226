"""The falsifier of the navigation: the STL robustness, the search, the counterexample replayed exactly,
the command's exit codes, and the [planner] augmentation switch. Mutants kept as tests: a specification
without its clearance conjunct, a search that ignores its candidate, a simulation that flies the
scenario's disturbance instead of the candidate."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from rrtqx.errors import ParameterError, ScenarioError
from rrtqx.scenario import load_scenario, parse_scenario
from rrtqx_verify.falsify import falsify_navigation, spec
from rrtqx_verify.falsify.search import SearchSettings, search
from rrtqx_verify.falsify.signals import PiecewiseConstant
from rrtqx_verify.falsify.simulate import Simulation

ROOT = Path(__file__).resolve().parents[1]
WORLD = """
[world]
bounds = [[-20.0, 20.0], [-20.0, 20.0]]
trees = 12
tree_radius = [1.0, 2.0]
min_gap = 2.5
clear_radius = 4.0

[planner]
delta = 3.0
initial_nodes = 500
samples_per_second = 10.0
"""
#: The small world's seed and bound at which the constant push collides (augmentation off).
SEED, BOUND = 3, 1.5


def small_rover_text(extra_planner: str = "") -> str:
    """rover-di in a 40 x 40 forest of 12 trees, start [-15, 15], goal [12, -12], max_time 120 s."""
    text = resources.files("rrtqx.presets").joinpath("rover-di.toml").read_text()
    text = text.replace("start = [-40.0, 40.0, 0.0, 0.0]", "start = [-15.0, 15.0, 0.0, 0.0]")
    text = text.replace("goal = [0.0, -40.0, 0.0, 0.0]", "goal = [12.0, -12.0, 0.0, 0.0]")
    text = text.replace("max_time = 600.0", "max_time = 120.0")
    return text[:text.index("\n[world]")] + "\n" + WORLD + extra_planner


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    f = tmp_path_factory.mktemp("falsify") / "small-rover.toml"
    f.write_text(small_rover_text())
    return load_scenario(f), f


@pytest.fixture(scope="module")
def found(small, tmp_path_factory):
    """One search that finds a collision (the constant push, augmentation off) and saves it."""
    sc, _ = small
    out = tmp_path_factory.mktemp("ce") / "ce.json"
    return falsify_navigation(sc, BOUND, 3, SEED, augmentation=False, starts=2, out=out), out


def _trace(c, g, r, dt=0.01):
    n = len(c)
    t = dt * np.arange(1, n + 1)
    return spec.Trace(t, np.asarray(c, float), np.asarray(g, float), np.asarray(r, float), dt)


# -- the specification and its robustness (rtamt) ----------------------------------------------------

def check_monitor_on_hand_made_signals():
    """Sign and value of the robustness on three hand-made traces (also run against the mutants)."""
    t = 0.01 * np.arange(1, 301)
    safe = _trace(1.0 + 0.5 * np.sin(t), np.maximum(3.0 - t, 0.0), np.full(t.size, 0.4))
    rob = spec.robustness(safe, 3.0)
    assert rob.safety == pytest.approx(np.min(1.0 + 0.5 * np.sin(t)), abs=1e-12)
    assert rob.reach == pytest.approx(np.max(0.4 - np.maximum(3.0 - t, 0.0)), abs=1e-12)
    assert rob.value == pytest.approx(min(rob.safety, rob.reach), abs=1e-12) and rob.value > 0
    assert rob.violation is None

    crash = _trace(np.where(np.abs(t - 1.5) < 0.2, -0.3, 0.8), np.maximum(3.0 - t, 0.0), np.full(t.size, 0.4))
    rob = spec.robustness(crash, 3.0)
    assert rob.value == pytest.approx(-0.3, abs=1e-12) and rob.violated
    assert rob.violation["what"] == "collision"
    assert rob.violation["time"] == pytest.approx(t[np.argmax(np.abs(t - 1.5) < 0.2)])

    late = _trace(np.full(t.size, 0.8), 5.0 - t, np.full(t.size, 0.4))
    rob = spec.robustness(late, 3.0)
    assert rob.value == pytest.approx(0.4 - (5.0 - t[-1]), abs=1e-12) and rob.violated
    assert rob.violation["what"] == "goal not reached" and rob.violation["time"] == pytest.approx(3.0, abs=1e-12)
    rob = spec.robustness(_trace(np.full(200, 0.8), np.full(200, 5.0), np.full(200, 0.4)), 3.0)
    assert rob.violation["what"] == "goal not reached" and rob.violation["time"] == pytest.approx(2.0, abs=1e-12)


def test_robustness_of_hand_made_signals():
    check_monitor_on_hand_made_signals()


def test_the_trace_is_cut_at_the_deadline():
    t = 0.01 * np.arange(1, 601)
    hist = {"signals": {"t": t, "clearance": np.full(t.size, 0.8), "goal_distance": 5.0 - t,
                        "reach_radius": np.full(t.size, 0.4)}}
    assert spec.robustness(spec.Trace.from_history(hist, 0.01, 6.0), 6.0).value > 0  # reached at t = 4.6 s
    rob = spec.robustness(spec.Trace.from_history(hist, 0.01, 3.0), 3.0)  # the same run, reached too late
    assert rob.violated and rob.violation["what"] == "goal not reached"


def test_mutant_specification_without_the_clearance_conjunct_is_caught(monkeypatch):
    monkeypatch.setattr(spec, "SPECIFICATION", spec.REACH)
    with pytest.raises(AssertionError):
        check_monitor_on_hand_made_signals()


def test_mutant_specification_with_a_non_strict_sign_is_caught(monkeypatch):
    monkeypatch.setattr(spec, "SPECIFICATION", "(always (clearance > -1)) and (" + spec.REACH + ")")
    with pytest.raises(AssertionError):
        check_monitor_on_hand_made_signals()


# -- the parameterisation -----------------------------------------------------------------------------

def test_candidates_are_admissible_piecewise_constant_signals():
    sp = PiecewiseConstant(q=2, bound=0.7, hold=1.5, deadline=10.0)
    assert sp.pieces == 7 and sp.dim == 14
    z = np.linspace(-3, 3, 14)
    sig = sp.signal(z)
    assert np.max(np.abs(sig.values)) <= 0.7
    assert sig(1.6).tolist() == (0.7 * np.clip(z, -1, 1).reshape(7, 2)[1]).tolist()
    assert sig(10.6).tolist() == [0.0, 0.0]
    for bad in (dict(bound=0.0), dict(bound=float("nan")), dict(hold=-1.0), dict(deadline=float("inf"))):
        with pytest.raises(ParameterError):
            PiecewiseConstant(**{**dict(q=1, bound=1.0, hold=1.0, deadline=5.0), **bad})
    v = sp.bangbang(np.random.default_rng(0))  # a vertex of the box: every value -1 or +1, both signs drawn
    assert v.shape == (14,) and set(v.tolist()) == {-1.0, 1.0}
    for shape in ((13,), (15,), (14, 1), (7, 2)):  # a candidate is exactly N numbers
        with pytest.raises(ParameterError, match="14 numbers"):
            sp.values(np.zeros(shape))


# -- the search on a synthetic objective --------------------------------------------------------------

def _synthetic(target: np.ndarray):
    """A Simulation whose robustness is the distance to ``target`` minus 0.3 (negative near it)."""
    def evaluate(z):
        v = float(np.linalg.norm(z - target)) - 0.3
        return Simulation(spec.Robustness(v, v, 1.0, {"what": "synthetic"} if v < 0 else None), {}, 0.0)
    return evaluate


def check_search_finds_the_target(search_fn):
    target = np.array([0.8, -0.2, 0.5])
    log = search_fn(_synthetic(target), 3, SearchSettings(budget=150, starts=2), 5)
    assert 1 <= len(log.f) <= 150
    assert log.f[-1] < 0 and all(f >= 0 for f in log.f[:-1])  # stops at the first counterexample
    assert all(np.all(np.abs(z) <= 1) for z in log.z)
    return log


def test_the_search_finds_a_counterexample_and_stops_there():
    a = check_search_finds_the_target(search)
    b = check_search_finds_the_target(search)
    assert a.f == b.f  # seeded


def test_the_search_respects_its_budget():
    log = search(_synthetic(np.array([5.0, 5.0])), 2, SearchSettings(budget=7), 0)
    assert len(log.f) == 7


def test_cmaes_is_seeded_from_the_searchs_stream(monkeypatch):
    """CMA-ES takes its seed from the search's own stream: the recorded seed for root seed 5 (a search is
    reproduced by its seed across releases, so the stream is part of the interface), a seed of
    [0, 2^31 - 1), and distinct root seeds give distinct CMA-ES seeds (40 of 40)."""
    import cmaes

    seen = []
    real = cmaes.CMA

    class Spy(real):
        def __init__(self, *args, seed=None, **kw):
            seen.append(seed)
            super().__init__(*args, seed=seed, **kw)

    monkeypatch.setattr(cmaes, "CMA", Spy)
    far = _synthetic(np.array([5.0, 5.0, 5.0]))
    search(far, 3, SearchSettings(budget=12, starts=2), 5)
    assert seen == [1862568072]
    firsts = []
    for seed in range(40):
        seen.clear()
        search(far, 3, SearchSettings(budget=3, starts=2), seed)
        firsts.append(seen[0])
    assert len(set(firsts)) == 40 and all(0 <= v < 2**31 - 1 for v in firsts)


def test_mutant_search_that_ignores_its_candidate_is_caught():
    def ignoring(evaluate, dim, settings, seed):
        return search(lambda z: evaluate(np.zeros(dim)), dim, settings, seed)
    with pytest.raises(AssertionError):
        check_search_finds_the_target(ignoring)


# -- the whole loop: a counterexample, replayed exactly -----------------------------------------------

def test_a_collision_is_found_and_saved(found):
    r, out = found
    assert r["counterexample"] and r["violation"]["what"] == "collision"
    assert r["least_robustness"] < 0 and r["history"][-1] == r["least_robustness"]
    assert r["simulations"] <= 3 and len(r["history"]) == r["simulations"]
    nav = r["best"]["navigation"]
    assert nav["collisions"] >= 1 and nav["min_clearance"] == pytest.approx(r["least_safety"], abs=0)
    doc = json.loads(out.read_text())
    assert doc["hold"] == r["hold"] and doc["values"] == r["values"]
    assert np.max(np.abs(doc["values"])) <= BOUND
    json.dumps(r, allow_nan=False)


def test_the_counterexample_replays_exactly_through_rrtqx_navigate(found, small):
    r, out = found
    _, toml = small
    cmd = r["replay_command"].split()
    assert cmd[:3] == ["rrtqx", "navigate", toml.as_posix()] and "--no-augmentation" in cmd
    p = subprocess.run([sys.executable, "-c", "import sys; from rrtqx.cli import main; sys.exit(main())", *cmd[1:],
                        "--json"], capture_output=True, text=True, cwd=ROOT, env=_env())
    assert p.returncode == 1, p.stderr  # rrtqx navigate: a collision is a finding
    s = json.loads(p.stdout)
    nav = r["best"]["navigation"]
    assert s["min_clearance"] == nav["min_clearance"] and s["collisions"] == nav["collisions"]
    assert s["collision_steps"] == nav["collision_steps"] and s["time_to_goal"] == nav["time_to_goal"]


def test_mutant_simulation_flying_the_scenarios_disturbance_is_caught(small, monkeypatch):
    """If the simulation flew the scenario's sine instead of the candidate, the replay would differ."""
    import rrtqx_verify.falsify.simulate as sim

    sc, _ = small
    monkeypatch.setattr(sim, "with_signal", lambda scenario, signal, file="": scenario)
    r = falsify_navigation(sc, BOUND, 1, SEED, augmentation=False, starts=1, deadline=60.0)
    from rrtqx.navigation import navigate
    from rrtqx.sim.replay import ReplaySignal

    sp = PiecewiseConstant(1, BOUND, 2.0, 60.0)
    flown = sim.falsification_scenario(sc, bound=BOUND, deadline=60.0, augmentation=False)
    real = navigate(dataclasses.replace(flown, disturbance=dataclasses.replace(
        flown.disturbance, kind="replay", replay=ReplaySignal(2.0, sp.values(sp.constant(1))))), SEED)
    assert real.min_clearance != r["best"]["navigation"]["min_clearance"]


def test_a_missed_deadline_is_a_counterexample(small):
    sc, _ = small
    r = falsify_navigation(sc, 0.1, 2, 0, deadline=5.0, starts=1)
    assert r["counterexample"] and r["simulations"] == 1 and r["violation"]["what"] == "goal not reached"
    assert r["values"] is not None and r["replay_file"] is None and "--max-time 5.0" in r["replay_command"]


def test_the_counterexample_is_the_simulation_that_violated_not_the_first(small, monkeypatch, tmp_path):
    """The search stops at the first violating simulation, after others that held: the result's violation,
    best index, values and replay are those of that last simulation."""
    import rrtqx_verify.falsify.falsifier as fz

    sc, _ = small
    calls = []

    def fake(scenario, seed, signal, T):
        calls.append(np.array(signal.values, float))
        k = len(calls)
        bad = k == 3
        rob = spec.Robustness(value=-0.2 if bad else 1.0 / k, safety=-0.2 if bad else 1.0 / k, reach=0.5,
                              violation={"what": "collision", "time": 7.5} if bad else None)
        return Simulation(rob, {"min_clearance": rob.safety, "call": k}, 0.0)

    monkeypatch.setattr(fz, "simulate", fake)
    out = tmp_path / "ce.json"
    r = falsify_navigation(sc, BOUND, 5, SEED, augmentation=False, starts=4, out=out)
    assert r["counterexample"] and r["simulations"] == 3 == len(calls)
    assert r["violation"] == {"what": "collision", "time": 7.5}
    assert r["best"]["index"] == 2 and r["best"]["navigation"]["call"] == 3
    values = np.ravel(r["values"])
    assert np.array_equal(values, calls[2].ravel()) and not np.array_equal(values, calls[0].ravel())
    assert r["least_robustness"] == -0.2 and r["history"] == [1.0, 0.5, -0.2]


# -- the command ----------------------------------------------------------------------------------------

def _env():
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _verify(*argv, cwd=None):
    return subprocess.run([sys.executable, "-c", "import sys; from rrtqx_verify.cli import main; sys.exit(main())",
                           "falsify", *argv], capture_output=True, text=True, cwd=cwd or ROOT, env=_env())


def test_exit_1_on_a_counterexample_with_one_line_and_the_replay(small, tmp_path):
    _, toml = small
    out = tmp_path / "ce.json"
    p = _verify(str(toml), "--bound", str(BOUND), "--budget", "3", "--seed", str(SEED), "--no-augmentation",
                "--deadline", "60", "--out", str(out), "--plot", str(tmp_path / "f.png"))
    assert p.returncode == 1, p.stderr
    last = p.stdout.strip().splitlines()[-1]
    assert "COUNTEREXAMPLE" in last and "collision at t =" in last and f"--disturbance {out}" in last
    assert out.is_file() and (tmp_path / "f.png").stat().st_size > 0


def test_exit_0_when_none_is_found_says_it_is_not_a_proof(small, tmp_path):
    _, toml = small
    p = _verify(str(toml), "--bound", "0.05", "--budget", "1", "--seed", "0", "--json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert not out["counterexample"] and out["simulations"] == 1 and out["least_robustness"] > 0
    assert not list(tmp_path.iterdir())  # nothing written without a counterexample
    q = _verify(str(toml), "--bound", "0.05", "--budget", "1", "--seed", "0", cwd=tmp_path)
    assert q.returncode == 0 and "not a proof" in q.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("argv, flag", [
    (["--bound", "-1"], "--bound"), (["--bound", "nan"], "--bound"), (["--bound", "0"], "--bound"),
    (["--budget", "0"], "--budget"), (["--hold", "0"], "--hold"), (["--deadline", "nan"], "--deadline"),
    (["--deadline", "-5"], "--deadline"), (["--seed", "-1"], "--seed"), (["--budget", "x"], "--budget"),
    (["--out", "/no/such/dir/ce.json"], "--out"),
])
def test_bad_flags_exit_2_with_one_line_naming_the_flag(argv, flag, tmp_path, capsys, monkeypatch):
    from rrtqx_verify.cli import main  # in process: the same entry point, without an interpreter per case

    monkeypatch.chdir(tmp_path)
    assert main(["falsify", "rover-di", *argv]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_the_api_rejects_bad_input():
    sc = load_scenario("rover-di")
    for kw, field in ((dict(bound=-1.0), "--bound"), (dict(bound=0), "--bound"), (dict(bound=True), "--bound"),
                      (dict(bound=math.nan), "--bound"), (dict(budget=0), "--budget"), (dict(seed=-1), "--seed"),
                      (dict(seed=True), "--seed"), (dict(hold=0.0), "--hold"), (dict(hold=True), "--hold"),
                      (dict(deadline=math.inf), "--deadline"), (dict(deadline=-5.0), "--deadline")):
        args = {**dict(bound=0.3, budget=1, seed=0), **kw}
        with pytest.raises(ParameterError, match=field):
            falsify_navigation(sc, args.pop("bound"), args.pop("budget"), args.pop("seed"), **args)


# -- the [planner] augmentation switch and the specification's signals --------------------------------

def test_the_augmentation_key_is_read_and_checked(tmp_path):
    assert load_scenario("rover-di").planner.augmentation is True
    import tomllib

    raw = tomllib.loads(small_rover_text())
    raw["planner"]["augmentation"] = False
    assert parse_scenario(raw).planner.augmentation is False
    raw["planner"]["augmentation"] = "no"
    with pytest.raises(ScenarioError, match=r"planner\.augmentation"):
        parse_scenario(raw)


def test_the_switch_changes_the_inflation_and_true_keeps_the_augmentation(small):
    from rrtqx.navigation import navigate

    sc, _ = small
    sc = dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=40.0))
    on = navigate(sc, 1)
    off = navigate(dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, augmentation=False)), 1)
    r, step = sc.navigation.robot_radius, sc.planner.augmentation_step
    assert on.max_kinodynamic_distance > 0 and off.max_kinodynamic_distance > 0  # measured either way
    assert on.augmentation_radius == pytest.approx(math.ceil((on.max_kinodynamic_distance + r) / step - 1e-12) * step)
    assert on.augmentation_radius > r
    assert off.augmentation_radius == pytest.approx(r)


def test_the_signals_are_what_the_navigation_decided(small):
    from rrtqx.navigation import navigate

    sc, _ = small
    res = navigate(sc, 0, record=True)
    s = res.history["signals"]
    assert res.reached_goal and len(s["t"]) == round(res.time_to_goal / sc.navigation.dt)
    assert np.min(s["clearance"]) == res.min_clearance
    assert int(np.sum(s["clearance"] <= 0)) == res.collision_steps
    inside = s["goal_distance"] <= s["reach_radius"]
    assert inside[-1] and not inside[:-1].any()  # reached at the first step inside, not before


def test_the_objective_is_the_safety_margin_while_the_goal_is_reached():
    """Reached (reach >= 0, even by nothing): the least clearance; missed: the specification's robustness."""
    from rrtqx_verify.falsify.search import objective
    from rrtqx_verify.falsify.spec import Robustness

    assert objective(Robustness(value=0.004, safety=0.7, reach=0.004, violation=None)) == 0.7
    assert objective(Robustness(value=0.0, safety=1.5, reach=0.0, violation=None)) == 1.5
    assert objective(Robustness(value=0.5, safety=0.5, reach=2.0, violation=None)) == 0.5
    assert objective(Robustness(value=-0.2, safety=0.9, reach=-0.2, violation={"reach": -0.2})) == -0.2


def test_cmaes_searches_the_whole_box_and_restarts_when_it_stalls(monkeypatch):
    """CMA-ES works in [-1, 1]^dim (not only its positive half) and, on a flat objective where it stops
    at once, restarts around a fresh vertex until the budget is spent."""
    import cmaes

    made = []

    class Counted(cmaes.CMA):
        def __init__(self, *a, **k):
            made.append(k["bounds"].copy())
            super().__init__(*a, **k)

    monkeypatch.setattr(cmaes, "CMA", Counted)

    def flat(z):
        return Simulation(spec.Robustness(1.0, 1.0, 1.0, None), {}, 0.0)

    log = search(flat, 3, SearchSettings(budget=400, starts=1), 2)
    cm = np.array([z for z, ph in zip(log.z, log.phase) if ph == "cmaes"])
    assert len(log.f) == 400 and len(cm) == 399
    assert len(made) >= 2 and all(np.array_equal(b, np.tile([-1.0, 1.0], (3, 1))) for b in made)
    assert np.all(np.abs(cm) <= 1.0) and np.any(cm < -0.5) and np.any(cm > 0.5)


def test_the_number_of_starts_is_a_non_negative_integer():
    assert SearchSettings(budget=3, starts=0).starts == 0
    with pytest.raises(ParameterError, match="starts"):
        SearchSettings(budget=3, starts=-1)


def test_a_touch_at_zero_clearance_is_the_collision():
    """The collision's time is the first sample whose clearance is at most 0 (touching counts)."""
    c = np.array([0.5, 0.2, 0.0, -0.1, 0.3])
    rob = spec.robustness(_trace(c, np.zeros(5), np.full(5, 0.4)), 1.0)
    assert rob.violation["what"] == "collision" and rob.violation["time"] == pytest.approx(0.03)
    assert rob.violation["least_clearance_time"] == pytest.approx(0.04)


def test_a_rover_that_never_moved_has_not_reached_its_goal():
    """An empty trace (no path was ever found, the rover never moved): the goal is not reached by the deadline,
    with the least robustness, before any monitor runs."""
    empty = spec.Trace(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), dt=0.01)
    r = spec.robustness(empty, 5.0)
    assert r.value == -math.inf and r.violation["what"] == "goal not reached" and r.violation["time"] == 5.0
    assert "never moved" in r.violation["line"]


def test_without_a_counterexample_the_best_is_the_least_objective_simulation(small):
    """Four simulations, none violating: the reported best is the one the optimiser scored lowest (here the
    second), not the last one run."""
    r = falsify_navigation(small[0], 0.05, 4, 0)
    f = r["objective_history"]
    assert not r["counterexample"] and len(f) == 4
    assert int(np.argmin(f)) != len(f) - 1  # the case that tells the two apart
    assert r["best"]["index"] == int(np.argmin(f)) and r["values"] is None


def test_a_goal_window_reached_exactly_at_its_edge_is_reached():
    """``goal_distance == reach_radius`` is the navigation's own test ``D <= window`` holding: reach robustness
    exactly 0, and no violation (the goal reached on the last sample, clear throughout)."""
    rob = spec.robustness(_trace(np.ones(3), [2.0, 1.0, 0.5], np.full(3, 0.5)), 1.0)
    assert rob.reach == 0.0 and rob.value == 0.0
    assert rob.violation is None and not rob.violated


def test_the_printed_report_and_the_figure_hold_the_results_numbers(found, small, capsys, monkeypatch, tmp_path):
    """``print_falsify``'s four lines carry the result's own numbers (the best simulation counted from 1, the
    augmentation's state), and the figure draws, over simulations 1..N, each one's safety and specification
    robustness and the optimiser's best so far (a step after each), with the zero line."""
    import rrtqx_verify.falsify.output as fo

    out, _ = found
    fo.print_falsify(out)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4
    assert lines[0] == f"specification: {out['specification']} on [0, {out['deadline']:g}] s (rtamt)"
    assert f"|d_i| <= {out['bound']:g}, held {out['hold']:g} s (N = {out['dimension']}); augmentation OFF" in lines[1]
    assert lines[2].startswith(f"search: {out['simulations']} of {out['budget']} simulations in ")
    assert f"least robustness {out['least_robustness']:.4g}, least clearance {out['least_safety']:.4g}" in lines[2]
    b = out["best"]
    assert lines[3].startswith(f"best simulation {b['index'] + 1}: robustness {b['robustness']:.4g}, collisions "
                               f"{b['navigation']['collisions']}, ")
    none = falsify_navigation(small[0], 0.05, 1, 0)
    fo.print_falsify(none)
    assert "augmentation on" in capsys.readouterr().out.splitlines()[1]

    figs = []
    monkeypatch.setattr(fo, "save_png", lambda fig, path, **kw: figs.append(fig))
    for res, verdict in ((out, "counterexample"), (none, "none found")):
        fo.plot_robustness(res, tmp_path / "r.png")
        ax = figs[-1].axes[0]
        each, spec_, best, zero = ax.lines
        k = np.arange(1, res["simulations"] + 1)
        for line, ys in ((each, res["safety_history"]), (spec_, res["history"]), (best, res["best_so_far"])):
            np.testing.assert_array_equal(line.get_xdata(), k)
            np.testing.assert_array_equal(line.get_ydata(), [np.nan if y is None else y for y in ys])
        assert best.get_drawstyle() == "steps-post" and list(zero.get_ydata()) == [0.0, 0.0]
        assert ax.get_title().endswith(verdict)


def test_the_monitor_samples_in_the_coarsest_whole_unit_and_keeps_a_sample_a_rounding_after_the_deadline():
    """A step of 1 ms is one millisecond (not 1000 us), of 2.5 ms 2500 us; and a sample whose time is the
    deadline plus 1e-9 (the steps' accumulated rounding) still belongs to the trace cut at the deadline."""
    assert spec._sampling(0.001) == (1, "ms") and spec._sampling(0.0025) == (2500, "us")
    hist = {"signals": {"t": [0.5, 1.0 + 1e-9, 1.5], "clearance": [1.0] * 3, "goal_distance": [1.0] * 3,
                        "reach_radius": [0.0] * 3}}
    assert len(spec.Trace.from_history(hist, 0.5, 1.0)) == 2


def test_a_negative_initial_step_size_is_refused():
    for bad in (-0.5, 0.0, math.nan, math.inf):
        with pytest.raises(ParameterError, match="sigma0"):
            SearchSettings(budget=3, sigma0=bad)
