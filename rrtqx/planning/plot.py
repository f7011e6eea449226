"""Plot of the RRT^X tree, the path and the obstacles (after the paper's Figure 3).

The tree is drawn in grey, the path in red, on a light background (free space); obstacles are filled dark
blue; the goal (the tree's root) is a gold star and the start a green dot; every figure has a legend.
The PNG is rendered into memory and written atomically.
"""

from __future__ import annotations


import numpy as np

from rrtqx.io import save_png

__all__ = ["plot_planner", "plot_planner_3d", "save_plot"]

_OBSTACLE, _EDGE, _FREE = "#1f3b8c", "#0b1740", "#eef2f5"


def plot_planner(planner, ax=None, *, title: str | None = None, robot: bool = True):
    """Draw ``planner`` (an :class:`rrtqx.planning.rrtx.RRTX`) on a matplotlib axes.

    Parameters
    ----------
    planner : RRTX
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure when omitted).
    title : str, optional
    robot : bool
        Mark the robot's position (or the path's first point) as the start (default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    if planner.dim == 3:
        return plot_planner_3d(planner, title=title)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle as MCircle, Polygon as MPolygon

    from rrtqx.planning.geometry import Ball

    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 7.8), dpi=120)
        fig.subplots_adjust(bottom=0.16)
    else:
        fig = ax.figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ax.set_facecolor(_FREE)
    X = planner.coords
    par = planner.parent
    kids = np.flatnonzero(par >= 0)
    if len(kids):
        segs = np.stack([X[kids], X[par[kids]]], axis=1)
        ax.add_collection(LineCollection(segs, colors="0.35", linewidths=0.4, zorder=1))
    for o in planner.obstacles:
        if isinstance(o, Ball):
            ax.add_patch(MCircle(o.center, o.radius, facecolor=_OBSTACLE, edgecolor=_EDGE, zorder=2))
        else:
            ax.add_patch(MPolygon(o.vertices, closed=True, facecolor=_OBSTACLE, edgecolor=_EDGE, zorder=2))
    path = planner.path()
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], color="crimson", linewidth=2.2, zorder=3)
    g = planner.xy(planner.goal)
    ax.plot(*g, marker="*", color="gold", markeredgecolor="black", markersize=15, zorder=5, linestyle="none")
    start = planner.robot_xy if planner.robot_xy is not None else (path[0] if path is not None else None)
    start = start if robot else None
    if start is not None:
        ax.plot(*start, marker="o", color="limegreen", markeredgecolor="black", markersize=9, zorder=5, linestyle="none")
    b = planner.bounds
    ax.set_xlim(b[0]); ax.set_ylim(b[1]); ax.set_aspect("equal")
    ax.set_xlabel("x"); ax.set_ylabel("y")
    handles = [Line2D([], [], color="0.35", linewidth=0.8, label="tree (edges to the parent)"),
               Patch(facecolor=_OBSTACLE, edgecolor=_EDGE, label="obstacle"),
               Patch(facecolor=_FREE, edgecolor="0.6", label="free space"),
               Line2D([], [], color="crimson", linewidth=2.2, label="path")]
    handles.append(Line2D([], [], marker="*", color="gold", markeredgecolor="black", markersize=12, linestyle="none",
                          label="goal (the tree's root)"))
    if start is not None:
        handles.append(Line2D([], [], marker="o", color="limegreen", markeredgecolor="black", markersize=8,
                              linestyle="none", label="start (robot)"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=3, fontsize=7, frameon=False)
    ax.set_title(_title(planner, title))
    return fig


def _title(planner, title):
    cost = planner.path_cost()
    if title is not None:
        return title
    return f"RRT^X: {planner.n} nodes, path cost {cost:.3f}" if cost is not None else f"RRT^X: {planner.n} nodes, no path"


def plot_planner_3d(planner, *, title: str | None = None, max_edges: int = 20000):
    """Draw a 3-D planner: obstacles as shaded solids, the tree (at most ``max_edges`` edges, an
    even subsample), the path, the goal and the robot.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection
    from scipy.spatial import ConvexHull

    from rrtqx.planning.geometry import Ball

    fig = plt.figure(figsize=(8, 7), dpi=120)
    ax = fig.add_subplot(projection="3d")
    X, par = planner.coords, planner.parent
    kids = np.flatnonzero(par >= 0)
    if len(kids) > max_edges:
        kids = kids[:: int(np.ceil(len(kids) / max_edges))]
    if len(kids):
        ax.add_collection3d(Line3DCollection(np.stack([X[kids], X[par[kids]]], axis=1), colors="0.25",
                                             linewidths=0.2, alpha=0.5))
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
    for o in planner.obstacles:
        if isinstance(o, Ball):
            c, r = o.center, o.radius
            ax.plot_surface(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v),
                            color=_OBSTACLE, alpha=0.55, linewidth=0)
        else:
            hull = ConvexHull(o.vertices)
            ax.add_collection3d(Poly3DCollection(o.vertices[hull.simplices], facecolor=_OBSTACLE, edgecolor=_EDGE,
                                                 linewidths=0.2, alpha=0.55))
    path = planner.path()
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], path[:, 2], color="crimson", linewidth=2.2)
    ax.scatter(*planner.xy(planner.goal), marker="*", color="gold", s=140, depthshade=False)
    if planner.robot_xy is not None:
        ax.scatter(*planner.robot_xy, marker="o", color="red", s=40, depthshade=False)
    b = planner.bounds
    ax.set_xlim(b[0]); ax.set_ylim(b[1]); ax.set_zlim(b[2])
    ax.set_box_aspect(tuple(b[:, 1] - b[:, 0]), zoom=0.9)
    ax.set_xlabel("x"); ax.set_ylabel("y"); ax.set_zlabel("z", labelpad=2)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color="0.25", linewidth=0.8, label="tree"), Patch(facecolor=_OBSTACLE, label="obstacle"),
               Line2D([], [], color="crimson", linewidth=2.2, label="path"),
               Line2D([], [], marker="*", color="gold", markersize=12, linestyle="none", label="goal (the tree's root)")]
    if planner.robot_xy is not None:
        handles.append(Line2D([], [], marker="o", color="red", markersize=7, linestyle="none", label="robot"))
    ax.legend(handles=handles, loc="upper left", fontsize=7)
    ax.set_title(_title(planner, title))
    return fig


def save_plot(planner, path, **kwargs) -> None:
    """Render :func:`plot_planner` to PNG and write it atomically to ``path``."""
    fig = plot_planner(planner, **kwargs)
    save_png(fig, path)
