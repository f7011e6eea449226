"""The specification of the navigation in signal temporal logic, monitored by rtamt.

The navigation must stay clear of every tree and reach the goal by the deadline ``T``::

    always (clearance > 0) and eventually (goal_distance <= reach_radius)

over the trace on ``[0, T]``: the falsifier runs the navigation with ``max_time = T`` and
:meth:`Trace.from_history` cuts any longer trace at ``T``, so on that trace ``always`` and
``eventually`` are ``always[0,T]`` and ``eventually[0,T]``. (rtamt's discrete-time offline monitor
evaluates a bounded operator in time quadratic in its window, 27 s for a window of 600 s at 10 ms; the
unbounded operators on the cut trace give the same value in linear time.)

The signals are the navigation's own, one sample per simulation step (``history["signals"]``,
:meth:`rrtqx.navigation.navigator.Navigator.goal_signal`): the true clearance (distance to the true
trees minus the robot radius; the navigation counts a collision at every step with clearance <= 0),
the goal distance and the reach radius (in the goal's BVP ``||xbar||`` and the goal's admissible
window ``rho max(D_0, delta)``, the test that ends the navigation as reached; before it, the distance to
the goal at rest and 0). So the monitor sees exactly what the navigation decided.

Robustness (rtamt's quantitative semantics): ``min(min_t clearance(t), max_t (reach_radius -
goal_distance)(t))``; negative means violated. A clearance of exactly 0, a collision for the
navigation, has robustness 0, the boundary of the specification.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rrtqx.errors import ParameterError

__all__ = ["SAFETY", "REACH", "SPECIFICATION", "Trace", "Robustness", "monitor", "robustness"]

#: The safety conjunct.
SAFETY = "always (clearance > 0)"
#: The reach conjunct (on the trace cut at the deadline).
REACH = "eventually (goal_distance <= reach_radius)"
#: The specification.
SPECIFICATION = f"({SAFETY}) and ({REACH})"
_VARIABLES = ("clearance", "goal_distance", "reach_radius")


@dataclass(frozen=True, eq=False)
class Trace:
    """The signals of one navigation on ``[0, T]``: time and the three variables, one sample per step."""

    t: np.ndarray
    clearance: np.ndarray
    goal_distance: np.ndarray
    reach_radius: np.ndarray
    dt: float

    @classmethod
    def from_history(cls, history: dict, dt: float, deadline: float) -> "Trace":
        """The trace of a recorded navigation (``history["signals"]``), cut at ``deadline``.

        Parameters
        ----------
        history : dict
            ``NavigationResult.history`` of a navigation run with ``record=True``.
        dt : float
            The navigation's step (the monitor's sampling period).
        deadline : float
            T: samples after it are dropped.

        Raises
        ------
        ParameterError
            A history without the per-step signals (a navigation run without ``record``).
        """
        sig = history.get("signals")
        if not sig:
            raise ParameterError("falsify: the navigation's history has no signals (run it with record=True)")
        t = np.asarray(sig["t"], float)
        keep = t <= deadline + 1e-9
        return cls(t[keep], *(np.asarray(sig[k], float)[keep] for k in _VARIABLES), dt=float(dt))

    def __len__(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class Robustness:
    """The robustness of a trace: of the specification and of each conjunct, and what was violated."""

    value: float
    safety: float
    reach: float
    violation: dict | None

    @property
    def violated(self) -> bool:
        """The specification is violated (negative robustness)."""
        return self.value < 0.0


def _sampling(dt: float) -> tuple[int, str]:
    """The navigation's step as an integer period in the finest rtamt unit that holds it."""
    for unit, scale in (("ms", 1e3), ("us", 1e6), ("ns", 1e9)):
        v = dt * scale
        if abs(v - round(v)) <= 1e-9 * max(1.0, v) and round(v) >= 1:
            return int(round(v)), unit
    raise ParameterError(f"navigation.dt: expected a step of whole nanoseconds for the monitor; found {dt!r}")


def monitor(formula: str, trace: Trace) -> float:
    """The robustness at time 0 of ``formula`` over ``trace``, computed by rtamt.

    Parameters
    ----------
    formula : str
        An STL formula in rtamt's syntax over ``clearance``, ``goal_distance`` and ``reach_radius``.
    trace : Trace
        A non-empty trace.

    Returns
    -------
    float
        rtamt's quantitative robustness (discrete time, offline) at the first sample.
    """
    import rtamt

    spec = rtamt.StlDiscreteTimeSpecification()
    for v in _VARIABLES:
        spec.declare_var(v, "float")
    period, unit = _sampling(trace.dt)
    spec.set_sampling_period(period, unit, 0.1)
    spec.spec = formula
    spec.parse()
    data = {"time": trace.t.tolist()}
    for v in _VARIABLES:
        data[v] = getattr(trace, v).tolist()
    return float(spec.evaluate(data)[0][1])


def robustness(trace: Trace, deadline: float) -> Robustness:
    """The robustness of the specification over ``trace``, each conjunct's, and the violation.

    Parameters
    ----------
    trace : Trace
        The navigation's signals on ``[0, deadline]``.
    deadline : float
        T, named in the violation.

    Returns
    -------
    Robustness
        ``violation`` (None when the specification holds): ``what`` (``"collision"`` or
        ``"goal not reached"``), ``time`` (the first step with clearance <= 0, or the deadline), and
        the numbers that say it.
    """
    if len(trace) == 0:  # the rover never moved: no path was ever found
        return Robustness(-math.inf, math.inf, -math.inf,
                          {"what": "goal not reached", "time": float(deadline), "line": "the rover never moved "
                           f"(no path to the goal) by the deadline T = {deadline:g} s"})
    value, safety, reach = (monitor(f, trace) for f in (SPECIFICATION, SAFETY, REACH))
    violation = None
    if safety < 0.0:
        k = int(np.argmax(trace.clearance <= 0.0))
        j = int(np.argmin(trace.clearance))
        violation = {"what": "collision", "time": float(trace.t[k]), "least_clearance": float(trace.clearance[j]),
                     "least_clearance_time": float(trace.t[j]),
                     "line": f"collision at t = {trace.t[k]:.4g} s (least clearance {trace.clearance[j]:.4g} at "
                             f"t = {trace.t[j]:.4g} s)"}
    elif reach < 0.0:
        violation = {"what": "goal not reached", "time": float(min(trace.t[-1], deadline)),
                     "closest_margin": float(reach),
                     "line": f"goal not reached by t = {min(trace.t[-1], deadline):.4g} s (deadline {deadline:g} s; "
                             f"closest the goal's window came: {-reach:.4g} away)"}
    return Robustness(value, safety, reach, violation)
