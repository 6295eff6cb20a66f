"""JSON Schemas of the scenario files, and every mistake of a file found at once.

:func:`schema` writes the JSON Schema (draft 2020-12) of one kind's file from the same sources
as the reference ``docs/SCENARIO_FILES.md``: the kind's tables (:class:`~switchpot.kinds.kind.
Table`, with :attr:`~switchpot.kinds.kind.Table.schema` for a key read by hand) and the
dataclass fields they fill, each field's type from its annotation and its bounds, unit and
meaning from its :func:`switchpot.fields.field` declaration. ``switchpot schema KIND`` prints
it, for an editor's completion and validation of TOML files (Even Better TOML / taplo read a
``#:schema`` comment or a schema association).

:func:`problems` checks a file's table against that schema and returns every problem, each
with the file and the dotted key. The reader (:func:`switchpot.scenario.load_scenario_file`)
stays the authority: it checks what a schema cannot say (finite numbers, rules across fields,
non-degenerate walls) and stops at its first problem; it then adds the schema's other
problems to its message, so a file with several mistakes is mended in one round.

Apart from :mod:`switchpot.scenario` because it imports every kind's dataclasses (reading a
valid file imports none of them).
"""

from __future__ import annotations

import collections.abc
import copy
import dataclasses
import math
import re
import types
import typing
from typing import Any, Literal, Union

from switchpot import kinds
from switchpot.errors import shown
from switchpot.fields import Constraint, constraint_of
from switchpot.kinds.kind import Table

__all__ = ["problems", "schema"]

#: The JSON Schema dialect of :func:`schema`.
DIALECT = "https://json-schema.org/draft/2020-12/schema"


def _optional(hint: Any) -> Any:
    """``X`` of ``X | None`` (TOML has no null), else ``hint``."""
    if typing.get_origin(hint) in (Union, types.UnionType):
        rest = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(rest) == 1:
            return rest[0]
    return hint


def _of_type(hint: Any) -> dict[str, Any]:
    """The schema of a value of annotation ``hint``, as :func:`switchpot.scenario_fields.convert`
    reads it."""
    hint = _optional(hint)
    origin = typing.get_origin(hint)
    if hint is bool:
        return {"type": "boolean"}
    if hint is int:
        return {"type": "integer"}
    if hint is float:
        return {"type": "number"}
    if hint is str:
        return {"type": "string"}
    if origin is Literal:
        return {"enum": list(typing.get_args(hint))}
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _of_type(args[0])}
        return {
            "type": "array",
            "prefixItems": [_of_type(a) for a in args],
            "minItems": len(args),
            "maxItems": len(args),
        }
    if origin in (dict, collections.abc.Mapping):
        args = typing.get_args(hint)
        return {"type": "object", "additionalProperties": _of_type(args[1]) if args else {}}
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return _of_dataclass(hint)
    return {}


def _bounds(constraint: Constraint) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, keyword in (
        ("gt", "exclusiveMinimum"),
        ("ge", "minimum"),
        ("lt", "exclusiveMaximum"),
        ("le", "maximum"),
    ):
        value = getattr(constraint, name)
        if value is not None and math.isfinite(value):
            out[keyword] = value
    return out


def _of_field(f: dataclasses.Field, hint: Any) -> dict[str, Any]:
    constraint = constraint_of(f)
    if constraint is None or not constraint.checked:
        out = _of_type(hint)
    elif constraint.kind is not None and dataclasses.is_dataclass(constraint.kind):
        out = _of_dataclass(constraint.kind)
    elif constraint.choices is not None:
        out = {"enum": list(constraint.choices)}
    elif constraint.flag:
        out = {"type": "boolean"}
    else:
        out = _of_type(hint)
        if out.get("type") in ("number", "integer"):
            if constraint.integer:
                out["type"] = "integer"
            out.update(_bounds(constraint))
            out["x-requirement"] = constraint.requirement().removesuffix(" (or none)")
    if constraint is not None:
        unit = f" [{constraint.unit}]" if constraint.unit else ""
        if constraint.doc or unit:
            out["description"] = (constraint.doc + unit).strip()
        if constraint.unit:
            out["x-unit"] = constraint.unit
    default = f.default
    if default is not dataclasses.MISSING and _plain(default):
        out["default"] = list(default) if isinstance(default, tuple) else default
    return out


def _plain(value: Any) -> bool:
    """A default JSON can hold as it is (a finite number, a string, a flag, a list of them)."""
    if isinstance(value, bool | str | int):
        return True
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, tuple):
        return all(_plain(v) for v in value)
    return False


def _of_dataclass(cls: type, exclude: tuple[str, ...] = ()) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    properties = {
        f.name: _of_field(f, hints[f.name])
        for f in dataclasses.fields(cls)
        if f.init and f.name not in exclude
    }
    return {
        "type": "object",
        "title": cls.__name__,
        "properties": properties,
        "additionalProperties": False,
    }


def _plain_text(text: str) -> str:
    """reStructuredText inline markup (as in the docstrings) as plain text."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text)
    return " ".join(text.replace("``", "").split())


def _of_table(table: Table) -> dict[str, Any]:
    cls = table.dataclass()
    if cls is not None:
        out = _of_dataclass(cls, table.exclude)
    else:
        # a deep copy: the nested tables of a key ([map.terrain] under [map]) are written into
        # this fragment's properties, which must not be the Table's own (a second call saw them)
        out = copy.deepcopy(dict(table.schema)) if table.schema else {}
    out["description"] = _plain_text(table.doc)
    return out


def _merge(first: dict[str, Any], second: dict[str, Any]) -> dict[str, Any]:
    """Two tables of one key (``[vehicle]`` and its navigation keys): either's keys, others
    allowed (another model takes its own parameters)."""
    return {
        "type": "object",
        "properties": {**first.get("properties", {}), **second.get("properties", {})},
        "additionalProperties": True,
        "description": first.get("description", ""),
    }


def schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of a ``kind = KIND`` scenario file.

    Parameters
    ----------
    kind : str
        One of :data:`switchpot.kinds.KINDS`.

    Returns
    -------
    dict
        A draft 2020-12 JSON Schema (plain JSON types); numbers carry their bounds, their unit
        (``x-unit``, also in the ``description``) and their default.

    Raises
    ------
    KeyError
        An unknown kind.
    """
    entry = kinds.KINDS[kind]
    properties: dict[str, Any] = {
        "kind": {
            "const": kind,
            "description": "The format of the rest of the file.",
            **({"default": kind} if kind == "navigation" else {}),
        },
        "name": {
            "type": "string",
            "pattern": r"^(?!\.{1,2}$)[^/\\]*\S[^/\\]*$",
            "description": "The scenario's name, also its default output folder (out/NAME); "
            "default the file's stem.",
        },
    }
    required = [] if kind == "navigation" else ["kind"]
    for table in entry.tables:
        path = table.key.split(" ")[0].strip("[]").split(".")
        many = table.key.startswith("[[")
        fragment = _of_table(table)
        if many:
            fragment = {"type": "array", "minItems": 1, "items": fragment}
        where = properties
        for part in path[:-1]:
            where = where[part].setdefault("properties", {})
        name = path[-1]
        where[name] = _merge(where[name], fragment) if name in where else fragment
        if table.required and len(path) == 1 and name not in required:
            required.append(name)
    return {
        "$schema": DIALECT,
        "title": f'switchpot scenario file, kind = "{kind}"',
        "description": "Lengths in m, angles in rad, times in s; every number finite. "
        "See docs/SCENARIO_FILES.md.",
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": False,
    }


def _dotted(path: collections.abc.Iterable[Any]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def problems(kind: str, data: dict[str, Any], source: str) -> list[tuple[str, str]]:
    """Every problem the schema of ``kind`` finds in a file's table.

    Parameters
    ----------
    kind : str
        The file's kind.
    data : dict
        The file as TOML (``tomllib``).
    source : str
        The file, for the messages.

    Returns
    -------
    list of (str, str)
        ``(dotted key, message)`` sorted by key, each message as the reader's
        (``"FILE: `map.circles[0]` must be ..."``); empty for a file the schema accepts.
    """
    import jsonschema  # only here: a valid file needs no schema

    validator = jsonschema.Draft202012Validator(schema(kind))
    found: list[tuple[str, str]] = []
    for error in sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.path))):
        where = _dotted(error.absolute_path)
        if error.validator == "additionalProperties":
            known = sorted(error.schema.get("properties", {}))
            for key in sorted(set(error.instance) - set(known)):
                found.append(
                    (
                        _join(where, key),
                        f"`{_join(where, key)}` is unknown; known keys: {known}.",
                    )
                )
            continue
        if error.validator == "required":
            key = error.message.split("'")[1]
            found.append((_join(where, key), f"`{_join(where, key)}` is missing."))
            continue
        requirement = error.schema.get("x-requirement")
        if requirement:
            text = f"must be {requirement}, got {shown(error.instance)}."
        elif error.validator == "enum":
            text = (
                f"must be one of {', '.join(map(repr, error.validator_value))}, "
                f"got {shown(error.instance)}."
            )
        elif error.validator in ("minItems", "maxItems") and error.schema.get(
            "minItems"
        ) == error.schema.get("maxItems"):
            text = (
                f"must be a list of {error.schema['minItems']} entries, "
                f"got {shown(error.instance)}."
            )
        elif error.validator == "const":
            text = f"must be {error.validator_value!r}, got {shown(error.instance)}."
        else:
            text = error.message.replace("None", "(none)") + "."
        found.append((where, f"`{where or '(the file)'}` {text}"))
    return [(key, f"{source}: {message}") for key, message in found]
