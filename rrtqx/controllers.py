"""The one interface through which the navigation drives a BVP: learners and baselines alike.

Algorithm 1 only asks a controller for an input, shows it what happened, and tells it when a BVP
starts and ends. Both learners (:class:`LearnerController`) and the zero baseline
(:class:`ZeroController`) implement it here; the saddle-point oracle, which needs the model, lives
in the verification wing (:class:`rrtqx_verify.truth.oracle.OracleController`) and plugs into the same
loop. Every BVP is the same game in error coordinates (the game clock restarts at 0 at every BVP).

Methods
-------
``begin_bvp(xbar0)``
    A BVP starts at error state ``xbar0`` (n,); the game clock is 0.
``control()``
    The input (m,) to hold over the next step.
``observe(xbar, u, d, h)``
    The error state reached after holding ``u`` under the measured ``d`` for ``h`` seconds;
    returns True at a control update (an event).
``end_bvp()``
    The BVP is over (waypoint reached, horizon elapsed, or a replan moved the waypoint).
``bvp_stats()``
    ``events``, ``sum_iet``, ``min_iet`` of the BVP that just ran.
``gain_table(t)``
    The feedback gain ``K(t)`` (u = -K x) the controller would apply at game times ``t``, shape
    (len(t), m, n), for the verification wing's gain error per BVP (None: no gain to compare).
``diagnostics()``
    JSON-ready state (the consistent learner's critic and probe).
"""

from __future__ import annotations

import math

import numpy as np

from rrtqx.learning.config import LearnerConfig

__all__ = ["Controller", "LearnerController", "ZeroController", "make_controller"]


class Controller:
    """Base class: the interface above, with inert defaults."""

    name = "controller"
    m = 0

    def begin_bvp(self, xbar0: np.ndarray) -> None:
        """A BVP starts at ``xbar0`` (game clock 0)."""

    def control(self) -> np.ndarray:
        """The input to hold over the next step."""
        return np.zeros(self.m)

    def observe(self, xbar: np.ndarray, u: np.ndarray, d: np.ndarray, h: float) -> bool:
        """The state reached after one step; True at a control update."""
        return False

    def end_bvp(self) -> None:
        """The BVP is over."""

    def bvp_stats(self) -> dict:
        """``events``, ``sum_iet``, ``min_iet`` of the last BVP."""
        return {"events": 0, "sum_iet": 0.0, "min_iet": math.inf}

    def gain_table(self, t: np.ndarray) -> np.ndarray | None:
        """``K(t)`` (u = -K x) at game times ``t``, or None."""
        return None

    def held(self) -> tuple[np.ndarray, np.ndarray | None] | None:
        """``(v, K)``: the held part ``v`` of the input :meth:`control` returns (the rest is a probe),
        and the gain ``K`` of the last update (``v = -K x`` at the state of the last
        :meth:`begin_bvp`, or of the last :meth:`observe` that returned True); None when the
        controller cannot say (the verification wing's reach tubes then have no verdict)."""
        return None

    def diagnostics(self) -> dict:
        """JSON-ready state."""
        return {}


class ZeroController(Controller):
    """``u = 0``: the baseline that shows what the plant does on its own.

    Parameters
    ----------
    m, n : int
        Numbers of inputs and states.
    """

    name = "zero"

    def __init__(self, m: int, n: int):
        self.m, self.n = int(m), int(n)

    def gain_table(self, t: np.ndarray) -> np.ndarray:
        """Zero gains."""
        return np.zeros((len(t), self.m, self.n))

    def held(self) -> tuple[np.ndarray, np.ndarray]:
        """Nothing held, a zero gain."""
        return np.zeros(self.m), np.zeros((self.m, self.n))


class LearnerController(Controller):
    """A learner of :mod:`rrtqx.learning` (batch of 1) behind the controller interface.

    Parameters
    ----------
    learner : PaperLearner or ConsistentLearner
        The learner. The consistent learner keeps one critic and one replay buffer for the whole
        navigation (every BVP is the same game), re-solving at least once per BVP; the paper's
        learner draws fresh random weights per BVP unless ``fresh_weights`` is False (VI-B).
    fresh_weights : bool
        Paper's learner only: ``init_weights()`` at every BVP.
    """

    def __init__(self, learner, fresh_weights: bool = True):
        self.lrn = learner
        self.name = learner.name
        self.m = learner.m
        self.fresh = bool(fresh_weights) and hasattr(learner, "init_weights")
        self.t = 0.0
        self._K = None

    @property
    def config(self) -> LearnerConfig:
        """The learner's design constants."""
        return self.lrn.cfg

    def begin_bvp(self, xbar0: np.ndarray) -> None:
        """Reset the learner for a new game (fresh weights for the paper's learner in VI-B)."""
        if self.fresh:
            self.lrn.init_weights()
        self.lrn.reset(np.asarray(xbar0, float)[None, :], 0.0)
        self.t = 0.0
        self._K = self._jump_gain()

    def _jump_gain(self) -> np.ndarray:
        """The control actor's gain now (u = -K x): the compiled kernel's own routine where the learner has one."""
        at = getattr(self.lrn, "actor_gain_at", None)
        return -(at(0, self.lrn.t) if at is not None else self.lrn.gains(self.lrn.t)[0][0])

    def control(self) -> np.ndarray:
        """The learner's held control (plus its probe)."""
        return self.lrn.control()[0]

    def observe(self, xbar: np.ndarray, u: np.ndarray, d: np.ndarray, h: float) -> bool:
        """One sample of the learner; the consistent learner may also solve its critic here."""
        ev = self.lrn.observe(np.asarray(xbar, float)[None, :], np.asarray(u, float)[None, :],
                              np.asarray(d, float)[None, :], h)
        return self.observed(bool(ev[0]), h)

    def observed(self, event: bool, h: float) -> bool:
        """After the learner's sample (:meth:`observe`, or a :class:`~rrtqx.learning.batch.LearnerBatch` that
        stepped it): the game clock, the gain of a jump, and the learner's checkpoint; returns ``event``."""
        self.t = min(self.t + h, self.lrn.cfg.T)
        if event:  # the gain of the jump, before a critic solve moves the actor's target
            self._K = self._jump_gain()
        if hasattr(self.lrn, "checkpoint"):
            self.lrn.checkpoint()
        return event

    def end_bvp(self) -> None:
        """Close the learner's horizon (the consistent learner solves its critic)."""
        if hasattr(self.lrn, "end_horizon"):
            self.lrn.end_horizon()

    def bvp_stats(self) -> dict:
        """Events and inter-event times of the last BVP."""
        lrn = self.lrn
        return {"events": int(lrn.events[0]), "sum_iet": float(lrn.sum_iet[0]),
                "min_iet": float(lrn.min_iet[0]) if lrn.events[0] else math.inf}

    def gain_table(self, t: np.ndarray) -> np.ndarray:
        """The control actor's gain ``-W_a' mu(t)`` on the game-time grid ``t``."""
        return np.stack([-self.lrn.gains(float(tk))[0][0] for tk in t])

    def held(self) -> tuple[np.ndarray, np.ndarray | None]:
        """The learner's held control and the actor gain of its last jump (the probe is the rest)."""
        return np.array(self.lrn.u_hold[0], float), self._K

    def diagnostics(self) -> dict:
        """The learner's diagnostics (consistent learner), else {}."""
        return self.lrn.diagnostics() if hasattr(self.lrn, "diagnostics") else {}


def make_controller(kind: str, config: LearnerConfig, rng: np.random.Generator, fresh_weights: bool = True,
                    m: int | None = None) -> Controller:
    """A controller by name: ``"paper"`` or ``"consistent"`` (learners) or ``"zero"``.

    Parameters
    ----------
    kind : str
        Controller name.
    config : LearnerConfig
        Design constants (learners).
    rng : numpy.random.Generator
        The learner's generator.
    fresh_weights : bool
        See :class:`LearnerController`.
    m : int, optional
        Inputs (zero controller; default ``config.m``).
    """
    if kind == "zero":
        return ZeroController(config.m if m is None else m, config.n)
    from rrtqx.sim.game import make_learner

    return LearnerController(make_learner(kind, config, batch=1, rng=rng), fresh_weights=fresh_weights)
