"""Two-time-scale control of the inverted wheeled pendulum (dissertation Secs. 4.4-4.6, SPEC 5).

Everything here works on compiled CasADi functions: the symbolic facts of
:mod:`switchpot.models.wheeled_pendulum_feedback` are compiled (and cached on disk) once by
:func:`compiled_pendulum`; no sympy runs per step or per decision.

Structure
---------
* **Lower level** (4.49)/(4.78). After the feedback (4.23), (4.32)-(4.33), ``thetaddot = w1``
  and ``alphaddot = w2`` exactly (for the nominal model), so
  ``w2 = -kav alphadot - ka (alpha - alpha_r)`` tracks a reference pitch ``alpha_r`` and, in the
  velocity controller, ``w1 = -kqv thetadot - kq wrap(theta - theta_d)`` a heading. The default
  gains make both loops critically or over-damped (:class:`LowerLevelGains`): the pitch loop's
  impulse response is then non-negative, so ``alpha(t)`` is a weighted mean of ``alpha(t0)`` and
  past ``alpha_r``, ``|alpha| <= max(|alpha(t0)|, sup |alpha_r|)`` for the nominal model: the
  reason a bound on ``alpha_r`` carries over to ``alpha``.
* **Velocity controller** (4.50)-(4.53): ``alpha_r`` is a controller state,
  ``alpha_r' = [-kr f_ss - kv (alpha_m^2 - alpha_r^2)^2 (v - v_d) f_ss/alpha_r]
  exp(-k_hat |alphadot|)`` with ``f_ss = f_ss(alpha_r, 0)`` (4.48); the barrier term of (4.50)
  keeps ``|alpha_r| < alpha_m``.
* **Position controller** (4.61)-(4.77): ``w1 = -(1/c) dV_Sigma/dtheta - kw thetadot`` and
  ``alpha_r`` solving ``f_ss(alpha_r, thetadot) = -kSigma rho (3 xi^2 + 2 sigma xi - 1)/(sigma +
  xi)^2 - kv v`` (4.76) inside ``|alpha_r| <= alpha_max``, by an unrolled safeguarded Newton
  iteration (:func:`fss_inverse_sx`), ``kv`` reduced in closed form when infeasible (``kv = 0``
  always is, by the choice of ``kSigma``: :func:`k_sigma_interval`).

Design choices for what Sec. 4.6.4 leaves out (its end is missing from the text)
-----------------------------------------------------------------------------------
1. *"The higher level runs only while |alphadot| <= eps."* Implemented smoothly: ``alpha_r`` is a
   controller state that follows the higher level's solution ``alpha_r*`` at rate
   ``tracking_rate``, gated by ``exp(-(alphadot / eps)^2)``: frozen while the pitch moves fast,
   following once it has settled (the idea of the velocity controller's ``exp(-k_hat
   |alphadot|)``, and RK4-friendly where a hard switch is not). Feeding ``alpha_r*`` straight to
   the lower level would close a fast loop through the non-minimum-phase ``g1[6]/g1[5] w2``
   term of ``vdot`` (4.47).
2. *Feasible kv.* The ``kv`` for which (4.76) has a root in ``|alpha_r| <= alpha_max`` form the
   interval ``|A - kv v| <= F`` (``A`` the potential term, ``F = f_ss(alpha_max, thetadot)``),
   which contains 0 whenever ``|A| <= F``; the text's iterative reduction is replaced by its
   limit, the largest feasible value in ``[0, kv]``, in closed form.
3. *kSigma.* (4.77) reads ``kSigma >= f_max / Xi_m``; it must be ``<=`` (an upper bound).
   ``max |h(xi)| = 2 / (sigma - 1)`` for ``sigma > 1`` (the interior critical point
   ``-(sigma^2+1)/(2 sigma)`` lies outside ``[-1, 1]``), and ``rho_m`` comes from the Lyapunov
   function (4.64) itself: ``V(t) <= V(t0)`` and ``V >= kSigma rho^2/(sigma+1)`` give
   ``rho^2 <= (sigma+1) V(t0) / kSigma``, so ``kSigma`` is the largest root of a quadratic
   (:func:`k_sigma_interval`). At decisions the gain may be *raised* to what the current state
   allows (never lowered, at most ``k_sigma_max`` to keep the higher level slow): finitely many
   switches that speed up the approach.
4. *Terminal manoeuvre and final rotation.* Prop. 4.2 converges only asymptotically, and near
   the target slowly: its heading torque is ``O(rho^2)`` and the robot spirals in near
   ``xi ~ 0.215`` (where ``h`` vanishes). So once ``rho < terminal_radius`` the robot turns (the
   linear ``theta`` loop, heading error saturated at ``turn_error_max``) to face, or back onto,
   the target, whichever turn is shorter, while the higher level holds the position along the
   heading, ``f_ss(alpha_r, thetadot) = -k_hold d - c_hold v`` (``d`` the signed distance to
   the target along the heading), which rolls it onto the target; then it rotates in place to
   the goal heading under the same hold (``f_ss(0, thetadot) = 0``: a balanced turn does not
   drift), as Sec. 4.6 prescribes.
5. *Reference pitch bound.* ``alpha_max = alpha_margin * alpha_m``: the lower level lags
   ``alpha_r`` and the plant may differ from the model; the margin keeps ``alpha`` inside
   ``alpha_m``.
6. *Gains that scale.* The dampings are matched to the potential's stiffness (``zeta_v``,
   ``zeta_w``) instead of fixed numbers, so they suit every ``kSigma`` a decision picks.
7. *Bandwidth below the pitch zero.* From ``alpha`` to ``v`` the pendulum has a right-half-plane
   zero (``vdot = f_ss(alpha) + (g1[6]/g1[5]) alphaddot``, ``g1[6] < 0``: to speed up, the wheels
   first roll back) at ``sqrt(f_ss'(0) / |g1[6]/g1[5]|)``, 3.7 rad/s for ``cz = R`` and 3.0
   rad/s for ``cz = 3R`` (:func:`pitch_zero`). Every loop closed through the pitch must stay
   well below it: with ``kv`` or ``c_hold`` near 2.4 rad/s the simulations limit-cycle. Hence
   ``k_sigma_max`` (``kv = 1.63`` 1/s at the default cap), ``c_hold = 1.3`` 1/s, and the
   velocity controller's ``omega = 1`` rad/s.

Beyond the text: bubbles
------------------------
Prop. 4.1 holds for any lower-bounded ``V_Sigma(rho, phi, theta)`` and any yaw weight ``c > 0``
in ``V = V_Sigma + v^2/2 + c thetadot^2/2`` (with ``w1 = -(1/c) dV_Sigma/dtheta - kw
thetadot``; the text's (4.64) has ``c = 1``). For crossing a bubble chain
(:func:`simulate_bubble_chain`) the potential of a bubble is (4.73) plus a heading term
``gamma (1 - cos(theta - theta_b))`` along the plan's direction ``theta_b`` (``gamma = c
heading_stiffness``); it does not depend on the position, so (4.76) and ``max |h|`` are
unchanged, and the certificate of choice 3 only gains the term's initial value.

Closed loops carry the augmented state ``xa = [x (7), alpha_r]`` and input ``ua = [tau_r, tau_l,
alpha_r']``; the plant (:func:`plant_dynamics`) may have other parameters than the controller's
model (model mismatch).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize

from switchpot import codegen
from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import (
    InfeasibleGainError,
    PendulumControlError,
    PitchIneffectiveError,
    PitchLimitError,
)
from switchpot.geometry import Scene
from switchpot.models import wheeled_pendulum_feedback as feedback
from switchpot.models.errors import shown
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1, WheeledPendulumParameters
from switchpot.planner import BubbleChain
from switchpot.potentials import safe_norm, wrap_angle
from switchpot.simulate import closed_loop

__all__ = [
    "APPROACH",
    "BUBBLE_GAINS",
    "LowerLevelGains",
    "POSITION_MONITOR",
    "POSITION_THETA",
    "PendulumRun",
    "PositionGains",
    "TERMINAL",
    "VelocityGains",
    "augmented_dynamics",
    "centred_path",
    "check_centre_of_mass",
    "check_pitch_limit",
    "compiled_pendulum",
    "fss_inverse",
    "fss_inverse_function",
    "fss_inverse_sx",
    "k_sigma_interval",
    "max_potential_slope",
    "pitch_zero",
    "plant_dynamics",
    "position_law",
    "simulate_bubble_chain",
    "simulate_position",
    "simulate_velocity",
    "velocity_law",
]

#: Indices in the state ``x = [xo, yo, theta, alpha, alphadot, v, thetadot]``.
XO, YO, THETA, ALPHA, ALPHADOT, V, THETADOT = range(7)
#: Index of ``alpha_r`` in the augmented state.
ALPHA_R = 7

#: Integration step of every closed loop [s]: 10x below the fastest lower-level time constant
#: (1/50 s with the default gains).
DEFAULT_DT = 0.005


# ------------------------------------------------------------------------------------------------
# Compiled model and checks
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
    slope = float(_fss_with_slope(compiled)(0.0, 0.0)[1])
    return math.sqrt(slope / abs(ratio))


def check_pitch_limit(alpha_m: float) -> float:
    """Validate a pitch limit.

    Parameters
    ----------
    alpha_m : float
        Pitch limit [rad].

    Returns
    -------
    float
        ``alpha_m``.

    Raises
    ------
    PitchLimitError
        Unless ``0 < alpha_m < pi/2``.
    """
    a = float(alpha_m)
    if not (math.isfinite(a) and 0.0 < a < math.pi / 2):
        raise PitchLimitError(
            f"pitch limit alpha_m = {shown(alpha_m)} rad ({math.degrees(a):.4g} deg) must lie in "
            "(0, pi/2): at |alpha| = pi/2 the body is horizontal and the pitch no longer "
            "controls the acceleration; use e.g. pi/9 (20 deg) or pi/4 (45 deg)."
        )
    return a


def check_centre_of_mass(compiled: CompiledModel) -> None:
    """Check that the pitch can act as a gas pedal: ``cz > 0``, so ``f_ss`` is increasing.

    Parameters
    ----------
    compiled : CompiledModel
        The controller's model.

    Raises
    ------
    PitchIneffectiveError
        ``cz <= 0`` (``cz = 0``: ``f_ss(alpha, 0) = 0``; ``cz < 0``: decreasing).
    """
    cz = float(compiled.parameter_values[compiled.parameter_names.index("cz")])
    if not cz > 0.0:
        what = (
            "cz = 0: f_ss(alpha, 0) is identically zero, the pitch has no effect on the "
            "steady-state acceleration"
            if cz == 0.0
            else f"cz = {cz:g} m < 0: f_ss decreases with the pitch (a hanging pendulum)"
        )
        raise PitchIneffectiveError(
            f"{what}, so the pitch cannot act as a gas pedal (Sec. 4.5.2). These controllers "
            "need the body's centre of mass above the axle: cz > 0."
        )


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
# Gains
# ------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class LowerLevelGains:
    """Gains of the lower-level linear loops (4.49), (4.78).

    Table 4.1 is garbled (SPEC 5); ``ka = 1000`` and ``kq = 100`` are kept, the dampings are
    raised so that both loops are critically or over-damped with sub-second settling: pitch
    poles ``-20, -50`` 1/s (2 % settling in about 0.25 s), heading poles ``-10, -10`` 1/s
    (about 0.6 s).

    Attributes
    ----------
    kq : float
        Heading stiffness [1/s^2].
    kqv : float
        Heading damping [1/s], ``>= 2 sqrt(kq)``.
    ka : float
        Pitch stiffness [1/s^2].
    kav : float
        Pitch damping [1/s], ``>= 2 sqrt(ka)`` (non-negative impulse response).
    """

    kq: float = 100.0
    kqv: float = 20.0
    ka: float = 1000.0
    kav: float = 70.0

    def __post_init__(self) -> None:
        _check_gains(self, positive=("kq", "kqv", "ka", "kav"))
        # both loops critically or over-damped, as documented: the pitch bound of the module
        # docstring needs the pitch loop's impulse response to be non-negative
        for damping, stiffness in (("kqv", "kq"), ("kav", "ka")):
            d, k = getattr(self, damping), getattr(self, stiffness)
            if d < 2.0 * math.sqrt(k) * (1.0 - 1e-12):
                raise PendulumControlError(
                    f"LowerLevelGains.{damping} = {shown(d)} must be >= 2 sqrt({stiffness}) = "
                    f"{2.0 * math.sqrt(k):.6g} 1/s (critically or over-damped)."
                )


def _check_gains(
    gains: object,
    *,
    positive: tuple[str, ...] = (),
    nonnegative: tuple[str, ...] = (),
    unit: tuple[str, ...] = (),
) -> None:
    """Raise :class:`PendulumControlError` unless each named field of ``gains`` is a finite
    number, ``> 0`` (``positive``), ``>= 0`` (``nonnegative``) or in ``(0, 1]`` (``unit``)."""
    name = type(gains).__name__
    for group, ok, what in (
        (positive, lambda v: v > 0, "> 0"),
        (nonnegative, lambda v: v >= 0, ">= 0"),
        (unit, lambda v: 0 < v <= 1, "in (0, 1]"),
    ):
        for field in group:
            value = getattr(gains, field)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
                or not ok(value)
            ):
                raise PendulumControlError(
                    f"{name}.{field} = {shown(value)} must be finite and {what}."
                )


@dataclasses.dataclass(frozen=True)
class VelocityGains:
    """Gains of the velocity controller (4.49)-(4.53).

    Linearised about ``alpha_r = 0`` with an ideal lower level (``vdot = c alpha_r``, ``c`` the
    slope (4.55)), (4.53) is ``s^2 + kr c s + kv alpha_m^4 c^2 = 0``: a speed loop of natural
    frequency ``omega = c alpha_m^2 sqrt(kv)`` and damping ``zeta = kr / (2 alpha_m^2 sqrt(kv))``.
    Fixed ``(kr, kv)`` make that loop 25 times faster at ``alpha_m = 45`` deg than at 20 deg,
    which breaks the time-scale separation from the lower level (it oscillates); so the gains
    are given as ``(omega, zeta)`` and turned into ``kr = 2 zeta omega / c``, ``kv = (omega / (c
    alpha_m^2))^2`` for the model and limit at hand (:meth:`resolve`), unless ``kr`` and ``kv``
    are given. (Table 4.1's ``kr = 20, kv = 4`` are garbled, SPEC 5.)

    Attributes
    ----------
    omega : float
        Natural frequency of the linearised speed loop [rad/s], well below the lower level's
        slowest pole (20 1/s).
    zeta : float
        Its damping ratio.
    k_hat : float
        Slowing of ``alpha_r`` while the pitch moves, ``exp(-k_hat |alphadot|)`` [s/rad].
    kr, kv : float or None
        Explicit gains of (4.53) [rad s/m], [s^2/(rad^4 m^2)]; override ``omega``, ``zeta``.
    lower : LowerLevelGains
        Lower-level gains.
    """

    omega: float = 1.0
    zeta: float = 1.0
    k_hat: float = 10.0
    kr: float | None = None
    kv: float | None = None
    lower: LowerLevelGains = LowerLevelGains()

    def resolve(self, slope: float, alpha_m: float) -> tuple[float, float]:
        """``(kr, kv)`` for the slope ``c`` of (4.55) [m/s^2/rad] and the limit ``alpha_m``
        [rad]."""
        kr = self.kr if self.kr is not None else 2.0 * self.zeta * self.omega / slope
        kv = self.kv if self.kv is not None else (self.omega / (slope * alpha_m**2)) ** 2
        return float(kr), float(kv)


@dataclasses.dataclass(frozen=True)
class PositionGains:
    """Gains and thresholds of the position controller (4.61)-(4.78) and its terminal phase.

    Attributes
    ----------
    sigma : float
        ``sigma > 1`` of (4.73).
    zeta_v : float
        Forward damping as a ratio: ``kv = 2 zeta_v sqrt(2 kSigma / (sigma + 1))`` [1/s]
        (critical for the radial motion at ``xi = 1``); reduced when infeasible.
    zeta_w : float
        Yaw damping as a ratio: ``kw = 2 zeta_w sqrt(heading_stiffness + kSigma rho^2 /
        (c (sigma+1)^2)) + kw_floor`` [1/s].
    kw_floor : float
        Minimum yaw damping [1/s].
    yaw_weight : float
        ``c`` of ``V = V_Sigma + v^2/2 + c thetadot^2/2`` [m^2/rad^2] (1 in the text).
    heading_stiffness : float
        ``gamma / c`` of the bubbles' heading term [1/s^2] (0: the text's (4.73) alone).
    alpha_margin : float
        ``alpha_max = alpha_margin * alpha_m`` bounds the reference pitch, in ``(0, 1]``.
    k_sigma_max : float
        Cap on ``kSigma`` [1/s^2]: keeps ``kv`` (and the higher level) well below the pitch zero
        (design choice 7).
    k_sigma_safety : float
        ``kSigma`` is this fraction of the largest certified value, in ``(0, 1]``.
    tracking_rate : float
        Rate [1/s] at which ``alpha_r`` follows the higher level's solution.
    eps : float
        Gate width [rad/s]: the higher level acts with weight ``exp(-(alphadot/eps)^2)``.
    terminal_radius : float
        Start the terminal manoeuvre within this distance of the final target [m].
    k_hold : float
        Position hold stiffness of the terminal manoeuvre [1/s^2].
    c_hold : float
        Position hold damping of the terminal manoeuvre [1/s].
    rotate_radius : float
        Start the final rotation once ``rho`` is below this [m] ...
    rotate_speed : float
        ... and ``|v|`` below this [m/s] (and ``|thetadot|``, ``|alphadot|`` below 0.01).
    turn_error_max : float
        Smooth saturation of the heading error in terminal turns [rad]; the turn rate is then
        at most ``kq turn_error_max / kqv``.
    heading_tolerance : float
        The run is done when the heading error is below this [rad] (and the speeds are small).
    lower : LowerLevelGains
        Lower-level gains.
    """

    sigma: float = 2.0
    zeta_v: float = 1.0
    zeta_w: float = 1.0
    kw_floor: float = 0.05
    yaw_weight: float = 1.0
    heading_stiffness: float = 0.0
    alpha_margin: float = 0.8
    k_sigma_max: float = 1.0
    k_sigma_safety: float = 0.9
    tracking_rate: float = 8.0
    eps: float = 0.2
    terminal_radius: float = 0.25
    k_hold: float = 0.4
    c_hold: float = 1.3
    rotate_radius: float = 0.004
    rotate_speed: float = 0.01
    turn_error_max: float = 0.15
    heading_tolerance: float = math.radians(0.5)
    lower: LowerLevelGains = LowerLevelGains()

    def __post_init__(self) -> None:
        _check_gains(
            self,
            positive=(
                "sigma", "yaw_weight", "k_sigma_max", "tracking_rate", "eps", "terminal_radius",
                "k_hold", "c_hold", "rotate_radius", "rotate_speed", "turn_error_max",
                "heading_tolerance",
            ),
            nonnegative=("zeta_v", "zeta_w", "kw_floor", "heading_stiffness"),
            unit=("alpha_margin", "k_sigma_safety"),
        )  # fmt: skip
        if not self.sigma > 1.0:  # also refuses nan
            raise PendulumControlError(
                f"PositionGains.sigma = {shown(self.sigma)} must be > 1 (the potential (4.73))."
            )
        if not isinstance(self.lower, LowerLevelGains):
            raise PendulumControlError(
                f"PositionGains.lower = {shown(self.lower)}: give a LowerLevelGains."
            )

    @property
    def gamma(self) -> float:
        """Weight of the bubbles' heading term, ``c * heading_stiffness`` [m^2/s^2]."""
        return self.yaw_weight * self.heading_stiffness


#: Gains for crossing bubble chains: a rounder potential (``sigma = 6``: the level sets of (4.73)
#: are nearly circles, so the certified radius is close to ``rho0`` whatever the heading), a
#: light yaw weight and a 1 rad/s heading term along the plan (so the robot drives forward along
#: it and turns in small bubbles, where the ``rho^2`` heading torque of (4.73) is negligible),
#: and ``kSigma`` up to 2 (``kv = 1.5`` 1/s, below the pitch zero; design choice 7).
BUBBLE_GAINS = PositionGains(sigma=6.0, yaw_weight=0.01, heading_stiffness=2.0, k_sigma_max=2.0)


def max_potential_slope(sigma: float) -> float:
    """``max_{xi in [-1, 1]} |(3 xi^2 + 2 sigma xi - 1) / (sigma + xi)^2| = 2 / (sigma - 1)``
    for ``sigma > 1`` (at ``xi = -1``), the factor of ``Xi_m`` in (4.77).

    Raises
    ------
    InfeasibleGainError
        ``sigma <= 1``.
    """
    if not sigma > 1.0:
        raise InfeasibleGainError(f"sigma = {shown(sigma)} must be > 1 in (4.73).")
    return 2.0 / (sigma - 1.0)


def k_sigma_interval(
    rho0: ArrayLike,
    xi0: ArrayLike,
    v0: float,
    thetadot0: float,
    f_max: float,
    sigma: float,
    rho_limit: ArrayLike | None = None,
    *,
    heading_energy: ArrayLike = 0.0,
    yaw_weight: float = 1.0,
) -> tuple[np.ndarray | float, np.ndarray | float]:
    """Certified interval ``(k_lo, k_hi)`` of ``kSigma`` (design choice 3).

    Under the higher level, ``V = kSigma rho^2/(sigma + xi) + E_h + v^2/2 + c thetadot^2/2``
    never increases (``E_h >= 0`` the heading term), and ``V >= kSigma rho^2 / (sigma + 1)``, so
    ``rho(t)^2 <= rho_m^2 = a + b / kSigma`` with ``a = (sigma+1) rho0^2/(sigma+xi0)`` and ``b =
    (sigma+1)(E_h0 + v0^2/2 + c thetadot0^2/2)``. (4.77) with ``kv = 0`` feasible all along
    needs ``kSigma H rho_m <= f_max``, ``H = 2/(sigma - 1)``: ``kSigma <= k_hi``. Staying within
    ``rho_limit`` (a bubble) needs ``rho_m <= rho_limit``: ``kSigma >= k_lo``.

    Parameters
    ----------
    rho0 : float or array_like
        Distance(s) to the target [m].
    xi0 : float or array_like
        ``cos(theta - phi)`` in ``[-1, 1]``, same shape.
    v0, thetadot0 : float
        Speeds [m/s], [rad/s].
    f_max : float
        ``f_ss(alpha_max, 0)`` [m/s^2].
    sigma : float
        ``sigma > 1``.
    rho_limit : float or array_like, optional
        Containment radius [m]; default none (``k_lo = 0``).
    heading_energy : float or array_like, optional
        Initial value of the heading term, ``gamma (1 - cos(theta - theta_b))`` [m^2/s^2]
        (per target).
    yaw_weight : float, optional
        ``c`` [m^2/rad^2].

    Returns
    -------
    (k_lo, k_hi) : floats or arrays
        ``k_lo <= kSigma <= k_hi`` [1/s^2]; infeasible when ``k_lo > k_hi`` (``k_lo = inf`` when
        even a standing robot would leave the bubble).
    """
    scalar = np.ndim(rho0) == 0
    rho0 = np.atleast_1d(np.asarray(rho0, dtype=float))
    xi0 = np.broadcast_to(np.asarray(xi0, dtype=float), rho0.shape)
    H = max_potential_slope(sigma)
    a = (sigma + 1.0) * rho0**2 / (sigma + xi0)
    energy = np.broadcast_to(np.asarray(heading_energy, dtype=float), rho0.shape)
    b = (sigma + 1.0) * (energy + 0.5 * v0**2 + 0.5 * yaw_weight * thetadot0**2)
    c = (f_max / H) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        safe_a = np.where(a > 0.0, a, 1.0)
        k_hi = np.where(
            a > 0.0,
            (-b + np.sqrt(b * b + 4.0 * a * c)) / (2.0 * safe_a),
            np.where(b > 0.0, c / np.where(b > 0.0, b, 1.0), np.inf),
        )
        if rho_limit is None:
            k_lo = np.zeros_like(a)
        else:
            lim2 = np.broadcast_to(np.asarray(rho_limit, dtype=float), a.shape) ** 2
            k_lo = np.where(a < lim2, b / np.where(a < lim2, lim2 - a, 1.0), np.inf)
    if scalar:
        return float(k_lo[0]), float(k_hi[0])
    return k_lo, k_hi


# ------------------------------------------------------------------------------------------------
# Laws (casadi Functions of the augmented state)
# ------------------------------------------------------------------------------------------------


def _split(xa: ca.SX) -> tuple[ca.SX, ...]:
    return xa[0:7], xa[THETA], xa[ALPHA], xa[ALPHADOT], xa[V], xa[THETADOT], xa[ALPHA_R]


def velocity_law(
    compiled: CompiledModel, alpha_m: float, gains: VelocityGains = VelocityGains()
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
    x, theta, alpha, alphadot, v, thetadot, alpha_r = _split(xa)
    w1 = -lo.kqv * thetadot - lo.kq * wrap_angle(theta - th[1])
    w2 = -lo.kav * alphadot - lo.ka * (alpha - alpha_r)
    tau = compiled.tau_from_w(x, ca.vertcat(w1, w2))
    fs = _fss_with_slope(compiled)
    f, _ = fs(alpha_r, 0.0)
    slope0 = float(fs(0.0, 0.0)[1])
    kr, kv = gains.resolve(slope0, alpha_m)
    # f_ss / alpha_r is smooth (f_ss is odd); its value at 0 is the slope (4.55)
    small = ca.fabs(alpha_r) < 1e-6
    ratio = ca.if_else(small, slope0, f / ca.if_else(small, 1.0, alpha_r))
    barrier = (alpha_m**2 - alpha_r**2) ** 2
    alpha_r_dot = (-kr * f - kv * barrier * (v - th[0]) * ratio) * ca.exp(
        -gains.k_hat * ca.fabs(alphadot)
    )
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
    compiled: CompiledModel, alpha_m: float, gains: PositionGains = PositionGains()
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
    lo, sig, c = gains.lower, gains.sigma, gains.yaw_weight
    max_potential_slope(sig)  # validates sigma
    xa, th = ca.SX.sym("xa", 8), ca.SX.sym("theta", len(POSITION_THETA))
    x, theta, alpha, alphadot, v, thetadot, alpha_r = _split(xa)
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
    w2 = -lo.kav * alphadot - lo.ka * (alpha - alpha_r)
    tau = compiled.tau_from_w(x, ca.vertcat(w1, w2))
    law = ca.Function(
        "position_law", [xa, th], [ca.vertcat(tau, alpha_r_dot)], ["xa", "theta"], ["ua"]
    )
    ua = ca.SX.sym("ua", 3)
    V_total = V_sigma + 0.5 * v**2 + 0.5 * c * thetadot**2
    monitor = ca.Function(
        "position_monitor",
        [xa, ua, th],
        [ca.vertcat(rho, V_total, ca.if_else(terminal, 0.0, kv_eff), alpha_star)],
    )
    return law, monitor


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


# ------------------------------------------------------------------------------------------------
# Runs
# ------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class PendulumRun:
    """A simulated closed-loop run.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Times [s].
    x : numpy.ndarray, shape (N, 8)
        Augmented state ``[xo, yo, theta, alpha, alphadot, v, thetadot, alpha_r]``.
    tau : numpy.ndarray, shape (N, 2)
        Motor torques [N m].
    monitor : dict of str to numpy.ndarray
        Extra signals, each shape (N,).
    alpha_m : float
        Pitch limit [rad].
    wall_time_s : float
        Time spent in the compiled loops and the decision logic [s] (not building them).
    build_time_s : float
        Time spent building the closed-loop functions [s] (0 when memoised).
    events : tuple of (float, str)
        Decisions taken: (time [s], what).
    """

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    monitor: dict
    alpha_m: float
    wall_time_s: float
    build_time_s: float
    events: tuple = ()

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock second of the loop (excluding its construction)."""
        return self.duration / max(self.wall_time_s, 1e-12)

    @property
    def max_abs_alpha(self) -> float:
        """``max |alpha|`` over the run [rad]."""
        return float(np.abs(self.x[:, ALPHA]).max())

    def settling_time(self, signal: np.ndarray, band: float) -> float:
        """First time after which ``|signal| <= band`` for the rest of the run.

        Parameters
        ----------
        signal : numpy.ndarray, shape (N,)
            Sampled like :attr:`t`.
        band : float
            Half width of the band, same unit as ``signal``.

        Returns
        -------
        float
            [s]; ``inf`` if the signal is outside the band at the end.
        """
        outside = np.flatnonzero(np.abs(signal) > band)
        if outside.size == 0:
            return float(self.t[0])
        if outside[-1] == len(signal) - 1:
            return math.inf
        return float(self.t[outside[-1] + 1])


def _plant_key(plant: dict[str, float] | None) -> tuple:
    return tuple(sorted((plant or {}).items()))


@functools.cache
def _velocity_loop(
    compiled: CompiledModel, plant_key: tuple, alpha_m: float, gains: VelocityGains, dt: float,
    steps: int,
):
    plant = plant_dynamics(compiled, **dict(plant_key))
    law = velocity_law(compiled, alpha_m, gains)
    # mapaccum (unroll_limit=0): constant graph size, built in milliseconds
    return closed_loop(augmented_dynamics(plant), law, dt, steps, unroll_limit=0)


@functools.cache
def _position_loop(
    compiled: CompiledModel, plant_key: tuple, alpha_m: float, gains: PositionGains, dt: float,
    steps: int,
):
    plant = plant_dynamics(compiled, **dict(plant_key))
    law, monitor = position_law(compiled, alpha_m, gains)
    return closed_loop(
        augmented_dynamics(plant), law, dt, steps, monitor, POSITION_MONITOR, unroll_limit=0
    )


def _drive(loop, xa: np.ndarray, duration: float, decide) -> tuple:
    """Run ``loop`` period by period; ``decide(t, xa)`` returns the next ``theta`` or None to
    stop. Returns ``(X, U, M, T, wall)`` sampled every step (parameters ``T`` too)."""
    n_max = max(1, math.ceil(duration / loop.period - 1e-9))
    Xs, Us, Ms, Ts = [], [], [], []
    start = time.perf_counter()
    for k in range(n_max):
        theta = decide(k * loop.period, xa)
        if theta is None:
            break
        X, U, M, xa = loop(xa, np.asarray(theta, dtype=float))
        Xs.append(X)
        Us.append(U)
        Ms.append(M)
        Ts.append(np.repeat(np.asarray(theta, dtype=float)[:, None], loop.steps, axis=1))
    wall = time.perf_counter() - start
    X = np.concatenate([*Xs, xa[:, None]], axis=1).T
    U = np.concatenate(Us, axis=1).T
    M = np.concatenate(Ms, axis=1).T
    T = np.concatenate(Ts, axis=1).T
    # the final state repeats the last input, monitor and parameters
    return X, np.vstack([U, U[-1]]), np.vstack([M, M[-1]]), np.vstack([T, T[-1]]), wall


def _checked_setup(alpha_m: float, parameters) -> tuple[float, CompiledModel]:
    """The checked pitch limit and the compiled controller model every simulation starts from
    (raises :class:`PitchLimitError` / :class:`PitchIneffectiveError` on bad input)."""
    alpha_m = check_pitch_limit(alpha_m)
    compiled = compiled_pendulum(parameters)
    check_centre_of_mass(compiled)
    return alpha_m, compiled


def _initial_state(x0: ArrayLike, alpha_m: float) -> np.ndarray:
    x0 = np.asarray(x0, dtype=float).reshape(7)
    if not np.isfinite(x0).all():
        raise PendulumControlError(f"initial state {x0} is not finite.")
    if not abs(x0[ALPHA]) < alpha_m:
        raise PitchLimitError(
            f"initial pitch {x0[ALPHA]:.4g} rad is not inside the limit alpha_m = "
            f"{alpha_m:.4g} rad (Sec. 4.5: alpha(t0) must lie in As = {{|alpha| < alpha_m}})."
        )
    return np.concatenate([x0, [x0[ALPHA]]])  # alpha_r(t0) = alpha(t0)


def simulate_velocity(
    x0: ArrayLike,
    v_d: float,
    theta_d: float,
    *,
    alpha_m: float,
    duration: float = 25.0,
    gains: VelocityGains = VelocityGains(),
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: dict[str, float] | None = None,
    dt: float = DEFAULT_DT,
    period: float = 1.0,
) -> PendulumRun:
    """Run the velocity controller of Sec. 4.5 (Figs. 4.3, 4.4).

    Parameters
    ----------
    x0 : array_like, shape (7,)
        Initial state ``[xo, yo, theta, alpha, alphadot, v, thetadot]``; ``alpha_r(0) =
        alpha(0)``.
    v_d, theta_d : float
        Set-points [m/s], [rad].
    alpha_m : float
        Pitch limit [rad], ``|alpha(0)| < alpha_m < pi/2``.
    duration : float, optional
        Simulated time [s].
    gains : VelocityGains, optional
    parameters : WheeledPendulumParameters, optional
        Controller model (and the plant's, unless ``plant`` overrides some).
    plant : dict, optional
        Plant parameter overrides (model mismatch), e.g. ``{"Iyy": 1.914}``.
    dt : float, optional
        RK4 step [s].
    period : float, optional
        Simulated time per compiled call [s] (the set-points are constant: no decisions).

    Returns
    -------
    PendulumRun
        ``monitor`` has ``alpha_r_dot``.

    Raises
    ------
    PitchLimitError
        ``alpha_m`` outside ``(0, pi/2)`` or ``|alpha(0)| >= alpha_m``.
    PitchIneffectiveError
        ``cz <= 0`` in the controller model.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    xa0 = _initial_state(x0, alpha_m)
    steps = max(1, round(period / dt))
    t_build = time.perf_counter()
    loop = _velocity_loop(compiled, _plant_key(plant), alpha_m, gains, dt, steps)
    build = time.perf_counter() - t_build
    theta = [float(v_d), float(theta_d)]
    X, U, _M, _T, wall = _drive(loop, xa0, duration, lambda _t, _x: theta)
    return PendulumRun(
        t=dt * np.arange(X.shape[0]),
        x=X,
        tau=U[:, :2],
        monitor={"alpha_r_dot": U[:, 2]},
        alpha_m=alpha_m,
        wall_time_s=wall,
        build_time_s=build,
    )


def _geometry(xa: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """``(rho, xi)`` of the state relative to a target point."""
    e = xa[:2] - target
    rho = float(np.hypot(*e))
    if rho < 1e-12:
        return 0.0, 1.0
    return rho, float((e[0] * math.cos(xa[THETA]) + e[1] * math.sin(xa[THETA])) / rho)


class _Gain:
    """``kSigma`` selection (design choice 3) for one controller model and pitch limit."""

    def __init__(self, compiled: CompiledModel, alpha_m: float, gains: PositionGains):
        self.gains = gains
        self.f_max = float(compiled.f_ss(gains.alpha_margin * alpha_m, 0.0))
        if not self.f_max > 0.0:
            raise PitchIneffectiveError(
                f"f_ss(alpha_max, 0) = {self.f_max:.4g} m/s^2: no positive kSigma exists."
            )

    def interval(
        self,
        xa: np.ndarray,
        targets: np.ndarray,
        rho_limit: ArrayLike | None = None,
        heading_energy: ArrayLike = 0.0,
    ) -> tuple:
        targets = np.atleast_2d(targets)
        e = xa[None, :2] - targets
        rho = np.linalg.norm(e, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = np.where(
                rho > 1e-12,
                (e[:, 0] * math.cos(xa[THETA]) + e[:, 1] * math.sin(xa[THETA])) / rho,
                1.0,
            )
        g = self.gains
        k_lo, k_hi = k_sigma_interval(
            rho, xi, xa[V], xa[THETADOT], self.f_max, g.sigma, rho_limit,
            heading_energy=heading_energy, yaw_weight=g.yaw_weight,
        )
        return rho, k_lo, k_hi

    def choose(self, k_hi: ArrayLike) -> np.ndarray:
        return np.minimum(self.gains.k_sigma_safety * np.asarray(k_hi), self.gains.k_sigma_max)


class _Terminal:
    """Phases at a final target (design choice 4): ``approach`` (Prop. 4.2) -> ``align`` (turn
    to face, or back onto, the target under the position hold, which rolls it onto the target)
    -> ``rotate`` (in place to the goal heading) -> ``done``."""

    def __init__(self, target: np.ndarray, heading: float | None, gains: PositionGains):
        self.target, self.heading, self.gains = target, heading, gains
        self.phase = "approach"
        self.heading_cmd = 0.0

    def update(self, xa: np.ndarray, t: float, events: list) -> None:
        g = self.gains
        rho, _ = _geometry(xa, self.target)
        at_rest = (
            abs(xa[V]) < g.rotate_speed and abs(xa[THETADOT]) < 0.01 and abs(xa[ALPHADOT]) < 0.01
        )
        if self.phase == "approach" and rho < g.terminal_radius:
            self.phase = "align"
            events.append((t, f"terminal: align and roll onto the target (rho = {rho:.3g} m)"))
        if self.phase == "align":
            if rho > g.rotate_radius:
                e = self.target - xa[:2]
                facing = math.atan2(e[1], e[0])
                backing = wrap_angle(facing + math.pi)
                nearer_facing = abs(wrap_angle(facing - xa[THETA])) <= abs(
                    wrap_angle(backing - xa[THETA])
                )
                self.heading_cmd = facing if nearer_facing else backing
            elif at_rest:
                self.phase = "done" if self.heading is None else "rotate"
                if self.heading is not None:
                    self.heading_cmd = self.heading
                events.append((t, f"{self.phase} (rho = {rho:.3g} m)"))
        if self.phase == "rotate":
            err = abs(wrap_angle(xa[THETA] - self.heading))
            if err < g.heading_tolerance and at_rest:
                self.phase = "done"
                events.append((t, f"done (rho = {rho:.3g} m, heading error {err:.2g} rad)"))

    @property
    def mode(self) -> float:
        return APPROACH if self.phase == "approach" else TERMINAL


def simulate_position(
    x0: ArrayLike,
    target: ArrayLike = (0.0, 0.0),
    heading: float | None = 0.0,
    *,
    alpha_m: float,
    duration: float = 90.0,
    gains: PositionGains = PositionGains(),
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: dict[str, float] | None = None,
    dt: float = DEFAULT_DT,
    decision_period: float = 0.1,
    reschedule: bool = True,
    stop_when_done: bool = True,
) -> PendulumRun:
    """Run the position controller of Sec. 4.6 and its terminal manoeuvre to ``heading``.

    Every ``decision_period`` (the higher level's sample time) Python may raise ``kSigma`` to
    what the current state allows (``reschedule``), move to the next terminal phase, or stop;
    between decisions the loop runs compiled.

    Parameters
    ----------
    x0 : array_like, shape (7,)
        Initial state; ``alpha_r(0) = alpha(0)``.
    target : array_like, shape (2,)
        Target position [m].
    heading : float or None, optional
        Final heading [rad]; None skips the final rotation.
    alpha_m : float
        Pitch limit [rad].
    duration : float, optional
        Maximum simulated time [s].
    gains : PositionGains, optional
    parameters : WheeledPendulumParameters, optional
        Controller model.
    plant : dict, optional
        Plant parameter overrides (model mismatch).
    dt : float, optional
        RK4 step [s].
    decision_period : float, optional
        Higher-level sample time [s].
    reschedule : bool, optional
        Allow ``kSigma`` to increase at decisions (design choice 3).
    stop_when_done : bool, optional
        End the run once the terminal manoeuvre is complete.

    Returns
    -------
    PendulumRun
        ``monitor`` has ``rho, V, kv_eff, alpha_star, k_sigma, mode, heading_cmd``.

    Raises
    ------
    PitchLimitError
        ``alpha_m`` outside ``(0, pi/2)`` or ``|alpha(0)| >= alpha_m``.
    PitchIneffectiveError
        ``cz <= 0`` in the controller model.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    xa0 = _initial_state(x0, alpha_m)
    target = np.asarray(target, dtype=float).reshape(2)
    steps = max(1, round(decision_period / dt))
    t_build = time.perf_counter()
    loop = _position_loop(compiled, _plant_key(plant), alpha_m, gains, dt, steps)
    build = time.perf_counter() - t_build
    gain = _Gain(compiled, alpha_m, gains)
    k_sigma = float(gain.choose(gain.interval(xa0, target)[2])[0])
    terminal = _Terminal(target, heading, gains)
    events: list = [(0.0, f"approach, kSigma = {k_sigma:.4g}")]

    def decide(t: float, xa: np.ndarray):
        nonlocal k_sigma
        if t > 0 and terminal.phase == "approach" and reschedule:
            k_new = float(gain.choose(gain.interval(xa, target)[2])[0])
            if k_new > 1.1 * k_sigma:
                k_sigma = k_new
                events.append((t, f"kSigma -> {k_sigma:.4g}"))
        terminal.update(xa, t, events)
        if terminal.phase == "done" and stop_when_done:
            return None
        return [target[0], target[1], terminal.heading_cmd, terminal.mode, k_sigma, 0.0]

    X, U, M, T, wall = _drive(loop, xa0, duration, decide)
    monitor = {name: M[:, i] for i, name in enumerate(POSITION_MONITOR)}
    monitor.update(k_sigma=T[:, 4], mode=T[:, 3], heading_cmd=T[:, 2])
    return PendulumRun(
        t=dt * np.arange(X.shape[0]),
        x=X,
        tau=U[:, :2],
        monitor=monitor,
        alpha_m=alpha_m,
        wall_time_s=wall,
        build_time_s=build,
        events=tuple(events),
    )


def _resample(points: np.ndarray, spacing: float) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    grid = np.linspace(0.0, s[-1], max(2, math.ceil(s[-1] / spacing) + 1))
    return np.column_stack([np.interp(grid, s, points[:, k]) for k in range(points.shape[1])])


def centred_path(
    chain: BubbleChain,
    scene: Scene,
    *,
    spacing: float = 0.02,
    iterations: int = 200,
    step: float = 0.01,
) -> np.ndarray:
    """The plan's polyline pulled towards the middle of the free space, shape ``(N, 2)`` [m].

    The polyline through the chain's centres lies in the union of its bubbles but can pass close
    to obstacles between two centres (a centre is sampled on its parent's boundary). Each
    iteration moves the interior points up the clearance gradient, across the path only, by
    ``step`` times the gradient, and smooths them (a quarter of the discrete Laplacian); the end
    points stay. This only proposes bubble centres: every bubble is still checked with the
    clearance at its centre.

    Parameters
    ----------
    chain : BubbleChain
        Plan, start first.
    scene : Scene
        Its obstacles (2-D).
    spacing : float, optional
        Spacing of the returned points [m].
    iterations : int, optional
        Gradient/smoothing iterations (on a 5 cm grid).
    step : float, optional
        Gradient step [m per unit clearance slope].

    Returns
    -------
    numpy.ndarray
        Points from the start to the goal.
    """
    P = _resample(chain.centres(), 0.05)
    h = 1e-3
    for it in range(iterations):
        inner = P[1:-1]
        grad = np.column_stack(
            [
                scene.clearance(inner + [h, 0.0]) - scene.clearance(inner - [h, 0.0]),
                scene.clearance(inner + [0.0, h]) - scene.clearance(inner - [0.0, h]),
            ]
        ) / (2.0 * h)
        tangent = P[2:] - P[:-2]
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-12)[:, None]
        across = grad - (grad * tangent).sum(axis=1)[:, None] * tangent
        P[1:-1] = inner + step * across + 0.25 * (P[:-2] - 2.0 * inner + P[2:])
        if it % 20 == 19:  # keep the points evenly spread as the path moves
            P = _resample(P, 0.05)
    return _resample(P, spacing)


def simulate_bubble_chain(
    chain: BubbleChain,
    scene: Scene,
    *,
    alpha_m: float,
    robot_radius: float,
    heading0: float | None = None,
    duration: float = 200.0,
    gains: PositionGains = BUBBLE_GAINS,
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: dict[str, float] | None = None,
    dt: float = DEFAULT_DT,
    decision_period: float = 0.1,
    containment: float = 0.9,
    lookahead: float = 1.0,
    radius_cap: float | None = 1.0,
    spacing: float = 0.02,
    tangent_window: float = 0.3,
    goal_tolerance: float = 0.01,
    centre_path: bool = True,
) -> PendulumRun:
    """Cross a bubble chain with the position controller as the potential of a moving bubble.

    As in Alg. 3.5.1 (``FindFreeBubble``, ``CheckDynamicFeasibility``, ``SwitchTo``), the robot
    always runs the potential of one obstacle-free bubble: (4.73) centred at ``c`` plus the
    heading term along the plan's local direction ``theta_b`` (see the module docstring). Its
    centre lies on the plan (the polyline through the chain's centres, which lies in the union
    of the chain's bubbles), its radius is ``min(clearance(c), radius_cap)`` and the
    containment radius for the robot's centre is ``R = containment * (radius - robot_radius)``.
    Every decision period the robot switches to the candidate centre farthest along the plan
    (at most ``lookahead`` ahead of the current one, candidates every ``spacing``) in which its
    state is certified: ``rho0 < R`` and the interval of :func:`k_sigma_interval` with
    ``rho_limit = R`` holds ``kSigma = min(safety * k_hi, k_sigma_max)``. So, in the higher
    level's time scale, the robot's centre never leaves its bubble (so the robot never touches
    an obstacle) and (4.76) is always solvable with ``|alpha_r| <= alpha_max``. When no
    candidate is certified the robot keeps its bubble, whose potential slows it until one is.
    The last candidate is the goal: there the heading term is dropped and the terminal
    manoeuvre of :func:`simulate_position` stops the robot within ``goal_tolerance``.

    Parameters
    ----------
    chain : BubbleChain
        Plan from the start (index 0) to the goal (:func:`switchpot.planner.plan_bubbles`).
    scene : Scene
        The obstacles the plan was made in.
    alpha_m : float
        Pitch limit [rad].
    robot_radius : float
        Radius of the disc bounding the robot [m].
    heading0 : float or None, optional
        Initial heading [rad]; default the plan's initial direction. The robot starts at rest
        at the chain's start.
    duration : float, optional
        Maximum simulated time [s].
    gains : PositionGains, optional
        Default :data:`BUBBLE_GAINS`.
    parameters, plant, dt, decision_period
        As :func:`simulate_position`.
    containment : float, optional
        Fraction of the free radius used, in ``(0, 1]`` (a margin for the lower level's lag).
    lookahead : float, optional
        How far ahead along the plan a switch may move the bubble [m].
    radius_cap : float or None, optional
        Upper bound on bubble radii [m].
    spacing : float, optional
        Spacing of the candidate centres along the plan [m].
    tangent_window : float, optional
        The plan's direction at a candidate: towards the plan point this far ahead [m].
    goal_tolerance : float, optional
        Distance to the goal at which the run ends (at rest) [m].
    centre_path : bool, optional
        Propose centres along :func:`centred_path` (default) instead of the raw polyline.

    Returns
    -------
    PendulumRun
        ``monitor`` has ``rho, V, kv_eff, alpha_star, k_sigma, mode, bubble_x, bubble_y,
        bubble_R`` (active centre and containment radius), ``containment`` (``bubble_R`` minus
        the robot centre's distance from the centre: >= 0 while contained) and ``clearance``
        (of the robot's centre: > ``robot_radius`` means no contact).

    Raises
    ------
    InfeasibleGainError
        The start is not certified in any candidate bubble.
    PitchLimitError, PitchIneffectiveError
        As :func:`simulate_position`.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    steps = max(1, round(decision_period / dt))
    t_build = time.perf_counter()
    loop = _position_loop(compiled, _plant_key(plant), alpha_m, gains, dt, steps)
    build = time.perf_counter() - t_build
    gain = _Gain(compiled, alpha_m, gains)
    # candidate centres along the (centred) plan, their containment radii and directions
    path = centred_path(chain, scene, spacing=spacing) if centre_path else _resample(
        chain.centres(), spacing
    )
    s_grid = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    cap = math.inf if radius_cap is None else float(radius_cap)
    free = containment * (np.minimum(scene.clearance(path), cap) - robot_radius)
    last = len(s_grid) - 1
    ahead_pts = path[np.minimum(np.arange(len(path)) + max(1, round(tangent_window / spacing)),
                                last)]
    direction = np.arctan2(ahead_pts[:, 1] - path[:, 1], ahead_pts[:, 0] - path[:, 0])
    direction[last] = direction[last - 1]
    ahead = max(1, round(lookahead / spacing))
    heading0 = float(direction[0]) if heading0 is None else float(heading0)
    xa0 = np.array([path[0][0], path[0][1], heading0, 0, 0, 0, 0, 0], dtype=float)
    terminal = _Terminal(path[last], None, dataclasses.replace(gains, rotate_radius=goal_tolerance))
    gamma = gains.gamma

    def best_switch(i: int, xa: np.ndarray) -> tuple[int, float, float] | None:
        idx = np.arange(i + 1, min(last, i + ahead) + 1)
        if idx.size == 0:
            return None
        e = path[idx] - xa[None, :2]
        rho = np.linalg.norm(e, axis=1)
        # theta_b: from the robot towards the candidate (the plan's direction when on it); a
        # constant of the bubble once chosen, so the potential does not depend on it
        theta_b = np.where(rho > 0.01, np.arctan2(e[:, 1], e[:, 0]), direction[idx])
        g_i = np.where(idx == last, 0.0, gamma)
        energy = g_i * (1.0 - np.cos(xa[THETA] - theta_b))
        _, k_lo, k_hi = gain.interval(xa, path[idx], free[idx], energy)
        k = gain.choose(k_hi)
        ok = (free[idx] > 0.0) & (rho < free[idx]) & (k >= k_lo) & (k > 0.0)
        if not ok.any():
            return None
        m = int(np.flatnonzero(ok)[-1])
        return int(idx[m]), float(k[m]), float(theta_b[m])

    first = best_switch(0, xa0)
    if first is None:
        raise InfeasibleGainError(
            f"the start {path[0]} is not certified in any bubble within {lookahead} m along the "
            f"plan (containment radii {free[: ahead + 1].min():.3g} to "
            f"{free[: ahead + 1].max():.3g} m); plan with a smaller robot radius or start at rest."
        )
    i_target, k_sigma, theta_b = first
    events: list = [(0.0, f"bubble at s = {s_grid[i_target]:.2f} m, kSigma = {k_sigma:.3g}")]
    switches = 0
    radii: list = []

    def decide(t: float, xa: np.ndarray):
        nonlocal i_target, k_sigma, theta_b, switches
        if t > 0 and i_target < last:
            switch = best_switch(i_target - 1, xa)  # the current centre is a candidate too
            if switch is not None:
                if switch[0] != i_target:
                    switches += 1
                i_target, k_sigma, theta_b = switch
                if i_target == last:
                    events.append((t, f"goal bubble, kSigma = {k_sigma:.3g}"))
        if i_target == last:
            terminal.update(xa, t, events)
            if terminal.phase == "done":
                return None
        final = i_target == last
        radii.append(free[i_target])
        return [
            path[i_target][0],
            path[i_target][1],
            terminal.heading_cmd if final else theta_b,
            terminal.mode if final else APPROACH,
            k_sigma,
            0.0 if final else gamma,
        ]

    X, U, M, T, wall = _drive(loop, xa0, duration, decide)
    events.append((float(X.shape[0] - 1) * dt, f"{switches} bubble switches"))
    R_active = np.append(np.repeat(np.asarray(radii[: (X.shape[0] - 1) // steps]), steps),
                         radii[-1])
    monitor = {name: M[:, i] for i, name in enumerate(POSITION_MONITOR)}
    monitor.update(
        k_sigma=T[:, 4], mode=T[:, 3], bubble_x=T[:, 0], bubble_y=T[:, 1], bubble_R=R_active
    )
    monitor["containment"] = R_active - np.linalg.norm(X[:, :2] - T[:, :2], axis=1)
    monitor["clearance"] = scene.clearance(X[:, :2])
    return PendulumRun(
        t=dt * np.arange(X.shape[0]),
        x=X,
        tau=U[:, :2],
        monitor=monitor,
        alpha_m=alpha_m,
        wall_time_s=wall,
        build_time_s=build,
        events=tuple(events),
    )
