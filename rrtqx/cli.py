"""The ``rrtqx`` command: runs the implementation (plan, learn, navigate, montecarlo, sweep).

Each subcommand lives next to the code it drives and exposes ``register(subparsers)``;
this module only gathers them.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from rrtqx import __version__
from rrtqx._cli import OneLineParser, run_main

__all__ = ["main", "build_parser"]

#: Modules that contribute subcommands, in the order they appear in ``--help``.
SUBCOMMAND_MODULES: tuple[str, ...] = ("rrtqx.planning.cli", "rrtqx.experiments.cli")


def build_parser() -> OneLineParser:
    """Build the argument parser of ``rrtqx`` with every registered subcommand."""
    parser = OneLineParser(prog="rrtqx", description="RRT-Q-infinity-X: the implementation.")
    parser.add_argument("--version", action="version", version=f"rrtqx {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rrtqx`` console script."""
    return run_main(build_parser, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
