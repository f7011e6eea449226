"""What ``rrtqx-verify tune`` hands back: the TOML of the chosen constants, a tuned scenario file, the
Pareto table and its figure."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from rrtqx.io import atomic_write_text, save_png
from rrtqx.scenario import list_presets

__all__ = ["dump_toml", "pareto_table", "plot_pareto", "scenario_snippet", "tuned_scenario_text", "write_tuned_scenario"]


def _tables(constants: dict[str, Any], learner: str) -> dict[str, dict[str, Any]]:
    lk = ["alpha_c", "alpha_a", "alpha_d", "bellman_window", "time_basis"]
    if learner == "consistent":
        lk.append("probe_scale")
    learning = {k: constants[k] for k in lk if constants.get(k) not in (None, "")}
    learning["learner"] = learner
    trigger = {k: constants[k] for k in ("beta", "L", "L1", "dwell")}
    return {"learning": learning, "trigger": trigger}


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def dump_toml(data: dict[str, Any]) -> str:
    """TOML text of a scenario-shaped dict (top-level keys, then one level of tables)."""
    lines = [f"{k} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{name}]"] + [f"{k} = {_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


#: What of the model the chosen constants rest on (the JSON's ``model_knowledge``, the TOML's header).
MODEL_KNOWLEDGE = ("chosen by rrtqx-verify tune with model knowledge: every constant was scored by simulating the "
                   "model (A, B, F); L is a multiple of the true gain bound max ||R^-1 B'P(t)|| (Fact 1); beta, L1, "
                   "alpha_d and alpha_a are fractions of the bounds (42)-(43) (M, R and gamma only)")


def _header(text: str = MODEL_KNOWLEDGE) -> str:
    """``text`` as comment lines of at most 99 characters, filled greedily (a longer word alone on its line)."""
    words, lines, cur = text.split(), [], "#"
    for w_ in words:
        if cur != "#" and len(cur) + len(w_) > 98:
            lines.append(cur)
            cur = "#"
        cur += " " + w_
    return "\n".join(lines + [cur]) + "\n"


def scenario_snippet(constants: dict[str, Any], learner: str) -> str:
    """The ``[learning]`` and ``[trigger]`` keys of the chosen constants, to paste into a scenario (with a
    comment saying they were chosen with model knowledge)."""
    return _header() + dump_toml(_tables(constants, learner)).lstrip("\n")


def tuned_scenario_text(spec: str, constants: dict[str, Any], learner: str) -> str:
    """The scenario ``spec`` (a preset or a TOML path) with the chosen constants merged into its tables."""
    raw = (resources.files("rrtqx.presets").joinpath(f"{spec}.toml").read_bytes() if spec in list_presets()
           else Path(spec).read_bytes())
    data = tomllib.loads(raw.decode("utf-8"))
    for name, table in _tables(constants, learner).items():
        data.setdefault(name, {}).update(table)
    if "name" in data:
        data["name"] = f"{data['name']}-tuned"
    return _header() + dump_toml(data)


def write_tuned_scenario(path: str, spec: str, constants: dict[str, Any], learner: str) -> None:
    """Write :func:`tuned_scenario_text` atomically.

    Parameters
    ----------
    path : str
        The TOML file to write.
    spec : str
        The scenario (a preset or a TOML path).
    constants : dict
        The chosen constants.
    learner : str
        The learner they are for.
    """
    atomic_write_text(path, tuned_scenario_text(spec, constants, learner))


def _f(v, spec: str = ".4g") -> str:
    return "-" if v is None else format(v, spec)


def pareto_table(out: dict[str, Any]) -> str:
    """The Pareto front (and the defaults) as a Markdown table."""
    rows = ["| candidate | converged | events / horizon | min inter-event [s] | time to converge [s] | "
            "cost / saddle value | gain error | beta | L | L1 | alpha_a | alpha_d | dwell |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    by = {c["index"]: c for c in out["candidates"]}
    by[-1] = out["defaults"]
    show = [by[i] for i in out["pareto_front"]]
    if out["defaults"] not in show:
        show.append(out["defaults"])
    for c in sorted(show, key=lambda c: c["score"]["events_per_horizon"]):  # the front and the defaults: all scored
        s, k = c["score"], c["constants"]
        name = "defaults" if c["index"] == -1 else str(c["index"])
        if out.get("chosen") and c["index"] == out["chosen"]["index"]:
            name += " (chosen)"
        rows.append(f"| {name} | {s['converged']}/{s['seeds']} | {_f(s.get('events_per_horizon'))} | "
                    f"{_f(s.get('min_inter_event_time'))} | {_f(s.get('time_to_converge'))} | "
                    f"{_f(s.get('cost_ratio'))} | {_f(s.get('gain_error'), '.3g')} | {k['beta']:.4g} | {k['L']:.4g} | "
                    f"{k['L1']:.4g} | {k['alpha_a']:.4g} | {k['alpha_d']:.4g} | {k['dwell']:.4g} |")
    return "\n".join(rows) + "\n"


def plot_pareto(out: dict[str, Any], path: str) -> None:
    """Events per horizon against cost / saddle value (left) and against gain error (right), every
    simulated candidate, the front joined, the defaults and the chosen point marked (PNG, atomic)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
    sim = [c for c in out["candidates"] if c["score"] is not None]
    for feas, style in ((False, dict(c="0.7", marker="x", label="did not converge at every seed")),
                        (True, dict(c="tab:blue", marker="o", label="converged at every search seed"))):
        pts = [c["score"] for c in sim if c["feasible"] is feas]
        ax[0].scatter([s["events_per_horizon"] for s in pts if s["cost_ratio"] is not None],
                      [s["cost_ratio"] for s in pts if s["cost_ratio"] is not None], s=18, **style)
        ax[1].scatter([s["events_per_horizon"] for s in pts if s["gain_error"] is not None],
                      [s["gain_error"] for s in pts if s["gain_error"] is not None], s=18, **style)
    by = {c["index"]: c for c in out["candidates"]}
    by[-1] = out["defaults"]
    front = sorted((by[i]["score"] for i in out["pareto_front"]), key=lambda s: s["events_per_horizon"])
    if front:
        ax[0].plot([s["events_per_horizon"] for s in front], [s["cost_ratio"] for s in front], "-", c="tab:blue",
                   lw=0.8, label="Pareto front (events, time, cost)")
    marks = [("defaults", out["defaults"]["score"], "s", "tab:red")]
    if out.get("chosen"):
        marks.append(("chosen", out["chosen"]["search_score"], "*", "tab:green"))
    for name, s, mk, col in marks:
        if s is None:
            continue
        if s["cost_ratio"] is not None:
            ax[0].scatter([s["events_per_horizon"]], [s["cost_ratio"]], marker=mk, s=120, c=col, label=name, zorder=5)
        if s["gain_error"] is not None:
            ax[1].scatter([s["events_per_horizon"]], [s["gain_error"]], marker=mk, s=120, c=col, label=name, zorder=5)
    ax[1].axhline(0.10, c="k", ls="--", lw=0.8, label="gain error 0.10")
    ax[0].set_ylabel("cost of the last horizon / saddle value")
    ax[1].set_ylabel("gain error (worst search seed)")
    ax[1].set_yscale("log")
    for a in ax:
        a.set_xscale("log")
        a.set_xlabel("events per horizon (mean over search seeds)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(f"tune {out['scenario']}: {out['learner']} learner, {out['drawn']} candidates")
    fig.tight_layout()
    save_png(fig, path, dpi=90)
