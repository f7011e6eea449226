"""``rrtqx plan``: grow an RRT^X tree in a WORLD file, optionally with obstacle EVENTS.

::

    rrtqx plan WORLD --start X Y [Z] --goal X Y [Z] --samples N [--seed S] [--epsilon E]
               [--robot-radius R] [--events EVENTS.json] [--export GRAPH.json] [--plot FILE.png] [--json]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from rrtqx._cli import EXIT_FINDING, EXIT_OK, finite, natural, nonnegative, positive, print_json, seed
from rrtqx.errors import ScenarioError
from rrtqx.io import atomic_write_text, dumps_json
from rrtqx.planning.rrtx import RRTX
from rrtqx.planning.geometry import grown
from rrtqx.planning.world_io import World, check_endpoint, load_events, load_world

__all__ = ["register", "run_plan"]


def register(subparsers) -> None:
    """Add the ``plan`` subcommand to the ``rrtqx`` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
    """
    p = subparsers.add_parser(
        "plan", help="grow an RRT^X tree in a world and print the path",
        description="Grow an RRT^X shortest-path tree rooted at the goal in a WORLD (JSON), apply "
                    "obstacle EVENTS while it grows, and print the path from the start to the goal.")
    p.add_argument("world", metavar="WORLD", help="world JSON: bounds and obstacles")
    p.add_argument("--start", nargs="+", type=finite, metavar="X", required=True,
                   help="start position: X Y in a planar world, X Y Z in a 3-D one")
    p.add_argument("--goal", nargs="+", type=finite, metavar="X", required=True,
                   help="goal position (tree root): X Y, or X Y Z")
    p.add_argument("--samples", type=natural, required=True, metavar="N", help="number of random samples")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the sample sequence (default 0)")
    p.add_argument("--epsilon", type=nonnegative, default=0.5, metavar="E", help="consistency threshold (default 0.5)")
    p.add_argument("--delta", type=positive, default=None, metavar="D",
                   help="saturation distance (default: shortest side of the bounds / 20)")
    p.add_argument("--robot-radius", type=nonnegative, default=0.0, metavar="R",
                   help="radius of a disc robot: obstacles grow by R (discs exactly, polygons by a circumscribed "
                        "16-gon), and start and goal must be R clear (default 0, a point)")
    p.add_argument("--events", metavar="EVENTS.json", help="obstacle additions/removals applied while growing")
    p.add_argument("--export", metavar="GRAPH.json", help="write the planner's graph as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG of the tree, path and obstacles")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run_plan)


def run_plan(args) -> int:
    """Run ``rrtqx plan`` for parsed ``args``; return the exit code.

    Raises
    ------
    ScenarioError
        Invalid world or events file, start/goal outside the bounds or in an obstacle (the numeric
        options are validated by their argument types).
    """
    world = load_world(args.world)
    world = World(world.bounds, [grown(o, args.robot_radius) for o in world.obstacles], world.source)
    check_endpoint(world, args.start, "--start")
    check_endpoint(world, args.goal, "--goal")
    events = load_events(args.events, world) if args.events else []
    for ev in events:
        if ev.add is not None:
            ev.add = grown(ev.add, args.robot_radius)
    late = [ev for ev in events if ev.after_samples > args.samples]
    if late:
        raise ScenarioError(f"{args.events}[{late[0].index}].after_samples: {late[0].after_samples} is after the "
                            f"last sample (--samples {args.samples}); {len(late)} event(s) would never be applied")
    planner = RRTX(world.bounds, args.goal, args.start, delta=args.delta, epsilon=args.epsilon,
                   rng=np.random.default_rng(args.seed), obstacles=world.obstacles)
    pending = list(events)
    applied = 0

    def apply(k: int) -> None:
        nonlocal applied
        while pending and pending[0].after_samples <= k:
            ev = pending.pop(0)
            if ev.add is not None:
                planner.add_obstacle(ev.add)
            else:
                planner.remove_obstacle(ev.remove)
            applied += 1

    t0 = time.perf_counter()
    apply(0)
    planner.grow(args.samples, events=apply if pending else None)
    apply(args.samples)  # events scheduled at or before the last sample
    wall = time.perf_counter() - t0
    path = planner.path()
    cost = planner.path_cost()
    if args.export:
        atomic_write_text(args.export, dumps_json(planner.export_graph()) + "\n")
    if args.plot:
        from rrtqx.planning.plot import save_plot

        save_plot(planner, args.plot)
    result = {"path": None if path is None else path.tolist(), "cost": cost, "nodes": planner.n,
              "wall_time_s": wall, "events_applied": applied}
    if args.json:
        print_json(result)
    else:
        if path is None:
            print(f"no path after {args.samples} samples: {planner.n} nodes, {applied} events, {wall:.2f} s")
        else:
            print(f"path of {len(path)} waypoints, cost {cost:.4f}: {planner.n} nodes, "
                  f"{applied} events applied, {wall:.2f} s")
    sys.stdout.flush()
    if path is None:  # a finding: the planner found no path with these samples
        print(f"rrtqx plan: no path after {args.samples} samples ({planner.n} nodes)", file=sys.stderr)
        return EXIT_FINDING
    return EXIT_OK
