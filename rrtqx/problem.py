"""The finite-horizon two-player zero-sum game of the paper, validated.

The plant is (1), ``xbar' = A xbar + B u + F d``, and the cost is (3),

    J = 1/2 xbar(T)' P_T xbar(T) + 1/2 int_0^T (xbar' M xbar + u' R u - gamma^2 |d|^2) dt.

:class:`GameProblem` holds (A, B, F, M, R, gamma, P_T, T) after checking shapes, finiteness,
symmetry, M >= 0, R > 0, P_T > 0, gamma > 0, T > 0 and Assumption 1 ((A, B) controllable,
(sqrt(M), A) detectable).  It is the *model*: the learner of :mod:`rrtqx.learning` never
receives one (ARCHITECTURE.md, wall 1); the simulator and the verification wing do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rrtqx.errors import DimensionError, ParameterError

__all__ = [
    "GameProblem",
    "as_matrix",
    "check_symmetric",
    "is_controllable",
    "is_detectable",
    "sqrtm_psd",
]

#: Relative tolerance of the symmetry and definiteness tests.
SYMMETRY_RTOL = 1e-9


def as_matrix(value: Any, name: str, shape: tuple[int | None, int | None] | None = None) -> np.ndarray:
    """Convert ``value`` to a finite 2-D float array and check its shape.

    Parameters
    ----------
    value : array_like
        A matrix (nested sequence or array). A 1-D input is read as a column.
    name : str
        Field name used in error messages (for example ``"cost.R"``).
    shape : tuple of (int or None), optional
        Expected shape; ``None`` in a slot accepts any size there.

    Returns
    -------
    numpy.ndarray
        The matrix as ``float64``, 2-D.

    Raises
    ------
    DimensionError
        When the shape does not fit.
    ParameterError
        When an entry is not a finite real number.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name}: expected a real matrix; found {type(value).__name__} ({exc})") from None
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        arr = arr.reshape(-1, 1)
    elif arr.ndim != 2:
        raise DimensionError(f"{name}: expected a 2-D matrix; found an array with {arr.ndim} dimensions")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ParameterError(f"{name}: expected finite entries; found {arr[bad]} at {list(bad)}")
    if shape is not None:
        exp = tuple(arr.shape[i] if s is None else s for i, s in enumerate(shape))
        if arr.shape != exp:
            raise DimensionError(
                f"Incompatible dimensions of {name}; expected {exp[0]}x{exp[1]} but found "
                f"{arr.shape[0]}x{arr.shape[1]}"
            )
    return arr


def check_symmetric(X: np.ndarray, name: str) -> np.ndarray:
    """Check that ``X`` is symmetric to a relative tolerance and return its symmetric part.

    Raises
    ------
    DimensionError
        ``X`` is not square.
    ParameterError
        ``X`` is not symmetric.
    """
    if X.shape[0] != X.shape[1]:
        raise DimensionError(f"{name}: expected a square matrix; found {X.shape[0]}x{X.shape[1]}")
    scale = max(1.0, float(np.max(np.abs(X))))
    asym = float(np.max(np.abs(X - X.T))) if X.size else 0.0
    if asym > SYMMETRY_RTOL * scale:
        raise ParameterError(f"{name}: expected a symmetric matrix; found max |X - X'| = {asym:.3g}")
    return 0.5 * (X + X.T)


def _check_definite(X: np.ndarray, name: str, strict: bool) -> None:
    eig = np.linalg.eigvalsh(X)
    scale = max(1.0, float(np.max(np.abs(eig))))
    lo = float(eig[0])
    n = X.shape[0]
    if strict and lo <= SYMMETRY_RTOL * scale:
        raise ParameterError(
            f"{name}: expected a symmetric positive-definite {n}x{n} matrix; found eigenvalue {lo:.6g}"
        )
    if not strict and lo < -SYMMETRY_RTOL * scale:
        raise ParameterError(
            f"{name}: expected a symmetric positive-semidefinite {n}x{n} matrix; found eigenvalue {lo:.6g}"
        )


def sqrtm_psd(X: np.ndarray) -> np.ndarray:
    """Symmetric square root of a symmetric positive-semidefinite matrix."""
    w, V = np.linalg.eigh(0.5 * (X + X.T))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


def is_controllable(A: np.ndarray, B: np.ndarray, rtol: float = 1e-9) -> tuple[bool, float]:
    """PBH test of controllability of (A, B).

    Returns
    -------
    controllable : bool
        ``rank [A - lambda I, B] = n`` for every eigenvalue lambda of A.
    margin : float
        The smallest ``sigma_n([A - lambda I, B])`` relative to ``||[A, B]||``.
    """
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.hstack([A, B]), 2)))
    margin = math.inf
    for lam in np.linalg.eigvals(A):
        s = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)[n - 1]
        margin = min(margin, float(s) / scale)
    return margin > rtol, margin


def is_detectable(C: np.ndarray, A: np.ndarray, rtol: float = 1e-9) -> tuple[bool, float]:
    """PBH test of detectability of (C, A): ``rank [A - lambda I; C] = n`` for Re(lambda) >= 0.

    Returns
    -------
    detectable : bool
    margin : float
        The smallest relative ``sigma_n([A - lambda I; C])`` over the non-stable eigenvalues
        (``inf`` when A is Hurwitz).
    """
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.vstack([A, C]), 2)))
    margin = math.inf
    for lam in np.linalg.eigvals(A):
        if lam.real < 0:
            continue
        s = np.linalg.svd(np.vstack([A - lam * np.eye(n), C]), compute_uv=False)[n - 1]
        margin = min(margin, float(s) / scale)
    return margin > rtol, margin


@dataclass(frozen=True, eq=False)
class GameProblem:
    """Validated finite-horizon zero-sum game: plant (1) and cost (3).

    Parameters
    ----------
    A : array_like, shape (n, n)
        Plant matrix of (1).
    B : array_like, shape (n, m)
        Control input matrix of (1).
    F : array_like, shape (n, q)
        Disturbance input matrix of (1).
    M : array_like, shape (n, n)
        State weight of (3); symmetric positive semidefinite.
    R : array_like, shape (m, m)
        Control weight of (3); symmetric positive definite.
    gamma : float
        Disturbance attenuation level of (3), ``gamma > 0``.
    P_T : array_like, shape (n, n)
        Final Riccati matrix ``P(T)`` of (3); symmetric positive definite.
    T : float
        Horizon ``T > 0`` (seconds).
    check_assumption : bool, optional
        Check Assumption 1 ((A, B) controllable, (sqrt(M), A) detectable). Default True.

    Raises
    ------
    DimensionError
        Shapes that do not fit.
    ParameterError
        A value out of range, or Assumption 1 violated.

    References
    ----------
    Equations (1), (3) and Assumption 1 of the paper.
    """

    A: np.ndarray
    B: np.ndarray
    F: np.ndarray
    M: np.ndarray
    R: np.ndarray
    gamma: float
    P_T: np.ndarray
    T: float
    check_assumption: bool = field(default=True, repr=False)

    def __post_init__(self) -> None:
        A = as_matrix(self.A, "system.A")
        n = A.shape[0]
        if A.shape != (n, n):
            raise DimensionError(f"Incompatible dimensions of system.A; expected a square matrix but found {A.shape[0]}x{A.shape[1]}")
        B = as_matrix(self.B, "system.B", (n, None))
        F = as_matrix(self.F, "system.F", (n, None))
        m = B.shape[1]
        M = check_symmetric(as_matrix(self.M, "cost.M", (n, n)), "cost.M")
        R = check_symmetric(as_matrix(self.R, "cost.R", (m, m)), "cost.R")
        P_T = check_symmetric(as_matrix(self.P_T, "cost.P_T", (n, n)), "cost.P_T")
        _check_definite(M, "cost.M", strict=False)
        _check_definite(R, "cost.R", strict=True)
        _check_definite(P_T, "cost.P_T", strict=True)
        gamma = _positive_scalar(self.gamma, "cost.gamma")
        T = _positive_scalar(self.T, "cost.horizon")
        if self.check_assumption:
            ok, margin = is_controllable(A, B)
            if not ok:
                raise ParameterError(
                    f"system.(A, B): Assumption 1 requires (A, B) controllable; found PBH margin {margin:.3g}"
                )
            ok, margin = is_detectable(sqrtm_psd(M), A)
            if not ok:
                raise ParameterError(
                    f"cost.M: Assumption 1 requires (sqrt(M), A) detectable; found PBH margin {margin:.3g}"
                )
        for name, val in (("A", A), ("B", B), ("F", F), ("M", M), ("R", R), ("P_T", P_T)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)
        object.__setattr__(self, "gamma", gamma)
        object.__setattr__(self, "T", T)

    # -- dimensions ---------------------------------------------------------------
    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def m(self) -> int:
        """Number of control inputs."""
        return self.B.shape[1]

    @property
    def q(self) -> int:
        """Number of disturbance inputs."""
        return self.F.shape[1]

    # -- derived matrices -----------------------------------------------------------
    @property
    def R_inv(self) -> np.ndarray:
        """``R^-1``."""
        return np.linalg.inv(self.R)

    @property
    def S(self) -> np.ndarray:
        """``gamma^-2 F F' - B R^-1 B'``: the quadratic term of the Riccati ODE (11)."""
        return self.F @ self.F.T / self.gamma**2 - self.B @ np.linalg.solve(self.R, self.B.T)

    def with_(self, **changes: Any) -> "GameProblem":
        """A copy with some fields replaced (validated again)."""
        kw = dict(A=self.A, B=self.B, F=self.F, M=self.M, R=self.R, gamma=self.gamma, P_T=self.P_T, T=self.T,
                  check_assumption=self.check_assumption)
        kw.update(changes)
        return GameProblem(**kw)

    @classmethod
    def from_statespace(cls, sys: Any, m: int, *, M: Any, R: Any, gamma: float, P_T: Any, T: float,
                        check_assumption: bool = True) -> "GameProblem":
        """Build a game from a python-control ``StateSpace`` whose B holds ``[B F]``.

        Parameters
        ----------
        sys : control.StateSpace
            Continuous-time system; its input matrix is ``[B F]`` (control inputs first).
        m : int
            Number of control inputs (the first ``m`` columns of ``sys.B``).
        M, R, gamma, P_T, T
            The cost of (3); see :class:`GameProblem`.
        check_assumption : bool, optional
            Check Assumption 1.

        Raises
        ------
        ParameterError
            ``sys`` is not a continuous-time state-space system or ``m`` is out of range.
        """
        for attr in ("A", "B"):
            if not hasattr(sys, attr):
                raise ParameterError(f"sys: expected a state-space system with A and B; found {type(sys).__name__}")
        dt = getattr(sys, "dt", 0)
        if dt not in (0, None) and dt is not False:
            raise ParameterError(f"sys: expected a continuous-time system (dt = 0); found dt = {dt}")
        A = np.asarray(sys.A, dtype=float)
        BF = np.asarray(sys.B, dtype=float)
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 1 <= m < BF.shape[1]:
            raise ParameterError(
                f"m: expected an integer number of control inputs in [1, {BF.shape[1] - 1}]; found {m!r}"
            )
        return cls(A=A, B=BF[:, :m], F=BF[:, m:], M=M, R=R, gamma=gamma, P_T=P_T, T=T,
                   check_assumption=check_assumption)


def _positive_scalar(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{name}: expected a positive real number; found {type(value).__name__} {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"{name}: expected a positive finite number; found {v}")
    return v
