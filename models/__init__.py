"""Symbolic vehicle models (sympy): what a vehicle *is*.

>>> from switchpot import models
>>> models.available()
('unicycle', 'tricycle', 'wheeled_pendulum', 'helicopter')
>>> uni = models.get("unicycle", m=20.0)   # Table 3.1 with a heavier robot
>>> uni.B                                  # doctest: +SKIP

A model from outside the package is named by an entry point another installed package declares
(group ``switchpot.models``) or by a dotted path ``module:callable``; :func:`resolve` builds any
of them and :func:`locate` says, before importing anything, which module that takes
(:mod:`switchpot.models.registry`).

The symbolic core (:class:`VehicleModel`, :func:`reduce_lagrangian`, sympy) is imported on first
use of one of its names: listing or locating models (``switchpot --help``) imports no sympy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from switchpot.errors import (
    InvalidParameterError,
    ModelDefinitionError,
    ModelImportError,
    ModelImportRefusedError,
    NotAModelError,
    SingularInputMatrixError,
    SwitchpotError,
    UnknownModelError,
)
from switchpot.models.registry import (
    ENTRY_POINT_GROUP,
    ModelSource,
    available,
    default_parameters,
    entry_point_models,
    get,
    locate,
    resolve,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "InvalidParameterError",
    "ModelDefinitionError",
    "ModelImportError",
    "ModelImportRefusedError",
    "ModelSource",
    "NonholonomicModel",
    "NotAModelError",
    "SingularInputMatrixError",
    "SwitchpotError",
    "UnknownModelError",
    "VehicleModel",
    "available",
    "default_parameters",
    "entry_point_models",
    "get",
    "locate",
    "reduce_lagrangian",
    "resolve",
]

#: The names of :mod:`switchpot.models.core` this face re-exports, imported on first use.
_CORE = ("NonholonomicModel", "VehicleModel", "reduce_lagrangian")

if TYPE_CHECKING:
    from switchpot.models.core import NonholonomicModel, VehicleModel, reduce_lagrangian


def __getattr__(name: str) -> Any:
    # PEP 562: sympy (0.3-0.6 s) only when a symbolic name is asked for
    if name in _CORE:
        from switchpot.models import core

        return getattr(core, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
