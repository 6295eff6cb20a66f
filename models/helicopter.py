"""Hover-mode helicopter (dissertation Ch. 5, SPEC section 8).

A rigid body in an inertial NED frame (``e3`` points down), body axes x forward, y right,
z down::

    p'  = v
    m v' = m g e3 + R f_b
    R'  = R S(Omega)
    Im Omega' = -Omega x Im Omega + tau_b

with the hover-mode force and torque models of the main and tail rotors::

    G     = (-sin a cos b, sin b, -cos a cos b)        (main-rotor thrust direction, |G| = 1)
    f_b   = |Tm| G + |Tt| e2
    tau_b = |Tm| lm x G + |Tt| lt x e2 - |Qm| G - |Qt| e2
    |Qm|  = CQm |Tm|^1.5 + DQm,   |Qt| = CQt |Tt|^1.5 + DQt

State ``x = [p (3); v (3); R column-major (9); Omega (3)]`` (18), input
``u = [Tm, Tt, a, b]`` (thrusts [N], flapping angles [rad]). The attitude is the rotation matrix
itself, never Euler angles, so nothing built on this model has their singularities.

Sec. 5.2 (where the model is written down) is missing from the surviving text; what survives
and pins it down: the steady torque balance (5.16), its closed-form solution for ``G``
(5.31)-(5.32), the translational balance (5.24)/(5.29), the magnitude condition (5.30), and the
Lyapunov derivative (5.14), which fixes ``R' = R S(Omega)`` and ``Im Omega' = -Omega x Im Omega +
tau``. The parameters are Table 5.1 (the scaled model of [47]).
"""

from __future__ import annotations

import dataclasses
import functools

import sympy as sp

from switchpot.fields import field
from switchpot.models.core import Matrix, VehicleModel
from switchpot.models.parameters import PhysicalParameters

_INERTIA = "Principal moment of inertia about the body {} axis through the centre of mass."
_HUB = "{} rotor hub position along body {}, relative to the centre of mass."
_CQ = "{} rotor torque coefficient in ``|Q| = CQ |T|^1.5 + DQ``."
_DQ = "{} rotor torque at zero thrust (profile drag), ``DQ`` of ``|Q| = CQ |T|^1.5 + DQ``."


@dataclasses.dataclass(frozen=True)
class HelicopterParameters(PhysicalParameters):
    """Physical constants of the hover-mode helicopter (SI), Table 5.1; each field's unit and
    meaning are declared with it. The hub positions are in body axes (x forward, y right, z
    down), relative to the centre of mass."""

    m: float = field(4.9, gt=0, unit="kg", doc="Mass.")
    g: float = field(9.81, gt=0, unit="m s^-2", doc="Gravitational acceleration.")
    Ixx: float = field(0.142413, gt=0, unit="kg m^2", doc=_INERTIA.format("x"))
    Iyy: float = field(0.271256, gt=0, unit="kg m^2", doc=_INERTIA.format("y"))
    Izz: float = field(0.271492, gt=0, unit="kg m^2", doc=_INERTIA.format("z"))
    lm1: float = field(0.015, unit="m", doc=_HUB.format("Main", "x (forward)"))
    lm2: float = field(0.0, unit="m", doc=_HUB.format("Main", "y (right)"))
    lm3: float = field(
        -0.2943,
        unit="m",
        doc=_HUB.format("Main", "z (down)") + " ``lm3 < 0`` puts the hub above the centre of mass.",
    )
    lt1: float = field(-0.8715, unit="m", doc=_HUB.format("Tail", "x (forward)"))
    lt2: float = field(0.0, unit="m", doc=_HUB.format("Tail", "y (right)"))
    lt3: float = field(-0.1154, unit="m", doc=_HUB.format("Tail", "z (down)"))
    CQm: float = field(0.004452, gt=0, unit="m N^-1/2", doc=_CQ.format("Main"))
    CQt: float = field(0.005066, gt=0, unit="m N^-1/2", doc=_CQ.format("Tail"))
    DQm: float = field(0.6304, gt=0, unit="N m", doc=_DQ.format("Main"))
    DQt: float = field(0.008488, gt=0, unit="N m", doc=_DQ.format("Tail"))


#: Table 5.1 of the dissertation (inertial, geometric and aerodynamic rows).
HELICOPTER_TABLE_5_1 = HelicopterParameters()

_STATE_NAMES = "px py pz vx vy vz R11 R21 R31 R12 R22 R32 R13 R23 R33 wx wy wz"
_INPUT_NAMES = "Tm Tt a b"

_E2 = Matrix([0, 1, 0])
_E3 = Matrix([0, 0, 1])


def skew(w: sp.MatrixBase) -> Matrix:
    """Cross-product matrix ``S(w)`` with ``S(w) y = w x y``.

    Parameters
    ----------
    w : sympy matrix, shape (3, 1)

    Returns
    -------
    sympy.ImmutableMatrix, shape (3, 3)
    """
    return Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def thrust_direction(a: sp.Expr, b: sp.Expr) -> Matrix:
    """Main-rotor thrust direction ``G(a, b) = (-sin a cos b, sin b, -cos a cos b)``.

    Parameters
    ----------
    a, b : sympy.Expr
        Longitudinal and lateral flapping angles [rad].

    Returns
    -------
    sympy.ImmutableMatrix, shape (3, 1)
        Unit vector in body axes; ``-e3`` (straight up) at ``a = b = 0``.
    """
    return Matrix([-sp.sin(a) * sp.cos(b), sp.sin(b), -sp.cos(a) * sp.cos(b)])


@dataclasses.dataclass(frozen=True, eq=False)
class HelicopterModel(VehicleModel):
    """The hover-mode helicopter as explicit rigid-body equations (SPEC section 8).

    Build it with :func:`build`. The expressions are built on first use and cached (they are
    explicit, so this costs milliseconds).
    The attributes below are those it adds to :class:`VehicleModel`'s.

    Attributes
    ----------
    direction : tuple of sympy.Symbol
        ``(G1, G2, G3)``: a free thrust direction, the argument of the ``*_G`` functions the
        attitude controller uses when it parametrises ``|G| = 1`` itself.
    """

    direction: tuple[sp.Symbol, ...] = ()

    # -- pieces of the state and input -------------------------------------------------------
    @property
    def p(self) -> Matrix:
        """Position of the centre of mass, NED [m], shape ``(3, 1)``."""
        return Matrix(self.state[0:3])

    @property
    def v(self) -> Matrix:
        """Inertial velocity, NED [m/s], shape ``(3, 1)``."""
        return Matrix(self.state[3:6])

    @property
    def R(self) -> Matrix:
        """Body-to-inertial rotation, shape ``(3, 3)``; the state holds it column-major."""
        r = self.state[6:15]
        return Matrix(3, 3, lambda i, j: r[3 * j + i])

    @property
    def Omega(self) -> Matrix:
        """Body angular velocity [rad/s], shape ``(3, 1)``."""
        return Matrix(self.state[15:18])

    @property
    def u(self) -> Matrix:
        """``[Tm, Tt, a, b]``, shape ``(4, 1)``."""
        return Matrix(self.inputs)

    @property
    def Im(self) -> Matrix:
        """Inertia matrix ``diag(Ixx, Iyy, Izz)`` [kg m^2]."""
        P = self._symbols
        return Matrix(sp.diag(P["Ixx"], P["Iyy"], P["Izz"]))

    @functools.cached_property
    def _symbols(self) -> dict[str, sp.Symbol]:
        return {s.name: s for s in self.parameter_symbols}

    @property
    def lm(self) -> Matrix:
        """Main-rotor hub position, body axes [m]."""
        P = self._symbols
        return Matrix([P["lm1"], P["lm2"], P["lm3"]])

    @property
    def lt(self) -> Matrix:
        """Tail-rotor hub position, body axes [m]."""
        P = self._symbols
        return Matrix([P["lt1"], P["lt2"], P["lt3"]])

    # -- force and torque models -------------------------------------------------------------
    def rotor_torques(self, Tm: sp.Expr, Tt: sp.Expr) -> Matrix:
        """``(|Qm|, |Qt|)`` [N m] for thrusts ``Tm, Tt`` [N]; shape ``(2, 1)``."""
        P = self._symbols
        three_halves = sp.Rational(3, 2)
        return Matrix(
            [
                P["CQm"] * sp.Abs(Tm) ** three_halves + P["DQm"],
                P["CQt"] * sp.Abs(Tt) ** three_halves + P["DQt"],
            ]
        )

    def body_force_of(self, Tm: sp.Expr, Tt: sp.Expr, G: sp.MatrixBase) -> Matrix:
        """``f_b = |Tm| G + |Tt| e2`` [N] in body axes, shape ``(3, 1)``."""
        return Matrix(sp.Abs(Tm) * Matrix(G) + sp.Abs(Tt) * _E2)

    def body_torque_of(self, Tm: sp.Expr, Tt: sp.Expr, G: sp.MatrixBase) -> Matrix:
        """``tau_b = |Tm| lm x G + |Tt| lt x e2 - |Qm| G - |Qt| e2`` [N m], shape ``(3, 1)``.

        The rotor reaction torques oppose the thrusts (``-|Q| G``, ``-|Q| e2``): this is the
        sign under which (5.31)-(5.32) solve ``tau_b = 0`` for ``G``.
        """
        G = Matrix(G)
        Qm, Qt = self.rotor_torques(Tm, Tt)
        return Matrix(
            sp.Abs(Tm) * self.lm.cross(G) + sp.Abs(Tt) * self.lt.cross(_E2) - Qm * G - Qt * _E2
        )

    @functools.cached_property
    def G(self) -> Matrix:
        """Thrust direction at the current flapping angles, shape ``(3, 1)``."""
        _, _, a, b = self.inputs
        return thrust_direction(a, b)

    @functools.cached_property
    def body_force(self) -> Matrix:
        """``f_b(u)`` [N], shape ``(3, 1)``."""
        Tm, Tt, _, _ = self.inputs
        return self.body_force_of(Tm, Tt, self.G)

    @functools.cached_property
    def body_torque(self) -> Matrix:
        """``tau_b(u)`` [N m], shape ``(3, 1)``."""
        Tm, Tt, _, _ = self.inputs
        return self.body_torque_of(Tm, Tt, self.G)

    def rotation_rate_of(self, R: sp.MatrixBase, Omega: sp.MatrixBase) -> Matrix:
        """``R' = R S(Omega)``, shape ``(3, 3)``."""
        return Matrix(Matrix(R) * skew(Omega))

    # -- dynamics ----------------------------------------------------------------------------
    @functools.cached_property
    def rhs(self) -> Matrix:
        """``xdot = f(x, u)``, shape ``(18, 1)``, in state order."""
        P = self._symbols
        m, g = P["m"], P["g"]
        R, Om, Im = self.R, self.Omega, self.Im
        vdot = g * _E3 + R * self.body_force / m
        Rdot = self.rotation_rate_of(R, Om)
        Im_Om = Im * Om
        # Im is diagonal, so solving Im Omega' = ... is a row-wise division: no LU in the graph.
        wdot_num = -Om.cross(Im_Om) + self.body_torque
        wdot = Matrix([wdot_num[i] / Im[i, i] for i in range(3)])
        column_major = [Rdot[i, j] for j in range(3) for i in range(3)]
        return Matrix([*self.v, *vdot, *column_major, *wdot])

    def functions(self) -> dict[str, tuple[tuple[tuple[str, Matrix], ...], Matrix]]:
        """Extra named matrices to compile (see :func:`build` for their signatures).

        Returns
        -------
        dict
            ``name -> (((arg_name, arg_symbols), ...), expr)``: ``thrust_direction``,
            ``body_force``, ``body_torque``, ``rotor_torques``, ``body_force_G``,
            ``body_torque_G``, ``rotation_rate``.
        """
        Tm, Tt, a, b = self.inputs
        u = (("u", self.u),)
        thrusts = ("thrusts", Matrix([Tm, Tt]))
        direction = ("G", Matrix(self.direction))
        R_flat = Matrix(self.state[6:15])
        return {
            "thrust_direction": ((("flapping", Matrix([a, b])),), self.G),
            "body_force": (u, self.body_force),
            "body_torque": (u, self.body_torque),
            "rotor_torques": ((thrusts,), self.rotor_torques(Tm, Tt)),
            # The attitude controller solves tau_b(Tm, Tt, G) = commanded on |G| = 1 with its
            # own parametrisation of the sphere, so it needs f_b, tau_b with G free.
            "body_force_G": (
                (thrusts, direction),
                self.body_force_of(Tm, Tt, Matrix(self.direction)),
            ),
            "body_torque_G": (
                (thrusts, direction),
                self.body_torque_of(Tm, Tt, Matrix(self.direction)),
            ),
            "rotation_rate": (
                (("R", R_flat), ("Omega", self.Omega)),
                self.rotation_rate_of(self.R, self.Omega),
            ),
        }

    def _definition(self) -> tuple:
        # The equations are explicit and cheap to write down, so hashing them (rather than an
        # abstract recipe) is what catches any change to this module.
        named = sorted(self.functions().items())
        return (
            sp.srepr(self.rhs),
            tuple(
                (name, tuple((arg, sp.srepr(syms)) for arg, syms in args), sp.srepr(expr))
                for name, (args, expr) in named
            ),
            tuple(sp.srepr(s) for s in self.direction),
        )


def build(parameters: HelicopterParameters = HELICOPTER_TABLE_5_1) -> HelicopterModel:
    """The hover-mode helicopter of Ch. 5 (SPEC section 8).

    Parameters
    ----------
    parameters : HelicopterParameters
        Physical constants; default Table 5.1.

    Returns
    -------
    HelicopterModel
        State ``x = [px, py, pz, vx, vy, vz, R11, R21, R31, R12, R22, R32, R13, R23, R33, wx,
        wy, wz]`` (NED position [m], velocity [m/s], body-to-NED rotation column-major, body
        rates [rad/s]); input ``u = [Tm, Tt, a, b]`` (main and tail rotor thrusts [N], flapping
        angles [rad]). Extra compiled functions: ``thrust_direction(flapping[2]) -> G[3]``,
        ``body_force(u[4]) -> f_b[3]``, ``body_torque(u[4]) -> tau_b[3]``,
        ``rotor_torques(thrusts[2]) -> (|Qm|, |Qt|)``, ``body_force_G(thrusts[2], G[3])``,
        ``body_torque_G(thrusts[2], G[3])`` (``G`` free, not normalised) and
        ``rotation_rate(R[9] column-major, Omega[3]) -> R'[3x3]``.
    """
    state = sp.symbols(_STATE_NAMES, real=True)
    inputs = sp.symbols(_INPUT_NAMES, real=True)
    direction = sp.symbols("G1 G2 G3", real=True)
    # Lever arms may have either sign; the rest are declared positive so sympy never has to
    # carry Abs or sign of a mass or an inertia through simplification.
    parameter_symbols = tuple(
        sp.Symbol(name, positive=True)
        if name in HelicopterParameters.positive_fields()
        else sp.Symbol(name, real=True)
        for name in parameters.as_dict()
    )
    return HelicopterModel(
        name="helicopter",
        state=tuple(state),
        inputs=tuple(inputs),
        parameter_symbols=parameter_symbols,
        parameters=parameters,
        description=(
            "hover-mode helicopter, Ch. 5 / Table 5.1 "
            "(x=[p, v, R column-major, Omega], u=[Tm, Tt, a, b])"
        ),
        direction=tuple(direction),
    )
