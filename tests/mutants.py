"""The catalogue of named mutants and how one is run (``tests/test_mutants.py`` and
``tests/test_mutants_more.py`` each run half of it, so the two test workers share the load).

The catalogue of named mutants: each breaks one thing in a copy of the package, and the quick report must fail.

Every mutant is a textual edit of one source file in a temporary copy of ``rrtqx``,
``rrtqx_verify`` and ``proofs_checks`` (the checkout is never touched). The quick report runs on the
copy (``PYTHONPATH`` first, one numba cache that the copies share, see ``shared``) over the sections that hold the checks meant to
catch it, and must exit 1 naming at least one of them. An unmutated copy over the same kind of
sections exits 0, so a failure is the mutant's doing, not the copying's.

A mutant whose sections are all in :data:`INTERPRETED` runs the package's numba kernels as Python
(``NUMBA_DISABLE_JIT=1``): the planner section takes as long interpreted as compiled (measured: 11 s
against 10 s, the same checks with the same numbers), while compiling a mutated planner kernel file and
its dependants takes 30-90 s per mutant. The unmutated copy passes that section interpreted with the
compiled run's numbers (``test_the_unmutated_copy_passes``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rrtqx", "rrtqx_verify", "proofs_checks")


@dataclass(frozen=True)
class Mutant:
    path: str
    old: str
    new: str
    sections: str
    caught_by: tuple[str, ...]

    @property
    def interpreted(self) -> bool:
        """Whether the report on this mutant runs the kernels as Python (:data:`INTERPRETED`)."""
        return set(self.sections.split(",")) <= INTERPRETED


#: The sections whose mutants run the kernels interpreted: as fast as compiled, without a compile per mutant.
INTERPRETED = frozenset({"planner"})


MUTANTS = {
    "critic_35_sign": Mutant("rrtqx/learning/_kernels.py", "Wflat[a] -= alpha_c * dt * grad[a]",
                             "Wflat[a] += alpha_c * dt * grad[a]", "proofs", ("proofs.laws.paper",)),
    "control_actor_36_sign": Mutant("rrtqx/learning/_kernels.py", "s += (Ga[j, i] + Kc[j, i]) * x[bi, i]",
                                    "s += (Ga[j, i] - Kc[j, i]) * x[bi, i]", "proofs",
                                    ("proofs.laws.paper", "proofs.fixedpoint.control_actor")),
    "disturbance_actor_37_sign": Mutant("rrtqx/learning/_kernels.py", "ed[j] = s - s2", "ed[j] = s + s2", "proofs",
                                        ("proofs.laws.paper", "proofs.fixedpoint.disturbance_actor")),
    "trigger_never_fires": Mutant("rrtqx/learning/_trigger_kernel.py",
                                  "ev = gap >= upper_bar * thr and (t - last_event_t[bi]) >= dwell * (1.0 - 1e-9)",
                                  "ev = False", "proofs", ("proofs.laws.paper", "proofs.fixedpoint.control_actor")),
    "trigger_always_fires": Mutant("rrtqx/learning/_trigger_kernel.py",
                                   "ev = gap >= upper_bar * thr and (t - last_event_t[bi]) >= dwell * (1.0 - 1e-9)",
                                   "ev = True", "proofs", ("proofs.laws.paper",)),
    "consistent_critic_never_learns": Mutant("rrtqx/learning/consistent.py", "            if sol.ok:\n",
                                             "            if False:\n", "learning",
                                             ("learning.rover-di-game.consistent",
                                              "learning.paper-vi-b-game.consistent")),
    "riccati_missing_FF_term": Mutant("rrtqx/problem.py", "return self.F @ self.F.T / self.gamma**2 - self.B",
                                      "return 0.0 * self.F @ self.F.T / self.gamma**2 - self.B", "proofs",
                                      ("proofs.truth.closed_form", "proofs.truth.care_limit", "proofs.truth.gamma_T")),
    "bound_without_the_quadrature_bias": Mutant("rrtqx/learning/hamiltonian.py",
                                                "bias = quadrature_bias(Lmap, layout, K, dt) if dt is not None else 0.0",
                                                "bias = 0.0", "learning", ("learning.consistent.bound_covers",)),
    "navigation_zero_control": Mutant("rrtqx/navigation/navigator.py", "        u = self.ctl.control()\n",
                                      "        u = 0.0 * self.ctl.control()\n", "rover_di", ("navigation.rover-di",)),
    "clearance_off_by_a_constant": Mutant("rrtqx/navigation/navigator.py",
                                          "c = distance - self.nav.robot_radius",
                                          "c = distance - self.nav.robot_radius + 0.5",
                                          "navigation", ("navigation.clearance_geometry",)),
    "certificate_without_the_input_cost": Mutant("rrtqx_verify/certify/attenuation.py",
                                                 "out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + q + xs",
                                                 "out[i, j] = PA[i, j] + PA[j, i] + M[i, j] + 0.0 * q + xs", "robustness",
                                                 ("robustness.certificate.worst_case", "robustness.certificate.sampled")),
    "tube_with_half_the_bound": Mutant("rrtqx_verify/certify/tube.py", "H[k + 1, a] = s + b * acc",
                                       "H[k + 1, a] = s + 0.5 * b * acc", "reach_tubes", ("robustness.tube.soundness",)),
    "tube_without_the_control_updates": Mutant("rrtqx_verify/certify/tube.py", "            upd[k] = True\n",
                                               "            upd[k] = k == 0\n", "reach_tubes",
                                               ("robustness.tube.soundness",)),
    "flight_records_updates_a_step_late": Mutant("rrtqx/navigation/navigator.py",
                                                 'fl["events"].append((len(fl["u"]), self.ctl.held()[1]))',
                                                 'fl["events"].append((len(fl["u"]) + 1, self.ctl.held()[1]))',
                                                 "reach_tubes", ("robustness.tube.soundness",)),
    "falsifier_spec_without_the_clearance": Mutant("rrtqx_verify/falsify/spec.py", 'SAFETY = "always (clearance > 0)"',
                                                   'SAFETY = "always (clearance > -1000)"', "falsification",
                                                   ("robustness.falsifier.finds_collision",)),
    "segment_test_one_end_only": Mutant("rrtqx/planning/_kernel_segments.py",
                                        "        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)\n",
                                        "        t = 0.0 * t\n", "planner", ("planner.edges",)),
    "rrtx_removal_skips_the_orphans": Mutant("rrtqx/planning/_kernel_repair.py",
                                             "update_and_queue(S, P, st, prm, np.unique(ends[:m]))",
                                             "update_and_queue(S, P, st, prm, np.unique(ends[:0]))", "planner",
                                             ("planner.dijkstra",)),
    "rrtx_restore_ignores_the_other_obstacles": Mutant("rrtqx/planning/_kernel_repair.py",
                                                       "        if not segment_hits(O, X[pa[k]], X[pb[k]]):\n",
                                                       "        if True:\n", "planner",
                                                       ("planner.dijkstra", "planner.edges")),
    "rrtx_repair_search_never_relaxes": Mutant("rrtqx/planning/_kernel_repair.py", "    if c < lmc[v]:\n",
                                               "    if False:\n", "planner", ("planner.dijkstra",)),
    "rrtx_repair_closure_without_descendants": Mutant("rrtqx/planning/_kernel_repair.py",
                                                      "            if not orph[c]:\n", "            if False:\n",
                                                      "planner", ("planner.dijkstra",)),
    "rrtx_cut_keeps_the_older_ends_parent": Mutant("rrtqx/planning/_kernel_repair.py",
                                                   "    for k in pids:\n        if parent[pb[k]] == pa[k]:\n",
                                                   "    for k in pids:\n        if False:\n", "planner",
                                                   ("planner.dijkstra",)),
    "rrtx_moved_ball_never_cuts": Mutant("rrtqx/planning/_kernel_repair.py",
                                         "        if pid.shape[0]:\n            cut = cut_pairs(S, P, st, pid)\n",
                                         "        if False:\n            cut = cut_pairs(S, P, st, pid)\n", "planner",
                                         ("planner.edges",)),
    "rrtx_rewire_skips_older_neighbours": Mutant("rrtqx/planning/_rrtx_kernel.py",
                                                 "        if not pcull[k] and not pblk[k] and u != p:\n",
                                                 "        if False:\n", "planner", ("planner.dijkstra",)),
    "rrtx_parent_through_blocked_edge": Mutant("rrtqx/planning/_rrtx_kernel.py",
                                               "        if pblk[k] or parent[u] == v or orph[u]:\n",
                                               "        if parent[u] == v or orph[u]:\n", "planner",
                                               ("planner.dijkstra", "planner.edges")),
    "rrtx_extend_calls_every_edge_clear": Mutant("rrtqx/planning/_rrtx_kernel.py",
                                                 "    clear = nb == 0 and npl == 0", "    clear = True", "planner",
                                                 ("planner.edges",)),
}


IGNORED = ("__pycache__", "*.nbi", "*.nbc")


def _kept(path: Path) -> bool:
    """Whether the copy keeps this file of the checkout (compiled caches stay behind)."""
    return "__pycache__" not in path.parts and path.suffix not in (".nbi", ".nbc", ".pyc")


def _copy(tmp: Path) -> Path:
    """A fresh copy of the packages under ``tmp/pkg`` (sources with their stamps, no compiled files), and the
    checkout's compiled kernels seeded into the copy's numba cache (:func:`_seed_cache`)."""
    dst = tmp / "pkg"
    if dst.exists():
        shutil.rmtree(dst)
    for name in PACKAGES:
        shutil.copytree(ROOT / name, dst / name, ignore=shutil.ignore_patterns(*IGNORED))
    _seed_cache(dst, tmp / "numba-cache")
    return dst


def _numba_cache_dir(src_dir: Path, cache_root: Path | None) -> Path:
    """Where numba keeps the cache of the source files in ``src_dir``: ``__pycache__`` beside them, or, under
    NUMBA_CACHE_DIR, the folder numba's own rule names after the source folder."""
    from numba.core.caching import _CacheLocator

    if cache_root is None:
        return src_dir / "__pycache__"
    return cache_root / _CacheLocator.get_suitable_cache_subpath(str(Path(src_dir) / "_.py"))


def _seed_cache(pkg: Path, cache_root: Path, packages: tuple[str, ...] = PACKAGES) -> None:
    """Copy the checkout's numba cache (index and data files) into the copy's cache, over what is there.

    numba reuses an index only when its source stamp (the source file's mtime and size, and for
    ``cached_njit`` the dependencies' fingerprint) matches the file it loads: the copy keeps the checkout's
    stamps, so the kernels of every file a mutant leaves alone load compiled, while the mutated file and its
    dependants are stale and compiled afresh. A kernel the checkout has not compiled yet is compiled in the
    copy once and reused by the later copies (same path, same cache)."""
    env_root = os.environ.get("NUMBA_CACHE_DIR")
    checkout_root = Path(env_root) if env_root else None
    for name in packages:
        for src_dir in [ROOT / name, *(d for d in (ROOT / name).rglob("*") if d.is_dir() and _kept(d))]:
            have = _numba_cache_dir(src_dir, checkout_root)
            if not have.is_dir():
                continue
            files = [f for f in have.iterdir() if f.suffix in (".nbi", ".nbc")]
            if files:
                into = _numba_cache_dir(pkg / src_dir.relative_to(ROOT), cache_root)
                into.mkdir(parents=True, exist_ok=True)
                for f in files:
                    shutil.copy2(f, into / f.name)


def _report(tmp: Path, pkg: Path, sections: str, interpreted: bool = False) -> tuple[int, dict, str]:
    """The quick report on the copy ``pkg`` over ``sections``: its exit code, its JSON and its stderr
    (``interpreted``: the kernels run as Python, ``NUMBA_DISABLE_JIT=1``)."""
    env = {**os.environ, "PYTHONPATH": str(pkg), "NUMBA_CACHE_DIR": str(tmp / "numba-cache")}
    env.pop("NUMBA_DISABLE_JIT", None)
    if interpreted:
        env["NUMBA_DISABLE_JIT"] = "1"
    out = tmp / "out"
    if out.exists():
        shutil.rmtree(out)
    r = subprocess.run([sys.executable, "-m", "rrtqx_verify.cli", "report", "--quick", "--seed", "0", "--sections",
                        sections, "--out", str(out)], capture_output=True, text=True, env=env, cwd=tmp, timeout=900)
    rep = json.loads((out / "report.json").read_text()) if (out / "report.json").exists() else {}
    return r.returncode, rep, r.stderr


def assert_caught(name: str, tmp: Path) -> None:
    """Apply mutant ``name`` to a fresh copy under ``tmp`` and require the quick report over its sections to
    exit 1, failing one of the checks meant to catch it and naming the failures in one line."""
    m = MUTANTS[name]
    pkg = _copy(tmp)
    f = pkg / m.path
    text = f.read_text()
    assert text.count(m.old) == 1, f"{name}: the mutated text must occur exactly once in {m.path}"
    f.write_text(text.replace(m.old, m.new))
    rc, rep, err = _report(tmp, pkg, m.sections, m.interpreted)
    failed = {c["id"] for c in rep.get("checks", []) if c["verdict"] == "FAIL"}
    assert rc == 1, (name, err[-2000:])
    assert failed & set(m.caught_by), (name, sorted(failed))
    assert "failed: " in err  # the report names the failing checks in one line


def catalogue_half(k: int) -> list[str]:
    """Every other mutant name, from the k-th (k = 0, 1)."""
    return sorted(MUTANTS)[k::2]
