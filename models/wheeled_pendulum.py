"""Inverted wheeled pendulum (dissertation Sec. 4.2, App. A, SPEC section 5).

``q = [xo, yo, theta, alpha, phi_r, phi_l]``: position of the axle midpoint ``O``, heading,
body pitch about the body ``y`` axis, and the wheel angles (about the same ``y`` axis, measured
in the vehicle frame, so the motor shaft angle is ``phi - alpha``). Reduced speeds
``nu = [alphadot, v, thetadot]``; the wheel angles are cyclic and dropped, giving the state
``x = [xo, yo, theta, alpha, alphadot, v, thetadot]`` (``x1..x7``) and the input
``u = [tau_r, tau_l]`` (motor torques, motors mounted on the body).

Sign conventions (the ones under which App. A's ``g1[5]``, ``g1[6]``, ``D_alpha`` come out):
the body frame is ``Rz(theta) Ry(alpha)``, so ``alpha > 0`` tilts ``z_b`` towards the heading
``x_v`` (for ``cz > 0`` the body leans forward); a positive wheel rate about ``y`` rolls the
vehicle forward (``R phi' = v +- b thetadot``, the right wheel at ``-b y_v``); a motor torque
``tau`` turns its wheel by ``+tau`` and the body by ``-tau`` about ``y`` (rows 4-6 of ``E``).
``D_alpha = -R^2 det(reduced pitch/forward inertia) < 0``, so ``g1[5]/D_alpha < 0``: a forward
wheel torque pitches the body backwards, and ``g1[6]/D_alpha > 0``: it drives the vehicle forward.

Kinetic energy. The body's is derived, not copied: angular velocity from
``(Rz Ry)^T d/dt (Rz Ry)`` and the centre-of-mass velocity from the Jacobian of its position
``O + Rz Ry (0, 0, cz)``. The wheels' terms are (4.3), which write the wheel-centre translation as
``1/2 Mw R^2 phi'^2``; the true ``1/2 Mw |v_wheel centre|^2`` differs from it only by terms that
vanish on the constraint together with their contribution to the reduced equations (the tests
compare with an independent ``sympy.physics.mechanics`` derivation with true wheel kinematics).

The App. A quantities a controller needs (``g1[5]``, ``g1[6]``, ``D_alpha``, ``G_alpha``) are
functions below, written in the module-level symbols the model uses, so
``expr.subs(model.parameter_values)`` works.
"""

from __future__ import annotations

import dataclasses

import sympy as sp

from switchpot.fields import field
from switchpot.models.core import NonholonomicModel, reduce_lagrangian
from switchpot.models.parameters import PhysicalParameters

# -- symbols (module-level so callers can substitute into the model's expressions) ---------------
#: Configuration ``q``.
xo, yo, theta, alpha, phi_r, phi_l = sp.symbols("xo yo theta alpha phi_r phi_l", real=True)
#: ``qdot`` as used in the Lagrangian.
xo_dot, yo_dot, theta_dot, alpha_dot, phi_r_dot, phi_l_dot = sp.symbols(
    "xo_dot yo_dot theta_dot alpha_dot phi_r_dot phi_l_dot", real=True
)
#: Reduced speeds ``nu``.
alphadot, v, thetadot = sp.symbols("alphadot v thetadot", real=True)
#: Motor torques [N m].
tau_r, tau_l = sp.symbols("tau_r tau_l", real=True)
#: Physical parameters; ``cz`` may be zero or negative (Fig. 4.2), the rest are positive.
Mb, Mw, R, b, Ixx, Iyy, Izz, Iwa, Iwd, g = sp.symbols(
    "Mb Mw R b Ixx Iyy Izz Iwa Iwd g", positive=True
)
cz = sp.Symbol("cz", real=True)

COORDINATES = (xo, yo, theta, alpha, phi_r, phi_l)
VELOCITIES = (xo_dot, yo_dot, theta_dot, alpha_dot, phi_r_dot, phi_l_dot)
SPEEDS = (alphadot, v, thetadot)
INPUTS = (tau_r, tau_l)
#: Same order as the fields of :class:`WheeledPendulumParameters`.
PARAMETER_SYMBOLS = (Mb, Mw, R, cz, b, Ixx, Iyy, Izz, Iwa, Iwd, g)
#: ``x = [xo, yo, theta, alpha, alphadot, v, thetadot]``.
STATE = (xo, yo, theta, alpha, alphadot, v, thetadot)


@dataclasses.dataclass(frozen=True)
class WheeledPendulumParameters(PhysicalParameters):
    """Physical constants of the inverted wheeled pendulum (SI); each field's unit and meaning
    are declared with it."""

    Mb: float = field(
        35.0, gt=0, unit="kg", doc="Mass of the pendulum body (everything but the wheels)."
    )
    Mw: float = field(5.0, gt=0, unit="kg", doc="Mass of each wheel.")
    R: float = field(0.25, gt=0, unit="m", doc="Wheel radius, also the axle height.")
    cz: float = field(
        0.25,
        unit="m",
        doc="Height of the body's centre of mass above the axle, along the body ``z`` axis; "
        "may be zero or negative (below the axle), Fig. 4.2 uses ``-0.75 R`` to ``10 R``.",
    )
    b: float = field(
        0.20,
        gt=0,
        unit="m",
        doc="Half track, distance from the axle midpoint ``O`` to each wheel centre.",
    )
    Ixx: float = field(
        2.1073,
        gt=0,
        unit="kg m^2",
        doc="Body roll inertia about its centre of mass, body ``x`` axis.",
    )
    Iyy: float = field(
        1.8229,
        gt=0,
        unit="kg m^2",
        doc="Body pitch inertia about its centre of mass, body ``y`` axis.",
    )
    Izz: float = field(
        0.6490,
        gt=0,
        unit="kg m^2",
        doc="Body yaw inertia about its centre of mass, body ``z`` axis.",
    )
    Iwa: float = field(0.1563, gt=0, unit="kg m^2", doc="Inertia of each wheel about its axle.")
    Iwd: float = field(0.0781, gt=0, unit="kg m^2", doc="Inertia of each wheel about a diameter.")
    g: float = field(9.81, gt=0, unit="m/s^2", doc="Gravitational acceleration.")


#: Table 4.1 of the dissertation with ``cz = R = 0.25 m`` (the table's other case is
#: ``cz = 3R``: ``WHEELED_PENDULUM_TABLE_4_1.replace(cz=0.75)``) and ``g = 9.81 m/s^2``.
WHEELED_PENDULUM_TABLE_4_1 = WheeledPendulumParameters()


def _rotation() -> sp.Matrix:
    """Body orientation ``Rz(theta) Ry(alpha)``, shape ``(3, 3)``."""
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    Rz = sp.Matrix([[ct, -st, 0], [st, ct, 0], [0, 0, 1]])
    Ry = sp.Matrix([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]])
    return Rz * Ry


def _time_derivative(expr: sp.MatrixBase) -> sp.Matrix:
    return sp.Matrix(
        sum(
            (expr.diff(qi) * qdi for qi, qdi in zip(COORDINATES, VELOCITIES, strict=True)),
            sp.zeros(*expr.shape),
        )
    )


def body_angular_velocity() -> sp.Matrix:
    """Body angular velocity in body coordinates, ``vee(Rot^T Rotdot)``, shape ``(3, 1)`` [rad/s].

    Equals ``(-thetadot sin(alpha), alphadot, thetadot cos(alpha))`` in the ``qdot`` symbols.
    """
    rot = _rotation()
    # sin^2 -> 1 - cos^2 then expand: exact here and ~100x cheaper than trigsimp
    pythagoras = {
        sp.sin(theta) ** 2: 1 - sp.cos(theta) ** 2,
        sp.sin(alpha) ** 2: 1 - sp.cos(alpha) ** 2,
    }
    omega_hat = (rot.T * _time_derivative(rot)).applyfunc(
        lambda e: sp.expand(sp.expand(e).subs(pythagoras))
    )
    return sp.Matrix([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])


def centre_of_mass() -> sp.Matrix:
    """Inertial position of the body's centre of mass, ``O + Rot (0, 0, cz)``, shape ``(3, 1)``
    [m], with ``O = (xo, yo, R)`` the axle midpoint."""
    return sp.Matrix([xo, yo, R]) + _rotation() * sp.Matrix([0, 0, cz])


def lagrangian() -> sp.Expr:
    """``L = T - U`` of SPEC section 5 in the ``qdot`` symbols (``xo_dot`` ...) [J]."""
    omega = body_angular_velocity()
    v_G = _time_derivative(centre_of_mass())
    body = sp.Rational(1, 2) * (
        Mb * (v_G.T * v_G)[0, 0] + (omega.T * sp.diag(Ixx, Iyy, Izz) * omega)[0, 0]
    )
    spins = phi_r_dot**2 + phi_l_dot**2
    wheels = sp.Rational(1, 2) * (Iwa + Mw * R**2) * spins + Iwd * theta_dot**2  # (4.3)
    potential = Mb * g * centre_of_mass()[2]  # (4.2): Mb g (R + cz cos alpha)
    # no trigsimp here: it costs seconds, and the reduction tidies M entry by entry anyway
    return sp.expand(body) + wheels - potential


def input_map() -> sp.Matrix:
    """``E`` of (4.6), rows ``(xo, yo, theta, alpha, phi_r, phi_l)``, shape ``(6, 2)``.

    Each motor torques its wheel (``+1``) and reacts on the body (``-1`` in the pitch row).
    """
    return sp.Matrix([[0, 0], [0, 0], [0, 0], [-1, -1], [1, 0], [0, 1]])


def constraints() -> sp.Matrix:
    """``A(q)`` of (4.7): no lateral slip, and each wheel rolls, shape ``(3, 6)``."""
    c, s = sp.cos(theta), sp.sin(theta)
    return sp.Matrix(
        [
            [-s, c, 0, 0, 0, 0],
            [c, s, b, 0, -R, 0],
            [c, s, -b, 0, 0, -R],
        ]
    )


def null_space() -> sp.Matrix:
    """``S(q)`` of (4.8), columns for ``nu = [alphadot, v, thetadot]``, shape ``(6, 3)``."""
    c, s = sp.cos(theta), sp.sin(theta)
    return sp.Matrix(
        [
            [0, c, 0],
            [0, s, 0],
            [0, 0, 1],
            [1, 0, 0],
            [0, 1 / R, b / R],
            [0, 1 / R, -b / R],
        ]
    )


def _numeric(expr: sp.Expr, parameters: WheeledPendulumParameters | None) -> sp.Expr:
    if parameters is None:
        return expr
    values = dict(zip(PARAMETER_SYMBOLS, parameters.as_dict().values(), strict=True))
    return expr.subs(values)


def g1_5(parameters: WheeledPendulumParameters | None = None) -> sp.Expr:
    """App. A / (4.26): ``g1[5] = Mb R^2 + 2 Mw R^2 + 2 Iwa + Mb cos(alpha) cz R`` [kg m^2].

    The coefficient of ``tau_r`` (and of ``tau_l``) in ``alphaddot`` is ``g1[5] / D_alpha``.

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; by default the result is in :data:`PARAMETER_SYMBOLS`.

    Returns
    -------
    sympy.Expr
        A function of :data:`alpha` (and of the parameter symbols when ``parameters`` is None).
    """
    return _numeric(Mb * R**2 + 2 * Mw * R**2 + 2 * Iwa + Mb * sp.cos(alpha) * cz * R, parameters)


def g1_6(parameters: WheeledPendulumParameters | None = None) -> sp.Expr:
    """App. A / (4.27): ``g1[6] = -R (Mb cos(alpha) cz R + Iyy + Mb cz^2)`` [kg m^3].

    The coefficient of ``tau_r`` (and of ``tau_l``) in ``vdot`` is ``g1[6] / D_alpha``.

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; by default the result is in :data:`PARAMETER_SYMBOLS`.

    Returns
    -------
    sympy.Expr
        A function of :data:`alpha`.
    """
    return _numeric(-R * (Mb * sp.cos(alpha) * cz * R + Iyy + Mb * cz**2), parameters)


def D_alpha(parameters: WheeledPendulumParameters | None = None) -> sp.Expr:
    """App. A (A.1): ``D_alpha`` [kg^2 m^4], minus ``R^2`` times the determinant of the
    ``(alpha, v)`` block of ``S^T M S``; negative for every ``alpha``.

    ``D_alpha = Mb^2 cos^2(alpha) cz^2 R^2 - (Mb^2 cz^2 + 2 Mw Mb cz^2 + 2 Iyy Mw + Iyy Mb) R^2
    - 2 Mb cz^2 Iwa - 2 Iyy Iwa``.

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; by default the result is in :data:`PARAMETER_SYMBOLS`.

    Returns
    -------
    sympy.Expr
        A function of :data:`alpha`.
    """
    expr = (
        Mb**2 * sp.cos(alpha) ** 2 * cz**2 * R**2
        - (Mb**2 * cz**2 + 2 * Mw * Mb * cz**2 + 2 * Iyy * Mw + Iyy * Mb) * R**2
        - 2 * Mb * cz**2 * Iwa
        - 2 * Iyy * Iwa
    )
    return _numeric(expr, parameters)


def G_alpha(parameters: WheeledPendulumParameters | None = None) -> sp.Expr:
    """App. A (A.2): ``G_alpha`` [kg m^4], ``R^2`` times the yaw entry of ``S^T M S``; positive.

    ``G_alpha = (Izz - Ixx - Mb cz^2) R^2 cos^2(alpha) + (Mb cz^2 + Ixx + 2 Iwd + 2 b^2 Mw) R^2
    + 2 b^2 Iwa``; the coefficient of ``tau_r`` in ``thetaddot`` is ``R b / G_alpha`` (of
    ``tau_l``, ``-R b / G_alpha``), the ``v2`` scaling of (4.23).

    Parameters
    ----------
    parameters : WheeledPendulumParameters, optional
        Substitute these values; by default the result is in :data:`PARAMETER_SYMBOLS`.

    Returns
    -------
    sympy.Expr
        A function of :data:`alpha`.
    """
    expr = (
        (Izz - Ixx - Mb * cz**2) * R**2 * sp.cos(alpha) ** 2
        + (Mb * cz**2 + Ixx + 2 * Iwd + 2 * b**2 * Mw) * R**2
        + 2 * b**2 * Iwa
    )
    return _numeric(expr, parameters)


def build(
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
) -> NonholonomicModel:
    """The inverted wheeled pendulum of Sec. 4.2 as a reduced nonholonomic model.

    Parameters
    ----------
    parameters : WheeledPendulumParameters
        Physical constants; default Table 4.1 with ``cz = R``.

    Returns
    -------
    NonholonomicModel
        State ``x = [xo, yo, theta, alpha, alphadot, v, thetadot]`` (m, m, rad, rad, rad/s,
        m/s, rad/s), input ``[tau_r, tau_l]`` [N m]; ``phi_r, phi_l`` are cyclic.
    """
    return reduce_lagrangian(
        "wheeled_pendulum",
        COORDINATES,
        velocities=VELOCITIES,
        lagrangian=lagrangian(),
        constraints=constraints(),
        null_space=null_space(),
        speeds=SPEEDS,
        inputs=INPUTS,
        input_map=input_map(),
        cyclic=(phi_r, phi_l),
        parameters=parameters,
        parameter_symbols=PARAMETER_SYMBOLS,
        description=(
            "inverted wheeled pendulum, Sec. 4.2 / Table 4.1 "
            "(x=[xo,yo,theta,alpha,alphadot,v,thetadot])"
        ),
    )
