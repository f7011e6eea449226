"""A small seeded navigation scenario shared by the navigation and experiment tests."""

from __future__ import annotations

from importlib import resources

SMALL_TABLES = """
[world]
bounds = [[-20.0, 20.0], [-20.0, 20.0]]
trees = 8
tree_radius = [1.0, 2.0]
min_gap = 3.0
clear_radius = 4.0
endpoint_jitter = 2.0
{dynamic}

[planner]
delta = 3.0
initial_nodes = 500
samples_per_second = 10.0
"""


def small_toml(dynamic: str = "static", extra_nav: str = "") -> str:
    """paper-vi-b with a 40 x 40 forest of 8 trees, start [-15, 15], goal [12, -12]."""
    text = resources.files("rrtqx.presets").joinpath("paper-vi-b.toml").read_text()
    text = text.replace("start = [-40.0, 40.0, 0.0, 0.0]", "start = [-15.0, 15.0, 0.0, 0.0]")
    text = text.replace("goal = [0.0, -40.0, 0.0, 0.0]", "goal = [12.0, -12.0, 0.0, 0.0]")
    text = text[:text.index("\n[world]")] + "\n"  # the small forest's own [world] and [planner] below
    text = text.replace("perception_radius = 20.0", "perception_radius = 10.0" + extra_nav)
    text = text.replace("max_time = 600.0", "max_time = 200.0")
    dyn = f'dynamic = "{dynamic}"\nmean_present = 6.0\nmean_absent = 4.0\ndynamic_fraction = 0.5'
    return text + SMALL_TABLES.format(dynamic=dyn)


def small_scenario(tmp_path, dynamic: str = "static", extra_nav: str = ""):
    """Write :func:`small_toml` under ``tmp_path`` and load it."""
    from rrtqx.scenario import load_scenario

    f = tmp_path / f"small-{dynamic}.toml"
    f.write_text(small_toml(dynamic, extra_nav))
    return load_scenario(f), f
