"""Exception hierarchy of rrtqx.

Every error the package raises on purpose derives from :class:`RrtqxError` and from the
built-in exception a Python user would expect, so ``except ValueError`` keeps working.
The command-line tools catch :class:`RrtqxError`, print its message on one line and exit
with code 2; any other exception is a bug.
"""

from __future__ import annotations

__all__ = [
    "RrtqxError",
    "DimensionError",
    "ParameterError",
    "ScenarioError",
    "SolverFailure",
    "NoSaddlePoint",
]


class RrtqxError(Exception):
    """Base class of every error raised on purpose by rrtqx."""


class DimensionError(RrtqxError, ValueError):
    """Shapes that do not fit (a matrix with the wrong number of rows or columns)."""


class ParameterError(RrtqxError, ValueError):
    """A value out of its range (R not positive definite, beta not in [0, 1), ...)."""


class ScenarioError(RrtqxError, ValueError):
    """A scenario or input file that cannot be read; the message names the file and key."""


class SolverFailure(RrtqxError, RuntimeError):
    """An integrator, root finder or SDP solver that did not converge."""


class NoSaddlePoint(RrtqxError, ArithmeticError):
    """The game Riccati ODE (11) escapes in finite time (a conjugate point) on [0, T].

    Parameters
    ----------
    message : str
        Human-readable explanation.
    escape_time : float or None
        The time t in [0, T] (forward time) at which P(t) blows up, when known.
    """

    def __init__(self, message: str, escape_time: float | None = None):
        super().__init__(message)
        self.escape_time = escape_time
