"""Shared command-line plumbing: one-line usage errors, JSON output, exit codes.

Exit codes (ARCHITECTURE.md), one meaning each in every command: 0 everything checked holds; 1 a
finding or a failed check, numerical failures included (a solver that did not converge, a
divergence, a learned game without saddle point: :class:`~rrtqx.errors.SolverFailure` and
:class:`~rrtqx.errors.NoSaddlePoint`), with one line saying what and why; 2 bad input or usage
(one line naming the field).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from rrtqx.errors import NoSaddlePoint, RrtqxError, SolverFailure
from rrtqx.io import dumps_json

__all__ = ["OneLineParser", "run_main", "print_json", "finish", "EXIT_OK", "EXIT_FINDING", "EXIT_USAGE"]

EXIT_OK = 0
EXIT_FINDING = 1
EXIT_USAGE = 2


class UsageError(RrtqxError):
    """A command line that cannot be parsed."""


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line on stderr and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise UsageError(f"{self.prog}: error: {message}")


def print_json(obj) -> None:
    """Print one JSON object on stdout (and nothing else there)."""
    sys.stdout.write(dumps_json(obj) + "\n")
    sys.stdout.flush()


def finish(out, holds: bool, line: str, as_json: bool, printer: Callable[[object], None]) -> int:
    """The end of a checking command, the same in every one.

    With ``--json`` the JSON object on stdout and, when the check failed, the verdict ``line`` on
    stderr; without it, ``printer(out)`` and the verdict line on stdout.

    Returns
    -------
    int
        :data:`EXIT_OK` when ``holds``, else :data:`EXIT_FINDING`.
    """
    if as_json:
        print_json(out)
        if not holds:
            sys.stderr.write(line + "\n")
    else:
        printer(out)
        sys.stdout.write(line + "\n")
    return EXIT_OK if holds else EXIT_FINDING


def run_main(build_parser: Callable[[], argparse.ArgumentParser], argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and dispatch to ``args.func``.

    A numerical failure (:class:`SolverFailure`, :class:`NoSaddlePoint`) is a finding: one line,
    exit 1; any other :class:`RrtqxError` is bad input or usage: one line, exit 2.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        func = getattr(args, "func", None)
        if func is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        return int(func(args))
    except (SolverFailure, NoSaddlePoint) as exc:
        print(f"{parser.prog}: numerical failure: " + " ".join(str(exc).split()), file=sys.stderr)
        return EXIT_FINDING
    except RrtqxError as exc:
        msg = " ".join(str(exc).split())
        prog = parser.prog
        if not msg.startswith(prog):
            msg = f"{prog}: error: {msg}"
        print(msg, file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130
