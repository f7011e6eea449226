"""Hypothesis strategies: small random forests in [0, 10]^2 built constructively."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from rrtqx.planning.geometry import Circle, ConvexPolygon, regular_polygon

BOUNDS = [[0.0, 10.0], [0.0, 10.0]]
GOAL = (1.0, 1.0)
START = (9.0, 9.0)


def _clear(c, r):
    return all(np.hypot(c[0] - p[0], c[1] - p[1]) > r + 0.3 for p in (GOAL, START))


@st.composite
def obstacle(draw, oid: str):
    kind = draw(st.sampled_from(["circle", "polygon"]))
    for _ in range(20):
        c = (draw(st.floats(1.5, 8.5)), draw(st.floats(1.5, 8.5)))
        r = draw(st.floats(0.3, 1.8))
        if _clear(c, r):
            break
    else:
        c, r = (5.0, 5.0), 0.5
    if kind == "circle":
        return Circle(oid, c, r)
    k = draw(st.integers(3, 7))
    phase = draw(st.floats(0, 6.28))
    # convex by construction: a random scaling of a regular polygon stays convex
    sx = draw(st.floats(0.4, 1.0))
    v = regular_polygon(k, r, phase=phase) * [1.0, sx] + np.asarray(c)
    return ConvexPolygon(oid, v)


@st.composite
def scenario(draw, max_ops: int = 4):
    n_obs = draw(st.integers(0, 3))
    obs = [draw(obstacle(f"w{i}")) for i in range(n_obs)]
    ops = []
    present = [o.id for o in obs]
    for j in range(draw(st.integers(1, max_ops))):
        choice = draw(st.sampled_from(["add", "remove", "grow", "replace", "samples"]))
        if choice == "add" or (choice in ("remove", "replace") and not present):
            o = draw(obstacle(f"e{j}"))
            ops.append(("add", o)); present.append(o.id)
        elif choice == "remove":
            oid = draw(st.sampled_from(present))
            ops.append(("remove", oid)); present.remove(oid)
        elif choice == "replace":
            oid = draw(st.sampled_from(present))
            ops.append(("replace", oid, draw(st.floats(0.05, 0.6))))
        else:
            ops.append(("samples", draw(st.integers(5, 40))))
    seed = draw(st.integers(0, 2**31 - 1))
    n0 = draw(st.integers(20, 110))
    return obs, ops, seed, n0
