"""The import graph of toeid and its CLI has no cycles, and every module imports alone.

The graph is built from the source with :mod:`ast`: every ``import`` a module runs, at
its top or inside a function (a deferred import still closes a cycle, only later), but
not those under ``if TYPE_CHECKING:``, which never run. An edge goes to the module
named, and also to ``package.name`` when ``from package import name`` names a
submodule. A package's own ``__init__`` re-exporting its submodules is an edge like any
other; the implicit import of a parent package is not (it is how Python finds a module,
not a dependency).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("toeid", "cli")


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, module: str, is_package: bool) -> set[str]:
    """Internal modules ``module`` imports at run time."""
    found: set[str] = set()
    base = module if is_package else module.rpartition(".")[0]

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base.split(".")
                parent = parent[: len(parent) - (node.level - 1)]
                target = ".".join([*parent, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            found.add(target)
            found.update(f"{target}.{alias.name}" for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {name for name in found if name in MODULES and name != module}


def _graph() -> dict[str, set[str]]:
    return {
        name: _imports(ast.parse(path.read_text()), name, path.name == "__init__.py")
        for name, path in MODULES.items()
    }


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph)))
    for v in sorted(graph):
        if v not in index:
            connect(v)
    return out


def test_the_checker_finds_a_cycle_and_skips_type_checking_imports():
    a = ast.parse("import toeid.errors\ndef f():\n    from toeid.io import paramfile\n")
    assert _imports(a, "toeid.robot.model", False) == {
        "toeid.errors",
        "toeid.io",
        "toeid.io.paramfile",
    }
    hidden = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import toeid.io\n")
    assert _imports(hidden, "toeid.robot.model", False) == set()
    relative = ast.parse("from .common import handle_errors\n")
    assert _imports(relative, "cli.bench_fit", False) == {"cli.common"}
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_there_are_no_import_cycles():
    graph = _graph()
    assert len(graph) > 100 and sum(map(len, graph.values())) > 200  # the graph is real
    assert _cycles(graph) == []


def test_every_module_imports():
    """All modules, imported in one fresh interpreter (the graph test shows the order is free)."""
    code = f"import importlib\nfor m in {sorted(MODULES)!r}:\n    importlib.import_module(m)"
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-2000:]


@pytest.mark.long
def test_every_module_imports_on_its_own():
    """Each module imported first, in a fresh interpreter: none leans on another being loaded."""
    failed = {}
    for module in sorted(MODULES):
        code = f"import importlib; importlib.import_module({module!r})"
        result = subprocess.run(
            [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
        )
        if result.returncode != 0:
            failed[module] = result.stderr[-500:]
    assert failed == {}
