"""The unicycle's controllers A (3.15) and B (3.19) and its kinematic law (3.26) (SPEC section 3,
dissertation Ch. 3).

They are the general law of :mod:`switchpot.control` (:func:`~switchpot.control.potential_law`,
which knows no vehicle) with the potentials of :mod:`switchpot.vehicles.unicycle.potentials`
composed with the bubble frame map (:func:`~switchpot.control.world_to_bubble`) and the damping
schedules of Table 3.1. Dissertation (3.12) writes the law with the polar ``S(p)^T dU/dp``; that
equals ``S(q)^T dU/dq`` of the world frame (both are ``U``'s derivatives along "drive forward"
and "turn"), so the law is evaluated in Cartesian form, which is also defined at the bubble
centre where the polar ``S(p)`` is singular.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import casadi as ca

from switchpot.control import kinematic_law
from switchpot.errors import SwitchpotError, shown
from switchpot.navigation.controller import BubbleController, bubble_controller, bubble_damping
from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1, BubbleControlParameters
from switchpot.navigation.potentials import bubble_potential
from switchpot.navigation.vehicle import PlanarVehicle, planar_vehicle
from switchpot.vehicles.unicycle.gains import default_unicycle

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "UnicycleController",
    "unicycle_bubble_potential",
    "unicycle_controller",
    "unicycle_damping",
    "unicycle_kinematic_law",
]


def _vehicle(model: CompiledModel | None, parameters: BubbleControlParameters) -> PlanarVehicle:
    model = default_unicycle() if model is None else model
    return planar_vehicle(model, radius=parameters.Ri)


def unicycle_bubble_potential(kind: Literal["A", "B"], gamma: float = 10.0) -> ca.Function:
    """Potential A (3.15) or B (3.19) as a function of the world configuration.

    Parameters
    ----------
    kind : {"A", "B"}
    gamma : float, optional
        Orientation weight (Table 3.1: 10).

    Returns
    -------
    casadi.Function
        ``(q[3], bubble[4]) -> U_inf`` with ``bubble = [x0, y0, angle, R]`` (see
        :class:`BubbleFrame`); gradient finite at the bubble centre.
    """
    if kind not in ("A", "B"):
        raise SwitchpotError(f"unknown unicycle controller {shown(kind)}; choose 'A' or 'B'.")
    return bubble_potential(kind, _vehicle(None, UNICYCLE_CONTROL_TABLE_3_1), gamma)


def unicycle_damping(
    kind: Literal["A", "B"], parameters: BubbleControlParameters = UNICYCLE_CONTROL_TABLE_3_1
) -> ca.Function:
    """Table 3.1's damping schedule ``alpha_hat`` as a function of the world configuration.

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional

    Returns
    -------
    casadi.Function
        ``(q[3], bubble[4]) -> alpha_hat`` in ``(0, alpha_hat_m]``.
    """
    return bubble_damping(kind, _vehicle(None, parameters), parameters)


#: Controller A or B of Ch. 3: :class:`~switchpot.navigation.controller.BubbleController` built
#: for the unicycle (state ``[xc, yc, theta, v, thetadot]``, input ``[tau_r, tau_l]``).
UnicycleController = BubbleController


def unicycle_controller(
    kind: Literal["A", "B"],
    parameters: BubbleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    model: CompiledModel | None = None,
) -> BubbleController:
    """Build controller A or B of Ch. 3 on the general law.

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional
        Default Table 3.1.
    model : CompiledModel, optional
        The compiled unicycle; default :func:`~switchpot.vehicles.unicycle.gains.default_unicycle`
        (``switchpot.codegen.compile(models.get("unicycle"))``).

    Returns
    -------
    UnicycleController
        :class:`~switchpot.navigation.controller.BubbleController` of the unicycle.
    """
    return bubble_controller(kind, _vehicle(model, parameters), parameters)


def unicycle_kinematic_law(
    kind: Literal["A", "B"],
    parameters: BubbleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    model: CompiledModel | None = None,
) -> ca.Function:
    """Kinematic controller (3.26) with potential A or B.

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional
        Uses ``gamma``, ``lam``.
    model : CompiledModel, optional
        The compiled unicycle (for ``S(q)``).

    Returns
    -------
    casadi.Function
        ``(q[3], params[6]) -> [v, thetadot]`` [m/s, rad/s] with
        ``params = [kv, kw, x0, y0, angle, R]``; ``kv, kw`` from
        :func:`switchpot.vehicles.unicycle.gains.kinematic_gains` and
        :func:`switchpot.vehicles.unicycle.gains.unicycle_speed_suprema` keep ``|v| <= v_m``,
        ``|thetadot| <= w_m`` in the bubble (3.29).
    """
    model = default_unicycle() if model is None else model
    return kinematic_law(
        model, unicycle_bubble_potential(kind, parameters.gamma), lam=parameters.lam
    )
