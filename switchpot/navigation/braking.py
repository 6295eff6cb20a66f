"""Remark 2.2: brake a start that is too fast for its first bubble, with the torque bound held.

The dissertation assumes that the robot enters its first bubble slowly enough for (2.34) and
(2.46) (and (2.24)); otherwise "brakes are applied till the speeds are reduced to the point where
the feasibility conditions are met". This module is that brake, for any fully actuated reduced
model: :func:`braking_law` and its closed loop :func:`braking_loop`
(:class:`~switchpot.navigation.navigator.Navigator` runs it with
``NavigationSettings(fast_start="brake")``), and :class:`BrakingRecord`, what the certificate
says about the braking phase.

The law is ``tau = -tau_b B(q) M nu / max(|B(q) M nu|_2, tau_b dt)`` with ``B = (S^T E)^{-1}``
and ``M = S^T M S`` the reduced inertia: then ``S^T E tau = -k M nu`` with ``k = tau_b /
max(|B M nu|, tau_b dt) > 0``, so for a model whose reduced dynamics are ``M nudot + C nu =
S^T E tau`` with ``Mdot - 2C`` skew (no drift, no potential forces) ``dU_KE/dt = nu^T S^T E tau
= -k nu^T M nu < 0`` whenever ``nu != 0``, and ``|tau|_2 <= tau_b`` by construction. Weighting
by ``M`` (rather than ``tau ~ -B nu``) slows every speed at the same rate ``k`` (the unicycle
stops along its path): the floor ``tau_b dt`` makes ``k = 1/dt`` near rest for every mode, so RK4
(``dt k = 1``) integrates the stop without the chattering a unit vector would cause at rest, and
a vehicle with one light mode (the tricycle's steering, ``2 mu = 0.02``) still brakes its heavy
ones hard. Whether ``dU_KE/dt < 0`` really holds along the law is checked on the model's own
compiled functions (:func:`kinetic_energy_rate`), not assumed.
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from switchpot.certificates import Check
from switchpot.simulate import ClosedLoop, closed_loop

__all__ = [
    "BRAKE_TORQUE_FRACTION",
    "BrakingRecord",
    "braking_law",
    "braking_loop",
    "kinetic_energy_rate",
]

#: The brake's torque bound as a fraction of ``|tau|max``: the same headroom as the default
#: ``kp_fraction`` leaves below the torque-limited end of the ``Kp`` interval.
BRAKE_TORQUE_FRACTION = 0.95


def braking_law(model, n: int, tau_max: float, dt: float) -> ca.Function:
    """The brake ``tau = -tau_b B(q) M(q) nu / max(|B(q) M(q) nu|_2, tau_b dt)`` (``M = S^T M
    S``) as a controller of :func:`~switchpot.simulate.closed_loop`.

    Parameters
    ----------
    model : CompiledModel
        Fully actuated reduced model (has ``B(q)`` and ``STMS(q)``), state ``x = [q (n); nu
        (m)]``.
    n : int
        Number of configuration coordinates.
    tau_max : float
        ``|tau|max`` [N m]; the brake uses ``tau_b = BRAKE_TORQUE_FRACTION tau_max``.
    dt : float
        The RK4 step [s] (near rest the law damps every speed at the rate ``1/dt``).

    Returns
    -------
    casadi.Function
        ``(x[nx], theta[1]) -> tau[nu]``; ``theta`` is unused (a closed loop's controller has
        parameters; pass ``0``).
    """
    x = ca.SX.sym("x", model.nx)
    theta = ca.SX.sym("theta", 1)
    q, nu = x[:n], x[n:]
    tau_b = BRAKE_TORQUE_FRACTION * tau_max
    push = model.B(q) @ (model.STMS(q) @ nu)
    tau = -tau_b * push / ca.fmax(ca.norm_2(push), tau_b * dt)
    return ca.Function("brake", [x, theta], [tau], ["x", "theta"], ["tau"])


def kinetic_energy(model, n: int) -> ca.Function:
    """``U_KE = 1/2 nu^T S^T M S nu`` [J] as ``(x[nx]) -> U_KE`` (the model's ``STMS``; ``n``
    configuration coordinates)."""
    x = ca.SX.sym("x", model.nx)
    q, nu = x[:n], x[n:]
    return ca.Function("U_KE", [x], [0.5 * ca.dot(nu, model.STMS(q) @ nu)], ["x"], ["U_KE"])


def kinetic_energy_rate(model, n: int, law: ca.Function) -> ca.Function:
    """``dU_KE/dt = dU_KE/dx . f(x, law(x, 0))`` along the model's own compiled dynamics.

    Parameters
    ----------
    model : CompiledModel
    n : int
        Number of configuration coordinates.
    law : casadi.Function
        ``(x, theta) -> tau``, e.g. :func:`braking_law`.

    Returns
    -------
    casadi.Function
        ``(x[nx]) -> dU_KE/dt`` [W].
    """
    x = ca.SX.sym("x", model.nx)
    U = kinetic_energy(model, n)(x)
    xdot = model.dynamics(x, law(x, 0.0))
    return ca.Function("U_KE_rate", [x], [ca.jtimes(U, x, xdot)], ["x"], ["U_KE_rate"])


def braking_loop(model, n: int, law: ca.Function, dt: float, steps: int) -> ClosedLoop:
    """The brake's closed loop over one decision period, monitoring ``|tau|_2``, ``U_KE`` and
    ``V = U_KE`` (the brake's own Lyapunov function: no potential), like
    :meth:`~switchpot.navigation.navigator.Navigator.loop`.

    Parameters
    ----------
    model : CompiledModel
    n : int
        Number of configuration coordinates.
    law : casadi.Function
        :func:`braking_law`.
    dt : float
        RK4 step [s].
    steps : int
        Steps per decision period.

    Returns
    -------
    ClosedLoop
    """
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    theta = ca.SX.sym("theta", 1)
    U_KE = kinetic_energy(model, n)(x)
    monitor = ca.Function("monitor", [x, u, theta], [ca.vertcat(ca.norm_2(u), U_KE, U_KE)])
    return closed_loop(model.dynamics, law, dt, steps, monitor, ("tau_norm", "U_KE", "V"))


@dataclasses.dataclass(frozen=True)
class BrakingRecord:
    """The braking phase of a run (Remark 2.2), measured on its samples.

    Attributes
    ----------
    time : float
        Braking time: from the start to the switch into the first bubble [s].
    distance : float
        Path length of the reference point while braking [m].
    start_kinetic_ratio : float
        The start's own ``U_KE / U_KE_max`` (may exceed 1: the certificate's kinetic-energy
        check applies from the first switch on; this entry reports the start).
    switch_kinetic_ratio : float
        ``U_KE / U_KE_max`` at the switch into the first bubble.
    max_torque_ratio : float
        ``max |tau|_2 / |tau|max`` while braking (<= ``BRAKE_TORQUE_FRACTION`` by construction).
    min_clearance : float
        Smallest clearance of the robot's disc while braking [m].
    max_kinetic_increase : float
        Largest relative increase of ``U_KE`` between consecutive braking samples (integration
        error only: the law lowers ``U_KE``).
    kinetic_tolerance : float
        The tolerance of ``max_kinetic_increase``.
    decisions : int
        Braking decision periods.
    """

    time: float
    distance: float
    start_kinetic_ratio: float
    switch_kinetic_ratio: float
    max_torque_ratio: float
    min_clearance: float
    max_kinetic_increase: float
    kinetic_tolerance: float
    decisions: int

    @property
    def check(self) -> Check:
        """``U_KE`` never rose while braking (a named check of the certificate)."""
        return Check(
            "braking_energy",
            self.max_kinetic_increase,
            self.kinetic_tolerance,
            self.max_kinetic_increase <= self.kinetic_tolerance,
            "",
            "U_KE never rose while braking before the first bubble (relative increase)",
        )

    def as_dict(self) -> dict[str, float | int]:
        return dataclasses.asdict(self)
