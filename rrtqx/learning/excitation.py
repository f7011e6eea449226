"""The probing signal of the consistent learner and the rule that sizes and stops it (relaxed PE).

Everything here uses what the learner measures and the user's design constants; nothing of the
plant (no A, B, F, and no constant chosen from them).

**Signal.** On each input channel, a sum of ``components`` sinusoids of random phases and
frequencies log-uniform in ``[omega_lo, omega_hi]``, normalised to an RMS of ``amplitude``:
``omega_lo = 2 cycles per horizon`` (``4 pi / T``), ``omega_hi = omega_lo * 10**decades`` capped at
``nyquist_fraction`` of the sampling Nyquist rate ``pi / dt``. A fresh draw at every horizon keeps
successive horizons from repeating the same excitation.

**Initial amplitude**: ``scale`` times the cost-balanced amplitude, whose input cost equals the
measured state's cost at the first reset (``a^2 tr(R) = x0' M x0``):
``a0 = scale sqrt(x0' M x0 / tr R)``. The default ``scale = 0.01`` starts at one percent of it: probe
as little as the data allow (a probe moves the robot off its path, and the augmentation (8) pays
for every metre of it), and let the rule below grow it until the regression is informative (up to
``max_growth`` times, i.e. 2.56 times the cost-balanced amplitude). ``scale = 0`` switches probing
off. When the first state is zero, the first nonzero measured state sets a0 (M and R are the
user's weights, x0 a measurement).

**Measurement noise** (:meth:`ProbeState.boost`): the first solve that fails on noise alone (full rank,
the control gain's jackknife bound too large, and a relative residual that exact data do not reach:
``CriticSolution.noise_limited``) raises a probe below
the cost-balanced amplitude to it, once, and the learner restarts its replay buffer (the windows of
the small probe would otherwise outnumber the informative ones for good). Measured over 50 random
games at 1 % noise of the state's RMS (8 episodes, ``benchmarks/learner_noise.py``): with the probe
started at 1 % and only grown up to 2.56 times the cost-balanced amplitude, 14 % of the games learned
to a gain error <= 0.05; with the boost (cap unchanged), 18 %; with a cap moving with the boost to 256
times the cost-balanced amplitude, 50 % (not the default: see :meth:`ProbeState.boost`); started at the
cost-balanced amplitude with that same cap, 56 %.

**Adaptation and stop** (the paper's relaxed persistence of excitation: probe until the recorded
data are rich, then stop). At every critic solve the regression's own diagnostics
(:func:`rrtqx.learning.hamiltonian.group_diagnostics`) decide:

* *informative*: P and K are identified with a predicted relative error ``<= target_error``, and L
  too unless the measured disturbance carries no information on it (which probing cannot change)
  -> the probe stops for good;
* *not informative, improving*: the predicted error fell by at least ``stall_ratio`` since the last
  solve -> keep the amplitude, unless the solve failed on measurement noise alone (full rank, the
  control gain's jackknife bound too large: ``CriticSolution.noise_limited``), where the amplitude
  grows as when stalled. Measured at 1 % noise on random games 0 and 3 (8 episodes): a probe
  started at the cost-balanced amplitude (``scale = 1``) took the gain errors from 0.062 and not
  solved to 1.5e-3 and 7.1e-3; growing from the default start, game 0 reached 0.029 and game 3 still
  failed (its early windows, of the small probe, stay in the buffer);
* *not informative, stalled* -> multiply the amplitude by ``growth`` (at most ``max_growth`` times
  ``a0`` in all); once at the cap, or after ``stall_limit`` stalled solves in a row at any amplitude
  once P and K are identified, the data are as informative as the sampling allows (the quadrature
  floor) and the probe stops; the floor is reported.

Measured with the defaults (``benchmarks/learner_general.py``): over 40 random games and the two
rover games, 50 of 50 learned with the probe started at 0.01 and at 0.1 of the cost-balanced
amplitude; most stop probing after the first solve, none needed more than six.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ExcitationRule", "ProbeState", "draw_probe", "probe_value", "initial_amplitude"]


@dataclass(frozen=True)
class ExcitationRule:
    """Constants of the probing rule (see the module docstring for what each one does)."""

    components: int = 6
    decades: float = 2.0
    nyquist_fraction: float = 0.1
    target_error: float = 1e-3
    stall_ratio: float = 0.8
    growth: float = 2.0
    max_growth: float = 256.0
    stall_limit: int = 3
    scale: float = 0.01  #: multiplies the cost-balanced initial amplitude (0: no probe at all)

    def as_dict(self) -> dict:
        """The constants, for the JSON output."""
        return dict(self.__dict__)


def initial_amplitude(M: np.ndarray, R: np.ndarray, x: np.ndarray) -> float:
    """``sqrt(x' M x / tr R)``: the probe amplitude whose input cost matches the state's (0 if x = 0)."""
    x = np.asarray(x, float)
    return float(np.sqrt(max(float(x @ M @ x), 0.0) / float(np.trace(R))))


def draw_probe(rng: np.random.Generator, m: int, T: float, dt: float, rule: ExcitationRule):
    """Frequencies and phases of one horizon's probe, each of shape (m, components)."""
    lo = 4.0 * np.pi / T
    hi = max(lo, min(lo * 10.0**rule.decades, rule.nyquist_fraction * np.pi / dt))
    omega = np.exp(rng.uniform(np.log(lo), np.log(hi), size=(m, rule.components)))
    phase = rng.uniform(0.0, 2.0 * np.pi, size=(m, rule.components))
    return omega, phase


def probe_value(amplitude: float, omega: np.ndarray, phase: np.ndarray, t: float) -> np.ndarray:
    """The probe at time t (m,), RMS ``amplitude`` per channel."""
    H = omega.shape[-1]
    return amplitude * np.sqrt(2.0 / H) * np.sin(omega * t + phase).sum(axis=-1)


class ProbeState:
    """Amplitude, on/off state and history of one game's probe.

    Parameters
    ----------
    rule : ExcitationRule
        The constants.
    """

    def __init__(self, rule: ExcitationRule):
        self.rule = rule
        self.a0 = 0.0
        self.amplitude = 0.0
        self.active = True
        self.reason = "probing until the replay buffer is informative"
        self.floor_reached = False
        self.last_error = None
        self.stalls = 0
        self.boosted = False
        self.history: list[dict] = []

    def arm(self, M: np.ndarray, R: np.ndarray, x: np.ndarray) -> None:
        """Set the initial amplitude from the first nonzero measured state (no-op afterwards)."""
        if self.a0 == 0.0 and self.active:
            self.a0 = self.rule.scale * initial_amplitude(M, R, x)
            self.amplitude = self.a0

    def update(self, groups: dict, disturbance_informative: bool, adapt: bool = True,
               noise_limited: bool = False) -> None:
        """Apply the rule after a critic solve, from its per-group diagnostics.

        ``adapt=False`` only tests whether the buffer has become informative (a solve between two
        adaptation points of the rule, which come every ``solve_every`` seconds of data).
        ``noise_limited``: the solve failed on measurement noise alone (full rank, the control gain's
        error bound too large); the buffer is then not informative whatever the groups say, and the
        amplitude grows at every adaptation point (a probe twice as large halves the noise's share of
        the data; more data of the same size only shrinks it as one over the root of its length).
        """
        if not self.active:
            return
        rule = self.rule
        need = ["P", "K"] + (["L"] if disturbance_informative else [])
        errs = [groups[g]["predicted_error"] for g in need]
        err = None if any(e is None for e in errs) else max(errs)
        if err is not None and err <= rule.target_error and not noise_limited:
            self._stop(f"informative: predicted error {err:.2g} <= {rule.target_error:g}", err)
            return
        if not adapt:
            return
        entry = {"amplitude": self.amplitude, "predicted_error": err}
        improving = err is not None and self.last_error is not None and err <= rule.stall_ratio * self.last_error
        self.stalls = 0 if improving else self.stalls + 1
        at_cap = self.amplitude >= rule.max_growth * self.a0 * (1 - 1e-12)
        known = all(groups[g]["identifiable"] for g in ("P", "K"))
        if not improving and at_cap:
            missing = [g for g in need if not groups[g]["identifiable"]]
            self._stop(f"at the amplitude cap ({self.amplitude:.3g}): " + (
                f"{', '.join(missing)} not identifiable" if missing else f"predicted error {err:.2g}"), err, floor=True)
        elif not improving and known and err is not None and self.stalls >= rule.stall_limit:
            self._stop(f"quadrature floor: predicted error {err:.2g} stopped falling (amplitude {self.amplitude:.3g})",
                       err, floor=True)
        elif (not improving or noise_limited) and self.history:
            self.amplitude = min(self.amplitude * rule.growth, rule.max_growth * self.a0)
        self.last_error = err if err is not None else self.last_error
        entry["active_after"] = self.active
        self.history.append(entry)

    def boost(self) -> bool:
        """Raise a probe below the cost-balanced amplitude to it, once (the first solve that failed on
        measurement noise alone); True when it did (the caller then forgets the windows recorded so far)."""
        if not self.active or self.boosted or self.rule.scale <= 0 or self.rule.scale >= 1.0 or self.a0 == 0.0:
            return False
        self.boosted = True
        # the cost-balanced amplitude; the cap stays max_growth * a0 (2.56 times it): a cap that moved with the
        # boost (256 times it) learned more games (50 % against 18 % at 1 % noise) but drove the rover-di
        # navigation into a tree (1 of 3 trials) with a probe of thousands of m/s^2
        self.amplitude = min(max(self.amplitude, self.a0 / self.rule.scale), self.rule.max_growth * self.a0)
        self.last_error, self.stalls = None, 0
        self.history.append({"amplitude": self.amplitude, "predicted_error": None, "active_after": True,
                             "boost": "measurement noise: raised to the cost-balanced amplitude, buffer restarted"})
        return True

    def _stop(self, reason: str, err, floor: bool = False) -> None:
        self.history.append({"amplitude": self.amplitude, "predicted_error": err, "active_after": False})
        self.active, self.reason, self.floor_reached, self.amplitude = False, reason, floor, 0.0

    def summary(self) -> dict:
        """JSON-ready state of the probe."""
        return {"initial_amplitude": self.a0, "amplitude": self.amplitude, "active": self.active,
                "reason": self.reason, "floor_reached": self.floor_reached, "history": self.history,
                "rule": self.rule.as_dict()}
