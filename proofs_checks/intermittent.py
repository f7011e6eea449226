"""The model-based intermittent closed loop of Section III, shared by the Theorem 2 and Zeno checks.

``u = -K(t) xhat`` (14) with ``K = R^-1 B'P`` at the current t (the state is sampled, the gain is not),
the worst-case ``d* = L(t) x`` (13), and an event
whenever the gap reaches the bound of Theorem 2 / (47) with L(t) = ||R^-1 B'P(t)||. Exact
zero-order-hold stepping at dt for the held control; d* is re-evaluated every step.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["run_intermittent"]


def run_intermittent(sol, x0, beta: float, dt: float = 1e-3):
    """Simulate and return a dict with t, x, V, Vdot, event times, and the bound's pieces."""
    p = sol.problem
    n, m, q = p.n, p.m, p.q
    E = sla.expm(np.block([[p.A, p.B, p.F], [np.zeros((m + q, n + m + q))]]) * dt)
    Ad, Bd, Fd = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    N = int(round(p.T / dt))
    t = np.arange(N + 1) * dt
    Ks = sol.K_at(t)
    Ls = sol.L_at(t)
    Ps = sol.P_at(t)
    Pd = sol.Pdot_at(t)
    lM = np.linalg.eigvalsh(p.M)[0]
    wR = np.linalg.eigvalsh(p.R)
    x = np.array(x0, float)
    xh = x.copy()
    X = np.empty((N + 1, n)); X[0] = x
    V = np.empty(N + 1); Vd = np.empty(N + 1)
    holds = np.ones(N + 1, dtype=bool)  # (47) holds at the sample (after any event there)
    events = [0.0]
    ud = -Ks[0] @ xh
    for k in range(N + 1):
        ud = -Ks[k] @ xh
        d = Ls[k] @ x
        V[k] = 0.5 * x @ Ps[k] @ x
        Vd[k] = 0.5 * x @ Pd[k] @ x + (Ps[k] @ x) @ (p.A @ x + p.B @ ud + p.F @ d)
        if k == N:
            break
        x = Ad @ x + Bd @ ud + Fd @ d
        X[k + 1] = x
        Lt = np.linalg.norm(Ks[k + 1], 2)
        dn = Ls[k + 1] @ x
        bound = ((1 - beta**2) * lM * x @ x + wR[0] * ud @ ud - p.gamma**2 * dn @ dn) / (wR[-1] * Lt**2)
        e = xh - x
        if e @ e >= bound:
            xh = x.copy()
            ud = -Ks[k + 1] @ xh
            events.append(t[k + 1])
            holds[k + 1] = bound >= 0.0
    return {"t": t, "x": X, "V": V, "Vdot": Vd, "events": np.array(events), "lmin_M": lM, "R_eigs": wR, "holds": holds}
