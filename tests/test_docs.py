"""Every public module, class, function and method is documented, and every parameter of a
public function is named in its docstring (python-control keeps such a meta-test).

Public: defined in a product module (not imported into it), its name and its module's name
without a leading underscore. Dataclass- and enum-generated members are not the author's and
are skipped; properties count.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("advisor", "link", "sim", "pairadvisor")
SKIP_MODULES = {"sim.__main__", "pairadvisor.__main__"}
#: Parameters that need no words: the instance, the class, and catch-alls.
SELF = {"self", "cls", "args", "kwargs"}


def _module_names() -> list[str]:
    names = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            name = ".".join(parts)
            if name not in SKIP_MODULES and not any(p.startswith("_") for p in parts[1:]):
                names.append(name)
    return names


def _own(obj, module) -> bool:
    return getattr(obj, "__module__", None) == module.__name__


def _members(module):
    """(qualified name, object, is_callable_with_parameters) of the public API of ``module``."""
    for name, obj in vars(module).items():
        if name.startswith("_") or not _own(obj, module):
            continue
        if inspect.isfunction(obj) or hasattr(obj, "py_func"):  # numba dispatchers too
            yield f"{module.__name__}.{name}", getattr(obj, "py_func", obj)
        elif inspect.isclass(obj):
            yield f"{module.__name__}.{name}", obj
            yield from _methods(module, obj)


def _methods(module, cls):
    generated = set()
    if dataclasses.is_dataclass(cls):
        generated |= {"__init__", "__repr__", "__eq__", "__hash__"}
    for name, attr in vars(cls).items():
        if name.startswith("_") or name in generated:
            continue
        if issubclass(cls, enum.Enum) and not callable(attr) and not isinstance(attr, property):
            continue  # enum members
        qual = f"{module.__name__}.{cls.__name__}.{name}"
        if isinstance(attr, property):
            yield qual, attr.fget
        elif isinstance(attr, staticmethod | classmethod):
            yield qual, attr.__func__
        elif inspect.isfunction(attr):
            yield qual, attr


def _undocumented_parameters(func) -> list[str]:
    try:
        params = inspect.signature(func).parameters
    except (TypeError, ValueError):
        return []
    doc = inspect.getdoc(func) or ""
    return [
        p
        for p in params
        if p not in SELF and not re.search(rf"(?<![A-Za-z0-9_]){re.escape(p)}(?![A-Za-z0-9_])", doc)
    ]


MODULES = _module_names()


@pytest.mark.parametrize("name", MODULES)
def test_public_names_are_documented(name):
    module = importlib.import_module(name)
    assert (module.__doc__ or "").strip(), f"module {name} has no docstring"
    missing, unnamed = [], []
    for qual, obj in _members(module):
        if not (inspect.getdoc(obj) or "").strip():
            missing.append(qual)
        elif inspect.isfunction(obj):
            params = _undocumented_parameters(obj)
            if params:
                unnamed.append(f"{qual}({', '.join(params)})")
    assert not missing, "undocumented: " + ", ".join(missing)
    assert not unnamed, "parameters not named in the docstring: " + "; ".join(unnamed)


def test_the_meta_test_catches_a_gap():
    """Negative control: an undocumented parameter is found."""

    def f(x_m: float, speed_mps: float) -> float:
        """Twice ``x_m``."""
        return 2 * x_m + 0 * speed_mps

    assert _undocumented_parameters(f) == ["speed_mps"]
