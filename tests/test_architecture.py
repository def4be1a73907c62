"""The folder tree is the architecture (docs/architecture.md): imports flow one way, in no circle.

Every ``import`` and ``from ... import`` of auvsim's own modules is read from the source (at module
level and inside functions alike) and checked against the order of the layers.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src"
PACKAGE = SRC / "auvsim"

#: The layers in order: a module may import its own layer and the layers before it.
LAYERS = ("core", "actuators", "vehicles", "environment", "guidance", "control", "simulation", "analysis", "io")
#: Beside the layers: they use the layers and not each other, and the layers never use them.
BESIDE = ("interop", "envs", "sweep")
#: The command line, on top: it may use everything.
TOP = "cli"
RANK = {**{name: i for i, name in enumerate(LAYERS)}, **{name: len(LAYERS) for name in BESIDE},
        TOP: len(LAYERS) + 1}
#: Most lines in one module ("one module per concept": issue 10 sets about 500).
MAX_LINES = 520


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str) -> str | None:
    """The auvsim module that ``name`` (a module, or a name inside one) belongs to."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> set[tuple[str, str]]:
    """``(imported module, what)`` for every auvsim import of ``module``."""
    out = set()
    for node in ast.walk(ast.parse(MODULES[module].read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level:
            raise AssertionError(f"{module}: a relative import (auvsim imports by absolute names)")
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("auvsim"):
            for alias in node.names:
                target = _resolve(f"{node.module}.{alias.name}") or _resolve(node.module)
                out.add((target, alias.name))
        elif isinstance(node, ast.Import):
            out |= {(_resolve(a.name), a.name) for a in node.names if a.name.startswith("auvsim")}
    return {(t, what) for t, what in out if t and t != module}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in RANK else None


GRAPH = {m: _imports(m) for m in MODULES}


def test_every_subpackage_is_a_layer_or_beside_them():
    packages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert packages - {"data"} == set(LAYERS) | set(BESIDE) | {TOP}
    top_level_modules = {p.stem for p in PACKAGE.glob("*.py")}
    assert top_level_modules == {"__init__", "__main__"}


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _layer(m)))
def test_imports_flow_one_way(module):
    bad = []
    for target, what in sorted(GRAPH[module]):
        if target == "auvsim":
            if what != "__version__":  # the version is metadata, not a layer
                bad.append(f"the top-level package ({what})")
            continue
        layer = _layer(target)
        if layer is not None and RANK[layer] > RANK[_layer(module)]:
            bad.append(f"{target} (layer {layer})")
        elif layer in BESIDE and _layer(module) in BESIDE and layer != _layer(module):
            bad.append(f"{target} (beside the layers)")
    assert not bad, f"{module} (layer {_layer(module)}) imports {', '.join(bad)}"


def import_circles(graph: dict[str, set[tuple[str, str]]]) -> list[list[str]]:
    """Tarjan's strongly connected components of ``graph`` that hold more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles = []

    def visit(v):  # the graph has ~100 nodes: recursion is fine
        index[v] = low[v] = len(index)
        stack.append(v)
        for w, _ in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return circles


def test_no_import_circle():
    circles = import_circles(GRAPH)
    assert not circles, f"modules that import each other in a circle: {circles}"


def test_a_circle_would_be_found():
    """The check itself, on toy graphs: a circle of three is found, a chain is not."""
    toy = {"a": {("b", "x")}, "b": {("c", "x")}, "c": {("a", "x")}, "d": {("a", "x")}}
    assert import_circles(toy) == [["a", "b", "c"]]
    assert import_circles({"a": {("b", "x")}, "b": set()}) == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_is_longer_than_one_concept(module):
    lines = MODULES[module].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{MODULES[module].relative_to(SRC)} has {lines} lines; split it along its concepts"
