"""Control gains and sample times of the hover-mode helicopter, and the closed-form bounds on
them (Table 5.1, (5.25), (5.42), (5.45)).

Apart from the controller because the scenario reader (``switchpot.scenario``) builds them and
a bound can be checked without building any CasADi function.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.errors import InvalidParameterError
from switchpot.fields import check_fields, field

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class HeliControlParameters:
    """Control gains and sample times; Table 5.1's control rows are the defaults. Each field's
    unit, bound and meaning are declared with it."""

    kr: float = field(
        25.0, gt=0, unit="N m", doc="Attitude stiffness of (5.12); ``tau = -kr s_delta - ...``."
    )
    k_w: float = field(
        28.087,
        gt=0,
        unit="1/s",
        doc='Normalised angular damping: ``Kw = k_w Im`` [N m s] (``damping = "inertia"``; '
        "see :attr:`damping` for the other reading). Table 5.1's ``k_w = 28.087`` "
        "equals ``4 / Ixx`` to 5 digits; read as ``k_w I3`` it would give a roll pole of about "
        "-197 1/s, which a zero-order hold at ``dTl = 0.03 s`` cannot follow (``k_w dTl / Ixx = "
        "5.9 > 2``: the sampled loop diverges). As ``k_w Im`` every axis gets a damping rate of "
        "28 1/s, ``k_w dTl = 0.84``, and the sampled loop of Fig. 5.7 is stable.",
    )
    damping: Literal["inertia", "isotropic"] = field(
        "inertia",
        choices=("inertia", "isotropic"),
        doc='How Table 5.1\'s ``k_w`` makes the damping matrix of (5.12): ``"inertia"`` '
        "(default) ``Kw = k_w Im`` (4.00, 7.62, 7.63 N m s: every axis damped at ``k_w`` 1/s); "
        '``"isotropic"`` ``Kw = k_w mu_min I3`` with ``mu_min = min(Ixx, Iyy, Izz)`` (4.00 N m s '
        "on every axis, 1.9 times less on pitch and yaw). Both have the same smallest "
        "eigenvalue ``k_w mu_min`` and ``|Im^-1 Kw| = k_w``, so App. B's bounds "
        "(:mod:`switchpot.vehicles.helicopter.sampling`) barely tell them apart; the "
        "measured runs are in docs/DEVELOPMENT.md.",
    )
    delta_sq: float = field(
        0.5,
        gt=0,
        le=1,
        doc="``delta^2`` of Lemma B.1 / (B.10): the run starts only if ``Wf(t0) < 4 kr (1 - "
        "delta^2)``, which keeps the attitude error below ``acos(2 delta^2 - 1)`` (90 deg) for "
        "all time.",
    )
    lambda_f: float = field(
        0.704,
        unit="1/s",
        doc="Exponential rate of the LLC proof (App. B.1); the attitude-test asserts the "
        "measured rate of ``Vr`` is at least ``lambda_f``.",
    )
    eps_f: float = field(0.1913, doc="Cross-term weight of the LLC proof (App. B.1).")
    Rb: float = field(
        2.0,
        gt=0,
        unit="m",
        doc="Bubble radius of the single-bubble run (Fig. 5.4); also the cap on the shrunk radii "
        "of a path (``radius_cap = half_length + Rb``).",
    )
    kv: float = field(0.891, gt=0, unit="N/(m/s)", doc="Translational damping.")
    kt: float = field(
        0.131,
        gt=0,
        unit="J",
        doc="Potential gain; constant across bubbles (Sec. 5.4.2), bounded by (5.42).",
    )
    beta_h: float = field(
        0.1,
        gt=0,
        lt=1,
        doc="Relative horizontal force of (5.39); tilt ``gamma_i = asin(beta_h)`` (5.45).",
    )
    lambda_u: float = field(0.8, gt=0, le=1, doc="Shape of ``Un`` (5.20).")
    lambda_s: float = field(0.0808, unit="1/s", doc="Exponential rate of the HLC proof (App. B.2).")
    eps_s: float = field(0.1757, doc="Cross-term weight of the HLC proof (App. B.2).")
    dTl: float = field(
        0.03, gt=0, unit="s", doc="LLC sample period of the sampled run; a multiple of ``dt``."
    )
    dTh: float = field(
        0.3,
        gt=0,
        unit="s",
        doc="HLC sample period of the sampled run, a multiple of ``dTl``; also the period at "
        "which the switching logic runs in both modes.",
    )
    k_phi: float = field(
        0.3,
        gt=0,
        unit="rad/s",
        doc='Yaw-compensator gain of (5.36); not given in the text ("low enough to achieve '
        'gradual change"): 0.3 gives a heading time constant of about 6.7 s, slow against the '
        "LLC (0.1 s) and fast against a bubble transit (10-30 s).",
    )
    dt: float = field(
        0.01, gt=0, unit="s", doc="Fixed RK4 step of the plant; divides ``dTl`` and ``dTh``."
    )
    hlc_iterations: int = field(
        8,
        integer=True,
        ge=1,
        doc="Unrolled Newton iterations of the HLC (2 unknowns); the text reports about 6.",
    )
    llc_iterations: int = field(
        10,
        integer=True,
        ge=1,
        doc="Unrolled Levenberg-Marquardt iterations of the LLC (4 unknowns); the text reports "
        "about 6.",
    )
    llc_thrust_weight: float = field(
        1e-3,
        unit="N m / N",
        doc="Weight of ``Tm - Tm_hlc`` in the LLC's least squares. Small, so the torque "
        "equations win whenever they cannot be met at the HLC's ``Tm`` (\"raise ``Tm`` only when "
        'it must", Remark 5.5); where they can, the minimiser keeps ``Tm = Tm_hlc`` exactly.',
    )
    llc_damping: float = field(
        1e-9, unit="(N m)^2", doc="Levenberg-Marquardt damping ``mu`` added to ``J^T J``."
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # across fields: the sample periods are whole multiples of each other
        for name, period in (("dTl", self.dTl), ("dTh", self.dTh)):
            ratio = period / self.dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise InvalidParameterError(
                    f"{name} = {period} s must be a whole multiple of dt = {self.dt} s."
                )
        ratio = self.dTh / self.dTl
        if abs(ratio - round(ratio)) > 1e-9:
            raise InvalidParameterError(
                f"dTh = {self.dTh} s must be a whole multiple of dTl = {self.dTl} s."
            )

    def damping_matrix(self, inertia: ArrayLike) -> FloatArray:
        """``Kw`` of the attitude law (5.12) [N m s], shape (3, 3), for the principal inertias
        ``inertia`` = ``(Ixx, Iyy, Izz)`` [kg m^2] (see :attr:`damping`)."""
        inertia = np.asarray(inertia, dtype=float).reshape(3)
        if self.damping == "inertia":
            return self.k_w * np.diag(inertia)
        return self.k_w * float(inertia.min()) * np.eye(3)

    @property
    def gamma_i(self) -> float:
        """Largest tilt of the commanded force from the vertical, (5.45) [rad]."""
        return tilt_limit(self.beta_h)

    @property
    def steps_per_llc(self) -> int:
        """RK4 steps per LLC sample."""
        return int(round(self.dTl / self.dt))

    @property
    def llc_per_hlc(self) -> int:
        """LLC samples per HLC sample."""
        return int(round(self.dTh / self.dTl))

    @property
    def steps_per_hlc(self) -> int:
        """RK4 steps per HLC sample (and per switching decision)."""
        return self.steps_per_llc * self.llc_per_hlc


def kt_upper_bound(m: float, g: float, Rb: float, beta_h: float, lambda_u: float) -> float:
    """Largest ``kt`` for which the HLC's horizontal force stays below ``beta_h m g``, (5.42).

    ``kt <= beta_h m g Rb lambda_u / (2 (1 + lambda_u + lambda_u^2))``.

    Parameters
    ----------
    m, g : float
        Mass [kg] and gravity [m/s^2].
    Rb : float
        Bubble radius [m].
    beta_h, lambda_u : float
        See :class:`HeliControlParameters`.

    Returns
    -------
    float
        Bound on ``kt`` [J].
    """
    return beta_h * m * g * Rb * lambda_u / (2.0 * (1.0 + lambda_u + lambda_u**2))


def normalised_potential(n2: float | FloatArray, lambda_u: float) -> float | FloatArray:
    """``Un`` of (5.20) at ``n2 = |rho|^2`` (``rho`` the offset from the centre over ``Rb``):
    ``n2 / (n2 + lambda_u (1 - n2))``, 0 at the centre, 1 on the boundary.

    Parameters
    ----------
    n2 : float or numpy.ndarray
        ``|p - c|^2 / Rb^2``.
    lambda_u : float
        See :class:`HeliControlParameters`.

    Returns
    -------
    float or numpy.ndarray
    """
    return n2 / (n2 + lambda_u * (1.0 - n2))


def kt_lower_bound(m: float, speed: float, rho_ratio: float, lambda_u: float) -> float:
    """Smallest ``kt`` with which a start can stay in its bubble, (5.25).

    ``kt (1 - Un(rho0)) > 1/2 m |v0|^2``: the bubble's Lyapunov function ``Ws = 1/2 m |v|^2 +
    kt Un`` starts below ``kt``, its value on the boundary; ``kt`` must exceed the bound
    returned (strictly).

    Parameters
    ----------
    m : float
        Mass [kg].
    speed : float
        ``|v0|`` [m/s].
    rho_ratio : float
        ``|p0 - c| / Rb`` of the start.
    lambda_u : float
        See :class:`HeliControlParameters`.

    Returns
    -------
    float
        [J]; ``inf`` for a start on or outside the boundary.
    """
    n2 = float(rho_ratio) ** 2
    if n2 >= 1.0:
        return math.inf
    return 0.5 * m * float(speed) ** 2 / (1.0 - float(normalised_potential(n2, lambda_u)))


def tilt_limit(beta_h: float) -> float:
    """``gamma_i`` of (5.45): ``cos gamma_i = sqrt(1 - beta_h^2)``, i.e. ``asin(beta_h)`` [rad]."""
    return math.asin(beta_h)
