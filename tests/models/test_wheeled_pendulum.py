"""Inverted wheeled pendulum (SPEC section 5, App. A), and the reduced dynamics of the unicycle
and of the pendulum against independent ``sympy.physics.mechanics`` derivations.

The references here share nothing with :mod:`switchpot.models.core`: the unicycle goes through
``LagrangesMethod`` with its constraint multiplier, the pendulum through ``KanesMethod`` with
true wheel kinematics (wheel centres at ``O -+ b y_v``, no-slip taken from the velocity of the
wheels' contact points) and the motor torques as action-reaction pairs on wheel and body.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import casadi as ca
import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me

from switchpot import codegen, models
from switchpot.errors import InvalidParameterError
from switchpot.models import wheeled_pendulum as wp
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1, WheeledPendulumParameters
from tests.conftest import compiled_model, symbolic_model

STATE_NAMES = ("xo", "yo", "theta", "alpha", "alphadot", "v", "thetadot")
I_ALPHA, I_ALPHADOT, I_V, I_THETADOT = 3, 4, 5, 6


def _random_states(rng: np.random.Generator, count: int) -> np.ndarray:
    """Pendulum states, shape ``(count, 7)``; pitch kept inside the operating range."""
    x = rng.uniform(-2.0, 2.0, size=(count, 7))
    x[:, 2] = rng.uniform(-np.pi, np.pi, size=count)
    x[:, I_ALPHA] = rng.uniform(-1.3, 1.3, size=count)
    return x


@functools.cache
def _input_jacobian(name: str) -> ca.Function:
    """``x -> d xdot / d u`` of a compiled model (its dynamics are affine in ``u``)."""
    compiled = compiled_model(name)
    x, u = ca.SX.sym("x", compiled.nx), ca.SX.sym("u", compiled.nu)
    return ca.Function("dxdot_du", [x], [ca.jacobian(compiled.dynamics(x, u), u)])


def _app_a(
    expr_of: Callable[[WheeledPendulumParameters], sp.Expr], parameters: WheeledPendulumParameters
) -> Callable[[float], float]:
    """An App. A function of ``alpha`` as a numpy callable, with ``parameters`` substituted."""
    return sp.lambdify(wp.alpha, expr_of(parameters), "numpy")


# -- App. A --------------------------------------------------------------------------------------


def test_state_and_inputs_are_in_spec_order():
    compiled = compiled_model("wheeled_pendulum")
    assert compiled.state_names == STATE_NAMES
    assert compiled.input_names == ("tau_r", "tau_l")
    assert compiled.parameter_names == tuple(s.name for s in wp.PARAMETER_SYMBOLS)
    # the module's symbols are the model's, so App. A expressions substitute into it
    model = symbolic_model("wheeled_pendulum")
    assert model.state == wp.STATE
    assert model.inputs == wp.INPUTS
    assert model.parameter_symbols == wp.PARAMETER_SYMBOLS


def test_input_coefficients_are_app_a(rng):
    """SPEC 5 check: d alphaddot/d tau_r = g1[5]/D_alpha, d vdot/d tau_r = g1[6]/D_alpha; and
    (A.4)-(A.5): tau_l acts the same on alpha and v, and +-R b/G_alpha on thetaddot."""
    p = WHEELED_PENDULUM_TABLE_4_1
    g5, g6 = _app_a(wp.g1_5, p), _app_a(wp.g1_6, p)
    D, G = _app_a(wp.D_alpha, p), _app_a(wp.G_alpha, p)
    jac = _input_jacobian("wheeled_pendulum")
    for x in _random_states(rng, 20):
        J = np.array(jac(x))
        a = x[I_ALPHA]
        np.testing.assert_array_equal(J[:4], 0.0)
        for col in (0, 1):
            np.testing.assert_allclose(J[I_ALPHADOT, col], g5(a) / D(a), rtol=1e-9)
            np.testing.assert_allclose(J[I_V, col], g6(a) / D(a), rtol=1e-9)
        np.testing.assert_allclose(J[I_THETADOT], [p.R * p.b / G(a), -p.R * p.b / G(a)], rtol=1e-9)


def test_app_a_signs_on_the_operating_range():
    """Sec. 4.5 note 2: g1[5] > 0 and g1[6] < 0 on (-pi/2, pi/2), and D_alpha < 0 < G_alpha,
    for the cz range of Fig. 4.2 (-0.75 R to 10 R)."""
    a = np.linspace(-1.55, 1.55, 63)
    for cz in (-0.75 * 0.25, 0.0, 0.25, 0.75, 2.5):
        p = WHEELED_PENDULUM_TABLE_4_1.replace(cz=cz)
        assert np.all(np.asarray(_app_a(wp.g1_5, p)(a)) > 0)
        assert np.all(np.asarray(_app_a(wp.g1_6, p)(a)) < 0)
        assert np.all(np.asarray(_app_a(wp.D_alpha, p)(a)) < 0)
        assert np.all(np.asarray(_app_a(wp.G_alpha, p)(a)) > 0)


def _app_a_drift(p: WheeledPendulumParameters):
    """(A.6)-(A.10): f2 = drift of (alphaddot, vdot, thetaddot), as numpy callables.

    De-garbled from the PDF text: superscripts that the extraction moved in front of a line are
    put back (in f2[3] the stray ``2`` before ``sin(alpha) R Mb cz v thetadot`` is R's exponent).
    """
    Mb, Mw, R, cz, b, Ixx, Iyy, Izz, Iwa, Iwd, g = p.as_dict().values()
    D, G = _app_a(wp.D_alpha, p), _app_a(wp.G_alpha, p)
    H = (0.5 * Mb * R**2 * Izz + Iwa * Izz - Mw * R**2 * Ixx - Iwa * Ixx - Mb * cz**2 * Mw * R**2
         - Mb * cz**2 * Iwa - 0.5 * Mb * R**2 * Ixx + Mw * R**2 * Izz)

    def f2(a: float, ad: float, v: float, td: float) -> np.ndarray:
        K = ((-4 * Iyy * Mb * R**2 * cz - 3 * R**2 * Mb**2 * cz**3
              + Mb * R**2 * cz * (Ixx - Izz)) * np.sin(a)
             + (Mb * R**2 * cz * (Ixx - Izz) + R**2 * Mb**2 * cz**3) * np.sin(3 * a)) / (4 * D(a))
        f21 = (H * np.sin(2 * a) * td**2 + 0.5 * Mb**2 * cz**2 * R**2 * np.sin(2 * a) * ad**2
               + 0.5 * (-2 * Mb**2 * R**2 * cz - 4 * Iwa * Mb * cz - 4 * Mw * R**2 * Mb * cz)
               * g * np.sin(a)) / D(a)
        f22 = (K * td**2 + 0.5 * Mb**2 * cz**2 * R**2 * g * np.sin(2 * a) / D(a)
               + 0.25 * (-4 * Iyy * Mb * R**2 * cz - 4 * R**2 * Mb**2 * cz**3) * np.sin(a) * ad**2
               / D(a))
        f23 = ((-(Ixx - Izz) * R**2 - Mb * cz**2 * R**2) * np.sin(2 * a) * ad * td
               - np.sin(a) * R**2 * Mb * cz * v * td) / G(a)
        return np.array([f21, f22, f23])

    return f2


def test_drift_is_app_a(rng):
    """The compiled drift of (alphaddot, vdot, thetaddot) is App. A's f2[1..3]."""
    f2 = _app_a_drift(WHEELED_PENDULUM_TABLE_4_1)
    dynamics = compiled_model("wheeled_pendulum").dynamics
    for x in _random_states(rng, 10):
        got = np.array(dynamics(x, [0.0, 0.0])).ravel()
        np.testing.assert_allclose(got[I_ALPHADOT:], f2(*x[I_ALPHA:]), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(got[:4], [x[5] * np.cos(x[2]), x[5] * np.sin(x[2]), x[6], x[4]])


def _steady_acceleration(dynamics: ca.Function, jac: ca.Function, alpha_r: float) -> float:
    """f_ss (4.48): vdot at alphadot = thetadot = 0 with the torque that holds alphaddot = 0."""
    x = np.zeros(7)
    x[I_ALPHA] = alpha_r
    drift = np.array(dynamics(x, [0.0, 0.0])).ravel()
    per_newton_metre = np.array(jac(x))[:, 0]
    tau = -drift[I_ALPHADOT] / (2 * per_newton_metre[I_ALPHADOT])  # tau_r = tau_l
    return float(drift[I_V] + 2 * tau * per_newton_metre[I_V])


def test_steady_state_acceleration_slope_is_4_55():
    """SPEC check (4.55): lim f_ss / alpha_r = 4.0393 m/s^2/rad (Table 4.1, cz = R); odd."""
    compiled = compiled_model("wheeled_pendulum")
    jac = _input_jacobian("wheeled_pendulum")
    slope = _steady_acceleration(compiled.dynamics, jac, 1e-6) / 1e-6
    assert slope == pytest.approx(4.0393, abs=5e-5)
    for a in (0.1, 0.5, 1.2):
        f = _steady_acceleration(compiled.dynamics, jac, a)
        assert f > 0
        assert _steady_acceleration(compiled.dynamics, jac, -a) == pytest.approx(-f, rel=1e-12)


# -- parameters ----------------------------------------------------------------------------------


def test_cz_override_changes_the_dynamics_as_app_a_says(rng):
    """cz = 3R (Table 4.1's other case): a rebuilt model follows App. A with cz = 0.75, differs
    from the default, and agrees with the parametric function evaluated at cz = 0.75."""
    p3 = WHEELED_PENDULUM_TABLE_4_1.replace(cz=3 * WHEELED_PENDULUM_TABLE_4_1.R)
    assert p3.cz == 0.75
    compiled3 = codegen.compile(models.get("wheeled_pendulum", cz=0.75))
    default = compiled_model("wheeled_pendulum")
    assert compiled3.key != default.key
    g5, g6, D = _app_a(wp.g1_5, p3), _app_a(wp.g1_6, p3), _app_a(wp.D_alpha, p3)
    p1 = WHEELED_PENDULUM_TABLE_4_1
    g5_R, D_R = _app_a(wp.g1_5, p1), _app_a(wp.D_alpha, p1)
    f2 = _app_a_drift(p3)
    x, u = ca.SX.sym("x", 7), ca.SX.sym("u", 2)
    jac3 = ca.Function("j", [x], [ca.jacobian(compiled3.dynamics(x, u), u)])
    p_vec = default.parameter_vector(cz=0.75)
    for state in _random_states(rng, 10):
        a, tau = state[I_ALPHA], rng.uniform(-5.0, 5.0, size=2)
        J = np.array(jac3(state))
        np.testing.assert_allclose(J[I_ALPHADOT, 0], g5(a) / D(a), rtol=1e-9)
        np.testing.assert_allclose(J[I_V, 0], g6(a) / D(a), rtol=1e-9)
        assert not np.isclose(J[I_ALPHADOT, 0], g5_R(a) / D_R(a), rtol=1e-3)
        xdot3 = np.array(compiled3.dynamics(state, tau)).ravel()
        np.testing.assert_allclose(
            xdot3[I_ALPHADOT:], f2(*state[I_ALPHA:]) + J[I_ALPHADOT:] @ tau, rtol=1e-9, atol=1e-12
        )
        xdot_p = np.array(default.parametric["dynamics"](state, tau, p_vec)).ravel()
        np.testing.assert_allclose(xdot_p, xdot3, rtol=1e-12, atol=1e-12)
    # (4.55) with cz = 3R: the steady-state gain grows with cz
    slope = _steady_acceleration(compiled3.dynamics, jac3, 1e-6) / 1e-6
    Mb, Mw, R, cz, *_ = p3.as_dict().values()
    expected = Mb * R * cz * p3.g / (Mb * R**2 + 2 * Mw * R**2 + cz * R * Mb + 2 * p3.Iwa)
    assert slope == pytest.approx(expected, rel=1e-6)
    assert slope > 4.0393


def test_cz_zero_gives_no_steady_state_acceleration():
    """Fig. 4.2: for cz = 0, f_ss = 0 and pitch has no effect on the steady acceleration."""
    default = compiled_model("wheeled_pendulum")
    p_vec = default.parameter_vector(cz=0.0)
    x, u = ca.SX.sym("x", 7), ca.SX.sym("u", 2)
    dyn = ca.Function("d", [x, u], [default.parametric["dynamics"](x, u, p_vec)])
    jac = ca.Function("j", [x], [ca.jacobian(dyn(x, u), u)])
    for a in (-1.0, 0.3, 1.2):
        assert abs(_steady_acceleration(dyn, jac, a)) < 1e-12


def test_parameters_validate():
    assert WheeledPendulumParameters(cz=-0.1875).cz == -0.1875  # cz may be negative (Fig. 4.2)
    assert WheeledPendulumParameters(cz=0.0).cz == 0.0
    with pytest.raises(InvalidParameterError, match="Mb"):
        WheeledPendulumParameters(Mb=-1.0)
    with pytest.raises(InvalidParameterError, match="Iwa"):
        models.get("wheeled_pendulum", Iwa=0.0)


# -- independent derivations with sympy.physics.mechanics ----------------------------------------


def _numeric_solver(mass_full: sp.Matrix, forcing_full: sp.Matrix, args: list):
    M = sp.lambdify(args, mass_full, "numpy", cse=True)
    F = sp.lambdify(args, forcing_full, "numpy", cse=True)
    return lambda *values: np.linalg.solve(np.asarray(M(*values), dtype=float),
                                           np.asarray(F(*values), dtype=float).ravel())


@functools.cache
def _unicycle_reference():
    """Unicycle by ``LagrangesMethod`` with the no-side-slip constraint and its multiplier.

    The wheel torques are the ground forces ``tau/rw`` along the heading at the wheels
    (massless wheels), the right wheel at ``-bw y_v``.
    Returns ``xdot(x, u)`` for ``x = [xc, yc, theta, v, thetadot]``.
    """
    p = UNICYCLE_TABLE_3_1
    xc, yc, th = me.dynamicsymbols("xc yc theta")
    tr, tl = sp.symbols("tau_r tau_l")
    N = me.ReferenceFrame("N")
    V = N.orientnew("V", "Axis", (th, N.z))
    C = me.Point("C")
    C.set_vel(N, xc.diff() * N.x + yc.diff() * N.y)
    robot = me.RigidBody("robot", C, V, p.m, (me.inertia(V, 0, 0, p.Iz), C))
    right, left = C.locatenew("Pr", -p.bw * V.y), C.locatenew("Pl", p.bw * V.y)
    right.v2pt_theory(C, N, V)
    left.v2pt_theory(C, N, V)
    lm = me.LagrangesMethod(
        me.Lagrangian(N, robot), [xc, yc, th], frame=N,
        forcelist=[(right, tr / p.rw * V.x), (left, tl / p.rw * V.x)],
        nonhol_coneqs=[C.vel(N).dot(V.y)],
    )
    lm.form_lagranges_equations()
    q, qd = [xc, yc, th], [xc.diff(), yc.diff(), th.diff()]
    solve = _numeric_solver(lm.mass_matrix_full, lm.forcing_full, [*q, *qd, tr, tl])

    def xdot(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        c, s = np.cos(x[2]), np.sin(x[2])
        qdot = [x[3] * c, x[3] * s, x[4]]
        z = solve(*x[:3], *qdot, *u)  # [qdot, qddot, multiplier]
        assert np.allclose(z[:3], qdot)
        # v' = d/dt(xc' cos + yc' sin); the lateral-speed term vanishes on the constraint
        return np.array([*qdot, z[3] * c + z[4] * s, z[5]])

    return xdot


@functools.cache
def _pendulum_reference(parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1):
    """Wheeled pendulum by ``KanesMethod``: body, two rigid wheels, no-slip at the contacts.

    Generalised speeds ``u = qdot``; independent ``(alphadot, phi_r', phi_l')``, dependent
    ``(xo', yo', theta')`` through the contact-point velocity constraints (forward slip of
    each wheel and side slip). Returns ``xdot(x, u)`` for the 7-state pendulum.
    """
    Mb, Mw, R, cz, b, Ixx, Iyy, Izz, Iwa, Iwd, g = parameters.as_dict().values()
    q = me.dynamicsymbols("xo yo theta alpha phi_r phi_l")
    u = me.dynamicsymbols("u_xo u_yo u_theta u_alpha u_r u_l")
    tr, tl = sp.symbols("tau_r tau_l")
    N = me.ReferenceFrame("N")
    V = N.orientnew("V", "Axis", (q[2], N.z))
    B = V.orientnew("B", "Axis", (q[3], V.y))
    Wr = V.orientnew("Wr", "Axis", (q[4], V.y))
    Wl = V.orientnew("Wl", "Axis", (q[5], V.y))
    O = me.Point("O")
    O.set_vel(N, q[0].diff() * N.x + q[1].diff() * N.y)
    G = O.locatenew("G", cz * B.z)
    G.v2pt_theory(O, N, B)
    Or, Ol = O.locatenew("Or", -b * V.y), O.locatenew("Ol", b * V.y)
    for centre in (Or, Ol):
        centre.v2pt_theory(O, N, V)
    Cr, Cl = Or.locatenew("Cr", -R * N.z), Ol.locatenew("Cl", -R * N.z)
    Cr.v2pt_theory(Or, N, Wr)
    Cl.v2pt_theory(Ol, N, Wl)
    to_u = {qi.diff(): ui for qi, ui in zip(q, u, strict=True)}
    slip = [Cr.vel(N).dot(V.x), Cl.vel(N).dot(V.x), Cr.vel(N).dot(V.y)]
    bodies = [
        me.RigidBody("body", G, B, Mb, (me.inertia(B, Ixx, Iyy, Izz), G)),
        me.RigidBody("wheel_r", Or, Wr, Mw, (me.inertia(Wr, Iwd, Iwa, Iwd), Or)),
        me.RigidBody("wheel_l", Ol, Wl, Mw, (me.inertia(Wl, Iwd, Iwa, Iwd), Ol)),
    ]
    loads = [
        (G, -Mb * g * N.z), (Or, -Mw * g * N.z), (Ol, -Mw * g * N.z),
        (Wr, tr * V.y), (Wl, tl * V.y), (B, -(tr + tl) * V.y),  # motors sit on the body
    ]
    kane = me.KanesMethod(
        N, q_ind=q, u_ind=[u[3], u[4], u[5]], u_dependent=[u[0], u[1], u[2]],
        kd_eqs=[qi.diff() - ui for qi, ui in zip(q, u, strict=True)],
        velocity_constraints=[sp.expand(s.subs(to_u)) for s in slip],
    )
    kane.kanes_equations(bodies, loads)
    speeds = list(kane.u)
    solve = _numeric_solver(kane.mass_matrix_full, kane.forcing_full, [*q, *speeds, tr, tl])
    where = {s: i for i, s in enumerate([*q, *speeds])}

    def xdot(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        xo_, yo_, th, a, ad, v, td = x
        qdot = {u[0]: v * np.cos(th), u[1]: v * np.sin(th), u[2]: td, u[3]: ad,
                u[4]: (v + b * td) / R, u[5]: (v - b * td) / R}
        wheel_angles = [0.3, -1.1]  # cyclic: any value
        z = solve(xo_, yo_, th, a, *wheel_angles, *[qdot[s] for s in speeds], *tau)
        acc = {s: z[where[s]] for s in speeds}
        vdot = acc[u[0]] * np.cos(th) + acc[u[1]] * np.sin(th)
        # the wheels' rolling acceleration agrees (the constraint holds to second order)
        assert np.isclose(R * (acc[u[4]] + acc[u[5]]) / 2, vdot, rtol=1e-9, atol=1e-12)
        return np.array([qdot[u[0]], qdot[u[1]], td, ad, acc[u[3]], vdot, acc[u[2]]])

    return xdot


def test_unicycle_reduction_matches_lagranges_method(rng):
    compiled = compiled_model("unicycle")
    assert compiled.state_names == ("xc", "yc", "theta", "v", "thetadot")
    reference = _unicycle_reference()
    for _ in range(10):
        x = rng.uniform(-2.0, 2.0, size=5)
        x[2] = rng.uniform(-np.pi, np.pi)
        u = rng.uniform(-1.0, 1.0, size=2)
        got = np.array(compiled.dynamics(x, u)).ravel()
        np.testing.assert_allclose(got, reference(x, u), rtol=1e-8, atol=1e-12)


def test_wheeled_pendulum_reduction_matches_kanes_method(rng):
    compiled = compiled_model("wheeled_pendulum")
    reference = _pendulum_reference()
    for x in _random_states(rng, 10):
        u = rng.uniform(-5.0, 5.0, size=2)
        got = np.array(compiled.dynamics(x, u)).ravel()
        np.testing.assert_allclose(got, reference(x, u), rtol=1e-8, atol=1e-10)
