"""What ``rrtqx-verify falsify`` prints and draws: the verdict line, the table, the robustness figure."""

from __future__ import annotations

import sys

import numpy as np

from rrtqx.io import save_png

__all__ = ["verdict_line", "print_falsify", "plot_robustness"]


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def verdict_line(out: dict) -> str:
    """One line: the counterexample (what, when, how to replay it), or none within the budget (not a proof)."""
    head = f"falsify {out['scenario']} (seed {out['seed']}, |d| <= {out['bound']:g}, T = {out['deadline']:g} s)"
    if out["counterexample"]:
        v = out["violation"]
        return (f"{head}: COUNTEREXAMPLE in simulation {out['simulations']} of {out['budget']}: {v['line']}, "
                f"robustness {_fmt(out['history'][-1])}; replay: {out['replay_command']}")
    return (f"{head}: no counterexample in {out['simulations']} simulations (least robustness "
            f"{_fmt(out['least_robustness'])}, least clearance {_fmt(out['least_safety'])}); this is not a proof: "
            "the search samples admissible disturbances, it does not cover them")


def print_falsify(out: dict) -> None:
    """The human report: the specification, the settings, the search and its best simulation."""
    w = sys.stdout.write
    w(f"specification: {out['specification']} on [0, {out['deadline']:g}] s (rtamt)\n")
    w(f"disturbances: piecewise constant, |d_i| <= {out['bound']:g}, held {out['hold']:g} s "
      f"(N = {out['dimension']}); augmentation {'on' if out['augmentation'] else 'OFF'}\n")
    t = out["timing"]
    w(f"search: {out['simulations']} of {out['budget']} simulations in {t['wall_time_s']:.1f} s "
      f"({_fmt(t['sims_per_s'])} per s); least robustness {_fmt(out['least_robustness'])}, least clearance "
      f"{_fmt(out['least_safety'])}\n")
    b = out["best"]["navigation"]
    w(f"best simulation {out['best']['index'] + 1}: robustness {_fmt(out['best']['robustness'])}, collisions "
      f"{b['collisions']}, min clearance {_fmt(b['min_clearance'])}, reached {b['reached_goal']} "
      f"(t = {_fmt(b['time_to_goal'])} s), D_rob^kin {_fmt(b['max_kinodynamic_distance'])}, inflation "
      f"{_fmt(b['augmentation_radius'])}\n")


def plot_robustness(out: dict, path) -> None:
    """The robustness over the simulations: each one, and the best the optimiser had so far.

    Parameters
    ----------
    out : dict
        The result of :func:`~rrtqx_verify.falsify.falsify_navigation`.
    path : str or path-like
        The PNG (written atomically).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = np.arange(1, out["simulations"] + 1)
    nan = lambda xs: np.array([np.nan if x is None else x for x in xs], float)  # noqa: E731
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(k, nan(out["safety_history"]), "o", ms=3, color="tab:blue", label="each: always (clearance > 0)")
    ax.plot(k, nan(out["history"]), "x", ms=4, color="tab:orange", label="each: the specification")
    ax.step(k, nan(out["best_so_far"]), where="post", color="black", lw=1.2, label="best so far (objective)")
    ax.axhline(0.0, color="red", lw=0.8)
    ax.set_xlabel("simulation")
    ax.set_ylabel("robustness")
    verdict = "counterexample" if out["counterexample"] else "none found"
    ax.set_title(f"falsify {out['scenario']} seed {out['seed']}, |d| <= {out['bound']:g}, "
                 f"augmentation {'on' if out['augmentation'] else 'off'}: {verdict}", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    save_png(fig, path, dpi=110)
