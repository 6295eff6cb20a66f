"""Differential-geometric analysis (models.analysis, dissertation Sec. 4.3) and the symbolic
feedback facts of the wheeled pendulum (models.wheeled_pendulum_feedback, Sec. 4.4).

The bracket machinery is checked on systems whose answers are known by hand (the kinematic
unicycle, integrator chains, a system that is not accessible) before it is trusted with the
pendulum, whose integers the text states: dim G0 = 2, [g1, g2] = 0, dim Q1 = 4, closure of
G1 = R^7, r = (2, 2, 0), largest linearisable subsystem 4.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
import sympy as sp

from switchpot.models import analysis
from switchpot.models import wheeled_pendulum as wp
from switchpot.models import wheeled_pendulum_feedback as fb
from tests.conftest import symbolic_model

x1, x2, x3 = sp.symbols("x1 x2 x3", real=True)
STATE3 = (x1, x2, x3)


def _m(*entries) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix(list(entries))


# -- brackets ---------------------------------------------------------------------------------


def test_bracket_of_the_kinematic_unicycle_is_the_sideways_direction():
    """[g_drive, g_turn] for (x, y, theta): (sin th, -cos th, 0), which is what makes a unicycle
    controllable although it cannot move sideways."""
    drive, turn = _m(sp.cos(x3), sp.sin(x3), 0), _m(0, 0, 1)
    bracket = analysis.lie_bracket(drive, turn, STATE3)
    assert sp.simplify(bracket - _m(sp.sin(x3), -sp.cos(x3), 0)) == sp.zeros(3, 1)
    closure = analysis.involutive_closure([drive, turn], STATE3)
    assert closure.dim == 3
    assert analysis.span([drive, turn], STATE3).dim == 2


def test_bracket_is_antisymmetric_and_satisfies_jacobi():
    X = _m(x2**2, sp.sin(x1), x1 * x3)
    Y = _m(x3, x1 * x2, sp.cos(x2))
    Z = _m(1, x3**2, x1)
    br = functools.partial(analysis.lie_bracket, state=STATE3)
    assert sp.simplify(br(X, Y) + br(Y, X)) == sp.zeros(3, 1)
    jacobi = br(X, br(Y, Z)) + br(Y, br(Z, X)) + br(Z, br(X, Y))
    assert sp.simplify(sp.expand(jacobi)) == sp.zeros(3, 1)


def test_ad_iterates_the_bracket_with_the_drift():
    f, g = _m(x2, x3, 0), _m(0, 0, 1)  # triple integrator
    assert analysis.ad(f, g, STATE3, 0) == g
    assert analysis.ad(f, g, STATE3, 1) == _m(0, -1, 0)
    assert analysis.ad(f, g, STATE3, 2) == _m(1, 0, 0)
    with pytest.raises(analysis.AnalysisError):
        analysis.ad(f, g, STATE3, -1)


def test_generic_rank_is_not_fooled_by_a_thin_singular_set():
    """(x1, 0, 0) and (0, 1, 0) are dependent only on x1 = 0; random states avoid it."""
    fields = [_m(x1, 0, 0), _m(0, 1, 0)]
    assert analysis.generic_rank(fields, STATE3) == 2
    assert analysis.generic_rank([_m(x1, x2, 0), _m(2 * x1, 2 * x2, 0)], STATE3) == 1


def test_unsubstituted_parameters_are_refused():
    k = sp.Symbol("k")
    with pytest.raises(analysis.AnalysisError, match="k"):
        analysis.generic_rank([_m(k, 0, 0)], STATE3)


# -- the report on systems with known answers -------------------------------------------------


def test_report_of_an_integrator_chain_is_fully_linearisable():
    system = analysis.InputAffineSystem(STATE3, _m(x2, x3, 0), (_m(0, 0, 1),), "chain")
    report = analysis.accessibility_report(system)
    assert report.r == (1, 1, 1, 0)
    assert report.K == (3, 0)
    assert report.largest_linearisable == 3
    assert report.strongly_accessible


def test_report_of_a_system_that_is_not_accessible():
    """x1' = u, x2' = x2, x3' = 0: no bracket ever reaches x2 or x3."""
    system = analysis.InputAffineSystem(STATE3, _m(0, x2, 0), (_m(1, 0, 0),), "stuck")
    report = analysis.accessibility_report(system)
    assert report.accessibility_dim == 1
    assert not report.strongly_accessible
    assert report.r == (1, 0)
    assert report.largest_linearisable == 1


# -- the wheeled pendulum (Sec. 4.3) -----------------------------------------------------------


@pytest.fixture(scope="module")
def iwp_report():
    return analysis.accessibility_report(symbolic_model("wheeled_pendulum"), samples=5, seed=3)


def test_pendulum_report_matches_section_4_3(iwp_report):
    r = iwp_report
    assert (r.n, r.m) == (7, 2)
    assert r.dim_G0 == 2
    assert r.inputs_commute  # [g1, g2] = 0
    assert r.G0_involutive
    assert r.dim_Q[0] == 4  # dim Q1
    assert r.dim_G == (2, 4)
    assert r.dim_G_closure == (2, 7)  # closure of G1 is R^7
    assert r.strongly_accessible and r.accessibility_dim == 7
    assert r.r == (2, 2, 0)
    assert r.K == (2, 2, 0)
    assert r.largest_linearisable == 4
    json.dumps(r.as_dict())
    assert "strongly accessible" in r.summary()


def test_pendulum_report_is_the_same_after_the_input_feedback_4_23():
    """(4.23) is a static feedback, under which every integer is invariant; after it the input
    fields are exactly (4.24)-(4.25)."""
    model = symbolic_model("wheeled_pendulum")
    beta = fb.input_feedback()
    report = analysis.accessibility_report(model, input_transform=beta, samples=4, seed=7)
    assert report.r == (2, 2, 0) and report.largest_linearisable == 4
    assert report.strongly_accessible and report.inputs_commute
    system = analysis.InputAffineSystem.from_model(model, input_transform=beta)
    g1, g2 = fb.input_fields(wp.WHEELED_PENDULUM_TABLE_4_1)
    rng = np.random.default_rng(4)
    for _ in range(5):
        point = dict(zip(wp.STATE, rng.uniform(-1.2, 1.2, 7), strict=True))
        for got, want in zip(system.inputs, (g1, g2), strict=True):
            got_v = np.array(got.subs(point).evalf(), dtype=float).ravel()
            want_v = np.array(want.subs(point).evalf(), dtype=float).ravel()
            np.testing.assert_allclose(got_v, want_v, rtol=1e-10, atol=1e-12)


# -- partial feedback linearisation (Sec. 4.4), symbolically -----------------------------------


def test_z_coordinates_invert_and_annihilate_the_inputs_except_z2_z4():
    """(4.41): T(x) is inverted by x_of_z, and dT/dx applied to the input fields of (4.34) has
    non-zero entries only in rows z2 (for w1) and z4 (for w2), both 1: the inputs appear only in
    z2' and z4', so z5', z6', z7' (4.44) are internal dynamics."""
    T, x_z = fb.T_of_x(), fb.x_of_z()
    on_z = dict(zip(wp.STATE, x_z, strict=True))
    assert sp.simplify(T.subs(on_z) - sp.ImmutableMatrix(fb.Z)) == sp.zeros(7, 1)
    J = T.jacobian(sp.ImmutableMatrix(wp.STATE))
    gbar1, gbar2 = fb.input_fields_under_w()
    col1 = (J * gbar1).applyfunc(sp.simplify)
    col2 = (J * gbar2).applyfunc(sp.simplify)
    assert list(col1) == [0, 1, 0, 0, 0, 0, 0]
    assert list(col2) == [0, 0, 0, 1, 0, 0, 0]


def test_steady_state_acceleration_closed_form_is_4_48_and_4_55():
    """f_ss from the input-free combination of the reduced equations equals (4.48)/(4.60) built
    from the model's drift f2 (at alphadot = 0, any v), and its slope at 0 is (4.55)."""
    model = symbolic_model("wheeled_pendulum")
    f_ss = fb.steady_state_acceleration(model)
    from_f2 = fb.steady_state_acceleration_from_f2(model)
    values = model.parameter_values
    assert wp.v not in f_ss.free_symbols and wp.alphadot not in f_ss.free_symbols
    rng = np.random.default_rng(11)
    for _ in range(6):
        point = {wp.alpha: rng.uniform(-1.4, 1.4), wp.thetadot: rng.uniform(-4, 4),
                 wp.v: rng.uniform(-3, 3)}
        a = float(f_ss.subs(values).subs(point))
        b = float(from_f2.subs(values).subs(point))
        assert a == pytest.approx(b, rel=1e-10, abs=1e-12)
    slope = sp.limit(f_ss.subs(wp.thetadot, 0) / wp.alpha, wp.alpha, 0)
    assert sp.simplify(slope - fb.fss_slope_at_zero()) == 0
    assert float(fb.fss_slope_at_zero().subs(values)) == pytest.approx(4.0393, abs=5e-5)
    # cz = 0: the pitch has no effect on the steady-state acceleration when not turning
    assert sp.simplify(f_ss.subs({wp.cz: 0, wp.thetadot: 0})) == 0


def test_z_dynamics_of_the_model_are_the_chains_4_42_4_43_and_internal_dynamics_4_44():
    """zdot derived from the model's own dynamics (2.9) under tau_from_w is z1' = z2, z2' = w1,
    z3' = z4, z4' = w2, and z5'..z7' equal (4.44) as printed, with no w in them."""
    model = symbolic_model("wheeled_pendulum")
    values = model.parameter_values
    zdot = fb.z_dynamics(model).subs(values)
    internal = fb.internal_dynamics(model).subs(values)
    assert not internal.free_symbols & set(fb.W)
    f_z = sp.lambdify([fb.Z, fb.W], list(zdot), cse=True)
    f_i = sp.lambdify([fb.Z], list(internal), cse=True)
    rng = np.random.default_rng(5)
    for _ in range(8):
        z, w = rng.uniform(-1.2, 1.2, 7), rng.uniform(-3, 3, 2)
        got = np.array(f_z(z, w), dtype=float)
        np.testing.assert_allclose(got[[0, 2]], z[[1, 3]], atol=1e-12)
        np.testing.assert_allclose(got[[1, 3]], w, atol=1e-11)
        np.testing.assert_allclose(got[4:], np.array(f_i(z), dtype=float), rtol=1e-10,
                                   atol=1e-11)
