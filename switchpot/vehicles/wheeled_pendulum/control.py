"""The wheeled pendulum's control laws as CasADi functions (Secs. 4.4-4.6, SPEC 5).

The compiled model (:func:`compiled_pendulum`) and its pitch zero, ``f_ss`` and its inverse (scipy
for one value; an unrolled safeguarded Newton iteration inside compiled loops), the velocity and
position laws of the augmented state ``xa = [x (7), alpha_r]`` (its indices are defined here) and
the plant and augmented dynamics that close the loop. Everything here builds symbolic functions
once; the loops that run them and the decisions between their calls are
:mod:`~switchpot.vehicles.wheeled_pendulum.simulation`. The design choices are those of the package
docstring (:mod:`switchpot.vehicles.wheeled_pendulum`).
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np
from scipy import optimize

from switchpot import codegen
from switchpot.codegen.compiled import CompiledModel
from switchpot.models import wheeled_pendulum_feedback as feedback
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1, WheeledPendulumParameters
from switchpot.potentials import safe_norm, wrap_angle
from switchpot.two_time_scale import TwoLevelController
from switchpot.vehicles.wheeled_pendulum.gains import (
    LowerLevelGains,
    PositionGains,
    VelocityGains,
    check_centre_of_mass,
    check_pitch_limit,
    max_potential_slope,
)

__all__ = [
    "fss_slope",
    "ALPHA",
    "ALPHADOT",
    "ALPHA_R",
    "APPROACH",
    "POSITION_MONITOR",
    "POSITION_THETA",
    "TERMINAL",
    "THETA",
    "THETADOT",
    "V",
    "XO",
    "YO",
    "augmented_dynamics",
    "compiled_pendulum",
    "fss_inverse",
    "fss_inverse_function",
    "fss_inverse_sx",
    "pitch_zero",
    "plant_dynamics",
    "position_law",
    "velocity_law",
]

#: Indices in the state ``x = [xo, yo, theta, alpha, alphadot, v, thetadot]``.
XO, YO, THETA, ALPHA, ALPHADOT, V, THETADOT = range(7)
#: Index of ``alpha_r`` in the augmented state.
ALPHA_R = 7


# ------------------------------------------------------------------------------------------------
# Compiled model
# ------------------------------------------------------------------------------------------------


@functools.cache
def compiled_pendulum(
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
) -> CompiledModel:
    """The pendulum with its feedback maps, compiled (disk-cached) once per parameter set.

    Parameters
    ----------
    parameters : WheeledPendulumParameters
        Physical constants of the *controller's* model (default Table 4.1, ``cz = R``).

    Returns
    -------
    CompiledModel
        ``dynamics`` and the functions of
        :data:`switchpot.models.wheeled_pendulum_feedback.FEEDBACK_FUNCTIONS` (``f_ss``,
        ``tau_from_w``,
        ``T`` ...), parameters baked in; ``parametric`` versions too.
    """
    return codegen.compile(feedback.build(parameters))


def pitch_zero(compiled: CompiledModel) -> float:
    """The right-half-plane zero from pitch to forward speed at rest [rad/s] (design choice 7).

    Linearised at ``alpha = 0``, ``thetadot = 0``: ``vdot = f_ss'(0) alpha + (g1[6]/g1[5])
    alphaddot`` with ``g1[6]/g1[5] < 0``, a zero at ``sqrt(f_ss'(0) / |g1[6]/g1[5]|)``.

    Parameters
    ----------
    compiled : CompiledModel
        From :func:`compiled_pendulum`, ``cz > 0``.

    Returns
    -------
    float
    """
    check_centre_of_mass(compiled)
    x = np.zeros(7)
    ratio = float(compiled.g1_6(x)) / float(compiled.g1_5(x))
    return math.sqrt(fss_slope(compiled) / abs(ratio))


# ------------------------------------------------------------------------------------------------
# f_ss and its inverse
# ------------------------------------------------------------------------------------------------


@functools.cache
def _fss_with_slope(compiled: CompiledModel) -> ca.Function:
    """``(alpha, thetadot) -> (f_ss, d f_ss / d alpha)``."""
    a, w = ca.SX.sym("alpha"), ca.SX.sym("thetadot")
    f = compiled.f_ss(a, w)
    return ca.Function("fss_slope", [a, w], [f, ca.jacobian(f, a)], ["alpha", "thetadot"],
                       ["f", "df"])


def fss_slope(compiled: CompiledModel, thetadot: float = 0.0) -> float:
    """``d f_ss / d alpha`` at ``alpha = 0`` [m/s^2/rad]: (4.55), 4.0393 for Table 4.1.

    Parameters
    ----------
    compiled : CompiledModel
        From :func:`compiled_pendulum`.
    thetadot : float, optional
        Turning speed [rad/s].
    """
    return float(_fss_with_slope(compiled)(0.0, thetadot)[1])


def fss_inverse(
    compiled: CompiledModel, acceleration: float, thetadot: float, alpha_max: float
) -> float:
    """``alpha_r`` in ``[-alpha_max, alpha_max]`` with ``f_ss(alpha_r, thetadot) = acceleration``
    (scipy ``brentq``); saturated at the bound when the acceleration is out of reach.

    Parameters
    ----------
    compiled : CompiledModel
        From :func:`compiled_pendulum`.
    acceleration : float
        Requested steady-state acceleration [m/s^2].
    thetadot : float
        Yaw rate [rad/s].
    alpha_max : float
        Pitch bound [rad], in ``(0, pi/2)``.

    Returns
    -------
    float
        Reference pitch [rad].
    """
    alpha_max = check_pitch_limit(alpha_max)
    f = compiled.f_ss

    def residual(a: float) -> float:
        return float(f(a, thetadot)) - acceleration

    lo, hi = residual(-alpha_max), residual(alpha_max)
    if lo >= 0.0:
        return -alpha_max
    if hi <= 0.0:
        return alpha_max
    return float(optimize.brentq(residual, -alpha_max, alpha_max, xtol=1e-14, rtol=1e-14))


def fss_inverse_sx(
    compiled: CompiledModel,
    acceleration: ca.SX,
    thetadot: ca.SX,
    alpha_max: float | ca.SX,
    *,
    iterations: int = 6,
) -> ca.SX:
    """The inverse of :func:`fss_inverse` as an SX expression: a bracketed Newton iteration,
    unrolled, for use inside compiled closed loops.

    Each iteration takes the Newton step from the current point if it stays strictly inside the
    current bracket (and the slope is positive), else bisects; the bracket shrinks on the sign of
    the residual. Starting from the linearisation ``a / f_ss'(0)``, Newton reaches machine
    precision in 3 iterations on ``f_ss``'s smooth, odd, increasing shape for
    ``alpha_max <= 16`` deg and in 4 for 85 deg (checked against ``brentq`` over random requests
    and yaw rates up to 3 rad/s); the default 6 leaves room for a bisection or two. Requests
    beyond ``f_ss(+-alpha_max)`` saturate.

    Parameters
    ----------
    compiled : CompiledModel
        From :func:`compiled_pendulum`.
    acceleration, thetadot : casadi.SX
        Scalars [m/s^2], [rad/s].
    alpha_max : float or casadi.SX
        Pitch bound [rad].
    iterations : int, optional
        Unrolled iterations.

    Returns
    -------
    casadi.SX
        Scalar reference pitch [rad] in ``[-alpha_max, alpha_max]``.
    """
    fs = _fss_with_slope(compiled)
    f_hi, _ = fs(alpha_max, thetadot)
    f_lo = -f_hi  # f_ss is odd in alpha
    _, slope0 = fs(0.0, thetadot)
    lo, hi = -alpha_max * ca.SX.ones(1), alpha_max * ca.SX.ones(1)
    x = ca.fmin(ca.fmax(acceleration / slope0, lo), hi)
    for _ in range(iterations):
        fx, dfx = fs(x, thetadot)
        r = fx - acceleration
        lo = ca.if_else(r < 0, x, lo)
        hi = ca.if_else(r > 0, x, hi)
        newton = x - r / ca.if_else(dfx > 0, dfx, 1.0)
        ok = ca.logic_and(ca.logic_and(dfx > 0, newton > lo), newton < hi)
        x = ca.if_else(ok, newton, 0.5 * (lo + hi))
    x = ca.if_else(acceleration >= f_hi, alpha_max, x)
    return ca.if_else(acceleration <= f_lo, -alpha_max, x)


def fss_inverse_function(
    compiled: CompiledModel, alpha_max: float, *, iterations: int = 6
) -> ca.Function:
    """:func:`fss_inverse_sx` as a ``casadi.Function``.

    Parameters
    ----------
    compiled : CompiledModel
        From :func:`compiled_pendulum`.
    alpha_max : float
        Pitch bound [rad] in ``(0, pi/2)``.
    iterations : int, optional
        Unrolled iterations.

    Returns
    -------
    casadi.Function
        ``(acceleration [m/s^2], thetadot [rad/s]) -> alpha_r [rad]``, scalars.
    """
    alpha_max = check_pitch_limit(alpha_max)
    a, w = ca.SX.sym("acceleration"), ca.SX.sym("thetadot")
    return ca.Function(
        "fss_inverse",
        [a, w],
        [fss_inverse_sx(compiled, a, w, alpha_max, iterations=iterations)],
        ["acceleration", "thetadot"],
        ["alpha_r"],
    )


# ------------------------------------------------------------------------------------------------
# Laws (casadi Functions of the augmented state)
# ------------------------------------------------------------------------------------------------


def _split(xa: ca.SX) -> tuple[ca.SX, ...]:
    return xa[0:7], xa[THETA], xa[ALPHA], xa[ALPHADOT], xa[V], xa[THETADOT], xa[ALPHA_R]


def velocity_law(
    compiled: CompiledModel, alpha_m: float, gains: VelocityGains = VelocityGains()  # noqa: B008
) -> ca.Function:
    """The velocity controller of Sec. 4.5 as ``(xa[8], theta[2]) -> ua[3]``.

    Parameters
    ----------
    compiled : CompiledModel
        Controller model, from :func:`compiled_pendulum`.
    alpha_m : float
        Pitch limit [rad] in ``(0, pi/2)``.
    gains : VelocityGains
        Gains.

    Returns
    -------
    casadi.Function
        ``theta = [v_d (m/s), theta_d (rad)]``; ``ua = [tau_r, tau_l (N m), alpha_r' (rad/s)]``.

    Raises
    ------
    PitchLimitError, PitchIneffectiveError
        ``alpha_m`` outside ``(0, pi/2)``; ``cz <= 0``.
    """
    alpha_m = check_pitch_limit(alpha_m)
    check_centre_of_mass(compiled)
    lo = gains.lower
    xa, th = ca.SX.sym("xa", 8), ca.SX.sym("theta", 2)
    fs = _fss_with_slope(compiled)
    slope0 = float(fs(0.0, 0.0)[1])
    kr, kv = gains.resolve(slope0, alpha_m)

    def slow(state: ca.SX) -> tuple[ca.SX, ca.SX]:
        # (4.50)-(4.53): the reference pitch alpha_r is the higher level's state; the level
        # hands it to the lower one and drives it at alpha_r'
        _, _, _, alphadot, v, _, alpha_r = _split(state)
        f, _ = fs(alpha_r, 0.0)
        # f_ss / alpha_r is smooth (f_ss is odd); its value at 0 is the slope (4.55)
        small = ca.fabs(alpha_r) < 1e-6
        ratio = ca.if_else(small, slope0, f / ca.if_else(small, 1.0, alpha_r))
        barrier = (alpha_m**2 - alpha_r**2) ** 2
        alpha_r_dot = (-kr * f - kv * barrier * (v - th[0]) * ratio) * ca.exp(
            -gains.k_hat * ca.fabs(alphadot)
        )
        return alpha_r, alpha_r_dot

    def fast(state: ca.SX, reference: tuple[ca.SX, ca.SX]) -> ca.SX:
        # (4.49): the feedback-linearised pitch tracks alpha_r, the heading its command
        x, theta, alpha, alphadot, _, thetadot, _ = _split(state)
        w1 = lo.heading_loop.law(wrap_angle(theta - th[1]), thetadot)
        w2 = lo.pitch_loop.law(alpha - reference[0], alphadot)
        return compiled.tau_from_w(x, ca.vertcat(w1, w2))

    (_, alpha_r_dot), tau = TwoLevelController(slow, fast)(xa)
    return ca.Function(
        "velocity_law", [xa, th], [ca.vertcat(tau, alpha_r_dot)], ["xa", "theta"], ["ua"]
    )


#: Layout of the position controller's parameter vector ``theta``.
POSITION_THETA = ("x_t", "y_t", "heading", "mode", "k_sigma", "gamma")
#: Rows of the position controller's monitor.
POSITION_MONITOR = ("rho", "V", "kv_eff", "alpha_star")
#: ``mode`` values: the potential (4.61)-(4.62), or the terminal hold-and-turn.
APPROACH, TERMINAL = 0.0, 1.0


def position_law(
    compiled: CompiledModel, alpha_m: float, gains: PositionGains = PositionGains()  # noqa: B008
) -> tuple[ca.Function, ca.Function]:
    """The position controller of Sec. 4.6 (and its terminal manoeuvre) and a monitor.

    Parameters
    ----------
    compiled : CompiledModel
        Controller model, from :func:`compiled_pendulum`.
    alpha_m : float
        Pitch limit [rad] in ``(0, pi/2)``; the reference pitch stays within
        ``alpha_margin * alpha_m``.
    gains : PositionGains
        Gains.

    Returns
    -------
    law : casadi.Function
        ``(xa[8], theta[6]) -> ua[3]``, ``theta`` as :data:`POSITION_THETA`: target [m],
        heading [rad] (the heading term's ``theta_b`` in mode 0, the terminal turn's goal in
        mode 1), mode, ``kSigma`` [1/s^2], ``gamma`` [m^2/s^2].
    monitor : casadi.Function
        ``(xa, ua, theta) -> [rho, V, kv_eff, alpha_r*]`` (:data:`POSITION_MONITOR`).

    Raises
    ------
    PitchLimitError, PitchIneffectiveError
        ``alpha_m`` outside ``(0, pi/2)``; ``cz <= 0``.
    """
    alpha_m = check_pitch_limit(alpha_m)
    check_centre_of_mass(compiled)
    alpha_max = gains.alpha_margin * alpha_m
    max_potential_slope(gains.sigma)  # validates sigma
    xa, th = ca.SX.sym("xa", 8), ca.SX.sym("theta", len(POSITION_THETA))
    levels = TwoLevelController(
        lambda state: _position_higher_level(compiled, alpha_max, gains, state, th),
        lambda state, reference: _position_lower_level(compiled, gains.lower, state, reference),
    )
    (_, _, alpha_r_dot, (rho, V_sigma, kv_eff, alpha_star)), tau = levels(xa)
    law = ca.Function(
        "position_law", [xa, th], [ca.vertcat(tau, alpha_r_dot)], ["xa", "theta"], ["ua"]
    )
    ua = ca.SX.sym("ua", 3)
    v, thetadot = xa[V], xa[THETADOT]
    V_total = V_sigma + 0.5 * v**2 + 0.5 * gains.yaw_weight * thetadot**2
    monitor = ca.Function(
        "position_monitor",
        [xa, ua, th],
        [ca.vertcat(rho, V_total, kv_eff, alpha_star)],
    )
    return law, monitor


def _position_higher_level(
    compiled: CompiledModel, alpha_max: float, gains: PositionGains, xa: ca.SX, th: ca.SX
) -> tuple[ca.SX, ...]:
    """The position controller's higher level (4.61)-(4.77) and its terminal phase: the pitch
    reference ``alpha_r`` handed to the lower level (the state, following ``alpha_r*`` at the
    gated rate of design choice 1), the yaw input ``w1``, ``alpha_r'``, and ``(rho, V_Sigma,
    kv_eff, alpha_r*)`` for the monitor (``kv_eff`` 0 in the terminal phase)."""
    lo, sig, c = gains.lower, gains.sigma, gains.yaw_weight
    _, theta, _, alphadot, v, thetadot, alpha_r = _split(xa)
    k_sigma, gamma, terminal = th[4], th[5], th[3] > 0.5
    ex, ey = xa[XO] - th[0], xa[YO] - th[1]
    cth, sth = ca.cos(theta), ca.sin(theta)
    # heading-frame components of the position error, d = rho cos(theta - phi) and
    # lat = rho sin(theta - phi): smooth at rho = 0, where phi is undefined
    d = ex * cth + ey * sth
    lat = ex * sth - ey * cth
    rho = safe_norm(ex, ey)
    xi = ca.if_else(rho > 1e-12, d / ca.if_else(rho > 1e-12, rho, 1.0), 1.0)
    den = (sig + xi) ** 2
    heading_error = wrap_angle(theta - th[2])
    V_sigma = k_sigma * rho**2 / (sig + xi) + gamma * (1.0 - ca.cos(heading_error))
    dV_dtheta = k_sigma * rho * lat / den + gamma * ca.sin(heading_error)
    # (4.76): -(dV/drho cos + dV/dphi sin/rho) = -kSigma rho (3 xi^2 + 2 sigma xi - 1)/(sigma+xi)^2
    A = -k_sigma * (3.0 * d * xi + 2.0 * sig * d - rho) / den
    F = _fss_with_slope(compiled)(alpha_max, thetadot)[0]
    kv = 2.0 * gains.zeta_v * ca.sqrt(2.0 * k_sigma / (sig + 1.0))
    kw = (
        2.0 * gains.zeta_w * ca.sqrt(gamma / c + k_sigma * rho**2 / (c * (sig + 1.0) ** 2))
        + gains.kw_floor
    )
    # largest feasible kv in [0, kv]: |A - kv v| <= F (design choice 2)
    request = A - kv * v
    safe_v = ca.if_else(ca.fabs(v) > 1e-12, v, 1.0)
    k_edge = (A - F * ca.sign(request)) / safe_v
    kv_eff = ca.if_else(ca.fabs(request) <= F, kv, ca.fmin(ca.fmax(k_edge, 0.0), kv))
    accel = ca.if_else(terminal, -gains.k_hold * d - gains.c_hold * v, A - kv_eff * v)
    alpha_star = fss_inverse_sx(compiled, accel, thetadot, alpha_max)
    # terminal turns: the heading error is saturated smoothly, so a turn of up to pi is a slew
    # at |thetadot| <= kq e_max / kqv instead of a kq * pi yaw-acceleration kick
    e_max = gains.turn_error_max
    w1 = ca.if_else(
        terminal,
        -lo.kq * e_max * ca.tanh(heading_error / e_max) - lo.kqv * thetadot,
        -dV_dtheta / c - kw * thetadot,
    )
    gate = ca.exp(-((alphadot / gains.eps) ** 2))
    alpha_r_dot = gains.tracking_rate * gate * (alpha_star - alpha_r)
    monitored = (rho, V_sigma, ca.if_else(terminal, 0.0, kv_eff), alpha_star)
    return alpha_r, w1, alpha_r_dot, monitored


def _position_lower_level(
    compiled: CompiledModel, lower: LowerLevelGains, xa: ca.SX, reference: tuple[ca.SX, ...]
) -> ca.SX:
    """(4.78): the feedback-linearised pitch tracks the higher level's ``alpha_r``; ``w1`` is
    the higher level's; the torques by the inverse feedback."""
    x, _, alpha, alphadot, *_ = _split(xa)
    alpha_r, w1 = reference[0], reference[1]
    w2 = lower.pitch_loop.law(alpha - alpha_r, alphadot)
    return compiled.tau_from_w(x, ca.vertcat(w1, w2))


# ------------------------------------------------------------------------------------------------
# Plant and augmented dynamics
# ------------------------------------------------------------------------------------------------


def plant_dynamics(compiled: CompiledModel, **overrides: float) -> ca.Function:
    """The plant ``(x[7], u[2]) -> xdot`` with some physical parameters changed.

    Parameters
    ----------
    compiled : CompiledModel
        The (nominal) compiled pendulum.
    **overrides : float
        Plant parameter values (e.g. ``Iyy=1.05 * 1.8229``); none: the nominal dynamics.

    Returns
    -------
    casadi.Function
        Built on ``compiled.parametric["dynamics"]`` with the overridden parameter vector.
    """
    if not overrides:
        return compiled.dynamics
    p = compiled.parameter_vector(**overrides)
    x, u = ca.SX.sym("x", 7), ca.SX.sym("u", 2)
    return ca.Function(
        "plant", [x, u], [compiled.parametric["dynamics"](x, u, p)], ["x", "u"], ["xdot"]
    )


def augmented_dynamics(plant: ca.Function) -> ca.Function:
    """The plant plus the controller state ``alpha_r``.

    Parameters
    ----------
    plant : casadi.Function
        ``(x[7], u[2]) -> xdot[7]`` (:func:`plant_dynamics`).

    Returns
    -------
    casadi.Function
        ``(xa[8], ua[3]) -> [plant(x, tau); alpha_r']``.
    """
    xa, ua = ca.SX.sym("xa", 8), ca.SX.sym("ua", 3)
    return ca.Function(
        "augmented",
        [xa, ua],
        [ca.vertcat(plant(xa[0:7], ua[0:2]), ua[2])],
        ["xa", "ua"],
        ["xadot"],
    )
