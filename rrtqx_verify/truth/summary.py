"""Ground-truth summaries of a scenario: the Riccati solution and the gamma bounds as records.

These are what the ``riccati`` and ``gamma`` commands print and what the report collects.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from rrtqx.errors import NoSaddlePoint
from rrtqx.scenario import Scenario
from rrtqx_verify.truth.gamma import gamma_bounds
from rrtqx_verify.truth.riccati import default_grid, solve_riccati

__all__ = ["riccati_summary", "gamma_summary"]


def riccati_summary(scenario: Scenario, backend: str = "casadi") -> dict[str, Any]:
    """The record printed by ``rrtqx-verify riccati``.

    Keys: ``P0``, ``K0`` (= R^-1 B' P(0)), ``L0`` (= gamma^-2 F' P(0)), ``value`` (1/2 x0' P(0) x0
    at the scenario's game, else None), ``max_rel_diff`` (CasADi vs scipy over the grid),
    ``escape_time`` (None when none), ``horizon``, ``backend`` and ``timing``. With a conjugate
    point, the matrices and the value are None.
    """
    p = scenario.problem
    t0 = time.perf_counter()
    out: dict[str, Any] = {"scenario": scenario.name, "horizon": p.T, "gamma": p.gamma, "backend": backend}
    grid = default_grid(p.T)
    try:
        sol = solve_riccati(p, grid, backend=backend)
    except NoSaddlePoint as exc:
        out.update(P0=None, K0=None, L0=None, value=None, max_rel_diff=None, escape_time=exc.escape_time,
                   saddle_point_exists=False, note=str(exc))
    else:
        other = "scipy" if backend != "scipy" else "casadi"
        ref = solve_riccati(p, sol.t, backend=other, check_escape=False)
        diff = np.max(np.linalg.norm(sol.P - ref.P, axis=(1, 2)) / np.linalg.norm(ref.P, axis=(1, 2)))
        value = None
        if scenario.game is not None:
            value = sol.value(scenario.game.x0 - scenario.game.x_r, 0.0)
        out.update(P0=sol.P0, K0=sol.K_at(0.0), L0=sol.L_at(0.0), value=value, max_rel_diff=float(diff),
                   escape_time=None, saddle_point_exists=True)
    out["timing"] = {"wall_time_s": time.perf_counter() - t0}
    return out


def gamma_summary(scenario: Scenario) -> dict[str, Any]:
    """The record printed by ``rrtqx-verify gamma`` (see :class:`GammaBounds.as_dict`)."""
    t0 = time.perf_counter()
    gb = gamma_bounds(scenario.problem)
    out: dict[str, Any] = {"scenario": scenario.name, **gb.as_dict(),
                           "sdp_vs_hamiltonian_rel_diff": gb.sdp_vs_hamiltonian}
    g = gb.gamma
    if gb.saddle_point_exists:
        verdict = (f"gamma = {g:g} admits a saddle point on [0, {gb.horizon:g}] (gamma_T = {gb.gamma_T:.6g}); "
                   f"{'and' if g >= gb.gamma_star else 'but'} gamma {'>=' if g >= gb.gamma_star else '<'} "
                   f"gamma* = {gb.gamma_star:.6g} of the infinite-horizon game")
    else:
        verdict = (f"gamma = {g:g} admits NO saddle point on [0, {gb.horizon:g}]: P(t) of (11) escapes at "
                   f"t = {gb.escape_time:.6g} s; the horizon needs gamma >= gamma_T = {gb.gamma_T:.6g} "
                   f"(gamma* = {gb.gamma_star:.6g})")
    out["verdict"] = verdict
    out["timing"] = {"wall_time_s": time.perf_counter() - t0}
    return out
