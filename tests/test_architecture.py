"""The package's layers import only downward, without cycles and without private names.

The import graph is read from the source (every ``import`` statement, those inside functions
included: a lazy import is still a dependency), so the test needs no import side effects.
The layers, bottom to top, are those of docs/architecture.md.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "gyricstab"

#: Layer of each top-level name inside the package, bottom (0) to top.
LAYERS = {"errors": 0, "core": 1, "model": 2, "theory": 3, "analysis": 4,
          "cli": 5, "bench": 5, "presets": 5, "__main__": 5, "__init__": 5}

#: What the numerical core may import from outside the standard library.
CORE_THIRD_PARTY = {"numpy", "scipy"}


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:  # gyricstab itself: its __init__ re-exports the public names
        return LAYERS["__init__"]
    return LAYERS[parts[1]]


def resolve(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:`` (annotations only, not run)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            skip.update(id(n) for n in ast.walk(node))
    return skip


def read_imports():
    """(module, imported module, imported name or None, line) for every import that runs."""
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        modules[module_name(path)] = path
    edges = []
    for mod, path in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        is_package = path.name == "__init__.py"
        skip = type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Import):
                for alias in node.names:
                    edges.append((mod, alias.name, None, node.lineno))
            elif isinstance(node, ast.ImportFrom):
                target = resolve(node, mod, is_package)
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    if sub in modules:  # `from . import errors`: a module, not a name
                        edges.append((mod, sub, None, node.lineno))
                    else:
                        edges.append((mod, target, alias.name, node.lineno))
    return modules, edges


MODULES, EDGES = read_imports()
INTERNAL = [(a, b, name, line) for a, b, name, line in EDGES if b.split(".")[0] == "gyricstab"]


def test_the_graph_was_read():
    # a walker that finds nothing would pass every test below
    assert "gyricstab.core.dynamics" in MODULES and "gyricstab.theory.gyric" in MODULES
    assert any(b == "gyricstab.core.dynamics" for _, b, _, _ in INTERNAL)


def test_every_module_has_a_layer():
    for mod in MODULES:
        layer(mod)  # KeyError names a module outside the documented layers


def test_imports_go_only_downward():
    upward = [f"{a}:{line} imports {b} (layer {layer(a)} -> {layer(b)})"
              for a, b, _, line in INTERNAL
              if b != "gyricstab" and layer(b) > layer(a)]
    assert not upward, "\n".join(upward)


def test_no_module_imports_the_package_namespace():
    # `from gyricstab import x` or `import gyricstab` inside the package hides a dependency on
    # everything __init__ loads (doctests may, code may not)
    offenders = [f"{a}:{line}" for a, b, _, line in INTERNAL
                 if b == "gyricstab" and a != "gyricstab" and layer(a) < LAYERS["cli"]]
    assert not offenders, offenders


def test_no_import_cycles():
    graph = {m: set() for m in MODULES}
    for a, b, _, _ in INTERNAL:
        # an import of a package means its __init__; count the edge to the module itself
        if b in MODULES and b != a:
            graph[a].add(b)
    # the package __init__ imports everything below it by design; a cycle through it
    # would still be a cycle among the other modules, so leave it out
    graph.pop("gyricstab", None)
    for deps in graph.values():
        deps.discard("gyricstab")
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                cycles.append([*stack[stack.index(n):], n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_no_private_name_crosses_a_module():
    crossing = [f"{a}:{line} imports {name} from {b}" for a, b, name, line in INTERNAL
                if name is not None and name.startswith("_") and name != "__version__"
                and b != a]
    assert not crossing, "\n".join(crossing)


def test_no_private_attribute_of_another_module():
    """``module._name`` or ``Class._name`` on a name imported from another gyricstab module is a
    private name crossing too."""
    found = []
    for mod, path in MODULES.items():
        tree = ast.parse(path.read_text())
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = resolve(node, mod, path.name == "__init__.py")
                if target.split(".")[0] != "gyricstab" or target == mod:
                    continue
                for alias in node.names:  # a module, a class or a function of another module
                    aliases[alias.asname or alias.name] = f"{target}.{alias.name}"
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith("gyricstab"):
                        aliases[alias.asname or alias.name.split(".")[0]] = alias.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                found.append(f"{mod}:{node.lineno} uses {node.value.id}.{node.attr}")
    assert not found, "\n".join(found)


@pytest.mark.parametrize("mod", sorted(m for m in MODULES if layer(m) == LAYERS["core"]))
def test_core_uses_numpy_and_scipy_only(mod):
    import sys

    stdlib = set(sys.stdlib_module_names)
    outside = {b.split(".")[0] for a, b, _, _ in EDGES if a == mod} - stdlib - {"gyricstab"}
    assert outside <= CORE_THIRD_PARTY, f"{mod} imports {sorted(outside - CORE_THIRD_PARTY)}"


def test_walker_catches_an_upward_import(tmp_path):
    """The rules above applied to a planted violation: they must fire."""
    fake = ast.parse("from ..analysis.sweep import sweep\n")
    node = fake.body[0]
    target = resolve(node, "gyricstab.core.dynamics", is_package=False)
    assert target == "gyricstab.analysis.sweep"
    assert layer(target) > layer("gyricstab.core.dynamics")
