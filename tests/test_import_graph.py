"""The import graph of axionml: arrows one way only (no cycle), and the library below the entry points.

Every ``import`` in ``src/axionml`` counts, at module level or inside a function (a deferred import
is still an arrow).  Read with :mod:`ast`, nothing is imported.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
#: The entry points: composing configs, guarding commands, parsing command lines.
ENTRY = ("axionml.cli", "axionml.config", "axionml.guard", "axionml.commands")


def _modules() -> dict[str, Path]:
    out = {}
    for path in (SRC / "axionml").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imported(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The axionml modules that module ``name`` imports (relative imports resolved)."""
    targets = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            candidates = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                package = package[: len(package) - (node.level - 1)]
                base = ".".join([*package, *([node.module] if node.module else [])])
            candidates = [base, *(f"{base}.{alias.name}" for alias in node.names)]
        else:
            continue
        for candidate in candidates:
            while candidate and candidate not in modules and "." in candidate:
                candidate = candidate.rsplit(".", 1)[0]
            if candidate in modules and candidate != name:
                targets.add(candidate)
    return targets


def _graph(level: int | None) -> dict[str, set[str]]:
    """Arrows between modules (``level=None``) or between their first ``level`` name parts."""
    modules = _modules()

    def key(module: str) -> str:
        return module if level is None else ".".join(module.split(".")[:level])

    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in modules.items():
        for target in _imported(name, path, modules):
            if key(target) != key(name) and key(target) != "axionml":
                graph[key(name)].add(key(target))
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_reader_sees_known_arrows_and_finds_cycles():
    graph = _graph(level=2)
    assert "axionml.training" in graph["axionml.commands"]
    assert "axionml.building" in graph["axionml.data"]
    assert "axionml.models" in graph["axionml.training"]   # deferred and top-level imports alike
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}}) is None


@pytest.mark.parametrize("level", [None, 2], ids=["modules", "packages"])
def test_import_graph_has_no_cycle(level):
    cycle = _cycle(_graph(level))
    assert cycle is None, " -> ".join(cycle)


def test_the_library_never_imports_the_entry_points():
    graph = _graph(level=None)
    wrong = sorted(f"{name} -> {target}" for name, targets in graph.items() if not name.startswith(ENTRY)
                   for target in targets if target.startswith(ENTRY))
    assert wrong == []
