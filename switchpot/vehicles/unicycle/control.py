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

import dataclasses
from typing import TYPE_CHECKING, Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.bounds import B_norm_m, GainInterval, gain_interval, mu
from switchpot.control import (
    BubbleFrame,
    _world_to_bubble_sx,
    kinematic_law,
    lyapunov_function,
    potential_law,
)
from switchpot.errors import SwitchpotError, shown
from switchpot.vehicles.unicycle.gains import (
    UNICYCLE_CONTROL_TABLE_3_1,
    UnicycleControlParameters,
    default_unicycle,
    unicycle_chi_m,
)
from switchpot.vehicles.unicycle.potentials import potential_a, potential_b

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "UnicycleController",
    "unicycle_bubble_potential",
    "unicycle_controller",
    "unicycle_damping",
    "unicycle_kinematic_law",
]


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
    build = potential_a if kind == "A" else potential_b
    q, b = ca.SX.sym("q", 3), ca.SX.sym("bubble", 4)
    U = build(_world_to_bubble_sx(q, b), b[3], gamma)
    return ca.Function(f"U_{kind}", [q, b], [U], ["q", "bubble"], ["U_inf"])


def unicycle_damping(
    kind: Literal["A", "B"], parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1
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
    q, b = ca.SX.sym("q", 3), ca.SX.sym("bubble", 4)
    alpha = parameters.alpha_hat(kind, _world_to_bubble_sx(q, b), b[3])
    return ca.Function(f"alpha_hat_{kind}", [q, b], [alpha], ["q", "bubble"], ["alpha_hat"])


@dataclasses.dataclass(frozen=True, eq=False)
class UnicycleController:
    """Controller A or B of Ch. 3: the general law with a unicycle bubble potential.

    Attributes
    ----------
    kind : str
        ``"A"`` (3.15) or ``"B"`` (3.19).
    parameters : UnicycleControlParameters
    model : CompiledModel
        The unicycle, state ``x = [xc, yc, theta, v, thetadot]``, input ``[tau_r, tau_l]``.
    potential : casadi.Function
        ``(q, bubble[4]) -> U_inf``.
    damping : casadi.Function
        ``(q, bubble[4]) -> alpha_hat``.
    law : casadi.Function
        ``(x[5], params[5]) -> tau[2]`` [N m], ``params = [Kp, x0, y0, angle, R]``.
    lyapunov : casadi.Function
        ``(x, params) -> (V, U_Sigma, U_KE)``.
    """

    kind: str
    parameters: UnicycleControlParameters
    model: CompiledModel
    potential: ca.Function
    damping: ca.Function
    law: ca.Function
    lyapunov: ca.Function

    def params(self, Kp: float, bubble: BubbleFrame) -> np.ndarray:
        """The law's parameter vector ``[Kp, x0, y0, angle, R]``.

        Parameters
        ----------
        Kp : float
            Proportional gain [J], inside :meth:`gain_interval`.
        bubble : BubbleFrame

        Returns
        -------
        numpy.ndarray
            Shape ``(5,)``.
        """
        return np.concatenate([[float(Kp)], bubble.vector()])

    @property
    def B_norm(self) -> float:
        """``|B|_m`` (constant for the unicycle: ``max(rw/sqrt2, rw/(sqrt2 bw))``)."""
        return B_norm_m(self.model, np.zeros(3))

    @property
    def mu(self) -> float:
        """Half the smallest eigenvalue of ``S^T M S = diag(m, Iz)``: ``min(m, Iz)/2``."""
        return mu(self.model, np.zeros(3))

    def chi_m(self, R: float) -> float:
        """``chi_m`` (2.45) of this controller in a bubble of free radius ``R`` [m] (cached)."""
        return unicycle_chi_m(self.kind, self.parameters, R=float(R), model=self.model).value

    def gain_interval(self, x: ArrayLike, bubble: BubbleFrame) -> GainInterval:
        """The ``Kp`` interval for state ``x`` in ``bubble`` ((2.24), (2.33), (2.45)).

        Parameters
        ----------
        x : array_like
            ``[xc, yc, theta, v, thetadot]`` in the world.
        bubble : BubbleFrame

        Returns
        -------
        GainInterval
            Call ``.pick()`` for a gain, ``.require()`` to raise
            :class:`switchpot.errors.InfeasibleGainError` when it is empty.
        """
        x = np.asarray(x, dtype=float).ravel()
        _, U_sigma, U_KE = self.lyapunov(x, self.params(0.0, bubble))
        return gain_interval(
            float(U_sigma),
            float(U_KE),
            U_KE_max=self.parameters.U_KE_max,
            tau_max=self.parameters.tau_max,
            B_norm=self.B_norm,
            chi_m=self.chi_m(bubble.R),
        )


def unicycle_controller(
    kind: Literal["A", "B"],
    parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    model: CompiledModel | None = None,
) -> UnicycleController:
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
    """
    model = default_unicycle() if model is None else model
    potential = unicycle_bubble_potential(kind, parameters.gamma)
    damping = unicycle_damping(kind, parameters)
    return UnicycleController(
        kind=kind,
        parameters=parameters,
        model=model,
        potential=potential,
        damping=damping,
        law=potential_law(
            model, potential, lam=parameters.lam, alpha_hat=damping, name=f"controller_{kind}"
        ),
        lyapunov=lyapunov_function(model, potential, lam=parameters.lam),
    )


def unicycle_kinematic_law(
    kind: Literal["A", "B"],
    parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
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
