"""Bounded potentials inside a bubble (SPEC section 2, dissertation Sec. 2.3).

A potential ``U_inf`` maps the bubble interior onto ``[0, inf)`` and blows up at the boundary; the
analytical switch (2.30) squashes it to ``U_Sigma = h_lam(U_inf)`` in ``[0, 1)``, with the same
zeros and critical points (2.31). Everything here builds CasADi SX expressions (or
``casadi.Function``\\ s of them), so the potentials can be differentiated and embedded in compiled
closed loops; nothing runs sympy or Python per control step.

This module knows no vehicle: the analytical switch, the radial barrier ``eps^2 / (1 - eps^2)``
of any vehicle whose position lies among its coordinates, and the helpers the vehicles' own
potentials are written with (:func:`wrap_angle`, :func:`safe_norm`, a norm whose derivative is
finite at the origin). The unicycle's potentials A (3.15) and B (3.19), which weigh its heading,
are in :mod:`switchpot.vehicles.unicycle.potentials`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeVar

import casadi as ca
import numpy as np

from switchpot.errors import SwitchpotError

__all__ = [
    "analytical_switch",
    "analytical_switch_slope",
    "radial_bubble_potential",
    "radial_potential",
    "safe_norm",
    "wrap_angle",
]

Number = TypeVar("Number", float, np.ndarray, ca.SX, ca.MX, ca.DM)


# -- the analytical switch (2.30)-(2.31) ------------------------------------------------------
def analytical_switch(x: Number, lam: float = 1.0) -> Number:
    """Analytical switch ``h_lam(x) = x / (lam + x)`` (2.30).

    Parameters
    ----------
    x : float, numpy.ndarray or casadi SX/MX/DM
        Unbounded potential ``U_inf >= 0`` [dimensionless], any shape.
    lam : float, optional
        Switch constant ``lam > 0`` (Table 3.1: 1).

    Returns
    -------
    same type as ``x``
        ``U_Sigma = h_lam(x)`` in ``[0, 1)``, same shape.
    """
    return x / (lam + x)


def analytical_switch_slope(x: Number, lam: float = 1.0) -> Number:
    """Derivative factor of the switch, ``dh_lam/dx = lam / (lam + x)^2`` (2.31).

    ``dU_Sigma/dq = analytical_switch_slope(U_inf) * dU_inf/dq``.

    Parameters
    ----------
    x : float, numpy.ndarray or casadi SX/MX/DM
        Unbounded potential ``U_inf >= 0``, any shape.
    lam : float, optional
        Switch constant ``lam > 0``.

    Returns
    -------
    same type as ``x``
        ``lam / (lam + x)^2``, in ``(0, 1/lam]``, same shape.
    """
    return lam / (lam + x) ** 2


# -- helpers ----------------------------------------------------------------------------------
def wrap_angle(angle: Number) -> Number:
    """Wrap an angle to ``(-pi, pi]`` [rad], for numbers, numpy arrays and CasADi symbols.

    ``a - 2 pi ceil((a - pi) / (2 pi))``: piecewise the identity, so its derivative is 1 and
    automatic differentiation goes straight through (``ceil`` has zero derivative).

    Parameters
    ----------
    angle : float, numpy.ndarray or casadi SX/MX/DM
        Angle(s) [rad], any shape.

    Returns
    -------
    same type as ``angle``
        Equivalent angle(s) in ``(-pi, pi]``.
    """
    if isinstance(angle, float) and math.isfinite(angle):
        # one number (every decision wraps a few): NumPy's operations in floats, np.ceil's
        # signed zero included
        angle = float(angle)
        turns = (angle - math.pi) / (2 * math.pi)
        ceil = float(math.ceil(turns))
        if ceil == 0.0:
            ceil = math.copysign(0.0, turns)
        return angle - 2 * math.pi * ceil
    if isinstance(angle, (ca.SX, ca.MX, ca.DM)):
        return angle - 2 * math.pi * ca.ceil((angle - math.pi) / (2 * math.pi))
    wrapped = np.asarray(angle, dtype=float)
    wrapped = wrapped - 2 * np.pi * np.ceil((wrapped - np.pi) / (2 * np.pi))
    return float(wrapped) if wrapped.ndim == 0 else wrapped


def safe_norm(x: ca.SX, y: ca.SX) -> ca.SX:
    """``sqrt(x^2 + y^2)`` whose CasADi derivative is finite (zero) at the origin.

    ``sqrt`` is applied to ``x^2 + y^2`` where that is positive and to 1 elsewhere, and the result
    is then replaced by 0 at the origin: no branch ever evaluates ``1/sqrt(0)``, so no ``NaN``
    reaches the derivative (the "double where" guard).

    Parameters
    ----------
    x, y : casadi.SX
        Scalars (e.g. Cartesian bubble coordinates [m]).

    Returns
    -------
    casadi.SX
        The Euclidean norm, scalar, same unit as ``x``.
    """
    r2 = x**2 + y**2
    positive = r2 > 0
    return ca.if_else(positive, ca.sqrt(ca.if_else(positive, r2, 1.0)), 0.0)


# -- the potentials ---------------------------------------------------------------------------
def radial_potential(offset: ca.SX, R: float | ca.SX) -> ca.SX:
    """Radial barrier ``eps^2 / (1 - eps^2)``, ``eps = |offset| / R``: the generic bubble potential.

    Smooth everywhere inside the bubble (``eps^2`` is a polynomial), zero only at the centre and
    infinite on the boundary, so ``U_Sigma = h_lam`` of it is a valid bounded potential for any
    planar (or spatial) vehicle whose position is ``offset`` from the bubble centre.

    Parameters
    ----------
    offset : casadi.SX
        Position relative to the bubble centre [m], shape ``(d, 1)``.
    R : float or casadi.SX
        Free radius ``Ro - Ri`` [m], > 0.

    Returns
    -------
    casadi.SX
        ``U_inf`` [dimensionless], scalar.
    """
    eps2 = ca.sumsqr(offset) / R**2
    return eps2 / (1 - eps2)


def radial_bubble_potential(
    n_coordinates: int, position_indices: Sequence[int] = (0, 1)
) -> ca.Function:
    """The generic radial bubble potential as a function of a vehicle's coordinates ``q``.

    ``U_inf(q) = eps^2 / (1 - eps^2)`` with ``eps = |q[position_indices] - centre| / R``:
    usable by the general law (:func:`switchpot.control.potential_law`) on any vehicle whose
    position appears among its coordinates (e.g. the tricycle's rear-axle midpoint ``x, y``).

    Parameters
    ----------
    n_coordinates : int
        Length ``n`` of ``q``.
    position_indices : sequence of int, optional
        Where the position lies in ``q`` (default ``(0, 1)``, planar).

    Returns
    -------
    casadi.Function
        ``(q[n], bubble[d+1]) -> U_inf`` with ``bubble = [centre (d values) [m], R [m]]``.
    """
    idx = [int(i) for i in position_indices]
    if not idx or any(i < 0 or i >= n_coordinates for i in idx) or len(set(idx)) != len(idx):
        raise SwitchpotError(
            f"position_indices {list(position_indices)} must be distinct indices into q of "
            f"length {n_coordinates}."
        )
    q, b = ca.SX.sym("q", n_coordinates), ca.SX.sym("bubble", len(idx) + 1)
    offset = ca.vertcat(*[q[i] for i in idx]) - b[: len(idx)]
    return ca.Function(
        "U_radial", [q, b], [radial_potential(offset, b[len(idx)])], ["q", "bubble"], ["U_inf"]
    )
