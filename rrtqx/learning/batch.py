"""Many single-game consistent learners stepping in one compiled call: :class:`LearnerBatch`.

The vehicles of a fleet each own a :class:`~rrtqx.learning.consistent.ConsistentLearner` of one game:
its own clock (the game time of its BVP), probe, critic and solve schedule. Stepped one by one, every
vehicle pays the call of the compiled kernel, whose arguments number sixty. The batch makes the
arrays the kernel reads and writes (``KERNEL_STATE`` and ``x_prev``, and the probe's) rows of shared ``(K, ...)``
arrays, each learner keeping a view of its row, and steps every learner that observes at this step
in one call of :func:`~rrtqx.learning._consistent_kernel.consistent_observe` with a clock per game.
Everything else a learner does (its checkpoint, solves, resets) stays its own, so a learner in a
batch computes what it computes alone, bit for bit (``tests/test_fleet.py``).
"""

from __future__ import annotations

import numpy as np

from rrtqx.learning._consistent_kernel import consistent_observe
from rrtqx.learning.consistent import KERNEL_CONSTS, KERNEL_STATE, ConsistentLearner

__all__ = ["LearnerBatch", "batchable", "PROBE_STATE"]

#: the probe's arrays, shared too, so that a fleet computes every vehicle's control in one call
#: (:func:`rrtqx.navigation._fleet_kernel.act_rows`)
PROBE_STATE = ("amp", "omega", "phase")

#: the kernel's constants that are per game (the trigger's 1 - beta^2), by their place among
#: ``KERNEL_CONSTS``; the others must agree
_PER_GAME_CONSTS = (KERNEL_CONSTS.index("one_minus_beta2"),)


def batchable(learners) -> bool:
    """Whether the learners can share a batch: consistent learners of one game each, with the same constants."""
    learners = list(learners)
    if len(learners) < 2 or not all(type(lr) is ConsistentLearner and lr.B == 1 for lr in learners):
        return False
    c0 = learners[0].kernel_args()[0]
    return all(_same(a, b) for lr in learners[1:] for i, (a, b) in enumerate(zip(c0, lr.kernel_args()[0]))
               if i not in _PER_GAME_CONSTS)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))
    return a == b


class LearnerBatch:
    """K consistent learners (one game each) whose kernel state lives in shared rows.

    Parameters
    ----------
    learners : list of ConsistentLearner
        Learners with ``batch == 1`` and equal constants (:func:`batchable`); from now on each holds
        views of its row of the batch's arrays.
    """

    def __init__(self, learners):
        self.learners = list(learners)
        if not batchable(self.learners):
            raise ValueError("learners: expected two or more consistent learners of one game with equal constants")
        K = len(self.learners)
        for name in KERNEL_STATE + ("x_prev",) + PROBE_STATE:
            big = np.ascontiguousarray(np.concatenate([getattr(lr, name) for lr in self.learners]))
            for j, lr in enumerate(self.learners):
                setattr(lr, name, big[j:j + 1])
            setattr(self, "_" + name, big)
        for lr in self.learners:
            lr._args = None  # its kernel arguments now name the views
        c = list(self.learners[0].kernel_args()[0])
        for i in _PER_GAME_CONSTS:
            c[i] = np.concatenate([np.atleast_1d(lr.kernel_args()[0][i]) for lr in self.learners])
        self.consts = tuple(c)
        self._stepping = np.zeros(K, dtype=bool)
        n, m, q = self.learners[0].n, self.learners[0].m, self.learners[0].q
        self.t, self.x, self.u, self.d = np.zeros(K), np.zeros((K, n)), np.zeros((K, m)), np.zeros((K, q))
        #: the kernel's state arguments: the shared arrays (never replaced), with ``active`` restricted to the
        #: games stepping (``_stepping``, written in place)
        self._state = tuple(self._stepping if name == "active" else getattr(self, "_" + name) for name in KERNEL_STATE)

    def observe(self, samples: dict, h: float) -> dict:
        """One sample of the learners in ``samples`` (index -> (x, u, d), one game's arrays) over a step ``h``.

        Each learner's clock advances by ``h`` as in :meth:`ConsistentLearner.observe`; the others are
        untouched. Returns index -> whether its control updated (an event).
        """
        self._stepping[:] = False
        for j, (x, u, d) in samples.items():
            lr = self.learners[j]
            self._stepping[j] = bool(lr.active[0])
            self.t[j] = lr.t + h
            self.x[j], self.u[j], self.d[j] = x, u, d
        consistent_observe(self.t, float(h), False, self.x, self.u, self.d, self._x_prev, *self.consts,
                           *self._state)
        out = {}
        for j in samples:
            lr = self.learners[j]
            lr.x_prev[0] = self.x[j]
            lr.t = float(self.t[j])
            out[j] = bool(self._event_mask[j])
        return out
