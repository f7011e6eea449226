"""Trial rows streamed to disk as trials finish, so that an interrupted run resumes where it stopped.

A results file is JSON Lines. Its first line is the run's header: the format, and what identifies the
run (the command, the scenario and a digest of all its fields, the root seed, the number of trials,
and the options that change a row). Every other line is one finished trial, ``{"trial": i, "row":
{...}}``, written, flushed and synced to disk the moment the trial comes back, in the order trials
finish.

Started again on the same file, a run keeps the rows already there and runs only the missing trials,
so that what it returns (rows in trial order) is what one uninterrupted run returns, outside the
``timing`` entries, which keep the wall times of the process that ran each trial. A last line cut
short by the interruption is dropped and its trial runs again; a trial found twice counts once (the
first line). A header that differs from the run asked for is a usage error: the file belongs to
another run, and nothing of it is used or overwritten.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from rrtqx.errors import ParameterError

__all__ = ["FORMAT", "ResultsFile", "scenario_digest"]

FORMAT = "rrtqx-trials/1"


def scenario_digest(scenario) -> str:
    """SHA-256 of the scenario's full representation (every field, every array value)."""
    with np.printoptions(threshold=sys.maxsize, floatmode="unique"):
        text = repr(scenario)
    return hashlib.sha256(text.encode()).hexdigest()


class ResultsFile:
    """The rows of one run on disk (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The ``.jsonl`` file (created when missing).
    header : dict
        What identifies the run (JSON-serialisable); the file's first line.
    """

    def __init__(self, path, header: dict[str, Any]):
        self.path = Path(path)
        self.header = {"format": FORMAT, **header}
        self.resumed = 0
        self._fh = None

    def load(self) -> dict[int, Any]:
        """The rows already on disk, by trial index; raises :class:`ParameterError` for another run's file."""
        if not self.path.exists() or self.path.stat().st_size == 0:
            return {}
        lines = self.path.read_text().split("\n")
        try:
            head = json.loads(lines[0])
        except json.JSONDecodeError:
            raise ParameterError(f"--results: {self.path} is not a results file (its first line is not JSON)") from None
        if head != json.loads(json.dumps(self.header)):
            diff = sorted(k for k in set(head) | set(self.header) if head.get(k) != self.header.get(k))
            raise ParameterError(f"--results: {self.path} holds another run (it differs in {', '.join(diff)}); "
                                 "name a new file or delete it")
        rows: dict[int, Any] = {}
        good = len(lines[0]) + 1
        for line in lines[1:]:
            try:
                item = json.loads(line)
            except json.JSONDecodeError:
                break  # the line the interruption cut short (the last): its trial runs again
            i = int(item["trial"])
            if 0 <= i < self.header["trials"] and i not in rows:
                rows[i] = item["row"]
            good += len(line) + 1
        if good < self.path.stat().st_size:  # drop the cut line, so that the next append starts a fresh one
            with open(self.path, "r+b") as fh:
                fh.truncate(good)
        self.resumed = len(rows)
        return rows

    def open(self) -> "ResultsFile":
        """Open for appending (writing the header first into a new file)."""
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._fh = open(self.path, "a", encoding="utf-8")
        if new:
            self._write(self.header)
        return self

    def append(self, index: int, row: Any) -> None:
        """Write one finished trial and sync it to disk (floats as Python writes them, which read back to the
        same value; infinities as JSON's ``Infinity``, which :mod:`json` reads back)."""
        self._write({"trial": int(index), "row": row})

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def _write(self, obj) -> None:
        """One line, synced to disk."""
        self._fh.write(json.dumps(obj, default=_plain) + "\n")
        self._sync()

    def _sync(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())


def _plain(obj):
    """numpy scalars and arrays as Python numbers and lists (for :func:`json.dumps`)."""
    if isinstance(obj, (np.generic, np.ndarray)):
        return obj.tolist()
    raise TypeError(f"a trial row holds {type(obj).__name__}, which a results file cannot store")
