"""The Figure 5 sweep (Section VI-C): D_rob^kin of single BVPs over orientation theta and bandwidth beta.

Each run is one BVP of the rover (44) from [0, 0] (zero velocity) to ``[R cos theta, R sin theta]``
(R = 10, zero velocity) without disturbance, with the VI-B learner, trigger and cost, solved by
a fresh randomly initialised learner (``[navigation] init_scale``, as in every BVP of VI-B) in
the error coordinates of (1) (as the navigation, :mod:`rrtqx.navigation`). D_rob^kin of a run is
the maximum of the kinodynamic distance (7) over the BVP, which ends, as in Algorithm 1, at the
first sample with ``D <= rho D_0`` (``until="window"``, default) or at T (``until="horizon"``).

Batching: the runs are flattened beta-major (run ``ib * n_theta + it``), split into ``chunks``
contiguous chunks, and every chunk steps all its runs together through one
``PaperLearner(batch=len(chunk), beta=per-run betas)`` (one compiled kernel call per sample
for the whole chunk); chunks go to the executor. Chunk c draws its weights from the c-th child
of ``SeedSequence(seed)``, so the result depends on ``(seed, chunks)`` and not on the executor
or the number of workers.

The JSON carries ``theta_deg``, ``beta`` and ``max_kinodynamic_distance`` (a list per beta of
values per theta) and an ``analysis`` of the paper's two observations: the trend in beta (mean
over theta per beta, the Spearman rank correlation of that mean with beta, and the ratio of the
mean over the top quarter of betas to the bottom quarter) and the periodicity in theta (the
share of the theta-variance of the beta-averaged profile in the harmonics 1-4, with 2 the
180-degree period that the linear error dynamics x -> -x symmetry would give, and the
correlation of each profile with itself shifted by 180 degrees).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from rrtqx.errors import ParameterError
from rrtqx.experiments.executors import map_tasks
from rrtqx.sim.game import learner_config, make_learner
from rrtqx.navigation import kinodynamic_distance
from rrtqx.sim.plant import LinearPlant
from rrtqx.timegrid import step_lengths
from rrtqx.scenario import Scenario

__all__ = ["sweep_grid", "sweep_chunk", "run_sweep", "analyse"]


def sweep_grid(theta_steps: int = 72, beta_steps: int = 40, beta_max: float = 0.975):
    """The Figure 5 grid: theta = 0, 5, ..., 355 degrees (for 72) and beta from 0 to ``beta_max``.

    Returns
    -------
    theta_deg, beta : ndarray
    """
    for name, v in (("--theta-steps", theta_steps), ("--beta-steps", beta_steps)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ParameterError(f"{name}: expected a positive integer; found {v!r}")
    if not (0.0 <= beta_max < 1.0):
        raise ParameterError(f"beta_max: expected a number in [0, 1); found {beta_max}")
    theta = np.arange(theta_steps) * (360.0 / theta_steps)
    beta = np.linspace(0.0, beta_max, beta_steps) if beta_steps > 1 else np.array([beta_max])
    return theta, beta


def sweep_chunk(task: tuple) -> np.ndarray:
    """Run one chunk: ``task = (scenario, theta_rad, beta, seed_sequence, dt, distance, until, common)``.

    ``common`` is None (per-run weights) or the SeedSequence of the reference learner whose
    initial weights and probing signal every run copies.

    Returns
    -------
    ndarray (len(theta_rad),)
        D_rob^kin of each run.
    """
    scenario, th, beta, ss, dt, radius, until, weights = task  # weights: None or SeedSequence
    p = scenario.problem
    nav = scenario.navigation
    B = len(th)
    bw = max(scenario.learning.bellman_window, dt)
    cfg = learner_config(scenario, dt=dt, init_scale=nav.init_scale, bellman_window=bw)
    lrn = make_learner(scenario.learning.learner, cfg, batch=B, rng=np.random.default_rng(ss), beta=beta)
    plant = LinearPlant(p.A, p.B, p.F, dt)
    xbar = np.zeros((B, p.n))
    xbar[:, 0] = -radius * np.cos(th)
    xbar[:, 1] = -radius * np.sin(th)
    xbar0 = xbar.copy()
    D0 = np.linalg.norm(xbar0, axis=1)
    if hasattr(lrn, "init_weights"):  # the paper's learner: fresh random weights (the consistent one starts at zero)
        lrn.init_weights()
    if weights is not None and hasattr(lrn, "init_weights"):  # common random numbers: one draw for every run
        ref = make_learner(scenario.learning.learner, cfg, batch=1, rng=np.random.default_rng(weights))
        for name in ("Wc", "Wa", "Wd", "probe_w", "probe_phi"):
            getattr(lrn, name)[:] = getattr(ref, name)[:1]
    lrn.reset(xbar, 0.0)
    d = np.zeros((B, p.q))
    dkin = np.zeros(B)
    active = np.ones(B, dtype=bool)
    for h in step_lengths(cfg.T, cfg.dt):
        u = lrn.control()
        xbar = plant.step(xbar, u, d, h)
        lrn.observe(xbar, u, d, h)
        if hasattr(lrn, "checkpoint"):  # the consistent learner solves its critic online
            lrn.checkpoint()
        drob = kinodynamic_distance(xbar0, xbar)
        dkin = np.where(active, np.maximum(dkin, drob), dkin)
        if until == "window":
            active &= np.linalg.norm(xbar, axis=1) > nav.rho * D0
            if not active.any():
                break
    return dkin


def _spearman(a, b) -> float:
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


def analyse(theta_deg, beta, D) -> dict:
    """The paper's two observations of Figure 5, measured (see the module docstring).

    Parameters
    ----------
    theta_deg, beta : ndarray
    D : ndarray (len(beta), len(theta_deg))
    """
    D = np.asarray(D, float)
    mean_b = D.mean(axis=1)
    q = max(1, len(beta) // 4)
    out: dict = {"mean_over_theta_per_beta": mean_b.tolist(),
                 "spearman_beta_vs_mean": _spearman(beta, mean_b) if len(beta) > 1 else None,
                 "ratio_top_to_bottom_quarter_beta": float(mean_b[-q:].mean() / mean_b[:q].mean())
                 if len(beta) > 1 and mean_b[:q].mean() > 0 else None}
    nt = len(theta_deg)
    prof = D.mean(axis=0)
    if nt >= 8:
        f = np.fft.rfft(prof - prof.mean())
        power = np.abs(f) ** 2
        tot = float(power[1:].sum())
        out["theta_profile_mean_over_beta"] = prof.tolist()
        out["theta_harmonic_power_share"] = {str(h): (float(power[h] / tot) if tot > 0 else None)
                                             for h in range(1, min(5, len(power)))}
        if nt % 2 == 0:
            half = nt // 2
            cors = [float(np.corrcoef(row, np.roll(row, half))[0, 1]) for row in D if row.std() > 0]
            out["corr_with_180deg_shift_median"] = float(np.median(cors)) if cors else None
            out["corr_with_180deg_shift_beta_mean_profile"] = (float(np.corrcoef(prof, np.roll(prof, half))[0, 1])
                                                               if prof.std() > 0 else None)
            out["corr_with_90deg_shift_beta_mean_profile"] = (float(np.corrcoef(prof, np.roll(prof, nt // 4))[0, 1])
                                                              if prof.std() > 0 and nt % 4 == 0 else None)
    return out


def run_sweep(scenario: Scenario, theta_steps: int = 72, beta_steps: int = 40, seed: int = 0, *,
              executor: str = "process", workers: int = 2, scheduler: str | None = None, chunks: int = 8,
              dt: float | None = None, distance: float = 10.0, until: str = "window", beta_max: float = 0.975,
              weights: str = "per-run", progress: Callable[[int], None] | None = None) -> dict:
    """The Figure 5 sweep; see the module docstring.

    Parameters
    ----------
    scenario : Scenario
        Needs ``[learning]``, ``[trigger]``, ``[navigation]`` (for rho, dt and init_scale).
    theta_steps, beta_steps : int
        Grid size (72 x 40 in the paper).
    seed : int
        Root seed.
    executor, workers, scheduler
        See :func:`rrtqx.experiments.executors.map_tasks`.
    chunks : int
        Number of batched chunks (the result depends on it, not on the executor).
    dt : float, optional
        Step (default ``[navigation] dt``).
    distance : float
        Length of every BVP (10 in the paper).
    until : {"window", "horizon"}
    beta_max : float
    weights : {"per-run", "common"}
        ``"per-run"``: every run draws its own random initial weights and probing signal (as
        every BVP of VI-B). ``"common"``: common random numbers, every run of the sweep starts
        from one reference draw (a batch-1 learner seeded by an extra child of the root seed;
        copied through the learner's arrays ``Wc``, ``Wa``, ``Wd``, ``probe_w``, ``probe_phi``),
        so the map shows the dependence on (theta, beta) without the run-to-run spread of the
        initialisation.
    progress : callable, optional
        Called with 1 per finished chunk.

    Returns
    -------
    dict
        ``theta_deg``, ``beta``, ``max_kinodynamic_distance`` (per beta, per theta),
        ``analysis``, ``settings``, ``timing``.
    """
    if scenario.navigation is None or scenario.learning is None or scenario.trigger is None:
        raise ParameterError(f"scenario {scenario.name}: the sweep needs [navigation], [learning] and [trigger]")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"--seed: expected a non-negative integer; found {seed!r}")
    if isinstance(chunks, bool) or not isinstance(chunks, int) or chunks < 1:
        raise ParameterError(f"--chunks: expected a positive integer; found {chunks!r}")
    if weights not in ("per-run", "common"):
        raise ParameterError(f"--weights: expected per-run or common; found {weights!r}")
    if until not in ("window", "horizon"):
        raise ParameterError(f"--until: expected window or horizon; found {until!r}")
    dt = scenario.navigation.dt if dt is None else float(dt)
    if not (dt > 0 and math.isfinite(dt)):
        raise ParameterError(f"--dt: expected a positive step; found {dt}")
    wall0 = time.perf_counter()
    theta, beta = sweep_grid(theta_steps, beta_steps, beta_max)
    TH, BE = np.meshgrid(np.deg2rad(theta), beta)           # (n_beta, n_theta)
    th_flat, be_flat = TH.ravel(), BE.ravel()
    n_runs = th_flat.size
    chunks = min(chunks, n_runs)
    bounds = np.linspace(0, n_runs, chunks + 1).astype(int)
    children = np.random.SeedSequence(seed).spawn(chunks + 1)
    common = children[chunks] if weights == "common" else None
    tasks = [(scenario, th_flat[a:b], be_flat[a:b], children[c], dt, float(distance), until, common)
             for c, (a, b) in enumerate(zip(bounds[:-1], bounds[1:]))]
    parts = map_tasks(sweep_chunk, tasks, executor=executor, workers=workers, scheduler=scheduler, progress=progress)
    D = np.concatenate(parts).reshape(len(beta), len(theta))
    wall = time.perf_counter() - wall0
    return {"figure": "fig5", "scenario": scenario.name, "seed": seed,
            "settings": {"runs": int(n_runs), "chunks": int(chunks), "dt": dt, "distance": float(distance),
                         "until": until, "weights": weights, "init_scale": scenario.navigation.init_scale, "disturbance": "zero"},
            "theta_deg": theta.tolist(), "beta": beta.tolist(), "max_kinodynamic_distance": D.tolist(),
            "analysis": analyse(theta, beta, D),
            "timing": {"wall_time_s": wall, "runs_per_s": n_runs / wall if wall > 0 else None,
                       "executor": executor, "workers": workers}}
