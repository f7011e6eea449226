"""The attenuation a learned policy certifies: the closed-loop game Riccati equation of a gain K(t).

For a fixed feedback ``u = -K(t) x`` (the control gain a learner holds: a horizon's actor table, or a
BVP's), the plant (1) is ``x' = A_K x + F d`` with ``A_K = A - B K`` and the cost (3) is
``1/2 int x'(M + K'RK)x - gamma^2 d'd dt + 1/2 x(T)'P(T)x(T)``. Its supremum over every
disturbance in L2 is ``1/2 x0' P_K(0) x0``, with ``P_K`` the solution of the disturbance-only
Riccati equation (the disturbance is the only maximiser)::

    -dP/dt = P A_K + A_K' P + M + K'RK + gamma^-2 P F F' P,    P(T) = P_T,

provided it does not escape on [0, T]. No escape certifies gamma for that policy: no admissible
disturbance can make the cost exceed ``1/2 x0' P_K(0) x0`` (a finite L2 gain of at most gamma from d
to the weighted state and input). The worst case is attained by ``d*(t) = gamma^-2 F' P_K(t) x(t)``.

Approximations, stated: the policy is the continuous feedback ``-K(t) x``; the learners hold the
input between events (intermittent control) and add a probe while they excite, neither of which the
certificate sees. :func:`worst_case_cost` and :func:`sampled_costs` simulate the policy as certified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from rrtqx.errors import ParameterError
from rrtqx.problem import GameProblem

__all__ = ["GainSchedule", "Certificate", "closed_loop_riccati", "certify", "smallest_certified_gamma",
           "worst_case_cost", "sampled_costs"]

#: ||P_K|| beyond this multiple of the scale of the data counts as an escape (a conjugate point).
ESCAPE_FACTOR = 1e8


@dataclass(frozen=True)
class GainSchedule:
    """``K(t)`` (m, n) of ``u = -K(t) x``: linear between the grid points ``t`` (ascending, on [0, T])."""

    t: np.ndarray
    K: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        """The gain at time t (clamped to the grid's ends)."""
        tt = self.t
        if tt.size == 1:
            return self.K[0]
        k = int(np.clip(np.searchsorted(tt, t, side="right") - 1, 0, tt.size - 2))
        s = min(max((t - tt[k]) / (tt[k + 1] - tt[k]), 0.0), 1.0)
        return (1.0 - s) * self.K[k] + s * self.K[k + 1]

    def sample(self, times: np.ndarray) -> np.ndarray:
        """The gains at many times at once, shape (len(times), m, n)."""
        flat = self.K.reshape(self.K.shape[0], -1)
        tq = np.clip(np.asarray(times, float), self.t[0], self.t[-1])
        out = np.stack([np.interp(tq, self.t, flat[:, j]) for j in range(flat.shape[1])], axis=1)
        return out.reshape(len(tq), *self.K.shape[1:])

    @classmethod
    def constant(cls, K, T: float) -> "GainSchedule":
        """A gain that does not change over [0, T]."""
        K = np.asarray(K, float)
        return cls(np.array([0.0, T]), np.stack([K, K]))


@dataclass
class Certificate:
    """The closed-loop Riccati solution of one gain at one gamma.

    Attributes
    ----------
    gamma : float
    certified : bool
        No escape on [0, T].
    escape_time : float or None
        Forward time of the escape (None when certified).
    t : ndarray
        Forward-time grid of ``P`` (descending from T when it escaped).
    P : ndarray (len(t), n, n)
        ``P_K`` on the grid (up to the escape).
    """

    gamma: float
    certified: bool
    escape_time: float | None
    t: np.ndarray
    P: np.ndarray

    def P_at(self, t: float) -> np.ndarray:
        """``P_K(t)`` by linear interpolation on the grid."""
        return self.P_many(np.array([t]))[0]

    def P_many(self, times: np.ndarray) -> np.ndarray:
        """``P_K`` at many times at once, shape (len(times), n, n)."""
        order = np.argsort(self.t)
        return GainSchedule(self.t[order], self.P[order]).sample(times)

    def value(self, x0) -> float:
        """``1/2 x0' P_K(0) x0``: the worst-case cost from x0 (certified gains only)."""
        if not self.certified:
            raise ParameterError("value: the gain is not certified at this gamma (P_K escapes)")
        x0 = np.asarray(x0, float)
        return float(0.5 * x0 @ self.P_at(0.0) @ x0)


@njit(cache=True)
def _riccati_stage(X, A, B, M, R, S, Kt, AK, PA, out):
    """``out = X A_K + A_K' X + M + K'RK + X S X`` with ``A_K = A - B K`` (work arrays AK, PA)."""
    n, m = B.shape
    for i in range(n):
        for j in range(n):
            s = A[i, j]
            for k in range(m):
                s -= B[i, k] * Kt[k, j]
            AK[i, j] = s
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += X[i, k] * AK[k, j]
            PA[i, j] = s
    for i in range(n):
        for j in range(n):
            q = 0.0
            for a in range(m):
                ra = 0.0
                for b in range(m):
                    ra += R[a, b] * Kt[b, j]
                q += Kt[a, i] * ra
            xs = 0.0
            for k in range(n):
                sk = 0.0
                for l in range(n):
                    sk += S[k, l] * X[l, j]
                xs += X[i, k] * sk
            out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + q + xs


@njit(cache=True)
def _riccati_rk4(A, B, M, R, S, PT, Ks, h, every, limit):
    """Classical Runge-Kutta on ``dP/dtau`` (tau = T - t) with the stage gains ``Ks`` (steps, 3, m, n).

    Returns P every ``every`` steps (from tau = 0) and the number of steps taken before
    ``max|P| > limit`` (an escape; ``steps`` when none).
    """
    steps = Ks.shape[0]
    n = A.shape[0]
    out = np.zeros((steps // every + 1, n, n))
    P = PT.copy()
    out[0] = P
    ks = np.zeros((4, n, n))
    X = np.zeros((n, n))
    AK = np.zeros((n, n))
    PA = np.zeros((n, n))
    for k in range(steps):
        for st in range(4):
            c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)
            for i in range(n):
                for j in range(n):
                    X[i, j] = P[i, j] + (c * h * ks[st - 1, i, j] if st > 0 else 0.0)
            _riccati_stage(X, A, B, M, R, S, Ks[k, 0 if st == 0 else (2 if st == 3 else 1)], AK, PA, ks[st])
        for i in range(n):
            for j in range(n):
                P[i, j] += h / 6.0 * (ks[0, i, j] + 2.0 * ks[1, i, j] + 2.0 * ks[2, i, j] + ks[3, i, j])
        for i in range(n):
            for j in range(i + 1, n):
                v = 0.5 * (P[i, j] + P[j, i])
                P[i, j] = v
                P[j, i] = v
        for i in range(n):
            for j in range(n):
                a = abs(P[i, j])
                if not (a <= limit):  # also catches nan
                    return out, k + 1
        if (k + 1) % every == 0:
            out[(k + 1) // every] = P
    return out, steps


def _rk4_pass(problem: GameProblem, K: GainSchedule, S: np.ndarray, steps: int, every: int, limit: float):
    """One fixed-step pass: P on the output grid, and the steps done before an escape."""
    T = problem.T
    h = T / steps
    tau = np.arange(steps) * h
    stage_t = T - np.stack([tau, tau + 0.5 * h, tau + h], axis=1).ravel()
    Ks = np.ascontiguousarray(K.sample(stage_t).reshape(steps, 3, *K.K.shape[1:]))
    return _riccati_rk4(problem.A, problem.B, problem.M, problem.R, S, problem.P_T, Ks, h, every, limit)


def closed_loop_riccati(problem: GameProblem, K: GainSchedule, gamma: float, points: int = 401,
                        rtol: float = 1e-8) -> Certificate:
    """Integrate the closed-loop game Riccati equation of ``K`` backward from ``P(T) = P_T``.

    Classical Runge-Kutta on a fixed grid (compiled), the step halved until two successive grids agree
    on whether and when P escapes and, at every output point, on P: the finer grid's error is about
    1/15 of their difference (fourth order), which must be within ``rtol`` of P's scale. The gains
    are sampled at the stage times. Beyond 2^18 steps scipy's adaptive DOP853 takes over.

    Parameters
    ----------
    problem : GameProblem
        A, B, F, M, R, P_T and T (its own gamma is not used).
    K : GainSchedule
        The policy ``u = -K(t) x``.
    gamma : float
        The attenuation level to certify (> 0).
    points : int
        Grid points of the output on [0, T].
    rtol : float
        Relative error asked of P (estimated from two successive step sizes).

    Returns
    -------
    Certificate
    """
    if not (math.isfinite(gamma) and gamma > 0):
        raise ParameterError(f"gamma: expected a positive number; found {gamma}")
    T = problem.T
    S = problem.F @ problem.F.T / gamma**2
    scale = max(1.0, float(np.linalg.norm(problem.P_T)), float(np.linalg.norm(problem.M)) * T)
    limit = ESCAPE_FACTOR * scale
    rate = np.linalg.norm(problem.A, 2) + np.linalg.norm(problem.B, 2) * float(np.max(np.linalg.norm(K.K, axis=(1, 2))))
    every = max(1, int(math.ceil(max(20.0, 2.0 * rate * T) / (points - 1))))
    prev = _rk4_pass(problem, K, S, (points - 1) * every, every, limit)
    while every <= 2**18 // (points - 1):
        every *= 2
        cur = _rk4_pass(problem, K, S, (points - 1) * every, every, limit)
        if _agree(prev, cur, every, rtol):
            return _certificate(problem, gamma, cur, every, points)
        prev = cur
    return _closed_loop_riccati_dop853(problem, K, gamma, points, rtol)


def _agree(coarse, fine, every: int, rtol: float) -> bool:
    """Two passes (the fine one with twice the steps) agree on the escape step and on P."""
    (Pc, kc), (Pf, kf) = coarse, fine
    steps_f = (Pf.shape[0] - 1) * every
    esc_c, esc_f = kc < steps_f // 2, kf < steps_f
    if esc_c != esc_f:
        return False
    if esc_f:
        return abs(2 * kc - kf) <= max(2, 0.01 * kf)
    return float(np.max(np.abs(Pc - Pf))) / 15.0 <= rtol * max(1.0, float(np.max(np.abs(Pf))))


def _certificate(problem: GameProblem, gamma: float, run, every: int, points: int) -> Certificate:
    """The certificate of one accepted pass (forward times; cut at the escape)."""
    P, done = run
    T = problem.T
    steps = (points - 1) * every
    tau = np.linspace(0.0, T, points)
    if done < steps:
        keep = done // every + 1
        return Certificate(gamma, False, T - done * T / steps, T - tau[:keep], P[:keep])
    return Certificate(gamma, True, None, T - tau, P)


def _closed_loop_riccati_dop853(problem: GameProblem, K: GainSchedule, gamma: float, points: int,
                                rtol: float) -> Certificate:
    """The same equation by scipy's adaptive DOP853 (stiff or very fast cases)."""
    A, B, F, M, R, T = problem.A, problem.B, problem.F, problem.M, problem.R, problem.T
    n = problem.n
    S = F @ F.T / gamma**2
    scale = max(1.0, float(np.linalg.norm(problem.P_T)), float(np.linalg.norm(M)) * T)
    limit = ESCAPE_FACTOR * scale

    def rhs(tau, v):
        P = v.reshape(n, n)
        Kt = K(T - tau)
        AK = A - B @ Kt
        PA = P @ AK
        return (PA + PA.T + M + Kt.T @ R @ Kt + P @ S @ P).ravel()

    def escape(tau, v):
        return limit - np.max(np.abs(v))

    escape.terminal = True
    tau = np.linspace(0.0, T, points)
    sol = solve_ivp(rhs, (0.0, T), problem.P_T.ravel(), method="DOP853", t_eval=tau, rtol=rtol,
                    atol=1e-12 * scale, events=escape)
    P = sol.y.T.reshape(-1, n, n)
    P = 0.5 * (P + np.swapaxes(P, 1, 2))
    t = T - sol.t
    hit = sol.status == 1 or not np.all(np.isfinite(P))
    if hit or sol.t.size < tau.size:
        t_esc = T - float(sol.t_events[0][0]) if sol.t_events and len(sol.t_events[0]) else float(t[-1])
        return Certificate(gamma, False, t_esc, t, P)
    return Certificate(gamma, True, None, t, P)


def certify(problem: GameProblem, K: GainSchedule, gamma: float | None = None, **kw) -> Certificate:
    """:func:`closed_loop_riccati` at the problem's gamma (or the one given)."""
    return closed_loop_riccati(problem, K, problem.gamma if gamma is None else gamma, **kw)


def smallest_certified_gamma(problem: GameProblem, K: GainSchedule, rtol: float = 1e-3,
                             gamma_max: float = 1e6, points: int = 401) -> float | None:
    """The least gamma the gain certifies on [0, T], by bisection on log(gamma) to ``rtol``.

    Certification is monotone in gamma (a larger gamma shrinks the ``gamma^-2 P F F' P`` term), so the
    certified set is ``[gamma_min, inf)``. Returns the upper end of the last bracket (a certified
    gamma), or None when not even ``gamma_max`` is certified.
    """
    hi = max(problem.gamma, 1e-6)
    while not closed_loop_riccati(problem, K, hi, points=points).certified:
        hi *= 4.0
        if hi > gamma_max:
            return None
    lo = hi / 4.0
    while closed_loop_riccati(problem, K, lo, points=points).certified:
        hi, lo = lo, lo / 4.0
        if lo < 1e-9:
            return hi
    while hi / lo > 1.0 + rtol:
        mid = math.sqrt(lo * hi)
        if closed_loop_riccati(problem, K, mid, points=points).certified:
            hi = mid
        else:
            lo = mid
    return hi


def _stage_times(T: float, dt: float) -> np.ndarray:
    """The four stage times of every Runge-Kutta step of ``dt`` on [0, T] (the last step shortened)."""
    steps = int(math.ceil(T / dt - 1e-9))
    t0 = np.arange(steps) * dt
    h = np.minimum(dt, T - t0)
    return np.stack([t0, t0 + 0.5 * h, t0 + 0.5 * h, t0 + h], axis=1).ravel()


def _simulate(problem: GameProblem, K: GainSchedule, gamma: float, x0, signals, dt: float,
              feedback: np.ndarray | None = None) -> np.ndarray:
    """The costs (3) of ``u = -K x`` from x0, one per disturbance.

    Classical Runge-Kutta on a fixed grid of step ``dt`` (the last step shortened to end at T), the
    cost integrated as one more state. ``signals`` are open-loop signals (``t -> (q,)``), each held
    over a step at its value at the step's start; ``feedback`` (stage times, q, n) instead makes the
    single disturbance ``d = G(t) x`` at every stage.
    """
    A, B, F, M, R, T = problem.A, problem.B, problem.F, problem.M, problem.R, problem.T
    g2 = gamma**2
    stage_t = _stage_times(T, dt)
    steps = stage_t.size // 4
    t0 = stage_t[0::4]
    h = np.minimum(dt, T - t0)
    Ks = K.sample(stage_t).reshape(steps, 4, *K.K.shape[1:])
    batch = 1 if feedback is not None else len(signals)
    held = None if feedback is not None else np.array([[np.asarray(s(tk), float).reshape(-1) for s in signals]
                                                       for tk in t0])
    G = None if feedback is None else feedback.reshape(steps, 4, *feedback.shape[1:])

    def f(X, k, j):
        U = -X @ Ks[k, j].T
        D = held[k] if G is None else X @ G[k, j].T
        dX = X @ A.T + U @ B.T + D @ F.T
        dc = 0.5 * (np.einsum("bi,ij,bj->b", X, M, X) + np.einsum("bi,ij,bj->b", U, R, U) - g2 * np.sum(D * D, 1))
        return dX, dc

    X = np.tile(np.asarray(x0, float), (batch, 1))
    c = np.zeros(batch)
    for k in range(steps):
        hk = h[k]
        k1, c1 = f(X, k, 0)
        k2, c2 = f(X + 0.5 * hk * k1, k, 1)
        k3, c3 = f(X + 0.5 * hk * k2, k, 2)
        k4, c4 = f(X + hk * k3, k, 3)
        X = X + hk / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        c = c + hk / 6.0 * (c1 + 2 * c2 + 2 * c3 + c4)
    return c + 0.5 * np.einsum("bi,ij,bj->b", X, problem.P_T, X)


def worst_case_cost(problem: GameProblem, K: GainSchedule, cert: Certificate, x0, dt: float = 2e-3) -> float:
    """The cost of the policy under its certificate's worst case ``d* = gamma^-2 F' P_K(t) x`` (a
    feedback, evaluated at every stage of the integrator), simulated; it should equal
    :meth:`Certificate.value`."""
    G = np.einsum("qi,sij->sqj", problem.F.T, cert.P_many(_stage_times(problem.T, dt))) / cert.gamma**2
    return float(_simulate(problem, K, cert.gamma, x0, None, dt, feedback=G)[0])


def sampled_costs(problem: GameProblem, K: GainSchedule, gamma: float, x0, signals, dt: float = 2e-3) -> list[float]:
    """The costs of the policy under open-loop disturbance signals (callables ``t -> (q,)``), each
    held over the integrator's steps of ``dt``, all simulated together."""
    return _simulate(problem, K, gamma, x0, list(signals), dt).tolist()
