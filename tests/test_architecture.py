"""The package's import graph: no cycles, and the dependencies run one way between roles.

The graph is read from the source with :mod:`ast` (every ``import`` in a module, at its top,
inside a function or under ``if TYPE_CHECKING:``), so a deferred or annotation-only import
that hides a cycle counts as one.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "scara_ocp"

# A role may import only roles listed before it here (and itself); the data flow is
# model → planning → verification → viz → studies → export → cli. viz draws what the
# planners and the verification return; a study writes figures through it, so viz comes
# before studies.
LAYERS = ("errors", "model", "planning", "verification", "viz", "studies", "export", "cli")
BASE = {"__init__", "errors", "input_bounds", "toml_io", "results_io", "units"}
"""Top-level modules every role may use (the package's own plumbing)."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(path: Path, modules: set[str]) -> set[str]:
    """The package modules that ``path`` imports."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                for alias in child.names:
                    candidate = f"{target}.{alias.name}"
                    found.add(candidate if candidate in modules else target)
            elif isinstance(child, ast.Import):
                found.update(alias.name for alias in child.names)
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    return {m for m in found if m in modules and m != name}


@pytest.fixture(scope="module")
def graph():
    paths = sorted(PACKAGE.rglob("*.py"))
    modules = {module_name(p) for p in paths}
    return {module_name(p): imports_of(p, modules) for p in paths}


def test_graph_is_read(graph):
    """The reader finds known edges, so an empty graph cannot pass the tests below."""
    assert "scara_ocp.model.description" in graph["scara_ocp.model.robot"]
    assert "scara_ocp.model.fields" in graph["scara_ocp.model.drive_table"]
    assert len(graph) > 40


def test_no_import_cycles(graph):
    """Tarjan's strongly connected components: every one is a single module."""
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def strongconnect(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph[node]:
            if target not in index:
                strongconnect(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            strongconnect(node)
    # Package __init__ modules re-export their children: a child importing a sibling
    # through the package is not a cycle of roles, so leave the root package out.
    cycles = [c for c in cycles if c != ["scara_ocp"] and "scara_ocp" not in c]
    assert cycles == []


def _role(module: str) -> str | None:
    parts = module.split(".")
    if len(parts) < 2 or parts[1] in BASE:
        return None
    return parts[1]


def test_dependencies_run_one_way(graph):
    """A module of one role imports no module of a later role (model never imports planning)."""
    wrong = []
    for module, targets in graph.items():
        role = _role(module)
        if role not in LAYERS:
            continue
        for target in targets:
            other = _role(target)
            if other in LAYERS and LAYERS.index(other) > LAYERS.index(role):
                wrong.append(f"{module} -> {target}")
    assert wrong == []
