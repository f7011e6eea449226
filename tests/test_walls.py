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
    # the learner never sees A, B, F: no module of rrtqx.learning imports the simulator, the navigation,
    # the problem or a scenario
    banned = ("rrtqx.sim", "rrtqx.navigation", "rrtqx.problem", "rrtqx.scenario", "rrtqx.controllers")
    for f in (ROOT / "learning").glob("*.py"):
        for mod in imports_of(f):
            assert not any(mod == b or mod.startswith(b + ".") for b in banned), (f.name, mod)


PACKAGES = ("rrtqx", "rrtqx_verify", "proofs_checks")


def _module_name(path: pathlib.Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def module_graph(top_level_only: bool = True) -> dict[str, set[str]]:
    """Module -> the project's modules it imports (``from pkg import name`` counts ``pkg.name`` when
    that is a module), at module level only (imports inside functions run later, when called)."""
    files = {_module_name(f): f for pkg in PACKAGES for f in (ROOT.parent / pkg).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, f in files.items():
        tree = ast.parse(f.read_text())
        nodes = tree.body if top_level_only else list(ast.walk(tree))
        deps = set()
        for node in nodes:
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps.add(node.module)
                deps |= {f"{node.module}.{a.name}" for a in node.names}
        graph[name] = {d for d in deps if d in files and d != name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state and (c := visit(w)) is not None:
                return c
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (c := visit(v)) is not None:
            return c
    return None


def test_module_imports_form_a_dag():
    graph = module_graph()
    assert len(graph) > 100
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_the_cycle_finder_finds_a_cycle():
    g = module_graph()
    g["rrtqx_verify.report.model"] = g["rrtqx_verify.report.model"] | {"rrtqx_verify.report.build"}
    assert _cycle(g) is not None


def test_the_layers_point_one_way():
    # rrtqx <- rrtqx_verify's truth, checks and tune <- proofs_checks <- rrtqx_verify's report and cli,
    # counting the imports inside functions too
    graph = module_graph(top_level_only=False)
    upper = ("rrtqx_verify.report", "rrtqx_verify.cli")
    for mod, deps in graph.items():
        if mod.startswith("rrtqx_verify.") and not mod.startswith(upper) or mod.startswith("proofs_checks"):
            bad = [d for d in deps if d.startswith(upper)]
            assert not bad, (mod, bad)
        if mod.startswith("rrtqx_verify.") and not mod.startswith(upper):
            assert not any(d.startswith("proofs_checks") for d in deps), mod
