"""The unicycle's bubble potentials A (3.15) and B (3.19) (SPEC section 3, dissertation Ch. 3).

Apart from :mod:`switchpot.potentials` (the analytical switch, the generic radial potential and
the CasADi helpers every vehicle uses) because these potentials weigh the unicycle's heading:
they live in its bubble coordinates and are differentiated along its two motion directions.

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

and the only non-smooth factor left, ``rho`` itself, is :func:`~switchpot.potentials.safe_norm`:
``sqrt`` evaluated on a guarded argument, so automatic differentiation never forms
``1/sqrt(0)`` (the gradient of ``rho * (linear in X, Y)`` tends to zero at the centre, and that
is the value it gets there). The polar-coordinate functions map ``p -> c`` first (``rho
cos(phi)`` is smooth) and the polar reduced gradient ``S(p)^T dU/dp`` is evaluated as ``S(c)^T
dU/dc``: both are the derivatives of ``U`` along the robot's two motion directions (forward,
turning), so they are equal wherever the polar form is defined (``rho > 0``), and the Cartesian
one is also defined at ``rho = 0``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import casadi as ca

from switchpot.errors import SwitchpotError, shown
from switchpot.navigation.potentials import POTENTIAL_KINDS, potential_a, potential_b
from switchpot.potentials import analytical_switch

__all__ = [
    "POTENTIAL_KINDS",
    "bubble_cartesian_from_polar",
    "polar_null_space",
    "polar_reduced_gradient",
    "potential_a",
    "potential_b",
    "unicycle_potential",
    "unicycle_potential_cartesian",
    "unicycle_reduced_gradient",
]

# -- coordinates -----------------------------------------------------------------------------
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
