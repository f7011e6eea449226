"""``rrtqx navigate``, ``rrtqx montecarlo`` and ``rrtqx sweep``: the experiments of Section VI.

::

    rrtqx navigate SCENARIO [--seed S] [--dynamics error|absolute] [--controller learner|zero]
                   [--disturbance KIND|FILE.json] [--bound D] [--max-time T] [--no-augmentation]
                   [--plot FIG3.png] [--json]
    rrtqx montecarlo SCENARIO --trials N [--workers K] [--executor serial|process|dask] [--scheduler ADDRESS]
                     [--dynamic static|vanish|move] [--controller learner|zero] [--disturbance KIND[,KIND...]]
                     [--bound D] [--seed S] [--plot FIG4.png] [--json]
    rrtqx sweep fig5 [--scenario paper-vi-b] [--theta-steps 72] [--beta-steps 40] [--chunks 8]
                [--weights per-run|common] [--workers K] [--executor ...] [--seed S] [--plot FIG5.png] [--json]

Progress bars (tqdm) go to stderr; with ``--json`` stdout holds one JSON object only. Bad input
(scenario, numbers, executor) exits 2 with one line.
"""

from __future__ import annotations

import sys

from rrtqx._cli import EXIT_FINDING, EXIT_OK, count, natural, positive, print_json, progress_bar, seed
from rrtqx.errors import ParameterError
from rrtqx.experiments.executors import EXECUTORS
from rrtqx.scenario import load_scenario
from rrtqx.sim.disturbance import KINDS, with_disturbance

__all__ = ["register"]


def _bar(total, unit, desc, args):
    return progress_bar(total, unit, desc, enabled=not args.json)


def register(subparsers) -> None:
    """Add ``navigate``, ``montecarlo`` and ``sweep`` to the ``rrtqx`` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
    """
    p = subparsers.add_parser("navigate", help="one navigation of Algorithm 1 (Figure 3)",
                              description="Run RRT-Q-infinity-X once in a seeded random forest.")
    p.add_argument("scenario", metavar="SCENARIO", help="preset name or TOML file")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed of the world, planner, learner and disturbance (default 0)")
    p.add_argument("--dynamics", choices=("error", "absolute"), default=None,
                   help="plant across BVPs (default: the scenario's, 'error')")
    p.add_argument("--dynamic", choices=("static", "vanish", "move"), default=None,
                   help="override [world] dynamic")
    p.add_argument("--controller", choices=("learner", "zero"), default="learner",
                   help="the scenario's learner (default) or zero control (the oracle: rrtqx-verify navigate)")
    p.add_argument("--disturbance", default=None, metavar="KIND|FILE.json",
                   help="override [disturbance] kind (sine, uniform, bandlimited, bangbang, zero) or replay a "
                        "recorded signal")
    p.add_argument("--bound", type=positive, default=None, metavar="D",
                   help="the admissible set |d_i| <= D, and the family's amplitude")
    p.add_argument("--max-time", type=positive, default=None, metavar="T",
                   help="override [navigation] max_time (simulated seconds; a falsifier's deadline)")
    p.add_argument("--no-augmentation", action="store_true",
                   help="[planner] augmentation = false: inflate the trees by the robot radius only")
    p.add_argument("--plot", metavar="FILE.png", help="write the Figure 3 plot to this PNG")
    p.add_argument("--robots", type=count, default=None, metavar="K",
                   help="fly K vehicles (2-64) through one city, each with its own planner and learner (uam-city)")
    p.add_argument("--delays", action="store_true",
                   help="with --robots: also fly every vehicle alone in the same city (K more flights) and report its "
                        "delay, the fleet's time to goal minus its own")
    p.add_argument("--trial", type=natural, default=None, metavar="K",
                   help="fly trial K of a Monte-Carlo run with this --seed (rrtqx montecarlo, rrtqx-verify navigate "
                        "--trials N) alone: its world and drawn endpoints (default: the root seed, the scenario's endpoints)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run_navigate)

    m = subparsers.add_parser("montecarlo", help="Monte-Carlo navigation trials (Figure 4)",
                              description="N navigations in different forests with different start/goal pairs.")
    m.add_argument("scenario", metavar="SCENARIO", help="preset name or TOML file")
    m.add_argument("--trials", type=count, required=True, metavar="N",
                   help="navigations, each in its own world with its own start and goal (trial k: child seed k of --seed)")
    m.add_argument("--workers", type=count, default=2, metavar="W", help="worker processes (default 2)")
    m.add_argument("--executor", choices=EXECUTORS, default="process", help="where the trials run (default process)")
    m.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler (default: a LocalCluster)")
    m.add_argument("--dynamic", choices=("static", "vanish", "move"), default=None, help="override [world] dynamic")
    m.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed; trial k uses its child seed k (default 0)")
    m.add_argument("--controller", choices=("learner", "zero"), default="learner",
                   help="the scenario's learner (default) or zero control")
    m.add_argument("--disturbance", default=None, metavar="KIND[,KIND...]",
                   help="disturbance families drawn in turn, trial i under the (i mod k)-th")
    m.add_argument("--bound", type=positive, default=None, metavar="D",
                   help="the admissible set |d_i| <= D, and the families' amplitude")
    m.add_argument("--plot", metavar="FILE.png", help="write the Figure 4 plot to this PNG")
    m.add_argument("--robots", type=count, default=None, metavar="K", help="fleet trials of K vehicles (uam-city)")
    m.add_argument("--results", metavar="FILE.jsonl", default=None,
                   help="append every trial's row to this file as it finishes; started again on the same file, the run "
                        "resumes where it stopped (the rows there are kept, only the missing trials run)")
    m.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    m.set_defaults(func=run_montecarlo_cmd)

    s = subparsers.add_parser("sweep", help="the Figure 5 sweep of D_rob^kin over (theta, beta)",
                              description="Single-BVP runs over orientation and bandwidth (Section VI-C).")
    s.add_argument("which", choices=("fig5",), metavar="fig5", help="the figure to sweep (fig5)")
    s.add_argument("--scenario", default="paper-vi-b", help="scenario for the constants (default paper-vi-b)")
    s.add_argument("--theta-steps", type=count, default=72, metavar="N", help="orientations theta over [0, 2 pi) (default 72)")
    s.add_argument("--beta-steps", type=count, default=40, metavar="N", help="bandwidths beta over [0, 0.975] (default 40)")
    s.add_argument("--chunks", type=count, default=8, metavar="N", help="batched chunks of runs (default 8; the result depends on it)")
    s.add_argument("--weights", choices=("per-run", "common"), default="per-run",
                   help="initial weights: drawn per run (per-run, default) or one draw shared by every run (common)")
    s.add_argument("--until", choices=("window", "horizon"), default="window",
                   help="each BVP ends at the first sample with D <= rho D_0 (window, default, as Algorithm 1) or at T (horizon)")
    s.add_argument("--dt", type=positive, default=None, metavar="DT", help="sampling step in seconds (default the scenario's)")
    s.add_argument("--workers", type=count, default=2, metavar="W", help="worker processes (default 2)")
    s.add_argument("--executor", choices=EXECUTORS, default="process", help="where the chunks run (default process)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler (default: a LocalCluster)")
    s.add_argument("--seed", type=seed, default=0, metavar="S", help="root seed (default 0)")
    s.add_argument("--plot", metavar="FILE.png", help="write the Figure 5 plot to this PNG")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.set_defaults(func=run_sweep_cmd)


def _families(spec: str | None) -> tuple[str, ...] | None:
    """``--disturbance K1,K2,...`` as a tuple of families (None: the scenario's)."""
    if spec is None:
        return None
    fam = tuple(x.strip() for x in spec.split(",") if x.strip())
    bad = [f for f in fam if f not in KINDS or f == "replay"]
    if not fam or bad:
        raise ParameterError(f"--disturbance: expected families among {', '.join(k for k in KINDS if k != 'replay')}, "
                             f"comma-separated; found {spec!r}")
    return fam


def run_navigate(args) -> int:
    """``rrtqx navigate``."""
    from rrtqx.experiments.montecarlo import trial_seed, with_dynamic, with_navigation_overrides
    from rrtqx.navigation import navigate

    where = args.seed if args.trial is None else trial_seed(args.seed, args.trial)
    sc = with_disturbance(with_dynamic(load_scenario(args.scenario), args.dynamic), args.disturbance, args.bound)
    sc = with_navigation_overrides(sc, max_time=args.max_time, augmentation=False if args.no_augmentation else None)
    if args.robots is not None:
        return _run_fleet(args, sc, where)
    if args.delays:
        raise ParameterError("--delays: only with --robots (a vehicle's delay is against its fleet)")
    bar = _bar(None, "sim s", "navigate", args)
    try:
        r = navigate(sc, where, dynamics=args.dynamics, record=bool(args.plot), progress=bar.update,
                     controller=args.controller, vary_endpoints=args.trial is not None)
    finally:
        bar.close()
    out = {"scenario": sc.name, "seed": args.seed, "trial": args.trial}
    out.update(r.summary())
    if args.plot:
        from rrtqx.experiments.plots import save_figure3

        save_figure3(r, args.plot)
    if args.json:
        print_json(out)
    else:
        t = out["timing"]
        print(f"{sc.name} seed {args.seed} ({out['controller']}): reached_goal={out['reached_goal']} "
              f"collisions={out['collisions']} min_clearance={out['min_clearance']:.3f} time_to_goal={out['time_to_goal']} "
              f"game_cost={out['total_cost']:.4g} "
              f"replans={out['replans']} control_updates={out['control_updates']} "
              f"D_rob^kin={out['max_kinodynamic_distance']:.3f} wall={t['wall_time_s']:.2f}s "
              f"real_time_factor={t['real_time_factor']:.1f}")
    bad = _navigation_finding(out)
    if bad:
        print(f"rrtqx navigate {sc.name}: {bad}", file=sys.stderr)
        return EXIT_FINDING
    return EXIT_OK


def _navigation_finding(s: dict) -> str | None:
    """One line when a navigation did not do its job (a failure, a collision, the goal not reached)."""
    if s.get("failure"):
        return s["failure"]
    if s["collisions"]:
        return f"{s['collisions']} collision(s), minimum clearance {s['min_clearance']:.3g}"
    if not s["reached_goal"]:
        return f"the goal was not reached in {s['sim_time']:.4g} s (final distance {s['final_distance_to_goal']:.3g})"
    return None


def run_montecarlo_cmd(args) -> int:
    """``rrtqx montecarlo``."""
    from rrtqx.experiments.montecarlo import run_montecarlo, with_dynamic

    sc = with_dynamic(load_scenario(args.scenario), args.dynamic)
    families = _families(args.disturbance)
    sc = with_disturbance(sc, families[0] if families and len(families) == 1 else None, args.bound)
    if args.robots is not None:
        if families and len(families) > 1:
            raise ParameterError(f"--disturbance: fleet trials take one family; found {args.disturbance!r}")
        return _run_fleet_montecarlo(args, sc)
    bar = _bar(args.trials, "trial", "montecarlo", args)
    try:
        out = run_montecarlo(sc, args.trials, args.seed, executor=args.executor, workers=args.workers,
                             scheduler=args.scheduler, keep_history=bool(args.plot), progress=bar.update,
                             controller=args.controller, families=families if families and len(families) > 1 else None,
                             results=args.results)
    finally:
        bar.close()
    hist = out.pop("histories", None)
    if args.plot:
        from rrtqx.experiments.plots import save_figure4

        save_figure4(hist, args.plot, out["totals"]["min_clearance"],
                     title=f"{sc.name}: {args.trials} trials ({sc.world.dynamic})")
    if args.json:
        print_json(out)
    else:
        tt = out["totals"]
        print(f"{sc.name}: {tt['trials']} trials, reached_goal {tt['reached_goal']}, collision_free "
              f"{tt['collision_free']}, min_clearance {tt['min_clearance']:.3f}, wall {out['timing']['wall_time_s']:.1f}s")
    tt = out["totals"]
    if tt["collision_free"] < tt["trials"] or tt["reached_goal"] < tt["trials"]:
        print(f"rrtqx montecarlo {sc.name}: {tt['trials'] - tt['collision_free']} of {tt['trials']} trials collide, "
              f"{tt['trials'] - tt['reached_goal']} do not reach the goal", file=sys.stderr)
        return EXIT_FINDING
    return EXIT_OK


def _run_fleet(args, sc, where) -> int:
    """``rrtqx navigate SCENARIO --robots K`` (``where``: the root seed, or trial K's seed)."""
    from rrtqx.navigation.fleet import fleet_delays, navigate_fleet

    r = navigate_fleet(sc, where, args.robots, controller=args.controller, record=bool(args.plot))
    out = {"scenario": sc.name, "seed": args.seed, "trial": args.trial}
    out.update(r.summary())
    if args.delays:
        out["delays"] = fleet_delays(sc, where, args.robots, r, controller=args.controller)
    if args.plot:
        from rrtqx.experiments.plots import save_fleet_figure

        save_fleet_figure(r, args.plot)
    if args.json:
        print_json(out)
    else:
        print(f"{sc.name} seed {args.seed}, {out['robots']} vehicles ({args.controller}): reached {out['reached']}/"
              f"{out['robots']} building_collisions={out['building_collisions']} fleet_collisions="
              f"{out['fleet_collisions']} min_clearance={out['min_clearance']:.3f} min_separation="
              f"{out['min_separation']:.3f} conflicts={out['conflicts']} (closer than {out['conflict_separation']:g}) "
              f"sim={out['sim_time']:.1f}s wall={out['timing']['wall_time_s']:.2f}s "
              f"real_time_factor={out['timing']['real_time_factor']:.1f}")
        if args.delays:
            print("delays against flying alone (s): " + ", ".join("-" if d is None else f"{d:.2f}" for d in out["delays"]))
    bad = [f"vehicle {j}: {m}" for j, v in enumerate(out["vehicles"]) if (m := _navigation_finding(v))]
    if out["fleet_collisions"]:
        bad.insert(0, f"{out['fleet_collisions']} vehicle-vehicle collision(s), minimum separation "
                      f"{out['min_separation']:.3g}")
    if bad:
        print(f"rrtqx navigate {sc.name} --robots {args.robots}: {'; '.join(bad)}", file=sys.stderr)
        return EXIT_FINDING
    return EXIT_OK


def _run_fleet_montecarlo(args, sc) -> int:
    """``rrtqx montecarlo SCENARIO --robots K --trials N``."""
    from rrtqx.experiments.montecarlo import run_fleet_montecarlo

    bar = _bar(args.trials, "trial", "montecarlo", args)
    try:
        out = run_fleet_montecarlo(sc, args.trials, args.robots, args.seed, executor=args.executor,
                                   workers=args.workers, scheduler=args.scheduler, progress=bar.update,
                                   controller=args.controller, results=args.results)
    finally:
        bar.close()
    tt = out["totals"]
    if args.json:
        print_json(out)
    else:
        print(f"{sc.name}: {tt['trials']} trials of {tt['robots']} vehicles, collision_free {tt['collision_free']}, "
              f"all reached {tt['all_reached']}, per-vehicle reach {[round(s, 3) for s in tt['vehicle_reach_share']]}, "
              f"min_separation {tt['min_separation']:.3f}, min_clearance {tt['min_clearance']:.3f}, "
              f"min real-time factor {out['timing']['min_real_time_factor']:.1f}, wall {out['timing']['wall_time_s']:.1f}s")
    if tt["collision_free"] < tt["trials"] or min(tt["vehicle_reach_share"]) < 0.98:
        print(f"rrtqx montecarlo {sc.name} --robots {tt['robots']}: {tt['trials'] - tt['collision_free']} of "
              f"{tt['trials']} trials collide; the least per-vehicle reach share is "
              f"{min(tt['vehicle_reach_share']):.3f} (target 0.98)", file=sys.stderr)
        return EXIT_FINDING
    return EXIT_OK


def run_sweep_cmd(args) -> int:
    """``rrtqx sweep fig5``."""
    from rrtqx.experiments.sweep import run_sweep

    sc = load_scenario(args.scenario)
    bar = _bar(min(args.chunks, args.theta_steps * args.beta_steps), "chunk", "sweep", args)
    try:
        out = run_sweep(sc, args.theta_steps, args.beta_steps, args.seed, executor=args.executor,
                        workers=args.workers, scheduler=args.scheduler, chunks=args.chunks, dt=args.dt,
                        until=args.until, weights=args.weights, progress=bar.update)
    finally:
        bar.close()
    if args.plot:
        from rrtqx.experiments.plots import save_figure5

        save_figure5(out, args.plot)
    if args.json:
        print_json(out)
    else:
        a = out["analysis"]
        print(f"fig5: {out['settings']['runs']} runs in {out['timing']['wall_time_s']:.1f}s; spearman(beta, mean "
              f"D_kin) = {a['spearman_beta_vs_mean']}; top/bottom quarter ratio = "
              f"{a['ratio_top_to_bottom_quarter_beta']}")
    return EXIT_OK
