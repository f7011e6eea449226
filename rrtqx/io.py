"""Atomic file output (text, bytes, PNG figures) and canonical JSON.

Reports and exports are written to a temporary file in the destination directory and then
renamed over the target, so a crash never leaves half a file behind.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "save_png", "to_jsonable", "dumps_json"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + rename).

    Parameters
    ----------
    path : str or path-like
        Destination file. Its directory is created if missing.
    data : bytes
        Content.

    Returns
    -------
    pathlib.Path
        The destination path.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return target


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def save_png(fig, path: str | os.PathLike, **savefig_options) -> Path:
    """Render a matplotlib figure to PNG, close it, and write the file atomically.

    With ``RRTQX_FIGURE_CHECK=strict`` (the test suite), a figure that lacks an axis label or a legend
    (:func:`rrtqx.figures.figure_problems`) raises ValueError instead.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed afterwards).
    path : str or path-like
        Destination file.
    **savefig_options
        Further options of ``Figure.savefig`` (``dpi``).

    Returns
    -------
    pathlib.Path
        The destination path.
    """
    import io

    import matplotlib.pyplot as plt

    from rrtqx.figures import figure_problems, strict

    buf = io.BytesIO()
    try:
        problems = figure_problems(fig) if strict() else []
        if problems:
            raise ValueError(f"figure {Path(path).name}: " + "; ".join(problems))
        fig.savefig(buf, format="png", **savefig_options)
    finally:
        plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and non-finite floats into plain JSON values.

    Non-finite floats become ``None`` (JSON has no inf or NaN).
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj


def dumps_json(obj: Any, indent: int | None = 2) -> str:
    """Serialise ``obj`` deterministically (sorted keys are *not* imposed; insertion order is)."""
    return json.dumps(to_jsonable(obj), indent=indent, allow_nan=False)
