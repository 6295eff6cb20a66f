"""Strict reading of TOML values into typed fields, for the scenario files.

:func:`table` builds a dataclass from a TOML table of its fields, the type of each field read
from its annotation (:func:`convert`): a ``float`` takes a finite number (not ``true``), an
``int`` a whole number, a ``bool`` only ``true``/``false``, a ``Literal`` one of its strings, a
``tuple`` a list of the right length, a ``Mapping`` or a nested dataclass a table, ``X | None``
an ``X`` (TOML has no null). A field added to a dataclass is therefore read without any change
here. A field declared with a constraint (:func:`switchpot.fields.field`: bounds, a whole
number, a choice) has each value checked against it before the dataclass is built. Every failure
is a :class:`ScenarioError` naming the file and the dotted key (``faults.obstacle.radius``,
``robots[1].start``) and what was expected (the limit and the unit of a bound); a value the
dataclass itself refuses (its ``__post_init__``: a rule across fields, one of our
:class:`~switchpot.errors.SwitchpotError`) is re-raised as a :class:`ScenarioError` prefixed
with the file and the table.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import math
import types
import typing
from typing import Any, Literal, Union

import numpy as np

from switchpot import fields
from switchpot.errors import ScenarioError, SwitchpotError, shown

__all__ = [
    "keys",
    "convert",
    "describe",
    "fail",
    "is_number",
    "name",
    "number",
    "rows",
    "table",
    "vector",
    "whole",
]


def fail(source: str, key: str, message: str) -> ScenarioError:
    """The error for ``key`` of the file ``source``: ``"FILE: `key` message"``."""
    return ScenarioError(f"{source}: `{key}` {message}")


def is_number(value: Any) -> bool:
    """An int or a float, not a bool (``True`` is an int in Python, not a number in a file)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def number(source: str, key: str, value: Any) -> float:
    """``value`` as a finite float, or a :class:`ScenarioError` naming ``key``."""
    if not is_number(value):
        raise fail(source, key, f"must be a number, got {shown(value)}.")
    try:
        out = float(value)
    except OverflowError:  # a TOML integer beyond float range (10**400)
        raise fail(source, key, f"is too large, got {shown(value)}.") from None
    if not math.isfinite(out):
        raise fail(source, key, f"must be finite, got {shown(value)}.")
    return out


def whole(source: str, key: str, value: Any) -> int:
    """``value`` as an int (an integral float is accepted), or a :class:`ScenarioError`."""
    # int(2.5) would truncate silently, int(nan) / int(inf) raise bare ValueError / OverflowError
    if not is_number(value) or not (
        isinstance(value, int) or (math.isfinite(value) and value == int(value))
    ):
        raise fail(source, key, f"must be a whole number, got {shown(value)}.")
    try:
        float(value)  # the dataclasses' own checks (math.isfinite) would overflow on 10**400
    except OverflowError:
        raise fail(source, key, f"is too large, got {shown(value)}.") from None
    return int(value)


def vector(source: str, key: str, value: Any, length: int) -> np.ndarray:
    """``value`` as ``length`` finite floats, shape ``(length,)``, or a :class:`ScenarioError`."""
    if not isinstance(value, list) or len(value) != length or not all(is_number(v) for v in value):
        raise fail(source, key, f"must be a list of {length} numbers, got {shown(value)}.")
    try:
        out = np.array(value, dtype=float)
    except OverflowError:  # a TOML integer beyond float range (10**400)
        raise fail(source, key, f"must be finite, got {shown(value)}.") from None
    if not np.isfinite(out).all():
        raise fail(source, key, f"must be finite, got {shown(value)}.")
    return out


def rows(source: str, key: str, value: Any, width: int) -> np.ndarray:
    """``value`` as a list of :func:`vector` rows, shape ``(n, width)`` (row ``i`` is named
    ``key[i]`` in messages)."""
    if not isinstance(value, list):
        raise fail(source, key, f"must be a list of [{width} numbers] rows, got {shown(value)}.")
    return np.array(
        [vector(source, f"{key}[{i}]", row, width) for i, row in enumerate(value)], dtype=float
    ).reshape(-1, width)


def _optional(hint: Any) -> tuple[Any, ...] | None:
    """The alternatives of a union type (``None`` dropped: TOML has no null), else ``None``."""
    if typing.get_origin(hint) in (Union, types.UnionType):
        return tuple(a for a in typing.get_args(hint) if a is not type(None))
    return None


def describe(hint: Any) -> str:
    """What a value of type ``hint`` looks like in TOML, for error messages and the reference
    (:mod:`switchpot.scenario_reference`)."""
    options = _optional(hint)
    if options is not None:
        return " or ".join(describe(a) for a in options)
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is bool:
        return "true or false"
    if hint is int:
        return "a whole number"
    if hint is float:
        return "a number"
    if hint is str:
        return "a string"
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of [{describe(args[0])}, ...]"
        if all(a is float for a in args):
            return f"a list of {len(args)} numbers"
        return "a list [" + ", ".join(describe(a) for a in args) + "]"
    if origin in (dict, collections.abc.Mapping):
        return f"a table of name = value pairs ({describe(args[1])} each)"
    if dataclasses.is_dataclass(hint):
        return f"a table of {hint.__name__} fields"
    return repr(hint)


def _fits(value: Any, hint: Any) -> bool:
    """Whether a TOML value has the shape of ``hint`` (to pick a union's alternative)."""
    origin = typing.get_origin(hint)
    if hint is bool:
        return isinstance(value, bool)
    if hint in (int, float):
        return is_number(value)
    if hint is str or origin is Literal:
        return isinstance(value, str)
    if origin is tuple:
        return isinstance(value, list)
    return isinstance(value, dict) and (
        origin in (dict, collections.abc.Mapping) or dataclasses.is_dataclass(hint)
    )


def convert(source: str, key: str, value: Any, hint: Any, base: Any = None) -> Any:
    """``value`` read as the type ``hint`` (a dataclass field's), or a :class:`ScenarioError`.

    ``base`` is the current value of a nested dataclass field: a table changes only the keys it
    gives."""
    options = _optional(hint)
    if options is not None:
        for option in options:
            if _fits(value, option):
                return convert(source, key, value, option, base)
        raise fail(source, key, f"must be {describe(hint)}, got {shown(value)}.")
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is bool:
        # a number for a flag (or a flag for a number) is a typo, not a value to coerce
        if not isinstance(value, bool):
            raise fail(source, key, f"must be true or false, got {shown(value)}.")
        return value
    if hint is int:
        return whole(source, key, value)
    if hint is float:
        return number(source, key, value)
    if hint is str:
        if not isinstance(value, str):
            raise fail(source, key, f"must be a string, got {shown(value)}.")
        return value
    if origin is Literal:
        if not isinstance(value, str) or value not in args:
            raise fail(source, key, f"must be {describe(hint)}, got {shown(value)}.")
        return value
    if origin is tuple:
        variable = len(args) == 2 and args[1] is Ellipsis
        if not isinstance(value, list) or (not variable and len(value) != len(args)):
            raise fail(source, key, f"must be {describe(hint)}, got {shown(value)}.")
        kinds = [args[0]] * len(value) if variable else list(args)
        return tuple(
            convert(source, f"{key}[{i}]", v, t)
            for i, (v, t) in enumerate(zip(value, kinds, strict=True))
        )
    if origin in (dict, collections.abc.Mapping):
        if not isinstance(value, dict):
            raise fail(source, key, f"must be {describe(hint)}, got {shown(value)}.")
        return {k: convert(source, f"{key}.{k}", v, args[1]) for k, v in value.items()}
    if dataclasses.is_dataclass(hint):
        return table(source, key, value, hint, base if isinstance(base, hint) else None)
    # a field type this reader does not know yet: say so rather than pass the raw value on
    raise fail(source, key, f"cannot be set from a scenario file (its type is {shown(hint)}).")


def table(
    source: str,
    table_key: str,
    value: Any,
    cls: type,
    base: Any = None,
    *,
    exclude: dict[str, str] | None = None,
    extra: dict[str, Any] | None = None,
) -> Any:
    """A ``cls`` instance from a TOML table of its fields, checked field by field.

    Parameters
    ----------
    source, table_key : str
        The file and the table's dotted key, for messages.
    value : Any
        The table.
    cls : type
        A dataclass; the field types come from its annotations.
    base : cls, optional
        The instance whose other fields are kept; ``None``: build from ``cls``'s defaults
        (a field without one must then be given).
    exclude : dict of str to str, optional
        Fields given elsewhere in the file -> where (the message if one appears here).
    extra : dict, optional
        Values of the excluded fields.

    Returns
    -------
    cls

    Raises
    ------
    ScenarioError
        Not a table, an unknown, missing or ill-typed key, a value outside its field's
        constraint (``"FILE: [table] Class.field = value must be > 0 [m] (`table.field`)."``),
        or ``cls`` refusing the values.
    """
    exclude = exclude or {}
    names = {f.name: f for f in dataclasses.fields(cls) if f.init}
    known = sorted(n for n in names if n not in exclude)
    if not isinstance(value, dict):
        raise fail(
            source,
            table_key,
            f"must be a table of {cls.__name__} fields {known}, got {shown(value)}.",
        )
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for key, v in value.items():
        if key in exclude:
            raise fail(source, f"{table_key}.{key}", f"is not set here: {exclude[key]}.")
        if key not in names:
            raise fail(source, f"{table_key}.{key}", f"is unknown; known keys: {known}.")
        field = names[key]
        if base is not None:
            current = getattr(base, key)
        elif field.default is not dataclasses.MISSING:
            current = field.default
        else:
            current = None
        kwargs[key] = convert(source, f"{table_key}.{key}", v, hints[key], current)
        found = fields.violation(cls, key, kwargs[key])
        if found is not None:
            raise ScenarioError(f"{source}: [{table_key}] {found.message(f'{table_key}.{key}')}")
    kwargs.update(extra or {})
    if base is None:
        for name, field in names.items():
            required = (
                field.default is dataclasses.MISSING
                and field.default_factory is dataclasses.MISSING
            )
            if required and name not in kwargs:
                raise fail(source, f"{table_key}.{name}", "is missing.")
    try:
        return dataclasses.replace(base, **kwargs) if base is not None else cls(**kwargs)
    except ScenarioError:
        raise
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{table_key}] {exc}") from exc


def keys(
    source: str, where: str, data: dict, known: set[str], required: tuple[str, ...] = ()
) -> None:
    """Refuse a key of ``data`` not in ``known`` (listing them), then a missing ``required`` one;
    ``where`` prefixes the key in messages (``"robots[1]."``)."""
    for key in data:
        if key not in known:
            raise fail(source, f"{where}{key}", f"is unknown; known keys: {sorted(known)}.")
    for key in required:
        if key not in data:
            raise fail(source, f"{where}{key}", "is missing.")


def name(source: str, key: str, value: Any) -> str:
    """A scenario's or robot's name: a non-empty string that is a plain folder name."""
    # the name is also the default output folder (out/NAME): no path separators, no "." or ".."
    if (
        not isinstance(value, str)
        or value.strip() in ("", ".", "..")
        or any(c in value for c in "/\\")
    ):
        raise fail(source, key, f"must be a non-empty string without slashes, got {shown(value)}.")
    return value
