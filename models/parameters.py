"""Frozen parameter sets shared by the vehicle models.

A vehicle's parameters are a frozen dataclass whose fields are the physical constants (SI units)
and whose named instances are the dissertation's tables (``UNICYCLE_TABLE_3_1`` ...). Validation
happens once, on construction, so a model can never be built from a negative mass.
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

from switchpot.errors import InvalidParameterError, shown


@dataclasses.dataclass(frozen=True)
class PhysicalParameters:
    """Base of every vehicle parameter set.

    Subclasses list in ``positive`` the fields that must be strictly positive and finite
    (masses, inertias, radii, lengths); every other field must be finite.
    """

    positive: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            try:
                # float("18.2") and float(True) would pass: text and booleans are not numbers
                if isinstance(value, str | bytes | bool):
                    raise TypeError
                number = float(value)
            except (TypeError, ValueError, OverflowError):
                raise InvalidParameterError(
                    f"{type(self).__name__}.{field.name} = {shown(value)} is not a number; "
                    "give a real value in SI units."
                ) from None
            if not math.isfinite(number):
                raise InvalidParameterError(
                    f"{type(self).__name__}.{field.name} = {shown(value)} is not finite; "
                    "give a finite value in SI units."
                )
            if field.name in self.positive and number <= 0.0:
                raise InvalidParameterError(
                    f"{type(self).__name__}.{field.name} = {shown(value)} must be > 0 "
                    "(a mass, inertia, radius or length); give a positive value in SI units."
                )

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
