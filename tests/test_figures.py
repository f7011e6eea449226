"""Every figure the toolbox draws, drawn from real runs and opened: a PNG, with axis labels on every panel
and a legend where lines are named (rrtqx.figures runs inside save_png; the suite sets it strict)."""

from __future__ import annotations

import os

import matplotlib
import numpy as np
import pytest

from navsmall import small_scenario
from rrtqx.figures import STRICT_ENV

matplotlib.use("Agg")


def _opened(path) -> np.ndarray:
    """The PNG read back (height x width x channels), non-empty and not one flat colour."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert float(img.std()) > 0.01
    return img


def test_the_suite_checks_figures_strictly():
    assert os.environ.get(STRICT_ENV) == "strict"


def test_plan_in_the_plane_and_in_space(tmp_path):
    from rrtqx.planning.geometry import Circle, Sphere
    from rrtqx.planning.plot import save_plot
    from rrtqx.planning.rrtx import RRTX

    for b, g, s, obs in (([[0, 10], [0, 10]], [9, 9], [1, 1], [Circle("o1", [5, 5], 1.0)]),
                         ([[0, 10], [0, 10], [0, 10]], [9, 9, 9], [1, 1, 1], [Sphere("o1", [5, 5, 5], 1.0)])):
        p = RRTX(b, g, s, obstacles=obs, rng=np.random.default_rng(0))
        p.grow(300)
        out = tmp_path / f"plan{len(b)}.png"
        save_plot(p, out)
        _opened(out)


def test_figure3_figure4_and_the_navigation_comparison(tmp_path):
    from rrtqx.experiments.plots import save_figure3, save_figure4
    from rrtqx.navigation import navigate
    from rrtqx_verify.checks.navigation import plot_navigation_check, run_navigation_check

    sc, _ = small_scenario(tmp_path)
    r = navigate(sc, 1, record=True)
    save_figure3(r, tmp_path / "f3.png")
    _opened(tmp_path / "f3.png")
    h = r.history
    save_figure4([{"t": h["t"][::10], "clearance": h["clearance"][::10]}], tmp_path / "f4.png", r.min_clearance, "t")
    _opened(tmp_path / "f4.png")
    res = run_navigation_check(sc, ("learner", "zero"), 1, 1, executor="serial")
    plot_navigation_check(res, str(tmp_path / "nav.png"))
    _opened(tmp_path / "nav.png")


def test_figure2_with_and_without_a_saddle_point(tmp_path):
    from rrtqx.scenario import load_scenario
    from rrtqx_verify.checks.learn import learn_summary

    for name in ("rover-di-game", "paper-vi-a"):
        learn_summary(load_scenario(name), "paper", 1, plot=str(tmp_path / f"{name}.png"))
        _opened(tmp_path / f"{name}.png")


def test_figure5(tmp_path):
    from rrtqx.experiments.plots import save_figure5

    th, be = np.arange(8) * 45.0, np.linspace(0, 0.975, 4)
    save_figure5({"theta_deg": th.tolist(), "beta": be.tolist(),
                  "max_kinodynamic_distance": np.outer(1.5 - be, 1.2 + np.cos(np.deg2rad(th))).tolist(),
                  "settings": {"runs": 32, "weights": "per-run"}}, tmp_path / "f5.png")
    _opened(tmp_path / "f5.png")


@pytest.mark.parametrize("robots", [1, 2])
def test_the_city_flight_and_the_fleet(tmp_path, robots):
    from rrtqx.experiments.plots import save_figure3, save_fleet_figure
    from rrtqx.navigation import navigate
    from rrtqx.navigation.fleet import navigate_fleet
    from rrtqx.scenario import load_scenario

    sc = load_scenario("uam-city")
    out = tmp_path / f"city{robots}.png"
    if robots == 1:
        save_figure3(navigate(sc, 0, record=True), out)
    else:
        save_fleet_figure(navigate_fleet(sc, 0, 2, record=True), out, label="trial 0")
    _opened(out)


def test_a_figure_without_labels_is_refused(tmp_path):
    import matplotlib.pyplot as plt

    from rrtqx.io import save_png

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    with pytest.raises(ValueError, match="no x-axis label"):
        save_png(fig, tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()
