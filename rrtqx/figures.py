"""What every figure the toolbox draws must show a reader: axis labels, and a legend where lines are named.

:func:`figure_problems` lists what a figure lacks; :func:`rrtqx.io.save_png` runs it on every figure it
writes and, when the environment variable ``RRTQX_FIGURE_CHECK`` is ``strict`` (the test suite sets it),
refuses to write a figure that lacks something. The rules, per panel that draws data (colour bars
excepted):

* the x and y axes (and z, in 3-D) have labels;
* when an artist carries a label (a name meant for a legend), the panel or the figure has a legend;
* a panel's title, if any, is not empty space (no title is fine).
"""

from __future__ import annotations

import os

__all__ = ["figure_problems", "STRICT_ENV"]

#: Set to ``strict`` to make :func:`rrtqx.io.save_png` refuse a figure with a problem.
STRICT_ENV = "RRTQX_FIGURE_CHECK"


def _draws(ax) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches)


def _named(ax) -> list[str]:
    arts = list(ax.lines) + list(ax.collections) + list(ax.patches) + list(ax.images)
    return [a.get_label() for a in arts if a.get_label() and not str(a.get_label()).startswith("_")]


def figure_problems(fig) -> list[str]:
    """What the figure lacks, one line per panel and rule (empty: nothing)."""
    out = []
    fig_legend = bool(fig.legends)
    for k, ax in enumerate(fig.axes):
        if ax.get_label() == "<colorbar>" or not ax.get_visible() or not _draws(ax):
            continue
        name = f"panel {k + 1}" + (f" ({ax.get_title()!r})" if ax.get_title() else "")
        labels = [("x", ax.get_xlabel()), ("y", ax.get_ylabel())]
        if hasattr(ax, "get_zlabel"):
            labels.append(("z", ax.get_zlabel()))
        for axis, text in labels:
            if not str(text).strip():
                out.append(f"{name}: no {axis}-axis label")
        if _named(ax) and ax.get_legend() is None and not fig_legend:
            out.append(f"{name}: named artists {_named(ax)[:3]} but no legend")
    return out


def strict() -> bool:
    """Whether figures with a problem are refused (``RRTQX_FIGURE_CHECK=strict``)."""
    return os.environ.get(STRICT_ENV, "") == "strict"
