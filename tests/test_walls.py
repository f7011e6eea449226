"""ARCHITECTURE.md, walls 1 and 2, checked on the import graph of every module."""

from __future__ import annotations

import ast
import pathlib

import rrtqx

ROOT = pathlib.Path(rrtqx.__file__).parent


def imports_of(path: pathlib.Path) -> list[str]:
    mods = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            mods += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            mods.append(node.module)
    return mods


def test_rrtqx_never_imports_the_verification_wing_or_model_based_solvers():
    banned = ("casadi", "cvxpy", "control", "rrtqx_verify", "proofs_checks")
    for f in ROOT.rglob("*.py"):
        for mod in imports_of(f):
            assert not any(mod == b or mod.startswith(b + ".") for b in banned), (str(f.relative_to(ROOT)), mod)


def test_only_the_simulator_side_touches_the_plant():
    # the learner never sees A, B, F: no module of rrtqx.learning imports the plant, the problem or a scenario
    for f in (ROOT / "learning").glob("*.py"):
        for mod in imports_of(f):
            assert mod not in ("rrtqx.plant", "rrtqx.problem", "rrtqx.scenario", "rrtqx.game", "rrtqx.closed_loop"), (f.name, mod)
