"""What a scenario kind is (:class:`Kind`), what a built-in scenario is (:class:`Builtin`) and
what one key or table of a kind's file is (:class:`Table`, for the reference
``docs/SCENARIO_FILES.md``).

Apart from the table of kinds (:mod:`switchpot.kinds`) so that the kind modules can build their
``KIND`` without importing the table that imports them.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

__all__ = ["Builtin", "Kind", "Table", "numbers", "resolve", "rows_of"]


def numbers(count: int) -> dict[str, Any]:
    """The JSON Schema of a list of ``count`` numbers (a point, a pose)."""
    return {"type": "array", "items": {"type": "number"}, "minItems": count, "maxItems": count}


def rows_of(count: int) -> dict[str, Any]:
    """The JSON Schema of a list of rows of ``count`` numbers (circles, walls)."""
    return {"type": "array", "items": numbers(count)}


def resolve(spec: str) -> Any:
    """The object a ``"module:name"`` string names (imported now: the kind modules name their
    vehicles' dataclasses this way and import them only when asked)."""
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclasses.dataclass(frozen=True)
class Table:
    """One top-level key or table of a kind's scenario file, as the reference lists it.

    Attributes
    ----------
    key : str
        As written in the file: ``"start"``, ``"[map]"``, ``"[[robots]]"``.
    doc : str
        What it holds (reStructuredText inline markup, as the docstrings).
    fills : str
        ``"module:Class"`` of the dataclass whose fields the table takes (any subset, the others
        keep their defaults); empty for a key or table read by hand.
    base : str or callable
        The instance whose values are the defaults: ``"module:NAME"`` or ``() -> instance``;
        empty: the class's own defaults.
    exclude : tuple of str
        Fields of ``fills`` not set in this table (given elsewhere in the file).
    required : bool
        The file must give it.
    schema : mapping
        The JSON Schema of a key or table read by hand (:mod:`switchpot.scenario_schema`; a
        table that :attr:`fills` a dataclass has its schema from the fields); empty: any value.
    """

    key: str
    doc: str
    fills: str = ""
    base: str | Callable[[], Any] = ""
    exclude: tuple[str, ...] = ()
    required: bool = False
    schema: Mapping[str, Any] = dataclasses.field(default_factory=dict, compare=False)

    def dataclass(self) -> type | None:
        """The class of :attr:`fills` (imported now), or ``None``."""
        return resolve(self.fills) if self.fills else None

    def defaults(self) -> Any:
        """The instance whose values are the defaults (``None``: the class's field defaults)."""
        if not self.base:
            return None
        return self.base() if callable(self.base) else resolve(self.base)


@dataclasses.dataclass(frozen=True)
class Builtin:
    """A built-in scenario, run by name (``switchpot run NAME``).

    Attributes
    ----------
    name : str
    description : str
        One line for listings.
    scenario : callable, optional
        ``() -> scenario``: the built-in is a scenario of its kind, run by the kind's runner
        like a file (the maze). ``None`` for a built-in run of its own (``run``).
    run : callable, optional
        ``(out_dir: Path, *, gif: bool, sampled: bool) -> dict``: a run that no scenario file
        expresses (a single bubble, the dissertation's gain studies); returns the summary.
    animates : bool
        Whether ``--gif`` draws something.
    sampled : bool
        Whether ``--sampled`` applies.
    """

    name: str
    description: str
    scenario: Callable[[], Any] | None = None
    run: Callable[..., dict[str, Any]] | None = None
    animates: bool = True
    sampled: bool = False

    def __post_init__(self) -> None:
        if (self.scenario is None) == (self.run is None):
            raise ValueError(f"built-in {self.name!r}: give exactly one of scenario and run")


@dataclasses.dataclass(frozen=True)
class Kind:
    """One scenario kind.

    Attributes
    ----------
    name : str
        The value of a scenario file's ``kind``.
    scenario_type : type
        Its scenario dataclass (with ``kind`` as a class variable equal to ``name``).
    read : callable
        ``(source: str, data: dict, name: str) -> scenario``: the file's TOML table, checked
        key by key (a :class:`~switchpot.errors.ScenarioError` naming the key).
    run : callable
        ``(scenario, out_dir: Path, *, gif: bool, progress: bool, sampled: bool | None) ->
        dict``: plan, simulate, certify, write the outputs; returns the summary (with
        ``files``, and a ``certificate`` with ``holds`` or per-robot certificates).
    builtins : tuple of Builtin
    figure_sets : mapping
        ``name -> (out: Path) -> dict``: the dissertation's figures this kind reproduces, for
        :mod:`switchpot.figures`.
    animates : bool
        Whether its runs draw an animation (``--gif``).
    sampled : bool
        Whether ``--sampled`` applies to its files.
    tables : tuple of Table
        The keys and tables of its files besides ``kind`` and ``name``, in the order of the
        reference ``docs/SCENARIO_FILES.md`` (:mod:`switchpot.scenario_reference`).
    example : str
        A short TOML example of its top-level keys, for the reference.
    """

    name: str
    scenario_type: type
    read: Callable[[str, dict, str], Any]
    run: Callable[..., dict[str, Any]]
    builtins: tuple[Builtin, ...] = ()
    figure_sets: Mapping[str, Callable[[Path], dict[str, Any]]] = dataclasses.field(
        default_factory=dict
    )
    animates: bool = True
    sampled: bool = False
    tables: tuple[Table, ...] = ()
    example: str = ""
