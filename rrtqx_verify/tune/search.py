"""``rrtqx-verify tune``: the learner's design constants chosen by simulation, inside the conditions.

The search (Optuna's TPE sampler, seeded; candidates asked in batches and told in order, so a seed
gives the same candidates on every executor) draws constants from
:class:`~rrtqx_verify.tune.space.SearchSpace`, checks them with
:func:`~rrtqx_verify.truth.conditions.check_conditions` (a candidate that fails a condition is never
simulated), and scores each on ``seeds`` seeds of the scenario's game through
:func:`rrtqx_verify.checks.learn.learn_summary`, the code path of ``rrtqx-verify learn`` (the compiled closed
loop; candidates x seeds spread over the executor):

* convergence share: the seeds whose ``learn`` verdict is "converged" (gain error <= 0.10,
  integrated <= 0.05, disturbance gain error <= 0.20 in the last horizon);
* gain error after the run's horizons (the worst seed);
* events per horizon (every horizon of the run, learning included; mean over seeds);
* the least inter-event time (over seeds and horizons);
* the cost ratio: the last horizon's cost over the saddle-point policy's cost from the same state under
  the same disturbance (mean over seeds; in the online protocol the last horizon does not start at x0,
  so the saddle value at x0 is no reference). Both costs carry the ``- gamma^2 int |d|^2`` term of (3),
  so the ratio is given only where the saddle-point policy's cost is positive;
* time to converge: the learning time (seconds since the run began, horizons included) at which the
  control actor's gain error first falls within 0.10, checked 20 times a horizon (the worst seed).

A candidate is *feasible* when every condition holds and it converged at every search seed. The
Pareto front is the set of feasible candidates that no other feasible one beats in events per
horizon, time to converge and cost ratio at once (the scenario's own constants are scored too, as
the reference). The chosen point is the feasible candidate best in ``objective`` (ties: the other
two), re-measured on ``held_out`` seeds the search never saw (``seed + 10000 + i``) beside the
defaults on the same seeds. The verdict holds when the chosen point converges at >= ``min_share``
of the held-out seeds and beats the defaults there in ``objective``.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.experiments.executors import map_tasks
from rrtqx.scenario import Scenario
from rrtqx_verify.truth.conditions import check_conditions, condition_truth
from rrtqx_verify.tune.space import SearchSpace, scenario_constants, with_constants

__all__ = ["HELD_OUT_OFFSET", "OBJECTIVES", "pareto_front", "score_candidate", "summary_line", "tune"]

OBJECTIVES = ("events", "time", "cost")
#: held-out seed i is ``seed + HELD_OUT_OFFSET + i``; search seed i is ``seed + i``
HELD_OUT_OFFSET = 10_000
#: the value told to the optimiser for a candidate that has no number (never simulated, diverged)
_PENALTY = 1e12


def _violation(row: dict[str, Any]) -> float:
    """How far one seed's run is from converged: 0 converged; 1 plus the largest relative excess of a
    threshold (capped at 100) otherwise; 100 for a run without a gain (diverged). The optimiser is told
    the sum over seeds, so it can move toward convergence."""
    if row["converged"]:
        return 0.0
    if row["gain_error"] is None:
        return 100.0
    ex = [(row[k] or 0.0) / lim - 1.0 for k, lim in (("gain_error", 0.10), ("gain_error_integrated", 0.05),
                                                     ("disturbance_gain_error", 0.20))]
    return 1.0 + min(100.0, max(0.0, *ex))


def _score_seed(task: tuple) -> dict[str, Any]:
    """One simulation: ``learn`` on the candidate scenario at one seed, reduced to the scores."""
    from rrtqx_verify.checks.learn import learn_summary

    scenario, learner, horizons, protocol, seed = task
    out = learn_summary(scenario, learner=learner, episodes=horizons, seed=seed, protocol=protocol)
    ok = out["status"] == "ok"
    first = out["verdict"].get("time_within_gain_threshold")
    iets = [v for v in out.get("min_inter_event_time_per_episode", []) if v is not None]
    base = out.get("baselines") or {}
    ref = base.get("saddle_point_cost")
    return {"seed": seed, "converged": bool(out["verdict"]["converged"]), "failures": out["verdict"]["failures"],
            "gain_error": out["gain_error"], "gain_error_integrated": out["gain_error_integrated"],
            "disturbance_gain_error": out["disturbance_gain_error"],
            "events_per_horizon": float(np.mean(out["events_per_episode"])), "events_last_horizon": out["events"],
            "min_inter_event_time": min(iets) if iets else None,
            "cost": out["cost"] if ok else None,
            "cost_ratio": out["cost"] / ref if ok and ref is not None and ref > 0 else None,
            "saddle_point_cost": base.get("saddle_point_cost"), "zero_control_cost": base.get("zero_control_cost"),
            "time_to_converge": first}


def _worst(values: list, pick=max):
    vals = [v for v in values if v is not None]
    return pick(vals) if len(vals) == len(values) and vals else None


def score_candidate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """A candidate's scores over its seeds (see the module docstring)."""
    conv = sum(r["converged"] for r in rows)
    costs = [r["cost_ratio"] for r in rows]
    return {"seeds": len(rows), "converged": conv, "convergence_share": conv / len(rows),
            "gain_error": _worst([r["gain_error"] for r in rows]),
            "gain_error_integrated": _worst([r["gain_error_integrated"] for r in rows]),
            "disturbance_gain_error": _worst([r["disturbance_gain_error"] for r in rows]),
            "events_per_horizon": float(np.mean([r["events_per_horizon"] for r in rows])),
            "min_inter_event_time": _worst([r["min_inter_event_time"] for r in rows], min),
            "cost_ratio": float(np.mean(costs)) if all(c is not None for c in costs) else None,
            "saddle_point_cost": _mean([r["saddle_point_cost"] for r in rows]),
            "zero_control_cost": _mean([r["zero_control_cost"] for r in rows]),
            "learner_cost": _mean([r["cost"] for r in rows]),
            "time_to_converge": _worst([r["time_to_converge"] for r in rows]),
            "violation": float(sum(_violation(r) for r in rows)),
            "failures": sorted({f for r in rows for f in r["failures"]})[:5]}


def _mean(values: list) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if len(vals) == len(values) and vals else None


def held_out_seeds(seed: int, n: int) -> list[int]:
    """The n seeds the chosen constants and the defaults are re-measured on: ``seed + HELD_OUT_OFFSET + i``."""
    return [seed + HELD_OUT_OFFSET + i for i in range(n)]


def _objective_value(score: dict[str, Any], objective: str) -> float:
    key = {"events": "events_per_horizon", "time": "time_to_converge", "cost": "cost_ratio"}[objective]
    v = score.get(key)
    return _PENALTY if v is None or not math.isfinite(v) else float(v)


def _sort_key(score: dict[str, Any], objective: str) -> tuple:
    others = [o for o in OBJECTIVES if o != objective]
    return (_objective_value(score, objective), *(_objective_value(score, o) for o in others))


def pareto_front(candidates: list[dict[str, Any]]) -> list[int]:
    """Indices of the feasible candidates no other feasible one dominates in (events, time, cost)."""
    feas = [i for i, c in enumerate(candidates) if c["feasible"]]
    pts = {i: tuple(_objective_value(candidates[i]["score"], o) for o in OBJECTIVES) for i in feas}

    def dominated(i: int) -> bool:
        a = pts[i]
        return any(all(b[k] <= a[k] for k in range(3)) and any(b[k] < a[k] for k in range(3))
                   for j, b in pts.items() if j != i)

    return [i for i in feas if not dominated(i)]


def _evaluate(candidates: list[dict], scenario: Scenario, learner: str, seeds: list[int], horizons: int,
              protocol: str, pool: dict[str, Any], keep_rows: bool = False) -> None:
    """Simulate, on every seed and in one map over the executor, every candidate that holds its
    conditions, and the defaults (index -1: the reference, simulated even when they fail one);
    ``pool`` holds :func:`~rrtqx.experiments.executors.map_tasks`' executor, workers and scheduler;
    ``keep_rows`` keeps each seed's scores under ``score["rows"]``."""
    run = [c for c in candidates if c["conditions_hold"] or c["index"] == -1]
    tasks = [(with_constants(scenario, c["constants"], learner), learner, horizons, protocol, s)
             for c in run for s in seeds]
    rows = map_tasks(_score_seed, tasks, **pool) if tasks else []
    k = len(seeds)
    for j, c in enumerate(run):
        c["score"] = score_candidate(rows[j * k:(j + 1) * k])
        if keep_rows:
            c["score"]["rows"] = rows[j * k:(j + 1) * k]
        c["feasible"] = c["conditions_hold"] and c["score"]["converged"] == k
    for c in candidates:
        c.setdefault("score", None)
        c.setdefault("feasible", False)


def _candidate(index: int, constants: dict, scenario: Scenario, learner: str, truth) -> dict[str, Any]:
    conds = check_conditions(with_constants(scenario, constants, learner), truth=truth)
    failed = [c.id for c in conds if not c.holds]
    return {"index": index, "constants": constants, "conditions_hold": not failed, "conditions_failed": failed,
            "min_condition_margin": min((c.margin for c in conds if c.margin is not None), default=None)}


def _validate(objective: str, candidates: int, seeds: int, held_out: int, horizons: int, batch: int,
              min_share: float, scenario: Scenario) -> None:
    if scenario.game is None or scenario.learning is None or scenario.trigger is None:
        raise ParameterError(f"{scenario.name}: tune needs the [game], [learning] and [trigger] tables")
    if objective not in OBJECTIVES:
        raise ParameterError(f"--objective: expected one of {', '.join(OBJECTIVES)}; found {objective!r}")
    for flag, v in (("--candidates", candidates), ("--seeds", seeds), ("--held-out", held_out), ("--horizons", horizons),
                    ("--batch", batch)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ParameterError(f"{flag}: expected a positive integer; found {v!r}")
    if not 0.0 < min_share <= 1.0:
        raise ParameterError(f"--min-share: expected a fraction in (0, 1]; found {min_share}")


def tune(scenario: Scenario, learner: str = "consistent", objective: str = "events", candidates: int = 48,
         seeds: int = 3, held_out: int = 20, horizons: int = 4, protocol: str = "episodes", seed: int = 0,
         executor: str = "process", workers: int = 2, batch: int = 16, min_share: float = 0.95,
         progress: bool = False, scheduler: str | None = None) -> dict[str, Any]:
    """Search the learner's constants (see the module docstring); returns the JSON-ready result.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[game]``, ``[learning]``, ``[trigger]``.
    learner : {"consistent", "paper"}
    objective : {"events", "time", "cost"}
        What the chosen point minimises among the feasible candidates.
    candidates : int
        Candidates the optimiser draws.
    seeds, held_out : int
        Seeds per candidate in the search; held-out seeds of the re-measurement.
    horizons : int
        Horizons per simulation (``learn --episodes``).
    protocol : {"episodes", "online"}
    seed : int
        Seed of the optimiser and of the search seeds.
    executor, workers
        See :func:`rrtqx.experiments.executors.map_tasks`.
    batch : int
        Candidates asked of the optimiser at a time (one executor map each).
    min_share : float
        Held-out convergence share the verdict asks for.
    progress : bool
        One line per batch on stderr.
    scheduler : str, optional
        Address of a running Dask scheduler (with ``executor="dask"``; default a fresh LocalCluster per
        batch).
    """
    import optuna

    _validate(objective, candidates, seeds, held_out, horizons, batch, min_share, scenario)
    pool = {"executor": executor, "workers": workers, "scheduler": scheduler}
    t0 = time.perf_counter()
    truth = condition_truth(scenario)
    space = SearchSpace(scenario, truth, learner)
    search_seeds = [seed + i for i in range(seeds)]
    defaults = _candidate(-1, scenario_constants(scenario, learner), scenario, learner, truth)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True,
                                         n_startup_trials=min(batch, candidates))
    study = optuna.create_study(direction="minimize", sampler=sampler)
    cands: list[dict[str, Any]] = []
    while len(cands) < candidates:
        asked = [study.ask() for _ in range(min(batch, candidates - len(cands)))]
        new = [_candidate(len(cands) + j, space.sample(tr), scenario, learner, truth) for j, tr in enumerate(asked)]
        # the defaults (the reference, simulated even outside the conditions) ride with the first batch
        first = [] if cands else [defaults]
        _evaluate(first + new, scenario, learner, search_seeds, horizons, protocol, pool)
        for tr, c in zip(asked, new):
            tr.set_constraint("conditions_failed", float(len(c["conditions_failed"])))
            tr.set_constraint("not_converged", c["score"]["violation"] if c["score"] else 100.0 * seeds)
            study.tell(tr, _objective_value(c["score"], objective) if c["score"] else _PENALTY)
        cands.extend(new)
        if progress:
            sys.stderr.write(f"tune: {len(cands)}/{candidates} candidates, {sum(c['feasible'] for c in cands)} feasible "
                             f"({time.perf_counter() - t0:.0f} s)\n")
    t_search = time.perf_counter() - t0
    return _conclude(scenario, learner, objective, cands, defaults, search_seeds, held_out, horizons, protocol,
                     seed, pool, min_share, t0, t_search, progress)


def _conclude(scenario, learner, objective, cands, defaults, search_seeds, held_out, horizons, protocol, seed,
              pool, min_share, t0, t_search, progress=False) -> dict[str, Any]:
    """Pareto front, chosen point, held-out re-measurement, verdict."""
    from rrtqx_verify.tune.output import MODEL_KNOWLEDGE, scenario_snippet

    ranked = cands + ([defaults] if defaults["feasible"] else [])
    front = pareto_front(ranked)
    feas = [c for c in ranked if c["feasible"]]
    out: dict[str, Any] = {
        "scenario": scenario.name, "learner": learner, "objective": objective, "protocol": protocol,
        "horizons": horizons, "seed": seed, "search_seeds": search_seeds, "drawn": len(cands),
        "conditions_failed": sum(not c["conditions_hold"] for c in cands),
        "feasible": sum(c["feasible"] for c in cands), "defaults_feasible": bool(defaults["feasible"]),
        "defaults": defaults, "candidates": cands, "pareto_front": [ranked[i]["index"] for i in front],
        "model_knowledge": MODEL_KNOWLEDGE}
    held = held_out_seeds(seed, held_out)
    out["held_out_seeds"] = held
    dref = dict(defaults, score=None)
    best = min(feas, key=lambda c: _sort_key(c["score"], objective)) if feas else None
    chosen = dict(best, score=None) if best else None
    if progress:
        sys.stderr.write(f"tune: re-measuring {'the chosen constants and ' if chosen else ''}the defaults on "
                         f"{len(held)} held-out seeds ({len(held) * (2 if chosen else 1)} runs)\n")
    _evaluate([dref] + ([chosen] if chosen else []), scenario, learner, held, horizons, protocol, pool, keep_rows=True)
    out["defaults_held_out"] = dref["score"]
    if not feas:
        out["chosen"] = None
        out["best_reached"] = _best_reached(cands)
        out["verdict"] = {"holds": False, "failures": [_nothing_line(learner, out["best_reached"], len(search_seeds),
                                                                     cands)]}
    else:
        out["chosen"] = {"index": best["index"], "constants": best["constants"], "search_score": best["score"],
                         "held_out": chosen["score"], "toml": scenario_snippet(best["constants"], learner),
                         "zero_does_as_well": _zero_as_well(chosen["score"])}
        out["verdict"] = _verdict(out["chosen"]["held_out"], dref["score"], objective, min_share)
    out["timing"] = {"search_s": t_search, "total_s": time.perf_counter() - t0}
    return out


def _zero_as_well(score: dict) -> bool:
    """Zero control's cost within 1 % of the learner's (or below it) on the same seeds and disturbance."""
    z, c = score.get("zero_control_cost"), score.get("learner_cost")
    return z is not None and c is not None and z <= 1.01 * c


def _best_reached(cands: list[dict]) -> dict[str, Any] | None:
    scored = [c for c in cands if c["score"] and c["score"]["gain_error"] is not None]
    if not scored:
        return None
    b = min(scored, key=lambda c: (-c["score"]["converged"], c["score"]["violation"], c["score"]["gain_error"]))
    return {"index": b["index"], "constants": b["constants"], "score": b["score"]}


def _nothing_line(learner: str, best: dict | None, k: int, cands: list[dict]) -> str:
    if all(not c["conditions_hold"] for c in cands):
        counts: dict[str, int] = {}
        for c in cands:
            for cid in c["conditions_failed"]:
                counts[cid] = counts.get(cid, 0) + 1
        worst = ", ".join(f"{cid} in {n}" for cid, n in sorted(counts.items(), key=lambda kv: -kv[1]))
        return (f"no constants inside the conditions: every one of the {len(cands)} candidates fails a condition of "
                f"gains ({worst}), so nothing was simulated")
    if best is None:
        return (f"the {learner} learner converged at no candidate, and no candidate produced a gain to compare "
                f"(every run diverged)")
    s = best["score"]
    why = f": {s['failures'][0]}" if s["failures"] else ""
    return (f"the {learner} learner converged at every one of the {k} search seeds for no candidate; the best "
            f"reached gain error {s['gain_error']:.3g} (integrated {s['gain_error_integrated']:.3g}), converged at "
            f"{s['converged']}/{s['seeds']} seeds (candidate {best['index']}{why})")


def _verdict(held: dict, dflt: dict, objective: str, min_share: float) -> dict[str, Any]:
    fails = []
    if held["convergence_share"] < min_share:
        fails.append(f"the chosen constants converged at {held['converged']}/{held['seeds']} held-out seeds "
                     f"(< {min_share:.0%}): {'; '.join(held['failures'][:2])}")
    a, b = _objective_value(held, objective), _objective_value(dflt, objective)
    better = a < b or (dflt["convergence_share"] < min_share <= held["convergence_share"])
    if not better:
        fails.append(f"the chosen constants do not beat the defaults in {objective} on the held-out seeds "
                     f"({a:.4g} against {b:.4g})")
    ratio = a / b if b not in (0.0, _PENALTY) and a != _PENALTY else None
    return {"holds": not fails, "failures": fails, "objective_chosen": None if a == _PENALTY else a,
            "objective_defaults": None if b == _PENALTY else b, "objective_ratio_to_defaults": ratio,
            "min_share": min_share}


def summary_line(out: dict[str, Any]) -> str:
    """One line: what the search chose and whether it holds on the held-out seeds."""
    head = f"tune {out['scenario']} ({out['learner']} learner, objective {out['objective']}, {out['drawn']} candidates)"
    if not out["verdict"]["holds"]:
        return head + ": " + "; ".join(out["verdict"]["failures"])
    h, d = out["chosen"]["held_out"], out["defaults_held_out"]
    return (f"{head}: converged at {h['converged']}/{h['seeds']} held-out seeds, {h['events_per_horizon']:.4g} events "
            f"per horizon (defaults {d['events_per_horizon']:.4g}), gain error {h['gain_error']:.3g}, cost / saddle "
            f"value {_fmt(h['cost_ratio'])} (defaults {_fmt(d['cost_ratio'])})")


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.4g}"
