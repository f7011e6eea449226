"""Random well-posed games for measuring how the learners generalise (benchmarks and tests).

:func:`random_game` draws a game of (1), (3) and wraps it in a :class:`~rrtqx.scenario.Scenario`
with the tables a learner needs. The draw (documented so that a share measured on it means
something):

* sizes n in 2..5, m in 1..3, q in 1..2;
* (A, B) controllable by construction (a companion form under a random orthogonal similarity,
  the extra input columns random), A scaled to a spectral radius ``w0`` log-uniform in [0.3, 3]
  rad/s and shifted to a spectral abscissa of ``a w0``: ``a`` in [-1, -0.05] (stable) or
  [0.05, 0.4] (open-loop unstable), alternating with the seed; B scaled by a factor log-uniform in
  [0.05, 5] (the rover (44) has 0.025); F Gaussian;
* M, R, P(T) random symmetric positive definite; T uniform in [3, 10] s (not a multiple of dt);
* gamma = c max(gamma_T, gamma*), c uniform in [1.5, 3] (gamma* by Hamiltonian bisection, gamma_T by
  the conjugate-point test of :mod:`rrtqx_verify.truth.gamma`);
* x0 - x_r of norm uniform in [1, 5]; a disturbance that excites L: independent uniform values on
  every channel held for ``hold`` in [0.1, 0.5] s, of amplitude ``U(0.5, 1) |L*(0) (x0 - x_r)|``
  (the size of the worst-case disturbance at the start);
* the trigger of Section VI-B (beta = 0.9, upper bar 0.95), ``L = 1.1 max_t ||K*(t)||`` (Fact 1, a
  choice of the verification wing, as ``rrtqx-verify gains --suggest`` makes it) and
  ``L1 = 0.9 beta sqrt(lmin(M) / (2 lmax(R)))`` (the formula of Section VI-A, inside (42)); the
  alphas of the paper; dt = 1e-3.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import ortho_group

from rrtqx.problem import GameProblem
from rrtqx.scenario import DisturbanceSpec, GameSpec, LearningSpec, Scenario, TriggerSpec
from rrtqx_verify.truth.gamma import gamma_horizon, gamma_star_hamiltonian
from rrtqx_verify.truth.riccati import solve_riccati

__all__ = ["random_game", "state_rms"]


def _spd(rng: np.random.Generator, n: int, floor: float = 0.2, scale: float = 1.0) -> np.ndarray:
    W = rng.normal(size=(n, n))
    return scale * (W @ W.T / n + floor * np.eye(n))


def _plant(rng: np.random.Generator, n: int, m: int, unstable: bool):
    coeffs = rng.uniform(-2.0, 2.0, size=n)
    Ac = np.zeros((n, n))
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = coeffs
    Q = ortho_group.rvs(n, random_state=rng)
    bc = np.zeros((n, 1))
    bc[-1, 0] = 1.0
    A = Q @ Ac @ Q.T
    B = np.hstack([Q @ bc, rng.normal(size=(n, m - 1))]) if m > 1 else Q @ bc
    w0 = float(np.exp(rng.uniform(np.log(0.3), np.log(3.0))))
    A = A / max(1e-9, float(np.max(np.abs(np.linalg.eigvals(A))))) * w0
    a = rng.uniform(0.05, 0.4) if unstable else -rng.uniform(0.05, 1.0)
    A = A - (float(np.max(np.linalg.eigvals(A).real)) - a * w0) * np.eye(n)
    b_scale = float(np.exp(rng.uniform(np.log(0.05), np.log(5.0))))
    return A, B * b_scale, {"w0": w0, "abscissa": a * w0, "b_scale": b_scale}


def random_game(seed: int) -> tuple[Scenario, dict]:
    """A random well-posed game as a scenario, and a record of how it was drawn.

    Parameters
    ----------
    seed : int
        Seed of the draw; odd seeds are open-loop unstable, even seeds stable.

    Returns
    -------
    (Scenario, dict)
    """
    rng = np.random.default_rng(seed)
    n, m, q = int(rng.integers(2, 6)), int(rng.integers(1, 4)), int(rng.integers(1, 3))
    unstable = bool(seed % 2)
    A, B, info = _plant(rng, n, m, unstable)
    F = rng.normal(size=(n, q))
    T = float(rng.uniform(3.0, 10.0))
    M, R, P_T = _spd(rng, n), _spd(rng, m), _spd(rng, n, scale=0.5)
    p = GameProblem(A=A, B=B, F=F, M=M, R=R, gamma=1e3, P_T=P_T, T=T)
    g_star, g_T = gamma_star_hamiltonian(p), gamma_horizon(p)
    gamma = float(rng.uniform(1.5, 3.0) * max(g_star, g_T))
    p = p.with_(gamma=gamma)
    x0 = rng.normal(size=n)
    x0 *= rng.uniform(1.0, 5.0) / np.linalg.norm(x0)
    sol = solve_riccati(p, np.linspace(0.0, T, 401), backend="auto")
    K_max = float(np.max(np.linalg.norm(sol.K_at(sol.t), ord=2, axis=(1, 2))))
    d_amp = float(rng.uniform(0.5, 1.0) * np.linalg.norm(sol.L_at(0.0) @ x0))
    hold = float(rng.uniform(0.1, 0.5))
    beta = 0.9
    lm, lR = np.linalg.eigvalsh(M), np.linalg.eigvalsh(R)
    L1 = 0.9 * beta * np.sqrt(lm[0] / (2.0 * lR[-1]))
    sc = Scenario(
        name=f"random-{seed}", problem=p,
        disturbance=DisturbanceSpec(kind="uniform", amplitude=d_amp, hold=hold),
        game=GameSpec(x0=x0, x_r=np.zeros(n), dt=1e-3),
        learning=LearningSpec(alpha_c=90.0, alpha_a=0.8, alpha_d=3.0),
        trigger=TriggerSpec(beta=beta, L=1.1 * K_max, L1=float(L1)),
        description="a random well-posed game (rrtqx_verify.checks.randomgames)", source=f"random:{seed}")
    info.update(seed=seed, n=n, m=m, q=q, unstable=unstable, T=T, gamma=gamma, gamma_star=g_star, gamma_T=g_T,
                disturbance_amplitude=d_amp, hold=hold)
    return sc, info


def state_rms(scenario: Scenario, seed: int) -> np.ndarray:
    """Per state, the RMS of the true state over the game's exact first episode (consistent learner): the
    scale that noise levels given as a fraction of the state's RMS refer to."""
    from rrtqx.sim.game import run_game

    run = run_game(scenario, learner="consistent", episodes=1, seed=seed)
    return np.sqrt(np.mean(run.x**2, axis=0))
