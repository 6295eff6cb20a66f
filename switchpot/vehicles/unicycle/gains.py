"""The unicycle's control parameters and their certified bounds (Table 3.1, Fig. 3.2, Table 3.2).

:class:`UnicycleControlParameters` is
:class:`switchpot.navigation.parameters.BubbleControlParameters` (the control entries of Table
3.1: limits, bubble sizes, the damping schedules of controllers A and B) by its Ch. 3 name;
:func:`unicycle_chi_m` and :func:`unicycle_speed_suprema` reproduce Fig. 3.2 and Table 3.2 with
the generic maximisations of :mod:`switchpot.bounds` (which knows no vehicle), and
:func:`kinematic_gains` turns the latter into the kinematic law's gains (3.29).
:func:`default_unicycle` is the compiled unicycle of Table 3.1 that every default of the wing
uses.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import TYPE_CHECKING, Literal

import casadi as ca
import numpy as np

from switchpot.bounds import Maximum, kinematic_speed_suprema
from switchpot.errors import SwitchpotError
from switchpot.navigation.controller import bubble_chi_m
from switchpot.navigation.parameters import (
    UNICYCLE_CONTROL_TABLE_3_1,
    BubbleControlParameters,
    check_kind,
)
from switchpot.navigation.potentials import potential_a, potential_b
from switchpot.navigation.vehicle import planar_vehicle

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


#: The unicycle's name for the control entries of Table 3.1 (the same class every navigated vehicle
#: uses).
UnicycleControlParameters = BubbleControlParameters


@functools.cache
def default_unicycle() -> CompiledModel:
    """The unicycle of Table 3.1, compiled once per process (and read from the model cache).

    The default ``model`` of every function of the wing that takes one.

    Returns
    -------
    CompiledModel
        ``switchpot.codegen.compile(switchpot.models.get("unicycle"))`` (from the cache
        without sympy when it holds it: :func:`switchpot.codegen.compile_named`).
    """
    from switchpot import codegen

    return codegen.compile_named("unicycle")


# -- Fig. 3.2, Table 3.2 ----------------------------------------------------------------------
def _unicycle_setup(
    kind: str,
    parameters: UnicycleControlParameters,
    R: float | None,
    eps_max: float,
    model: CompiledModel | None,
) -> tuple[CompiledModel, ca.Function, ca.Function, float]:
    check_kind(kind)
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
    check_kind(kind)
    model = default_unicycle() if model is None else model
    vehicle = planar_vehicle(model, radius=parameters.Ri)
    R = parameters.R if R is None else float(R)
    # the navigator's own maximisation (and cache): the same expressions, the same numbers
    return bubble_chi_m(kind, vehicle, parameters, R, eps_max=eps_max, grid=tuple(grid))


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
