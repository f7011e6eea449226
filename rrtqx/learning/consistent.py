"""A consistent, off-policy learner of the finite-horizon game (``learner = "consistent"``).

Our own contribution beside the paper's learner (:mod:`rrtqx.learning.paper`): it keeps the
paper's actor-critic structure (a critic of the Q-function (20), an event-triggered control actor,
a flowing disturbance actor, the trigger (41), experience replay with a relaxed excitation
condition) and its model-free wall, and replaces the critic's update law by one whose fixed point
is the saddle point whatever the data.

**Why the paper's critic cannot converge to the truth.** Its integral Bellman error e_c1 holds at
the truth only along ``u = u*`` and ``d = d*``, e_c2 forces ``Qhat(t) = 1/2 x'P(T)x`` at every t, and
the buffer errors use ``dQ/dx`` in place of ``dV/dx`` (see
:func:`rrtqx_verify.checks.compare.fixed_point_residuals`).

**Critic** (:mod:`rrtqx.learning.hamiltonian`). The replay buffer keeps, as normal equations, one
integral equation per Bellman window (``bellman_window`` seconds, Delta t of (26)): the change of
every quadratic form ``1/2 x'Ex`` over the window against the measured integrals of ``x (x) x``,
``x (x) u`` and ``x (x) d``. Least squares gives the map ``E -> (EA + A'E, EB, EF)`` (the blocks of the
kernel (20)) without forming A, B or F; the critic's ``P(t)`` is the learned game Riccati equation
(11) integrated backward from ``P(T)``, and ``K(t) = R^-1 (P B)'``, ``L(t) = gamma^-2 (P F)'``. The
identity holds for any applied u and measured d (off-policy), so data of every horizon, BVP and
probing level pool into one buffer. The critic is solved every ``first_solve_every`` seconds
(default T/40; the interval doubles after each solve that failed for noise alone, full rank but a
too large error bound, since only more data helps then) until a solve succeeds, then every
``solve_every`` seconds (default T/4) while the probe is on, and at the end of every horizon (a solve costs milliseconds).
Until a solve succeeds the actors keep their initial (zero) gains and the output says
``solved: false`` with the reason.

**Probing** (:mod:`rrtqx.learning.excitation`): a multisine on every input whose amplitude starts
at one percent of the cost-balanced amplitude (``a0 = 0.01 sqrt(x0'Mx0 / tr R)``) and adapts to
the regression's own conditioning; it
stops for good once the buffer is informative (the paper's relaxed PE). ``probe=False`` at a
reset turns it off for that horizon (the evaluation episode of a multi-episode run).

**Actors.** Both live on the hat basis ``mu(t) = xi(t)`` of ``hat:N`` (N = min(steps, 400) intervals
unless ``time_basis = "hat:N"`` is given), whose weights are nodal gains, and start at zero (no
prior knowledge). Their targets are the critic's nodal gains: ``W_a* = -K_hat(t_k)'`` and
``W_d* = L_hat(t_k)'``. The control actor jumps only at events, by the gradient of
``1/2 ||W_a - W_a*||^2`` over the whole horizon (rather than (36)'s error at the current state):
``W_a+ = W_a - alpha_a (W_a - W_a*)``; between events the control *value* ``W_a' mu(r_j) xhat`` is
held (intermittent control). The disturbance actor flows continuously,
``dW_d/dt = -alpha_d (W_d - W_d*)`` (integrated exactly over each sample; cf. (37)). Both are kept
lazily as ``W = W* + c (W0 - W*)`` with one scalar c per actor, so a sample costs O(n (m + q)).

**Trigger** (41) as printed with the upper bar, on the previous sample's ``d_hat`` (Algorithm 3's
order), time-regularised by a dwell (``LearnerConfig.dwell``; default ``DEFAULT_DWELL_SAMPLES`` = 8
samples, so at most one event in 8 samples; ``dwell = 0`` is (41) as printed; see
:mod:`rrtqx.learning.trigger`). Samples
where the threshold is not positive are counted (``threshold_nonpositive_samples``). One event
beyond (41): after every successful critic solve, an event fires at the first sample the dwell
allows, whatever the gap. (41) watches only the state's drift from the last sampled state; a rover
at rest far from its waypoint under a small disturbance never drifts far enough, so without this
event a solved critic would never reach the plant and the control actor would stay at its zero
start (measured: rover-di with a bounded random disturbance of amplitude 0.3, 0 events in 60 BVPs).
"""

from __future__ import annotations

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.learning._consistent_kernel import (
    JACKKNIFE_BLOCKS,
    actor_gain,
    consistent_observe,
    difference_ratio,
    flush_windows,
    probe_into,
)
from rrtqx.learning.basis import QuadraticFeatures, TimeBasis, parse_time_basis
from rrtqx.learning.config import LearnerConfig
from rrtqx.learning.excitation import ExcitationRule, ProbeState, draw_probe
from rrtqx.learning.hamiltonian import ESTIMATORS, CriticSolution, RegressionLayout, solve_critic
from rrtqx.learning.trigger import TriggerConstants, default_dwell

__all__ = ["ConsistentLearner", "MAX_ACTOR_INTERVALS", "KERNEL_STATE", "KERNEL_CONSTS"]

#: Default number of hat intervals of the actors' time basis (fewer when the horizon has fewer steps).
MAX_ACTOR_INTERVALS = 400
#: The learner's arrays the compiled kernel reads and writes, in the order of its state arguments
#: (:func:`rrtqx.learning._consistent_kernel.consistent_observe`); ``x_prev`` is passed beside them.
KERNEL_STATE = ("Wa0", "WaT", "ca", "Wd0", "WdT", "cd", "xhat", "u_hold", "d_hat", "last_event_t", "events",
                "min_iet", "sum_iet", "thr_nonpos", "wtheta", "wxx", "wxa", "wcount", "Gi", "Hi", "Y", "rows",
                "C", "gap", "threshold", "event_mask", "active", "target_moved", "wlen", "zprev", "zn", "Zi", "Hz",
                "Gb", "Hb", "Yb", "xh", "nh", "sd")
#: The kernel's constant arguments, by name, in the order of its signature (``one_minus_beta2`` is the
#: trigger's 1 - beta^2, the one a batch of games may hold per game)
KERNEL_CONSTS = ("M", "R", "gamma2", "lminM", "lminR", "denom", "one_minus_beta2", "upper_bar", "dwell", "alpha_a",
                 "alpha_d", "T", "fi", "fj", "fscale", "spw")


class ConsistentLearner:
    """Batch of B consistent learners (one replay buffer and critic per game).

    Parameters
    ----------
    config : LearnerConfig
        Design constants. ``config.extra`` may set ``solve_every`` (seconds) and ``excitation``
        (an :class:`~rrtqx.learning.excitation.ExcitationRule`).
    batch : int
        Number of games stepping together.
    rng : numpy.random.Generator, optional
        Source of the probing signals.
    beta : float or ndarray, optional
        Per-game bandwidth parameters (default ``config.beta``).
    """

    name = "consistent"

    def __init__(self, config: LearnerConfig, batch: int = 1, rng: np.random.Generator | None = None, beta=None):
        c = config
        self.cfg = c
        self.B = int(batch)
        if self.B < 1:
            raise ParameterError(f"batch: expected a positive integer; found {batch}")
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.n, self.m, self.q, self.N = c.n, c.m, c.q, c.N
        spec = c.time_basis if c.time_basis.startswith("hat:") else f"hat:{min(c.steps, MAX_ACTOR_INTERVALS)}"
        self.basis: TimeBasis = parse_time_basis(spec, c.T)
        if self.basis.kind != "hat":
            raise ParameterError(f"time_basis: the consistent learner's actors use 'hat:N'; found {c.time_basis!r}")
        self.K = self.basis.K
        self.nodes = self.basis.nodes
        self.M, self.R = np.asarray(c.M, float), np.asarray(c.R, float)
        self.P_T = np.asarray(c.P_T, float)
        self.gamma2 = float(c.gamma) ** 2
        self.beta = np.broadcast_to(np.asarray(c.beta if beta is None else beta, float), (self.B,)).copy()
        if np.any(self.beta < 0) or np.any(self.beta >= 1):
            raise ParameterError("beta: expected values in [0, 1)")
        self.trig = TriggerConstants(self.M, self.R, c.gamma, self.beta, c.L, c.L1, c.upper_bar)
        self.dwell = default_dwell(c.dwell, c.dt)
        self.layout = RegressionLayout(self.n, self.m, self.q)
        self.feat = QuadraticFeatures(self.n, "features")
        self.spw = c.window_steps
        self.solve_every = float(c.extra.get("solve_every", c.T / 4.0))
        self.first_solve_every = float(c.extra.get("first_solve_every", min(self.solve_every, c.T / 40.0)))
        for key, v in (("solve_every", self.solve_every), ("first_solve_every", self.first_solve_every)):
            if not v > 0:
                raise ParameterError(f"{key}: expected a positive number of seconds; found {v}")
        self.rule = c.extra.get("excitation", ExcitationRule())
        self.estimator = str(c.extra.get("estimator", "ls"))
        if self.estimator not in ESTIMATORS:
            raise ParameterError(f"estimator: expected one of {', '.join(ESTIMATORS)}; found {self.estimator!r}")
        B, K, n, m, q, p, nP = self.B, self.K, self.n, self.m, self.q, self.layout.p, self.layout.nP
        self.Wa0 = np.zeros((B, K, n, m)); self.WaT = np.zeros((B, K, n, m)); self.ca = np.ones(B)
        self.Wd0 = np.zeros((B, K, n, q)); self.WdT = np.zeros((B, K, n, q)); self.cd = np.ones(B)
        # least-squares sums over the regressor extended by the window length (the intercept), and the
        # instrumental-variable sums (see rrtqx.learning.hamiltonian, "Measurement noise")
        self.Gi = np.zeros((B, p + 1, p + 1)); self.Hi = np.zeros((B, p + 1, nP)); self.Y = np.zeros((B, nP, nP))
        self.Zi = np.zeros((B, p + 1, p + 1)); self.Hz = np.zeros((B, p + 1, nP))
        self.zprev = np.zeros((B, 2, p + 1)); self.zn = np.zeros(B, dtype=np.int64); self.wlen = np.zeros(B)
        J = JACKKNIFE_BLOCKS
        self.Gb = np.zeros((B, J, p + 1, p + 1)); self.Hb = np.zeros((B, J, p + 1, nP)); self.Yb = np.zeros((B, J, nP, nP))
        self.rows = np.zeros(B, dtype=np.int64)
        # the noise test's state: the last four measured states and the second differences' energies (lags 1, 2)
        self.xh = np.zeros((B, 4, n)); self.nh = np.zeros(B, dtype=np.int64); self.sd = np.zeros((B, 2))
        self.wtheta = np.zeros((B, p)); self.wxx = np.zeros(B); self.wxa = np.zeros((B, n))
        self.wcount = np.zeros(B, dtype=np.int64)
        self.probes = [ProbeState(self.rule) for _ in range(B)]
        self.amp = np.zeros(B)
        self.omega = np.ones((B, m, self.rule.components))
        self.phase = np.zeros((B, m, self.rule.components))
        self.solutions: list[CriticSolution | None] = [None] * B
        self.solves = np.zeros(B, dtype=np.int64)
        self.noisy_fails = 0  # consecutive solves whose failures were all for noise alone (see _solve_interval)
        self.active = np.ones(B, dtype=bool)
        self.target_moved = np.zeros(B, dtype=bool)  # a solve moved the actors' targets: an event is due
        self.thr_nonpos_total = np.zeros(B, dtype=np.int64)
        self.horizons = 0
        self.probe_on = True
        self.t = 0.0
        self._args = None
        self._reset_stats(np.zeros((B, n)), 0.0)

    # -- gains ----------------------------------------------------------------------------
    def _actor(self, W0, WT, c, t):
        b = self.basis(t)
        W = WT + c[:, None, None, None] * (W0 - WT)
        return np.einsum("k,bknm->bmn", b, W)

    def gains(self, t: float):
        """Actor gains ``W_a' mu(t)`` (B, m, n) and ``W_d' xi(t)`` (B, q, n)."""
        return self._actor(self.Wa0, self.WaT, self.ca, t), self._actor(self.Wd0, self.WdT, self.cd, t)

    def actor_gain_table(self, times: np.ndarray, index: int = 0) -> np.ndarray:
        """The control actor's gains ``W_a' mu(t)`` of one game at many times, shape (len(times), m, n)."""
        W = self.WaT[index] + self.ca[index] * (self.Wa0[index] - self.WaT[index])
        return np.einsum("tk,knm->tmn", self.basis(np.asarray(times, float)), W)

    def _critic_P(self, t: float, bi: int) -> np.ndarray | None:
        sol = self.solutions[bi]
        if sol is None or not sol.ok:
            return None
        v = sol.dense(np.clip(float(t), 0.0, self.cfg.T))
        return v

    def critic_gains(self, t: float):
        """The critic's ``K_hat(t)`` (u = -K x) and ``L_hat(t)`` (d = L x), shape (B, m, n), (B, q, n)."""
        n, m, q, nP = self.n, self.m, self.q, self.layout.nP
        Kc = np.zeros((self.B, m, n))
        Lc = np.zeros((self.B, q, n))
        R_inv = np.linalg.inv(self.R)
        for bi in range(self.B):
            v = self._critic_P(t, bi)
            if v is None:
                continue
            Lm = self.solutions[bi].Lmap
            Gu = (Lm[nP:nP + n * m] @ v).reshape(n, m)
            Gd = (Lm[nP + n * m:] @ v).reshape(n, q)
            Kc[bi] = R_inv @ Gu.T
            Lc[bi] = Gd.T / self.gamma2
        return Kc, Lc

    def value_matrix(self, t: float) -> np.ndarray:
        """The critic's ``P_hat(t)`` (B, n, n); zero where no critic has been learned."""
        P = np.zeros((self.B, self.n, self.n))
        for bi in range(self.B):
            v = self._critic_P(t, bi)
            if v is not None:
                P[bi, self.feat.i, self.feat.j] = v
                P[bi, self.feat.j, self.feat.i] = v
        return P

    def kernel(self, t: float) -> np.ndarray:
        """The Q-function kernel (20) of the critic, shape (B, N, N).

        ``Q_xx = P + K'RK - gamma^2 L'L``, ``Q_xu = K'R``, ``Q_xd = gamma^2 L'``, ``Q_uu = R``,
        ``Q_dd = -gamma^2 I`` ((20) with ``Pdot + M + PA + A'P`` replaced through (11)).
        """
        P = self.value_matrix(t)
        Kh, Lh = self.critic_gains(t)
        n, m = self.n, self.m
        Q = np.zeros((self.B, self.N, self.N))
        Q[:, :n, :n] = P + np.swapaxes(Kh, 1, 2) @ self.R @ Kh - self.gamma2 * np.swapaxes(Lh, 1, 2) @ Lh
        Q[:, :n, n:n + m] = np.swapaxes(Kh, 1, 2) @ self.R
        Q[:, n:n + m, :n] = self.R @ Kh
        Q[:, :n, n + m:] = self.gamma2 * np.swapaxes(Lh, 1, 2)
        Q[:, n + m:, :n] = self.gamma2 * Lh
        Q[:, n:n + m, n:n + m] = self.R
        Q[:, n + m:, n + m:] = -self.gamma2 * np.eye(self.q)
        return Q

    def weights(self, index: int = 0):
        """Flattened critic (the learned map), control actor and disturbance actor weights of one game."""
        sol = self.solutions[index]
        Wc = sol.Lmap.ravel() if sol is not None and sol.Lmap is not None else np.zeros(self.layout.p * self.layout.nP)
        c = self.ca[index]
        Wa = self.WaT[index] + c * (self.Wa0[index] - self.WaT[index])
        Wd = self.WdT[index] + self.cd[index] * (self.Wd0[index] - self.WdT[index])
        return Wc, Wa.ravel(), Wd.ravel()

    def buffer_rank(self) -> np.ndarray:
        """Numerical rank of each game's scaled regression (of ``p = nP + n m + n q`` columns)."""
        out = np.zeros(self.B, dtype=int)
        for bi in range(self.B):
            d = np.sqrt(np.diag(self.G[bi]))
            ok = d > 0
            if ok.any():
                Gs = self.G[bi][np.ix_(ok, ok)] / np.outer(d[ok], d[ok])
                ev = np.linalg.eigvalsh(Gs)
                out[bi] = int(np.sum(ev > 1e-13 * ev[-1]))
        return out

    @property
    def G(self) -> np.ndarray:
        """``sum c phi phi'`` (B, p, p): the least-squares normal matrix without the intercept (a view)."""
        p = self.layout.p
        return self.Gi[:, :p, :p]

    @property
    def Hs(self) -> np.ndarray:
        """``sum c phi dphi'`` (B, p, nP) without the intercept (a view)."""
        return self.Hi[:, :self.layout.p]

    @property
    def buf_count(self) -> np.ndarray:
        """Windows in each game's replay buffer."""
        return self.rows

    # -- horizon ------------------------------------------------------------------------
    def _reset_stats(self, x0: np.ndarray, t0: float) -> None:
        """The horizon's statistics and sampled state, written in place (the kernel's arrays are never
        replaced: a :class:`~rrtqx.learning.batch.LearnerBatch` holds them as rows of its own)."""
        B, n = self.B, self.n
        self.t = float(t0)
        if not hasattr(self, "xhat"):
            self.xhat, self.x_prev = np.zeros((B, n)), np.zeros((B, n))
            self.u_hold, self.d_hat = np.zeros((B, self.m)), np.zeros((B, self.q))
            self.C, self.last_event_t, self.min_iet, self.sum_iet = (np.zeros(B) for _ in range(4))
            self.events, self.thr_nonpos = np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64)
            self.gap, self.threshold, self.event_mask = np.zeros(B), np.zeros(B), np.zeros(B, dtype=bool)
        self.xhat[...] = x0
        self.x_prev[...] = x0
        self.C[...] = 0.0
        self.events[...] = 0
        self.last_event_t[...] = self.t
        self.min_iet[...] = np.inf
        self.sum_iet[...] = 0.0
        self.thr_nonpos[...] = 0
        self.gap[...] = 0.0
        self.threshold[...] = 0.0
        self.event_mask[...] = False
        self.next_solve = self.t + self._solve_interval()
        self.next_rule = getattr(self, "next_rule", self.solve_every)

    def _solve_interval(self) -> float:
        """``first_solve_every`` until every game has a critic, then ``solve_every``; while every unsolved
        critic failed on noise alone (full rank, error bound too large: more data is what helps), the interval
        doubles with each such solve, up to ``solve_every``."""
        solved = all(s_ is not None and s_.ok for s_ in self.solutions)
        if solved:
            return self.solve_every
        return min(self.solve_every, self.first_solve_every * 2.0 ** min(self.noisy_fails, 30))

    def reset(self, x0: np.ndarray, t0: float = 0.0, probe: bool = True) -> None:
        """Start a horizon (a game, a BVP) at state ``x0`` (B, n) and game time ``t0``.

        The sampled state and the held control are set (r_0 = t0), a fresh probe is drawn
        (``probe=False``: none this horizon), the replay buffer and the critic are kept.
        """
        x0 = np.asarray(x0, float).reshape(self.B, self.n)
        self._close_window()
        self.thr_nonpos_total += self.thr_nonpos
        self._reset_stats(x0, t0)
        Ga, Gd = self.gains(self.t)
        self.u_hold[...] = np.einsum("bmn,bn->bm", Ga, x0)
        self.d_hat[...] = np.einsum("bqn,bn->bq", Gd, x0)
        self.probe_on = bool(probe)
        for bi in range(self.B):
            pr = self.probes[bi]
            pr.arm(self.M, self.R, x0[bi])
            self.amp[bi] = pr.amplitude if (probe and pr.active) else 0.0
            self.omega[bi], self.phase[bi] = draw_probe(self.rng, self.m, self.cfg.T, self.cfg.dt, self.rule)
        self.horizons += 1

    def control(self) -> np.ndarray:
        """The held control plus the probe (while it is on)."""
        u = np.empty((self.B, self.m))
        probe_into(u, self.u_hold, self.amp, self.omega, self.phase, self.t)
        return u

    def kernel_args(self):
        """(constants, state) tuples in the order of :func:`rrtqx.learning._consistent_kernel.consistent_observe`.

        Built once: the kernel and every method update these arrays in place, never replace them."""
        if self._args is None:
            tr = self.trig
            named = {"M": self.M, "R": self.R, "gamma2": self.gamma2, "lminM": tr.lmin_M, "lminR": tr.lmin_R,
                     "denom": tr.denominator, "one_minus_beta2": tr.one_minus_beta2, "upper_bar": tr.upper_bar,
                     "dwell": self.dwell, "alpha_a": float(self.cfg.alpha_a), "alpha_d": float(self.cfg.alpha_d),
                     "T": float(self.cfg.T), "fi": self.feat.i, "fj": self.feat.j, "fscale": self.feat.feature_scale,
                     "spw": int(self.spw)}
            self._args = tuple(named[c] for c in KERNEL_CONSTS), tuple(getattr(self, a) for a in KERNEL_STATE)
        return self._args

    def observe(self, x: np.ndarray, u: np.ndarray, d: np.ndarray, h: float | None = None,
                close: bool = False, t: float | None = None) -> np.ndarray:
        """One sample: the state ``x`` (B, n) reached after holding ``u`` (B, m) under the measured ``d`` (B, q).

        ``h`` is the step length (default dt), ``t`` the sample time (default the previous one plus
        h; the compiled loop passes the grid's time), ``close`` ends the open replay window.
        Returns the event mask (B,).
        """
        h = self.cfg.dt if h is None else float(h)
        t = self.t + h if t is None else float(t)
        x = np.ascontiguousarray(x, dtype=float).reshape(self.B, self.n)
        u = np.ascontiguousarray(u, dtype=float).reshape(self.B, self.m)
        d = np.ascontiguousarray(d, dtype=float).reshape(self.B, self.q)
        c, s = self.kernel_args()
        consistent_observe(np.full(self.B, t), h, bool(close), x, u, d, self.x_prev, *c, *s)
        self.x_prev[...] = x
        self.t = t
        return self.event_mask

    # -- the critic -------------------------------------------------------------------
    def _close_window(self) -> None:
        """Close every open replay window (a window never straddles two horizons)."""
        flush_windows(self.x_prev, self.feat.i, self.feat.j, self.feat.feature_scale, self.wtheta, self.wxx,
                      self.wxa, self.wcount, self.Gi, self.Hi, self.Y, self.rows, self.wlen, self.zprev, self.zn,
                      self.Zi, self.Hz, self.Gb, self.Hb, self.Yb)

    def due(self) -> bool:
        """Whether a mid-horizon solve is due (probing, or no critic yet, and ``solve_every`` elapsed)."""
        if self.t < self.next_solve - 0.5 * self.cfg.dt:
            return False
        return any(self.probes[bi].active or not (self.solutions[bi] and self.solutions[bi].ok)
                   for bi in range(self.B) if self.active[bi])

    def checkpoint(self) -> None:
        """Mid-horizon: arm a probe that had no nonzero state yet, and solve the critic if :meth:`due`."""
        for bi in range(self.B):
            pr = self.probes[bi]
            if pr.a0 == 0.0 and pr.active and self.probe_on:
                pr.arm(self.M, self.R, self.x_prev[bi])
                self.amp[bi] = pr.amplitude
        if self.due():
            self.solve()
            self.next_solve = self.t + self._solve_interval()

    def end_horizon(self) -> None:
        """End of a horizon: close the replay window and solve the critic."""
        self._close_window()
        self.solve()

    end_episode = end_horizon

    def solve(self) -> None:
        """Solve every game's critic from its replay buffer and move the actors' targets there.

        On success the actors keep their current gains as the start of their relaxation
        (``W0``) and take the critic's nodal gains as targets; on failure they keep what they had.
        The probe rule (:class:`~rrtqx.learning.excitation.ProbeState`) sees every solve's diagnostics
        and may stop the probe at any of them; it adapts the amplitude once per ``solve_every``
        seconds of recorded data (not per solve, so frequent early solves do not inflate it).
        """
        c = self.cfg
        noisy = True
        data_time = float(np.max(self.rows)) * self.spw * c.dt  # seconds of data in the replay buffer
        adapt = data_time >= self.next_rule - 0.5 * self.spw * c.dt
        if adapt:
            self.next_rule = data_time + self.solve_every
        for bi in range(self.B):
            if not self.active[bi]:
                continue
            sol = solve_critic(self.Gi[bi], self.Hi[bi], self.Y[bi], int(self.rows[bi]), self.layout,
                               self.M, self.R, c.gamma, self.P_T, c.T, self.nodes,
                               iv=(self.Zi[bi], self.Hz[bi]) if self.estimator == "iv" else None,
                               blocks=(self.Gb[bi], self.Hb[bi], self.Yb[bi]), dt=c.dt,
                               difference_ratio=difference_ratio(self.sd[bi]))
            self.solves[bi] += 1
            prev = self.solutions[bi]
            noisy = noisy and (sol.ok or sol.noise_limited)
            if sol.ok or prev is None or not prev.ok:
                self.solutions[bi] = sol
            if sol.ok:
                self.target_moved[bi] = True
                self.Wa0[bi] = self.WaT[bi] + self.ca[bi] * (self.Wa0[bi] - self.WaT[bi])
                self.WaT[bi] = -np.swapaxes(sol.K, 1, 2)
                self.ca[bi] = 1.0
                self.Wd0[bi] = self.WdT[bi] + self.cd[bi] * (self.Wd0[bi] - self.WdT[bi])
                self.WdT[bi] = np.swapaxes(sol.L, 1, 2)
                self.cd[bi] = 1.0
            if sol.groups:
                Lg = sol.groups["L"]
                d_informative = Lg["identifiable"] or "zero" not in Lg["reason"]
                pr = self.probes[bi]
                pr.update(sol.groups, d_informative, adapt=adapt, noise_limited=sol.noise_limited)
                if sol.noise_limited and pr.boost():
                    pr.history[-1].update(residual=sol.residual, difference_ratio=sol.difference_ratio)
                    self._forget(bi)
                    noisy = False
                self.amp[bi] = pr.amplitude if (pr.active and self.probe_on) else 0.0
        self.noisy_fails = self.noisy_fails + 1 if noisy else 0

    def _forget(self, bi: int) -> None:
        """Empty game ``bi``'s replay buffer (its sums); the open window goes on."""
        for a_ in (self.Gi, self.Hi, self.Y, self.Zi, self.Hz, self.zprev, self.Gb, self.Hb, self.Yb, self.sd):
            a_[bi] = 0.0
        self.rows[bi] = 0
        self.zn[bi] = 0
        self.next_rule = min(self.next_rule, self.solve_every)  # the probe rule adapts on the new data's clock

    def deactivate(self, index: int) -> None:
        """Stop one game of the batch (it diverged); its statistics stay as they are."""
        self.active[index] = False

    def diagnostics(self, index: int = 0) -> dict:
        """JSON-ready state of one game's learner: critic, excitation, buffer, trigger blind spot."""
        sol = self.solutions[index]
        critic = sol.summary() if sol is not None else {"solved": False, "reason": "no solve yet", "rows": 0,
                                                         "residual": None, "groups": {}, "escape_time": None}
        return {"critic": critic, "solves": int(self.solves[index]), "buffer_windows": int(self.rows[index]),
                "buffer_rank": int(self.buffer_rank()[index]), "buffer_columns": self.layout.p,
                "excitation": self.probes[index].summary(), "actor_basis": f"hat:{self.K - 1}",
                "threshold_nonpositive_samples": int(self.thr_nonpos_total[index] + self.thr_nonpos[index])}

    def actor_gain_at(self, index: int, t: float) -> np.ndarray:
        """The control actor's gain ``W_a' mu(t)`` of one game, through the compiled kernel's own routine."""
        out = np.empty((self.m, self.n))
        actor_gain(self.Wa0[index], self.WaT[index], float(self.ca[index]), float(t), float(self.cfg.T), out)
        return out
