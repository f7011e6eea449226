"""The search: CMA-ES over the piecewise-constant disturbances, a hard budget of simulations.

The optimiser is CMA-ES (the ``cmaes`` library, the engine of optuna's ``CmaEsSampler``), asked and
told one generation at a time inside the box ``[-1, 1]^N``. It starts from the best of a few vertices
of the box, evaluated first: the constant pushes ``+bound`` and ``-bound`` on every channel, then random
bang-bang signals (a worst case of a bounded disturbance lives on the vertices). Every candidate is one
closed-loop simulation, counted against the budget; the search stops at the first simulation whose
robustness is negative (a counterexample), or when the budget is spent, mid-generation if need be.

The objective the optimiser minimises has the sign of the specification's robustness but does not
saturate: the robustness of the reach conjunct is the margin by which the first step inside the goal's
window got inside (a few millimetres: the navigation stops there), so ``min(safety, reach)`` is that
margin for every run that reaches the goal, flat in the disturbance. While the reach conjunct holds the
optimiser minimises the safety conjunct's robustness (the least clearance); when it is violated, the
specification's robustness itself. Either way the objective is negative exactly when the specification
is violated.

Seeded: the vertices and CMA-ES draw from ``SeedSequence((seed, SEARCH_STREAM))``; the same seed and
budget give the same candidates, simulations and result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from rrtqx.errors import ParameterError

__all__ = ["SEARCH_STREAM", "SearchSettings", "objective", "search"]

#: The stream of the search's generator, next to the navigation's own seed.
SEARCH_STREAM = 0x66616C73
_CAP = 1e6  # a finite stand-in for an unbounded objective (no tree in the world) told to CMA-ES


@dataclass(frozen=True)
class SearchSettings:
    """The search's constants.

    Parameters
    ----------
    budget : int
        Closed-loop simulations at most (>= 1).
    starts : int
        Vertices evaluated before CMA-ES: the two constant pushes, then random bang-bang signals.
    sigma0 : float
        CMA-ES's initial step, in units of the bound.
    population : int, optional
        CMA-ES's population (default: the library's, ``4 + 3 ln N``).
    """

    budget: int
    starts: int = 4
    sigma0: float = 1.0
    population: int | None = None

    def __post_init__(self):
        if isinstance(self.budget, bool) or not isinstance(self.budget, (int, np.integer)) or self.budget < 1:
            raise ParameterError(f"--budget: expected a positive integer; found {self.budget!r}")
        if not (math.isfinite(self.sigma0) and self.sigma0 > 0):
            raise ParameterError(f"sigma0: expected a positive number; found {self.sigma0}")
        if self.starts < 0:
            raise ParameterError(f"starts: expected a non-negative integer; found {self.starts}")


def objective(rob) -> float:
    """The value the optimiser minimises for a :class:`~rrtqx_verify.falsify.spec.Robustness` (see the module)."""
    return float(rob.value if rob.reach < 0.0 else rob.safety)


@dataclass
class _Log:
    """The evaluated candidates, in order."""

    z: list = field(default_factory=list)
    f: list = field(default_factory=list)
    sims: list = field(default_factory=list)
    phase: list = field(default_factory=list)

    def best(self) -> int:
        return int(np.argmin(self.f))


class _Done(Exception):
    """The search ends: a counterexample, or the budget spent."""


def search(evaluate: Callable[[np.ndarray], object], dim: int, settings: SearchSettings, seed: int,
           starts: Callable[[np.random.Generator], list] | None = None,
           progress: Callable[[int, float], None] | None = None) -> _Log:
    """Minimise the objective of ``evaluate`` over ``[-1, 1]^dim`` within the budget.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(z)`` simulates the candidate and returns a
        :class:`~rrtqx_verify.falsify.simulate.Simulation`.
    dim : int
        N.
    settings : SearchSettings
        Budget and constants.
    seed : int
        The search's seed (with :data:`SEARCH_STREAM`).
    starts : callable, optional
        ``starts(rng)``: the first candidates (default: the constant pushes, then bang-bang vertices).
    progress : callable, optional
        Called after every simulation with (simulations so far, best objective so far).

    Returns
    -------
    object
        The log: candidates ``z``, objectives ``f``, simulations ``sims`` and the ``phase`` of each
        (``"start"`` or ``"cmaes"``), in the order simulated.
    """
    import cmaes

    rng = np.random.default_rng(np.random.SeedSequence((int(seed), SEARCH_STREAM)))
    log = _Log()

    def run(z, phase):
        if len(log.f) >= settings.budget:
            raise _Done
        z = np.clip(np.asarray(z, float), -1.0, 1.0)
        sim = evaluate(z)
        f = objective(sim.robustness)
        log.z.append(z)
        log.f.append(f)
        log.sims.append(sim)
        log.phase.append(phase)
        if progress is not None:
            progress(len(log.f), min(log.f))
        if sim.robustness.violated:
            raise _Done
        return f

    first = starts(rng) if starts is not None else _vertices(dim, settings.starts, rng)
    try:
        for z in first:
            run(z, "start")
        mean = log.z[log.best()] if log.z else np.zeros(dim)  # run() keeps every candidate in the box
        opt = cmaes.CMA(mean=mean, sigma=settings.sigma0,
                        bounds=np.tile([-1.0, 1.0], (dim, 1)), seed=int(rng.integers(2**31 - 1)),
                        population_size=settings.population)
        while True:
            told = []
            for _ in range(opt.population_size):
                x = opt.ask()
                told.append((x, min(run(x, "cmaes"), _CAP)))
            opt.tell(told)
            if opt.should_stop():  # restart around a fresh vertex at the initial step
                opt = cmaes.CMA(mean=_vertices(dim, 3, rng)[-1], sigma=settings.sigma0,
                                bounds=np.tile([-1.0, 1.0], (dim, 1)), seed=int(rng.integers(2**31 - 1)),
                                population_size=settings.population)
    except _Done:
        pass
    return log


def _vertices(dim: int, k: int, rng: np.random.Generator) -> list:
    """``k`` vertices of the box: ``+1``, ``-1`` everywhere, then random signs."""
    out = [np.ones(dim), -np.ones(dim)][:k]
    out += [rng.choice((-1.0, 1.0), size=dim) for _ in range(max(0, k - 2))]
    return out
