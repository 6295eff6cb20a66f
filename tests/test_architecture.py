"""The import structure: no module imports itself back through others (module-level or lazy
imports alike), ``switchpot.nmpc`` never imports the core of ``switchpot``, and the ground floor
(the errors and the field constraints) imports nothing of the project above it."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FOLDERS: dict[str, str] = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"][
    "setuptools"
]["package-dir"]


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package folders."""
    out = {}
    for package, folder in FOLDERS.items():
        for path in (REPO / folder).rglob("*.py"):
            parts = list(path.relative_to(REPO / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package, *parts])] = path
    return out


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules ``path`` imports anywhere in it (a lazy import counts as well)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name in modules}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in modules:
            for alias in node.names:
                submodule = f"{node.module}.{alias.name}"
                found.add(submodule if submodule in modules else node.module)
    return found


#: The ground floor: modules below ``models`` that every layer may import, and the only project
#: modules each of them imports (the errors and the interrupt policy nothing, the field
#: constraints only the errors, the outputs the errors and the interrupt policy).
GROUND_FLOOR: dict[str, set[str]] = {
    "switchpot.errors": set(),
    "switchpot.fields": {"switchpot.errors"},
    "switchpot.interrupts": set(),
    # atomic writes and the figure format (--format): nmpc saves its figures through it too
    "switchpot.outputs": {"switchpot.interrupts", "switchpot.errors"},
    # the units of the trajectory columns and of the summaries' keys (nmpc labels its summaries)
    "switchpot.results": {"switchpot.outputs"},
    "switchpot.summary": {"switchpot.errors", "switchpot.fields", "switchpot.outputs"},
}

def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(path, modules) - {name} for name, path in modules.items()}


def test_no_import_cycle():
    graph = _graph()
    assert len(graph) > 50 and "switchpot.nmpc.transcription" in graph
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for target in sorted(graph[node]):
            if state.get(target) == 1:
                cycles.append(stack[stack.index(target) :] + [target])
            elif target not in state:
                visit(target, [*stack, target])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    # the package faces (__init__) re-export their modules: an edge back to a face is no cycle
    cycles = [c for c in cycles if not any(m in FOLDERS for m in c[1:-1])]
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_nmpc_imports_only_models_codegen_and_itself():
    graph = _graph()
    allowed = ("switchpot.models", "switchpot.codegen", "switchpot.nmpc", *GROUND_FLOOR)
    wrong = {
        (name, target)
        for name, targets in graph.items()
        if name.startswith("switchpot.nmpc")
        for target in targets
        if not target.startswith(allowed)
    }
    assert not wrong


def test_the_ground_floor_imports_nothing_of_the_project():
    graph = _graph()
    assert {name: graph[name] for name in GROUND_FLOOR} == GROUND_FLOOR


def test_the_old_errors_modules_are_gone():
    modules = _modules()
    assert "switchpot.models.errors" not in modules and "switchpot.nmpc.errors" not in modules
