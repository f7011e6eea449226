"""Figures 3, 4 and 5 of the paper, rendered in memory (Agg) and written atomically.

Figure 3: the RRT^X tree (black), the planned path (white: at the start, faint: the later
replans), the driven trajectory (red), the true trees (blue) with their augmentation (8)
(magenta outline) and the perception circle (red dashed) at the final position.
Figure 4: the true clearance (distance to the nearest true obstacle) over time, every trial.
Figure 5: D_rob^kin over (theta, beta) as a colormap.
"""

from __future__ import annotations


import numpy as np

from rrtqx.io import save_png

__all__ = ["save_figure3", "save_figure3_space", "save_fleet_figure", "save_figure4", "save_figure5"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def save_figure3(result, path) -> None:
    """Figure 3 from a :class:`rrtqx.navigation.NavigationResult` recorded with ``record=True``.

    Parameters
    ----------
    result : NavigationResult
    path : str or path-like
        PNG destination.
    """
    if result.planner.dim == 3:
        save_figure3_space(result, path)
        return
    plt = _plt()
    from matplotlib.patches import Circle as MCircle, Polygon as MPolygon

    from rrtqx.navigation import augment
    from rrtqx.planning.plot import plot_planner

    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(8.5, 10), dpi=110)
    plot_planner(result.planner, ax=ax, title="", robot=False)
    for p in list(ax.patches):  # the planner draws its (augmented) obstacles: redraw them ourselves
        p.remove()
    h = result.history
    r_aug, p_kin = h["aug_radius"], h["p_kin"]
    for o in result.world.present.values():
        ax.add_patch(MPolygon(o.vertices, closed=True, facecolor="#1f3b8c", edgecolor="#0b1740", zorder=2))
    for o in result.known.values():
        a = augment(o, r_aug, p_kin)
        ax.add_patch(MPolygon(a.vertices, closed=True, fill=False, edgecolor="magenta", linewidth=1.0, zorder=2))
    for _, pth in h["paths"][1:]:
        ax.plot(pth[:, 0], pth[:, 1], color="darkorange", alpha=0.3, linewidth=0.8, zorder=3)
    if h.get("initial_path") is not None:
        ip = h["initial_path"]
        ax.plot(ip[:, 0], ip[:, 1], color="darkorange", linestyle="--", linewidth=1.6, zorder=3)
    ax.plot(h["x"], h["y"], color="red", linewidth=1.8, zorder=4)
    if len(h["x"]):
        ax.plot(h["x"][0], h["y"][0], marker="o", color="limegreen", markeredgecolor="black", markersize=9,
                zorder=6, linestyle="none")
        ax.add_patch(MCircle((h["x"][-1], h["y"][-1]), h["perception_radius"], fill=False, edgecolor="red",
                             linestyle="--", linewidth=1.2, zorder=4))
    handles = [Patch(facecolor="#1f3b8c", edgecolor="#0b1740", label="obstacle (true)"),
               Patch(fill=False, edgecolor="magenta", label=f"known obstacle as the planner avoids it (grown by "
                                                            f"{r_aug:.2f}: robot radius + D_rob^kin, {p_kin}-gon)"),
               Line2D([], [], color="0.35", lw=0.8, label="RRT^X tree at the end"),
               Line2D([], [], color="darkorange", ls="--", lw=1.6, label="RRT^X path at the start"),
               Line2D([], [], color="darkorange", alpha=0.3, lw=0.8, label="replanned paths"),
               Line2D([], [], color="red", lw=1.8, label="driven trajectory"),
               Line2D([], [], marker="o", color="limegreen", markeredgecolor="black", ls="none", label="start"),
               Line2D([], [], marker="*", color="gold", markeredgecolor="black", markersize=12, ls="none", label="goal"),
               Line2D([], [], color="red", ls="--", lw=1.2, label="perception radius at the end")]
    s = result.summary()
    ax.set_title(f"RRT-Q-inf-X: reached={s['reached_goal']} collisions={s['collisions']} "
                 f"least clearance={s['min_clearance']:.2f}\nD_rob^kin={s['max_kinodynamic_distance']:.2f} "
                 f"(augmentation {r_aug:.2f}, {p_kin}-gon), t={s['sim_time']:.1f}s, replans={s['replans']}",
                 fontsize=9)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=7, frameon=False)
    fig.subplots_adjust(bottom=0.22, top=0.93)
    save_png(fig, path)


def _box_faces(lo, hi) -> list:
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    c = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
    return [c[[0, 1, 2, 3]], c[[4, 5, 6, 7]], c[[0, 1, 5, 4]], c[[2, 3, 7, 6]], c[[1, 2, 6, 5]], c[[0, 3, 7, 4]]]


def _city_axes(fig, boxes, bounds, alpha: float):
    """The left 3-D panel: the buildings, the world's limits and aspect, labelled axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ax = fig.add_subplot(1, 2, 1, projection="3d")
    faces = [f for o in boxes for f in _box_faces(o.lo, o.hi)]
    ax.add_collection3d(Poly3DCollection(faces, facecolor="#1f3b8c", edgecolor="#0b1740", linewidths=0.2,
                                         alpha=alpha))
    b = np.asarray(bounds, float)
    ax.set_xlim(b[0]); ax.set_ylim(b[1]); ax.set_zlim(b[2])
    ax.set_box_aspect(tuple(b[:, 1] - b[:, 0]), zoom=0.85)  # room for the z label beside the next panel
    ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m]")
    return ax


def save_figure3_space(result, path) -> None:
    """Figure 3 in space (the city): the buildings, the RRT^X path at the start and its replans, the
    flown trajectory, and beside it the true clearance over time."""
    plt = _plt()
    h = result.history
    fig = plt.figure(figsize=(13, 6), dpi=110)
    ax = _city_axes(fig, result.world.present.values(), result.planner.bounds, 0.35)
    for _, pth in h["paths"][1:]:
        ax.plot(pth[:, 0], pth[:, 1], pth[:, 2], color="0.5", alpha=0.3, linewidth=0.7)
    if h.get("initial_path") is not None:
        ip = h["initial_path"]
        ax.plot(ip[:, 0], ip[:, 1], ip[:, 2], color="black", linewidth=1.4, label="RRT^X path (start)")
    tr = np.asarray(h["trajectory"], float)
    ax.plot(tr[:, 0], tr[:, 1], tr[:, 2], color="red", linewidth=1.8, label="flown trajectory")
    ax.legend(loc="upper left", fontsize=8)
    s = result.summary()
    ax.set_title(f"reached={s['reached_goal']} collisions={s['collisions']} min clearance={s['min_clearance']:.2f}\n"
                 f"D_rob^kin={s['max_kinodynamic_distance']:.2f} (boxes grown by {h['aug_radius']:.2f}), "
                 f"t={s['sim_time']:.1f}s, replans={s['replans']}", fontsize=9)
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(h["t"], h["clearance"], color="red", linewidth=0.9)
    ax2.axhline(0.0, color="black", linewidth=0.8)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("distance to the nearest building minus the radius")
    ax2.set_ylim(bottom=min(0.0, float(np.min(h["clearance"])) if len(h["clearance"]) else 0.0) - 0.2)
    save_png(fig, path)


def save_fleet_figure(fleet, path, label: str = "") -> None:
    """A fleet run (:class:`rrtqx.navigation.fleet.FleetResult`, recorded): the buildings and every vehicle's
    flown trajectory in 3-D; beside it each vehicle's clearance to the buildings and the least
    vehicle-vehicle separation over time. ``label`` says which flight it is (its numbers are this flight's)."""
    plt = _plt()
    v0 = fleet.vehicles[0]
    fig = plt.figure(figsize=(13, 6), dpi=110)
    ax = _city_axes(fig, v0.world.city.present.values(), v0.planner.bounds, 0.3)
    ax2 = fig.add_subplot(1, 2, 2)
    for j, v in enumerate(fleet.vehicles):
        tr = np.asarray(v.history["trajectory"], float)
        line, = ax.plot(tr[:, 0], tr[:, 1], tr[:, 2], linewidth=1.6, label=f"vehicle {j}")
        ax.scatter(*tr[0], color=line.get_color(), marker="o", s=20)
        ax.scatter(*tr[-1], color=line.get_color(), marker="*", s=60)
        ax2.plot(v.history["t"], v.history["clearance"], color=line.get_color(), linewidth=0.8,
                 label=f"vehicle {j}: clearance to buildings")
    ax2.plot(fleet.history["t"], fleet.history["separation"], color="black", linewidth=1.0,
             label="least vehicle-vehicle separation")
    ax2.axhline(0.0, color="red", linewidth=0.8, label="contact")
    from matplotlib.lines import Line2D

    marks = [Line2D([], [], marker="o", color="0.3", ls="none", label="start"),
             Line2D([], [], marker="*", color="0.3", markersize=10, ls="none", label="end")]
    ax.legend(handles=ax.get_legend_handles_labels()[0] + marks, loc="upper left", fontsize=7)
    s = fleet.summary()
    ax.set_title((f"{label}\n" if label else "") + f"{s['robots']} vehicles: reached {s['reached']}, building collisions "
                 f"{s['building_collisions']}, vehicle collisions {s['fleet_collisions']}", fontsize=9)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("distance minus the radii")
    ax2.set_yscale("symlog", linthresh=1.0)
    lows = [float(np.min(v.history["clearance"])) for v in fleet.vehicles if len(v.history["clearance"])]
    lows += [float(np.min(fleet.history["separation"]))] if len(fleet.history["separation"]) else []
    ax2.set_ylim(bottom=min(lows + [0.0]) * 1.5 - 0.05)  # no negative decade unless a distance went negative
    ax2.legend(fontsize=7)
    ax2.set_title(f"this flight: least clearance {s['min_clearance']:.3f}, least separation {s['min_separation']:.3f}",
                  fontsize=9)
    save_png(fig, path)


def save_figure4(histories, path, minimum: float, title: str = "") -> None:
    """Figure 4: clearance over time of every trial.

    Parameters
    ----------
    histories : list of dict
        Per trial ``{"t": [...], "clearance": [...]}`` (sub-sampled for drawing).
    path : str or path-like
    minimum : float
        The least clearance over every sample of every trial, as the run reports it (the title shows this
        number, the same one as the text: the drawn curves are sub-sampled and can miss the lowest sample).
    title : str
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    lo = float(minimum)
    for k, h in enumerate(histories):
        c = np.asarray(h["clearance"], float)
        ax.plot(h["t"], c, linewidth=0.7, label=f"trial {k}" if len(histories) <= 10 else None)
        if c.size:
            lo = min(lo, float(c.min()))
    ax.axhline(0.0, color="black", linewidth=0.8, label="contact")
    ax.axhline(float(minimum), color="red", linewidth=0.8, linestyle=":", label=f"least clearance {minimum:.3f}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance to the nearest obstacle [m]")
    ax.set_title(f"{title}; least clearance over every sample {minimum:.3f}", fontsize=9)
    ax.set_ylim(bottom=min(0.0, lo) - 0.2)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    save_png(fig, path)


def _cell_edges(v: np.ndarray, step: float) -> np.ndarray:
    """Cell edges of grid points ``v``: midpoints inside, the end points outside (the cells cover exactly the
    swept range [v_0, v_-1], so the axis never shows values that were not swept)."""
    v = np.asarray(v, float)
    if v.size == 1:
        return np.array([v[0] - step / 2, v[0] + step / 2])
    return np.concatenate([[v[0]], 0.5 * (v[1:] + v[:-1]), [v[-1]]])


def save_figure5(sweep, path) -> None:
    """Figure 5: D_rob^kin over (theta, beta) from :func:`rrtqx.experiments.sweep.run_sweep` output."""
    plt = _plt()
    th = np.asarray(sweep["theta_deg"])
    be = np.asarray(sweep["beta"])
    D = np.asarray(sweep["max_kinodynamic_distance"], float)
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    im = ax.pcolormesh(_cell_edges(th, 5.0), _cell_edges(be, 0.025), D, cmap="viridis", shading="flat")
    fig.colorbar(im, ax=ax, label="D_rob^kin")
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("beta")
    st = sweep.get("settings", {})
    ax.set_title(f"Figure 5: {st.get('runs', D.size)} single-BVP runs, weights {st.get('weights', '?')}", fontsize=9)
    save_png(fig, path)
