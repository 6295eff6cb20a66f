"""What a scenario kind is (:class:`Kind`) and what a built-in scenario is (:class:`Builtin`).

Apart from the table of kinds (:mod:`switchpot.kinds`) so that the kind modules can build their
``KIND`` without importing the table that imports them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

__all__ = ["Builtin", "Kind"]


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
