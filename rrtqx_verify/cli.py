"""The ``rrtqx-verify`` command: the model-based checks and the verification report.

Exit codes: 0 everything checked holds, 1 a finding (for ``gamma`` and ``riccati``: the
scenario's gamma admits no saddle point on [0, T]; for ``report``: a check failed), 2 bad input
or usage (one line on stderr naming the field).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from rrtqx import __version__
from rrtqx._cli import (
    EXIT_FINDING,
    EXIT_OK,
    OneLineParser,
    count,
    finish,
    natural,
    nonnegative,
    positive,
    print_json,
    progress_bar,
    run_main,
    seed,
    share,
)
from rrtqx.scenario import list_presets, load_scenario
from rrtqx_verify.report.registry import SECTIONS

__all__ = ["main", "build_parser"]


#: ``learn``'s default number of horizons per protocol: one episode (it learns from x0 and is then
#: measured on its own last horizon), four online horizons (the first carries the learning transient, so
#: its applied gain is not yet the saddle point's; measured with the consistent learner, seed 0: with one
#: online horizon the applied gain's error was 0.128 on rover-di-game and 0.278 on paper-vi-b-game, exit 1,
#: while the gain at the horizon's end was already within 4e-5; with four, 3.9e-5 and 2.4e-5, exit 0).
DEFAULT_HORIZONS = {"episodes": 1, "online": 4}


def _fmt_matrix(M) -> str:
    A = np.atleast_2d(np.asarray(M, dtype=float))
    return "\n".join("    [" + ", ".join(f"{v: .6g}" for v in row) + "]" for row in A)


def _cmd_riccati(args: argparse.Namespace) -> int:
    from rrtqx_verify.truth.summary import riccati_summary

    sc = load_scenario(args.scenario)
    out = riccati_summary(sc, backend=args.backend)
    if args.json:
        print_json(out)
    else:
        w = sys.stdout.write
        w(f"game Riccati ODE (11) of {sc.name} on [0, {out['horizon']:g}], gamma = {out['gamma']:g}\n")
        if out["escape_time"] is not None:
            w(f"  NO SADDLE POINT: {out['note']}\n")
        else:
            w(f"  P(0) =\n{_fmt_matrix(out['P0'])}\n")
            w(f"  K(0) = R^-1 B' P(0) =\n{_fmt_matrix(out['K0'])}\n")
            w(f"  L(0) = gamma^-2 F' P(0) =\n{_fmt_matrix(out['L0'])}\n")
            if out["value"] is not None:
                w(f"  saddle value 1/2 x0' P(0) x0 = {out['value']:.10g}\n")
            w(f"  casadi vs scipy: max relative difference {out['max_rel_diff']:.3g}\n")
    return EXIT_OK if out["escape_time"] is None else EXIT_FINDING


def _cmd_gamma(args: argparse.Namespace) -> int:
    from rrtqx_verify.truth.summary import gamma_summary

    sc = load_scenario(args.scenario)
    out = gamma_summary(sc)
    if args.json:
        print_json(out)
    else:
        w = sys.stdout.write
        w(f"gamma bounds of {sc.name}\n")
        w(f"  gamma (scenario)                 {out['gamma']:.10g}\n")
        w(f"  gamma* (SDP, bounded real lemma) {out['gamma_star']:.10g}\n")
        w(f"  gamma* (Hamiltonian bisection)   {out['gamma_star_hamiltonian']:.10g}\n")
        w(f"  gamma* certificate (achieved)    {out['gamma_star_certificate']:.10g}\n")
        w(f"  gamma_T on [0, {out['horizon']:g}]            {out['gamma_T']:.10g}\n")
        w(f"  {out['verdict']}\n")
    return EXIT_OK if out["saddle_point_exists"] else EXIT_FINDING


def _cmd_learn(args: argparse.Namespace) -> int:
    from rrtqx.errors import ParameterError
    from rrtqx_verify.checks.learn import Thresholds, learn_summary, verdict_line

    if args.episodes is None:
        args.episodes = DEFAULT_HORIZONS[args.protocol]
    if args.episodes < 1:
        raise ParameterError(f"--episodes: expected a positive integer; found {args.episodes}")
    for flag, v in (("--dwell", args.dwell), ("--max-gain-error", args.max_gain_error),
                    ("--max-integrated-error", args.max_integrated_error),
                    ("--max-disturbance-error", args.max_disturbance_error)):
        if v is not None and not (np.isfinite(v) and v >= 0):
            raise ParameterError(f"{flag}: expected a non-negative number; found {v}")
    sc = load_scenario(args.scenario)
    if sc.game is None or sc.learning is None or sc.trigger is None:
        raise ParameterError(f"{args.scenario}: learn needs the [game], [learning] and [trigger] tables")
    th = Thresholds(args.max_gain_error, args.max_integrated_error, args.max_disturbance_error)
    opts = {} if args.dwell is None else {"dwell": args.dwell}
    with progress_bar(args.episodes, "horizon", f"learn {sc.name}", enabled=not args.json) as bar:
        out = learn_summary(sc, learner=args.learner, episodes=args.episodes, seed=args.seed, plot=args.plot,
                            protocol=args.protocol, thresholds=th, progress=bar.update, **opts)
    return finish(out, out["verdict"]["converged"], verdict_line(out), args.json, lambda o: _print_learn(o, sc.name))


def _print_learn(out: dict, name: str) -> None:
    w = sys.stdout.write
    fmt = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
    w(f"{out['learner']} learner on {name}, {out['protocol']}, {out['episodes']} horizon(s)\n")
    w(f"  events {out['events']}, inter-event time min {fmt(out['min_inter_event_time'])}, "
      f"mean {fmt(out['mean_inter_event_time'])}; threshold (41) <= 0 at {out['threshold_nonpositive_samples']} "
      f"of {out['samples_per_episode']} samples\n")
    if "paper" in out:
        pp = out["paper"]
        w(f"  paper (Figure 2): events {pp['events']}, min {pp['min_inter_event_time']} s, "
          f"mean {pp['mean_inter_event_time']} s\n")
    w(f"  cost {fmt(out['cost'])} (saddle value {fmt(out['saddle_value'])})\n")
    if out.get("baselines"):
        b = out["baselines"]
        w(f"  on the same disturbance: saddle-point policy {fmt(b['saddle_point_cost'])}, zero control "
          f"{fmt(b['zero_control_cost'])}\n")
    if "critic" in out:
        c = out["critic"]
        w(f"  critic {'solved' if c['solved'] else 'NOT solved: ' + str(c['reason'])}; replay buffer {c['rows']} "
          f"windows, residual {fmt(c['residual'])}\n")
        for g, d in c["groups"].items():
            w(f"    {g}: rank {d['rank']}/{d['columns']}, condition {fmt(d['condition'])}, smallest scaled "
              f"singular value {fmt(d['min_scaled_sv'])}, identifiable {'yes' if d['identifiable'] else 'NO: ' + d['reason']}\n")
        w(f"  probe: {out['excitation']['reason']}\n")
    if out.get("note"):
        w(f"  note: {out['note']}\n")
    if out["gain_error"] is not None:
        w(f"  gain error of the control actor as applied over the last horizon {fmt(out['gain_error'])} (integrated "
          f"{fmt(out['gain_error_integrated'])}); critic gain error "
          f"{fmt(out['critic_gain_error'])}; disturbance gain error {fmt(out['disturbance_gain_error'])}\n")
        w(f"  projection floor {fmt(out['projection_floor'])}\n")
    if out.get("end_of_horizon_gain_error") is not None:
        w("  gain error of the actor's gain at the end of each horizon " + ", ".join(fmt(v) for v in out["end_of_horizon_gain_error"]) + "\n")


def _cmd_gains(args: argparse.Namespace) -> int:
    import dataclasses
    import tomllib

    from rrtqx_verify.truth.conditions import (
        check_conditions,
        suggest_constants,
        suggestion_toml,
    )

    from rrtqx.errors import ParameterError
    from rrtqx.scenario import LearningSpec, TriggerSpec

    if args.free_beta and not args.suggest:
        raise ParameterError("--free-beta: only with --suggest (it lets the suggestion choose beta)")
    sc = load_scenario(args.scenario)
    if not args.suggest and (sc.learning is None or sc.trigger is None):
        raise ParameterError(f"{args.scenario}: gains checks the constants of the [learning] and [trigger] tables, "
                             "which it lacks; add them, or run with --suggest")
    out: dict = {"scenario": sc.name, "eta": args.eta, "alpha_d_reading": args.alpha_d_reading}
    target = sc
    if args.suggest:
        sug = suggest_constants(sc, eta=args.eta, beta_fixed=not args.free_beta)
        snippet = suggestion_toml(sug)
        out["suggested"] = sug
        out["toml"] = snippet
        new = tomllib.loads(snippet)
        lr = dataclasses.replace(sc.learning, **new["learning"]) if sc.learning else LearningSpec(**new["learning"])
        tr = dataclasses.replace(sc.trigger, **new["trigger"]) if sc.trigger else TriggerSpec(**new["trigger"])
        target = dataclasses.replace(sc, learning=lr, trigger=tr)
    conds = check_conditions(target, eta=args.eta, alpha_d_reading=args.alpha_d_reading)
    out["conditions"] = [c.as_dict() for c in conds]
    out["all_hold"] = all(c.holds for c in conds)
    if args.json:
        print_json(out)
    else:
        w = sys.stdout.write
        w(f"conditions of Theorems 2-3 for {sc.name}{' (suggested constants)' if args.suggest else ''}\n")
        for c in conds:
            lhs = "-" if c.lhs is None else f"{c.lhs:.6g}"
            rhs = "-" if c.rhs is None else f"{c.rhs:.6g}"
            mg = "-" if c.margin is None else f"{c.margin:+.3g}"
            w(f"  {'holds ' if c.holds else 'FAILS '} {c.id:16s} {c.reference:16s} {lhs:>12s} {c.relation:2s} {rhs:<12s} "
              f"margin {mg:>8s}  {c.claim}\n")
        if args.suggest:
            w("\n# paste into the scenario:\n" + out["toml"])
    return EXIT_OK if out["all_hold"] else EXIT_FINDING


def _cmd_proofs(args: argparse.Namespace) -> int:
    from proofs_checks.registry import REGISTRY, run_all

    if args.scenario is not None:
        load_scenario(args.scenario)
    results, timing = run_all(args.scenario, seed=args.seed)
    out = {"checks": [r.as_dict() for r in results], "registered": [e.id for e in REGISTRY],
           "summary": {v: sum(r.verdict == v for r in results) for v in ("PASS", "WARN", "FAIL")},
           "timing": timing}
    if args.json:
        print_json(out)
    else:
        for r in results:
            sys.stdout.write(f"{r.verdict:5s} {r.kind:8s} {r.id:30s} {r.reference:28s} {r.evidence}\n")
        sys.stdout.write(f"{out['summary']}\n")
    return EXIT_OK if out["summary"]["FAIL"] == 0 else EXIT_FINDING


def _cmd_navigate(args: argparse.Namespace) -> int:
    from rrtqx.errors import ParameterError
    from rrtqx_verify.checks.navigation import (
        CONTROLLERS,
        plot_navigation_check,
        run_navigation_check,
    )

    if args.trials < 1:
        raise ParameterError(f"--trials: expected a positive integer; found {args.trials}")
    sc = load_scenario(args.scenario)
    if sc.navigation is None or sc.learning is None or sc.trigger is None:
        raise ParameterError(f"{args.scenario}: navigate needs the [navigation], [learning] and [trigger] tables")
    if args.learner is not None:
        import dataclasses

        sc = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, learner=args.learner))
    if args.dynamic is not None:
        from rrtqx.experiments.montecarlo import with_dynamic

        sc = with_dynamic(sc, args.dynamic)
    ctl = CONTROLLERS if args.controller == "all" else (args.controller,)
    if args.trial is not None and args.trials != 1:
        raise ParameterError("--trial: flies one trial alone; leave --trials out")
    with progress_bar(args.trials * len(ctl), "navigation", f"navigate {sc.name}", enabled=not args.json) as bar:
        res = run_navigation_check(sc, ctl, args.trials, args.seed, executor=args.executor, workers=args.workers,
                                   trial=args.trial, progress=bar.update)
    if args.plot:
        plot_navigation_check(res, args.plot)
    v = res["verdict"]
    line = (f"navigate {sc.name} ({args.trials} trial(s){'' if args.trial is None else f', trial {args.trial}'}): " +
            ("the learner's navigation holds its targets" if v["holds"] else "; ".join(v["failures"])))
    return finish(res, v["holds"], line, args.json, lambda r: _print_navigate(r, ctl))


def _print_navigate(res: dict, ctl) -> None:
    w = sys.stdout.write
    fmt = lambda x: "-" if x is None else (f"{x:.4g}" if isinstance(x, float) else str(x))  # noqa: E731
    w(f"{'controller':10s} {'reached':>8s} {'coll.-free':>10s} {'min clear.':>10s} {'time to goal':>12s} "
      f"{'game cost':>11s} {'|u|^2 dt':>10s} {'feed-fwd':>10s}\n")
    for c in ctl:
        t = res[c]["totals"]
        w(f"{c:10s} {t['reached_goal']:>4d}/{t['trials']:<3d} {t['collision_free']:>6d}/{t['trials']:<3d} "
          f"{fmt(t['min_clearance']):>10s} {fmt(t['mean_time_to_goal']):>12s} {fmt(t['total_cost']):>11s} "
          f"{fmt(t['input_energy']):>10s} {fmt(t['feedforward_energy']):>10s}\n")
    if "learner" in res:
        g = res["learner"]["gain_error_by_bvp"]
        w(f"learner gain error: median {fmt(g['median_from_bvp'])} from BVP {g['from_bvp']} on\n")
    if "cost_ratio_learner_to_oracle" in res:
        w(f"learner's total cost / oracle's: {res['cost_ratio_learner_to_oracle']:.4g}\n")
    if res.get("zero_does_as_well"):
        w("ZERO CONTROL DOES AS WELL AS THE LEARNER on these worlds\n")


def _cmd_tune(args: argparse.Namespace) -> int:
    from rrtqx.errors import ParameterError
    from rrtqx_verify.tune.output import plot_pareto, write_tuned_scenario
    from rrtqx_verify.tune.search import summary_line, tune

    if args.workers < 1:
        raise ParameterError(f"--workers: expected a positive integer; found {args.workers}")
    sc = load_scenario(args.scenario)
    out = tune(sc, learner=args.learner, objective=args.objective, candidates=args.candidates, seeds=args.seeds,
               held_out=args.held_out, horizons=args.horizons, protocol=args.protocol, seed=args.seed,
               executor=args.executor, workers=args.workers, batch=args.batch, min_share=args.min_share,
               progress=not args.json, scheduler=args.scheduler)
    if args.plot:
        plot_pareto(out, args.plot)
    if args.out_toml and out["chosen"] is not None:
        write_tuned_scenario(args.out_toml, args.scenario, out["chosen"]["constants"], args.learner)
    return finish(out, out["verdict"]["holds"], summary_line(out), args.json, _print_tune)


def _print_tune(out: dict) -> None:
    from rrtqx_verify.tune.output import pareto_table

    w = sys.stdout.write
    fmt = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
    w(f"tune {out['scenario']}: {out['learner']} learner, objective {out['objective']}, {out['drawn']} candidates "
      f"drawn: {out['conditions_failed']} failed a condition, {out['feasible']} feasible (inside the conditions and "
      f"converged at all {len(out['search_seeds'])} search seeds); the scenario's defaults "
      f"{'feasible' if out['defaults_feasible'] else 'not feasible'}; {out['horizons']} horizons per run "
      f"({out['protocol']})\n\nPareto front:\n")
    w(pareto_table(out))
    if out["chosen"] is None:
        b = out.get("best_reached")
        if b is not None:
            w(f"\nbest reached (candidate {b['index']}): gain error {fmt(b['score']['gain_error'])}, failures: "
              f"{'; '.join(b['score']['failures'][:3])}\n")
        return
    h, d = out["chosen"]["held_out"], out["defaults_held_out"]
    w(f"\non {h['seeds']} held-out seeds (never seen by the search):\n")
    w(f"  {'':10s} {'converged':>9s} {'events/hor.':>11s} {'min iet':>8s} {'gain err.':>9s} {'integrated':>10s} "
      f"{'cost':>9s} {'saddle pol.':>11s} {'zero ctrl':>9s}\n")
    for name, s in (("chosen", h), ("defaults", d)):
        w(f"  {name:10s} {s['converged']:>4d}/{s['seeds']:<4d} {fmt(s['events_per_horizon']):>11s} "
          f"{fmt(s['min_inter_event_time']):>8s} {fmt(s['gain_error']):>9s} {fmt(s['gain_error_integrated']):>10s} "
          f"{fmt(s['learner_cost']):>9s} {fmt(s['saddle_point_cost']):>11s} {fmt(s['zero_control_cost']):>9s}\n")
    if out["chosen"].get("zero_does_as_well"):
        w("  ZERO CONTROL DOES AS WELL: its cost is within 1 % of the learner's on these seeds\n")
    w("\n# paste into the scenario (accepted by rrtqx-verify gains and learn):\n" + out["chosen"]["toml"])


def _cmd_certify(args: argparse.Namespace) -> int:
    from rrtqx.errors import ParameterError
    from rrtqx_verify.certify.learned import certify_learned

    if args.episodes < 1:
        raise ParameterError(f"--episodes: expected a positive integer; found {args.episodes}")
    if args.seed < 0:
        raise ParameterError(f"--seed: expected a non-negative integer; found {args.seed}")
    out = certify_learned(load_scenario(args.scenario), learner=args.learner, episodes=args.episodes, seed=args.seed,
                          samples=args.samples)
    v = out["verdict"]
    line = (f"certify {out['scenario']}: " + (f"the learned gain certifies gamma = {out['gamma']:g}, and its worst case "
                                              "holds in simulation" if v["holds"] else "; ".join(v["failures"])))
    return finish(out, v["holds"], line, args.json, _print_certify)


def _print_certify(out: dict) -> None:
    w = sys.stdout.write
    fmt = lambda v: "-" if v is None else (f"{v:.6g}" if isinstance(v, float) else str(v))  # noqa: E731
    w(f"attenuation certificates on {out['scenario']} at gamma = {out['gamma']:g} (saddle value "
      f"{fmt(out['saddle_value'])}; {out['learner']} learner, {out['episodes']} horizon(s))\n")
    w(f"  {'policy':13s} {'certified':>9s} {'least gamma':>11s} {'worst cost':>11s} {'simulated':>11s} "
      f"{'max sampled':>11s}\n")
    for name, r in out["policies"].items():
        cert = "yes" if r["certified"] else f"no (t={r['escape_time']:.3g})"
        w(f"  {name:13s} {cert:>9s} {fmt(r['smallest_certified_gamma']):>11s} {fmt(r.get('worst_case_cost')):>11s} "
          f"{fmt(r.get('worst_case_simulated')):>11s} {fmt(r.get('sampled_max_cost')):>11s}\n")


def _cmd_tube(args: argparse.Namespace) -> int:
    from rrtqx.errors import ParameterError
    from rrtqx.sim.disturbance import with_disturbance
    from rrtqx_verify.certify.flown import navigation_tubes, save_tube_figure
    from rrtqx_verify.checks.navigation import _spec
    from rrtqx_verify.truth.adversary import NAME, MaximiserFactory

    if args.samples < 1:
        raise ParameterError(f"--samples: expected a positive integer; found {args.samples}")
    if args.seed < 0:
        raise ParameterError(f"--seed: expected a non-negative integer; found {args.seed}")
    sc = load_scenario(args.scenario)
    adversary = args.disturbance == NAME
    sc = with_disturbance(sc, None if adversary else args.disturbance, args.bound)
    out = navigation_tubes(sc, args.seed, per_family=args.samples, controller=_spec(args.controller),
                           disturbance=MaximiserFactory() if adversary else None, keep=bool(args.plot))
    if args.plot:
        save_tube_figure(out, args.plot)
        out.pop("result"), out.pop("plant")
    out["disturbance"] = NAME if adversary else sc.disturbance.kind
    c, s = out["counts"], out["soundness"]
    holds = s["outside"] == 0 and c["no"] == 0 and c["unknown"] == 0
    if s["outside"]:
        line = (f"tube {sc.name}: TOOLBOX FAILURE: {s['outside']} of {s['trajectories']} simulated trajectories "
                "leave their reach tube")
    else:
        bad = next((v for v in out["bvps"] if v["verdict"] != "yes"), None)
        why = "" if bad is None else (f"; BVP {bad.get('index', -1) + 1} is {bad['verdict']}: " + (
            bad["why"] if "why" in bad else f"tube bound {bad['kinodynamic_bound']:.4g} > allowed {bad['allowed']:.4g}"))
        line = (f"tube {sc.name}: {c['yes']} of {sum(c.values())} BVPs certified inside the augmentation "
                f"(no {c['no']}, unknown {c['unknown']}) under |d| <= {out['bound']:g}{why}; every simulated "
                "trajectory stays in its tube")
    return finish(out, holds, line, args.json, _print_tube)


def _print_tube(out: dict) -> None:
    w = sys.stdout.write
    fmt = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
    n = out["navigation"]
    w(f"reach tubes of {out['scenario']} seed {out['seed']} ({n['controller']}, {out['disturbance']}, "
      f"|d| <= {out['bound']:g}): reached {n['reached_goal']}, collisions {n['collisions']}, "
      f"largest D_rob^kin flown {n['max_kinodynamic_distance']:.4g}\n")
    w(f"  {'BVP':>4s} {'steps':>6s} {'tube bound':>10s} {'flown':>8s} {'allowed':>8s} verdict\n")
    for v in out["bvps"]:
        w(f"  {v.get('index', -1) + 1:>4d} {v.get('steps', 0):>6d} {fmt(v.get('kinodynamic_bound')):>10s} "
          f"{fmt(v.get('flown')):>8s} {fmt(v.get('allowed')):>8s} {v['verdict']}\n")
    s = out["soundness"]
    w(f"  soundness: {s['trajectories']} simulated trajectories, {s['outside']} outside; tightness (bound / largest "
      f"sampled) median {fmt(s['tightness_median'])}, max {fmt(s['tightness_max'])}; the worst disturbance attains "
      f"{fmt(s['worst_attains_min'])} of the bound or more; tube {fmt(out['tube_ms']['median'])} ms per BVP (median)\n")


def _cmd_falsify(args: argparse.Namespace) -> int:
    import math
    from pathlib import Path

    from rrtqx.errors import ParameterError
    from rrtqx_verify.falsify import falsify_navigation
    from rrtqx_verify.falsify.output import plot_robustness, print_falsify, verdict_line

    for flag, v in (("--bound", args.bound), ("--hold", args.hold), ("--deadline", args.deadline)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ParameterError(f"{flag}: expected a positive number; found {v}")
    if args.budget < 1:
        raise ParameterError(f"--budget: expected a positive integer; found {args.budget}")
    if args.seed < 0:
        raise ParameterError(f"--seed: expected a non-negative integer; found {args.seed}")
    for flag, path in (("--out", args.out), ("--plot", args.plot)):
        if path is not None and not Path(path).resolve().parent.is_dir():
            raise ParameterError(f"{flag}: no such directory for {path!r}")
    sc = load_scenario(args.scenario)
    bound = args.bound
    if bound is None:
        bound = sc.disturbance.admissible
        if not bound > 0:
            raise ParameterError(f"--bound: the scenario's admissible set is |d| <= {bound:g}; give a positive bound")
    out_file = args.out or f"falsify-{sc.name}-seed{args.seed}.json"
    bar = None
    if not args.json:
        from tqdm import tqdm

        bar = tqdm(total=args.budget, unit="sim", desc="falsify", file=sys.stderr, leave=False, disable=None)
    try:
        out = falsify_navigation(sc, bound, args.budget, args.seed, augmentation=False if args.no_augmentation else None,
                                 hold=args.hold, deadline=args.deadline, out=out_file,
                                 progress=None if bar is None else (lambda k, f: (bar.update(1),
                                                                                  bar.set_postfix(best=f"{f:.3g}"))))
    finally:
        if bar is not None:
            bar.close()
    if args.plot:
        plot_robustness(out, args.plot)
    return finish(out, not out["counterexample"], verdict_line(out), args.json, print_falsify)


def _cmd_compile(args: argparse.Namespace) -> int:
    from rrtqx_verify.compile import main as compile_main

    return compile_main(args.jobs)


def _cmd_report(args: argparse.Namespace) -> int:
    from rrtqx.errors import ParameterError
    from rrtqx_verify.report.registry import names
    from rrtqx_verify.report.run import run_report

    sections = None
    if args.sections:
        sections = tuple(x.strip() for x in args.sections.split(",") if x.strip())
        bad = [x for x in sections if x not in names()]
        if bad or not sections:
            raise ParameterError(f"--sections: expected a comma-separated subset of {', '.join(names())}; "
                                 f"found {args.sections!r}")
        mode = "full" if args.full else "quick"
        off = [f"{s.name} runs only in the {'/'.join(s.modes)} report" for s in SECTIONS
               if s.name in sections and mode not in s.modes]
        if off:
            raise ParameterError(f"--sections: {'; '.join(off)} (this is the {mode} report)")
    return run_report(out_dir=args.out, junit=args.junit, seed=args.seed, mode="full" if args.full else "quick",
                      scenarios=args.scenario or None, sections=sections)


def build_parser() -> OneLineParser:
    """Build the argument parser of ``rrtqx-verify``."""
    p = OneLineParser(prog="rrtqx-verify", description="Model-based checks of RRT-Q-infinity-X and the paper audit.")
    p.add_argument("--version", action="version", version=f"rrtqx-verify {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    presets = ", ".join(list_presets())

    r = sub.add_parser("riccati", help="solve the game Riccati ODE (11) (CasADi, checked against scipy)")
    r.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    r.add_argument("--backend", choices=("casadi", "scipy", "expm"), default="casadi",
                   help="the solver of (11): CasADi (default), scipy's LSODA, or the Hamiltonian matrix exponential")
    r.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    r.set_defaults(func=_cmd_riccati)

    g = sub.add_parser("gamma", help="gamma* (SDP and Hamiltonian), its certificate, and gamma_T")
    g.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    g.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    g.set_defaults(func=_cmd_gamma)

    ga = sub.add_parser("gains", help="check the conditions (41)-(43), Fact 1 and the gamma bounds; --suggest constants")
    ga.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    ga.add_argument("--suggest", action="store_true", help="solve for L1, alpha_a, alpha_d, alpha_c (cvxpy + Clarabel)")
    ga.add_argument("--free-beta", action="store_true", help="with --suggest, let beta vary too")
    ga.add_argument("--eta", type=positive, default=1.0, help="the unity-order constant of (56) (default 1)")
    ga.add_argument("--alpha-d-reading", choices=("magnitude", "as_printed"), default="magnitude",
                    help="read the alpha_d bound of (42) on the magnitude of its terms (default) or as printed")
    ga.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    ga.set_defaults(func=_cmd_gains)

    le = sub.add_parser("learn", help="learn one game online and compare it with the ground truth (Figure 2)")
    le.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    le.add_argument("--learner", choices=("paper", "consistent"), default="paper",
                    help="the paper's actor-critic (default) or the consistent learner")
    le.add_argument("--episodes", type=count, default=None, metavar="N",
                    help="horizons: episodes, or horizons of the online run (default 1 episode, 4 online horizons)")
    le.add_argument("--protocol", choices=("episodes", "online"), default="episodes",
                    help="episodes: every horizon restarts at x0; online: one continuous run, no resets")
    le.add_argument("--dwell", type=nonnegative, default=None, help="trigger dwell in seconds; 0 is (41) as printed (default: the scenario's, else 8 samples for the consistent learner, 0 for the paper's)")
    le.add_argument("--max-gain-error", type=positive, default=0.10, metavar="E",
                    help="verdict: largest relative control-gain error over the last horizon (default 0.10)")
    le.add_argument("--max-integrated-error", type=positive, default=0.05, metavar="E",
                    help="verdict: largest integrated relative error of the trajectory (default 0.05)")
    le.add_argument("--max-disturbance-error", type=positive, default=0.20, metavar="E",
                    help="verdict: largest relative disturbance-gain error (default 0.20)")
    le.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the initial weights, probe and disturbance (default 0)")
    le.add_argument("--plot", default=None, metavar="FILE.png", help="write Figure 2 (a)-(h) to this PNG")
    le.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    le.set_defaults(func=_cmd_learn)

    nv = sub.add_parser("navigate", help="the navigation with the learner, zero control and the saddle-point oracle")
    nv.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    nv.add_argument("--controller", choices=("learner", "zero", "oracle", "all"), default="all",
                    help="which controllers fly the same worlds (default all three)")
    nv.add_argument("--learner", choices=("paper", "consistent"), default=None, help="override [learning] learner")
    nv.add_argument("--dynamic", choices=("static", "vanish", "move"), default=None, help="override [world] dynamic")
    nv.add_argument("--trials", type=count, default=1, metavar="N",
                    help="navigations, each in its own world (1: the scenario's endpoints; more: Monte-Carlo, trial k on child seed k)")
    nv.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed (default 0)")
    nv.add_argument("--trial", type=natural, default=None, metavar="K",
                    help="fly trial K of the Monte-Carlo run with this --seed alone (as rrtqx navigate --trial K)")
    nv.add_argument("--executor", choices=("serial", "process", "dask"), default="process", help="where the trials run (default process)")
    nv.add_argument("--workers", type=count, default=2, metavar="W", help="worker processes (default 2)")
    nv.add_argument("--plot", default=None, metavar="FILE.png", help="write the gain error and cost per BVP to this PNG")
    nv.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    nv.set_defaults(func=_cmd_navigate)

    tu = sub.add_parser("tune", help="choose the learner's constants by simulation, inside the conditions of gains")
    tu.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    tu.add_argument("--learner", choices=("consistent", "paper"), default="consistent", help="the learner whose constants are chosen (default consistent)")
    tu.add_argument("--objective", choices=("events", "time", "cost"), default="events",
                    help="what the chosen point minimises: events per horizon, time to converge, cost")
    tu.add_argument("--candidates", type=count, default=48, metavar="N", help="candidates the optimiser draws (default 48)")
    tu.add_argument("--seeds", type=count, metavar="N", default=3, help="seeds per candidate in the search (default 3)")
    tu.add_argument("--held-out", type=count, metavar="N", default=20, help="held-out seeds of the re-measurement (default 20)")
    tu.add_argument("--horizons", type=count, metavar="N", default=4, help="horizons per run, as learn --episodes (default 4)")
    tu.add_argument("--protocol", choices=("episodes", "online"), default="episodes", help="as learn --protocol (default episodes)")
    tu.add_argument("--min-share", type=share, metavar="F", default=0.95, help="held-out convergence share asked (default 0.95)")
    tu.add_argument("--batch", type=count, metavar="N", default=16, help="candidates per optimiser batch (default 16)")
    tu.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the optimiser and the runs (default 0)")
    tu.add_argument("--executor", choices=("serial", "process", "dask"), default="process", help="where the runs go (default process)")
    tu.add_argument("--workers", type=count, default=2, metavar="W", help="worker processes (default 2)")
    tu.add_argument("--scheduler", default=None, metavar="ADDRESS", help="address of a running Dask scheduler (with --executor dask)")
    tu.add_argument("--plot", default=None, metavar="FILE.png", help="write the Pareto figure to this PNG")
    tu.add_argument("--out-toml", default=None, metavar="FILE.toml", help="write the scenario with the chosen constants to this TOML")
    tu.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    tu.set_defaults(func=_cmd_tune)

    ce = sub.add_parser("certify", help="the attenuation a learned gain certifies, beside K* and zero control")
    ce.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    ce.add_argument("--learner", choices=("consistent", "paper"), default="consistent", help="the learner whose gain is certified (default consistent)")
    ce.add_argument("--episodes", type=count, metavar="N", default=4, help="horizons learned before the gain is certified (default 4)")
    ce.add_argument("--samples", type=count, metavar="N", default=24, help="admissible disturbances simulated against it (default 24)")
    ce.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the learning run and the sampled disturbances (default 0)")
    ce.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    ce.set_defaults(func=_cmd_certify)

    tb = sub.add_parser("tube", help="the reach tube of every BVP flown: inside the augmentation or not")
    tb.add_argument("scenario", help=f"a preset ({presets}) or a TOML file")
    tb.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the navigation (default 0)")
    tb.add_argument("--bound", type=positive, metavar="D", default=None, help="the admissible set |d_i| <= D (default the scenario's)")
    tb.add_argument("--disturbance", default=None, metavar="KIND|maximiser|FILE.json",
                    help="fly under this family (sine, uniform, bandlimited, bangbang, zero, the game's maximiser) "
                         "or replay a file (default the scenario's)")
    tb.add_argument("--controller", choices=("learner", "zero", "oracle"), default="learner", help="who flies (default the learner)")
    tb.add_argument("--samples", type=count, metavar="N", default=4, help="sampled disturbances per family and BVP (default 4)")
    tb.add_argument("--plot", default=None, metavar="FILE.png", help="write the tube figure to this PNG")
    tb.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    tb.set_defaults(func=_cmd_tube)

    fa = sub.add_parser("falsify", help="search admissible disturbances for a collision or a missed goal (STL, rtamt)")
    fa.add_argument("scenario", help=f"a preset ({presets}) or a TOML file with [navigation]")
    fa.add_argument("--bound", type=positive, metavar="D", default=None, help="the admissible set |d_i| <= D (default: the scenario's)")
    fa.add_argument("--budget", type=count, metavar="N", default=200, help="closed-loop simulations at most (default 200)")
    fa.add_argument("--seed", type=seed, metavar="S", default=0, help="the navigation's seed (world, planner, learner) and the search's")
    fa.add_argument("--hold", type=positive, metavar="SECONDS", default=2.0, help="seconds each disturbance value holds (default 2)")
    fa.add_argument("--deadline", type=positive, metavar="T", default=None, help="T of 'reach the goal within T' (default: max_time)")
    fa.add_argument("--no-augmentation", action="store_true", help="inflate the trees by the robot radius only")
    fa.add_argument("--out", default=None, metavar="FILE.json", help="the counterexample's replay file (default falsify-SCENARIO-seedS.json)")
    fa.add_argument("--plot", default=None, metavar="FILE.png", help="write the robustness over the simulations to this PNG")
    fa.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    fa.set_defaults(func=_cmd_falsify)

    pr = sub.add_parser("proofs", help="run every registered numerical check of the paper's lemmas and theorems")
    pr.add_argument("--scenario", default=None, metavar="SCENARIO", help="the game to check on (default paper-vi-b-game)")
    pr.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the random instances the checks draw (default 0)")
    pr.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    pr.set_defaults(func=_cmd_proofs)

    co = sub.add_parser("compile", help="compile every kernel into numba's on-disk cache (once per install or edit)")
    co.add_argument("--jobs", type=count, default=2, metavar="N", help="processes the workloads run in (default 2)")
    co.set_defaults(func=_cmd_compile)

    rep = sub.add_parser("report", help="run the verification and write report.md, report.json, JUnit XML")
    mode = rep.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="the quick report (default)")
    mode.add_argument("--full", action="store_true", help="everything, including long experiments")
    rep.add_argument("--out", default="reports/latest", metavar="DIR", help="output directory (default: reports/latest)")
    rep.add_argument("--junit", default=None, metavar="FILE.xml", help="JUnit XML file (default: OUT/junit.xml)")
    rep.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of every random choice (default 0)")
    rep.add_argument("--scenario", action="append", metavar="SCENARIO", help="limit to these scenarios (repeatable)")
    rep.add_argument("--sections", default=None, metavar="NAME[,NAME...]", help="run only these sections (comma-separated): " + ", ".join(
        s.name + (f" ({s.note})" if s.note else "") for s in SECTIONS))
    rep.set_defaults(func=_cmd_report)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rrtqx-verify`` console script."""
    return run_main(build_parser, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
