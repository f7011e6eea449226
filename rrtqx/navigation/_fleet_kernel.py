"""Line 7 of a fleet's vehicles in one compiled call (:func:`act_rows`).

Each vehicle's step is what :meth:`rrtqx.navigation.navigator.Navigator.act` computes alone, by the same
compiled routines: its learner's held control and probe (:func:`~rrtqx.learning._consistent_kernel.probe_into`),
the plant's step (:func:`~rrtqx.sim.plant.zoh_step`) and the step's check and running cost
(:func:`~rrtqx.navigation._step_kernel.stage`), and at the state reached the distance to the city's
buildings (:func:`~rrtqx.sim.city.box_clearance`) and the kinodynamic distance (7) in floats as
:func:`~rrtqx.navigation.augmentation.kinodynamic_distance` computes it for one state
(:func:`~rrtqx.navigation._step_kernel.kinodynamic_distance_3d`). Only the call is
shared: one for the fleet instead of five per vehicle.
"""

from __future__ import annotations

from rrtqx._jit import cached_njit
from rrtqx.learning import _consistent_kernel
from rrtqx.learning._consistent_kernel import probe_into
from rrtqx.navigation import _step_kernel
from rrtqx.navigation._step_kernel import kinodynamic_distance_3d, stage
from rrtqx.sim import city as _city
from rrtqx.sim import plant as _plant
from rrtqx.sim.city import box_clearance
from rrtqx.sim.plant import zoh_step

__all__ = ["act_rows"]

_NJ = cached_njit(deps=(_consistent_kernel, _step_kernel, _plant, _city))


@_NJ
def act_rows(rows, t, u_hold, amp, omega, phase, D, XB, XR, XB0, Ad, Bd, Fd, M, R, g2, h, bound, lo, hi, U, X, XN,
             ok, cost, energy, dist, drob):
    """For each vehicle r of ``rows`` (its learner's clock ``t[r]`` and probe rows, its disturbance ``D[r]``,
    error state ``XB[r]``, waypoint state ``XR[r]``, the BVP's first error state ``XB0[r]``, its plant's and
    cost's matrices; the city's boxes ``lo, hi``): the control ``U[r]``, the error state reached
    ``XN[r] = Ad XB + Bd U + Fd D``, the state ``X[r] = XN[r] + XR[r]``, the step's ``ok[r], cost[r],
    energy[r]``, and there the distance to the buildings ``dist[r]`` and the kinodynamic distance ``drob[r]``."""
    for r in rows:
        probe_into(U[r:r + 1], u_hold[r:r + 1], amp[r:r + 1], omega[r:r + 1], phase[r:r + 1], t[r])
        zoh_step(XB[r], U[r], D[r], Ad[r], Bd[r], Fd[r], XN[r])
        for i in range(X.shape[1]):
            X[r, i] = XN[r, i] + XR[r, i]
        ok[r], cost[r], energy[r] = stage(X[r], XB[r], XN[r], U[r], D[r], M[r], R[r], g2[r], h, bound[r])
        dist[r] = box_clearance(X[r, :3], lo, hi)
        drob[r] = kinodynamic_distance_3d(XB0[r], XN[r])
