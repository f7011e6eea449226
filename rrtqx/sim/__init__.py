"""The simulated robot and its world: everything on the simulator's side of the model-free wall.

================================  ================================================================
module                            holds
================================  ================================================================
:mod:`~rrtqx.sim.plant`           the plant (1): ``x' = A x + B u + F d``, exact zero-order hold
:mod:`~rrtqx.sim.disturbance`     the disturbance signals d(t)
:mod:`~rrtqx.sim.world`           forests of convex trees that appear, vanish and move
:mod:`~rrtqx.sim.city`            cities of box buildings on a street grid (3-D)
:mod:`~rrtqx.timegrid`        the sample grid of a horizon
:mod:`~rrtqx.sim.closed_loop`     the compiled closed loop of plant and learner over a horizon
:mod:`~rrtqx.sim.game`            one game learned online (Figure 2): episodes or one online run
================================  ================================================================

Only this package (and the navigation that drives it) holds A, B and F at run time;
:mod:`rrtqx.learning` never imports it (ARCHITECTURE.md, wall 1).
"""
