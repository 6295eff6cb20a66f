"""Hover trim of the hover-mode helicopter (SPEC section 8, Fig. 5.4).

Everything here works on a :class:`switchpot.codegen.CompiledModel` (CasADi functions), never on
sympy.
The trim is the steady hover ``R f_b + m g e3 = 0``, ``tau_b = 0`` at ``v = 0``,
``Omega = 0``: six equations in ``(Tm, Tt, a, b, roll, pitch)`` for a given yaw.

Roll and pitch are Euler angles (yaw about z, then pitch about y', then roll about x'', as in
Fig. 5.4), used only to parametrise the unknown attitude of the trim: nothing meant for control
reads them. The controllers use :attr:`HoverTrim.R`.

Apart from the controller, which only reads the trim (the warm start of its HLC), so that the
trim can be solved and reported on its own (Table 5.1 in ``switchpot.figures``).
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
from scipy import optimize

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import TrimError, shown

#: Compiled functions the trim needs from the model.
REQUIRED_FUNCTIONS = ("body_force", "body_torque")


@dataclasses.dataclass(frozen=True, eq=False)
class HoverTrim:
    """Steady hover inputs and attitude.

    Attributes
    ----------
    Tm, Tt : float
        Main and tail rotor thrusts [N], both positive.
    a, b : float
        Longitudinal and lateral flapping angles [rad], in ``(-pi/2, pi/2)``.
    roll, pitch : float
        Body roll about x'' and pitch about y' [rad] (ZYX Euler angles, for reporting only).
    yaw : float
        Heading the trim was computed for [rad].
    R : numpy.ndarray
        Body-to-NED rotation at trim, shape ``(3, 3)``, read-only.
    residual : float
        Max-norm of the trim equations at the solution [N or N m].
    """

    Tm: float
    Tt: float
    a: float
    b: float
    roll: float
    pitch: float
    yaw: float
    R: np.ndarray
    residual: float

    @property
    def inputs(self) -> np.ndarray:
        """``u = [Tm, Tt, a, b]``, shape ``(4,)`` [N, N, rad, rad]."""
        return np.array([self.Tm, self.Tt, self.a, self.b])

    def state(
        self, position: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> np.ndarray:
        """The hover state ``[p, v = 0, R column-major, Omega = 0]``, shape ``(18,)``.

        Parameters
        ----------
        position : array_like, shape (3,)
            NED position of the centre of mass [m].
        """
        p = np.asarray(position, dtype=float).reshape(3)
        return np.concatenate([p, np.zeros(3), self.R.ravel(order="F"), np.zeros(3)])


def _rotation_zyx(yaw: float, pitch: ca.MX, roll: ca.MX) -> ca.MX:
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp_ = ca.cos(pitch), ca.sin(pitch)
    cr, sr = ca.cos(roll), ca.sin(roll)
    Rz = ca.MX(np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]]))
    Ry = ca.vertcat(ca.horzcat(cp, 0, sp_), ca.horzcat(0, 1, 0), ca.horzcat(-sp_, 0, cp))
    Rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cr, -sr), ca.horzcat(0, sr, cr))
    return ca.mtimes([Rz, Ry, Rx])


def _wrap(angle: float) -> float:
    """``angle`` in ``(-pi, pi]``."""
    return float(math.pi - (math.pi - angle) % (2.0 * math.pi))


def hover_trim(
    compiled: CompiledModel,
    yaw: float = 0.0,
    *,
    tol: float = 1e-9,
    max_tilt: float = math.radians(30.0),
) -> HoverTrim:
    """Solve for the steady hover of the compiled helicopter at heading ``yaw``.

    Unknowns ``z = (Tm, Tt, a, b, roll, pitch)`` solve ``R(yaw, pitch, roll) f_b(u) + m g e3 = 0``
    and ``tau_b(u) = 0`` (``u = [Tm, Tt, a, b]``), with ``f_b`` and ``tau_b`` the model's
    compiled ``body_force`` and ``body_torque`` and ``m, g`` its baked parameter values. The
    Jacobian comes from CasADi, so Powell's hybrid method converges to machine precision.

    Parameters
    ----------
    compiled : CompiledModel
        ``switchpot.codegen.compile(models.get("helicopter", ...))``.
    yaw : float, optional
        Heading [rad]. Roll, pitch and the inputs do not depend on it.
    tol : float, optional
        Largest accepted residual of the six equations [N, N m].
    max_tilt : float, optional
        Largest accepted angle between body z and the downward vertical [rad]. The equations
        also have roots in which the helicopter lies on its side and the tail rotor carries the
        weight; those are not a hover.

    Returns
    -------
    HoverTrim

    Raises
    ------
    TrimError
        The model lacks ``body_force``/``body_torque`` or the parameters ``m``, ``g``; ``yaw``
        is not finite; no solution within ``tol``; or the solution is inverted or tilted by more
        than ``max_tilt``.
    """
    missing = [f for f in REQUIRED_FUNCTIONS if f not in compiled.functions]
    missing += [p for p in ("m", "g") if p not in compiled.parameter_names]
    if missing:
        raise TrimError(
            f"model {shown(compiled.name)} has no {missing}; hover_trim needs the compiled "
            "helicopter (codegen.compile(models.get('helicopter')))."
        )
    if not math.isfinite(yaw):
        raise TrimError(f"yaw = {shown(yaw)} is not finite; give a heading in radians.")
    params = dict(zip(compiled.parameter_names, compiled.parameter_values, strict=True))
    weight = float(params["m"] * params["g"])

    z = ca.MX.sym("z", 6)
    u = z[0:4]
    R = _rotation_zyx(float(yaw), pitch=z[5], roll=z[4])
    f_b = compiled.functions["body_force"](u)
    tau_b = compiled.functions["body_torque"](u)
    residual = ca.vertcat(ca.mtimes(R, f_b) + ca.DM([0.0, 0.0, weight]), tau_b)
    equations = ca.Function("hover_trim", [z], [residual, ca.jacobian(residual, z)])
    attitude = ca.Function("hover_attitude", [z], [R])

    def fun(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, J = equations(x)
        return np.asarray(r, dtype=float).ravel(), np.asarray(J, dtype=float)

    # Start from level hover with the main thrust carrying the weight; the tail thrust starts
    # well away from 0, where |Tt| has a kink.
    z0 = np.array([weight, 0.05 * weight, 0.0, 0.0, 0.0, 0.0])
    sol = optimize.root(fun, z0, jac=True, method="hybr", options={"xtol": 1e-14})
    x = sol.x
    if not np.all(np.isfinite(x)) or np.abs(fun(x)[0]).max() > tol:
        # A Levenberg-Marquardt polish from wherever hybr stopped rescues near-misses.
        lm = optimize.least_squares(
            lambda y: fun(y)[0],
            x if np.all(np.isfinite(x)) else z0,
            jac=lambda y: fun(y)[1],
            method="lm",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        x = lm.x
    worst = float(np.abs(fun(x)[0]).max()) if np.all(np.isfinite(x)) else math.inf
    if not worst <= tol:
        raise TrimError(
            f"hover trim of {shown(compiled.name)} at yaw = {shown(yaw)} rad did "
            "not converge: largest "
            f"residual {worst:.3g} > tol = {tol:.3g} ({sol.message}). Check the parameters "
            "(can the rotors carry m g and balance the torques?) or loosen tol."
        )
    Tm, Tt, a, b, roll, pitch = (float(v) for v in x)
    a, b, roll, pitch = (_wrap(v) for v in (a, b, roll, pitch))
    # G(a + pi, pi - b) = G(a, b): pick the representative with |a| <= pi/2.
    if abs(a) > math.pi / 2:
        a, b = _wrap(a - math.copysign(math.pi, a)), _wrap(math.pi - b)
    x_final = np.array([Tm, Tt, a, b, roll, pitch])
    R_trim = np.array(attitude(x_final), dtype=float)
    tilt = math.acos(max(-1.0, min(1.0, float(R_trim[2, 2]))))
    if abs(b) >= math.pi / 2 or tilt > max_tilt:
        raise TrimError(
            f"hover trim of {shown(compiled.name)} converged to a root that is not a hover (a = "
            f"{a:.3g}, b = {b:.3g}, roll = {roll:.3g}, pitch = {pitch:.3g} rad, tilt "
            f"{math.degrees(tilt):.1f} deg > max_tilt = {math.degrees(max_tilt):.1f} deg); "
            "check the lever arms and rotor torque coefficients (can the tail rotor balance "
            "the main-rotor torque?)."
        )
    R_trim.setflags(write=False)
    # The model uses |Tm|, |Tt|: a negative root is the same physical trim.
    return HoverTrim(
        Tm=abs(Tm),
        Tt=abs(Tt),
        a=a,
        b=b,
        roll=roll,
        pitch=pitch,
        yaw=float(yaw),
        R=R_trim,
        residual=float(np.abs(fun(x_final)[0]).max()),
    )
