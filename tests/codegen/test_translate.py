"""sympy -> CasADi translation agrees with sympy's own numeric evaluation."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from switchpot.codegen import UnsupportedExpressionError, to_casadi

x, y = sp.symbols("x y", real=True)

EXPRESSIONS = [
    sp.Abs(x) * sp.sign(y) + sp.Max(x, y, 0.3) - sp.Min(x, -y),
    sp.Piecewise((x**2, x < -0.5), (sp.sin(y), sp.And(x >= -0.5, y > 0)), (x * y, True)),
    sp.Abs(x) ** sp.Rational(3, 2) + (x**2 + 1) ** sp.Rational(1, 2) + 1 / sp.sqrt(y**2 + 2),
    x**3 - y ** (-2) + sp.exp(-x) * sp.cos(y) + sp.atan2(y, x) + sp.tanh(x * y),
    sp.Heaviside(x) + sp.Heaviside(y, 0) + sp.floor(3 * x) - sp.ceiling(y),
    (x + y) ** 5 - (x + y) ** 4 + sp.log(1 + x**2) * sp.pi,
]


def _casadi_function(expr):
    xs, ys = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function("f", [xs, ys], [to_casadi(sp.Matrix([expr]), {x: xs, y: ys})])


@pytest.mark.parametrize("expr", EXPRESSIONS, ids=range(len(EXPRESSIONS)))
@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(-3, 3, allow_nan=False).filter(lambda v: abs(v) > 1e-6),
    b=st.floats(-3, 3, allow_nan=False).filter(lambda v: abs(v) > 1e-6),
)
def test_translation_matches_sympy(expr, a, b):
    expected = complex(expr.subs({x: a, y: b}).evalf(30))
    got = float(_casadi_function(expr)(a, b))
    assert abs(expected.imag) < 1e-12
    assert math.isclose(got, expected.real, rel_tol=1e-10, abs_tol=1e-10)


def test_sign_and_heaviside_at_zero_follow_sympy():
    f = _casadi_function(sp.sign(x) + 10 * sp.Heaviside(y))
    assert float(f(0.0, 0.0)) == pytest.approx(float(sp.sign(0) + 10 * sp.Heaviside(0)))


def test_fractional_power_of_negative_base_is_nan_like_sympy_is_not_real():
    f = _casadi_function(x ** sp.Rational(3, 2))
    assert math.isnan(float(f(-2.0, 0.0)))
    assert float(f(4.0, 0.0)) == pytest.approx(8.0)


def test_piecewise_without_default_is_nan_outside_its_conditions():
    f = _casadi_function(sp.Piecewise((x, x > 0)))
    assert math.isnan(float(f(-1.0, 0.0)))


def test_matrix_shape_is_kept():
    xs, ys = ca.SX.sym("x"), ca.SX.sym("y")
    out = to_casadi(sp.Matrix([[x, y, 1], [0, x * y, 2]]), {x: xs, y: ys})
    assert out.shape == (2, 3)
    f = ca.Function("f", [xs, ys], [out])
    np.testing.assert_allclose(np.array(f(2.0, 3.0)), [[2, 3, 1], [0, 6, 2]])


@pytest.mark.parametrize(
    "expr, needle",
    [
        (sp.gamma(x), "gamma"),
        (sp.Function("friction")(x), "friction"),
        (x + sp.Symbol("z"), "free symbol z"),
        (sp.I * x, "complex"),
    ],
)
def test_untranslatable_expressions_raise_our_error(expr, needle):
    with pytest.raises(UnsupportedExpressionError, match=needle):
        _casadi_function(expr)
