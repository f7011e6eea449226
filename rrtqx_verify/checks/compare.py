"""The learned weights against the model-based ground truth, on a single game.

* gain errors: the time average over [0, T] of ``||K_hat(t) - K*(t)||_F / ||K*(t)||_F`` and the
  integrated form ``mean ||K_hat - K*|| / mean ||K*||``, for the control actor, the gain read off
  the critic, and the disturbance actor against ``L*(t)``; the critic's kernel against Qbar*(t)
  of (20);
* the projection floor: the same error for the least-squares fit of the learner's time basis to
  the true gain, which no learner with that basis can beat;
* fixed-point residuals: each update law with the ground truth plugged in, along the recorded
  trajectory. A law whose residual at the truth is not zero cannot converge to the truth.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rrtqx.sim.game import GameRun
from rrtqx.learning.basis import parse_time_basis
from rrtqx.problem import GameProblem
from rrtqx_verify.truth.riccati import RiccatiSolution

__all__ = ["gain_errors", "true_kernel", "projection_floor", "fixed_point_residuals", "compare_run"]


def gain_errors(K_hat: np.ndarray, K_star: np.ndarray) -> tuple[float, float]:
    """(time-averaged relative error, integrated error) of a gain history against the truth.

    Parameters
    ----------
    K_hat, K_star : ndarray, shape (N, a, b)
        Learned and true gains on a uniform time grid.
    """
    num = np.linalg.norm(K_hat - K_star, axis=(1, 2))
    den = np.linalg.norm(K_star, axis=(1, 2))
    return float(np.mean(num / np.maximum(den, 1e-300))), float(np.mean(num) / max(np.mean(den), 1e-300))


def true_kernel(sol: RiccatiSolution, t: np.ndarray) -> np.ndarray:
    """Qbar*(t) of (20): [[Pdot + P + M + PA + A'P, PB, PF], [B'P, R, 0], [F'P, 0, -gamma^2 I]].

    Parameters
    ----------
    sol : RiccatiSolution
        The ground truth.
    t : ndarray
        Times.
    """
    p = sol.problem
    P = sol.P_at(t)
    Pd = sol.Pdot_at(t)
    n, m, q = p.n, p.m, p.q
    Q = np.zeros(P.shape[:-2] + (n + m + q, n + m + q))
    PA = P @ p.A
    Q[..., :n, :n] = Pd + P + p.M + PA + np.swapaxes(PA, -1, -2)
    Q[..., :n, n:n + m] = P @ p.B
    Q[..., n:n + m, :n] = np.swapaxes(P @ p.B, -1, -2)
    Q[..., :n, n + m:] = P @ p.F
    Q[..., n + m:, :n] = np.swapaxes(P @ p.F, -1, -2)
    Q[..., n:n + m, n:n + m] = p.R
    Q[..., n + m:, n + m:] = -p.gamma**2 * np.eye(q)
    return Q


def projection_floor(G_star: np.ndarray, t: np.ndarray, basis_spec: str, T: float) -> tuple[float, float]:
    """Gain errors of the best least-squares fit of ``span b(t)`` to a true gain history.

    Parameters
    ----------
    G_star : ndarray (N, a, b)
        The true gain on the grid ``t``.
    t : ndarray (N,)
        Uniform grid on [0, T].
    basis_spec : str
        The learner's time basis (``"constant"`` or ``"legendre:K"``).
    T : float
        Horizon.
    """
    b = parse_time_basis(basis_spec, T)(t)
    Y = G_star.reshape(len(t), -1)
    W = np.linalg.lstsq(b, Y, rcond=None)[0]
    return gain_errors((b @ W).reshape(G_star.shape), G_star)


def fixed_point_residuals(run: GameRun, sol: RiccatiSolution, actor_sign: float = 1.0,
                          disturbance_sign: float = 1.0) -> dict[str, Any]:
    """Each update law of the paper's learner evaluated with the ground truth plugged in.

    Along the recorded last episode (x, u, d), with the weights set to the truth (critic kernel
    Qbar*(t), actors K*(t), L*(t)):

    * ``critic_e_c1``: RMS of e_c1 over the Bellman window, relative to the RMS of the window's
      running cost. Non-zero because the integral Bellman equation (26) holds for Q* only along
      u = u* and d = d*: the residual is ``int (Q* - V*) dt + [Q* - V*]`` with
      ``Q* - V* = 1/2 |u - u*|_R^2 - 1/2 gamma^2 |d - d*|^2``.
    * ``critic_e_c2``: RMS of e_c2 = 1/2 x'P(T)x - Q*(x, u, d, t) relative to RMS Q*; (27) holds only
      at t = T, the paper's law imposes it at every t.
    * ``critic_e_buff``: RMS of the buffer error with dQ*/dx in place of dV/dx, relative to the RMS of
      its first term.
    * ``control_actor_e_a`` and ``disturbance_actor_e_d``: e_a and e_d with the truth; zero up to the
      integration error, so the actor laws hold the truth as a fixed point given the true critic.

    Parameters
    ----------
    run : GameRun
        A recorded game (uses t, x, u, d).
    sol : RiccatiSolution
        The ground truth on [0, T].
    actor_sign, disturbance_sign : float
        Sign of the target term of e_a and e_d (+1 as printed). A test flips one to show the
        check can fail.
    """
    p = sol.problem
    n, m = p.n, p.m
    t, x, u, d = run.t, run.x, run.u, run.d
    dt = t[1] - t[0]
    N = len(u)
    tt = t[1:N + 1]
    xs = x[1:N + 1]
    Q = true_kernel(sol, tt)
    U = np.concatenate([xs, u, d], axis=1)
    Qv = 0.5 * np.einsum("si,sij,sj->s", U, Q, U)
    # running cost and windows
    xm = 0.5 * (x[:-1] + x[1:])
    r = (np.einsum("si,ij,sj->s", xm, p.M, xm) + np.einsum("si,ij,sj->s", u, p.R, u)
         - p.gamma**2 * np.einsum("si,si->s", d, d))
    Cc = np.concatenate([[0.0], np.cumsum(0.5 * r * dt)])
    w = 10
    idx = np.arange(w, N)
    e1 = Qv[idx] - Qv[idx - w] + (Cc[idx + 1] - Cc[idx + 1 - w])
    ref1 = np.sqrt(np.mean((Cc[idx + 1] - Cc[idx + 1 - w]) ** 2))
    e2 = 0.5 * np.einsum("si,ij,sj->s", xs, p.P_T, xs) - Qv
    # buffer error with dQ*/dx and dQ*/dt (the model-based derivative of x)
    xdot = xs @ p.A.T + u @ p.B.T + d @ p.F.T
    dQdx = np.einsum("sij,sj->si", Q[:, :n, :], U)
    h = 1e-5
    Qp = true_kernel(sol, np.minimum(tt + h, p.T))
    Qm = true_kernel(sol, np.maximum(tt - h, 0.0))
    dQdt = 0.5 * np.einsum("si,sij,sj->s", U, (Qp - Qm), U) / (np.minimum(tt + h, p.T) - np.maximum(tt - h, 0.0))
    Dm = np.zeros((n + m + p.q, n + m + p.q))
    Dm[:n, :n], Dm[n:n + m, n:n + m], Dm[n + m:, n + m:] = p.M, p.R, -p.gamma**2 * np.eye(p.q)
    first = 0.5 * np.einsum("si,ij,sj->s", U, Dm, U)
    Kt = sol.K_at(tt)
    uc = -np.einsum("smn,sn->sm", Kt, xs)
    du = uc - u
    eb = first + np.einsum("si,si->s", dQdx, xdot) + dQdt - 0.5 * np.einsum("si,ij,sj->s", du, p.R, du)
    # actors with the truth: e_a = -K* x + R^-1 Q*_ux x, e_d = L* x + Q_dd^-1 Q*_dx x
    ea = -np.einsum("smn,sn->sm", Kt, xs) + actor_sign * np.einsum("ij,sjk,sk->si", np.linalg.inv(p.R),
                                                                    Q[:, n:n + m, :n], xs)
    ed = (np.einsum("sqn,sn->sq", sol.L_at(tt), xs)
          - disturbance_sign * np.einsum("sqn,sn->sq", Q[:, n + m:, :n], xs) / p.gamma**2)
    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))  # noqa: E731
    return {
        "critic_e_c1": rms(e1) / max(ref1, 1e-300),
        "critic_e_c2": rms(e2) / max(rms(Qv), 1e-300),
        "critic_e_buff": rms(eb) / max(rms(first), 1e-300),
        "control_actor_e_a": rms(ea) / max(rms(uc), 1e-300),
        "disturbance_actor_e_d": rms(ed) / max(rms(np.einsum("sqn,sn->sq", sol.L_at(tt), xs)), 1e-300),
    }


def compare_run(run: GameRun, sol: RiccatiSolution, basis_spec: str) -> dict[str, Any]:
    """All comparisons of a recorded game against the truth (the keys of ``rrtqx-verify learn``).

    Parameters
    ----------
    run : GameRun
        The recorded game.
    sol : RiccatiSolution
        Ground truth.
    basis_spec : str
        The time basis of the learner (for the projection floor).
    """
    p: GameProblem = sol.problem
    t = run.t_w
    Ks, Ls = sol.K_at(t), sol.L_at(t)
    ga = gain_errors(run.K_actor, Ks)
    gc = gain_errors(run.K_critic, Ks)
    gd = gain_errors(run.L_actor, Ls)
    Qs = true_kernel(sol, t)
    kern = gain_errors(run.kernel, Qs)
    floor = projection_floor(Ks, t, basis_spec, p.T)
    floor_d = projection_floor(Ls, t, basis_spec, p.T)
    return {
        "gain_error": ga[0],
        "gain_error_integrated": ga[1],
        "critic_gain_error": gc[0],
        "critic_gain_error_integrated": gc[1],
        "disturbance_gain_error": gd[0],
        "disturbance_gain_error_integrated": gd[1],
        "critic_kernel_error": kern[0],
        "projection_floor": floor[0],
        "projection_floor_integrated": floor[1],
        "projection_floor_disturbance": floor_d[0],
        "fixed_point_residuals": fixed_point_residuals(run, sol),
    }
