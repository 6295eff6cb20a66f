"""The potential-based law (2.22)/(2.35) for any fully actuated reduced model, and the bubble
frame of planar vehicles with a heading (SPEC sections 2 and 3, dissertation Sec. 2.3 and 3.2).

General law. For a compiled model with ``m = n - k`` inputs (so ``B = (S^T E)^{-1}`` exists) and a
potential ``U_inf(q, theta_p)`` given as a ``casadi.Function`` of the model's coordinates,

    ``tau = -B(q) (Kp h'(U_inf) S(q)^T dU_inf/dq + Kd nu)``,  ``h' = lam / (lam + U_inf)^2``,

with ``Kd = alpha_hat sqrt(Kp)``. :func:`potential_law` returns it as a ``casadi.Function``
``(x, params) -> tau`` built from SX (no callbacks), so it composes symbolically with the model's
``dynamics`` into a compiled closed loop. ``params = [Kp, theta_p]``: the gain first, then the
potential's own parameters (e.g. the bubble), so one compiled loop serves every bubble.
:func:`lyapunov_function` gives ``V = Kp U_Sigma + U_KE`` with ``Vdot = -Kd |nu|^2``.

Bubble frame. The bubble frame is ``[x0, y0, angle]`` in the world; :func:`world_to_bubble` and
:func:`world_to_bubble_polar` map ``q = [xc, yc, theta]`` to the bubble's Cartesian ``c`` and
polar ``p = [rho, phi, theta]`` (heading measured from the bubble's X axis, wrapped to
``(-pi, pi]``). The unicycle's controllers A (3.15) and B (3.19), the general law with its
potentials composed with that map, are in :mod:`switchpot.vehicles.unicycle.control`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.errors import SingularInputMatrixError, SwitchpotError, shown
from switchpot.potentials import (
    analytical_switch,
    analytical_switch_slope,
    safe_norm,
    wrap_angle,
)

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "BubbleFrame",
    "bounded_potential_function",
    "bubble_to_world",
    "closed_loop_dynamics",
    "kinematic_law",
    "lyapunov_function",
    "potential_law",
    "reduced_gradient",
    "world_to_bubble",
    "world_to_bubble_polar",
]


# -- model plumbing ---------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Layout:
    n: int  # coordinates q
    m: int  # reduced speeds nu
    n_theta: int  # potential parameters


def _layout(model: CompiledModel, potential: ca.Function, *, need_B: bool = True) -> _Layout:
    """Shapes of ``x = [q; nu]`` and of the potential's parameters, with clear errors."""
    if need_B and "B" not in model.functions:
        raise SingularInputMatrixError(
            f"{model.name}: no B = (S^T E)^-1 (S^T E is not square and invertible: the reduced "
            "system is underactuated, m < n - k), so the potential law (2.22) cannot be solved "
            "for tau; use the two time-scale design of Sec. 2.4 instead."
        )
    n, m = model.S.size1_in(0), model.S.size2_out(0)
    if model.nx != n + m:
        raise SwitchpotError(
            f"{model.name}: the state has {model.nx} entries but q has {n} and nu has {m}; the "
            "general law needs x = [q; nu] (no cyclic coordinates dropped from q)."
        )
    if potential.n_in() not in (1, 2) or potential.size1_in(0) != n or potential.size2_in(0) != 1:
        raise SwitchpotError(
            f"the potential must be a casadi.Function (q[{n}]) or (q[{n}], parameters) -> U_inf "
            f"for {model.name}; got inputs "
            f"{[potential.size_in(i) for i in range(potential.n_in())]}."
        )
    if potential.size_out(0) != (1, 1):
        raise SwitchpotError(f"the potential must return a scalar, got {potential.size_out(0)}.")
    n_theta = potential.numel_in(1) if potential.n_in() == 2 else 0
    return _Layout(n, m, n_theta)


def _call(f: ca.Function, q: ca.SX, theta: ca.SX) -> ca.SX:
    return f(q, theta) if f.n_in() == 2 else f(q)


def reduced_gradient(model: CompiledModel, potential: ca.Function) -> ca.Function:
    """``S(q)^T dU_inf/dq``, the part of the gradient the inputs can act on (2.23).

    Parameters
    ----------
    model : CompiledModel
        Uses ``S(q)``.
    potential : casadi.Function
        ``(q[n], theta_p) -> U_inf`` or ``(q[n]) -> U_inf``.

    Returns
    -------
    casadi.Function
        ``(q[n], theta_p) -> g[m]``.
    """
    lay = _layout(model, potential, need_B=False)
    q, theta = ca.SX.sym("q", lay.n), ca.SX.sym("theta_p", lay.n_theta)
    g = model.S(q).T @ ca.gradient(_call(potential, q, theta), q)
    return ca.Function("reduced_gradient", [q, theta], [g], ["q", "theta_p"], ["g"])


def bounded_potential_function(potential: ca.Function, lam: float = 1.0) -> ca.Function:
    """``U_Sigma = h_lam(U_inf)`` (2.30) as a function with the potential's inputs.

    Parameters
    ----------
    potential : casadi.Function
        ``(q, theta_p) -> U_inf`` or ``(q) -> U_inf``.
    lam : float, optional
        Switch constant.

    Returns
    -------
    casadi.Function
        Same inputs, output ``U_Sigma`` in ``[0, 1)``.
    """
    names = [potential.name_in(i) for i in range(potential.n_in())]
    args = [ca.SX.sym(name, potential.sparsity_in(i)) for i, name in enumerate(names)]
    return ca.Function(
        "U_Sigma", args, [analytical_switch(potential(*args), lam)], names, ["U_Sigma"]
    )


def potential_law(
    model: CompiledModel,
    potential: ca.Function,
    *,
    lam: float = 1.0,
    alpha_hat: float | ca.Function = 1.0,
    name: str = "potential_law",
) -> ca.Function:
    """The general potential-based law (2.22)/(2.35) as a compiled-loop-ready function.

    ``tau = -B(q) (Kp lam/(lam + U_inf)^2 S(q)^T dU_inf/dq + alpha_hat sqrt(Kp) nu)``.

    Parameters
    ----------
    model : CompiledModel
        Fully actuated reduced model (has ``B``), state ``x = [q (n); nu (m)]``.
    potential : casadi.Function
        ``U_inf`` as ``(q[n], theta_p) -> scalar`` (or ``(q[n]) -> scalar``), built from SX,
        ``>= 0`` inside the bubble, infinite on its boundary, ``C^1``.
    lam : float, optional
        Switch constant of ``U_Sigma = h_lam(U_inf)``.
    alpha_hat : float or casadi.Function, optional
        Damping schedule, constant or ``(q, theta_p) -> alpha_hat`` with
        ``0 < alpha_hat <= alpha_hat_m`` (the ``alpha_hat_m`` used in ``chi_m``).
    name : str, optional
        Name of the returned function.

    Returns
    -------
    casadi.Function
        ``(x[n+m], params[1+n_theta]) -> tau[m]`` [model's input units], with
        ``params = [Kp [J], theta_p...]``.
    """
    lay = _layout(model, potential)
    x, params = ca.SX.sym("x", lay.n + lay.m), ca.SX.sym("params", 1 + lay.n_theta)
    q, nu = x[: lay.n], x[lay.n :]
    Kp, theta = params[0], params[1:]
    U = _call(potential, q, theta)
    g = model.S(q).T @ ca.gradient(U, q)
    alpha = _call(alpha_hat, q, theta) if callable(alpha_hat) else alpha_hat
    Kd = alpha * ca.sqrt(Kp)
    tau = -model.B(q) @ (Kp * analytical_switch_slope(U, lam) * g + Kd * nu)
    return ca.Function(name, [x, params], [tau], ["x", "params"], ["tau"])


def lyapunov_function(
    model: CompiledModel, potential: ca.Function, *, lam: float = 1.0
) -> ca.Function:
    """``V = Kp U_Sigma(q) + U_KE(q, nu)`` (2.26), non-increasing under :func:`potential_law`.

    Parameters
    ----------
    model : CompiledModel
        Uses ``STMS(q)``.
    potential : casadi.Function
        As in :func:`potential_law`.
    lam : float, optional
        Switch constant.

    Returns
    -------
    casadi.Function
        ``(x, params) -> (V [J], U_Sigma, U_KE [J])``, same ``params`` as the law.
    """
    lay = _layout(model, potential, need_B=False)
    x, params = ca.SX.sym("x", lay.n + lay.m), ca.SX.sym("params", 1 + lay.n_theta)
    q, nu = x[: lay.n], x[lay.n :]
    U_sigma = analytical_switch(_call(potential, q, params[1:]), lam)
    U_KE = 0.5 * nu.T @ model.STMS(q) @ nu
    return ca.Function(
        "lyapunov", [x, params], [params[0] * U_sigma + U_KE, U_sigma, U_KE],
        ["x", "params"], ["V", "U_Sigma", "U_KE"],
    )


def kinematic_law(
    model: CompiledModel, potential: ca.Function, *, lam: float = 1.0
) -> ca.Function:
    """Kinematic law (3.26) ``nu = -diag(k) S(q)^T dU_Sigma/dq`` for a speed-commanded vehicle.

    ``V = U_Sigma`` then has ``Vdot = -nu^T diag(k)^{-1} nu <= 0``.

    Parameters
    ----------
    model : CompiledModel
        Uses ``S(q)``.
    potential : casadi.Function
        ``(q, theta_p) -> U_inf``.
    lam : float, optional
        Switch constant.

    Returns
    -------
    casadi.Function
        ``(q[n], params[m+n_theta]) -> nu[m]`` with ``params = [k_1..k_m, theta_p...]``
        (unicycle: ``[kv, kw, ...]``, set by
        :func:`switchpot.vehicles.unicycle.gains.kinematic_gains`).
    """
    lay = _layout(model, potential, need_B=False)
    q, params = ca.SX.sym("q", lay.n), ca.SX.sym("params", lay.m + lay.n_theta)
    U = _call(potential, q, params[lay.m :])
    g = model.S(q).T @ ca.gradient(U, q)
    nu = -params[: lay.m] * analytical_switch_slope(U, lam) * g
    return ca.Function("kinematic_law", [q, params], [nu], ["q", "params"], ["nu"])


def closed_loop_dynamics(model: CompiledModel, law: ca.Function) -> ca.Function:
    """``xdot = f(x, law(x, params))``: the model's dynamics closed by a law.

    Parameters
    ----------
    model : CompiledModel
        ``dynamics(x, u)``.
    law : casadi.Function
        ``(x, params) -> u``.

    Returns
    -------
    casadi.Function
        ``(x, params) -> xdot``.
    """
    x, params = ca.SX.sym("x", model.nx), ca.SX.sym("params", law.size1_in(1))
    return ca.Function(
        "closed_loop", [x, params], [model.dynamics(x, law(x, params))], ["x", "params"], ["xdot"]
    )


# -- the bubble frame (unicycle, Sec. 3.2) -----------------------------------------------------
@dataclasses.dataclass(frozen=True)
class BubbleFrame:
    """A bubble as seen by the unicycle controllers.

    Attributes
    ----------
    x, y : float
        Centre in the world [m].
    angle : float
        Angle of the bubble's X axis in the world [rad] (Alg. 3.5.1 points it at the target).
    R : float
        Free radius for the robot's centre, ``Ro - Ri`` [m] (> 0).
    """

    x: float
    y: float
    angle: float
    R: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.R) and self.R > 0):
            raise SwitchpotError(
                f"BubbleFrame.R = {shown(self.R)} must be finite and > 0 (Ro - Ri)."
            )
        if not (math.isfinite(self.x) and math.isfinite(self.y) and math.isfinite(self.angle)):
            raise SwitchpotError("BubbleFrame centre and angle must be finite.")

    def vector(self) -> np.ndarray:
        """``[x, y, angle, R]``, the potential parameters of the unicycle controllers."""
        return np.array([self.x, self.y, self.angle, self.R], dtype=float)


def _world_to_bubble_sx(q: ca.SX, frame: ca.SX) -> ca.SX:
    dx, dy = q[0] - frame[0], q[1] - frame[1]
    c, s = ca.cos(frame[2]), ca.sin(frame[2])
    # rotate by -angle into the bubble frame; the heading difference is wrapped explicitly so
    # that potential B (4 pi-periodic in theta) sees theta in (-pi, pi]
    return ca.vertcat(c * dx + s * dy, -s * dx + c * dy, wrap_angle(q[2] - frame[2]))


@functools.cache
def _frame_functions() -> tuple[ca.Function, ca.Function, ca.Function]:
    q, f, p = ca.SX.sym("q", 3), ca.SX.sym("frame", 3), ca.SX.sym("p", 3)
    c = _world_to_bubble_sx(q, f)
    to_c = ca.Function("world_to_bubble", [q, f], [c])
    # atan2(0, 0) = 0 in CasADi: phi is arbitrary at the centre and only reported there
    to_p = ca.Function(
        "world_to_bubble_polar", [q, f], [ca.vertcat(safe_norm(c[0], c[1]), ca.atan2(c[1], c[0]),
                                                     c[2])]
    )
    ang = p[1] + f[2]
    back = ca.Function(
        "bubble_to_world",
        [p, f],
        [ca.vertcat(f[0] + p[0] * ca.cos(ang), f[1] + p[0] * ca.sin(ang), wrap_angle(p[2] + f[2]))],
    )
    return to_c, to_p, back


def _frame_vector(frame: BubbleFrame | ArrayLike | ca.SX) -> ca.SX | np.ndarray:
    if isinstance(frame, BubbleFrame):
        return frame.vector()[:3]
    if isinstance(frame, (ca.SX, ca.MX)):
        return frame[:3]
    return np.asarray(frame, dtype=float).ravel()[:3]


def _apply(
    f: ca.Function, a: ArrayLike | ca.SX, frame: BubbleFrame | ArrayLike | ca.SX
) -> np.ndarray | ca.SX:
    """Evaluate a frame map symbolically (SX/MX in, SX/MX out) or numerically (numpy out)."""
    fv = _frame_vector(frame)
    if isinstance(a, (ca.SX, ca.MX)) or isinstance(fv, (ca.SX, ca.MX)):
        return f(a[:3] if isinstance(a, (ca.SX, ca.MX)) else np.asarray(a, float).ravel()[:3], fv)
    return np.asarray(f(np.asarray(a, dtype=float).ravel()[:3], fv)).ravel()


def world_to_bubble(
    q: ArrayLike | ca.SX, frame: BubbleFrame | ArrayLike | ca.SX
) -> np.ndarray | ca.SX:
    """World configuration ``q = [xc, yc, theta]`` to Cartesian bubble coordinates ``c``.

    Parameters
    ----------
    q : array_like or casadi.SX
        ``[xc [m], yc [m], theta [rad]]`` (extra entries are ignored).
    frame : BubbleFrame or array_like or casadi.SX
        ``[x0, y0, angle, ...]`` of the bubble.

    Returns
    -------
    numpy.ndarray or casadi.SX
        ``[X, Y, theta_b]``, shape ``(3,)``, ``theta_b = wrap(theta - angle)`` in ``(-pi, pi]``.
    """
    return _apply(_frame_functions()[0], q, frame)


def world_to_bubble_polar(
    q: ArrayLike | ca.SX, frame: BubbleFrame | ArrayLike | ca.SX
) -> np.ndarray | ca.SX:
    """World configuration ``q`` to polar bubble coordinates ``p = [rho, phi, theta]`` (Fig. 3.1).

    Parameters
    ----------
    q : array_like or casadi.SX
        ``[xc [m], yc [m], theta [rad]]``.
    frame : BubbleFrame or array_like or casadi.SX
        ``[x0, y0, angle, ...]``.

    Returns
    -------
    numpy.ndarray or casadi.SX
        ``[rho [m], phi [rad], theta [rad]]``, shape ``(3,)``; ``phi, theta`` in ``(-pi, pi]``,
        ``phi = 0`` at the centre.
    """
    return _apply(_frame_functions()[1], q, frame)


def bubble_to_world(
    p: ArrayLike | ca.SX, frame: BubbleFrame | ArrayLike | ca.SX
) -> np.ndarray | ca.SX:
    """Polar bubble coordinates back to the world (``SwitchTo`` in Alg. 3.5.1).

    Parameters
    ----------
    p : array_like or casadi.SX
        ``[rho, phi, theta]`` in the bubble.
    frame : BubbleFrame or array_like or casadi.SX
        ``[x0, y0, angle, ...]``.

    Returns
    -------
    numpy.ndarray or casadi.SX
        ``[xc, yc, theta]`` with ``theta`` wrapped to ``(-pi, pi]``, shape ``(3,)``.
    """
    return _apply(_frame_functions()[2], p, frame)
