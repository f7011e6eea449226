"""What the learner is allowed to know: the design constants, never the plant.

ARCHITECTURE.md, wall 1: :mod:`rrtqx.learning` receives the measured state, the applied input,
the measured disturbance, time and the user's design constants (M, R, gamma, P(T), T, beta, L,
L1, the alphas, the Bellman window). :class:`LearnerConfig` holds exactly these; it has no field
for A, B or F, and no module of :mod:`rrtqx.learning` imports :mod:`rrtqx.sim.plant`,
:mod:`rrtqx.problem` or :mod:`rrtqx.scenario`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.timegrid import sample_times, step_count

__all__ = ["LearnerConfig", "PAPER_OPTIONS"]

#: The named readings of the paper's ambiguities, with the allowed values (first = default).
PAPER_OPTIONS: dict[str, tuple[str, ...]] = {
    "time_basis": ("constant",),  # or "legendre:K"
    "doubling": ("features", "weights"),
    "final_error": ("every_step", "off"),
    "final_error_sign": ("gradient", "as_printed"),
    "blocks": ("known", "learned"),
    "critic_disturbance": ("measured", "actor"),
    "rank_target": ("n+m+q", "full"),
}


@dataclass(frozen=True, eq=False)
class LearnerConfig:
    """Design constants and options of a learner (no plant matrices).

    Parameters
    ----------
    n, m, q : int
        Dimensions of the state, control and disturbance (measured signals).
    M, R : ndarray
        Cost weights of (3).
    gamma : float
        Attenuation level of (3).
    P_T : ndarray
        Final Riccati matrix of (3).
    T : float
        Horizon of the game (seconds).
    dt : float
        Sampling step of the measurements (seconds).
    alpha_c, alpha_a, alpha_d : float
        Learning rates of (35), (36), (37).
    beta, L, L1 : float
        Trigger constants of (41).
    upper_bar : float
        Fraction of the threshold (41) at which an event fires (Section VI-A: 0.95).
    dwell : float or None
        Time regularisation of the trigger: no event fires less than ``dwell`` seconds after the
        previous one; 0 is (41) as printed. None (the default) leaves it to the learner: the paper's
        learner uses 0, the consistent one ``DEFAULT_DWELL_SAMPLES`` samples
        (:func:`rrtqx.learning.trigger.default_dwell`).
    bellman_window : float
        Delta t of (26) and (28), seconds.
    time_basis : str
        ``"constant"`` or ``"legendre:K"`` (see :mod:`rrtqx.learning.basis`).
    doubling, final_error, final_error_sign, blocks, critic_disturbance, rank_target : str
        Readings of the paper's ambiguities (see :class:`rrtqx.learning.paper.PaperLearner`).
    record_every : float
        Spacing of recordData (Algorithm 4) while the rank test asks for data, seconds.
    probe_amplitude : float
        Amplitude of the probing signal added to u while data are recorded.
    init_scale : float
        Standard deviation of the random initial weights (the paper says only "randomly
        initialized"). Default 0.01: with the printed constants, scales of 0.3 and more make the
        disturbance actor's d_hat so large that the threshold of (41) is negative and an event
        fires at every sample (measured on paper-vi-a: 12,000-14,000 events at 0.3-1.0, about
        105 at 0.01; see the closing note of the learner issue and ``rrtqx-verify learn``).
    episodes : int
        Number of episodes (consistent learner: data from several episodes).
    """

    n: int
    m: int
    q: int
    M: np.ndarray
    R: np.ndarray
    gamma: float
    P_T: np.ndarray
    T: float
    dt: float
    alpha_c: float
    alpha_a: float
    alpha_d: float
    beta: float
    L: float
    L1: float
    upper_bar: float = 0.95
    dwell: float | None = None
    bellman_window: float = 0.01
    time_basis: str = "constant"
    doubling: str = "features"
    final_error: str = "every_step"
    final_error_sign: str = "gradient"
    blocks: str = "known"
    critic_disturbance: str = "measured"
    rank_target: str = "n+m+q"
    record_every: float = 0.05
    probe_amplitude: float = 1.0
    init_scale: float = 0.01
    episodes: int = 1
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, allowed in PAPER_OPTIONS.items():
            if name == "time_basis":
                continue
            if getattr(self, name) not in allowed:
                raise ParameterError(f"learner.{name}: expected one of {', '.join(allowed)}; found {getattr(self, name)!r}")
        if not 0.0 <= self.beta < 1.0:
            raise ParameterError(f"trigger.beta: expected a number in [0, 1); found {self.beta}")
        if self.bellman_window < self.dt:
            raise ParameterError(f"learning.bellman_window: expected at least one step dt = {self.dt:g}; "
                                 f"found {self.bellman_window:g}")
        if self.dwell is not None and not (np.isfinite(self.dwell) and self.dwell >= 0.0):
            raise ParameterError(f"trigger.dwell: expected a non-negative number of seconds; found {self.dwell}")
        step_count(self.T, self.dt)
        if self.episodes < 1:
            raise ParameterError(f"episodes: expected a positive integer; found {self.episodes}")

    @property
    def N(self) -> int:
        """Length of U = [x; u; d]."""
        return self.n + self.m + self.q

    @property
    def steps(self) -> int:
        """Number of sampling steps in one horizon (the last one shortened when T is not a multiple of dt)."""
        return step_count(self.T, self.dt)

    def sample_times(self, t0: float = 0.0) -> np.ndarray:
        """Sample times of a horizon from ``t0`` to T (see :mod:`rrtqx.timegrid`)."""
        return sample_times(self.T, self.dt, t0)

    @property
    def window_steps(self) -> int:
        """Bellman window in steps."""
        return max(1, int(round(self.bellman_window / self.dt)))

    def with_(self, **changes) -> "LearnerConfig":
        """A copy with some fields replaced."""
        return replace(self, **changes)
