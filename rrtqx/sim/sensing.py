"""Imperfect sensors and actuators, and the one nonlinear plant option (``[sensing]``, ``[actuation]``, ``[plant]``).

The plant always runs on the true state; what the robot (the learner, the navigation) gets is
what a real one would:

* **Measurement noise** (:class:`MeasurementNoise`): the measured state is ``x + v``, v Gaussian
  with standard deviation ``noise_std`` per state; white, or first-order low-pass coloured
  (``v_{k+1} = a v_k + sqrt(1 - a^2) w_k``, ``a = exp(-2 pi f_c dt)``), which keeps the same
  stationary standard deviation.
* **Input limits and delay** (:meth:`Imperfections.apply`): the input applied at sample k is the commanded
  input of sample ``k - delay_steps`` (zero before the first), clipped to ``|u_i| <= u_max``.
  The learner is told the applied input (a real robot reads back its actuators' commands after
  saturation; a delay it does not know about shows up as a mismatch between the applied input
  and the state's response, which is what the learner then has to live with).
* **Quadratic drag** (:func:`drag_step`): ``x' = A x + B u + F d - c |v| v`` on the velocity
  states, integrated by classical Runge-Kutta (four substeps a sample) with u and d held.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["MeasurementNoise", "Imperfections", "drag_step", "DRAG_SUBSTEPS"]

#: Runge-Kutta substeps per sample of the drag plant.
DRAG_SUBSTEPS = 4


class MeasurementNoise:
    """Noise ``v`` added to the measured state, one draw per sample and game.

    Parameters
    ----------
    spec : SensingSpec
        ``noise_std`` (number or per state) and ``noise_bandwidth`` (Hz or None: white).
    n, batch : int
        State size and number of games.
    dt : float
        Sampling step.
    rng : numpy.random.Generator
        The noise's own generator (the other generators of a run are unchanged by it).
    """

    def __init__(self, spec, n: int, batch: int, dt: float, rng: np.random.Generator):
        self.std = np.broadcast_to(np.asarray(spec.noise_std, float), (n,)).copy()
        self.exact = not np.any(self.std > 0)
        fc = spec.noise_bandwidth
        self.bandwidth = fc
        self.a = 0.0 if fc is None else math.exp(-2.0 * math.pi * float(fc) * dt)
        self.rng = rng
        self.state = self.rng.standard_normal((batch, n)) if not self.exact else np.zeros((batch, n))
        self.n, self.B = n, batch

    def draw(self, steps: int) -> np.ndarray:
        """The next ``steps`` samples of v, shape (steps, B, n) (zeros with exact sensing)."""
        out = np.zeros((steps, self.B, self.n))
        if self.exact:
            return out
        w = self.rng.standard_normal((steps, self.B, self.n))
        if self.a == 0.0:
            return w * self.std
        b = math.sqrt(1.0 - self.a * self.a)
        z = self.state
        for k in range(steps):
            z = self.a * z + b * w[k]
            out[k] = z
        self.state = z
        return out * self.std


@njit(cache=True)
def _drag_rhs(A, B, F, c, mask, x, u, d, out):
    n = x.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += A[i, j] * x[j]
        for j in range(u.shape[0]):
            acc += B[i, j] * u[j]
        for j in range(d.shape[0]):
            acc += F[i, j] * d[j]
        if mask[i]:
            acc -= c * abs(x[i]) * x[i]
        out[i] = acc


@njit(cache=True)
def drag_step(A, B, F, c, mask, x, u, d, h, substeps, xn):
    """``xn``: the state after ``h`` seconds of ``x' = A x + B u + F d - c |x_i| x_i`` (i in ``mask``), u and d held.

    Classical Runge-Kutta with ``substeps`` equal substeps.
    """
    n = x.shape[0]
    k1 = np.empty(n); k2 = np.empty(n); k3 = np.empty(n); k4 = np.empty(n); y = np.empty(n)
    z = x.copy()
    s = h / substeps
    for _ in range(substeps):
        _drag_rhs(A, B, F, c, mask, z, u, d, k1)
        for i in range(n):
            y[i] = z[i] + 0.5 * s * k1[i]
        _drag_rhs(A, B, F, c, mask, y, u, d, k2)
        for i in range(n):
            y[i] = z[i] + 0.5 * s * k2[i]
        _drag_rhs(A, B, F, c, mask, y, u, d, k3)
        for i in range(n):
            y[i] = z[i] + s * k3[i]
        _drag_rhs(A, B, F, c, mask, y, u, d, k4)
        for i in range(n):
            z[i] += s * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
    for i in range(n):
        xn[i] = z[i]


class Imperfections:
    """A scenario's sensing, actuation and plant beyond (1), for a batch of games on one plant.

    The compiled closed loop (:mod:`rrtqx.sim.closed_loop`) takes :meth:`chunk_args`; the Python
    loops (the navigation) call :meth:`apply`, :meth:`step` and :meth:`measure`.

    Parameters
    ----------
    scenario : Scenario
        Its ``sensing``, ``actuation`` and ``plant`` specs.
    plant : LinearPlant
        The plant (1) (A, B, F, dt).
    batch : int
        Games stepping together.
    rng : numpy.random.Generator
        The measurement noise's generator.
    """

    def __init__(self, scenario, plant, batch: int, rng: np.random.Generator):
        n, m = plant.n, plant.m
        self.plant = plant
        self.noise = MeasurementNoise(scenario.sensing, n, batch, plant.dt, rng)
        act = scenario.actuation
        self.u_max = math.inf if act.u_max is None else float(act.u_max)
        self.line = np.zeros((int(act.delay_steps), batch, m))
        self.head = np.zeros(1, dtype=np.int64)
        self.sat = np.zeros(1, dtype=np.int64)
        self.samples = 0
        self.drag = float(scenario.plant.drag)
        self.mask = np.zeros(n, dtype=np.bool_)
        self.mask[list(scenario.plant.drag_states)] = True
        self.exact = self.noise.exact and act.exact and self.drag == 0.0

    @classmethod
    def none(cls, plant, batch: int) -> "Imperfections":
        """Exact measurements, ideal actuators, the linear plant (1)."""
        from rrtqx.scenario import Scenario

        return cls(Scenario(name="exact", problem=None), plant, batch, np.random.default_rng(0))

    def chunk_args(self, steps: int) -> tuple:
        """The compiled loop's arguments for the next ``steps`` samples (the noise drawn here)."""
        self.samples += steps
        p = self.plant
        return (self.noise.draw(steps), self.line, self.head, self.u_max, self.sat, p.A, p.B, p.F, self.drag,
                self.mask)

    def measure(self, x: np.ndarray) -> np.ndarray:
        """The measured state ``x + v`` of states (B, n)."""
        return x + self.noise.draw(1)[0]

    def apply(self, u: np.ndarray) -> np.ndarray:
        """The applied input (B, m) for the commanded one: delayed, then clipped."""
        u = np.asarray(u, float)
        out = np.empty_like(u)
        _apply(u, out, self.line, self.head, self.u_max, self.sat)
        self.samples += 1
        return out

    def step(self, x: np.ndarray, u: np.ndarray, d: np.ndarray, h: float | None = None) -> np.ndarray:
        """The true plant's next states (B, n): (1) exactly, or with drag by Runge-Kutta."""
        if self.drag == 0.0:
            return self.plant.step(x, u, d, h)
        h = self.plant.dt if h is None else float(h)
        out = np.empty_like(x)
        p = self.plant
        for bi in range(x.shape[0]):
            drag_step(p.A, p.B, p.F, self.drag, self.mask, x[bi], u[bi], d[bi], h, DRAG_SUBSTEPS, out[bi])
        return out

    @property
    def saturated_share(self) -> float:
        """Share of the samples at which some applied input was clipped."""
        return float(self.sat[0]) / self.samples if self.samples else 0.0

    def summary(self) -> dict:
        """JSON-ready: what was imperfect, and how often the inputs saturated."""
        std = np.asarray(self.noise.std, float)
        return {"noise_std": std.tolist() if std.size > 1 and np.ptp(std) > 0 else float(std.max(initial=0.0)),
                "noise_bandwidth": None if self.noise.a == 0.0 else self.noise.bandwidth,
                "u_max": None if math.isinf(self.u_max) else self.u_max, "delay_steps": int(self.line.shape[0]),
                "drag": self.drag, "saturated_share": self.saturated_share}


@njit(cache=True)
def _apply(u_cmd, u, line, head, u_max, sat):
    """Delay line, then clipping, of one sample's commanded inputs (B, m) (see :meth:`Imperfections.apply`)."""
    B, m = u_cmd.shape
    D = line.shape[0]
    clipped = False
    for bi in range(B):
        for j in range(m):
            v = u_cmd[bi, j]
            if D > 0:
                w = line[head[0], bi, j]
                line[head[0], bi, j] = v
                v = w
            if v > u_max:
                v = u_max
                clipped = True
            elif v < -u_max:
                v = -u_max
                clipped = True
            u[bi, j] = v
    if D > 0:
        head[0] = (head[0] + 1) % D
    if clipped:
        sat[0] += 1
