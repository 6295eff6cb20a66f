"""The control parameters of the switched bounded potentials (Table 3.1 as the default):
:class:`BubbleControlParameters`.

Limits (torque, kinetic energy), bubble sizes (``Ro = sigma_o Ri``, the step ``xi_m``, the final
tolerance ``delta``), the potentials' weights and the damping schedules of controllers A and B.
Nothing here is specific to the unicycle, whose Table 3.1 supplies the defaults: any planar
vehicle navigated by :mod:`switchpot.navigation` takes the same entries (its ``Ri`` from its
model). Apart from the navigator because scenario files, the sweep and the bounds read them
without running one.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import casadi as ca

from switchpot.errors import InvalidParameterError, SwitchpotError, shown
from switchpot.fields import check_fields, field
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1

__all__ = ["UNICYCLE_CONTROL_TABLE_3_1", "BubbleControlParameters", "check_kind"]


# -- parameters (Table 3.1) -------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class BubbleControlParameters:
    """Control entries of Table 3.1 (SI units), for any vehicle the switched potentials drive.
    Each field's unit, bound and meaning are declared with it; the damping schedules are checked
    in ``__post_init__``."""

    gamma: float = field(
        10.0, gt=0, doc="Orientation weight of the potentials (3.15), (3.19), dimensionless."
    )
    lam: float = field(1.0, gt=0, doc="Analytical-switch constant (2.30), dimensionless.")
    tau_max: float = field(
        0.7, gt=0, unit="N m", doc="Bound on the 2-norm of the wheel-torque vector ``|tau|_2``."
    )
    U_KE_max: float = field(0.13644, gt=0, unit="J", doc="Bound on the kinetic energy.")
    sigma_s: float = field(
        0.7,
        gt=0,
        doc="Fraction of the free radius a new bubble may move, "
        "``xi_m = sigma_s (sigma_o - 1) Ri``.",
    )
    sigma_o: float = field(
        2.0,
        gt=1,
        doc="Bubble size ``Ro = sigma_o Ri``.",
        why="the bubble must be larger than the robot",
    )
    delta: float = field(
        0.125,
        gt=0,
        lt=1,
        doc="Final tolerance: controller A runs until ``rho < delta Ri``, then controller B in a "
        "bubble of radius ``(1 + delta) Ri``, i.e. ``R = delta Ri``.",
    )
    # the schedules are three numbers each, read and bounded against alpha_hat_m_* in
    # __post_init__: declared here for their meaning only
    alpha_hat_A: tuple[float, float, float] = field(
        (0.1, 9.9, 50.0),
        checked=False,
        doc="Damping schedule of controller A, ``(a0, a1, k)``: ``alpha_hat = a0 + a1 "
        "exp(-k eps^2)`` (Table 3.1: ``0.1 + 9.9 exp(-50 eps^2)``), three finite numbers, "
        "``a0 > 0``, ``a1, k >= 0``, ``a0 + a1 <= alpha_hat_m_A``.",
    )
    alpha_hat_m_A: float = field(
        10.0, doc="Its bound ``alpha_hat_m`` used in ``chi_m`` (Table 3.1: 10)."
    )
    alpha_hat_B: tuple[float, float, float] = field(
        (0.5, 9.6, 100.0),
        checked=False,
        doc="Damping schedule of controller B, ``(a0, a1, k)``: ``alpha_hat = a0 + a1 "
        "exp(-k (cos^2 phi + sin^2 theta))`` (Table 3.1: 0.5, 9.6, 100), as for A with "
        "``a0 + a1 <= alpha_hat_m_B``.",
    )
    alpha_hat_m_B: float = field(10.1, doc="Its bound (Table 3.1: 10.1).")
    Ri: float = field(
        UNICYCLE_TABLE_3_1.Ri,
        gt=0,
        unit="m",
        doc="Robot radius (default ``switchpot.models.unicycle.UNICYCLE_TABLE_3_1.Ri``).",
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # the schedules are structured values (three numbers, stored as a tuple of floats) bounded
        # by another field (alpha_hat_m_*): checked here
        for kind in ("A", "B"):
            schedule = getattr(self, f"alpha_hat_{kind}")
            try:
                values = tuple(float(v) for v in schedule)
            except (TypeError, ValueError):
                values = ()
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise InvalidParameterError(
                    f"alpha_hat_{kind} = {shown(schedule)} must be three finite "
                    "numbers (a0, a1, k)."
                )
            # a tuple of floats whatever was given (a list would make the frozen dataclass
            # unhashable)
            object.__setattr__(self, f"alpha_hat_{kind}", values)
            a0, a1, k = values
            m = getattr(self, f"alpha_hat_m_{kind}")
            # alpha_hat > 0 keeps Vdot < 0; alpha_hat <= alpha_hat_m keeps the torque bound valid.
            if not (a0 > 0 and a1 >= 0 and k >= 0 and a0 + a1 <= m * (1 + 1e-12)):
                raise InvalidParameterError(
                    f"controller {kind}: the damping schedule {a0} + {a1} exp(-{k} ...) must be "
                    f"positive and at most alpha_hat_m_{kind} = {m} (its maximum is {a0 + a1})."
                )

    @property
    def Ro(self) -> float:
        """Bubble radius ``sigma_o Ri`` [m]."""
        return self.sigma_o * self.Ri

    @property
    def R(self) -> float:
        """Free radius of the travelling bubbles ``Ro - Ri`` [m]."""
        return self.Ro - self.Ri

    @property
    def R_last(self) -> float:
        """Free radius of the last bubble (radius ``(1 + delta) Ri``), ``delta Ri`` [m]."""
        return self.delta * self.Ri

    @property
    def xi_m(self) -> float:
        """Largest move of a new bubble's centre, ``sigma_s (sigma_o - 1) Ri`` [m]."""
        return self.sigma_s * (self.sigma_o - 1) * self.Ri

    def alpha_hat_m(self, kind: Literal["A", "B"]) -> float:
        """Damping bound ``alpha_hat_m`` of controller ``kind``.

        Parameters
        ----------
        kind : {"A", "B"}

        Returns
        -------
        float
        """
        return float(getattr(self, f"alpha_hat_m_{check_kind(kind)}"))

    def alpha_hat(self, kind: Literal["A", "B"], c: ca.SX, R: float | ca.SX) -> ca.SX:
        """State-dependent damping schedule ``alpha_hat`` of Table 3.1.

        Parameters
        ----------
        kind : {"A", "B"}
        c : casadi.SX
            Cartesian bubble coordinates ``[X, Y, theta]`` (theta wrapped), shape ``(3, 1)``.
        R : float or casadi.SX
            Free radius [m].

        Returns
        -------
        casadi.SX
            ``alpha_hat`` in ``(0, alpha_hat_m]``, scalar.

        Notes
        -----
        B's schedule uses ``cos^2 phi = X^2 / rho^2``, undefined at the centre; there it takes
        the value at ``phi = 0`` (the ``atan2(0, 0) = 0`` convention), through a guard whose
        derivative is finite. Damping need not be continuous for ``Vdot = -Kd |nu|^2 <= 0``.
        """
        a0, a1, k = getattr(self, f"alpha_hat_{check_kind(kind)}")
        X, Y, th = c[0], c[1], c[2]
        if kind == "A":
            shape = (X**2 + Y**2) / R**2
        else:
            r2 = X**2 + Y**2
            positive = r2 > 0
            cos2_phi = ca.if_else(positive, X**2 / ca.if_else(positive, r2, 1.0), 1.0)
            shape = cos2_phi + ca.sin(th) ** 2
        return a0 + a1 * ca.exp(-k * shape)


#: Table 3.1's control entries (``Ri`` from :data:`switchpot.models.unicycle.UNICYCLE_TABLE_3_1`).
UNICYCLE_CONTROL_TABLE_3_1 = BubbleControlParameters()


def check_kind(kind: str) -> str:
    """``kind`` if it names controller A or B, else a clear error."""
    if kind not in ("A", "B"):
        raise SwitchpotError(
            f"unknown unicycle controller {shown(kind)}; choose 'A' (to the "
            "centre) or 'B' (heading)."
        )
    return kind
