"""Disturbance families inside their bound, replay files read and written exactly, the scenario's
[disturbance] table validated, and Monte-Carlo trials drawing the families in turn."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrtqx.errors import ParameterError, ScenarioError
from rrtqx.scenario import load_scenario, parse_scenario
from rrtqx.sim.disturbance import KINDS, Disturbance, with_disturbance
from rrtqx.sim.replay import load_replay, save_replay

FAMILIES = [k for k in KINDS if k not in ("zero", "replay")]


@settings(max_examples=25)
@given(kind=st.sampled_from(FAMILIES), amp=st.floats(0.01, 5.0), hold=st.floats(0.01, 1.0),
       bw=st.floats(0.1, 20.0), q=st.integers(1, 3), seed=st.integers(0, 2**31))
def test_every_family_stays_inside_its_bound(kind, amp, hold, bw, q, seed):
    d = Disturbance(kind, q, 2, amplitude=amp, hold=hold, bandwidth=bw, rng=np.random.default_rng(seed))
    v = np.array([d(t) for t in np.arange(0.0, 30.0, 0.01)])
    assert v.shape == (3000, 2, q) and np.all(np.isfinite(v))
    assert np.max(np.abs(v)) <= amp * (1 + 1e-12)
    assert np.max(np.abs(v)) > 0.05 * amp  # it is not zero either


def test_bangbang_sits_on_the_corners_and_switches_only_at_the_hold():
    d = Disturbance("bangbang", 2, 1, amplitude=0.3, hold=0.2, rng=np.random.default_rng(1))
    t = np.arange(0.0, 20.0, 0.01)
    v = np.array([d(tk)[0] for tk in t])
    assert set(np.unique(np.abs(v))) == {0.3}
    switch = t[1:][np.any(v[1:] != v[:-1], axis=1)]
    assert switch.size > 10 and np.allclose(np.round(switch / 0.2), switch / 0.2, atol=1e-6)


def test_bandlimited_has_no_content_above_its_bandwidth():
    bw = 2.0
    d = Disturbance("bandlimited", 1, 1, amplitude=1.0, bandwidth=bw, rng=np.random.default_rng(3))
    dt, n = 0.01, 2**16
    v = np.array([d(k * dt)[0, 0] for k in range(n)]) * np.hanning(n)
    spec = np.abs(np.fft.rfft(v)) ** 2
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    assert spec[w > 1.5 * bw].sum() < 1e-4 * spec.sum()


def test_uniform_is_the_draw_it_always_was():
    # the family that existed before the bound: the same generator calls, the same values
    d = Disturbance("uniform", 1, 1, amplitude=0.3, hold=0.2, rng=np.random.default_rng(7))
    rng = np.random.default_rng(7)
    want = [rng.uniform(-0.3, 0.3, size=(1, 1)) for _ in range(5)]
    got = [d(0.2 * k + 0.05) for k in range(5)]
    np.testing.assert_array_equal(np.array(got), np.array(want))


def test_replay_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(0)
    vals = rng.uniform(-0.3, 0.3, size=(40, 2))
    f = save_replay(tmp_path / "d.json", 0.2, vals)
    sig = load_replay(f, q=2, bound=0.3)
    np.testing.assert_array_equal(sig.values, vals)
    d = Disturbance("replay", 2, 1, replay=sig)
    for k in range(40):
        np.testing.assert_array_equal(d(0.2 * k + 0.1)[0], vals[k])
    assert np.all(d(8.0 + 1e-6) == 0.0)


@pytest.mark.parametrize("doc, says", [
    ({"format": "other", "hold": 0.1, "values": [[0.1]]}, "expected a replay file"),
    ({"format": "rrtqx-disturbance/1", "hold": 0, "values": [[0.1]]}, "hold"),
    ({"format": "rrtqx-disturbance/1", "hold": 0.1, "values": []}, "values"),
    ({"format": "rrtqx-disturbance/1", "hold": 0.1, "values": [[0.1, 0.2]]}, "1 channel"),
    ({"format": "rrtqx-disturbance/1", "hold": 0.1, "values": [[0.5]]}, "bound 0.3"),
    ({"format": "rrtqx-disturbance/1", "hold": 0.1, "values": [["x"]]}, "values"),
])
def test_a_bad_replay_file_is_one_line_naming_it(tmp_path, doc, says):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(ScenarioError, match=says) as exc:
        load_replay(f, q=1, bound=0.3)
    assert "\n" not in str(exc.value) and "bad.json" in str(exc.value)


def _rover_di_text() -> str:
    from importlib import resources

    return (resources.files("rrtqx.presets") / "rover-di.toml").read_text()


def test_the_scenario_replays_a_file_beside_it(tmp_path):
    save_replay(tmp_path / "sig.json", 0.5, [[0.1], [-0.2]])
    text = _rover_di_text().replace('kind = "sine"', 'kind = "replay"\nfile = "sig.json"\nbound = 0.3')
    (tmp_path / "r.toml").write_text(text)
    sc = load_scenario(str(tmp_path / "r.toml"))
    assert sc.disturbance.kind == "replay" and sc.disturbance.admissible == 0.3
    assert sc.disturbance.replay(0.6).tolist() == [-0.2]


@pytest.mark.parametrize("table, says", [
    ('kind = "sine"\namplitude = 0.5\nbound = 0.3', "disturbance.amplitude"),
    ('kind = "replay"', "disturbance.file"),
    ('kind = "sine"\nfile = "x.json"', "disturbance.file"),
    ('kind = "replay"\nfile = "missing.json"', "disturbance.file"),
    ('kind = "bangbang"\nbound = -1', "disturbance.bound"),
])
def test_a_bad_disturbance_table_names_its_key(table, says):
    import tomllib

    raw = tomllib.loads(_rover_di_text())
    raw["disturbance"] = tomllib.loads(table)
    with pytest.raises(ScenarioError, match=says):
        parse_scenario(raw, origin="t.toml")


def test_with_disturbance_sets_the_family_and_the_bound():
    sc = with_disturbance(load_scenario("rover-di"), "bangbang", 0.5)
    assert (sc.disturbance.kind, sc.disturbance.amplitude, sc.disturbance.admissible) == ("bangbang", 0.5, 0.5)
    for bad in (("foo", None), ("replay", None), (None, -1.0), (None, float("nan"))):
        with pytest.raises(ParameterError):
            with_disturbance(sc, *bad)


def test_montecarlo_draws_the_families_in_turn():
    from rrtqx.experiments.montecarlo import run_montecarlo

    sc = load_scenario("rover-di")
    sc = dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=3.0),
                             planner=dataclasses.replace(sc.planner, initial_nodes=300))
    out = run_montecarlo(with_disturbance(sc, None, 0.3), 4, seed=1, executor="serial",
                         families=("bangbang", "uniform"))
    assert [r["disturbance"] for r in out["trials"]] == ["bangbang", "uniform"] * 2
    assert set(out["totals_by_family"]) == {"bangbang", "uniform"}
    assert sum(t["trials"] for t in out["totals_by_family"].values()) == out["totals"]["trials"] == 4


def test_navigate_replays_a_recorded_signal_exactly(tmp_path):
    from rrtqx.navigation import navigate

    sc = load_scenario("rover-di")
    sc = dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=4.0),
                             planner=dataclasses.replace(sc.planner, initial_nodes=300))
    vals = np.random.default_rng(2).choice((-0.3, 0.3), size=(40, 1))
    f = save_replay(tmp_path / "cx.json", 0.1, vals)
    a = navigate(with_disturbance(sc, str(f)), 5, record=False).summary()
    b = navigate(with_disturbance(sc, str(f)), 5, record=False).summary()
    a.pop("timing"), b.pop("timing")
    assert a == b and a["sim_time"] > 0


@pytest.mark.parametrize("kind", ["uniform", "bangbang"])
def test_a_held_disturbance_first_asked_in_a_later_hold_is_drawn(kind):
    """The first call need not fall in the first hold interval (a navigation starts its clock anywhere)."""
    d = Disturbance(kind, 2, 1, amplitude=0.5, hold=0.2, rng=np.random.default_rng(4))
    v = d(0.3)  # the second hold interval
    assert np.all(v != 0.0) and np.all(np.abs(v) <= 0.5)


@pytest.mark.parametrize("kind", ["sine", "bandlimited", "zero", "uniform"])
def test_a_family_named_by_a_string_built_at_run_time_is_that_family(kind):
    """A family read from a file or the command line is a string built at run time, not the interned
    literal: the family must be the same (a test by identity would send it to another branch)."""
    built = "".join(list(kind))
    assert built == kind and (built is not kind or len(kind) == 1)
    a = Disturbance(kind, 2, 1, amplitude=0.3, frequency=2.0, rng=np.random.default_rng(4))
    b = Disturbance(built, 2, 1, amplitude=0.3, frequency=2.0, rng=np.random.default_rng(4))
    for t in (0.0, 0.37, 1.9):
        np.testing.assert_array_equal(a(t), b(t))
