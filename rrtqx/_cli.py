"""Shared command-line plumbing: one-line usage errors, JSON output, exit codes.

Exit codes (ARCHITECTURE.md), one meaning each in every command: 0 everything checked holds; 1 a
finding or a failed check, numerical failures included (a solver that did not converge, a
divergence, a learned game without saddle point: :class:`~rrtqx.errors.SolverFailure` and
:class:`~rrtqx.errors.NoSaddlePoint`), with one line saying what and why; 2 bad input or usage
(one line naming the field).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence

from rrtqx.errors import NoSaddlePoint, RrtqxError, SolverFailure
from rrtqx.io import dumps_json

__all__ = ["OneLineParser", "run_main", "print_json", "finish", "EXIT_OK", "EXIT_FINDING", "EXIT_USAGE",
           "seed", "count", "natural", "positive", "nonnegative", "share", "finite", "NUMBER_TYPES",
           "progress_bar"]

EXIT_OK = 0
EXIT_FINDING = 1
EXIT_USAGE = 2


class UsageError(RrtqxError):
    """A command line that cannot be parsed."""


def _integer(text: str, low: int, what: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}; found {text!r}") from None
    if v < low:
        raise argparse.ArgumentTypeError(f"expected {what}; found {text!r}")
    return v


def _real(text: str, ok, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}; found {text!r}") from None
    if not math.isfinite(v) or not ok(v):
        raise argparse.ArgumentTypeError(f"expected {what}; found {text!r}")
    return v


def seed(text: str) -> int:
    """A root seed: an integer >= 0 (numpy's SeedSequence takes no negative entropy)."""
    return _integer(text, 0, "a seed, an integer >= 0")


def count(text: str) -> int:
    """A number of things (trials, samples, workers, steps): an integer >= 1."""
    return _integer(text, 1, "an integer >= 1")


def natural(text: str) -> int:
    """An integer >= 0 (a count that may be zero)."""
    return _integer(text, 0, "an integer >= 0")


def positive(text: str) -> float:
    """A finite number > 0."""
    return _real(text, lambda v: v > 0, "a finite number > 0")


def nonnegative(text: str) -> float:
    """A finite number >= 0."""
    return _real(text, lambda v: v >= 0, "a finite number >= 0")


def share(text: str) -> float:
    """A share: a finite number in [0, 1]."""
    return _real(text, lambda v: 0 <= v <= 1, "a number in [0, 1]")


def finite(text: str) -> float:
    """Any finite number (a coordinate)."""
    return _real(text, lambda v: True, "a finite number")


#: The argument types every numeric option of both commands uses (a test walks the parsers for it).
NUMBER_TYPES = (seed, count, natural, positive, nonnegative, share, finite)


def progress_bar(total, unit: str, desc: str, enabled: bool = True):
    """A progress display on stderr (tqdm), shown only when ``enabled`` (commands pass ``not --json``) and
    stderr is a terminal; it leaves no line behind."""
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, leave=False, dynamic_ncols=True,
                disable=None if enabled else True)


#: The options that name a file a command writes, with the suffix each must have: one rule for every
#: command (the folder must exist, the name must not be a folder and must end in the suffix; refused before
#: anything runs, with exit 2), and each file written is announced on stderr (not under --json).
OUTPUT_FILES = {"plot": ".png", "export": ".json", "out_toml": ".toml", "junit": ".xml", "results": ".jsonl"}


def check_outputs(args: argparse.Namespace) -> None:
    """Raise :class:`UsageError` for an output file of ``args`` that cannot be written as asked."""
    from pathlib import Path

    for dest, suffix in OUTPUT_FILES.items():
        target = getattr(args, dest, None)
        if not target:
            continue
        flag, path = "--" + dest.replace("_", "-"), Path(target)
        if path.is_dir():
            raise UsageError(f"{flag}: {target} is a folder; expected a file name ending in {suffix}")
        if path.suffix.lower() != suffix:
            raise UsageError(f"{flag}: expected a file name ending in {suffix}; found {target!r}")
        if not path.parent.is_dir():
            raise UsageError(f"{flag}: the folder {str(path.parent)!r} does not exist")


def announce_outputs(args: argparse.Namespace, since: float) -> None:
    """One line on stderr per output file the command wrote (modified after ``since``, a ``time.time()``);
    nothing under ``--json`` (whose stderr is the verdict alone). stdout keeps the command's own text, its
    verdict last."""
    from pathlib import Path

    if getattr(args, "json", False):
        return
    for dest in OUTPUT_FILES:
        target = getattr(args, dest, None)
        if target and dest != "junit" and Path(target).is_file() and Path(target).stat().st_mtime >= since - 1:
            print(f"--{dest.replace('_', '-')} written to {target}", file=sys.stderr)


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
        check_outputs(args)
        since = time.time()
        code = int(func(args))
        announce_outputs(args, since)
        return code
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
