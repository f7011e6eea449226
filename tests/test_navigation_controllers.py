"""Navigation with every controller: the consistent learner online across BVPs, zero control, the oracle."""

from __future__ import annotations

import dataclasses
import json
from importlib import resources

import numpy as np
import pytest
from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from rrtqx.navigation import GAIN_GRID_POINTS, navigate
from rrtqx.scenario import load_scenario
from rrtqx_verify.checks.compare import gain_errors
from rrtqx_verify.truth.riccati import solve_riccati


def rover_di(max_time: float = 120.0):
    sc = load_scenario("rover-di")
    return dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=max_time))


@pytest.fixture(scope="module")
def learned():
    return navigate(rover_di(), seed=3, record=True, record_gains=True)


def test_consistent_learner_navigates_rover_di_learning_across_bvps(learned):
    r = learned
    assert r.controller == "consistent" and r.reached_goal and r.collisions == 0 and r.min_clearance > 0
    crit = r.learner["critic"]
    assert crit["solved"] and r.learner["solves"] >= r.bvps  # re-solved at least once per BVP
    assert crit["rows"] * 1 >= 0.9 * r.sim_time / 0.01  # one replay buffer: every BVP's windows pooled
    sol = solve_riccati(load_scenario("rover-di").problem, np.linspace(0, 10, 2001))
    K = sol.K_at(np.linspace(0, 10, GAIN_GRID_POINTS))
    errs = [gain_errors(np.asarray(b["gain_table"]), K)[0] for b in r.bvp_records]
    assert np.median(errs[4:]) <= 0.10 and max(errs[1:]) <= 0.10


def test_per_bvp_records_add_up(learned):
    r = learned
    recs = r.bvp_records
    assert len(recs) == r.bvps and recs[-1]["end"] == "reached"
    assert r.total_cost == pytest.approx(sum(b["cost"] for b in recs))
    assert all(b["u_energy"] >= 0 for b in recs) and r.feedforward_energy == 0.0  # A x_r = 0 on rover-di
    ends = {b["end"] for b in recs}
    assert ends <= {"start", "reached", "timeout", "replan", "max_time", "failed"}
    s = r.summary()
    json.dumps(s, allow_nan=False)


def test_robot_radius_enters_inflation_and_clearance(learned):
    """The reported clearance is the shapely distance to the true trees minus the radius, along the path."""
    r = learned
    assert r.robot_radius == 0.5 and r.augmentation_radius >= 0.5 + r.max_kinodynamic_distance - 1e-12
    trees = unary_union([Polygon(o.vertices) for o in r.world.present.values()])
    h = r.history
    d = np.array([trees.distance(Point(x, y)) for x, y in zip(h["x"], h["y"])]) - 0.5
    np.testing.assert_allclose(h["clearance"], d, atol=1e-9)
    assert r.min_clearance <= d.min() + 1e-9


def test_zero_control_never_reaches_a_waypoint_on_rover_di():
    r = navigate(rover_di(max_time=60.0), seed=3, record=False, controller="zero")
    assert r.controller == "zero" and not r.reached_goal and r.waypoints_reached == 0 and r.input_energy == 0.0


def test_the_oracle_plugs_into_the_same_loop():
    from rrtqx_verify.truth.oracle import OracleFactory

    r = navigate(rover_di(), seed=3, record=False, controller=OracleFactory())
    assert r.controller == "oracle" and r.reached_goal and r.collisions == 0


def test_verification_wing_compares_the_three(capsys):
    from rrtqx_verify.cli import main

    rc = main(["navigate", "rover-di", "--trials", "1", "--executor", "serial", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["verdict"]["holds"], out["verdict"]
    assert out["learner"]["totals"]["reached_goal"] == 1 and out["zero"]["totals"]["reached_goal"] == 0
    assert out["cost_ratio_learner_to_oracle"] <= 1.15 and out["zero_does_as_well"] is False
    g = out["learner"]["gain_error_by_bvp"]
    assert g["median_from_bvp"] <= 0.10 and g["bvps_counted"] > 0


def test_paper_learner_on_rover_di_runs_and_is_measured():
    sc = load_scenario("rover-di")
    sc = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, learner="paper"),
                             navigation=dataclasses.replace(sc.navigation, max_time=30.0))
    r = navigate(sc, seed=0, record=False)
    assert r.controller == "paper" and not r.reached_goal
    assert r.status in ("diverged", "blocked") and r.failure.split()[0] in ("diverged", "D_rob^kin", "the")
    json.dumps(r.summary(), allow_nan=False)  # no number from the diverged state


def test_a_static_tree_grown_over_the_goal_ends_the_run_at_once():
    """The augmentation never shrinks: once a tree that never moves is grown over the goal, the run is
    blocked (seed 0: the paper's learner on rover-di reaches that in its first BVP)."""
    sc = load_scenario("rover-di")
    sc = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, learner="paper"))
    r = navigate(sc, seed=0, record=False)
    assert r.status == "blocked" and "over the goal" in r.failure, r.failure
    assert r.sim_time < 10.0  # simulated seconds: it did not drive on to max_time


def test_a_forest_that_does_not_fit_is_bad_input(tmp_path, capsys):
    from rrtqx.cli import main

    text = resources.files("rrtqx.presets").joinpath("paper-vi-b.toml").read_text()
    f = tmp_path / "big-trees.toml"
    f.write_text(text.replace("tree_radius = [1.5, 3.5]", "tree_radius = [20.0, 30.0]"))
    rc = main(["navigate", str(f), "--json"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "world.trees: placed" in err[0] and "of 40" in err[0]
