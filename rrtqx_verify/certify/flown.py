"""Reach tubes of every BVP of one navigation: verdicts, soundness, tightness, the figure.

:func:`navigation_tubes` flies a navigation with ``record_flight=True``, computes each BVP's reach
tube (:mod:`rrtqx_verify.certify.tube`) under the scenario's admissible bound, gives each BVP its
verdict (does the tube stay inside the augmentation radius the planner used?) and checks the tube
against sampled disturbances simulated on the plant. :func:`save_tube_figure` draws the tubes in the
plane around the flown path, with the trees and their augmentation.
"""

from __future__ import annotations

import time

import numpy as np

from rrtqx.navigation import navigate
from rrtqx.sim.plant import LinearPlant
from rrtqx_verify.certify.tube import kinodynamic_of, reach_tube, tube_soundness, tube_verdict

__all__ = ["navigation_tubes", "save_tube_figure", "FIGURE_DIRECTIONS"]

#: Directions of the plane in which the figure's tube polygons are cut out.
FIGURE_DIRECTIONS = 16


def _plant(scenario) -> LinearPlant:
    p = scenario.problem
    return LinearPlant(p.A, p.B, p.F, scenario.navigation.dt)


def navigation_tubes(scenario, seed=0, *, bound: float | None = None, per_family: int = 4, controller="learner",
                     disturbance=None, check: bool = True, keep: bool = False) -> dict:
    """Tubes, verdicts and (with ``check``) the soundness of every BVP of one navigation.

    Parameters
    ----------
    scenario : Scenario
        With ``[navigation]``; flown under its own ``[disturbance]`` unless ``disturbance``.
    seed : int
        The navigation's seed.
    bound : float, optional
        The admissible ``|d_i| <= bound`` (default the scenario's).
    per_family : int
        Sampled sequences of each family per BVP in the soundness check.
    controller, disturbance
        See :func:`rrtqx.navigation.navigate`.
    check : bool
        Run :func:`~rrtqx_verify.certify.tube.tube_soundness` on every BVP.
    keep : bool
        Keep the NavigationResult under ``"result"`` and the plant under ``"plant"`` (figures; not JSON).

    Returns
    -------
    dict
        ``bvps`` (per-BVP verdicts), ``counts`` (yes/no/unknown), ``certified_share``,
        ``soundness`` (trajectories, outside, tightness), ``tube_ms``, ``navigation`` (its summary).
    """
    bound = float(scenario.disturbance.admissible if bound is None else bound)
    r = navigate(scenario, seed, record=keep, record_flight=True, controller=controller, disturbance=disturbance)
    plant = _plant(scenario)
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(6)[5])
    verdicts, checks, ms = [], [], []
    for fl in r.flights:
        t0 = time.perf_counter()
        v = tube_verdict(plant, fl, bound)
        ms.append(1e3 * (time.perf_counter() - t0))
        verdicts.append(v)
        if check and fl is not None:
            checks.append(tube_soundness(plant, fl, bound, rng, per_family))
    counts = {k: sum(1 for v in verdicts if v["verdict"] == k) for k in ("yes", "no", "unknown")}
    s = r.summary()
    out = {"scenario": scenario.name, "seed": seed, "bound": bound, "bvps": verdicts, "counts": counts,
           "certified_share": counts["yes"] / len(verdicts) if verdicts else None,
           "tube_ms": {"median": float(np.median(ms)) if ms else None, "max": float(max(ms)) if ms else None},
           "navigation": {k: s[k] for k in ("reached_goal", "collisions", "min_clearance", "max_kinodynamic_distance",
                                            "augmentation_radius", "bvps", "controller")}}
    if check:
        tight = [c["tightness"] for c in checks if c["tightness"] is not None]
        att = [c["worst_attains"] for c in checks if c["worst_attains"] is not None]
        out["soundness"] = {"bvps": len(checks), "trajectories": sum(c["trajectories"] for c in checks),
                            "outside": sum(c["outside"] for c in checks),
                            "tightness_median": float(np.median(tight)) if tight else None,
                            "tightness_max": float(max(tight)) if tight else None,
                            "worst_attains_min": float(min(att)) if att else None}
    if keep:
        out["result"], out["plant"] = r, plant
    return out


def _tube_polygons(plant, flight: dict, bound: float, target_xy, stride: int) -> list[np.ndarray]:
    """The tube's outer polygons in the plane (world coordinates) every ``stride`` steps."""
    th = 2 * np.pi * np.arange(FIGURE_DIRECTIONS) / FIGURE_DIRECTIONS
    dirs = np.zeros((FIGURE_DIRECTIONS, plant.n))
    dirs[:, 0], dirs[:, 1] = np.cos(th), np.sin(th)
    tube = reach_tube(plant, flight, bound, extra_directions=dirs)
    H = tube.support[:, -FIGURE_DIRECTIONS:]
    polys = []
    for k in range(0, H.shape[0], stride):
        verts = []  # vertices of the polygon {y: u_j . y <= h_j}: intersections of neighbouring edges
        for j in range(FIGURE_DIRECTIONS):
            a, b = dirs[j, :2], dirs[(j + 1) % FIGURE_DIRECTIONS, :2]
            verts.append(np.linalg.solve(np.array([a, b]), np.array([H[k, j], H[k, (j + 1) % FIGURE_DIRECTIONS]])))
        polys.append(np.array(verts) + np.asarray(target_xy, float)[:2])
    return polys


def save_tube_figure(out: dict, path, stride: int = 10) -> None:
    """The flown path in the plane with every BVP's tube, the trees and their augmentation (8).

    ``out`` is :func:`navigation_tubes`'s result with ``keep=True``; a BVP the verdict says ``no``
    is drawn red, ``yes`` green.
    """
    from matplotlib.patches import Polygon as MPolygon

    from rrtqx.experiments.plots import _plt
    from rrtqx.io import save_png
    from rrtqx.navigation import augment

    plt = _plt()
    r = out["result"]
    plant = out["plant"]
    h = r.history
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 6.5), dpi=110, gridspec_kw={"width_ratios": [1, 1.2]})
    for o in r.world.present.values():
        ax.add_patch(MPolygon(o.vertices, closed=True, facecolor="#1f3b8c", edgecolor="#0b1740", zorder=2))
    for o in r.known.values():
        a = augment(o, h["aug_radius"], h["p_kin"])
        ax.add_patch(MPolygon(a.vertices, closed=True, fill=False, edgecolor="magenta", linewidth=0.8, zorder=2))
    verdict = {v.get("index"): v for v in out["bvps"]}
    for fl, rec in zip(r.flights, r.bvp_records):
        if fl is None:
            continue
        v = verdict.get(fl["index"], {})
        colour = "tab:red" if v.get("verdict") == "no" else "tab:green"
        for poly in _tube_polygons(plant, fl, out["bound"], rec["target"], stride):
            ax.add_patch(MPolygon(poly, closed=True, facecolor=colour, edgecolor=colour, linewidth=0.3, alpha=0.5,
                                  zorder=3))
        t = rec["t_start"] + plant.dt * np.arange(fl["x"].shape[0])
        tube = reach_tube(plant, fl, out["bound"])
        bx.fill_between(t, 0.0, tube.kinodynamic_bound, color=colour, alpha=0.35, linewidth=0)
        bx.plot(t, kinodynamic_of(fl, fl["x"]), color="black", linewidth=0.8)
        bx.plot([t[0], t[-1]], [v.get("allowed", np.nan)] * 2, color="magenta", linewidth=1.2)
    ax.plot(h["x"], h["y"], color="black", linewidth=1.0, zorder=4, label="flown path")
    c = out["counts"]
    ax.set_title(f"{out['scenario']} seed {out['seed']}: flown path, reach tubes\n(green: inside the augmentation, "
                 f"red: not), trees, augmentation (magenta)", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower left", fontsize=8)
    bx.set_xlabel("t [s]")
    bx.set_ylabel("kinodynamic distance (7)")
    bx.set_title(f"per BVP: the tube's bound (band), the flown distance (black), the augmentation radius minus the "
                 f"robot's (magenta)\n|d| <= {out['bound']:g}: yes {c['yes']}, no {c['no']}, unknown {c['unknown']} "
                 f"of {sum(c.values())} BVPs", fontsize=8)
    save_png(fig, path)

