"""Errors raised by the toolkit.

Every error the toolkit raises on bad input is a :class:`SwitchpotError`, itself a
:class:`ValueError`, so callers can catch one type. Each message names the problem and the fix.
The other packages (``codegen``, ``switchpot``, ``nmpc``) subclass these; ``models`` sits at the
bottom of the import graph, so the base lives here.
"""

from __future__ import annotations


class SwitchpotError(ValueError):
    """Base class of every error the toolkit raises on bad input."""


class UnknownModelError(SwitchpotError, KeyError):
    """A model name that is not registered."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class InvalidParameterError(SwitchpotError):
    """A physical parameter outside its admissible range (e.g. a negative mass)."""


class ModelDefinitionError(SwitchpotError):
    """A symbolic model that is inconsistent: rank-deficient constraints, a wrong null space,
    a Lagrangian that is not quadratic in the velocities, and so on."""


class SingularInputMatrixError(SwitchpotError):
    """``S^T E`` is not square or not invertible, so ``B = (S^T E)^{-1}`` does not exist."""


def shown(value: object) -> str:
    """``repr(value)`` for an error message, with NumPy scalars and arrays as plain numbers and
    lists (``-0.25``, not ``np.float64(-0.25)``; ``[1.0, 2.0]``, not ``array([1., 2.])``)."""
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
        value = value.tolist()
    return repr(value)
