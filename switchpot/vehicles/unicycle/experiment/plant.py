"""The physical robot of the Sec. 3.6 loop (the plant), one compiled sample period at a time.

The unicycle behind a first-order wheel-speed loop that follows the speed set-points
(:func:`speed_loop_plant`) or, for the plant faults, the *dynamic* unicycle with its own
parameters and a torque limit behind that loop (:func:`dynamic_speed_loop_plant`); the model, and
how the loop copes with its lag, are in :mod:`switchpot.vehicles.unicycle.experiment`. Apart from
the loop because the plant is what the controller does not know: the loop only calls these
compiled functions, and nothing here reads the loop's settings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import casadi as ca

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import InvalidParameterError, shown
from switchpot.simulate import ClosedLoop, closed_loop

__all__ = ["dynamic_speed_loop_plant", "speed_loop_plant"]


def speed_loop_plant(sample_period: float, steps: int, time_constant: float) -> ClosedLoop:
    """The physical robot over one sample period: unicycle kinematics behind a speed loop.

    Parameters
    ----------
    sample_period : float
        [s].
    steps : int
        RK4 steps per period.
    time_constant : float
        ``T`` of the first-order speed loop [s]; 0 for exact set-point following (then the
        caller sets the state's speeds to the set-points at the start of the period).

    Returns
    -------
    ClosedLoop
        ``(x[5], setpoint[2]) -> (X[5, steps], U[2, steps], MON[0, steps], x_end[5])`` with
        ``x = [xc, yc, theta, v, thetadot]`` [m, m, rad, m/s, rad/s].
    """
    if not (math.isfinite(time_constant) and time_constant >= 0):
        raise InvalidParameterError(
            f"speed-loop time constant {shown(time_constant)} must be >= 0 s."
        )
    x, u = ca.SX.sym("x", 5), ca.SX.sym("setpoint", 2)
    if time_constant > 0:
        accel = (u - x[3:5]) / time_constant
    else:
        accel = ca.SX.zeros(2)
    xdot = ca.vertcat(x[3] * ca.cos(x[2]), x[3] * ca.sin(x[2]), x[4], accel)
    dynamics = ca.Function("plant", [x, u], [xdot])
    xs, setpoint = ca.SX.sym("x", 5), ca.SX.sym("theta", 2)
    passthrough = ca.Function("setpoint", [xs, setpoint], [setpoint])
    return closed_loop(dynamics, passthrough, sample_period / steps, steps)


def dynamic_speed_loop_plant(
    model: CompiledModel,
    sample_period: float,
    steps: int,
    time_constant: float,
    *,
    parameters: Mapping[str, float] | None = None,
    torque_limit: float | None = None,
) -> ClosedLoop:
    """The physical robot as the *dynamic* unicycle behind a wheel-speed loop (for faults).

    The loop is designed on the controller's (nominal) model: ``tau = B(q) S^T M S(q) (nu_sp -
    nu) / T``, so on the nominal model ``nu`` follows the set-point with the one time constant
    ``T`` of :func:`speed_loop_plant` (the unicycle has no velocity-dependent bias terms). The
    plant itself is ``model.parametric["dynamics"]`` with its own parameters, so a heavier
    robot answers more slowly, and ``|tau|_2`` can be clipped at ``torque_limit`` (the direction
    is kept, the norm is cut to exactly the limit).

    Parameters
    ----------
    model : CompiledModel
        The controller's compiled unicycle (nominal parameters).
    sample_period : float
        [s].
    steps : int
        RK4 steps per period.
    time_constant : float
        ``T`` of the speed loop [s], > 0.
    parameters : mapping of str to float, optional
        Plant parameters that differ from the model's, e.g. ``{"m": 19.11, "Iz": 0.413}`` (SI);
        passed to :meth:`~switchpot.codegen.compiled.CompiledModel.parameter_vector`.
    torque_limit : float, optional
        Actuator limit on ``|tau|_2`` [N m]; ``None`` for none.

    Returns
    -------
    ClosedLoop
        ``(x[5], setpoint[2]) -> (X[5, steps], TAU[2, steps], MON[1, steps], x_end[5])``: ``TAU``
        the applied wheel torques [N m], ``MON`` the commanded ``|tau|_2`` before clipping [N m],
        both at the start of each RK4 step.

    Raises
    ------
    InvalidParameterError
        ``T <= 0``, a non-positive or non-finite limit, an unknown or non-finite parameter.
    """
    if not (math.isfinite(time_constant) and time_constant > 0):
        raise InvalidParameterError(
            f"the dynamic plant's speed loop needs a time constant > 0 s, got "
            f"{shown(time_constant)}."
        )
    if torque_limit is not None and not (math.isfinite(torque_limit) and torque_limit > 0):
        raise InvalidParameterError(
            f"torque_limit = {shown(torque_limit)} must be finite and > 0 N m."
        )
    values = model.parameter_vector(**dict(parameters or {}))
    x, setpoint, u = ca.SX.sym("x", 5), ca.SX.sym("setpoint", 2), ca.SX.sym("u", 2)
    q, nu = x[:3], x[3:5]
    command = ca.mtimes(model.B(q), ca.mtimes(model.STMS(q), setpoint - nu)) / time_constant
    size = ca.norm_2(command)
    applied = command
    if torque_limit is not None:
        # size > limit > 0 in the clipped branch, so the division is safe
        applied = command * ca.if_else(size > torque_limit, torque_limit / size, 1.0)
    law = ca.Function("speed_loop", [x, setpoint], [applied])
    dynamics = ca.Function("plant", [x, u], [model.parametric["dynamics"](x, u, ca.DM(values))])
    monitor = ca.Function("monitor", [x, u, setpoint], [size])
    return closed_loop(dynamics, law, sample_period / steps, steps, monitor, ("tau_command",))
