"""The import graph of toeid and its CLI has no cycles, its packages are layered, and
every module imports alone.

The graph is built from the source with :mod:`ast`: every ``import`` a module names, at
its top, inside a function (a deferred import still closes a cycle, only later) or under
``if TYPE_CHECKING:`` (a type-level dependency is a dependency for whoever reads or
moves the code). An edge goes to the module named, to ``package.name`` when ``from
package import name`` names a submodule, and to every parent package the import runs:
importing ``toeid.sweep.run`` from outside ``toeid.sweep`` runs
``toeid/sweep/__init__.py`` and whatever it imports. A package's own ``__init__``
re-exporting its submodules is an edge like any other; a module's own parent packages
are not (they are being imported already when it runs).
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

#: The packages from the bottom up: a package imports only from the layers below its own.
#: errors and io are what everything stands on; the parameter files; the robot and the two
#: identifications (bench logs, toe vibration) that read them; the gait and the video
#: tracker; the prediction; what runs many predictions or writes a simulator model; the
#: simulation of such a model; the CLI. ``toeid`` is the root package (its version).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("toeid", "toeid.errors", "toeid.lazy"),
    ("toeid.io", "toeid.background", "toeid.figure", "toeid.parallel"),
    ("toeid.params",),
    ("toeid.robot", "toeid.bench", "toeid.vibration"),
    ("toeid.gait", "toeid.video"),
    ("toeid.dynamics",),
    ("toeid.sweep", "toeid.export"),
    ("toeid.simulate",),
    ("cli",),
)


def _parents(name: str) -> list[str]:
    """``a.b.c`` → ``["a", "a.b"]``."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def _imports(tree: ast.AST, module: str, is_package: bool) -> set[str]:
    """Internal modules ``module`` imports, at run time or for its types."""
    found: set[str] = set()
    base = module if is_package else module.rpartition(".")[0]
    own = {*_parents(module), module}

    def visit(node: ast.AST) -> None:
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
    found.update(parent for name in list(found) for parent in _parents(name))
    return {name for name in found if name in MODULES and name not in own}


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


def _package(module: str) -> str:
    """The top-level package a module belongs to: ``toeid.sweep.run`` → ``toeid.sweep``."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "toeid" else parts[0]


def _upward(graph: dict[str, set[str]], layers: tuple[tuple[str, ...], ...]) -> list[str]:
    """Imports from a package into one on its own layer or above, as ``a -> b``."""
    rank = {package: i for i, layer in enumerate(layers) for package in layer}
    out = []
    for module, targets in sorted(graph.items()):
        for target in sorted(targets):
            a, b = _package(module), _package(target)
            if a != b and rank[b] >= rank[a]:
                out.append(f"{module} -> {target}")
    return out


def test_the_checker_finds_a_cycle_and_counts_type_checking_and_parent_imports():
    a = ast.parse("import toeid.errors\ndef f():\n    from toeid.io import paramfile\n")
    assert _imports(a, "toeid.robot.model", False) == {
        "toeid.errors",
        "toeid.io",
        "toeid.io.paramfile",
    }
    hidden = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import toeid.io\n")
    assert _imports(hidden, "toeid.robot.model", False) == {"toeid.io"}
    # toeid.sweep.run runs toeid/sweep/__init__.py from outside, not from inside the package
    deep = ast.parse("from toeid.sweep.run import SweepRun\n")
    assert _imports(deep, "toeid.dynamics.run", False) == {"toeid.sweep", "toeid.sweep.run"}
    assert _imports(deep, "toeid.sweep.outputs", False) == {"toeid.sweep.run"}
    relative = ast.parse("from .common import handle_errors\n")
    assert _imports(relative, "cli.bench_fit", False) == {"cli.common"}
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_there_are_no_import_cycles():
    graph = _graph()
    assert len(graph) > 100 and sum(map(len, graph.values())) > 200  # the graph is real
    assert _cycles(graph) == []


def test_the_layer_checker_finds_an_import_upward_or_sideways():
    layers = (("toeid.a",), ("toeid.b", "toeid.c"))
    graph = {
        "toeid.a.x": {"toeid.a.y"},
        "toeid.a.y": set(),
        "toeid.b.x": {"toeid.a.x"},
        "toeid.c.x": set(),
    }
    assert _upward(graph, layers) == []
    graph["toeid.a.y"] = {"toeid.b.x"}
    graph["toeid.c.x"] = {"toeid.b.x"}
    assert _upward(graph, layers) == ["toeid.a.y -> toeid.b.x", "toeid.c.x -> toeid.b.x"]


def test_every_package_imports_only_from_the_layers_below():
    graph = _graph()
    placed = {package for layer in LAYERS for package in layer}
    assert {_package(m) for m in graph} - placed == set(), "place the new package in LAYERS"
    assert _upward(graph, LAYERS) == []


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
