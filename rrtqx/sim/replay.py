"""Recorded disturbance signals: the replay file format, written and read exactly.

A replay file is JSON::

    {"format": "rrtqx-disturbance/1", "hold": 0.2, "values": [[0.3], [-0.3], [0.1], ...]}

Value ``k`` (one number per disturbance channel) holds on ``[k hold, (k + 1) hold)``; after the last
one the signal is 0. Numbers are written with Python's shortest round-trip repr, so a signal read
back is the same to the last bit, and a navigation under it repeats sample for sample.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rrtqx.errors import ScenarioError
from rrtqx.io import atomic_write_text

__all__ = ["ReplaySignal", "FORMAT", "load_replay", "save_replay"]

#: The format tag of a replay file.
FORMAT = "rrtqx-disturbance/1"


@dataclass(frozen=True, eq=False)
class ReplaySignal:
    """A piecewise-constant signal: ``values[k]`` (q,) on ``[k hold, (k + 1) hold)``, 0 afterwards."""

    hold: float
    values: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        """d(t), shape (q,)."""
        k = int(math.floor(t / self.hold + 1e-9))
        if 0 <= k < self.values.shape[0]:
            return self.values[k].copy()
        return np.zeros(self.values.shape[1])

    @property
    def peak(self) -> float:
        """The largest |d_i| of the signal."""
        return float(np.max(np.abs(self.values))) if self.values.size else 0.0


def save_replay(path, hold: float, values) -> Path:
    """Write a replay file atomically (see the module docstring)."""
    v = np.atleast_2d(np.asarray(values, float))
    doc = {"format": FORMAT, "hold": float(hold), "values": v.tolist()}
    return atomic_write_text(path, json.dumps(doc) + "\n")


def load_replay(path, q: int | None = None, bound: float | None = None, where: str = "disturbance.file") -> ReplaySignal:
    """Read and validate a replay file.

    Parameters
    ----------
    path : str or path-like
        The file.
    q : int, optional
        The number of disturbance channels every value must have.
    bound : float, optional
        The admissible set ``|d_i| <= bound`` every value must lie in.
    where : str
        The field named in error messages.

    Raises
    ------
    ScenarioError
        A file that cannot be read, is not a replay file, or whose values do not fit.
    """
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ScenarioError(f"{where}: cannot read {str(path)!r} ({exc.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{where}: {str(path)!r} is not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ScenarioError(f"{where}: {str(path)!r}: expected a replay file with \"format\": \"{FORMAT}\"")
    hold = doc.get("hold")
    if isinstance(hold, bool) or not isinstance(hold, (int, float)) or not (math.isfinite(hold) and hold > 0):
        raise ScenarioError(f"{where}: {str(path)!r}: hold: expected a positive number of seconds; found {hold!r}")
    vals = doc.get("values")
    try:
        v = np.array(vals, dtype=float)
    except (TypeError, ValueError):
        v = np.empty(0)
    if v.ndim != 2 or v.shape[0] == 0 or not np.all(np.isfinite(v)):
        raise ScenarioError(f"{where}: {str(path)!r}: values: expected a non-empty list of rows of finite numbers")
    if q is not None and v.shape[1] != q:
        raise ScenarioError(f"{where}: {str(path)!r}: values: expected {q} channel(s) per row; found {v.shape[1]}")
    if bound is not None and np.max(np.abs(v)) > bound * (1 + 1e-12):
        raise ScenarioError(f"{where}: {str(path)!r}: values: expected |d| <= bound {bound:g}; found "
                            f"{np.max(np.abs(v)):g}")
    v.setflags(write=False)
    return ReplaySignal(float(hold), v)
