"""The layers, as the README's layout table states them, checked on the source itself.

Every import of every product module is read with ``ast`` (relative imports resolved), so a
forbidden dependency fails here however it is spelled, including imports inside functions.
The sizes keep the rooms small: no module over ``MODULE_LINES`` lines, no function over
``FUNCTION_LINES`` lines (docstrings not counted) except the certified root-search loop of the
compiled kernel.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("advisor", "link", "sim", "pairadvisor")
MODULE_LINES = 400
FUNCTION_LINES = 60
#: The one function allowed to be long: the certified first-closest-approach loop (numba).
LONG_FUNCTIONS = {"advisor.synthesis.closest_approach.first_cpa"}

#: package prefix → prefixes it must never import (first match wins, most specific first).
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "advisor.synthesis": (
        "advisor.physical",
        "advisor.formats",
        "link",
        "sim",
        "pairadvisor",
        "pymavlink",
        "rerun",
    ),
    "advisor.physical": ("advisor.formats", "link", "sim", "pairadvisor", "pymavlink", "rerun"),
    "advisor": ("link", "sim", "pairadvisor", "pymavlink", "rerun"),
    "link": ("sim", "pairadvisor", "rerun"),
    "sim": ("pairadvisor", "rerun", "pymavlink"),
    "pairadvisor": ("pymavlink",),
}
#: Only the recorder (and the modules it is made of) talks to rerun.
RERUN_ALLOWED = ("pairadvisor.recorder",)


def _modules() -> list[tuple[str, Path]]:
    out = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts.pop()
            out.append((".".join(parts), path))
    return out


def _imports(name: str, path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    return found


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


MODULES = _modules()


@pytest.mark.parametrize(("name", "path"), MODULES, ids=[m for m, _ in MODULES])
def test_no_module_imports_across_its_layer(name, path):
    rule = next(p for p in sorted(FORBIDDEN, key=len, reverse=True) if _under(name, p))
    bad = sorted(
        i for i in _imports(name, path) for f in FORBIDDEN[rule] if _under(i, f) and i != name
    )
    assert not bad, f"{name} imports {bad}: the layer {rule} must not use {FORBIDDEN[rule]}"


@pytest.mark.parametrize(("name", "path"), MODULES, ids=[m for m, _ in MODULES])
def test_only_the_recorder_uses_rerun(name, path):
    if any(_under(name, a) for a in RERUN_ALLOWED):
        return
    assert not [i for i in _imports(name, path) if _under(i, "rerun")]


def test_the_checker_sees_a_forbidden_import(tmp_path):
    """Negative control: the import reader resolves relative imports and catches a violation."""
    p = tmp_path / "x.py"
    p.write_text("def f():\n    from ..physical import advisory\n    import rerun\n")
    found = _imports("advisor.synthesis.x", p)
    assert "advisor.physical" in found and "rerun" in found


def _docstring_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of the function's docstring (documentation is not what makes a function long)."""
    first = node.body[0]
    doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
    if doc and isinstance(first.value.value, str):
        return first.end_lineno - first.lineno + 1
    return 0


@pytest.mark.parametrize(("name", "path"), MODULES, ids=[m for m, _ in MODULES])
def test_rooms_are_small(name, path):
    text = path.read_text(encoding="utf-8")
    lines = text.count("\n")
    assert lines <= MODULE_LINES, f"{name} has {lines} lines (limit {MODULE_LINES})"
    long = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1 - _docstring_lines(node)
            if n > FUNCTION_LINES and f"{name}.{node.name}" not in LONG_FUNCTIONS:
                long.append(f"{node.name} ({n} lines)")
    assert not long, f"{name}: functions over {FUNCTION_LINES} lines: {', '.join(long)}"
