"""The learners' update laws through their own code paths, against independent computations.

Toolbox checks: each runs the real compiled kernel of a learner (through its ``observe``) and
recomputes what the law must give with plain numpy written from the paper's equations here,
sharing no code with the kernel.

* ``laws.paper``: one sample of Algorithm 3 on a small random game (n = 2, m = 1, q = 1, the
  Legendre basis of three functions): the critic flow (35) with e_c1 and e_c2, the disturbance
  actor flow (37), the error gap (2) and the threshold (41); then a sample with a forced event and
  the control actor jump (36) and the held control (24).
* ``fixedpoint.control_actor`` / ``fixedpoint.disturbance_actor``: the truth loaded as weights at a
  time t* (critic Qbar*(t*), actors -K*(t*)' and L*(t*)') with the critic frozen: one sample of the
  real kernel with an event must leave both actors where they are.
* ``fixedpoint.critic`` (a finding): the same sample with the critic's flow on moves the critic off
  the truth (the printed (35) does not hold the saddle point).
* ``laws.consistent``: the consistent learner's replay buffer (normal equations accumulated by its
  kernel) against windowed sums of the recorded x, u, d, and the true map ``E -> (EA + A'E, EB, EF)``
  as the fixed point of its regression.
"""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult, truth_for
from rrtqx.learning.config import LearnerConfig

__all__ = ["check_paper_step", "check_actor_fixed_points", "check_critic_fixed_point", "check_consistent_buffer"]

TOL = 1e-9


def _vech2(U: np.ndarray) -> np.ndarray:
    """The doubled quadratic features of (20): U_i U_j, twice off the diagonal, upper triangle by rows."""
    N = U.size
    return np.array([U[i] * U[j] * (1.0 if i == j else 2.0) for i in range(N) for j in range(i, N)])


def _mat(w: np.ndarray, N: int) -> np.ndarray:
    """The kernel whose doubled features give 1/2 U'QU = w . phi(U): Q_ij = 2 w_ij."""
    Q = np.zeros((N, N))
    k = 0
    for i in range(N):
        for j in range(i, N):
            Q[i, j] = Q[j, i] = 2.0 * w[k]
            k += 1
    return Q


def _legendre3(t: float, T: float) -> np.ndarray:
    s = 2.0 * t / T - 1.0
    return np.array([1.0, s, 0.5 * (3 * s * s - 1)])


def _small_config(**kw) -> LearnerConfig:
    base = dict(n=2, m=1, q=1, M=np.array([[2.0, 0.3], [0.3, 1.0]]), R=np.array([[0.5]]), gamma=3.0,
                P_T=np.array([[0.4, 0.1], [0.1, 0.3]]), T=2.0, dt=0.01, alpha_c=5.0, alpha_a=0.7, alpha_d=2.0,
                beta=0.5, L=2.0, L1=1.0, bellman_window=0.01, probe_amplitude=0.0, init_scale=0.5,
                time_basis="legendre:3")
    base.update(kw)
    return LearnerConfig(**base)


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _expected_paper_step(cfg, Wc, Wa, Wd, x_prev, x, u, d, xhat, u_hold, dhat, t, C_prev=0.0):
    """Algorithm 3 for one sample after a reset (ring of zeros), written from (2), (35)-(37), (41)."""
    n, m, q, dt = cfg.n, cfg.m, cfg.q, cfg.dt
    N = n + m + q
    b = _legendre3(t, cfg.T)
    xm = 0.5 * (x + x_prev)
    C = C_prev + 0.5 * dt * (xm @ cfg.M @ xm + u @ cfg.R @ u - cfg.gamma**2 * d @ d)
    Phi = np.kron(b, _vech2(np.concatenate([x, u, d])))
    W = Wc.ravel()
    e1 = W @ Phi + C                                     # e_c1 with the ring's zeros one window back
    e2 = 0.5 * x @ cfg.P_T @ x - W @ Phi                 # e_c2 at every sample
    grad = Phi * e1 / (1 + Phi @ Phi) ** 2 - Phi * e2 / (1 + Phi @ Phi) ** 2  # descent sign on e_c2
    W1 = W - cfg.alpha_c * dt * grad
    p = N * (N + 1) // 2
    Q = _mat(sum(b[k] * W1[k * p:(k + 1) * p] for k in range(3)), N)
    Kc = np.linalg.solve(cfg.R, Q[n:n + m, :n])
    Lc = Q[n + m:, :n] / cfg.gamma**2
    Ga = np.einsum("k,kij->ji", b, Wa)                   # W_a' mu(t), m x n
    Gd = np.einsum("k,kij->ji", b, Wd)
    lM, lR = np.linalg.eigvalsh(cfg.M)[0], np.linalg.eigvalsh(cfg.R)
    gap = float((xhat - x) @ (xhat - x))
    thr = ((1 - cfg.beta**2) * lM * x @ x + lR[0] * u_hold @ u_hold - cfg.gamma**2 * dhat @ dhat) / (
        4 * lR[-1] * (cfg.L**2 + cfg.L1**2))
    event = gap >= cfg.upper_bar * thr
    Wa1, u1 = Wa.copy(), u_hold.copy()
    if event:
        ea = (Ga + Kc) @ x                               # e_a of (36) with Q_uu = R
        Wa1 = Wa - cfg.alpha_a * np.einsum("k,i,j->kij", b, x, ea) / (1 + (b @ b) * (x @ x))
        u1 = np.einsum("k,kij->ji", b, Wa1) @ x
    ed = Gd @ x - Lc @ x                                 # e_d of (37) with Q_dd = -gamma^2
    Wd1 = Wd - cfg.alpha_d * dt * np.einsum("k,i,j->kij", b, x, ed) / (1 + (b @ b) * (x @ x))
    return {"Wc": W1, "Wd": Wd1, "Wa": Wa1, "u_hold": u1, "d_hat": np.einsum("k,kij->ji", b, Wd1) @ x,
            "gap": gap, "threshold": thr, "event": event, "C": C}


def _paper_sample(lrn, x_prev, x, u, d, force_event: bool):
    lrn.buf_full[:] = True  # no recordData: the buffer laws are checked by remark5 and the tests
    lrn.reset(x_prev[None].copy(), 0.0)
    if force_event:
        lrn.xhat[:] = x_prev + 50.0
    before = {"Wc": lrn.Wc[0].copy(), "Wa": lrn.Wa[0].copy(), "Wd": lrn.Wd[0].copy(), "xhat": lrn.xhat[0].copy(),
              "u_hold": lrn.u_hold[0].copy(), "d_hat": lrn.d_hat[0].copy()}
    lrn.observe(x[None], u[None], d[None])
    return before


def check_paper_step(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """One sample of the paper's kernel against (2), (35)-(37), (41) recomputed here (a toolbox check)."""
    from rrtqx.learning.paper import PaperLearner

    cfg = _small_config()
    rng = np.random.default_rng(seed)
    x_prev = rng.normal(size=2)
    u, d = rng.normal(size=1), rng.normal(size=1)
    errs = {}
    for force in (False, True):
        x = x_prev + (rng.normal(size=2) if force else 1e-3 * rng.normal(size=2))  # flow: no event; event: forced
        lrn = PaperLearner(cfg, batch=1, rng=np.random.default_rng(seed + 1))
        bef = _paper_sample(lrn, x_prev, x, u, d, force)
        exp = _expected_paper_step(cfg, bef["Wc"], bef["Wa"], bef["Wd"], x_prev, x, u, d, bef["xhat"],
                                   bef["u_hold"], bef["d_hat"], cfg.dt)
        tag = "event" if force else "flow"
        errs[f"{tag}.critic"] = _rel(lrn.Wc[0].ravel(), exp["Wc"])
        errs[f"{tag}.disturbance_actor"] = _rel(lrn.Wd[0], exp["Wd"])
        errs[f"{tag}.d_hat"] = _rel(lrn.d_hat[0], exp["d_hat"])
        errs[f"{tag}.gap"] = _rel(lrn.gap[0], exp["gap"])
        errs[f"{tag}.threshold"] = _rel(lrn.threshold[0], exp["threshold"])
        errs[f"{tag}.control_actor"] = _rel(lrn.Wa[0], exp["Wa"])
        errs[f"{tag}.u_hold"] = _rel(lrn.u_hold[0], exp["u_hold"])
        if bool(lrn.event_mask[0]) != bool(exp["event"]) or (force and not exp["event"]):
            errs[f"{tag}.event"] = 1.0
    worst = max(errs.values())
    bad = [k for k, v in errs.items() if v > TOL]
    return CheckResult("laws.paper", "(2), (35), (36), (37), (41); Algorithm 3",
                       "one sample of the paper's compiled kernel gives what the printed laws give",
                       measured=errs, threshold=TOL, verdict="PASS" if not bad else "FAIL",
                       evidence=(f"a random game n = 2, m = 1, q = 1 with the Legendre basis of 3 functions, one sample of "
                                 f"flow and one with a forced event: largest relative difference {worst:.2g}"
                                 + (f"; differs: {', '.join(bad)}" if bad else "")))


def _truth_loaded(sol, t_star: float, cfg: LearnerConfig, seed: int):
    """A paper learner on the constant basis whose weights are the truth at t*."""
    from rrtqx.learning.basis import QuadraticFeatures
    from rrtqx.learning.paper import PaperLearner
    from rrtqx_verify.checks.compare import true_kernel

    lrn = PaperLearner(cfg, batch=1, rng=np.random.default_rng(seed))
    Q = true_kernel(sol, np.array([t_star]))[0]
    lrn.Wc[0, 0] = QuadraticFeatures(cfg.N).kernel_to_weights(Q)
    lrn.Wa[0, 0] = -sol.K_at(t_star).T
    lrn.Wd[0, 0] = sol.L_at(t_star).T
    return lrn


def _truth_sample(scenario_name: str, seed: int, alpha_c: float, alpha_a: float, alpha_d: float):
    sc, sol = truth_for(scenario_name)
    p = sol.problem
    rng = np.random.default_rng(seed)
    t_star = float(rng.uniform(0.2, 0.8) * p.T)
    cfg = LearnerConfig(n=p.n, m=p.m, q=p.q, M=p.M, R=p.R, gamma=p.gamma, P_T=p.P_T, T=p.T, dt=1e-3,
                        alpha_c=alpha_c, alpha_a=alpha_a, alpha_d=alpha_d, beta=sc.trigger.beta, L=sc.trigger.L,
                        L1=sc.trigger.L1, probe_amplitude=0.0)
    lrn = _truth_loaded(sol, t_star, cfg, seed)
    x_prev = rng.normal(size=p.n)
    x = x_prev + 1e-3 * rng.normal(size=p.n)
    u, d = sol.u_star(t_star, x_prev), rng.normal(size=p.q)
    bef = _paper_sample(lrn, x_prev, x, u, d, force_event=True)
    return sol, lrn, bef, t_star


def check_actor_fixed_points(scenario_name: str = DEFAULT_GAME, seed: int = 0):
    """The truth loaded into the real kernel, critic frozen: (36) and (37) leave the actors in place."""
    sol, lrn, bef, t_star = _truth_sample(scenario_name, seed, alpha_c=0.0, alpha_a=0.8, alpha_d=3.0)
    da = _rel(lrn.Wa[0], bef["Wa"])
    dd = _rel(lrn.Wd[0], bef["Wd"])
    fired = bool(lrn.events[0])
    ca = CheckResult("fixedpoint.control_actor", "(36), (21)", "the control actor law (36) holds the truth as its fixed point",
                     measured=da, threshold=TOL, verdict="PASS" if (da <= TOL and fired) else "FAIL",
                     evidence=(f"the paper's compiled kernel with W_c = Qbar*(t*), W_a' mu = -K*(t*), W_d' xi = L*(t*) at "
                               f"t* = {t_star:.3f} and a forced event: the jump moves W_a by {da:.2g} (relative)"
                               + ("" if fired else "; the event did not fire: nothing evaluated")))
    dc = CheckResult("fixedpoint.disturbance_actor", "(37), (22)",
                     "the disturbance actor law (37) holds the truth as its fixed point",
                     measured=dd, threshold=TOL, verdict="PASS" if dd <= TOL else "FAIL",
                     evidence=f"the same sample: the flow moves W_d by {dd:.2g} (relative)")
    return ca, dc


def check_critic_fixed_point(scenario_name: str = DEFAULT_GAME, seed: int = 0) -> CheckResult:
    """The truth loaded into the real kernel, critic flowing: how far (35) moves it (a finding)."""
    sol, lrn, bef, t_star = _truth_sample(scenario_name, seed, alpha_c=90.0, alpha_a=0.0, alpha_d=0.0)
    W0 = bef["Wc"].ravel()
    rate = float(np.linalg.norm(lrn.Wc[0].ravel() - W0) / (90.0 * 1e-3 * max(np.linalg.norm(W0), 1e-300)))
    return CheckResult("fixedpoint.critic", "(35), (26), (27), (31)", "the critic law (35) holds the truth as its fixed point",
                       measured=rate, threshold=TOL, verdict="PASS" if rate <= TOL else "FAIL",
                       evidence=(f"the paper's compiled kernel with the truth loaded at t* = {t_star:.3f}: one sample of (35) "
                                 f"moves W_c at a relative rate {rate:.3g} per unit of alpha_c dt (e_c1 holds at the truth only "
                                 f"along u = u*, d = d*; e_c2 imposes 1/2 x'P(T)x at every t)"))


def check_consistent_buffer(scenario_name: str = "rover-di-game", seed: int = 0) -> CheckResult:
    """The consistent learner's normal equations against windowed sums, and the true map as their fixed point."""
    from rrtqx.sim.game import run_game

    sc, sol = truth_for(scenario_name)
    p = sol.problem
    run = run_game(sc, "consistent", 1, seed=seed)
    lrn = run.learner_obj
    X, U, D, h = run.x, run.u, run.d, np.diff(run.t)
    n = p.n
    iu, ju = np.triu_indices(n)
    dbl = np.where(iu == ju, 1.0, 2.0)
    G = np.zeros_like(lrn.G[0])
    Hs = np.zeros_like(lrn.Hs[0])
    w = lrn.spw
    for a in range(0, len(U), w):
        b = min(a + w, len(U))
        xm = 0.5 * (X[a:b] + X[a + 1:b + 1])
        th = np.concatenate([0.5 * np.sum(h[a:b, None] * xm[:, iu] * xm[:, ju] * dbl, axis=0),
                             np.einsum("s,si,sj->ij", h[a:b], xm, U[a:b]).ravel(),
                             np.einsum("s,si,sj->ij", h[a:b], xm, D[a:b]).ravel()])
        dphi = 0.5 * dbl * (X[b, iu] * X[b, ju] - X[a, iu] * X[a, ju])
        c = 1.0 / np.sum(h[a:b] * np.sum(xm**2, axis=1))
        G += c * np.outer(th, th)
        Hs += c * np.outer(th, dphi)
    e_buf = max(_rel(lrn.G[0], G), _rel(lrn.Hs[0], Hs))
    # the true map vech(E) -> [vech(EA + A'E); vec(EB); vec(EF)], from the model
    Lt = np.zeros_like(lrn.Hs[0])
    for a in range(len(iu)):
        E = np.zeros((n, n))
        E[iu[a], ju[a]] = E[ju[a], iu[a]] = 1.0
        H = E @ p.A + p.A.T @ E
        Lt[:, a] = np.concatenate([H[iu, ju], (E @ p.B).ravel(), (E @ p.F).ravel()])
    Y = lrn.Y[0]
    res = float(np.sqrt(max(np.trace(Y) - 2 * np.sum(Lt * lrn.Hs[0]) + np.sum(Lt * (lrn.G[0] @ Lt)), 0.0) / np.trace(Y)))
    sol_c = lrn.solutions[0]
    map_err = float(np.linalg.norm(sol_c.Lmap - Lt) / np.linalg.norm(Lt)) if sol_c is not None and sol_c.ok else None
    ok = e_buf <= 1e-9 and res <= 1e-4 and map_err is not None and map_err <= 1e-3
    return CheckResult("laws.consistent", "the consistent learner's critic (rrtqx.learning.hamiltonian)",
                       "the consistent learner's replay buffer is the integral Hamiltonian identity of the recorded data, "
                       "with the true map as its fixed point",
                       measured={"buffer_vs_windowed_sums": e_buf, "true_map_residual": res, "learned_map_error": map_err},
                       threshold={"buffer": 1e-9, "residual": 1e-4, "map": 1e-3}, verdict="PASS" if ok else "FAIL",
                       evidence=(f"one episode on {sc.name}: the kernel's normal equations match windowed sums of the recorded "
                                 f"x, u, d to {e_buf:.2g}; the true map leaves a relative residual {res:.2g}; the learned map "
                                 f"is {map_err if map_err is None else f'{map_err:.2g}'} from it"))
