"""Every figure the toolbox draws, opened: a PNG, with axis labels on every panel and a legend where lines
are named (rrtqx.figures runs inside save_png; the suite sets it strict). The report's figures (Figures 2-5,
the navigation comparison, the reach tubes, the falsifier, the city flight and the fleet) are drawn by the
quick report of ``test_verify_cli.test_report_writes_and_is_deterministic`` and opened there with
:func:`opened`; the others are drawn here."""

from __future__ import annotations

import os

import matplotlib
import numpy as np
import pytest

from rrtqx.figures import STRICT_ENV

matplotlib.use("Agg")


def opened(path) -> np.ndarray:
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
        opened(out)


def test_figure4(tmp_path):
    from rrtqx.experiments.plots import save_figure4

    t = np.linspace(0, 60, 121)
    save_figure4([{"t": t, "clearance": 2 + np.sin(t / 5 + k)} for k in range(3)], tmp_path / "f4.png", 0.9, "3 trials")
    opened(tmp_path / "f4.png")


def test_figure5(tmp_path):
    from rrtqx.experiments.plots import save_figure5

    th, be = np.arange(8) * 45.0, np.linspace(0, 0.975, 4)
    save_figure5({"theta_deg": th.tolist(), "beta": be.tolist(),
                  "max_kinodynamic_distance": np.outer(1.5 - be, 1.2 + np.cos(np.deg2rad(th))).tolist(),
                  "settings": {"runs": 32, "weights": "per-run"}}, tmp_path / "f5.png")
    opened(tmp_path / "f5.png")


def test_a_figure_without_labels_is_refused(tmp_path):
    import matplotlib.pyplot as plt

    from rrtqx.io import save_png

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    with pytest.raises(ValueError, match="no x-axis label"):
        save_png(fig, tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()
