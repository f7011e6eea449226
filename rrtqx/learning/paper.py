"""The robust intermittent Q-learner of Section IV, as the paper writes it (``learner = "paper"``).

Batched: every array carries a leading batch axis B, so a batch of games steps together (the
Figure 5 sweep runs 2,880 of them at once). The learner is model-free: it sees x, the applied u,
the measured d, t and the design constants of :class:`~rrtqx.learning.config.LearnerConfig`.

Laws (with the readings of the paper's ambiguities; each is a named option of the config):

Critic (23): ``Qhat = W_c' nu(t) phi(U)``, ``U = [xbar; u; d]``, with ``phi`` the quadratic
features of :class:`~rrtqx.learning.basis.QuadraticFeatures` (``doubling``) and ``nu(t) = b(t)' (x) I_p``
(``time_basis``; ``"constant"`` is the printed square ``nu = I_p``). The d in U is the measured
disturbance (``critic_disturbance="measured"``) or the disturbance actor's ``d_hat`` (``"actor"``).

Critic errors: ``e_c1(t) = W_c'(nu(t)phi(t) - nu(t-Dt)phi(t-Dt)) + 1/2 int_{t-Dt}^t (x'Mx + u'Ru - gamma^2|d|^2)``
(the second line of the paper's e_c1, over the Bellman window ``bellman_window``);
``e_c2(t) = 1/2 x(t)' P(T) x(t) - W_c' nu(t) phi(U(t))`` evaluated at every sample as printed
(``final_error="every_step"``; ``"off"`` drops it); the buffer errors
``e_buff,i = 1/2 U_i' blkdiag(M, R, -gamma^2 I) U_i + W_c' omega_i - 1/2 (u_c,i - u_d,i)' R (u_c,i - u_d,i)``
with ``omega_i = d/dt(nu) phi(U_i) + nu(t_i) grad_x phi(U_i) xdot_i`` and ``xdot`` by the finite
difference (28) over the Bellman window; ``u_c = W_a' mu(t) xbar(t)`` (time-triggered actor output),
``u_d`` the held control. The constant part of e_buff,i is stored at recording time; W_c enters at
the current time.

Critic law (35): ``dW_c/dt = -alpha_c [sigma e_c1/(1+sigma'sigma)^2 - sigma_f e_c2/(1+sigma_f'sigma_f)^2
+ sum_i omega_i e_buff,i/(1+omega_i'omega_i)^2]``. The paper prints ``+ sigma_f e_c2``; since
``e_c2 = ... - W_c' sigma_f``, gradient descent on K_1 of (32) (which (35) says it is) needs the minus
sign. ``final_error_sign="gradient"`` (default) uses the descent direction; ``"as_printed"`` the
printed plus.

recordData (Algorithm 4): every ``record_every`` seconds while
``rank([omega_1 ... omega_Nk]) < n + m + q`` (Remark 5 as printed; ``rank_target="full"`` asks for
the full rank of the critic's dimension instead), with a probing signal of amplitude
``probe_amplitude`` added to u while recording ("initially we apply a PE signal ... when the
buffer ensures a rich enough signal, we terminate the PE condition").

Control actor (24), (36): ``u_d = W_a' mu(t) xhat``, ``mu(t) = b(t) (x) I_n``; at an event
``t = r_j``, ``e_a = W_a' mu xbar(r_j) + Qhat_uu^-1 Qhat_ux(t) xbar(r_j)`` and
``W_a+ = W_a - alpha_a mu xbar e_a' / (1 + |mu xbar|^2)``; between events the control value is held.
``blocks="known"`` uses ``Q_uu = R`` and ``Q_dd = -gamma^2 I`` (constants of (20) and of the actor
definitions); ``"learned"`` reads them off the critic as e_a and e_d print them with hats.

Disturbance actor (25), (37): ``d_hat = W_d' xi(t) xbar``,
``e_d = W_d' xi xbar + Qhat_dd^-1 Qhat_dx xbar``, ``dW_d/dt = -alpha_d xi xbar e_d' / (1 + |xi xbar|^2)``.

Trigger (41) with the error gap (2): see :mod:`rrtqx.learning.trigger`. The sampled state
``xhat`` jumps to ``xbar`` at an event.

Sign conventions: ``u* = -R^-1 B'P x = -Q_uu^-1 Q_ux x`` and ``d* = gamma^-2 F'P x = -Q_dd^-1 Q_dx x``,
so the actor targets of e_a and e_d carry a plus (as printed) and agree with (12), (13), (21), (22).
"""

from __future__ import annotations

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.learning.basis import QuadraticFeatures, parse_time_basis
from rrtqx.learning.config import LearnerConfig
from rrtqx.learning._kernels import paper_observe
from rrtqx.learning.trigger import TriggerConstants

__all__ = ["PaperLearner"]


class PaperLearner:
    """A batch of B robust intermittent Q-learners (Algorithms 3 and 4).

    Parameters
    ----------
    config : LearnerConfig
        Design constants and options.
    batch : int
        Number of games B that step together.
    rng : numpy.random.Generator
        Source of the random initial weights and of the probing signal.
    beta : float or ndarray, optional
        Per-run bandwidth parameters (default ``config.beta``).

    Notes
    -----
    Call :meth:`reset` at the start of every episode (weights are kept across episodes unless
    :meth:`init_weights` is called), then :meth:`control` and :meth:`observe` at every sample.
    """

    name = "paper"

    def __init__(self, config: LearnerConfig, batch: int = 1, rng: np.random.Generator | None = None,
                 beta=None):
        self.cfg = config
        self.B = int(batch)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        c = config
        self.dwell = float(c.dwell or 0.0)  # (41) as printed unless a dwell is set
        self.n, self.m, self.q, self.N = c.n, c.m, c.q, c.N
        self.feat = QuadraticFeatures(self.N, c.doubling)
        self.p = self.feat.p
        self.basis = parse_time_basis(c.time_basis, c.T)
        self.K = self.basis.K
        self.M = np.asarray(c.M, float)
        self.R = np.asarray(c.R, float)
        self.R_inv = np.linalg.inv(self.R)
        self.P_T = np.asarray(c.P_T, float)
        self.gamma2 = float(c.gamma) ** 2
        self.beta = np.broadcast_to(np.asarray(c.beta if beta is None else beta, float), (self.B,)).copy()
        if np.any(self.beta < 0) or np.any(self.beta >= 1):
            raise ParameterError("beta: expected values in [0, 1)")
        self.trig = TriggerConstants(self.M, self.R, c.gamma, self.beta, c.L, c.L1, c.upper_bar)
        D = np.zeros((self.N, self.N))
        D[: self.n, : self.n] = self.M
        D[self.n: self.n + self.m, self.n: self.n + self.m] = self.R
        D[self.n + self.m:, self.n + self.m:] = -self.gamma2 * np.eye(self.q)
        self.D = D
        self.w = c.window_steps
        self.dt = c.dt
        full = self.K * self.p
        self.rank_target = self.N if c.rank_target == "n+m+q" else full
        self.buffer_cap = max(self.rank_target, 1) + 4 * self.N
        self.record_stride = max(1, int(round(c.record_every / c.dt)))
        self.e2_sign = -1.0 if c.final_error_sign == "gradient" else 1.0
        self.use_e2 = c.final_error == "every_step"
        self.init_weights()
        # probing signal: per run and input, a sum of 4 sinusoids with random frequencies/phases
        self.probe_w = self.rng.uniform(0.5, 8.0, size=(self.B, self.m, 4))
        self.probe_phi = self.rng.uniform(0.0, 2 * np.pi, size=(self.B, self.m, 4))

    # ------------------------------------------------------------------------------------
    def init_weights(self) -> None:
        """Random initial weights (Algorithm 1, line 2), from ``config.init_scale``."""
        s = self.cfg.init_scale
        B, K, p, n, m, q = self.B, self.K, self.p, self.n, self.m, self.q
        self.Wc = s * self.rng.standard_normal((B, K, p))
        self.Wa = s * self.rng.standard_normal((B, K, n, m))
        self.Wd = s * self.rng.standard_normal((B, K, n, q))
        self.buf_omega = np.zeros((B, self.buffer_cap, K * p))
        self.buf_const = np.zeros((B, self.buffer_cap))
        self.buf_norm = np.zeros((B, self.buffer_cap))
        self.buf_count = np.zeros(B, dtype=np.int64)
        self.buf_full = np.zeros(B, dtype=bool)

    # ------------------------------------------------------------------------------------
    def gains(self, t: float):
        """Actor gains at t: ``G_a(t) = W_a' mu(t)`` (B, m, n) and ``G_d(t) = W_d' xi(t)`` (B, q, n)."""
        b = self.basis(t)
        Ga = np.einsum("k,bknm->bmn", b, self.Wa)
        Gd = np.einsum("k,bknq->bqn", b, self.Wd)
        return Ga, Gd

    def actor_gain_table(self, times: np.ndarray, index: int = 0) -> np.ndarray:
        """The control actor's gains ``W_a' mu(t)`` of one game at many times, shape (len(times), m, n)."""
        return np.einsum("tk,knm->tmn", self.basis(np.asarray(times, float)), self.Wa[index])

    def kernel(self, t: float) -> np.ndarray:
        """The critic's kernel ``Qbar_hat(t)`` (B, N, N) (``mat`` of the weights)."""
        w = np.einsum("k,bkp->bp", self.basis(t), self.Wc)
        return self.feat.weights_to_kernel(w)

    def critic_gains(self, t: float):
        """Gains read off the critic: ``Qhat_uu^-1 Qhat_ux`` (B, m, n) and ``-Qhat_dd^-1 Qhat_dx`` (B, q, n)."""
        Q = self.kernel(t)
        n, m = self.n, self.m
        Qux, Qdx = Q[:, n:n + m, :n], Q[:, n + m:, :n]
        if self.cfg.blocks == "known":
            Kc = self.R_inv @ Qux
            Lc = Qdx / self.gamma2
        else:
            Kc = np.linalg.solve(Q[:, n:n + m, n:n + m], Qux)
            Lc = -np.linalg.solve(Q[:, n + m:, n + m:], Qdx)
        return Kc, Lc

    def _probe(self, t: float) -> np.ndarray:
        return self.cfg.probe_amplitude * np.sin(self.probe_w * t + self.probe_phi).sum(axis=-1) / 2.0

    # ------------------------------------------------------------------------------------
    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Start an episode at state ``x0`` (B, n): the sampled state and the control are set (r_0 = t0)."""
        x0 = np.asarray(x0, float).reshape(self.B, self.n)
        self.k = 0
        self.t = float(t0)
        self.xhat = x0.copy()
        Ga, Gd = self.gains(self.t)
        self.u_hold = np.einsum("bmn,bn->bm", Ga, x0)
        self.d_hat = np.einsum("bqn,bn->bq", Gd, x0)
        L = self.w + 1
        self.ring_Phi = np.zeros((L, self.B, self.K * self.p))
        self.ring_C = np.zeros((L, self.B))
        self.ring_x = np.zeros((L, self.B, self.n))
        self.ring_x[0] = x0
        self.C = np.zeros(self.B)
        self.cost_running = np.zeros(self.B)
        self.events = np.zeros(self.B, dtype=np.int64)
        self.last_event_t = np.full(self.B, self.t)
        self.min_iet = np.full(self.B, np.inf)
        self.sum_iet = np.zeros(self.B)
        self.thr_nonpos = np.zeros(self.B, dtype=np.int64)
        self.recording = ~self.buf_full
        self.x_prev = x0.copy()
        self.u_prev = None
        self.d_prev = None
        self.event_mask = np.zeros(self.B, dtype=bool)
        self.threshold = np.zeros(self.B)
        self.gap = np.zeros(self.B)
        self._one = np.ones(1)
        self._zero = np.zeros(1)

    def control(self) -> np.ndarray:
        """The input to apply over the next sample: the held u_d, plus the probe while recording."""
        u = self.u_hold
        if self.cfg.probe_amplitude > 0 and self.recording.any():
            u = u + self._probe(self.t) * self.recording[:, None]
        return u

    # ------------------------------------------------------------------------------------
    def observe(self, x: np.ndarray, u: np.ndarray, d: np.ndarray, h: float | None = None) -> np.ndarray:
        """One sample: the state ``x`` (B, n) reached after applying ``u`` (B, m) under the measured ``d`` (B, q).

        ``h`` is the length of the step (default dt; the last step of a horizon that is not a
        multiple of dt is shorter).

        Runs Algorithm 3: critic (35) with recordData (Algorithm 4), trigger (41), control actor
        jump (36) at events, disturbance actor flow (37) (compiled kernel
        :func:`rrtqx.learning._kernels.paper_observe`). Returns the event mask (B,).
        """
        h = self.dt if h is None else float(h)
        k = self.k + 1
        t = self.t + h
        x = np.ascontiguousarray(x, dtype=float)
        u = np.ascontiguousarray(u, dtype=float)
        d = np.ascontiguousarray(d, dtype=float)
        b = self.basis(t) if self.K > 1 else self._one
        db = self.basis.derivative(t) if self.K > 1 else self._zero
        do_record = bool(k >= self.w and k % self.record_stride == 0 and self.recording.any())
        c, s = self.kernel_args()
        paper_observe(k, t, h, (self.w - 1) * self.dt + h, x, u, d, self.x_prev, b, db, do_record, *c, *s)
        self.buf_full |= ~self.recording
        self.x_prev = x
        self.k, self.t = k, t
        return self.event_mask

    def kernel_args(self):
        """(constants, state) tuples in the order of :func:`rrtqx.learning._kernels.paper_observe`.

        Used by :mod:`rrtqx.sim.closed_loop` to run whole episodes in compiled code; the learner state
        is shared (the arrays are mutated in place).
        """
        cfg = self.cfg
        consts = (self.M, self.R, self.R_inv, self.P_T, self.D, self.gamma2,
                  self.feat.i, self.feat.j, self.feat.feature_scale, self.feat.weight_scale,
                  cfg.alpha_c, cfg.alpha_a, cfg.alpha_d, self.e2_sign, self.use_e2,
                  cfg.critic_disturbance == "measured", cfg.blocks == "known",
                  self.trig.lmin_M, self.trig.lmin_R, self.trig.denominator, self.trig.one_minus_beta2,
                  self.trig.upper_bar, self.dwell, self.w, self.rank_target)
        state = (self.Wc, self.Wa, self.Wd, self.C, self.ring_Phi, self.ring_C, self.ring_x,
                 self.xhat, self.u_hold, self.d_hat,
                 self.buf_omega, self.buf_const, self.buf_norm, self.buf_count, self.recording,
                 self.events, self.last_event_t, self.min_iet, self.sum_iet, self.thr_nonpos,
                 self.gap, self.threshold, self.event_mask)
        return consts, state

    def weights(self, index: int = 0):
        """Flattened (W_c, W_a, W_d) of one run of the batch (for the weight plots)."""
        return self.Wc[index].ravel(), self.Wa[index].ravel(), self.Wd[index].ravel()

    def buffer_rank(self) -> np.ndarray:
        """Numerical rank of each run's recorded [omega_1 ... omega_Nk] (Remark 5)."""
        out = np.zeros(self.B, dtype=int)
        for bi in range(self.B):
            c = self.buf_count[bi]
            if c:
                sv = np.linalg.svd(self.buf_omega[bi, :c], compute_uv=False)
                out[bi] = int(np.sum(sv > 1e-9 * max(1.0, sv[0])))
        return out
