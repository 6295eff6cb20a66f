"""Input feedback, partial feedback linearisation and steady-state acceleration of the inverted
wheeled pendulum (dissertation Secs. 4.3-4.6.1, SPEC section 5), as sympy facts.

Everything is written in the symbols of :mod:`switchpot.models.wheeled_pendulum` (state ``x1..x7 =
xo, yo, theta, alpha, alphadot, v, thetadot``) plus the new inputs defined here. The chain of
inputs is

``tau = [tau_r, tau_l]`` --(4.23)--> ``(v1, v2)`` --(4.32)-(4.33)--> ``(w1, w2) = (thetaddot,
alphaddot)``:

* (4.23) ``v1 = (tau_r + tau_l) / D_alpha``, ``v2 = (tau_r - tau_l) R b / G_alpha``, after which
  ``alphaddot = f2[1] + g1[5] v1``, ``vdot = f2[2] + g1[6] v1``, ``thetaddot = f2[3] + v2``;
* (4.32)-(4.33) ``w1 = f2[3] + v2``, ``w2 = f2[1] + g1[5] v1``;
* (4.41) ``z = T(x) = [x3, x7, x4, x5, x1, x2, -x5 g1[6] + x6 g1[5]]``, in which the system reads
  ``z1' = z2, z2' = w1, z3' = z4, z4' = w2`` (4.42)-(4.43) plus the internal dynamics (4.44),
  free of ``w``.

``f2 = (f2[1], f2[2], f2[3])`` is the drift of ``(alphaddot, vdot, thetaddot)``, taken from the
model's reduced dynamics (App. A writes it out; the reduction is the source of truth here).

The steady-state acceleration (4.48), (4.60) ``f_ss(alpha_r, thetadot)`` is ``vdot`` at
``alphadot = 0`` and ``alphaddot = w2 = 0``. It has a short closed form: the pitch and forward
rows of (4.11), combined with ``ell = (1, R, 0)`` (``ell^T S^T E = 0``: the motor torques act
on the body with the opposite sign to the wheels), give the input-free relation
``ell^T (S^T M S nudot + bias) = 0``, so with ``alphaddot = 0``

``f_ss = -(bias_alpha + R bias_v) / ((S^T M S)_{alpha v} + R (S^T M S)_{v v})``

``= (Mb R cz g sin a + R ((Ixx - Izz + Mb cz^2) cos a + Mb cz R) sin a thetadot^2)
/ (Mb R^2 + 2 Mw R^2 + 2 Iwa + Mb cz R cos a)``; the tests check it against (4.48) computed
from ``f2``. Its slope at ``alpha_r = 0`` (``thetadot = 0``) is (4.55).

:func:`build` wraps the model so that :func:`switchpot.codegen.compile` caches these maps with the
dynamics (names in :data:`FEEDBACK_FUNCTIONS`).
"""

from __future__ import annotations

import dataclasses
import functools

import sympy as sp

from switchpot.errors import ModelDefinitionError
from switchpot.models.core import Matrix, NonholonomicModel
from switchpot.models.wheeled_pendulum import (
    INPUTS,
    PARAMETER_SYMBOLS,
    STATE,
    WHEELED_PENDULUM_TABLE_4_1,
    D_alpha,
    G_alpha,
    Iwa,
    Mb,
    Mw,
    R,
    WheeledPendulumParameters,
    alpha,
    alphadot,
    b,
    cz,
    g,
    g1_5,
    g1_6,
    tau_l,
    tau_r,
    thetadot,
    v,
)
from switchpot.models.wheeled_pendulum import build as build_wheeled_pendulum
from switchpot.models.wheeled_pendulum import theta as theta_sym

#: Bump when any expression below changes (part of the compiled-cache key).
FEEDBACK_VERSION = "1"

#: ``(4.32)-(4.33)`` commands: ``w1 = thetaddot`` [rad/s^2], ``w2 = alphaddot`` [rad/s^2].
w1, w2 = sp.symbols("w1 w2", real=True)
W = (w1, w2)
#: ``(4.23)`` inputs ``v1`` [1/(kg m^2) N m ...], ``v2`` [rad/s^2]; named ``v1, v2`` as in the text.
v1, v2 = sp.symbols("v1 v2", real=True)
V12 = (v1, v2)
#: Coordinates ``z = T(x)`` of (4.41).
Z = sp.symbols("z1:8", real=True)

#: Names of the functions :func:`build` adds to the compiled model, with their arguments.
FEEDBACK_FUNCTIONS = {
    "f2": "(x[7]) -> f2[3]: drift of (alphaddot, vdot, thetaddot)",
    "g1_5": "(x[7]) -> g1[5] (4.26)",
    "g1_6": "(x[7]) -> g1[6] (4.27)",
    "tau_from_v12": "(x[7], v12[2]) -> tau[2]: inverse of (4.23)",
    "v12_from_tau": "(x[7], tau[2]) -> v12[2]: (4.23)",
    "tau_from_w": "(x[7], w[2]) -> tau[2]: inverse of (4.23) and (4.32)-(4.33)",
    "w_from_tau": "(x[7], tau[2]) -> w[2] = (thetaddot, alphaddot)",
    "T": "(x[7]) -> z[7] (4.41)",
    "T_inv": "(z[7]) -> x[7]",
    "z_dynamics": "(z[7], w[2]) -> zdot[7] (4.42)-(4.44)",
    "vdot_w": "(x[7], w[2]) -> vdot (4.47)",
    "f_ss": "(alpha[1], thetadot[1]) -> f_ss (4.60); f_ss(a, 0) is (4.48)",
}


def _values(parameters: WheeledPendulumParameters | None) -> dict[sp.Symbol, float]:
    if parameters is None:
        return {}
    return dict(zip(PARAMETER_SYMBOLS, parameters.as_dict().values(), strict=True))


def _numeric(expr: sp.MatrixBase | sp.Expr, parameters: WheeledPendulumParameters | None):
    values = _values(parameters)
    return expr.subs(values) if values else expr


# ------------------------------------------------------------------------------------------------
# (4.23): tau <-> (v1, v2), and the input fields after it
# ------------------------------------------------------------------------------------------------


def input_feedback(parameters: WheeledPendulumParameters | None = None) -> Matrix:
    """``beta(x)`` with ``tau = beta (v1, v2)``, the inverse of (4.23), shape ``(2, 2)``.

    ``tau_r = (D_alpha v1 + G_alpha v2 / (R b)) / 2``, ``tau_l = (D_alpha v1 - G_alpha v2 /
    (R b)) / 2``.

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; default symbolic.

    Returns
    -------
    sympy.ImmutableMatrix
        A function of ``alpha``.
    """
    D, G = D_alpha(parameters), G_alpha(parameters)
    rb = _numeric(R * b, parameters)
    return Matrix([[D / 2, G / (2 * rb)], [D / 2, -G / (2 * rb)]])


def tau_from_v12(parameters: WheeledPendulumParameters | None = None) -> Matrix:
    """``tau = beta(x) (v1, v2)`` [N m], the inverse of (4.23).

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; default symbolic.

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(2, 1)``, in :data:`V12` and ``alpha``.
    """
    return Matrix(input_feedback(parameters) * Matrix(V12))


def v12_from_tau(parameters: WheeledPendulumParameters | None = None) -> Matrix:
    """(4.23): ``v1 = (tau_r + tau_l)/D_alpha`` [1/(kg m^3) N m], ``v2 = (tau_r - tau_l) R b /
    G_alpha`` [rad/s^2].

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; default symbolic.

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(2, 1)``, in ``tau_r``, ``tau_l`` and ``alpha``.
    """
    rb = _numeric(R * b, parameters)
    return Matrix(
        [(tau_r + tau_l) / D_alpha(parameters), (tau_r - tau_l) * rb / G_alpha(parameters)]
    )


def input_fields(parameters: WheeledPendulumParameters | None = None) -> tuple[Matrix, Matrix]:
    """(4.24)-(4.25): the input vector fields after (4.23).

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; default symbolic.

    Returns
    -------
    (sympy.ImmutableMatrix, sympy.ImmutableMatrix)
        ``g1 = (0, 0, 0, 0, g1[5], g1[6], 0)``, ``g2 = e7``, each shape ``(7, 1)``.
    """
    g1 = Matrix([0, 0, 0, 0, g1_5(parameters), g1_6(parameters), 0])
    g2 = Matrix([0, 0, 0, 0, 0, 0, 1])
    return g1, g2


# ------------------------------------------------------------------------------------------------
# f2, (4.32)-(4.33) and (4.47)
# ------------------------------------------------------------------------------------------------


def f2(model: NonholonomicModel) -> Matrix:
    """Drift of ``(alphaddot, vdot, thetaddot)`` (App. A's ``f2[1..3]``), shape ``(3, 1)``.

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum from :func:`switchpot.models.wheeled_pendulum.build` (symbolic parameters).

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(3, 1)`` [rad/s^2, m/s^2, rad/s^2], in the state symbols.
    """
    return Matrix(model.drift[4:7, 0])


def tau_from_w(model: NonholonomicModel) -> Matrix:
    """Motor torques realising ``(w1, w2) = (thetaddot, alphaddot)``, shape ``(2, 1)`` [N m].

    ``v2 = w1 - f2[3]``, ``v1 = (w2 - f2[1]) / g1[5]`` (the inverse of (4.32)-(4.33)), then
    ``tau = beta (v1, v2)`` (the inverse of (4.23)).

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(2, 1)``, in the state and :data:`W`.
    """
    F = f2(model)
    nu1 = (w2 - F[0]) / g1_5()
    nu2 = w1 - F[2]
    return Matrix(input_feedback() * Matrix([nu1, nu2]))


def w_from_tau(model: NonholonomicModel) -> Matrix:
    """``(w1, w2) = (thetaddot, alphaddot)`` [rad/s^2] produced by the torques ``tau``.

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(2, 1)``, in the state, ``tau_r`` and ``tau_l``.
    """
    F = f2(model)
    nu = v12_from_tau()
    return Matrix([F[2] + nu[1], F[0] + g1_5() * nu[0]])


def vdot_under_w(model: NonholonomicModel) -> sp.Expr:
    """(4.47): ``vdot = (g1[5] f2[2] - f2[1] g1[6] + g1[6] w2) / g1[5]`` [m/s^2].

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.Expr
        In the state and ``w2``.
    """
    F = f2(model)
    return (g1_5() * F[1] - F[0] * g1_6() + g1_6() * w2) / g1_5()


def closed_form_drift_under_w(model: NonholonomicModel) -> Matrix:
    """``xdot`` under the feedback (4.23), (4.32)-(4.33): ``f_bar(x) + G_m(x) w`` of
    (4.34)-(4.35).

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(7, 1)``, in the state and :data:`W`.
    """
    F = f2(model)
    ratio = g1_6() / g1_5()
    return Matrix(
        [
            v * sp.cos(theta_sym),
            v * sp.sin(theta_sym),
            thetadot,
            alphadot,
            w2,
            F[1] - ratio * F[0] + ratio * w2,
            w1,
        ]
    )


def input_fields_under_w() -> tuple[Matrix, Matrix]:
    """(4.34): the input fields after (4.32)-(4.33).

    Returns
    -------
    (sympy.ImmutableMatrix, sympy.ImmutableMatrix)
        ``g_bar1 = e7`` (for ``w1``), ``g_bar2 = (0, 0, 0, 0, 1, g1[6]/g1[5], 0)`` (for
        ``w2``), each shape ``(7, 1)``.
    """
    return (
        Matrix([0, 0, 0, 0, 0, 0, 1]),
        Matrix([0, 0, 0, 0, 1, g1_6() / g1_5(), 0]),
    )


# ------------------------------------------------------------------------------------------------
# (4.41)-(4.44)
# ------------------------------------------------------------------------------------------------


def T_of_x() -> Matrix:
    """(4.41): ``z = T(x) = [x3, x7, x4, x5, x1, x2, -x5 g1[6] + x6 g1[5]]``.

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(7, 1)``, in the state symbols and the parameters.
    """
    x1, x2, x3, x4, x5, x6, x7 = STATE
    return Matrix([x3, x7, x4, x5, x1, x2, -x5 * g1_6() + x6 * g1_5()])


def x_of_z() -> Matrix:
    """Inverse of (4.41): ``x = [z5, z6, z1, z3, z4, (z7 + g1[6] z4)/g1[5], z2]`` (4.45);
    ``g1[5] > 0`` for ``|alpha| < pi/2``, so ``T`` is a diffeomorphism there.

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(7, 1)``, in :data:`Z` and the parameters.
    """
    z1, z2, z3, z4, z5, z6, z7 = Z
    on_z = {alpha: z3}
    g5, g6 = g1_5().subs(on_z), g1_6().subs(on_z)
    return Matrix([z5, z6, z1, z3, z4, (z7 + g6 * z4) / g5, z2])


def _x_to_z_substitution() -> dict[sp.Symbol, sp.Expr]:
    return dict(zip(STATE, x_of_z(), strict=True))


def z_dynamics(model: NonholonomicModel) -> Matrix:
    """``zdot = (dT/dx) xdot`` with ``xdot`` the model's own dynamics (2.9) driven by
    ``tau = tau_from_w(x, w)``; equal to (4.42)-(4.44) (checked by the tests).

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(7, 1)``, in :data:`Z` and :data:`W`.
    """
    x = Matrix(list(STATE))
    on_w = dict(zip(INPUTS, tau_from_w(model), strict=True))
    xdot = Matrix(model.rhs.subs(on_w))
    zdot = T_of_x().jacobian(x) * xdot
    return Matrix(zdot.subs(_x_to_z_substitution()))


def internal_dynamics(model: NonholonomicModel) -> Matrix:
    """(4.44) as printed: ``(z5', z6', z7')`` in ``z`` (no input), shape ``(3, 1)``.

    ``z5' = cos(z1) (z7 + g1[6] z4)/g1[5]``, ``z6' = sin(z1) (z7 + g1[6] z4)/g1[5]``,
    ``z7' = z4 (-z4 dg1[6]/dz3 + dg1[5]/dz3 (z7 + g1[6] z4)/g1[5]) + g1[5] f2[2] - g1[6] f2[1]``.

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.ImmutableMatrix
        Shape ``(3, 1)``, in :data:`Z` only.
    """
    z1, z2, z3, z4, z5, z6, z7 = Z
    on_z = _x_to_z_substitution()
    g5, g6 = g1_5().subs(alpha, z3), g1_6().subs(alpha, z3)
    F = f2(model).subs(on_z)
    speed = (z7 + g6 * z4) / g5
    return Matrix(
        [
            sp.cos(z1) * speed,
            sp.sin(z1) * speed,
            z4 * (-z4 * sp.diff(g6, z3) + sp.diff(g5, z3) * speed) + g5 * F[1] - g6 * F[0],
        ]
    )


# ------------------------------------------------------------------------------------------------
# Steady-state acceleration (4.48), (4.60), (4.55)
# ------------------------------------------------------------------------------------------------


def _annihilator(model: NonholonomicModel) -> Matrix:
    """``ell`` with ``ell^T S^T E = 0``, scaled so its pitch entry is 1: ``(1, R, 0)``."""
    basis = Matrix(model.STE.T).nullspace()
    if len(basis) != 1:
        raise ModelDefinitionError(
            f"expected one input-free combination of the reduced equations, got {len(basis)}."
        )
    ell = Matrix(basis[0] / basis[0][0]).applyfunc(sp.simplify)
    return ell


def steady_state_acceleration(model: NonholonomicModel | None = None) -> sp.Expr:
    """``f_ss(alpha, thetadot)`` of (4.60) [m/s^2] (``thetadot = 0``: (4.48)), in ``alpha`` and
    ``thetadot`` with symbolic parameters.

    ``vdot`` at ``alphadot = 0`` and ``alphaddot = 0``, from the input-free combination
    ``ell^T (S^T M S nudot + bias) = 0`` of the reduced equations (see the module docstring).

    Parameters
    ----------
    model : NonholonomicModel, optional
        Default: the pendulum with Table 4.1 (only its symbolic matrices are used).

    Returns
    -------
    sympy.Expr
        Odd in ``alpha``; identically zero at ``thetadot = 0`` when ``cz = 0``.
    """
    model = model or build_wheeled_pendulum(WHEELED_PENDULUM_TABLE_4_1)
    ell = _annihilator(model)
    M = model.STMS
    if sp.simplify((ell.T * M[:, 2])[0, 0]) != 0:
        raise ModelDefinitionError("the yaw row is coupled to pitch and forward motion.")
    at_rest = {alphadot: 0}
    num = -(ell.T * model.bias)[0, 0].subs(at_rest)
    den = (ell.T * M[:, 1])[0, 0]
    expr = sp.together(num * R / sp.expand(den * R))
    return sp.simplify(expr)


def steady_state_acceleration_from_f2(model: NonholonomicModel) -> sp.Expr:
    """(4.48)/(4.60) as printed: ``(g1[5] f2[2] - f2[1] g1[6]) / g1[5]`` at ``alphadot = 0``
    (for the cross-check of :func:`steady_state_acceleration`), unsimplified.

    Parameters
    ----------
    model : NonholonomicModel
        The pendulum (symbolic parameters).

    Returns
    -------
    sympy.Expr
        [m/s^2], in the state symbols (``alphadot`` set to 0).
    """
    F = f2(model).subs(alphadot, 0)
    return (g1_5() * F[1] - F[0] * g1_6()) / g1_5()


def fss_slope_at_zero() -> sp.Expr:
    """(4.55): ``lim f_ss/alpha_r = Mb R cz g / (Mb R^2 + 2 Mw R^2 + cz R Mb + 2 Iwa)``
    [m/s^2/rad] at ``thetadot = 0``.

    Returns
    -------
    sympy.Expr
        In the parameter symbols.
    """
    return Mb * R * cz * g / (Mb * R**2 + 2 * Mw * R**2 + cz * R * Mb + 2 * Iwa)


# ------------------------------------------------------------------------------------------------
# A model whose compiled form carries these maps
# ------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class WheeledPendulumFeedbackModel(NonholonomicModel):
    """The wheeled pendulum plus the feedback maps of this module as extra compiled functions
    (:data:`FEEDBACK_FUNCTIONS`). Same state, inputs, parameters and dynamics as the base."""

    def _definition(self) -> tuple:
        return (*super()._definition(), "wheeled_pendulum_feedback", FEEDBACK_VERSION)

    def functions(self) -> dict[str, tuple[tuple[tuple[str, Matrix], ...], Matrix]]:
        out = dict(super().functions())
        x = (("x", Matrix(list(STATE))),)
        xw = (*x, ("w", Matrix(list(W))))
        xt = (*x, ("tau", Matrix([tau_r, tau_l])))
        out.update(
            {
                "f2": (x, f2(self)),
                "g1_5": (x, Matrix([g1_5()])),
                "g1_6": (x, Matrix([g1_6()])),
                "tau_from_v12": ((*x, ("v12", Matrix(list(V12)))), tau_from_v12()),
                "v12_from_tau": (xt, v12_from_tau()),
                "tau_from_w": (xw, tau_from_w(self)),
                "w_from_tau": (xt, w_from_tau(self)),
                "T": (x, T_of_x()),
                "T_inv": ((("z", Matrix(list(Z))),), x_of_z()),
                "z_dynamics": ((("z", Matrix(list(Z))), ("w", Matrix(list(W)))), z_dynamics(self)),
                "vdot_w": (xw, Matrix([vdot_under_w(self)])),
                "f_ss": (
                    (("alpha", Matrix([alpha])), ("thetadot", Matrix([thetadot]))),
                    Matrix([steady_state_acceleration(self)]),
                ),
            }
        )
        return out


@functools.cache
def build(
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
) -> WheeledPendulumFeedbackModel:
    """The pendulum of :func:`switchpot.models.wheeled_pendulum.build` carrying the feedback maps.

    Parameters
    ----------
    parameters : WheeledPendulumParameters
        Physical constants; default Table 4.1 with ``cz = R``.

    Returns
    -------
    WheeledPendulumFeedbackModel
        Named ``"wheeled_pendulum_feedback"``; ``switchpot.codegen.compile`` of it has the
        functions of
        :data:`FEEDBACK_FUNCTIONS` next to ``dynamics``.
    """
    base = build_wheeled_pendulum(parameters)
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    fields["name"] = "wheeled_pendulum_feedback"
    fields["description"] = base.description + " + feedback maps (4.23), (4.32)-(4.47), f_ss"
    return WheeledPendulumFeedbackModel(**fields)


__all__ = [
    "FEEDBACK_FUNCTIONS",
    "V12",
    "W",
    "WheeledPendulumFeedbackModel",
    "Z",
    "build",
    "closed_form_drift_under_w",
    "f2",
    "fss_slope_at_zero",
    "input_feedback",
    "input_fields",
    "input_fields_under_w",
    "internal_dynamics",
    "steady_state_acceleration",
    "steady_state_acceleration_from_f2",
    "T_of_x",
    "tau_from_v12",
    "tau_from_w",
    "v12_from_tau",
    "vdot_under_w",
    "w_from_tau",
    "x_of_z",
]
