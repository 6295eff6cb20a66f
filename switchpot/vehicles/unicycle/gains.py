"""The unicycle's control parameters and their certified bounds (Table 3.1, Fig. 3.2, Table 3.2).

:class:`UnicycleControlParameters` holds the control entries of Table 3.1 (limits, bubble sizes,
the damping schedules of controllers A and B); :func:`unicycle_chi_m` and
:func:`unicycle_speed_suprema` reproduce Fig. 3.2 and Table 3.2 with the generic maximisations of
:mod:`switchpot.bounds` (which knows no vehicle), and :func:`kinematic_gains` turns the latter
into the kinematic law's gains (3.29). :func:`default_unicycle` is the compiled unicycle of Table
3.1 that every default of the wing uses.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import TYPE_CHECKING, Literal

import casadi as ca
import numpy as np

from switchpot.bounds import Maximum, chi_m, kinematic_speed_suprema, mu
from switchpot.errors import InvalidParameterError, SwitchpotError, shown
from switchpot.fields import check_fields, field
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from switchpot.vehicles.unicycle.potentials import potential_a, potential_b

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "UNICYCLE_CONTROL_TABLE_3_1",
    "SpeedSuprema",
    "UnicycleControlParameters",
    "default_unicycle",
    "kinematic_gains",
    "unicycle_chi_m",
    "unicycle_speed_suprema",
]


@functools.cache
def default_unicycle() -> CompiledModel:
    """The unicycle of Table 3.1, compiled once per process (and read from the model cache).

    The default ``model`` of every function of the wing that takes one.

    Returns
    -------
    CompiledModel
        ``switchpot.codegen.compile(switchpot.models.get("unicycle"))``.
    """
    from switchpot import codegen, models
    return codegen.compile(models.get("unicycle"))


# -- parameters (Table 3.1) -------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class UnicycleControlParameters:
    """Control entries of Table 3.1 (SI units). Each field's unit, bound and meaning are declared
    with it; the damping schedules are checked in ``__post_init__``."""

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
        return float(getattr(self, f"alpha_hat_m_{_kind(kind)}"))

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
        a0, a1, k = getattr(self, f"alpha_hat_{_kind(kind)}")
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
UNICYCLE_CONTROL_TABLE_3_1 = UnicycleControlParameters()


def _kind(kind: str) -> str:
    if kind not in ("A", "B"):
        raise SwitchpotError(
            f"unknown unicycle controller {shown(kind)}; choose 'A' (to the "
            "centre) or 'B' (heading)."
        )
    return kind


# -- Fig. 3.2, Table 3.2 ----------------------------------------------------------------------
def _unicycle_setup(
    kind: str,
    parameters: UnicycleControlParameters,
    R: float | None,
    eps_max: float,
    model: CompiledModel | None,
) -> tuple[CompiledModel, ca.Function, ca.Function, float]:
    _kind(kind)
    R = parameters.R if R is None else float(R)
    if not (R > 0 and 0 < eps_max < 1):
        raise SwitchpotError(f"need R > 0 and 0 < eps_max < 1; got R = {R}, eps_max = {eps_max}.")
    build = potential_a if kind == "A" else potential_b
    q, Rs = ca.SX.sym("q", 3), ca.SX.sym("R")
    potential = ca.Function(f"U_{kind}", [q, Rs], [build(q, Rs, parameters.gamma)])
    z = ca.SX.sym("z", 3)  # [eps, phi, theta]
    polar = ca.Function(
        "polar", [z], [ca.vertcat(R * z[0] * ca.cos(z[1]), R * z[0] * ca.sin(z[1]), z[2])]
    )
    return (default_unicycle() if model is None else model), potential, polar, R


@functools.cache
def unicycle_chi_m(
    kind: Literal["A", "B"],
    parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    *,
    R: float | None = None,
    eps_max: float = 0.99,
    grid: tuple[int, int, int] = (45, 49, 49),
    model: CompiledModel | None = None,
) -> Maximum:
    """``chi_m`` of controller A or B (Fig. 3.2), maximised over ``eps in [0, eps_max]``,
    ``phi, theta in [-pi, pi]``, with ``mu`` and ``|B|_m`` of the Table 3.1 unicycle.

    Cached: each (kind, parameters, R) is maximised once per process.

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional
        Default Table 3.1.
    R : float, optional
        Free radius [m]; default ``parameters.R`` (``Ro - Ri``); the last bubble has
        ``parameters.R_last``.
    eps_max : float, optional
        Upper end of ``eps`` (the dissertation used 0.99; the maximum is interior, so any value
        close to 1 gives the same ``chi_m``).
    grid : tuple of int, optional
        Grid points in ``(eps, phi, theta)``.
    model : CompiledModel, optional
        The compiled unicycle (its ``S``, ``S^T M S``); default Table 3.1's.

    Returns
    -------
    Maximum
        ``value = chi_m`` [1/m]; ``argmax = [eps, phi, theta]``.
    """
    model, potential, polar, R = _unicycle_setup(kind, parameters, R, eps_max, model)
    samples = np.array([[0.0, 0.0, th] for th in np.linspace(-np.pi, np.pi, 9)])
    return chi_m(
        model,
        potential,
        lam=parameters.lam,
        alpha_hat_m=parameters.alpha_hat_m(kind),
        mu=mu(model, samples),
        parametrisation=polar,
        lower=(0.0, -np.pi, -np.pi),
        upper=(eps_max, np.pi, np.pi),
        potential_parameters=[R],
        grid=grid,
    )


@dataclasses.dataclass(frozen=True, eq=False)  # holds arrays: compare fields
class SpeedSuprema:
    """Suprema of the kinematic law's speeds at ``kv = kw = 1`` (Table 3.2).

    Attributes
    ----------
    v_s : float
        Supremum of ``|v|`` [m/s].
    w_s : float
        Supremum of ``|thetadot|`` [rad/s].
    v_argmax, w_argmax : numpy.ndarray
        Where they are attained, ``[eps, phi, theta]``.
    """

    v_s: float
    w_s: float
    v_argmax: np.ndarray
    w_argmax: np.ndarray


@functools.cache
def unicycle_speed_suprema(
    kind: Literal["A", "B"],
    parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    *,
    R: float | None = None,
    eps_max: float = 0.99,
    grid: tuple[int, int, int] = (45, 49, 49),
    model: CompiledModel | None = None,
) -> SpeedSuprema:
    """``v_s, w_s`` of the kinematic controller (3.26)-(3.29) with potential A or B (Table 3.2).

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional
        Uses ``gamma``, ``lam``, ``R``.
    R : float, optional
        Free radius [m]; default ``parameters.R``.
    eps_max : float, optional
        Upper end of ``eps``: 0.99 reproduces Table 3.2; values closer to 1 approach the true
        suprema over the open bubble (B's ``v_s -> 2/R``, not attained).
    grid : tuple of int, optional
        Grid points in ``(eps, phi, theta)``.
    model : CompiledModel, optional
        The compiled unicycle (its ``S``); default Table 3.1's.

    Returns
    -------
    SpeedSuprema
    """
    model, potential, polar, R = _unicycle_setup(kind, parameters, R, eps_max, model)
    v, w = kinematic_speed_suprema(
        model,
        potential,
        lam=parameters.lam,
        parametrisation=polar,
        lower=(0.0, -np.pi, -np.pi),
        upper=(eps_max, np.pi, np.pi),
        potential_parameters=[R],
        grid=grid,
    )
    return SpeedSuprema(v.value, w.value, v.argmax, w.argmax)


def kinematic_gains(v_m: float, w_m: float, v_s: float, w_s: float) -> tuple[float, float]:
    """Gains of the kinematic law from speed limits (3.29): ``kv = v_m / v_s``, ``kw = w_m / w_s``.

    Parameters
    ----------
    v_m : float
        Forward-speed limit [m/s].
    w_m : float
        Turning-speed limit [rad/s].
    v_s, w_s : float
        Suprema at unit gains [m/s], [rad/s] (:func:`unicycle_speed_suprema`).

    Returns
    -------
    tuple of float
        ``(kv, kw)`` [dimensionless].
    """
    if not all(x > 0 for x in (v_m, w_m, v_s, w_s)):
        raise SwitchpotError(
            f"speed limits and suprema must be > 0; got v_m={v_m}, w_m={w_m}, v_s={v_s}, "
            f"w_s={w_s}."
        )
    return v_m / v_s, w_m / w_s
