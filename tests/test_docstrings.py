"""Every public function and class of the packages is documented, and documented parameters exist.

Like python-control's docstring test: parse numpydoc sections and compare them with signatures.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest
from numpydoc.docscrape import FunctionDoc

PACKAGES = ("rrtqx", "rrtqx_verify", "proofs_checks")


def public_objects():
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        mods = [pkg] + [importlib.import_module(m.name) for m in pkgutil.walk_packages(pkg.__path__, pkg_name + ".")
                        if not m.name.split(".")[-1].startswith("_")]
        for mod in mods:
            for name in getattr(mod, "__all__", []):
                obj = getattr(mod, name)
                if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == mod.__name__:
                    yield f"{mod.__name__}.{name}", obj


OBJECTS = dict(public_objects())


@pytest.mark.parametrize("name", sorted(OBJECTS))
def test_documented(name):
    obj = OBJECTS[name]
    doc = inspect.getdoc(obj)
    assert doc and len(doc.strip()) > 10, f"{name} has no docstring"
    if inspect.isfunction(obj):
        parsed = FunctionDoc(obj)
        documented = set()
        for p in parsed["Parameters"]:
            documented.update(s.strip() for s in p.name.replace("*", "").split(","))
        if documented:
            params = set(inspect.signature(obj).parameters) - {"self", "cls"}
            assert documented <= params | {"..."}, f"{name}: documents unknown parameters {documented - params}"
            missing = params - documented
            assert not missing, f"{name}: parameters not documented: {sorted(missing)}"
