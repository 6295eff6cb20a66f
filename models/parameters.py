"""Frozen parameter sets shared by the vehicle models.

A vehicle's parameters are a frozen dataclass whose fields are the physical constants (SI units)
and whose named instances are the dissertation's tables (``UNICYCLE_TABLE_3_1`` ...). Each field
is declared with :func:`switchpot.fields.field`: its unit, its meaning and, for masses,
inertias and lengths, ``gt=0``. Validation happens once, on construction, so a model can never
be built from a negative mass.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from switchpot.errors import InvalidParameterError
from switchpot.fields import Constraint, check_fields, constraint_of

_POSITIVE = Constraint(gt=0)
_FINITE = Constraint()


@dataclasses.dataclass(frozen=True)
class PhysicalParameters:
    """Base of every vehicle parameter set.

    Every field must be a finite number; a field declared with ``field(..., gt=0)`` (masses,
    inertias, radii, lengths) must also be strictly positive. A parameter set written with plain
    annotations may instead list its positive fields in ``positive``.
    """

    positive: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        check_fields(
            self,
            InvalidParameterError,
            undeclared=lambda name: _POSITIVE if name in self.positive else _FINITE,
        )

    @classmethod
    def positive_fields(cls) -> tuple[str, ...]:
        """Names of the fields that must be > 0 (declared ``gt=0`` or listed in ``positive``),
        in order: the model builders declare their symbols positive."""
        out = []
        for f in dataclasses.fields(cls):
            constraint = constraint_of(f)
            if f.name in cls.positive or (
                constraint is not None and constraint.gt is not None and constraint.gt >= 0
            ):
                out.append(f.name)
        return tuple(out)

    def as_dict(self) -> dict[str, float]:
        """Field name -> value, in declaration order."""
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def replace(self, **overrides: float) -> PhysicalParameters:
        """A copy with some fields changed; unknown names raise :class:`InvalidParameterError`."""
        names = [f.name for f in dataclasses.fields(self)]
        unknown = sorted(set(overrides) - set(names))
        if unknown:
            raise InvalidParameterError(
                f"unknown parameter(s) {unknown} for {type(self).__name__}; "
                f"known parameters are {names}."
            )
        return dataclasses.replace(self, **overrides)
