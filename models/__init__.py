"""Symbolic vehicle models (sympy): what a vehicle *is*.

>>> from switchpot import models
>>> models.available()
('unicycle', 'tricycle', 'wheeled_pendulum', 'helicopter')
>>> uni = models.get("unicycle", m=20.0)   # Table 3.1 with a heavier robot
>>> uni.B                                  # doctest: +SKIP
"""

from __future__ import annotations

import importlib
from typing import Any

from switchpot.errors import (
    InvalidParameterError,
    ModelDefinitionError,
    SingularInputMatrixError,
    SwitchpotError,
    UnknownModelError,
    shown,
)
from switchpot.models.core import NonholonomicModel, VehicleModel, reduce_lagrangian

# name -> (module, name of its default parameter set)
_REGISTRY: dict[str, tuple[str, str]] = {
    "unicycle": ("switchpot.models.unicycle", "UNICYCLE_TABLE_3_1"),
    "tricycle": ("switchpot.models.tricycle", "TRICYCLE_DEFAULT"),
    "wheeled_pendulum": ("switchpot.models.wheeled_pendulum", "WHEELED_PENDULUM_TABLE_4_1"),
    "helicopter": ("switchpot.models.helicopter", "HELICOPTER_TABLE_5_1"),
}


def available() -> tuple[str, ...]:
    """Names of the registered models."""
    return tuple(_REGISTRY)


def default_parameters(name: str) -> Any:
    """The dissertation table (a frozen dataclass) that ``name`` uses by default."""
    module, table = _lookup(name)
    return getattr(importlib.import_module(module), table)


def get(name: str, **overrides: float) -> VehicleModel:
    """Build a registered model, optionally overriding some of its default parameters.

    Parameters
    ----------
    name : str
        One of :func:`available`.
    **overrides : float
        Parameter values (SI) replacing the defaults, e.g. ``m=20.0``.

    Returns
    -------
    VehicleModel

    Raises
    ------
    UnknownModelError
        ``name`` is not registered (the message lists the known names).
    InvalidParameterError
        Unknown parameter name, or a value out of range (e.g. a negative mass).
    """
    module, _ = _lookup(name)
    parameters = default_parameters(name).replace(**overrides)
    return importlib.import_module(module).build(parameters)


def _lookup(name: str) -> tuple[str, str]:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownModelError(
            f"unknown model {shown(name)}; known models are {', '.join(available())}."
        ) from None


__all__ = [
    "InvalidParameterError",
    "ModelDefinitionError",
    "NonholonomicModel",
    "SingularInputMatrixError",
    "SwitchpotError",
    "UnknownModelError",
    "VehicleModel",
    "available",
    "default_parameters",
    "get",
    "reduce_lagrangian",
]
