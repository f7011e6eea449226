"""Reach tubes of BVPs as flown (rrtqx_verify.certify.tube): exact against brute force over the
vertices of the admissible set, sound against sampled disturbances of every family simulated on the
plant, attained by their worst disturbance, and broken tubes caught."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from rrtqx.navigation import navigate
from rrtqx.scenario import load_scenario
from rrtqx.sim.disturbance import with_disturbance
from rrtqx.sim.plant import LinearPlant
from rrtqx_verify.certify import tube as T
from rrtqx_verify.certify.flown import navigation_tubes, save_tube_figure

BOUND = 0.3


def _short(name, max_time):
    sc = with_disturbance(load_scenario(name), "bangbang", BOUND)
    return dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=max_time))


@pytest.fixture(scope="module")
def rover():
    sc = _short("rover-di", 8.0)
    r = navigate(sc, 4, record=False, record_flight=True)
    p = sc.problem
    return LinearPlant(p.A, p.B, p.F, sc.navigation.dt), [f for f in r.flights if f is not None]


@pytest.fixture(scope="module")
def city():
    sc = _short("uam-city", 8.0)
    r = navigate(sc, 1, record=False, record_flight=True)
    p = sc.problem
    return LinearPlant(p.A, p.B, p.F, sc.navigation.dt), [f for f in r.flights if f is not None]


def _synthetic(rng, n=3, m=1, q=1, N=7, dim=2):
    """A random plant and a random flight: updates at random steps with random gains, a probe."""
    A = rng.normal(size=(n, n))
    plant = LinearPlant(A, rng.normal(size=(n, m)), rng.normal(size=(n, q)), 0.1)
    steps = sorted({0, *rng.choice(np.arange(1, N + 1), size=3, replace=False).tolist()})
    x0 = rng.normal(size=n) * 3
    K0 = rng.normal(size=(m, n))
    return plant, {"index": 0, "xbar0": x0, "augmentation_radius": 1.0, "robot_radius": 0.5, "dim": dim,
                   "offset": rng.normal(size=n) * 0.1, "x": np.zeros((N + 1, n)),
                   "u": -K0 @ x0 + rng.normal(size=(N, m)) * 0.2, "v": np.repeat((-K0 @ x0)[None], N, axis=0),
                   "d": np.zeros((N, q)), "events": [(k, K0 if k == 0 else rng.normal(size=(m, n))) for k in steps]}


@pytest.mark.parametrize("seed", range(4))
def test_the_tube_is_the_exact_hull_of_every_vertex_disturbance(seed):
    rng = np.random.default_rng(seed)
    plant, fl = _synthetic(rng)
    N = fl["u"].shape[0]
    V = np.array(list(itertools.product((-BOUND, BOUND), repeat=N)))[:, :, None]  # every vertex sequence
    X = T.simulate_flight(plant, fl, V)
    tube = T.reach_tube(plant, fl, BOUND)
    kin = T.kinodynamic_of(fl, X)
    assert np.allclose(np.max(kin, axis=0), tube.kinodynamic_bound, rtol=1e-9, atol=1e-12)
    proj = np.einsum("bkn,an->bka", X, tube.directions)
    assert np.allclose(np.max(proj, axis=0), tube.support, rtol=1e-9, atol=1e-12)
    assert np.allclose(T.simulate_flight(plant, fl, np.zeros((1, N, 1)))[0], tube.centre)


@pytest.mark.parametrize("seed", range(3))
def test_with_two_disturbance_channels_the_tube_is_the_hull_and_the_worst_is_a_vertex_that_attains_it(seed):
    """q = 2 (the presets have one channel): every vertex of the 2 N disturbance values, the tube their hull,
    and the worst disturbance (one value per channel and step, of the bound's size) attains its largest
    kinodynamic support."""
    rng = np.random.default_rng(100 + seed)
    plant, fl = _synthetic(rng, q=2, N=5)
    N, q = fl["u"].shape[0], 2
    V = np.array(list(itertools.product((-BOUND, BOUND), repeat=N * q))).reshape(-1, N, q)
    X = T.simulate_flight(plant, fl, V)
    tube = T.reach_tube(plant, fl, BOUND)
    proj = np.einsum("bkn,an->bka", X, tube.directions)
    assert np.allclose(np.max(proj, axis=0), tube.support, rtol=1e-9, atol=1e-12)
    w = T.worst_disturbance(plant, fl, tube)
    assert w.shape == (N, q) and np.all(np.isin(np.abs(w), (0.0, BOUND)))
    kin = T.kinodynamic_of(fl, T.simulate_flight(plant, fl, w[None]))[0]
    assert np.max(kin) == pytest.approx(tube.max_kinodynamic, rel=1e-9)


def test_the_soundness_tolerance_is_relative_to_the_tubes_size():
    """A BVP a billion times larger: the worst disturbance reaches the tube's support up to rounding (about
    1e-16 of 1e9), which the check's tolerance, 1e-9 of the tube's size, must absorb; nothing is outside."""
    rng = np.random.default_rng(7)
    plant, fl = _synthetic(rng)
    big = 1e9
    fl = {**fl, "xbar0": fl["xbar0"] * big, "offset": fl["offset"] * big, "u": fl["u"] * big, "v": fl["v"] * big,
          "events": fl["events"]}
    fl["x"] = T.simulate_flight(plant, fl, fl["d"][None])[0]
    c = T.tube_soundness(plant, fl, BOUND * big, np.random.default_rng(0), per_family=2)
    assert c["recording_error"] <= 1e-12 and c["outside"] == 0 and c["worst_attains"] == pytest.approx(1.0, rel=1e-9)


def test_the_flight_as_recorded_is_reproduced_by_its_schedule(rover, city):
    for plant, flights in (rover, city):
        assert len(flights) >= 2
        for fl in flights:
            X = T.simulate_flight(plant, fl, fl["d"][None])[0]
            assert np.max(np.abs(X - fl["x"])) <= 1e-9 * (1 + np.max(np.abs(fl["x"])))


def test_sampled_disturbances_stay_inside_and_the_worst_attains_the_bound(rover, city):
    for (plant, flights), attain in ((rover, 1.0 - 1e-9), (city, np.cos(np.pi / T.SPACE_DIRECTIONS))):
        rng = np.random.default_rng(0)
        for fl in flights[:4]:
            c = T.tube_soundness(plant, fl, BOUND, rng, per_family=3)
            assert c["trajectories"] == 3 + 3 * len(T.SAMPLED_FAMILIES) and c["outside"] == 0
            assert c["recording_error"] <= 1e-12
            assert c["worst_attains"] >= attain and c["tightness"] >= 1.0


def test_verdicts_yes_no_and_unknown(rover):
    plant, flights = rover
    fl = dict(flights[1])
    assert T.tube_verdict(plant, None, BOUND)["verdict"] == "unknown"
    assert T.tube_verdict(plant, {**fl, "augmentation_radius": 10.0}, BOUND)["verdict"] == "yes"
    v = T.tube_verdict(plant, {**fl, "augmentation_radius": fl["robot_radius"]}, BOUND)
    assert v["verdict"] == "no" and v["attained"] > v["allowed"] == 0.0


def test_in_space_a_radius_between_the_attained_and_the_bound_is_unknown(city):
    """In space the tube's bound (8 directions of the normal plane) exceeds what its worst disturbance
    attains: a radius between the two, even just above the attained distance, is neither proved nor refuted."""
    plant, flights = city
    fl = dict(flights[0])
    no = T.tube_verdict(plant, {**fl, "augmentation_radius": fl["robot_radius"]}, BOUND)
    lo, hi = no["attained"], no["kinodynamic_bound"]
    assert no["verdict"] == "no" and lo < hi
    for allowed in (0.5 * (lo + hi), lo * (1 + 1e-9)):
        v = T.tube_verdict(plant, {**fl, "augmentation_radius": fl["robot_radius"] + allowed}, BOUND)
        assert v["verdict"] == "unknown" and v["attained"] <= v["allowed"] < v["kinodynamic_bound"], allowed


# -- mutants: each broken tube is caught by the soundness check -------------------------------------
def _caught(plant, flights):
    rng = np.random.default_rng(1)
    return any(T.tube_soundness(plant, fl, BOUND, rng, per_family=2)["outside"] > 0 for fl in flights[:3])


def test_mutant_tube_that_ignores_the_control_updates_is_caught(rover, monkeypatch):
    real = T._schedule

    def first_only(flight, n, m):
        upd, K = real(flight, n, m)
        upd[1:] = False
        return upd, K
    monkeypatch.setattr(T, "_schedule", first_only)
    assert _caught(*rover)


def test_mutant_tube_with_half_the_bound_is_caught(rover, monkeypatch):
    real = T._run
    monkeypatch.setattr(T, "_run", lambda plant, flight, bound, dirs, stop=-1: real(plant, flight, bound / 2, dirs, stop))
    assert _caught(*rover)


def test_mutant_tube_without_the_probe_is_caught(rover, monkeypatch):
    real = T._run
    monkeypatch.setattr(T, "_run", lambda plant, flight, bound, dirs, stop=-1: real(
        plant, {**flight, "u": flight["v"]}, bound, dirs, stop))
    assert _caught(*rover)


@pytest.mark.parametrize("damage", ["updates_late_by_one", "gain_of_the_previous_update", "probe_dropped"])
def test_a_flight_recorded_wrongly_is_caught(rover, damage):
    plant, flights = rover
    rng = np.random.default_rng(2)
    caught = []
    for fl in flights[:3]:
        ev = fl["events"]
        bad = {"updates_late_by_one": {**fl, "events": [ev[0]] + [(k + 1, K) for k, K in ev[1:]]},
               "gain_of_the_previous_update": {**fl, "events": [ev[0]] + [(k, ev[i][1]) for i, (k, _) in
                                                                         enumerate(ev[1:])]},
               "probe_dropped": {**fl, "u": fl["v"]}}[damage]
        caught.append(T.tube_soundness(plant, bad, BOUND, rng, per_family=1)["outside"] > 0)
    assert any(caught)


def test_a_recorded_state_off_by_a_known_amount_gives_that_relative_recording_error(rover):
    """recording_error is max |simulated - recorded| / (1 + max |recorded|): one recorded state moved by 1e-6
    (below the tube's tolerance, so only the record's check can see it) reads 1e-6 / (1 + max |x|), and counts
    as one trajectory outside."""
    plant, flights = rover
    fl = flights[0]
    x = np.array(fl["x"], float)
    k = x.shape[0] // 2
    x[k, 0] += 1e-6
    c = T.tube_soundness(plant, {**fl, "x": x}, BOUND, np.random.default_rng(0), per_family=1)
    assert c["recording_error"] == pytest.approx(1e-6 / (1.0 + np.max(np.abs(x))), rel=1e-3)
    assert c["outside"] == 1


def test_navigation_tubes_summary_and_figure(tmp_path, monkeypatch):
    import rrtqx.io

    figs, real_save = [], rrtqx.io.save_png
    monkeypatch.setattr(rrtqx.io, "save_png", lambda fig, path, **kw: figs.append(fig) or real_save(fig, path, **kw))
    out = navigation_tubes(_short("rover-di", 6.0), 2, per_family=1, keep=True)
    c, s = out["counts"], out["soundness"]
    assert sum(c.values()) == out["navigation"]["bvps"] >= 2 and s["outside"] == 0
    assert s["trajectories"] == s["bvps"] * (3 + len(T.SAMPLED_FAMILIES))
    assert s["tightness_max"] is not None and s["tightness_max"] >= s["tightness_median"] > 0.0
    assert out["bvps"][0]["verdict"] == "no" and out["bvps"][0]["allowed"] == 0.0  # the first plan had no margin
    save_tube_figure(out, tmp_path / "tube.png")
    assert (tmp_path / "tube.png").stat().st_size > 10_000
    # the right panel: each BVP's flown distance on its own times, from its start by the plant's step
    ax, bx = figs[-1].axes[:2]
    # the report's size, 14 x 6.5 in, the time panel 1.2 times the map's width (its BVPs side by side in time)
    assert tuple(figs[-1].get_size_inches()) == (14.0, 6.5)
    assert list(ax.get_subplotspec().get_gridspec().get_width_ratios()) == [1.0, 1.2]
    flown = [ln.get_xdata() for ln in bx.lines if ln.get_color() == "black"]
    starts = [rec["t_start"] for fl, rec in zip(out["result"].flights, out["result"].bvp_records) if fl is not None]
    assert len(flown) == len(starts) >= 2
    for x, t0 in zip(flown, starts):
        assert x[0] == t0 and np.allclose(np.diff(x), out["plant"].dt)
    # each BVP's band runs from 0 (a distance) up to its tube's bound
    bands = [c.get_paths()[0].vertices[:, 1] for c in bx.collections]
    assert len(bands) == len(starts) and all(b.min() == 0.0 < b.max() for b in bands)
    # the left panel: the trees under the tubes, the tubes under the flown path
    trees = [p.get_zorder() for p in ax.patches if p.get_fill() and p.get_alpha() is None]
    tubes = [p.get_zorder() for p in ax.patches if p.get_alpha() == 0.5]
    path = [ln.get_zorder() for ln in ax.lines if ln.get_label() == "flown path"]
    assert trees and tubes and path and max(trees) < min(tubes) and max(tubes) < path[0]


def test_zero_control_and_the_oracle_keep_their_schedules():
    from rrtqx_verify.truth.oracle import OracleFactory

    sc = _short("rover-di", 1.0)
    z = navigate(sc, 0, record=False, record_flight=True, controller="zero").flights
    assert z and all(len(f["events"]) == 1 and not np.any(f["u"]) for f in z)
    o = navigate(sc, 0, record=False, record_flight=True, controller=OracleFactory()).flights
    assert o and all(len(f["events"]) == f["u"].shape[0] + 1 for f in o)


def test_the_command_exits_1_on_an_uncertified_bvp_and_2_on_bad_flags(tmp_path, capsys):
    import json

    from rrtqx_verify.cli import main

    from importlib.resources import files

    toml = tmp_path / "short.toml"
    src = files("rrtqx.presets").joinpath("rover-di.toml").read_text()
    assert "max_time = 600.0" in src
    toml.write_text(src.replace("max_time = 600.0", "max_time = 6.0"))
    rc = main(["tube", str(toml), "--samples", "1", "--seed", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and out["counts"]["no"] >= 1 and out["soundness"]["outside"] == 0  # BVP 1 has no margin
    for bad in (["--samples", "0"], ["--bound", "-1"], ["--seed", "-1"], ["--controller", "nobody"]):
        assert main(["tube", "rover-di", *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and bad[0] in err[0]


def test_the_sampled_families_draw_their_parameters_from_the_stated_ranges(monkeypatch):
    """disturbance_batch's sines take frequencies in [0.2, 5] rad/s and phases on the whole circle, the held
    families holds in [dt, 1] s, the band-limited family bandwidths in [0.5, 10] rad/s, each range spanned
    over 60 draws."""
    import rrtqx.sim.disturbance as dm
    from rrtqx_verify.certify.tube import disturbance_batch

    made = []

    class Recorded(dm.Disturbance):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            made.append(self)

    monkeypatch.setattr(dm, "Disturbance", Recorded)
    dt = 0.01
    disturbance_batch("bandlimited", 1, 5, dt, 1.0, 60, np.random.default_rng(0))
    for name, lo, hi in (("frequency", 0.2, 5.0), ("hold", dt, 1.0), ("bandwidth", 0.5, 10.0),
                         ("phase", 0.0, 2 * np.pi)):
        v = np.array([getattr(d, name) for d in made])
        span = hi - lo
        assert v.min() >= lo and v.max() <= hi, name
        assert v.min() < lo + 0.1 * span and v.max() > hi - 0.1 * span, name


@pytest.mark.parametrize("seed", range(3))
def test_the_figures_polygons_are_the_tubes_planar_outline(seed):
    """The figure's polygon at a step is {y: u_j . y <= h_j} over directions all around the plane: convex,
    each vertex on its two neighbouring lines and inside every other, and holding the planar position of
    every vertex-disturbance trajectory (the tube's exact hull) at that step."""
    from rrtqx_verify.certify.flown import FIGURE_DIRECTIONS, _tube_polygons

    rng = np.random.default_rng(seed)
    plant, fl = _synthetic(rng)
    N = fl["u"].shape[0]
    V = np.array(list(itertools.product((-BOUND, BOUND), repeat=N)))[:, :, None]
    X = T.simulate_flight(plant, fl, V)
    polys = _tube_polygons(plant, fl, BOUND, [0.0, 0.0], 1)
    th = 2 * np.pi * np.arange(FIGURE_DIRECTIONS) / FIGURE_DIRECTIONS
    U = np.stack([np.cos(th), np.sin(th)], axis=1)
    for k, P in enumerate(polys):
        h = np.max(X[:, k, :2] @ U.T, axis=0)  # the hull's support in each direction
        scale = 1.0 + np.max(np.abs(P))
        assert np.all(P @ U.T <= h + 1e-9 * scale)  # every vertex inside every half-plane
        edges = np.roll(P, -1, axis=0) - P
        turn = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        assert np.all(turn >= -1e-9 * scale**2)  # convex, counter-clockwise
        for y in X[:, k, :2]:  # every trajectory's position inside
            cross = edges[:, 0] * (y[1] - P[:, 1]) - edges[:, 1] * (y[0] - P[:, 0])
            assert np.all(cross >= -1e-9 * scale**2)


def test_the_tubes_default_seed_is_zero():
    """navigation_tubes without a seed flies the seed-0 navigation (another seed another world)."""
    sc = _short("rover-di", 2.0)
    nav = [navigation_tubes(sc, *s, per_family=1, check=False)["navigation"] for s in ((), (0,), (1,))]
    assert nav[0] == nav[1] != nav[2]


@pytest.mark.parametrize("n, dim", [(4, 2), (6, 3)])
def test_a_bvp_without_a_segment_takes_the_position_axes_both_ways(n, dim):
    """A zero position (no segment to measure (7) from): the signed unit vectors of the position axes."""
    d = T.kinodynamic_directions(np.zeros(n), n, dim)
    want = np.zeros((2 * dim, n))
    for i in range(dim):
        want[2 * i, i], want[2 * i + 1, i] = 1.0, -1.0
    assert np.array_equal(d, want)
