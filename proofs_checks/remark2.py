"""Remark 2 and Remark 6: updates grow with beta, and the maximum kinodynamic distance shrinks.

One batch of games (the paper's learner, compiled loop) over a beta grid on the scenario's game;
the kinodynamic distance (7) is measured in the plane of the position components.
"""

from __future__ import annotations

import numpy as np

from proofs_checks.common import DEFAULT_GAME, CheckResult
from rrtqx.sim.disturbance import Disturbance
from rrtqx.sim.game import learner_config
from rrtqx.learning.paper import PaperLearner
from rrtqx.sim.plant import LinearPlant
from rrtqx.scenario import load_scenario

ID = "remark2"
REFERENCE = "Remark 2, Remark 6"
CLAIM = "a larger beta triggers more updates and gives a smaller maximum kinodynamic distance"
BETAS = (0.0, 0.3, 0.6, 0.8, 0.9, 0.95, 0.975)


def check(scenario_name: str = DEFAULT_GAME, seed: int = 0, seeds: int = 8) -> CheckResult:
    """Run the check."""
    sc = load_scenario(scenario_name)
    p = sc.problem
    cfg = learner_config(sc)
    plant = LinearPlant(p.A, p.B, p.F, cfg.dt)
    bet = np.repeat(np.array(BETAS, float), seeds)
    B = bet.size
    lrn = PaperLearner(cfg, batch=B, rng=np.random.default_rng(seed), beta=bet)
    dist = Disturbance.from_spec(sc.disturbance, p.q, B)
    D = np.stack([dist(k * cfg.dt) for k in range(cfg.steps)])
    x0 = np.tile(sc.game.x0 - sc.game.x_r, (B, 1))
    pos0 = x0[:, :2]
    D0 = np.linalg.norm(pos0, axis=1)
    dmax = np.zeros(B)

    # run in 10-sample chunks and track the kinodynamic distance (7) of the positions
    from rrtqx.sim.closed_loop import _episode
    from rrtqx.timegrid import step_lengths

    lrn.reset(x0.copy())
    tt = cfg.sample_times()
    hs = step_lengths(cfg.T, cfg.dt)
    AdL, BdL, FdL = plant.matrices(hs[-1])
    b_tab = np.ascontiguousarray(lrn.basis(tt))
    db_tab = np.ascontiguousarray(lrn.basis.derivative(tt))
    c, s = lrn.kernel_args()
    x = x0.copy()
    bounds, div = np.full(B, np.inf), np.full(B, np.nan)
    stride = 10
    dummyX = np.zeros((stride + 1, p.n)); dummyU = np.zeros((stride, p.m))
    dg = np.zeros(stride); dth = np.zeros(stride); dev = np.zeros(stride, dtype=np.bool_)
    for k in range(0, cfg.steps, stride):
        nk = min(stride, cfg.steps - k)
        x = _episode(plant.Ad, plant.Bd, plant.Fd, AdL, BdL, FdL, x, np.ascontiguousarray(D[k:k + nk]), k,
                     float(tt[k]), cfg.dt, hs[k:k + nk], lrn.w, nk,
                     b_tab[k:k + nk + 1], db_tab[k:k + nk + 1], lrn.record_stride, float(cfg.probe_amplitude),
                     lrn.probe_w, lrn.probe_phi, c, s, dummyX, dummyU, dg, dth, dev, False, bounds, div)
        dk = np.abs(pos0[:, 0] * x[:, 1] - pos0[:, 1] * x[:, 0]) / D0
        dmax = np.maximum(dmax, dk)
    ev = lrn.events.reshape(len(BETAS), seeds).mean(axis=1)
    dm = dmax.reshape(len(BETAS), seeds).mean(axis=1)
    if not np.any(lrn.events) or not np.all(np.isfinite(dm)) or not np.any(dm > 0):
        return CheckResult.evaluated_nothing(ID, REFERENCE, CLAIM, f"{int(lrn.events.sum())} events over {B} runs "
                                             f"and D_kin {np.round(dm, 4).tolist()}: no updates or no deviation to compare")
    ev_up = bool(np.all(np.diff(ev) >= 0))
    d_down = bool(dm[-1] < dm[0])
    corr_ev = float(np.corrcoef(BETAS, ev)[0, 1]) if np.std(ev) > 0 else 0.0
    corr_d = float(np.corrcoef(BETAS, dm)[0, 1]) if np.std(dm) > 0 else 0.0
    verdict = "PASS" if (ev_up and d_down) else ("WARN" if (corr_ev > 0 and corr_d < 0) else "FAIL")
    return CheckResult(ID, REFERENCE, CLAIM,
                       measured={"beta": list(BETAS), "mean_events": ev.tolist(), "mean_max_kinodynamic_distance": dm.tolist(),
                                 "corr(beta, events)": corr_ev, "corr(beta, D_kin)": corr_d},
                       threshold="events non-decreasing in beta; D_kin(beta=0.975) < D_kin(beta=0)", verdict=verdict,
                       evidence=(f"{seeds} seeds per beta on {sc.name}: mean events {np.round(ev, 1).tolist()}, mean max "
                                 f"kinodynamic distance {np.round(dm, 4).tolist()} for beta = {list(BETAS)}"))
