"""numba's on-disk cache, made aware of the modules a compiled function calls into.

numba invalidates a cached function only when *its own* source file changes ("Cache
invalidation fails to recognize changes in symbols defined in a different file", numba's notes
on caching): a cached closed-loop driver that calls a learner kernel defined in another module
keeps the old machine code of that kernel after the kernel is edited. :func:`cached_njit` adds a
fingerprint of the dependency modules' source files to the cache's source stamp, so an edit of
any of them invalidates the cached driver too.

The stamp lives on numba's per-function cache object (``dispatcher._cache._cache_file``); if a
numba version lays it out differently, the function is compiled without an on-disk cache (never
stale, only slower to start).
"""

from __future__ import annotations

import hashlib
import inspect
import os
import sys
from collections.abc import Callable, Sequence
from types import ModuleType

from numba import njit

__all__ = ["cached_njit", "source_fingerprint", "announce_first_compile"]


def source_fingerprint(modules: Sequence[ModuleType]) -> str:
    """SHA-256 over the source files of ``modules`` (in the given order)."""
    h = hashlib.sha256()
    for mod in modules:
        path = inspect.getsourcefile(mod)
        h.update(str(mod.__name__).encode())
        with open(path, "rb") as f:
            h.update(f.read())
    return h.hexdigest()


def cached_njit(deps: Sequence[ModuleType] = (), **options) -> Callable:
    """``numba.njit(cache=True, **options)`` whose cache also depends on the sources of ``deps``.

    Parameters
    ----------
    deps : sequence of modules
        Modules whose compiled functions the decorated function calls.
    **options
        Further :func:`numba.njit` options.
    """
    fingerprint = source_fingerprint(deps)

    def decorate(fn: Callable) -> Callable:
        disp = njit(cache=True, **options)(fn)
        try:
            cache_file = disp._cache._cache_file
            cache_file._source_stamp = (cache_file._source_stamp, fingerprint)
        except AttributeError:  # pragma: no cover - another numba layout: compile, never reuse
            disp = njit(cache=False, **options)(fn)
        return disp

    return decorate


_ANNOUNCED: set[str] = set()


def announce_first_compile(modules: Sequence[ModuleType], what: str) -> bool:
    """Say once per process, on a terminal's stderr, that ``what`` is about to be compiled because no
    cached machine code of the modules' compiled functions exists yet (the first run on a machine, or
    after an edit); True when it said so."""
    if what in _ANNOUNCED or not sys.stderr.isatty():
        return False
    _ANNOUNCED.add(what)
    for mod in modules:
        for obj in vars(mod).values():
            cache = getattr(obj, "_cache", None)
            index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
            if index is not None and not os.path.exists(index):
                print(f"rrtqx: compiling {what} for this machine (first run only, about 15-25 s; cached afterwards)",
                      file=sys.stderr, flush=True)
                return True
    return False
