"""The bubble potentials A (3.15) and B (3.19) of Ch. 3, for any planar vehicle (SPEC sections 2
and 3).

In a bubble's frame (centre and X axis, :class:`~switchpot.control.BubbleFrame`) the vehicle's
position and heading are the *Cartesian bubble coordinates* ``c = [X, Y, theta]`` (the heading
measured from the bubble's X axis, wrapped to ``(-pi, pi]``), ``R = Ro - Ri`` is the radius free
for the position and ``eps = rho / R``:

- A: ``eps^2 / (1 - eps^2) + gamma eps^2 sin^2((theta - phi)/2)``, to the bubble's centre;
- B: ``eps^2 / (1 - eps^2) + gamma sin^2(theta / 4)``, to heading 0 on the bubble's Y axis.

:func:`potential_a` and :func:`potential_b` are these in ``c`` (the unicycle's own, Ch. 3; its
polar forms and Fig. 3.x helpers stay in :mod:`switchpot.vehicles.unicycle.potentials`).
:func:`bubble_potential` composes them with a :class:`~switchpot.navigation.vehicle.
PlanarVehicle`'s coordinates (the generalisation of Sec. 2.3 to any fully actuated planar
vehicle):

- the heading is the *steered heading*, the heading plus every steering coordinate (the
  heading of the steered wheel), so that the steering input turns what the potential weighs;
- every other coordinate ``q_j`` (a steering angle) gets a barrier term
  ``w e^2 / (1 - e^2)``, ``e = (q_j - rest_j) / spread_j``: it draws ``q_j`` to its rest value,
  and since the containment condition (2.24) keeps ``U_Sigma < 1`` for the whole run, it also
  certifies ``|q_j - rest_j| < spread_j`` (the steering never reaches its singularity). With a
  free fraction ``f`` (the tricycle's 0.6) it is ``w s^3 / (1 - e^2)``, ``s = max(0, e^2 -
  f^2) / (1 - f^2)``: no pull while ``|e| < f`` (a steered vehicle at the goal needs its whole
  steering range to turn its steered wheel), twice differentiable where it starts (with a
  kink there RK4 lost its order, and ``V`` rose by 5e-5 of itself within a bubble);
- controller A of a steered vehicle faces the centre (:func:`potential_a_forward`): it drives
  forward into it instead of reversing, which would jack-knife its steering; its controller B
  has a smooth heading term (:func:`potential_b_smooth`), without (3.19)'s kink at ``+-pi``.

For ``q = [x, y, theta]`` (the unicycle) the potentials are exactly (3.15) and (3.19), built
from the same elements of ``q`` in the same order, so the same numbers to the last bit.

Finite gradients at the centre: A's ``rho cos(theta - phi)`` is written ``X cos theta + Y sin
theta`` and ``rho`` is :func:`~switchpot.potentials.safe_norm`, so automatic differentiation
never forms ``1/sqrt(0)`` at the bubble centre, where controller A converges.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import casadi as ca

from switchpot.control import _world_to_bubble_sx
from switchpot.navigation.parameters import check_kind
from switchpot.navigation.vehicle import PlanarVehicle
from switchpot.potentials import radial_potential, safe_norm, wrap_angle

__all__ = [
    "POTENTIAL_KINDS",
    "bubble_potential",
    "centred_potential",
    "potential_a",
    "potential_a_forward",
    "potential_b",
    "potential_b_smooth",
    "steered_pose",
]

#: Names of the bubble potentials: ``"A"`` (3.15, converges to the centre) and ``"B"`` (3.19,
#: converges to heading 0 on the bubble's Y axis).
POTENTIAL_KINDS: tuple[str, ...] = ("A", "B")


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


# -- any planar vehicle -----------------------------------------------------------------------
def steered_pose(vehicle: PlanarVehicle, q: ca.SX) -> ca.SX:
    """``[x, y, heading + sum(steering)]`` of configuration ``q``, ``(x, y)`` the reference point
    (for a unicycle the elements of ``q`` itself).

    Parameters
    ----------
    vehicle : PlanarVehicle
    q : casadi.SX
        Configuration, shape ``(n, 1)``.

    Returns
    -------
    casadi.SX
        Shape ``(3, 1)`` [m, m, rad].
    """
    lay = vehicle.layout
    x, y, heading = q[lay.position[0]], q[lay.position[1]], q[lay.heading]
    if vehicle.offset:
        x = x + vehicle.offset * ca.cos(heading)
        y = y + vehicle.offset * ca.sin(heading)
    for j in vehicle.steering:
        heading = heading + q[j]
    return ca.vertcat(x, y, heading)


def _rest_terms(vehicle: PlanarVehicle, q: ca.SX) -> ca.SX | float:
    total: ca.SX | float = 0.0
    free2 = vehicle.free**2
    for j, rest, spread in zip(vehicle.layout.others, vehicle.rest, vehicle.spread, strict=True):
        e2 = ((q[j] - rest) / spread) ** 2
        if free2 == 0.0:
            total = total + vehicle.rest_weight * e2 / (1 - e2)
        else:  # no pull while |e| < free; C^2 where the barrier starts (RK4 keeps its order)
            s = ca.fmax(e2 - free2, 0) / (1 - free2)
            total = total + vehicle.rest_weight * s**3 / (1 - e2)
    return total


def potential_a_forward(c: ca.SX, R: float | ca.SX, gamma: float = 10.0) -> ca.SX:
    """Controller A's potential with the heading term turned round, for a steered vehicle:
    ``eps^2 / (1 - eps^2) + gamma eps^2 cos^2((theta - phi)/2)``, lowest when the vehicle
    *faces* the centre, so it drives forward into it.

    (3.15) is lowest facing away, and a unicycle reverses into the centre as well as it drives
    forward; a steered vehicle reversing pushes its steered wheel ahead of it, and its steering
    angle grows (it jack-knifes) instead of settling. With ``theta -> theta + pi`` the two
    potentials map onto each other, so Prop. 3.1's convergence carries over.

    Parameters
    ----------
    c : casadi.SX
        ``[X [m], Y [m], theta [rad]]`` in the bubble frame, shape ``(3, 1)``.
    R : float or casadi.SX
        Free radius [m].
    gamma : float, optional
        Orientation weight.

    Returns
    -------
    casadi.SX
        ``U_inf``, scalar.
    """
    # cos^2((th - phi)/2) = sin^2((th + pi - phi)/2): (3.15) of the vehicle turned round
    return potential_a(ca.vertcat(c[0], c[1], c[2] + ca.pi), R, gamma)


def potential_b_smooth(c: ca.SX, R: float | ca.SX, gamma: float = 10.0) -> ca.SX:
    """Controller B's potential with a smooth heading term, for a steered vehicle:
    ``eps^2 / (1 - eps^2) + gamma sin^2(theta / 2)``.

    (3.19)'s ``sin^2(theta / 4)`` of the wrapped heading has a kink at ``theta = +-pi``. A
    unicycle seldom crosses it inside a bubble; a reversing tricycle's steered heading does, and
    the RK4 step that straddles it made ``V`` rise by up to 5e-5 of itself (1e-5 still at a
    quarter of the step: the error is of the kink, first order in the step). ``sin^2(theta/2)``
    is smooth and 2 pi-periodic, lowest at ``theta = 0`` as (3.19); its one other critical point,
    ``theta = pi``, is a maximum of the heading term.

    Parameters
    ----------
    c : casadi.SX
        ``[X [m], Y [m], theta [rad]]`` in the bubble frame, shape ``(3, 1)``.
    R : float or casadi.SX
        Free radius [m].
    gamma : float, optional
        Orientation weight.

    Returns
    -------
    casadi.SX
        ``U_inf``, scalar.
    """
    return radial_potential(ca.vertcat(c[0], c[1]), R) + gamma * ca.sin(c[2] / 2) ** 2


def _build(kind: str, vehicle: PlanarVehicle, c: ca.SX, q: ca.SX, R: ca.SX, gamma: float):
    build = _POTENTIALS[check_kind(kind)]
    if vehicle.steering:
        build = potential_a_forward if kind == "A" else potential_b_smooth
    U = build(c, R, gamma)
    return U + _rest_terms(vehicle, q) if vehicle.layout.others else U


def bubble_potential(
    kind: Literal["A", "B"], vehicle: PlanarVehicle, gamma: float = 10.0
) -> ca.Function:
    """Potential A or B of ``vehicle`` as a function of its configuration and the bubble.

    Parameters
    ----------
    kind : {"A", "B"}
    vehicle : PlanarVehicle
    gamma : float, optional
        Orientation weight (Table 3.1: 10).

    Returns
    -------
    casadi.Function
        ``(q[n], bubble[4]) -> U_inf`` with ``bubble = [x0, y0, angle, R]``; gradient finite at
        the bubble centre.
    """
    q, b = ca.SX.sym("q", vehicle.n), ca.SX.sym("bubble", 4)
    c = _world_to_bubble_sx(steered_pose(vehicle, q), b)
    U = _build(kind, vehicle, c, q, b[3], gamma)
    return ca.Function(f"U_{kind}", [q, b], [U], ["q", "bubble"], ["U_inf"])


def centred_potential(
    kind: Literal["A", "B"], vehicle: PlanarVehicle, gamma: float = 10.0
) -> ca.Function:
    """Potential A or B in the bubble centred at the origin with its X axis along the world's
    (the frame map is the identity): what ``chi_m`` is maximised over.

    Parameters
    ----------
    kind : {"A", "B"}
    vehicle : PlanarVehicle
    gamma : float, optional

    Returns
    -------
    casadi.Function
        ``(q[n], R) -> U_inf``.
    """
    q, R = ca.SX.sym("q", vehicle.n), ca.SX.sym("R")
    U = _build(kind, vehicle, steered_pose(vehicle, q), q, R, gamma)
    return ca.Function(f"U_{kind}", [q, R], [U])
