"""Declarative constraints on dataclass fields: what a value must be, its unit and its meaning,
declared with the field itself.

:func:`field` is :func:`dataclasses.field` with a :class:`Constraint` in its metadata (bounds,
finiteness, a whole number, a choice, a flag, a type, ``None`` allowed, the unit, a
description and the reason for the bound). Three readers use it:

- the dataclass itself: its ``__post_init__`` calls :func:`check_fields`, which raises the
  class's error for the first field that breaks its constraint (``"SensorRing.rays = 2 must be a
  whole number in [3, 10000]."``); hand-written checks stay only for rules across fields;
- the scenario-file reader (:func:`switchpot.scenario_fields.table`), which checks each value of
  a TOML table against the same constraint before building the dataclass, and names the file,
  the table, the dotted key, the limit and the unit;
- the scenario-file reference ``docs/SCENARIO_FILES.md`` (:mod:`switchpot.scenario_reference`).

Apart from both readers because every layer declares fields (``models``, ``nmpc``, the vehicles,
the sweep): this module is on the ground floor and imports only :mod:`switchpot.errors`.

>>> import dataclasses
>>> from switchpot.fields import check_fields, field
>>> @dataclasses.dataclass(frozen=True)
... class Ring:
...     rays: int = field(16, integer=True, ge=3, doc="Number of sensors.")
...     range: float = field(0.6, gt=0, unit="m", doc="Range from the rim.")
...
...     def __post_init__(self) -> None:
...         check_fields(self)
>>> Ring(range=-1.0)
Traceback (most recent call last):
...
switchpot.errors.InvalidParameterError: Ring.range = -1.0 must be > 0 [m].
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable
from typing import Any, NamedTuple

from switchpot.errors import InvalidParameterError, shown

__all__ = [
    "METADATA_KEY",
    "Constraint",
    "Violation",
    "check_fields",
    "constraint_of",
    "field",
    "number_text",
    "violation",
]

#: The key of :func:`dataclasses.field` metadata under which the :class:`Constraint` is kept.
METADATA_KEY = "switchpot"


class Violation(NamedTuple):
    """A value that breaks its field's constraint.

    Attributes
    ----------
    subject : str
        ``"Class.field"``.
    value : Any
    requirement : str
        What the value must be, as it follows the value in the message (``"must be > 0 [m]"``,
        ``"is not a number"``; a leading ``":"`` joins without a space: ``": give True or
        False"``).
    why : str
        The reason for the bound (may be empty).
    """

    subject: str
    value: Any
    requirement: str
    why: str

    def message(self, key: str = "") -> str:
        """``"Class.field = value must be ...[ (`key`)][: why]."``; ``key`` is where the value was
        given (a scenario file's dotted key)."""
        gap = "" if self.requirement.startswith(":") else " "
        where = f" (`{key}`)" if key else ""
        why = f": {self.why}" if self.why else ""
        return f"{self.subject} = {shown(self.value)}{gap}{self.requirement}{where}{why}."


def number_text(x: float) -> str:
    """A bound as the messages and the reference show it: ``0``, ``0.5``, ``pi/2``, ``1e-09``."""
    for multiple, name in ((0.5, "pi/2"), (1.0, "pi"), (2.0, "2 pi")):
        if x == multiple * math.pi:
            return name
    if float(x).is_integer() and abs(x) < 1e16:
        return str(int(x))
    return repr(float(x))


def _article(name: str) -> str:
    return f"an {name}" if name[:1] in "AEIOU" else f"a {name}"


@dataclasses.dataclass(frozen=True)
class Constraint:
    """What the value of one field must be (all optional; the default: a finite number).

    Attributes
    ----------
    gt, ge, lt, le : float or None
        Exclusive and inclusive lower and upper bounds.
    finite : bool
        Refuse ``nan`` and ``inf`` (``False``: a bound may still refuse them, ``nan`` always
        fails a bound).
    integer : bool
        A whole number (an integral float is accepted).
    choices : tuple or None
        The allowed values (strings), instead of a number.
    flag : bool
        ``True`` or ``False`` only, instead of a number.
    kind : type or None
        An instance of this class (a nested dataclass), instead of a number.
    optional : bool
        ``None`` is also allowed.
    checked : bool
        ``False``: declared for its unit and meaning only, the class checks the value itself (a
        conversion rather than a bound, such as a mapping stored as sorted pairs).
    unit : str
        SI unit of the value (``"m"``, ``"rad/s"``; empty: none).
    doc : str
        What the field means, for the reference.
    why : str
        Why the bound, appended to the error message.
    error : type or None
        The exception for this field (default: the class's, given to :func:`check_fields`).
    """

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    finite: bool = True
    integer: bool = False
    choices: tuple[Any, ...] | None = None
    flag: bool = False
    kind: type | None = None
    optional: bool = False
    checked: bool = True
    unit: str = ""
    doc: str = ""
    why: str = ""
    error: type[Exception] | None = None

    def bounds(self) -> str:
        """The bounds as text: ``"> 0"``, ``"<= 1"``, ``"in (0, 1]"``; empty without bounds."""
        low = ("(", self.gt) if self.gt is not None else ("[", self.ge)
        high = (")", self.lt) if self.lt is not None else ("]", self.le)
        if low[1] is not None and high[1] is not None:
            return f"in {low[0]}{number_text(low[1])}, {number_text(high[1])}{high[0]}"
        if low[1] is not None:
            return f"{'>' if low[0] == '(' else '>='} {number_text(low[1])}"
        if high[1] is not None:
            return f"{'<' if high[0] == ')' else '<='} {number_text(high[1])}"
        return ""

    def _unit(self) -> str:
        return f" [{self.unit}]" if self.unit else ""

    def requirement(self) -> str:
        """What a value must be, in words: ``"a finite number > 0 [m]"``, ``"a whole number in
        [3, 10000]"``, ``"one of 'target', 'step'"``, ``"true or false"``; empty for a field the
        class checks itself."""
        if not self.checked:
            return ""
        if self.kind is not None:
            text = f"a table of {self.kind.__name__} fields"
        elif self.flag:
            text = "true or false"
        elif self.choices is not None:
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        else:
            kind = "a whole number" if self.integer else "a number"
            if self.finite and not self.integer:
                kind = "a finite number"
            text = " ".join(p for p in (kind, self.bounds()) if p) + self._unit()
        return text + (" (or none)" if self.optional else "")

    def _within(self, value: Any) -> bool:
        return (
            (self.gt is None or value > self.gt)
            and (self.ge is None or value >= self.ge)
            and (self.lt is None or value < self.lt)
            and (self.le is None or value <= self.le)
        )

    def violation(self, value: Any) -> str | None:
        """What is wrong with ``value`` (the text after ``"Class.field = value"``), or ``None``
        when it meets the constraint."""
        if not self.checked or (value is None and self.optional):
            return None
        none = " or None" if self.optional else ""
        if self.kind is not None:
            if isinstance(value, self.kind):
                return None
            return f": give {_article(self.kind.__name__)}{none}"
        if self.flag:
            return None if isinstance(value, bool) else ": give True or False"
        if self.choices is not None:
            if any(value is c or (type(value) is type(c) and value == c) for c in self.choices):
                return None
            return "must be one of " + ", ".join(repr(c) for c in self.choices) + none
        real = isinstance(value, numbers.Real) and not isinstance(value, bool)
        try:
            finite = real and math.isfinite(value)
        except OverflowError:  # an int beyond float range
            finite = False
        bounds = self.bounds()
        if self.integer:
            whole = finite and value == int(value)
            if whole and self._within(value):
                return None
            return " ".join(p for p in ("must be a whole number", bounds) if p) + none
        if not real:
            return "is not a number"
        if self.finite and not finite:
            return " and ".join(p for p in ("must be finite", bounds) if p) + self._unit() + none
        if self._within(value):
            return None
        return f"must be {bounds}{self._unit()}{none}"


def field(
    default: Any = dataclasses.MISSING,
    *,
    default_factory: Any = dataclasses.MISSING,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    finite: bool = True,
    integer: bool = False,
    choices: tuple[Any, ...] | None = None,
    flag: bool = False,
    kind: type | None = None,
    optional: bool = False,
    checked: bool = True,
    unit: str = "",
    doc: str = "",
    why: str = "",
    error: type[Exception] | None = None,
) -> Any:
    """A dataclass field with a :class:`Constraint` (see there for the arguments).

    ``optional`` is implied by a ``None`` default. Without ``choices``, ``flag`` or ``kind``
    the value is a number: finite unless ``finite=False``.

    Returns
    -------
    dataclasses.Field
        With the constraint in ``metadata[METADATA_KEY]``.
    """
    constraint = Constraint(
        gt=gt,
        ge=ge,
        lt=lt,
        le=le,
        finite=finite,
        integer=integer,
        choices=tuple(choices) if choices is not None else None,
        flag=flag,
        kind=kind,
        optional=optional or default is None,
        checked=checked,
        unit=unit,
        doc=doc,
        why=why,
        error=error,
    )
    return dataclasses.field(
        default=default, default_factory=default_factory, metadata={METADATA_KEY: constraint}
    )


def constraint_of(f: dataclasses.Field) -> Constraint | None:
    """The :class:`Constraint` of a dataclass field, or ``None`` (a field declared without
    :func:`field`)."""
    return f.metadata.get(METADATA_KEY)


_CONSTRAINTS: dict[type, tuple[tuple[str, Constraint | None], ...]] = {}


def _declared(cls: type) -> tuple[tuple[str, Constraint | None], ...]:
    """``(name, constraint)`` of every field of ``cls``, in order (cached per class)."""
    try:
        return _CONSTRAINTS[cls]
    except KeyError:
        out = tuple((f.name, constraint_of(f)) for f in dataclasses.fields(cls))
        _CONSTRAINTS[cls] = out
        return out


def violation(
    cls: type, name: str, value: Any, constraint: Constraint | None = None
) -> Violation | None:
    """The :class:`Violation` of field ``name`` of ``cls`` by ``value``, or ``None``.

    ``constraint`` defaults to the field's own (a field without one: nothing to check)."""
    if constraint is None:
        constraint = dict(_declared(cls)).get(name)
        if constraint is None:
            return None
    problem = constraint.violation(value)
    if problem is None:
        return None
    return Violation(f"{cls.__name__}.{name}", value, problem, constraint.why)


def check_fields(
    obj: Any,
    error: type[Exception] = InvalidParameterError,
    *,
    undeclared: Callable[[str], Constraint | None] | None = None,
) -> None:
    """Check every field of the dataclass instance ``obj`` against its constraint, in order.

    Parameters
    ----------
    obj : dataclass instance
        Usually ``self``, from ``__post_init__``.
    error : type
        The exception for a field whose constraint names none.
    undeclared : callable, optional
        ``name -> Constraint or None`` for the fields declared without :func:`field` (default:
        they are not checked).

    Raises
    ------
    error
        (or the field's own ``error``) for the first field whose value breaks its constraint,
        with :meth:`Violation.message` as the message.
    """
    cls = type(obj)
    for name, constraint in _declared(cls):
        if constraint is None and undeclared is not None:
            constraint = undeclared(name)
        if constraint is None:
            continue
        found = violation(cls, name, getattr(obj, name), constraint)
        if found is not None:
            raise (constraint.error or error)(found.message())
