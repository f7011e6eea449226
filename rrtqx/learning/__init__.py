"""Robust intermittent Q-learning (Section IV): model-free by construction.

:class:`~rrtqx.learning.paper.PaperLearner` is the learner as the paper writes it;
:class:`~rrtqx.learning.consistent.ConsistentLearner` is an off-policy variant with a consistent
critic. Neither ever sees the plant matrices (see :mod:`rrtqx.learning.config`).
"""

from rrtqx.learning.config import LearnerConfig

__all__ = ["LearnerConfig"]
