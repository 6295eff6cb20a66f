"""Scenario kinds as plug-ins: one module per kind, one table that every reader of kinds uses.

A *kind* is what a scenario file's ``kind`` names: a vehicle together with the way it is run
(``navigation``: the unicycle's switched potentials of Ch. 3; ``kinematic``; ``experiment``:
the Sec. 3.6 loop; ``wheeled_pendulum``; ``helicopter``; ``nmpc``: one sinc-collocation plan of
Ch. 6). Each kind is a module of this package that defines ``KIND``, a :class:`Kind`: its
scenario dataclass, the reader of its TOML file, its runner, its built-in scenarios and its
figure sets. :data:`KINDS` lists them, in the order the command line shows them; the TOML reader
(:mod:`switchpot.scenario`), the runner (:func:`switchpot.runner.run_scenario`), the command
line, :mod:`switchpot.figures` and :mod:`switchpot.sweep` all read it, so a new kind is one
module and one line in :data:`_MODULES` (``docs/ADDING_A_VEHICLE.md``).

The kind modules import their vehicles lazily, inside the functions that run them: reading this
table costs no CasADi or sympy import beyond what a scenario dataclass needs.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from switchpot.kinds.kind import Builtin, Kind

__all__ = ["Builtin", "Kind", "KINDS", "builtin", "builtins", "kind_of", "run"]


#: The kind modules of this package, in the order the command line lists them.
_MODULES = ("navigation", "kinematic", "experiment", "wheeled_pendulum", "helicopter", "nmpc")

#: name -> :class:`Kind`.
KINDS: dict[str, Kind] = {
    kind.name: kind
    for kind in (importlib.import_module(f"{__name__}.{m}").KIND for m in _MODULES)
}


def builtins() -> dict[str, tuple[Kind, Builtin]]:
    """Every built-in scenario: name -> (its kind, the :class:`Builtin`)."""
    return {b.name: (kind, b) for kind in KINDS.values() for b in kind.builtins}


def builtin(name: str) -> tuple[Kind, Builtin] | None:
    """The kind and :class:`Builtin` of the built-in scenario ``name``, or ``None``."""
    return builtins().get(name)


def kind_of(scenario: Any) -> Kind:
    """The :class:`Kind` of a scenario object (by its ``kind`` class variable).

    Raises
    ------
    TypeError
        Not a scenario of a registered kind.
    """
    kind = KINDS.get(getattr(scenario, "kind", None))  # type: ignore[arg-type]
    if kind is None or not isinstance(scenario, kind.scenario_type):
        from switchpot.errors import shown

        raise TypeError(f"not a scenario: {shown(scenario)}")
    return kind


def run(
    scenario: Any,
    out_dir: str | Path,
    *,
    gif: bool = False,
    progress: bool = False,
    sampled: bool | None = None,
) -> dict[str, Any]:
    """Run a scenario of any kind with its kind's runner (see :class:`Kind`)."""
    return kind_of(scenario).run(
        scenario, Path(out_dir), gif=gif, progress=progress, sampled=sampled
    )
