"""Algorithm 1 of the paper: RRT^X waypoints as a sequence of BVPs, each a game the learner solves.

=================================  ===============================================================
module                             holds
=================================  ===============================================================
:mod:`~rrtqx.navigation.parts`     lines 1-4: the world, the plant, the controller, the
                                   disturbance and the planner's generator, built once
:mod:`~rrtqx.navigation.navigator` the stages (lines 5-20): act and learn (line 7), augment
                                   (lines 8-13), evaluate rho (lines 14-18), perceive and replan
                                   (line 20), and the design choices the paper leaves open
:mod:`~rrtqx.navigation.augmentation`  the kinodynamic distance (7) and the augmentation (8)
:mod:`~rrtqx.navigation.loop`      :func:`navigate`: one run, start to goal
:mod:`~rrtqx.navigation.result`    :class:`NavigationResult`, the record of a run
:mod:`~rrtqx.navigation.fleet`     several vehicles in one city, each its own navigator
=================================  ===============================================================
"""

from rrtqx.navigation.augmentation import (
           augment,
           augmentation_radius,
           kinodynamic_distance,
)
from rrtqx.navigation.loop import navigate
from rrtqx.navigation.navigator import GAIN_GRID_POINTS
from rrtqx.navigation.parts import absolute_hold_input
from rrtqx.navigation.result import NavigationResult

__all__ = ["kinodynamic_distance", "augmentation_radius", "augment", "navigate", "NavigationResult",
           "absolute_hold_input", "GAIN_GRID_POINTS"]
