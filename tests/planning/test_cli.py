"""``rrtqx plan``: JSON output, determinism, export, plot, and malformed inputs (exit 2, one line)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import dijkstra_to_goal, shapely_path_free, run_cli as run

from rrtqx.planning.world_io import load_world

WORLD = {"bounds": [[-10, 10], [-10, 10]],
         "obstacles": [{"id": "o1", "circle": {"center": [0, 0], "radius": 3}},
                       {"id": "o2", "polygon": [[4, 4], [7, 4], [7, 7]]}]}


@pytest.fixture
def world(tmp_path):
    p = tmp_path / "world.json"
    p.write_text(json.dumps(WORLD))
    return p


BASE = ["--start", "-8", "8", "--goal", "8", "-8", "--samples", "600", "--epsilon", "0"]


def test_json_output_and_determinism(capsys, world):
    code, out, err = run(capsys, ["plan", str(world), *BASE, "--seed", "3", "--json"])
    assert code == 0
    a = json.loads(out)
    assert set(a) == {"path", "cost", "nodes", "wall_time_s", "events_applied"}
    assert a["path"][0] == [-8.0, 8.0] and a["path"][-1] == [8.0, -8.0]
    w = load_world(world)
    assert shapely_path_free(np.array(a["path"]), w.obstacles)
    code, out2, _ = run(capsys, ["plan", str(world), *BASE, "--seed", "3", "--json"])
    b = json.loads(out2)
    assert (a["path"], a["cost"], a["nodes"]) == (b["path"], b["cost"], b["nodes"])
    code, out3, _ = run(capsys, ["plan", str(world), *BASE, "--seed", "4", "--json"])
    assert json.loads(out3)["path"] != a["path"]


def test_events_export_plot(capsys, world, tmp_path):
    ev = tmp_path / "ev.json"
    ev.write_text(json.dumps([{"after_samples": 300, "add": {"id": "n1", "circle": {"center": [-4, 2], "radius": 1.5}}},
                              {"after_samples": 400, "remove": "o2"}]))
    g, png = tmp_path / "g.json", tmp_path / "p.png"
    code, out, err = run(capsys, ["plan", str(world), *BASE[:-4], "--samples", "2000", "--epsilon", "0", "--events", str(ev), "--export", str(g),
                                  "--plot", str(png), "--json"])
    assert code == 0, err
    res = json.loads(out)
    assert res["events_applied"] == 2
    G = json.loads(g.read_text())
    assert set(G) == {"goal", "epsilon", "nodes", "edges", "obstacles"}
    assert {o["id"] for o in G["obstacles"]} == {"o1", "n1"}
    assert any(e["cost"] is None for e in G["edges"])  # edges blocked by n1
    assert set(G["nodes"][0]) == {"id", "xy", "g", "lmc", "parent"}
    # the start's g is the Dijkstra distance on the exported graph (epsilon = 0, robot's early stop)
    dj = dijkstra_to_goal(G)
    assert abs(G["nodes"][1]["g"] - dj[1]) <= 1e-9 * (1 + dj[1])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_human_summary(capsys, world):
    code, out, err = run(capsys, ["plan", str(world), *BASE])
    assert code == 0 and "cost" in out and err == ""


BAD_WORLDS = {
    "unknown kind": ({"bounds": [[0, 1], [0, 1]], "obstacles": [{"id": "a", "cone": [0, 0]}]}, "unknown obstacle kind"),
    "3-D kind in 2-D": ({"bounds": [[0, 1], [0, 1]], "obstacles": [{"id": "a", "box": [0, 0]}]}, "a box in a 2-D world"),
    "non-convex": ({"bounds": [[0, 10], [0, 10]], "obstacles": [{"id": "a", "polygon": [[1, 1], [5, 1], [3, 2], [5, 5], [1, 5]]}]}, "convex"),
    "two vertices": ({"bounds": [[0, 10], [0, 10]], "obstacles": [{"id": "a", "polygon": [[1, 1], [5, 1]]}]}, "at least 3 vertices"),
    "negative radius": ({"bounds": [[0, 10], [0, 10]], "obstacles": [{"id": "a", "circle": {"center": [5, 5], "radius": -1}}]}, "radius"),
    "bad bounds": ({"bounds": [[0, -1], [0, 10]], "obstacles": []}, "bounds"),
    "duplicate id": ({"bounds": [[0, 10], [0, 10]], "obstacles": [{"id": "a", "circle": {"center": [5, 5], "radius": 1}},
                                                                  {"id": "a", "circle": {"center": [6, 6], "radius": 1}}]}, "duplicate"),
}


@pytest.mark.parametrize("case", sorted(BAD_WORLDS))
def test_bad_world(capsys, tmp_path, case):
    obj, needle = BAD_WORLDS[case]
    p = tmp_path / "w.json"
    p.write_text(json.dumps(obj))
    code, out, err = run(capsys, ["plan", str(p), "--start", "0.5", "0.5", "--goal", "0.9", "0.9", "--samples", "10"])
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and needle in err and str(p) in err
    assert out == ""


@pytest.mark.parametrize("argv,needle", [
    (["--start", "0", "0", "--goal", "8", "-8"], "--start (0.0, 0.0) lies inside obstacle 'o1'"),
    (["--start", "-8", "8", "--goal", "20", "0"], "--goal (20.0, 0.0) is outside the bounds"),
])
def test_bad_endpoints(capsys, world, argv, needle):
    code, out, err = run(capsys, ["plan", str(world), *argv, "--samples", "10"])
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err


@pytest.mark.parametrize("events,needle", [
    ([{"after_samples": 5, "remove": "nope"}], "unknown obstacle id 'nope'"),
    ([{"after_samples": 5, "add": {"id": "o1", "circle": {"center": [5, 5], "radius": 1}}}], "already exists"),
    ([{"after_samples": -1, "remove": "o1"}], "after_samples"),
    ([{"after_samples": 5, "add": {"id": "x", "circle": {"center": [5, 5], "radius": -2}}}], "radius"),
    ({"after_samples": 5}, "expected a JSON list"),
])
def test_bad_events(capsys, world, tmp_path, events, needle):
    ev = tmp_path / "ev.json"
    ev.write_text(json.dumps(events))
    code, out, err = run(capsys, ["plan", str(world), *BASE, "--events", str(ev)])
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err


def test_malformed_json_and_missing_file(capsys, tmp_path):
    p = tmp_path / "w.json"
    p.write_text("{\"bounds\": [[0, 1], [0, 1]],")
    code, _, err = run(capsys, ["plan", str(p), *BASE])
    assert code == 2 and "malformed JSON" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, ["plan", str(tmp_path / "nope.json"), *BASE])
    assert code == 2 and "file not found" in err and len(err.strip().splitlines()) == 1


def test_bad_options(capsys, world):
    code, _, err = run(capsys, ["plan", str(world), "--start", "-8", "8", "--goal", "8", "-8", "--samples", "-3"])
    assert code == 2 and "--samples" in err
    code, _, err = run(capsys, ["plan", str(world), "--start", "-8", "--goal", "8", "-8", "--samples", "3"])
    assert code == 2 and len(err.strip().splitlines()) == 1
