"""Reach tubes of a BVP as flown: every error state an admissible disturbance can reach.

A navigation recorded with ``record_flight=True`` keeps, for every BVP, the controller as it was
flown: the steps of its control updates and the gain of each (``v = -K_k xbar(t_k)``, held until the
next update), the probe added to the held input, and the disturbance the world applied. With that
schedule and those gains fixed, the error state is *affine* in the disturbance sequence: with
``z = (xbar, v)``,

    xbar_{i+1} = Ad xbar_i + Bd (v_i + p_i) + Fd d_i + w,    v_{i+1} = -K xbar_{i+1} at an update, else v_i,

(Ad, Bd, Fd the plant's zero-order hold, p the probe, w the absolute plant's drift of the error
coordinates, 0 in error dynamics). The set of states reachable at step k under ``|d_i| <= b`` is then
exactly the zonotope ``c_k + G_k [-b, b]^(kq)``: the centre is the flight under d = 0 and the
generators are the responses to each sample's disturbance channel. :func:`reach_tube` propagates all
generators (no order reduction, so nothing is over-approximated) in a compiled loop and evaluates the
support function ``h(c) = c' centre + b sum |c' G|`` in the directions asked for.

What is exact and what is not, stated:

* exact, for the simulator's disturbances (held over each step, as :mod:`rrtqx.sim.plant` applies
  them) and for the update schedule, the gains, the probe and the duration of the BVP as flown;
* not covered: a different disturbance moves the events of the trigger (41) and the learner's
  later gains. The tube answers "could any admissible disturbance have pushed *this controller, as it
  acted*, out of the augmentation?", not "would the learner, re-run, stay inside?".

The kinodynamic distance (7) is a linear functional of the position in the plane (``|n' p|`` with n
normal to the BVP's straight segment), so its bound is exact there; in space it is the norm of the
position's component normal to the segment, bounded by the support in :data:`SPACE_DIRECTIONS`
directions of the normal plane divided by ``cos(pi / SPACE_DIRECTIONS)`` (the polygon they cut out
lies inside that disc), a sound over-approximation.

Per BVP the verdict (:func:`tube_verdict`) is ``yes`` (the bound stays inside the augmentation radius
the planner used, minus the robot's radius), ``no`` (it does not, and the disturbance that attains the
bound, simulated on the plant with the flown schedule, leaves it too: a counterexample), or
``unknown`` (the controller kept no schedule, or the numbers are not finite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["ReachTube", "reach_tube", "kinodynamic_directions", "simulate_flight", "worst_disturbance",
           "tube_verdict", "SPACE_DIRECTIONS"]

#: Directions of the normal plane that bound the kinodynamic distance in space.
SPACE_DIRECTIONS = 8


@njit(cache=True)
def _tube_kernel(Ad, Bd, Fd, w, x0, v0, p, upd, Kupd, dirs, b, stop):
    """Centre (N+1, n), supports (N+1, nd) and, when ``stop >= 0``, the generators at step ``stop``."""
    N, m = p.shape
    n, q = Fd.shape
    nd = dirs.shape[0]
    ncol = N * q
    Gx = np.zeros((n, ncol))
    Gv = np.zeros((m, ncol))
    cx = np.zeros((N + 1, n))
    cv = v0.copy()
    H = np.zeros((N + 1, nd))
    cx[0] = x0
    for a in range(nd):
        s = 0.0
        for i in range(n):
            s += dirs[a, i] * x0[i]
        H[0, a] = s
    tmp = np.zeros(n)
    G_out = np.zeros((n, ncol))
    for k in range(N):
        # centre
        for i in range(n):
            s = w[i]
            for j in range(n):
                s += Ad[i, j] * cx[k, j]
            for j in range(m):
                s += Bd[i, j] * (cv[j] + p[k, j])
            cx[k + 1, i] = s
        if upd[k + 1]:
            for j in range(m):
                s = 0.0
                for i in range(n):
                    s -= Kupd[k + 1, j, i] * cx[k + 1, i]
                cv[j] = s
        # old generators
        for c in range(k * q):
            for i in range(n):
                s = 0.0
                for j in range(n):
                    s += Ad[i, j] * Gx[j, c]
                for j in range(m):
                    s += Bd[i, j] * Gv[j, c]
                tmp[i] = s
            for i in range(n):
                Gx[i, c] = tmp[i]
            if upd[k + 1]:
                for j in range(m):
                    s = 0.0
                    for i in range(n):
                        s -= Kupd[k + 1, j, i] * tmp[i]
                    Gv[j, c] = s
        # the new sample's generators
        for r in range(q):
            c = k * q + r
            for i in range(n):
                Gx[i, c] = Fd[i, r]
            for j in range(m):
                s = 0.0
                if upd[k + 1]:
                    for i in range(n):
                        s -= Kupd[k + 1, j, i] * Fd[i, r]
                Gv[j, c] = s
        # supports
        for a in range(nd):
            s = 0.0
            for i in range(n):
                s += dirs[a, i] * cx[k + 1, i]
            acc = 0.0
            for c in range((k + 1) * q):
                g = 0.0
                for i in range(n):
                    g += dirs[a, i] * Gx[i, c]
                acc += abs(g)
            H[k + 1, a] = s + b * acc
        if k + 1 == stop:
            for i in range(n):
                for c in range(ncol):
                    G_out[i, c] = Gx[i, c]
    return cx, H, G_out


def kinodynamic_directions(xbar0: np.ndarray, n: int, dim: int) -> np.ndarray:
    """Directions (nd, n) in the position space normal to the BVP's segment (along ``xbar0``).

    In the plane: ``+n`` and ``-n``; in space: :data:`SPACE_DIRECTIONS` unit vectors of the normal
    plane. Zero position (no segment): the axes of the position space, both ways.
    """
    a = np.asarray(xbar0, float)[:dim]
    out = []
    if np.linalg.norm(a) == 0.0:
        vecs = [s * e for e in np.eye(dim) for s in (1.0, -1.0)]
    elif dim == 2:
        nrm = np.array([-a[1], a[0]]) / np.hypot(a[0], a[1])
        vecs = [nrm, -nrm]
    else:
        u = a / np.linalg.norm(a)
        e1 = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        th = 2 * np.pi * np.arange(SPACE_DIRECTIONS) / SPACE_DIRECTIONS
        vecs = [math.cos(t) * e1 + math.sin(t) * e2 for t in th]
    for v in vecs:
        d = np.zeros(n)
        d[:dim] = v
        out.append(d)
    return np.array(out)


@dataclass
class ReachTube:
    """The reach tube of one BVP as flown (see the module docstring).

    Attributes
    ----------
    centre : ndarray (N+1, n)
        The flight under d = 0.
    support : ndarray (N+1, nd)
        ``h_k(c)`` in each direction.
    directions : ndarray (nd, n)
    kinodynamic_bound : ndarray (N+1,)
        Upper bound on the kinodynamic distance (7) at every step.
    bound : float
        The admissible ``|d_i| <= bound``.
    dim : int
        2 (plane) or 3 (space).
    """

    centre: np.ndarray
    support: np.ndarray
    directions: np.ndarray
    kinodynamic_bound: np.ndarray
    bound: float
    dim: int

    @property
    def max_kinodynamic(self) -> float:
        """The bound on the BVP's largest kinodynamic distance."""
        return float(np.max(self.kinodynamic_bound))


def _schedule(flight: dict, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The update mask (N+1,) and gains (N+1, m, n) of a flight."""
    N = flight["u"].shape[0]
    upd = np.zeros(N + 1, dtype=np.bool_)
    K = np.zeros((N + 1, m, n))
    for k, Kk in flight["events"]:
        if k <= N:
            upd[k] = True
            K[k] = Kk
    return upd, K


def _run(plant, flight: dict, bound: float, dirs: np.ndarray, stop: int = -1):
    n, m = plant.n, plant.m
    upd, K = _schedule(flight, n, m)
    x0 = np.asarray(flight["xbar0"], float)
    v0 = -K[0] @ x0
    p = np.ascontiguousarray(flight["u"] - flight["v"])
    return _tube_kernel(plant.Ad, plant.Bd, plant.Fd, np.asarray(flight["offset"], float), x0, v0, p, upd, K,
                        np.ascontiguousarray(dirs, float), float(bound), int(stop))


def reach_tube(plant, flight: dict, bound: float, extra_directions: np.ndarray | None = None) -> ReachTube:
    """The reach tube of a recorded BVP (``NavigationResult.flights[k]``) under ``|d_i| <= bound``.

    Parameters
    ----------
    plant : rrtqx.sim.plant.LinearPlant
        The navigation's plant (its zero-order hold at the navigation's step).
    flight : dict
        A BVP as flown (``navigate(..., record_flight=True)``).
    bound : float
        The admissible bound.
    extra_directions : ndarray (k, n), optional
        More directions to evaluate the support in (figures: the position tube's polygon).
    """
    n, dim = plant.n, int(flight["dim"])
    kin = kinodynamic_directions(flight["xbar0"], n, dim)
    dirs = kin if extra_directions is None else np.vstack([kin, extra_directions])
    cx, H, _ = _run(plant, flight, bound, dirs)
    hk = H[:, :len(kin)]
    if np.linalg.norm(np.asarray(flight["xbar0"], float)[:dim]) == 0.0:
        kb = np.zeros(len(cx))  # (7) is 0 on a BVP without a segment
    else:
        kb = np.max(hk, axis=1) / (1.0 if dim == 2 else math.cos(math.pi / SPACE_DIRECTIONS))
    return ReachTube(centre=cx, support=H, directions=dirs, kinodynamic_bound=np.maximum(kb, 0.0),
                     bound=float(bound), dim=dim)


def worst_disturbance(plant, flight: dict, tube: ReachTube) -> np.ndarray:
    """The admissible disturbance (N, q) that attains the tube's largest kinodynamic support.

    ``d_i = b sign(c' G_i)`` for the direction and step of the maximum: the response to it reaches the
    support exactly (a vertex of the zonotope).
    """
    kin = kinodynamic_directions(flight["xbar0"], plant.n, tube.dim)
    hk = tube.support[:, :len(kin)]
    k, a = np.unravel_index(int(np.argmax(hk)), hk.shape)
    N, q = flight["u"].shape[0], plant.q
    if k == 0:
        return np.zeros((N, q))
    _, _, G = _run(plant, flight, tube.bound, kin[a:a + 1], stop=int(k))
    g = kin[a] @ G  # (N q,)
    d = tube.bound * np.sign(g).reshape(N, q)
    d[k:] = 0.0
    return d


def simulate_flight(plant, flight: dict, D: np.ndarray) -> np.ndarray:
    """The BVP's error states (B, N+1, n) under disturbances ``D`` (B, N, q), the schedule as flown.

    Steps :meth:`rrtqx.sim.plant.LinearPlant.step` sample by sample: the held input is
    ``-K_k xbar(t_k)`` from each recorded update on, plus the recorded probe.
    """
    D = np.asarray(D, float)
    B, N = D.shape[0], D.shape[1]
    upd = dict((int(k), np.asarray(K, float)) for k, K in flight["events"])
    x = np.repeat(np.asarray(flight["xbar0"], float)[None], B, axis=0)
    v = -x @ upd[0].T
    probe = flight["u"] - flight["v"]
    w = np.asarray(flight["offset"], float)
    out = np.empty((B, N + 1, plant.n))
    out[:, 0] = x
    for k in range(N):
        x = plant.step(x, v + probe[k], D[:, k]) + w
        if k + 1 in upd:
            v = -x @ upd[k + 1].T
        out[:, k + 1] = x
    return out


def kinodynamic_of(flight: dict, X: np.ndarray) -> np.ndarray:
    """The kinodynamic distance (7) of error states ``X`` (..., n) on the BVP's segment."""
    from rrtqx.navigation.augmentation import kinodynamic_distance

    return kinodynamic_distance(np.asarray(flight["xbar0"], float), X, int(flight["dim"]))


def tube_verdict(plant, flight: dict | None, bound: float) -> dict:
    """Yes, no or unknown: does the BVP's tube stay inside the augmentation radius the planner used?

    Returns ``verdict``, ``kinodynamic_bound`` (the tube's), ``allowed`` (the augmentation radius at the
    BVP's start minus the robot's radius), ``flown`` (the largest kinodynamic distance flown) and,
    for ``no``, ``attained`` (the worst disturbance's, simulated).
    """
    if flight is None:
        return {"verdict": "unknown", "why": "the controller kept no update schedule"}
    tube = reach_tube(plant, flight, bound)
    allowed = float(flight["augmentation_radius"] - flight["robot_radius"])
    flown = float(np.max(kinodynamic_of(flight, flight["x"])))
    out = {"index": int(flight["index"]), "kinodynamic_bound": tube.max_kinodynamic, "allowed": allowed,
           "flown": flown, "steps": int(flight["u"].shape[0])}
    if not np.isfinite(out["kinodynamic_bound"]):
        return {**out, "verdict": "unknown", "why": "the tube is not finite", "kinodynamic_bound": None}
    if out["kinodynamic_bound"] <= allowed:
        return {**out, "verdict": "yes"}
    d = worst_disturbance(plant, flight, tube)
    attained = float(np.max(kinodynamic_of(flight, simulate_flight(plant, flight, d[None])[0])))
    out["attained"] = attained
    return {**out, "verdict": "no" if attained > allowed else "unknown"}


#: The families whose sampled sequences :func:`tube_soundness` flies inside the tube.
SAMPLED_FAMILIES = ("sine", "uniform", "bandlimited", "bangbang")


def disturbance_batch(kind: str, q: int, N: int, dt: float, bound: float, count: int,
                      rng: np.random.Generator) -> np.ndarray:
    """``count`` sequences (count, N, q) of one family inside ``|d_i| <= bound``, one sample per step.

    The sine gets a random frequency in [0.2, 5] rad/s and phase; the held families a random hold in
    [dt, 1] s; the band-limited family a random bandwidth in [0.5, 10] rad/s.
    """
    from rrtqx.sim.disturbance import Disturbance

    out = np.empty((count, N, q))
    t = np.arange(N) * dt
    for c in range(count):
        dist = Disturbance(kind, q, 1, amplitude=bound, frequency=rng.uniform(0.2, 5.0),
                           phase=rng.uniform(0, 2 * np.pi), hold=rng.uniform(dt, 1.0), rng=rng,
                           bandwidth=rng.uniform(0.5, 10.0))
        out[c] = np.array([dist(tk)[0] for tk in t]).reshape(N, q)
    return out


def tube_soundness(plant, flight: dict, bound: float, rng: np.random.Generator, per_family: int) -> dict:
    """Fly sampled admissible disturbances through the BVP as flown and check they stay in its tube.

    First the record itself: the flown disturbance simulated with the recorded schedule must give the
    recorded states (to 1e-9 relative, ``recording_error``), and those must lie in the tube; a flight
    recorded wrongly counts as one trajectory outside. Then the flown disturbance, ``per_family`` sequences of every family of :data:`SAMPLED_FAMILIES` and
    the worst disturbance (:func:`worst_disturbance`) are simulated on the plant
    (:func:`simulate_flight`); every state must satisfy every support inequality of the tube and
    the kinodynamic bound, to 1e-9 relative. ``tightness`` is the tube's bound over the largest
    kinodynamic distance sampled (the worst disturbance aside); ``worst_attains`` the worst
    disturbance's over the bound (1 in the plane: the bound is attained).
    """
    tube = reach_tube(plant, flight, bound)
    N, q = flight["u"].shape[0], plant.q
    flown = simulate_flight(plant, flight, flight["d"][None])[0]
    recording_error = float(np.max(np.abs(flown - flight["x"])) / (1.0 + np.max(np.abs(flight["x"]))))
    fams = [disturbance_batch(k, q, N, plant.dt, bound, per_family, rng) for k in SAMPLED_FAMILIES]
    worst = worst_disturbance(plant, flight, tube)
    D = np.concatenate([flight["d"][None]] + fams + [worst[None]])
    X = simulate_flight(plant, flight, D)
    scale = 1e-9 * (1.0 + np.max(np.abs(tube.support)))
    proj = np.einsum("bkn,an->bka", X, tube.directions)
    outside_support = np.any(proj > tube.support[None] + scale, axis=(1, 2))
    kin = kinodynamic_of(flight, X)
    outside_kin = np.any(kin > tube.kinodynamic_bound[None] + scale, axis=1)
    sampled = float(np.max(kin[:-1]))
    bnd = tube.max_kinodynamic
    recorded_outside = bool(recording_error > 1e-9 or np.any(np.einsum("kn,an->ka", flight["x"], tube.directions)
                                                             > tube.support + scale))
    return {"index": int(flight["index"]), "trajectories": int(D.shape[0]) + 1,
            "outside": int(np.sum(outside_support | outside_kin)) + int(recorded_outside),
            "recording_error": recording_error, "kinodynamic_bound": bnd,
            "largest_sampled": sampled, "tightness": (bnd / sampled) if sampled > 0 else None,
            "worst_attains": (float(np.max(kin[-1])) / bnd) if bnd > 0 else None}
