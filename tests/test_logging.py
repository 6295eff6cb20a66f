"""The library logs (logger ``switchpot.*``) and never prints: only the command line writes to
the terminal, so a notebook or a program using switchpot decides what it sees."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FOLDERS = ("models", "codegen", "nmpc", "switchpot")
#: the command line itself, and ``main`` functions that are a module's own command
#: (``python -m switchpot.reproduction``, ``python -m switchpot.scenario_reference``)
COMMAND_LINE = {"switchpot/cli.py", "switchpot/sweep/cli.py", "switchpot/__main__.py"}


def _prints_outside_main(tree: ast.AST) -> list[int]:
    found: list[int] = []

    def visit(node: ast.AST, in_main: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_main or (isinstance(child, ast.FunctionDef) and child.name == "main")
            if (
                isinstance(child, ast.Call)
                and isinstance(child.func, ast.Name)
                and child.func.id == "print"
                and not inner
            ):
                found.append(child.lineno)
            visit(child, inner)

    visit(tree, False)
    return found


def test_no_module_of_the_library_prints():
    offenders = []
    for folder in FOLDERS:
        for path in sorted((REPO / folder).rglob("*.py")):
            relative = path.relative_to(REPO).as_posix()
            if relative in COMMAND_LINE:
                continue
            lines = _prints_outside_main(ast.parse(path.read_text()))
            offenders += [f"{relative}:{line}" for line in lines]
    assert not offenders, f"print() in the library (use logging.getLogger(__name__)): {offenders}"


def test_the_checker_finds_a_print():
    tree = ast.parse("def f():\n    print('x')\n\ndef main():\n    print('ok')\n")
    assert _prints_outside_main(tree) == [2]
