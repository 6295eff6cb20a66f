"""Gains of the wheeled pendulum's controllers and the bounds that certify them (SPEC 5).

The dataclasses of the lower level (4.49)/(4.78), the velocity controller (4.49)-(4.53) and the
position controller (4.61)-(4.78), :data:`BUBBLE_GAINS` for crossing bubble chains, the certified
interval of ``kSigma`` (:func:`k_sigma_interval`, design choice 3 of the package docstring,
:mod:`switchpot.vehicles.wheeled_pendulum`) and the checks every controller starts with: the pitch
limit and the height of the centre of mass. Apart from
:mod:`~switchpot.vehicles.wheeled_pendulum.control` because these are plain numbers and their
bounds: nothing here builds a CasADi expression, and the scenario files read these dataclasses.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import (
    InfeasibleGainError,
    PendulumControlError,
    PitchIneffectiveError,
    PitchLimitError,
    shown,
)
from switchpot.fields import check_fields, field
from switchpot.two_time_scale import (
    FastSubsystem,
    FirstOrderLoop,
    SecondOrderLoop,
    SlowSubsystem,
    TwoTimeScale,
)

__all__ = [
    "BUBBLE_GAINS",
    "LowerLevelGains",
    "PositionGains",
    "VelocityGains",
    "check_centre_of_mass",
    "check_pitch_limit",
    "k_sigma_interval",
    "max_potential_slope",
    "position_time_scales",
    "velocity_time_scales",
]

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


@dataclasses.dataclass(frozen=True)
class LowerLevelGains:
    """Gains of the lower-level linear loops (4.49), (4.78).

    Table 4.1 is garbled (SPEC 5); ``ka = 1000`` and ``kq = 100`` are kept, the dampings are
    raised so that both loops are critically or over-damped with sub-second settling: pitch
    poles ``-20, -50`` 1/s (2 % settling in about 0.25 s), heading poles ``-10, -10`` 1/s
    (about 0.6 s). Each field's unit, bound and meaning are declared with it.
    """

    kq: float = field(100.0, gt=0, unit="1/s^2", doc="Heading stiffness.")
    kqv: float = field(20.0, gt=0, unit="1/s", doc="Heading damping, ``>= 2 sqrt(kq)``.")
    ka: float = field(1000.0, gt=0, unit="1/s^2", doc="Pitch stiffness.")
    kav: float = field(
        70.0,
        gt=0,
        unit="1/s",
        doc="Pitch damping, ``>= 2 sqrt(ka)`` (non-negative impulse response).",
    )

    def __post_init__(self) -> None:
        check_fields(self, PendulumControlError)
        # across fields: both loops critically or over-damped, as documented; the pitch bound of
        # the package docstring needs the pitch loop's impulse response to be non-negative
        for damping, stiffness in (("kqv", "kq"), ("kav", "ka")):
            d, k = getattr(self, damping), getattr(self, stiffness)
            if d < 2.0 * math.sqrt(k) * (1.0 - 1e-12):
                raise PendulumControlError(
                    f"LowerLevelGains.{damping} = {shown(d)} must be >= 2 sqrt({stiffness}) = "
                    f"{2.0 * math.sqrt(k):.6g} 1/s (critically or over-damped)."
                )

    @property
    def pitch_loop(self) -> SecondOrderLoop:
        """``alphaddot = w2 = -kav alphadot - ka (alpha - alpha_r)`` (4.49): poles ``-20, -50``
        1/s with the defaults."""
        return SecondOrderLoop(self.ka, self.kav, name="pitch alpha (4.49)")

    @property
    def heading_loop(self) -> SecondOrderLoop:
        """``thetaddot = w1 = -kqv thetadot - kq (theta - theta_d)`` (4.49): poles ``-10, -10``
        1/s with the defaults."""
        return SecondOrderLoop(self.kq, self.kqv, name="heading theta (4.49)")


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

    def speed_loop(self, slope: float, alpha_m: float) -> SecondOrderLoop:
        """The linearised speed loop ``s^2 + kr c s + kv alpha_m^4 c^2`` (an ideal lower level:
        ``vdot = c alpha_r``) for the slope ``c`` [m/s^2/rad] and the limit ``alpha_m`` [rad]:
        natural frequency ``omega``, damping ratio ``zeta`` unless ``kr``, ``kv`` are given."""
        kr, kv = self.resolve(slope, alpha_m)
        return SecondOrderLoop(kv * alpha_m**4 * slope**2, kr * slope, name="speed v (4.53)")


@dataclasses.dataclass(frozen=True)
class PositionGains:
    """Gains and thresholds of the position controller (4.61)-(4.78) and its terminal phase.

    Each field's unit, bound and meaning are declared with it.
    """

    sigma: float = field(2.0, gt=1, doc="``sigma > 1`` of (4.73).", why="the potential (4.73)")
    zeta_v: float = field(
        1.0,
        ge=0,
        doc="Forward damping as a ratio: ``kv = 2 zeta_v sqrt(2 kSigma / (sigma + 1))`` [1/s] "
        "(critical for the radial motion at ``xi = 1``); reduced when infeasible.",
    )
    zeta_w: float = field(
        1.0,
        ge=0,
        doc="Yaw damping as a ratio: ``kw = 2 zeta_w sqrt(heading_stiffness + kSigma rho^2 / "
        "(c (sigma+1)^2)) + kw_floor`` [1/s].",
    )
    kw_floor: float = field(0.05, ge=0, unit="1/s", doc="Minimum yaw damping.")
    yaw_weight: float = field(
        1.0,
        gt=0,
        unit="m^2/rad^2",
        doc="``c`` of ``V = V_Sigma + v^2/2 + c thetadot^2/2`` (1 in the text).",
    )
    heading_stiffness: float = field(
        0.0,
        ge=0,
        unit="1/s^2",
        doc="``gamma / c`` of the bubbles' heading term (0: the text's (4.73) alone).",
    )
    alpha_margin: float = field(
        0.8,
        gt=0,
        le=1,
        doc="``alpha_max = alpha_margin * alpha_m`` bounds the reference pitch.",
    )
    k_sigma_max: float = field(
        1.0,
        gt=0,
        unit="1/s^2",
        doc="Cap on ``kSigma``: keeps ``kv`` (and the higher level) well below the pitch zero "
        "(design choice 7).",
    )
    k_sigma_safety: float = field(
        0.9,
        gt=0,
        le=1,
        doc="``kSigma`` is this fraction of the largest certified value.",
    )
    tracking_rate: float = field(
        8.0,
        gt=0,
        unit="1/s",
        doc="Rate at which ``alpha_r`` follows the higher level's solution.",
    )
    eps: float = field(
        0.2,
        gt=0,
        unit="rad/s",
        doc="Gate width: the higher level acts with weight ``exp(-(alphadot/eps)^2)``.",
    )
    terminal_radius: float = field(
        0.25,
        gt=0,
        unit="m",
        doc="Start the terminal manoeuvre within this distance of the final target.",
    )
    k_hold: float = field(
        0.4, gt=0, unit="1/s^2", doc="Position hold stiffness of the terminal manoeuvre."
    )
    c_hold: float = field(
        1.3, gt=0, unit="1/s", doc="Position hold damping of the terminal manoeuvre."
    )
    rotate_radius: float = field(
        0.004, gt=0, unit="m", doc="Start the final rotation once ``rho`` is below this ..."
    )
    rotate_speed: float = field(
        0.01,
        gt=0,
        unit="m/s",
        doc="... and ``|v|`` below this (and ``|thetadot|``, ``|alphadot|`` below 0.01).",
    )
    turn_error_max: float = field(
        0.15,
        gt=0,
        unit="rad",
        doc="Smooth saturation of the heading error in terminal turns; the turn rate is then "
        "at most ``kq turn_error_max / kqv``.",
    )
    heading_tolerance: float = field(
        math.radians(0.5),
        gt=0,
        unit="rad",
        doc="The run is done when the heading error is below this (and the speeds are small).",
    )
    lower: LowerLevelGains = field(
        LowerLevelGains(), kind=LowerLevelGains, doc="Lower-level gains."
    )

    def __post_init__(self) -> None:
        check_fields(self, PendulumControlError)

    @property
    def gamma(self) -> float:
        """Weight of the bubbles' heading term, ``c * heading_stiffness`` [m^2/s^2]."""
        return self.yaw_weight * self.heading_stiffness

    def radial_loops(self, k_sigma: float) -> tuple[SecondOrderLoop, SecondOrderLoop]:
        """The position loop linearised along the heading line at ``kSigma`` [1/s^2], with an
        ideal lower level (``vdot`` = the right side of (4.76)): stiffness ``2 kSigma / (sigma +
        1)`` facing the target (``xi = 1``) and ``2 kSigma / (sigma - 1)`` backing onto it
        (``xi = -1``), damping ``kv = 2 zeta_v sqrt(2 kSigma / (sigma + 1))`` (critical facing
        the target)."""
        forward = 2.0 * k_sigma / (self.sigma + 1.0)
        kv = 2.0 * self.zeta_v * math.sqrt(forward)
        return (
            SecondOrderLoop(forward, kv, name="radial, facing the target (4.76)"),
            SecondOrderLoop(2.0 * k_sigma / (self.sigma - 1.0), kv,
                            name="radial, backing onto the target (4.76)"),
        )  # fmt: skip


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


def velocity_time_scales(gains: VelocityGains, slope: float, alpha_m: float) -> TwoTimeScale:
    """Sec. 2.4's form of the velocity controller (4.49)-(4.53).

    Fast: the pitch ``alpha``, feedback-linearised (``alphaddot = w2``), tracking the higher
    level's state ``alpha_r`` through :attr:`LowerLevelGains.pitch_loop`. Slow: the speed ``v``,
    driven by the barrier potential (4.50) through ``alpha_r``
    (:meth:`VelocityGains.speed_loop`). Defaults: ``lambda_f = 20``, ``lambda_s = 1`` 1/s,
    ``eps = 0.05``.

    Parameters
    ----------
    gains : VelocityGains
    slope : float
        ``f_ss'(0)`` (4.55) [m/s^2/rad].
    alpha_m : float
        Pitch limit [rad].
    """
    fast = FastSubsystem(("alpha",), "feedback-linearised", (gains.lower.pitch_loop,))
    slow = SlowSubsystem(
        ("v",),
        "V = 1/2 kv (v - v_d)^2 + 1/(2 (alpha_m^2 - alpha_r^2)) (4.50)",
        (gains.speed_loop(slope, alpha_m),),
    )
    return TwoTimeScale(fast, slow)


def position_time_scales(gains: PositionGains) -> TwoTimeScale:
    """Sec. 2.4's form of the position controller (4.61)-(4.78) at its largest ``kSigma``.

    Fast: the pitch ``alpha``, feedback-linearised, following the higher level's ``alpha_r*`` in
    series through the gated lag of ``alpha_r`` (rate ``tracking_rate``, design choice 1 of
    :mod:`switchpot.vehicles.wheeled_pendulum`) and :attr:`LowerLevelGains.pitch_loop`. Slow: the
    position, driven by (4.73) (:meth:`PositionGains.radial_loops` at ``k_sigma_max``: a decision
    never picks a larger ``kSigma``, and the loop is fastest there). Defaults: ``lambda_f = 8``,
    ``lambda_s = sqrt(2/3) = 0.816`` 1/s, ``eps = 0.102``; :data:`BUBBLE_GAINS`: ``lambda_s =
    sqrt(4/7) = 0.756``, ``eps = 0.0945``.
    """
    fast = FastSubsystem(
        ("alpha",),
        "feedback-linearised",
        (FirstOrderLoop(gains.tracking_rate, "alpha_r follows alpha_r* (gated)"),
         gains.lower.pitch_loop),
    )  # fmt: skip
    slow = SlowSubsystem(
        ("xo", "yo"),
        "V_Sigma = kSigma rho^2 / (sigma + cos(theta - phi)) (4.73)",
        gains.radial_loops(gains.k_sigma_max),
    )
    return TwoTimeScale(fast, slow)
