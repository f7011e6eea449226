"""A consistent, off-policy learner of the finite-horizon game (``learner = "consistent"``).

Our own contribution beside the paper's learner (:mod:`rrtqx.learning.paper`), keeping its
event-triggered control actor, its flowing disturbance actor, its trigger (41) and its model-free
wall; only the critic changes.

**Why the paper's critic cannot converge to the truth.** Its integral Bellman error e_c1 holds at
the truth only along ``u = u*`` and ``d = d*`` (the residual is ``int (Q* - V*)`` plus the change
of ``Q* - V* = 1/2|u - u*|_R^2 - 1/2 gamma^2 |d - d*|^2``), e_c2 forces ``Qhat(t) = 1/2 x'P(T)x`` at
every t, and the buffer errors use ``dQ/dx`` in place of ``dV/dx``. See
:func:`rrtqx_verify.compare.fixed_point_residuals`.

**The off-policy integral HJI used here.** Along any trajectory of (1), whatever u and d are
applied, with ``V_i = 1/2 x' P_i(t) x`` the value of the policies ``u = -K_i x``, ``d = L_i x``,
and ``v = u + K_i x``, ``w = d - L_i x``:

    1/2 x'P_{i+1}x |_{t1}^{t2} - int (R v)' K_{i+1} x dt - gamma^2 int w' L_{i+1} x dt
        = -1/2 int x'(M + K_i'R K_i - gamma^2 L_i'L_i) x dt,

where ``K_{i+1} = R^-1 B'P_{i+1}`` and ``L_{i+1} = gamma^-2 F'P_{i+1}`` (derivation: write
``x' = (A - BK_i + FL_i)x + Bv + Fw`` and use the Lyapunov ODE of the evaluated policies). It is
linear in ``(P_{i+1}, K_{i+1}, L_{i+1})``, needs no A, B, F, holds for any applied u and measured d
(off-policy), and its fixed point is the game Riccati solution (simultaneous policy iteration,
Newton's method on (11)). ``P(T) = P_T`` is imposed exactly as an equality constraint.

**Time basis.** ``vech(P(t))``, K(t) and L(t) are expanded on Legendre polynomials of degree
< ``K`` in ``2t/T - 1`` (``time_basis = "legendre:K"``, default K = 11: the projection floor of the
gain on paper-vi-b-game is then about 7e-4; L(t) uses the first 6, since only the measured d
excites it, see ``rrtqx-verify learn``).

**Data and solver.** The replay buffer keeps every sample of every episode; windows of
``window`` seconds give one equation each. Per window the moments ``int b_k b_l x x'``,
``int b_k u x'`` and ``int b_k d x'`` are computed once (midpoint rule over the samples, exact
for the zero-order-hold inputs up to O(dt^2)), so each policy-iteration step is a small
least-squares problem with scaled columns, solved through its KKT system with the terminal
constraint. The critic is solved at the end of every episode.

**Excitation.** B is small in (44) (0.025), so the probing signal is a sum of sinusoids of
amplitude ``probe_amplitude`` (default 100, i.e. about 2.5 m/s^2 of acceleration) on every input,
in every episode but the last of a multi-episode run.

**Actors.** Both keep the structure of (36) and (37) with the error taken over the whole horizon
instead of at the current state: at an event the control actor jumps by the gradient of
``1/2 sum_k ||W_a[k] - W_a*[k]||^2`` (proportional to ``int ||W_a' mu(t) + K_hat(t)||_F^2 dt`` for the
Legendre basis), ``W_a+ = W_a - alpha_a (W_a - W_a*)``; between events it is constant. The
disturbance actor flows by ``dW_d/dt = -alpha_d (W_d - W_d*)``. The targets come from the critic,
which is fixed during an episode.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from rrtqx.errors import ParameterError, SolverFailure
from rrtqx.learning.basis import QuadraticFeatures, TimeBasis, parse_time_basis
from rrtqx.learning.config import LearnerConfig
from rrtqx.learning.trigger import TriggerConstants

__all__ = ["ConsistentLearner"]

DEFAULT_BASIS = "legendre:11"
DEFAULT_WINDOW = 0.02
DEFAULT_PROBE = 100.0
DEFAULT_DISTURBANCE_BASIS = 6
PI_ITERATIONS = 12
EARLY_PI_ITERATIONS = 12  # capping it changes the fixed point reached in the weak directions (rank-deficient data)
PI_TOL = 1e-6
#: Tikhonov weight (relative to the mean eigenvalue of the scaled normal matrix).
RIDGE = 1e-12


class ConsistentLearner:
    """Off-policy policy-iteration critic with the paper's event-triggered actors (batch of 1).

    Parameters
    ----------
    config : LearnerConfig
        Design constants. ``config.extra`` may set ``window`` (seconds), ``probe_amplitude``.
    batch : int
        Must be 1.
    rng : numpy.random.Generator, optional
        Random initial actor weights and probing phases.
    beta : float, optional
        Bandwidth parameter (default ``config.beta``).
    """

    name = "consistent"

    def __init__(self, config: LearnerConfig, batch: int = 1, rng: np.random.Generator | None = None, beta=None):
        if batch != 1:
            raise ParameterError(f"batch: the consistent learner runs one game at a time; found {batch}")
        self.cfg = config
        self.B = 1
        self.rng = rng if rng is not None else np.random.default_rng(0)
        c = config
        self.n, self.m, self.q, self.N = c.n, c.m, c.q, c.N
        spec = c.time_basis if c.time_basis != "constant" else DEFAULT_BASIS
        self.basis: TimeBasis = parse_time_basis(spec, c.T)
        self.K = self.basis.K
        self.M, self.R = np.asarray(c.M, float), np.asarray(c.R, float)
        self.R_inv = np.linalg.inv(self.R)
        self.P_T = np.asarray(c.P_T, float)
        self.gamma2 = float(c.gamma) ** 2
        self.beta = float(c.beta if beta is None else beta)
        self.trig = TriggerConstants(self.M, self.R, c.gamma, self.beta, c.L, c.L1, c.upper_bar)
        self.window = float(c.extra.get("window", DEFAULT_WINDOW))
        #: number of basis functions of L(t) (the disturbance gain is excited only by the measured d)
        self.K_L = int(c.extra.get("disturbance_basis", DEFAULT_DISTURBANCE_BASIS))
        self.probe_amplitude = float(c.extra.get("probe_amplitude", DEFAULT_PROBE))
        self.dt = c.dt
        self.xfeat = QuadraticFeatures(self.n, "features")
        self.nP = self.xfeat.p
        self.init_scale = c.init_scale
        s = 0.1 * c.init_scale
        self.Wa = s * self.rng.standard_normal((self.K, self.n, self.m))
        self.Wd = s * self.rng.standard_normal((self.K, self.n, self.q))
        # critic: P(t) = sum_k b_k P_k, K(t), L(t); start from zero gains
        self.WP = np.zeros((self.K, self.n, self.n))
        self.WP[0] = self.P_T
        self.WK = np.zeros((self.K, self.m, self.n))
        self.WL = np.zeros((self.K, self.q, self.n))
        self.solved = False
        self.episodes_seen = 0
        self.data: list[dict[str, np.ndarray]] = []
        self.probe_w = self.rng.uniform(0.3, 6.0, size=(self.m, 6))
        self.probe_phi = self.rng.uniform(0.0, 2 * np.pi, size=(self.m, 6))
        self.pi_iterations_last = 0
        self.buf_count = np.zeros(1, dtype=np.int64)

    # -- gains ------------------------------------------------------------------------
    def gains(self, t: float):
        """Actor gains ``W_a' mu(t)`` (1, m, n) and ``W_d' xi(t)`` (1, q, n)."""
        b = self.basis(t)
        return (np.einsum("k,knm->mn", b, self.Wa)[None], np.einsum("k,knq->qn", b, self.Wd)[None])

    def critic_gains(self, t: float):
        """The critic's ``K_hat(t)`` (u = -K x) and ``L_hat(t)`` (d = L x), each with a batch axis."""
        b = self.basis(t)
        return (np.einsum("k,kmn->mn", b, self.WK)[None], np.einsum("k,kqn->qn", b, self.WL)[None])

    def value_matrix(self, t: float) -> np.ndarray:
        """The critic's ``P_hat(t)``."""
        return np.einsum("k,kij->ij", self.basis(t), self.WP)

    def kernel(self, t: float) -> np.ndarray:
        """The Q-function kernel (20) implied by ``(P_hat, K_hat, L_hat)``, shape (1, N, N).

        ``Q_xx = P + K'RK - gamma^2 L'L``, ``Q_xu = K'R``, ``Q_xd = gamma^2 L'``, ``Q_uu = R``,
        ``Q_dd = -gamma^2 I`` (the kernel of (20) rewritten with the Riccati equation).
        """
        P = self.value_matrix(t)
        Kh, Lh = (g[0] for g in self.critic_gains(t))
        n, m = self.n, self.m
        Q = np.zeros((self.N, self.N))
        Q[:n, :n] = P + Kh.T @ self.R @ Kh - self.gamma2 * Lh.T @ Lh
        Q[:n, n:n + m] = Kh.T @ self.R
        Q[n:n + m, :n] = self.R @ Kh
        Q[:n, n + m:] = self.gamma2 * Lh.T
        Q[n + m:, :n] = self.gamma2 * Lh
        Q[n:n + m, n:n + m] = self.R
        Q[n + m:, n + m:] = -self.gamma2 * np.eye(self.q)
        return Q[None]

    def weights(self, index: int = 0):
        """Flattened critic (P_k, K_k, L_k), control actor and disturbance actor weights."""
        Wc = np.concatenate([self.WP.ravel(), self.WK.ravel(), self.WL.ravel()])
        return Wc, self.Wa.ravel(), self.Wd.ravel()

    def buffer_rank(self) -> np.ndarray:
        """Rank of the last least-squares problem's regressor (one entry per batch element)."""
        return np.array([getattr(self, "_last_rank", 0)])

    # -- episode ----------------------------------------------------------------------
    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Start an episode at ``x0`` (1, n)."""
        x0 = np.asarray(x0, float).reshape(1, self.n)
        self.k, self.t = 0, float(t0)
        self.xhat = x0.copy()
        Ga, Gd = self.gains(self.t)
        self.u_hold = Ga[0] @ x0[0]
        self.u_hold = self.u_hold[None]
        self.d_hat = (Gd[0] @ x0[0])[None]
        steps = int(round((self.cfg.T - t0) / self.dt))
        last = self.episodes_seen == self.cfg.episodes - 1 and self.cfg.episodes > 1
        self.probing = not last
        self._X = np.empty((steps + 1, self.n))
        self._X[0] = x0[0]
        self._U = np.empty((steps, self.m))
        self._D = np.empty((steps, self.q))
        self.C = np.zeros(1)
        self.events = np.zeros(1, dtype=np.int64)
        self.last_event_t = np.full(1, self.t)
        self.min_iet = np.full(1, np.inf)
        self.sum_iet = np.zeros(1)
        self.gap = np.zeros(1)
        self.threshold = np.zeros(1)
        self.event_mask = np.zeros(1, dtype=bool)
        self.x_prev = x0.copy()
        self.t0 = float(t0)
        k_end = int(round((self.cfg.T - t0) / self.dt))
        self.steps_left = k_end
        tt = t0 + np.arange(k_end + 1) * self.dt
        self._b = self.basis(tt)
        self._bb = np.einsum("sk,sk->s", self._b, self._b)
        self._Kc = np.einsum("sk,kmn->smn", self._b, self.WK)
        self._Lc = np.einsum("sk,kqn->sqn", self._b, self.WL)
        # actor targets in weight space: W_a'mu = -K_hat, W_d'xi = L_hat
        self._Wa_target = -self.WK.transpose(0, 2, 1)
        self._Wd_target = self.WL.transpose(0, 2, 1)

    def control(self) -> np.ndarray:
        """The held control plus the probing signal (all episodes but the last)."""
        if not self.probing or self.probe_amplitude == 0:
            return self.u_hold
        pr = self.probe_amplitude * np.sin(self.probe_w * self.t + self.probe_phi).sum(axis=-1) / 3.0
        return self.u_hold + pr[None]

    def observe(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Record the sample, flow the disturbance actor, test the trigger, jump the control actor."""
        k = self.k + 1
        t = self.t + self.dt
        x = np.asarray(x, float).reshape(1, self.n)
        xv, uv, dv = x[0], np.asarray(u, float).reshape(-1), np.asarray(d, float).reshape(-1)
        self._X[k] = xv
        self._U[k - 1] = uv
        self._D[k - 1] = dv
        xm = 0.5 * (xv + self.x_prev[0])
        self.C[0] += 0.5 * self.dt * (xm @ self.M @ xm + uv @ self.R @ uv - self.gamma2 * dv @ dv)
        b = self._b[k]
        bb = self._bb[k]
        Kc, Lc = self._Kc[k], self._Lc[k]
        # disturbance actor: normalised gradient flow toward the critic's L_hat (cf. (37))
        self.Wd -= (self.cfg.alpha_d * self.dt) * (self.Wd - self._Wd_target)
        dh = np.einsum("k,knq->q", b, self.Wd * xv[None, :, None])
        self.d_hat[0] = dh
        # trigger (41)
        e = self.xhat[0] - xv
        gap = float(e @ e)
        uh = self.u_hold[0]
        thr = ((1 - self.beta**2) * self.trig.lmin_M * float(xv @ xv) + self.trig.lmin_R * float(uh @ uh)
               - self.gamma2 * float(dh @ dh)) / self.trig.denominator
        ev = gap >= self.trig.upper_bar * thr
        self.gap[0], self.threshold[0], self.event_mask[0] = gap, thr, ev
        if ev:
            # jump (36) on the actor error over the horizon: W_a+ = W_a - alpha_a (W_a - W_a*)
            self.Wa -= self.cfg.alpha_a * (self.Wa - self._Wa_target)
            self.xhat = x.copy()
            Ga_new = np.einsum("k,knm->mn", b, self.Wa)
            self.u_hold = (Ga_new @ xv)[None]
            iet = t - self.last_event_t[0]
            self.min_iet[0] = min(self.min_iet[0], iet)
            self.sum_iet[0] += iet
            self.last_event_t[0] = t
            self.events[0] += 1
        self.x_prev = x
        self.k, self.t = k, t
        return self.event_mask

    def end_episode(self) -> None:
        """Store the episode in the replay buffer and solve the critic (policy iteration).

        The critic is solved after every episode but the last of a multi-episode run (the last one
        evaluates the learned actor without probing). Intermediate solves warm-start from the previous
        critic and stop after ``EARLY_PI_ITERATIONS``; the one before the evaluation episode iterates to
        convergence.
        """
        self.data.append(self._window_moments(self._X[: self.k + 1], self._U[: self.k], self._D[: self.k], self.t0))
        self.episodes_seen += 1
        self.buf_count[0] = sum(dm["S"].shape[0] for dm in self.data)
        E = self.cfg.episodes
        if E > 1 and self.episodes_seen >= E:
            return
        final = self.episodes_seen >= E - 1
        self.solve(PI_ITERATIONS if final else EARLY_PI_ITERATIONS, diagnostics=final)

    # -- the critic -------------------------------------------------------------------
    def _window_moments(self, X: np.ndarray, U: np.ndarray, D: np.ndarray, t0: float = 0.0) -> dict[str, np.ndarray]:
        dt = self.dt
        steps = U.shape[0]
        spw = max(1, int(round(self.window / dt)))
        W = steps // spw
        s_used = W * spw
        tm = t0 + (np.arange(s_used) + 0.5) * dt
        bm = self.basis(tm)  # (s, K)
        xm = 0.5 * (X[:s_used] + X[1:s_used + 1])  # (s, n)
        Z = (bm[:, :, None] * xm[:, None, :]).reshape(W, spw, self.K * self.n)
        S = np.matmul(np.swapaxes(Z, 1, 2), Z) * dt  # (W, Kn, Kn)
        # S[w, k, i, l, j] = int_w b_k b_l x_i x_j dt  (contiguous; contracted by BLAS in solve)
        bu = (bm[:, :, None] * U[:s_used, None, :]).reshape(W, spw, self.K * self.m)
        Ux = np.matmul(np.swapaxes(bu, 1, 2), xm.reshape(W, spw, self.n)) * dt  # (W, K m, n)
        Ux = Ux.reshape(W, self.K, self.m, self.n)
        bd = (bm[:, :, None] * D[:s_used, None, :]).reshape(W, spw, self.K * self.q)
        Dx = (np.matmul(np.swapaxes(bd, 1, 2), xm.reshape(W, spw, self.n)) * dt).reshape(W, self.K, self.q, self.n)
        ia = np.arange(W) * spw
        ib = ia + spw
        ta, tb = t0 + ia * dt, t0 + ib * dt
        phi_a = self.xfeat(X[ia]) * 0.5
        phi_b = self.xfeat(X[ib]) * 0.5
        # the P block of each row: sum_k [b_k(tb) phi(x_b) - b_k(ta) phi(x_a)] . vech(P_k)
        Prow = (self.basis(tb)[:, :, None] * phi_b[:, None, :] - self.basis(ta)[:, :, None] * phi_a[:, None, :])
        S = np.ascontiguousarray(S)
        mx = np.einsum("ij,wij->w", self.M, S.reshape(W, self.K, self.n, self.K, self.n)[:, 0, :, 0, :])  # b_0 = 1
        return {"S": S, "Ux": Ux, "Dx": Dx, "Prow": Prow.reshape(W, -1), "Mx": mx}

    def solve(self, max_iterations: int = 12, diagnostics: bool = True) -> None:
        """Simultaneous policy iteration on the replay buffer (see the module docstring).

        Parameters
        ----------
        max_iterations : int
            Cap on the policy-iteration steps (each one a least-squares solve).
        diagnostics : bool
            Compute the rank and condition number of the last normal matrix.
        """
        K, n, m, q = self.K, self.n, self.m, self.q
        S = np.concatenate([dm["S"] for dm in self.data])
        Ux = np.concatenate([dm["Ux"] for dm in self.data])
        Dx = np.concatenate([dm["Dx"] for dm in self.data])
        Prow = np.concatenate([dm["Prow"] for dm in self.data])
        Mx = np.concatenate([dm["Mx"] for dm in self.data])
        nPv = K * self.nP
        # terminal constraint: sum_k b_k(T) vech(P_k) = vech(P_T)
        bT = self.basis(self.cfg.T)
        Cmat = np.zeros((self.nP, nPv + K * m * n + self.K_L * q * n))
        for kk in range(K):
            Cmat[:, kk * self.nP:(kk + 1) * self.nP] = bT[kk] * np.eye(self.nP)
        cvec = self.P_T[self.xfeat.i, self.xfeat.j]
        WK, WL = self.WK.copy(), self.WL.copy()
        Wn = len(Mx)
        S2 = S.reshape(Wn * K * n, K * n)  # rows (w, k, i), columns (l, j)
        Sflat = S.reshape(Wn, -1)
        it = 0
        self.pi_changes = []
        for it in range(1, max_iterations + 1):
            # v = u + K_i x, w = d - L_i x:  int b_k v x' = Ux_k + sum_l K_l S_kl
            KS = (S2 @ WK.transpose(0, 2, 1).reshape(K * n, m)).reshape(Wn, K, n, m).transpose(0, 1, 3, 2)
            LS = (S2 @ WL.transpose(0, 2, 1).reshape(K * n, q)).reshape(Wn, K, n, q).transpose(0, 1, 3, 2)
            Vx = Ux + KS
            Wx = Dx - LS
            FK = -np.einsum("ab,wkbi->wkai", self.R, Vx).reshape(Wn, -1)
            FL = -self.gamma2 * Wx[:, : self.K_L].reshape(Wn, -1)
            Gq = (np.einsum("kmi,mr,lrj->kilj", WK, self.R, WK)
                  - self.gamma2 * np.einsum("kqi,lqj->kilj", WL, WL))
            quad = Sflat @ Gq.ravel()
            y = -0.5 * (Mx + quad)
            A = np.hstack([Prow, FK, FL])
            scale = np.linalg.norm(A, axis=0)
            scale[scale == 0] = 1.0
            As = A / scale
            Cs = Cmat / scale
            G = As.T @ As
            G[np.diag_indices_from(G)] += RIDGE * np.trace(G) / G.shape[0]
            kkt = np.block([[G, Cs.T], [Cs, np.zeros((Cs.shape[0], Cs.shape[0]))]])
            rhs = np.concatenate([As.T @ y, cvec])
            try:
                sol = sla.solve(kkt, rhs, assume_a="sym")
            except (sla.LinAlgError, ValueError) as exc:
                raise SolverFailure(f"consistent learner: least-squares solve failed ({exc})") from None
            th = sol[: A.shape[1]] / scale
            vP = th[:nPv].reshape(K, self.nP)
            newK = th[nPv:nPv + K * m * n].reshape(K, m, n)
            newL = np.zeros((K, q, n))
            newL[: self.K_L] = th[nPv + K * m * n:].reshape(self.K_L, q, n)
            change = (np.linalg.norm(newK - WK) + np.linalg.norm(newL - WL)) / max(1e-12, np.linalg.norm(newK) + np.linalg.norm(newL))
            self.pi_changes.append(float(change))
            WK, WL = newK, newL
            self.WP = np.stack([self._unvech(vP[kk]) for kk in range(K)])
            if change < PI_TOL:
                break
        if diagnostics:
            ev = np.linalg.eigvalsh(G)
            self._last_rank = int(np.sum(ev > 1e-12 * ev[-1]))
            self.cond = float(np.sqrt(ev[-1] / max(ev[0], 1e-300)))
        self.pi_iterations_last = it
        self.WK, self.WL = WK, WL
        self.solved = True

    def _unvech(self, v: np.ndarray) -> np.ndarray:
        P = np.zeros((self.n, self.n))
        P[self.xfeat.i, self.xfeat.j] = v
        P[self.xfeat.j, self.xfeat.i] = v
        return P
