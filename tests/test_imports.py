"""Imports point one way: no module of conevo imports, at any depth and at any place in it
(an import inside a function included, a ``TYPE_CHECKING`` block aside), a module that imports
it back; the registry of methods imports no layer, so that every layer may read it."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "conevo"


def module_name(path):
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path, modules):
    """The conevo modules ``path`` imports anywhere but under ``if TYPE_CHECKING``."""
    tree = ast.parse(path.read_text())
    typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                   and "TYPE_CHECKING" in ast.unparse(node.test) for n in ast.walk(node)}
    found = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("conevo"):
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                found.add(full if full in modules else node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("conevo")}
    return found & modules


def graph():
    paths = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    modules = set(paths)
    return {m: imports_of(p, modules) - {m} for m, p in paths.items()}


def reach(edges, start):
    seen, todo = set(), [start]
    while todo:
        for nxt in edges[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def test_no_module_imports_one_that_imports_it_back():
    edges = graph()
    circles = sorted(m for m in edges if m in reach(edges, m))
    assert not circles, circles


def test_the_registry_imports_no_layer():
    assert reach(graph(), "conevo.registry") <= {"conevo.validation"}
