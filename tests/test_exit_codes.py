"""Exit codes mean one thing each, in every command: 0 holds, 1 a finding (numerical failures too), 2 bad input."""

from __future__ import annotations

import json

import pytest

from rrtqx.errors import SolverFailure


def test_a_numerical_failure_is_a_finding_not_bad_input(monkeypatch, capsys):
    import rrtqx_verify.truth.summary as truth
    from rrtqx_verify.cli import main

    def boom(*a, **k):
        raise SolverFailure("casadi cvodes failed on the game Riccati ODE: too much work")

    monkeypatch.setattr(truth, "riccati_summary", boom)
    assert main(["riccati", "paper-vi-b"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "numerical failure" in err[0] and "cvodes" in err[0]


def test_bad_input_stays_exit_2(capsys):
    from rrtqx_verify.cli import main

    assert main(["learn", "paper-vi-b-game", "--dwell", "-1"]) == 2
    assert "--dwell" in capsys.readouterr().err
    assert main(["report", "--sections", "nonsense"]) == 2
    assert "--sections" in capsys.readouterr().err


def test_navigate_exits_1_when_the_rover_collides(tmp_path, capsys):
    from navsmall import small_toml
    from rrtqx.cli import main

    f = tmp_path / "blind.toml"
    # a rover that perceives nothing drives into the trees
    f.write_text(small_toml().replace("perception_radius = 10.0", "perception_radius = 0.000001")
                 .replace("max_time = 200.0", "max_time = 40.0"))
    rc = main(["navigate", str(f), "--seed", "1", "--json"])
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    if out["collisions"] == 0 and out["reached_goal"]:
        pytest.skip("this seed's rover found its way without perceiving (no finding to exit on)")
    assert rc == 1 and len(cap.err.strip().splitlines()) == 1


def test_navigate_exits_1_with_zero_control_on_rover_di(capsys):
    import dataclasses

    from rrtqx.experiments import cli as ecli
    from rrtqx.scenario import load_scenario

    sc = load_scenario("rover-di")
    short = dataclasses.replace(sc, navigation=dataclasses.replace(sc.navigation, max_time=5.0))
    from rrtqx.navigation import navigate

    s = navigate(short, 0, record=False, controller="zero").summary()
    assert ecli._navigation_finding(s).startswith("the goal was not reached")


def test_plan_without_a_path_is_a_finding(tmp_path, capsys):
    from rrtqx.cli import main

    world = {"bounds": [[0, 10], [0, 10]], "obstacles": [
        {"id": "wall", "polygon": [[4, -1], [6, -1], [6, 11], [4, 11]]}]}
    f = tmp_path / "wall.json"
    f.write_text(json.dumps(world))
    rc = main(["plan", str(f), "--start", "1", "5", "--goal", "9", "5", "--samples", "200", "--json"])
    cap = capsys.readouterr()
    assert json.loads(cap.out)["path"] is None
    assert rc == 1 and "no path" in cap.err
