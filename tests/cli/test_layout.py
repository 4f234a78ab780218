"""The layers of docs/architecture.md, as the imports have them: no import cycle, no
layer importing one above it, no command module importing another.

Every import counts, also one inside a function or under ``TYPE_CHECKING``: each is a
dependency a reader has to follow. ``from package import module`` depends on the
module, not on the package's ``__init__``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: Each layer may import the layers listed after it, never one before it.
LAYERS = [
    ("circlesub.main", "circlesub.__main__", "circlesub.plugins"),
    ("circlesub.commands",),
    ("circlesub.jobs",),
    ("circlesub.config",),
    ("circlesub.figures",),
    ("circlesub.io",),
    ("circlesub.errors", "circlesub.model", "circlesub"),
    ("circlesub.schemes",),
]


def modules() -> dict[str, Path]:
    """Every module of the installed package, by its name, and its file."""
    found = {}
    for folder, package in (("cli", "circlesub"), ("schemes", "circlesub.schemes")):
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            parts = parts[:-1] if parts[-1] == "__init__" else parts
            found[".".join((package, *parts))] = path
    return found


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The package's modules that module ``name`` imports, wherever the import is."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            targets = [
                f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in known else node.module
                for a in node.names
            ]
        else:
            continue
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                out.add(target)
    return out


MODULES = modules()
GRAPH = {name: imports(name, path, MODULES) for name, path in MODULES.items()}


def layer(name: str) -> int:
    """The index in :data:`LAYERS` of the layer module ``name`` belongs to."""
    best, at = -1, 0
    for k, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, at = len(prefix), k
    return at


def test_no_import_cycles() -> None:
    """Strongly connected components of the import graph (Tarjan), none of two or more."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(GRAPH[v]):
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
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert cycles == []


@pytest.mark.parametrize("name", sorted(GRAPH))
def test_a_module_imports_only_its_layer_and_those_below(name: str) -> None:
    above = sorted(dep for dep in GRAPH[name] if layer(dep) < layer(name))
    assert above == []


def test_no_command_module_imports_another() -> None:
    """What commands share lives in circlesub.commands.options."""
    commands = {n for n in GRAPH if n.startswith("circlesub.commands.")}
    shared = {"circlesub.commands.options"}
    offenders = {n: sorted(GRAPH[n] & (commands - shared)) for n in commands - shared}
    assert {n: deps for n, deps in offenders.items() if deps} == {}


def test_the_core_never_imports_the_command_line() -> None:
    core = {n for n in GRAPH if n.startswith("circlesub.schemes")}
    assert {n: sorted(GRAPH[n] - core) for n in core if GRAPH[n] - core} == {}
