"""Mutation testing with cosmic-ray: how many mutants of each package's code the tests kill.

For each target (:data:`TARGETS`: the learning, the Riccati truth, the geometry, the planner's compiled
kernels, the conditions, the navigation with the fleet and the encounters, the tuner, the certificates
and the falsifier, the sensing and the disturbances) cosmic-ray enumerates every mutant of its
operators (``cosmic-ray init``: about 6,400, 1,600 and 2,400 for the first three). Running all of them against a test subset would take days on two cores, so this
runs a seeded uniform sample of ``--sample`` mutants per target through cosmic-ray's own worker
(:func:`cosmic_ray.mutating.mutate_and_test`) against a fast subset of the tests, and reports the
killed share with a 95 % Wilson interval. Everything runs in a temporary copy of the checkout
(cosmic-ray edits files in place); the checkout is never touched.

Surviving mutants are listed (file, line and column, operator, the span it rewrites) with the line
they change and the line the mutant makes of it, for a person to classify as equivalent or as a missing
test. A survivor classified equivalent (it computes the same as the code on every input the code can
see) goes into :data:`EQUIVALENT` (``benchmarks/mutation_equivalent.toml``: the file, the line, the
mutant's line and why they agree; and the function, for a line whose text other functions share with other
verdicts), and so is, by rule, a survivor that rewrites an annotation of a
module that postpones them (``from __future__ import annotations``: never evaluated). The benchmark
lists them apart and reports the score both with them (``raw``) and without them, the usual definition
of a mutation score. A registry entry whose line is no longer in its file is reported as stale.

Each mutant's subset runs on one core (``-n 0``), ``--jobs`` of them side by side in copies of their own.

Run: ``python benchmarks/mutation.py [--sample 40] [--seed 0] [--jobs 2] [--targets conditions,sensing,...]`` (all by default);
needs ``pip install cosmic-ray``. Last line: ``RATIO mutation_score=... raw_score=...`` (killed over killed and
survived, without and with the equivalent survivors).
"""

from __future__ import annotations

import argparse
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: a target is met at this score with the 95 % interval's lower end at least TARGET_LOW
TARGET_SCORE, TARGET_LOW = 0.90, 0.85

#: the key of a survivor that rewrites a postponed annotation (equivalent by rule, not by the registry)
ANNOTATION = ("annotation",)
ANNOTATION_WHY = "an annotation, kept as a string and never evaluated"

#: the survivors classified equivalent, each with the reason
EQUIVALENT = ROOT / "benchmarks" / "mutation_equivalent.toml"

#: target -> (module path, the fast test subset that should kill its mutants)
TARGETS = {
    "learning": ("rrtqx/learning", "tests/test_learning_units.py tests/test_consistent.py tests/test_learning.py "
                 "tests/test_consistent_mutants.py tests/test_learner_batch.py "
                 "tests/test_riccati_kernel.py::test_matches_the_reference_on_random_learned_maps "
                 "tests/test_riccati_kernel.py::test_the_tableau_is_dormand_princes "
                 "tests/test_riccati_kernel.py::test_scalar_escape_time_matches_the_closed_form "
                 "tests/test_riccati_kernel.py::test_a_stiff_map_goes_to_the_stiff_solver_and_stays_right "
                 "tests/test_proofs_and_gains.py::test_flipped_sign_makes_the_fixed_point_checks_fail"),
    "riccati": ("rrtqx_verify/truth/riccati.py", "tests/test_riccati.py tests/test_gamma.py"),
    "geometry": ("rrtqx/planning/geometry.py", "tests/planning/test_geometry_queue_neighbors.py "
                 "tests/planning/test_obstacle_set.py tests/planning/test_independent.py tests/planning/test_three_d.py "
                 "tests/planning/test_checker_can_fail.py"),
    "planner_kernels": (("rrtqx/planning/_rrtx_kernel.py", "rrtqx/planning/_kernel_repair.py",
                         "rrtqx/planning/_kernel_queue.py", "rrtqx/planning/_kernel_grid.py"),
                        "tests/planning/test_kernel_contracts.py tests/planning/test_kernel.py "
                        "tests/planning/test_independent.py tests/planning/test_rrtx_properties.py "
                        "tests/planning/test_one_repair_semantics.py "
                        "tests/planning/test_checker_can_fail.py tests/planning/test_moved_balls.py"),
    "conditions": ("rrtqx_verify/truth/conditions.py",
                   "-n 0 tests/test_conditions_independent.py tests/test_proofs_and_gains.py -k 'not proofs_cli_json'"),
    "navigation": (("rrtqx/navigation/fleet.py", "rrtqx/navigation/encounters.py", "rrtqx/navigation/augmentation.py",
                    "rrtqx/navigation/escape.py"),
                   "tests/test_navigation_units.py tests/test_fleet.py tests/test_encounters.py tests/test_escape.py "
                   "tests/test_navigation.py tests/test_learner_batch.py"),
    "tuner": ("rrtqx_verify/tune", "tests/test_tune_units.py tests/test_tune.py"),
    "robustness": (("rrtqx_verify/certify", "rrtqx_verify/falsify"),
                   "tests/test_certify.py tests/test_tube.py tests/test_falsify.py"),
    "sensing": (("rrtqx/sim/sensing.py", "rrtqx/sim/disturbance.py"), "tests/test_sensing.py tests/test_disturbance.py"),
    "riccati_kernel": ("rrtqx/learning/_riccati_kernel.py", "-n 0 tests/test_riccati_kernel.py -k 'not mutant'"),
}


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def load_equivalent(path: Path = EQUIVALENT) -> dict[tuple[str, str | None, str, str], str]:
    """The registry of equivalent mutants: (file, function, line, mutant's line), each stripped, -> why.
    ``function`` (optional: None matches the line wherever it stands) names the function that holds the
    line, for a line whose text several functions share and whose mutants are not all equivalent."""
    if not path.exists():
        return {}
    rows = tomllib.loads(path.read_text()).get("equivalent", [])
    return {(r["file"], r.get("function"), r["line"].strip(), r["mutant"].strip()): r["why"] for r in rows}


def function_spans(code: str) -> dict[str, tuple[int, int]]:
    """Each function's name (dotted inside classes and functions) -> its first line (decorators included) and
    its last, 1-based."""
    import ast

    out = {}

    def visit(node, prefix):
        for ch in ast.iter_child_nodes(node):
            if isinstance(ch, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{ch.name}"
                if not isinstance(ch, ast.ClassDef):
                    out[name] = (min([ch.lineno] + [d.lineno for d in ch.decorator_list]), ch.end_lineno)
                visit(ch, name + ".")

    visit(ast.parse(code), "")
    return out


def function_lines(code: str) -> dict[str, set[str]]:
    """Each function's name -> the stripped lines of its decorators and body."""
    lines = code.splitlines()
    return {name: {ln.strip() for ln in lines[a - 1:b]} for name, (a, b) in function_spans(code).items()}


def enclosing_function(code: str, line: int) -> str | None:
    """The innermost function (dotted name) whose span holds the 1-based ``line``; None at module level."""
    holding = [(a, name) for name, (a, b) in function_spans(code).items() if a <= line <= b]
    return max(holding)[1] if holding else None


def registered_why(registry: dict, key: tuple[str, str | None, str, str]) -> str | None:
    """The registry's reason for a survivor (file, function, line, mutant): an entry of its function, else one
    that names no function."""
    file, func, line, mutant = key
    return registry.get((file, func, line, mutant)) or registry.get((file, None, line, mutant))


def stale_equivalent(registry: dict, root: Path = ROOT) -> list[tuple]:
    """The registry's entries whose file (or function, when the entry names one) no longer holds their line."""
    out = []
    for key in registry:
        file, func, line = key[0], key[1], key[2]
        f = root / file
        if not f.exists():
            out.append(key)
            continue
        code = f.read_text()
        held = {ln.strip() for ln in code.splitlines()} if func is None else function_lines(code).get(func, set())
        if line not in held:
            out.append(key)
    return out


def annotation_spans(code: str) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """The (start, end) positions (line, column) of every annotation of a module that postpones their
    evaluation (``from __future__ import annotations``: they are kept as strings and never run); none
    for a module that does not."""
    import ast

    tree = ast.parse(code)
    future = any(isinstance(n, ast.ImportFrom) and n.module == "__future__" and
                 any(a.name == "annotations" for a in n.names) for n in tree.body)
    if not future:
        return []
    nodes = []
    for n in ast.walk(tree):
        if isinstance(n, ast.arg) and n.annotation is not None:
            nodes.append(n.annotation)
        elif isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.returns is not None:
            nodes.append(n.returns)
        elif isinstance(n, ast.AnnAssign):
            nodes.append(n.annotation)
    return [((a.lineno, a.col_offset), (a.end_lineno, a.end_col_offset)) for a in nodes]


def in_annotation(code: str, start: tuple[int, int]) -> bool:
    """Whether a mutation at ``start`` (line, column) rewrites a postponed annotation (never evaluated)."""
    return any(a <= tuple(start) < b for a, b in annotation_spans(code))


def _mutant_line(m, code: str) -> tuple[str, str]:
    """The line a survivor of the module ``code`` changes and the line the mutant makes of it, both stripped."""
    import cosmic_ray.plugins
    from cosmic_ray.mutating import mutate_code

    op = cosmic_ray.plugins.get_operator(m.operator_name)(**(getattr(m, "operator_args", None) or {}))
    mutated = mutate_code(code, op, m.occurrence) or code
    k = m.start_pos[0] - 1
    return code.splitlines()[k].strip(), mutated.splitlines()[k].strip()


def _test_command(tests: str) -> str:
    """The fast subset's pytest command, on one core (jobs run side by side)."""
    one = "" if "-n " in tests else "-n 0 "
    return f"{sys.executable} -m pytest -x -q -p no:cacheprovider {one}{tests}"


def _copy_checkout(dest: Path) -> Path:
    """A copy of the checkout's packages, tests and the documents the tests read (cosmic-ray edits files in
    place)."""
    for name in ("rrtqx", "rrtqx_verify", "proofs_checks", "tests", "docs"):
        shutil.copytree(ROOT / name, dest / name, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for path in [ROOT / "pyproject.toml", *ROOT.glob("*.md")]:
        shutil.copy(path, dest / path.name)
    return dest


def _copy_env(work: Path, base) -> dict[str, str]:
    """The environment the tests of the copy at ``work`` run in, unmutated or mutated alike: its packages
    first on the path, its own numba cache, kernels interpreted (under CI the suite would compile every
    kernel again for each mutant), one BLAS thread (jobs run side by side)."""
    env = {**base, "PYTHONPATH": str(work), "NUMBA_CACHE_DIR": str(work / ".numba-cache"), "RRTQX_COMPILE": "0"}
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def baseline_failure(work: Path, command: str, timeout: float) -> str | None:
    """None when the unmutated copy at ``work`` passes ``command``; else the last line it printed (a mutant
    can only be scored against tests that pass without it: otherwise every mutant would count as killed)."""
    try:
        r = subprocess.run(command, shell=True, cwd=work, env=_copy_env(work, os.environ), capture_output=True,
                           text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"no result within {timeout:.0f} s"
    if r.returncode == 0:
        return None
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit {r.returncode}"


def _job(args) -> list[tuple[str, str | None, tuple | None]]:
    """One job's share of the sampled mutants, each run in the job's own copy: (outcome, survivor's
    description, survivor's key in the registry of equivalent mutants)."""
    from cosmic_ray.mutating import mutate_and_test

    work, items, command, timeout = args
    os.environ.update(_copy_env(work, os.environ))
    os.chdir(work)
    out = []
    for item in items:
        r = mutate_and_test(item.mutations, command, timeout)
        outcome = str(r.test_outcome.value if r.test_outcome is not None else r.worker_outcome.value).lower()
        key = "killed" if "killed" in outcome else "survived" if "survived" in outcome else \
            "incompetent" if "incompetent" in outcome else "no_test"
        line = ekey = None
        if key == "survived":
            m = item.mutations[0]
            code = Path(m.module_path).read_text()
            text, mutant = _mutant_line(m, code)
            row = code.splitlines()[m.start_pos[0] - 1]
            span = row[m.start_pos[1]:m.end_pos[1]] if m.start_pos[0] == m.end_pos[0] else "..."
            func = enclosing_function(code, m.start_pos[0])
            line = (f"{m.module_path}:{m.start_pos[0]}:{m.start_pos[1]} ({func or 'module'}) {m.operator_name} "
                    f"#{m.occurrence} on {span!r}: {text}\n        mutant: {mutant}")
            ekey = ANNOTATION if in_annotation(code, m.start_pos) else (Path(m.module_path).as_posix(), func, text, mutant)
        out.append((key, line, ekey))
        _progress(work.name, len(out), len(items), key, line)
    return out


def _progress(job: str, done: int, total: int, outcome: str, line: str | None) -> None:
    """One line on stderr per mutant tested, with a survivor's description (a long run shows where it is)."""
    print(f"{job} {done}/{total} {outcome}" + (f": {line}" if line else ""), file=sys.stderr, flush=True)


class BaselineFails(RuntimeError):
    """A target's test subset fails on the unmutated copy."""


def run_target(work: Path, name: str, sample: int, seed: int, timeout: float, jobs: int = 1) -> dict:
    """``sample`` mutants of the target drawn with ``seed``, run by ``jobs`` side by side (a copy each)."""
    from concurrent.futures import ProcessPoolExecutor

    from cosmic_ray.work_db import WorkDB, use_db

    module, tests = TARGETS[name]
    paths = [module] if isinstance(module, str) else list(module)
    command = _test_command(tests)
    cfg = work / f"{name}.toml"
    cfg.write_text(f'[cosmic-ray]\nmodule-path = {paths!r}\ntimeout = {timeout}\nexcluded-modules = []\n'
                   f'test-command = "{command}"\n\n[cosmic-ray.distributor]\nname = "local"\n')
    db_path = work / f"{name}.sqlite"
    subprocess.run(["cosmic-ray", "init", str(cfg), str(db_path)], cwd=work, check=True, capture_output=True)
    with use_db(str(db_path), WorkDB.Mode.open) as db:
        items = list(db.pending_work_items)
    picked = random.Random(seed).sample(items, min(sample, len(items)))
    copies = [work / f"job{k}" for k in range(jobs)]
    why = baseline_failure(copies[0], command, 4 * timeout)
    if why is not None:
        raise BaselineFails(f"{name}: the tests fail without any mutant ({why}), so no mutant can be scored")
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        results = list(ex.map(_job, [(copies[k], picked[k::jobs], command, timeout) for k in range(jobs)]))
    counts = {"killed": 0, "survived": 0, "incompetent": 0, "no_test": 0, "equivalent": 0}
    survivors, equivalent = [], []
    registry = load_equivalent()
    for res in results:
        for key, line, ekey in res:
            counts[key] += 1
            why = ANNOTATION_WHY if ekey == ANNOTATION else None if ekey is None else registered_why(registry, ekey)
            if why is not None:
                counts["equivalent"] += 1
                equivalent.append(f"{line}\n        why: {why}")
            elif line is not None:
                survivors.append(line)
    counts["total_mutants"] = len(items)
    counts["sampled"] = len(picked)
    counts["wall_s"] = time.perf_counter() - t0
    counts["survivors"] = sorted(survivors)
    counts["equivalent_survivors"] = sorted(equivalent)
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=40, help="mutants per target (default 40)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--targets", default=",".join(TARGETS), help="comma-separated, of: " + ", ".join(TARGETS))
    ap.add_argument("--timeout", type=float, default=240.0, help="seconds per mutant's test run")
    ap.add_argument("--jobs", type=int, default=2, help="mutants tested side by side, each in its own copy (default 2)")
    args = ap.parse_args()
    unknown = [t for t in args.targets.split(",") if t not in TARGETS]
    if unknown:
        ap.error(f"--targets: unknown target {unknown[0]!r}; expected some of {', '.join(TARGETS)}")
    if shutil.which("cosmic-ray") is None:
        sys.exit("benchmarks/mutation.py: cosmic-ray is not installed (pip install cosmic-ray)")
    tmp = Path(tempfile.mkdtemp(prefix="rrtqx-mutation-"))
    try:
        _copy_checkout(tmp)
        for k in range(args.jobs):
            _copy_checkout(tmp / f"job{k}")
        os.environ["PYTHONPATH"] = str(tmp)
        for key in stale_equivalent(load_equivalent()):
            where = key[0] + (f" ({key[1]})" if key[1] else "")
            print(f"stale entry of {EQUIVALENT.name}: {where} no longer holds {key[2]!r}")
        killed = survived = equivalent = 0
        unscored: list[str] = []
        print(f"{'target':15s} {'mutants':>8s} {'sampled':>8s} {'killed':>7s} {'survived':>9s} {'equiv.':>7s} "
              f"{'incomp.':>8s} {'raw':>5s} {'score':>6s} {'95% CI':>14s} {'target met':>11s} {'wall s':>7s}")
        for name in args.targets.split(","):
            try:
                c = run_target(tmp, name, args.sample, args.seed, args.timeout, args.jobs)
            except BaselineFails as e:
                print(f"{name:15s} not scored: {e}", flush=True)
                unscored.append(name)
                continue
            k, s, e = c["killed"], c["survived"], c["equivalent"]
            killed, survived, equivalent = killed + k, survived + s, equivalent + e
            lo, hi = wilson(k, k + s - e)
            score = k / max(k + s - e, 1)
            met = "yes" if score >= TARGET_SCORE and lo >= TARGET_LOW else "no"
            print(f"{name:15s} {c['total_mutants']:8d} {c['sampled']:8d} {k:7d} {s:9d} {e:7d} {c['incompetent']:8d} "
                  f"{k / max(k + s, 1):5.2f} {score:6.3f} [{lo:.2f}, {hi:.2f}] {met:>11s} {c['wall_s']:7.0f}",
                  flush=True)
            for line in c["survivors"]:
                print("    survived: " + line)
            for line in c["equivalent_survivors"]:
                print("    equivalent: " + line)
        if unscored:
            print(f"not scored (their tests fail without a mutant): {', '.join(unscored)}")
        if killed + survived == 0:
            sys.exit(1)
        lo, hi = wilson(killed, killed + survived - equivalent)
        print(f"all: {killed} killed, {survived} survived, of which {equivalent} equivalent; "
              f"95% interval of the score without them [{lo:.2f}, {hi:.2f}]")
        print(f"RATIO mutation_score={killed / max(killed + survived - equivalent, 1):.3f} "
              f"raw_score={killed / max(killed + survived, 1):.3f}")
        if unscored:
            sys.exit(1)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
