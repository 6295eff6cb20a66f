"""Bounded potentials inside a bubble (SPEC section 2, dissertation Sec. 2.3 and Ch. 3).

A potential ``U_inf`` maps the bubble interior onto ``[0, inf)`` and blows up at the boundary; the
analytical switch (2.30) squashes it to ``U_Sigma = h_lam(U_inf)`` in ``[0, 1)``, with the same
zeros and critical points (2.31). Everything here builds CasADi SX expressions (or
``casadi.Function``\\ s of them), so the potentials can be differentiated and embedded in compiled
closed loops; nothing runs sympy or Python per control step.

Coordinates
-----------
A bubble has a frame: its centre and the angle of its X axis in the world. In that frame

- ``c = [X, Y, theta]`` are the *Cartesian bubble coordinates* (robot centre and heading, with
  ``theta`` measured from the bubble's X axis and wrapped to ``(-pi, pi]``);
- ``p = [rho, phi, theta]`` are the *polar bubble coordinates* of Sec. 3.2,
  ``X = rho cos(phi)``, ``Y = rho sin(phi)``;
- ``R = Ro - Ri`` is the radius free for the robot's centre and ``eps = rho / R``.

Finite gradients at the centre
------------------------------
Controller A is built to converge to ``rho = 0``, so its gradient must be finite (in fact zero
in the position part) there. In polar form the term ``gamma eps^2 sin^2((th - phi)/2)`` is fine
analytically but ``phi = atan2(Y, X)`` and ``(1/rho) dU/dphi`` are ``0/0`` numerically at the
centre. So every potential here is written in the Cartesian bubble coordinates, using

- ``rho^2 = X^2 + Y^2`` (smooth),
- ``rho cos(th - phi) = X cos(th) + Y sin(th)`` (smooth),
- ``rho^2 sin^2((th - phi)/2) = (rho^2 - rho (X cos th + Y sin th)) / 2``,

and the only non-smooth factor left, ``rho`` itself, is :func:`safe_norm`: ``sqrt`` evaluated on
a guarded argument, so automatic differentiation never forms ``1/sqrt(0)`` (the gradient of
``rho * (linear in X, Y)`` tends to zero at the centre, and that is the value it gets there).
The polar-coordinate functions map ``p -> c`` first (``rho cos(phi)`` is smooth) and the
polar reduced gradient ``S(p)^T dU/dp`` is evaluated as ``S(c)^T dU/dc``: both are the
derivatives of ``U`` along the robot's two motion directions (forward, turning), so they are
equal wherever the polar form is defined (``rho > 0``), and the Cartesian one is also defined at
``rho = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Literal, TypeVar

import casadi as ca
import numpy as np

from switchpot.models.errors import SwitchpotError, shown

__all__ = [
    "POTENTIAL_KINDS",
    "analytical_switch",
    "analytical_switch_slope",
    "bubble_cartesian_from_polar",
    "polar_null_space",
    "polar_reduced_gradient",
    "potential_a",
    "potential_b",
    "radial_bubble_potential",
    "radial_potential",
    "safe_norm",
    "unicycle_potential",
    "unicycle_potential_cartesian",
    "unicycle_reduced_gradient",
    "wrap_angle",
]

Number = TypeVar("Number", float, np.ndarray, ca.SX, ca.MX, ca.DM)

#: Names of the unicycle bubble potentials: ``"A"`` (3.15, converges to the centre) and ``"B"``
#: (3.19, converges to heading 0 on the bubble's Y axis).
POTENTIAL_KINDS: tuple[str, ...] = ("A", "B")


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


def bubble_cartesian_from_polar(p: ca.SX) -> ca.SX:
    """Polar bubble coordinates ``p = [rho, phi, theta]`` to ``c = [X, Y, theta]``.

    Parameters
    ----------
    p : casadi.SX
        ``[rho [m], phi [rad], theta [rad]]``, shape ``(3, 1)``.

    Returns
    -------
    casadi.SX
        ``[rho cos(phi), rho sin(phi), theta]``, shape ``(3, 1)``.
    """
    return ca.vertcat(p[0] * ca.cos(p[1]), p[0] * ca.sin(p[1]), p[2])


def polar_null_space(p: ca.SX) -> ca.SX:
    """The unicycle's null-space matrix in polar bubble coordinates, ``S(p)`` (3.3).

    ``pdot = S(p) [v, thetadot]`` with
    ``S(p) = [[cos(th - phi), 0], [sin(th - phi)/rho, 0], [0, 1]]``: singular at ``rho = 0``
    (use :func:`polar_reduced_gradient` for gradients). Kept for checks and documentation.

    Parameters
    ----------
    p : casadi.SX
        ``[rho, phi, theta]``, shape ``(3, 1)``, ``rho > 0``.

    Returns
    -------
    casadi.SX
        Shape ``(3, 2)``.
    """
    psi = p[2] - p[1]
    return ca.vertcat(
        ca.horzcat(ca.cos(psi), 0), ca.horzcat(ca.sin(psi) / p[0], 0), ca.horzcat(0, 1)
    )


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


def potential_a(c: ca.SX, R: float | ca.SX, gamma: float = 10.0) -> ca.SX:
    """Controller A's potential (3.15) in Cartesian bubble coordinates.

    ``U_inf = eps^2 / (1 - eps^2) + gamma eps^2 sin^2((theta - phi)/2)``, written as
    ``eps^2/(1 - eps^2) + gamma (rho^2 - rho (X cos th + Y sin th)) / (2 R^2)`` so that its
    gradient is finite at ``rho = 0`` (see the module docstring). ``2 pi``-periodic in ``theta``.

    Parameters
    ----------
    c : casadi.SX
        ``[X [m], Y [m], theta [rad]]`` in the bubble frame, shape ``(3, 1)``.
    R : float or casadi.SX
        Free radius ``Ro - Ri`` [m].
    gamma : float, optional
        Orientation weight ``gamma > 0`` (Table 3.1: 10).

    Returns
    -------
    casadi.SX
        ``U_inf`` [dimensionless], scalar, in ``[0, inf)`` for ``rho < R``.
    """
    X, Y, th = c[0], c[1], c[2]
    rho = safe_norm(X, Y)
    along = X * ca.cos(th) + Y * ca.sin(th)  # rho cos(th - phi), smooth
    half_angle = (X**2 + Y**2 - rho * along) / 2  # rho^2 sin^2((th - phi)/2)
    return radial_potential(ca.vertcat(X, Y), R) + gamma * half_angle / R**2


def potential_b(c: ca.SX, R: float | ca.SX, gamma: float = 10.0) -> ca.SX:
    """Controller B's potential (3.19) in Cartesian bubble coordinates.

    ``U_inf = eps^2 / (1 - eps^2) + gamma sin^2(theta/4)``. Smooth in ``X, Y`` (no ``phi``).
    ``sin^2(theta/4)`` has period ``4 pi``, not ``2 pi``, so ``theta`` is wrapped to
    ``(-pi, pi]`` first (idempotent if the caller already did): the potential is then continuous
    in the heading with a kink at ``theta = +-pi``, where its gradient pushes away from ``pi``.

    Parameters
    ----------
    c : casadi.SX
        ``[X [m], Y [m], theta [rad]]`` in the bubble frame, shape ``(3, 1)``.
    R : float or casadi.SX
        Free radius ``Ro - Ri`` [m].
    gamma : float, optional
        Orientation weight ``gamma > 0`` (Table 3.1: 10).

    Returns
    -------
    casadi.SX
        ``U_inf`` [dimensionless], scalar.
    """
    th = wrap_angle(c[2])
    return radial_potential(ca.vertcat(c[0], c[1]), R) + gamma * ca.sin(th / 4) ** 2


_POTENTIALS: dict[str, Callable[[ca.SX, float | ca.SX, float], ca.SX]] = {
    "A": potential_a,
    "B": potential_b,
}


def _check_kind(kind: str) -> Callable[[ca.SX, float | ca.SX, float], ca.SX]:
    try:
        return _POTENTIALS[kind]
    except KeyError:
        raise SwitchpotError(
            f"unknown unicycle potential {shown(kind)}; choose 'A' (3.15, to the bubble centre) or "
            "'B' (3.19, to heading 0 on the bubble's Y axis)."
        ) from None


def unicycle_reduced_gradient(U: ca.SX, c: ca.SX) -> ca.SX:
    """``S(c)^T dU/dc`` for the unicycle, ``S(c) = [[cos th, 0], [sin th, 0], [0, 1]]``.

    Equal to the polar ``S(p)^T dU/dp`` (Sec. 3.2) and to the world-frame ``S(q)^T dU/dq``: all
    three are the derivatives of ``U`` along "drive forward" and "turn".

    Parameters
    ----------
    U : casadi.SX
        Scalar expression of ``c``.
    c : casadi.SX
        Symbol ``[X, Y, theta]``, shape ``(3, 1)``.

    Returns
    -------
    casadi.SX
        ``[dU/dX cos th + dU/dY sin th, dU/dth]`` [1/m, 1/rad], shape ``(2, 1)``.
    """
    g = ca.gradient(U, c)
    return ca.vertcat(g[0] * ca.cos(c[2]) + g[1] * ca.sin(c[2]), g[2])


def unicycle_potential_cartesian(
    kind: Literal["A", "B"], gamma: float = 10.0, lam: float = 1.0
) -> ca.Function:
    """Controller A or B's potential as a function of the Cartesian bubble coordinates.

    Parameters
    ----------
    kind : {"A", "B"}
        (3.15) or (3.19).
    gamma : float, optional
        Orientation weight (Table 3.1: 10).
    lam : float, optional
        Switch constant (Table 3.1: 1).

    Returns
    -------
    casadi.Function
        ``(c[3], R) -> (U_inf, U_Sigma, reduced_gradient[2])``: ``c = [X, Y, theta]``,
        ``R`` [m], ``reduced_gradient = S(c)^T dU_inf/dc`` (finite at the centre).
    """
    build = _check_kind(kind)
    c, R = ca.SX.sym("c", 3), ca.SX.sym("R")
    U = build(c, R, gamma)
    return ca.Function(
        f"U_{kind}_cartesian",
        [c, R],
        [U, analytical_switch(U, lam), unicycle_reduced_gradient(U, c)],
        ["c", "R"],
        ["U_inf", "U_Sigma", "reduced_gradient"],
    )


def unicycle_potential(
    kind: Literal["A", "B"], gamma: float = 10.0, lam: float = 1.0
) -> ca.Function:
    """Controller A or B's potential as a function of the polar bubble coordinates.

    Parameters
    ----------
    kind : {"A", "B"}
        (3.15) or (3.19).
    gamma : float, optional
        Orientation weight (Table 3.1: 10).
    lam : float, optional
        Switch constant (Table 3.1: 1).

    Returns
    -------
    casadi.Function
        ``(p[3], R) -> (U_inf, U_Sigma)`` with ``p = [rho [m], phi [rad], theta [rad]]`` and
        ``R`` [m]. Its ``p``-gradient is finite everywhere in the bubble, ``rho = 0`` included.
    """
    build = _check_kind(kind)
    p, R = ca.SX.sym("p", 3), ca.SX.sym("R")
    U = build(bubble_cartesian_from_polar(p), R, gamma)
    return ca.Function(
        f"U_{kind}", [p, R], [U, analytical_switch(U, lam)], ["p", "R"], ["U_inf", "U_Sigma"]
    )


def polar_reduced_gradient(kind: Literal["A", "B"], gamma: float = 10.0) -> ca.Function:
    """``S(p)^T dU_inf/dp`` of controller A or B, finite at ``rho = 0``.

    Evaluated as ``S(c)^T dU_inf/dc`` at ``c = [rho cos phi, rho sin phi, theta]`` (equal where
    the polar form exists; see the module docstring).

    Parameters
    ----------
    kind : {"A", "B"}
        (3.15) or (3.19).
    gamma : float, optional
        Orientation weight.

    Returns
    -------
    casadi.Function
        ``(p[3], R) -> reduced_gradient[2]``: ``[cos(th-phi) dU/drho + sin(th-phi)/rho dU/dphi,
        dU/dtheta]`` [1/m, 1/rad].
    """
    build = _check_kind(kind)
    p, R, c = ca.SX.sym("p", 3), ca.SX.sym("R"), ca.SX.sym("c", 3)
    g = unicycle_reduced_gradient(build(c, R, gamma), c)
    g_of_p = ca.substitute(g, c, bubble_cartesian_from_polar(p))
    return ca.Function(
        f"reduced_gradient_{kind}", [p, R], [g_of_p], ["p", "R"], ["reduced_gradient"]
    )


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
