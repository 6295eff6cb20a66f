"""Scenario files (TOML) for every scenario kind, and the built-in default maze.

A scenario file says what to run; ``switchpot run FILE.toml`` runs it
(:func:`switchpot.runner.run_scenario`) and writes its figures and ``summary.json``. Its
top-level ``kind`` (default ``"navigation"``) chooses the format; each kind reads its own keys
(:data:`switchpot.kinds.KINDS`, one module per kind). Lengths are in m, angles in rad, times in
s; every number must be finite. Every key is checked: a wrong one raises
:class:`ScenarioError` naming the file, the dotted key (``faults.obstacle.radius``,
``robots[1].start``) and what was expected; an unknown key is reported with the known ones; a
value outside its field's bounds (:func:`switchpot.fields.field`) with the limit and the unit; a
value a dataclass refuses (a rule across its fields) with the file and the table.

Tables that hold the fields of a dataclass take any subset of its fields (the others keep their
defaults), with the field's type (:mod:`switchpot.scenario_fields` reads them from the fields'
annotations, so a field added to one of these classes is accepted at once).

The format, key by key and kind by kind, is ``docs/SCENARIO_FILES.md``: generated from the
kinds' tables and the fields' declarations by :mod:`switchpot.scenario_reference` (``python -m
switchpot.scenario_reference > docs/SCENARIO_FILES.md``), and a test fails while the committed
file is out of date.

Examples of every kind are in ``scenarios/`` (installed as ``switchpot.scenarios``: ``switchpot run
two_rooms``, ``switchpot examples``). :func:`load_scenario_file` reads any kind;
:func:`load_scenario` (what the sweep uses) only navigation scenarios.
"""

from __future__ import annotations

import tomllib
import typing
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from switchpot import kinds
from switchpot import scenario_fields as check
from switchpot.errors import ScenarioError, shown
from switchpot.kinds.experiment import ExperimentScenario
from switchpot.kinds.helicopter import HelicopterScenario
from switchpot.kinds.kinematic import KinematicScenario
from switchpot.kinds.navigation import Scenario, default_scenario
from switchpot.kinds.nmpc import NmpcScenario
from switchpot.kinds.wheeled_pendulum import PendulumScenario

__all__ = [
    "BUILTIN",
    "KINDS",
    "AnyScenario",
    "ExperimentScenario",
    "HelicopterScenario",
    "KinematicScenario",
    "NmpcScenario",
    "PendulumScenario",
    "Scenario",
    "ScenarioError",
    "default_scenario",
    "load_scenario",
    "load_scenario_file",
    "resolve_any_scenario",
    "resolve_scenario",
    "scenario_kind",
]

#: The values of a scenario file's ``kind`` (the table :data:`switchpot.kinds.KINDS`).
KINDS = tuple(kinds.KINDS)

#: Any scenario :func:`load_scenario_file` returns: the scenario type of every kind.
AnyScenario = typing.Union[tuple(kind.scenario_type for kind in kinds.KINDS.values())]  # noqa: UP007

#: The built-in scenarios that are scenarios of their kind (run like a file): name -> factory.
BUILTIN = {
    name: entry.scenario for name, (_, entry) in kinds.builtins().items() if entry.scenario
}


# -- reading files ---------------------------------------------------------------------------------
def _read(path: str | Path) -> tuple[str, dict, str]:
    """The file's text as TOML, and its ``kind``."""
    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the scenario file ({exc}).") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{source}: not a UTF-8 text file, so not TOML ({exc}).") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML ({exc}).") from exc
    kind = data.get("kind", "navigation")
    if kind not in KINDS:
        raise check.fail(
            source, "kind", f"must be one of {', '.join(map(repr, KINDS))}, got {shown(kind)}."
        )
    return source, data, kind


def scenario_kind(path: str | Path) -> str:
    """The ``kind`` of a scenario file (one of :data:`KINDS`), without validating the rest.

    Raises
    ------
    ScenarioError
        Unreadable file, invalid TOML or an unknown ``kind``.
    """
    return _read(path)[2]


def load_scenario_file(path: str | Path) -> AnyScenario:
    """Read and validate a scenario TOML file of any kind.

    Parameters
    ----------
    path : path
        The ``.toml`` file.

    Returns
    -------
    Scenario, KinematicScenario, ExperimentScenario, PendulumScenario, HelicopterScenario or
        NmpcScenario
        By the file's ``kind``.

    Raises
    ------
    ScenarioError
        Unreadable file, invalid TOML, an unknown ``kind``, a missing, unknown or ill-typed
        key, or values out of range (the message names the file and the key or table).
    """
    source, data, kind = _read(path)
    return _read_all(source, data, kind, Path(path).stem)


def _read_all(source: str, data: dict, kind: str, stem: str) -> AnyScenario:
    """The kind's reader; when it refuses the file, its message gains every other problem the
    kind's schema finds (:mod:`switchpot.scenario_schema`), so one round mends the file."""
    try:
        name = check.name(source, "name", data.get("name", stem))
        return kinds.KINDS[kind].read(source, data, name)
    except ScenarioError as first:
        from switchpot.scenario_schema import problems

        said = str(first)
        found = problems(kind, data, source)
        others = [m for key, m in found if f"`{key}`" not in said]
        others += _table_rules(kind, data, source, said, {key for key, _ in found})
        if not others:
            raise
        more = "\n".join(f"  - {m.removeprefix(source + ': ')}" for m in others)
        raise ScenarioError(
            f"{said}\n{source}: {len(others)} more problem{'s' if len(others) > 1 else ''} "
            f"in this file:\n{more}"
        ) from first


def _table_rules(
    kind: str, data: dict, source: str, said: str, flagged: set[str]
) -> list[str]:
    """The rules *across* fields of each table the reader did not reach: every table of the
    kind that fills a dataclass (:attr:`switchpot.kinds.Table.fills`), has no problem of its
    own fields (``flagged``: the schema's keys) and is not the one ``said`` names, built alone
    from its documented defaults; the messages of the ones its class refuses."""
    out: list[str] = []
    for table in kinds.KINDS[kind].tables:
        key = table.key.strip("[]")
        value: Any = data
        for part in key.split("."):
            value = value.get(part) if isinstance(value, dict) else None
        if not table.fills or not isinstance(value, dict) or f"`{key}" in said:
            continue
        if any(k == key or k.startswith(f"{key}.") for k in flagged):
            continue
        own = {k: v for k, v in value.items() if k not in table.exclude}
        try:
            check.table(source, key, own, table.dataclass(), table.defaults())
        except ScenarioError as error:
            if str(error).removeprefix(f"{source}: ") not in said:  # not the reader's own
                out.append(str(error))
        except Exception:  # noqa: BLE001 - a table that needs the rest of the file: the reader's
            continue
    return out


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a navigation scenario TOML file (the unicycle of Ch. 3).

    Parameters
    ----------
    path : path
        The ``.toml`` file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        As :func:`load_scenario_file`, and for a file of another ``kind``.
    """
    source, data, kind = _read(path)
    if kind != "navigation":
        raise check.fail(
            source,
            "kind",
            f"is {shown(kind)}: only navigation scenarios are read here (and swept); run it with "
            "`switchpot run` (switchpot.scenario.load_scenario_file reads every kind).",
        )
    return _read_all(source, data, kind, Path(path).stem)


def _resolve(spec: str | None, load, others: Iterable[str] = ()) -> Any:
    """A built-in scenario, an example file by name (:mod:`switchpot.examples`), or
    ``load(spec)`` for a file; an unknown name lists the built-ins (``others``: those the caller
    runs itself, such as the CLI's other vehicles) and the examples, and suggests the closest."""
    from switchpot import examples

    if spec is None or spec in BUILTIN:
        return BUILTIN[spec or "maze"]()
    if spec.endswith(".toml"):
        return load(spec)
    if spec in examples.names():
        return load(examples.path(spec))
    if Path(spec).exists():
        return load(spec)
    import difflib

    names = [*sorted(BUILTIN), *others]
    close = difflib.get_close_matches(spec, [*names, *examples.names()], n=1)
    raise ScenarioError(
        f"unknown scenario {shown(spec)}"
        + (f" (did you mean {shown(close[0])}?)" if close else "")
        + f": give a built-in name ({', '.join(names)}), an example ("
        + ", ".join(examples.names())
        + ", see `switchpot examples`) or the path of a .toml scenario file."
    )


def resolve_scenario(spec: str | None) -> Scenario:
    """A built-in scenario name (``maze``) or a path to a navigation TOML file; ``None`` is the
    default maze."""
    return _resolve(spec, load_scenario)


def resolve_any_scenario(spec: str | None, *, others: Iterable[str] | None = None) -> AnyScenario:
    """As :func:`resolve_scenario`, but a file may be of any ``kind``; ``others`` are built-in
    names the caller handles itself (listed when ``spec`` is unknown; default the built-ins
    that run on their own, :attr:`switchpot.kinds.Builtin.run`)."""
    if others is None:
        others = [name for name, (_, entry) in kinds.builtins().items() if entry.run]
    return _resolve(spec, load_scenario_file, others)
