"""The general reduction (SPEC section 1) on the Lagrangian models, and its bad-input errors."""

from __future__ import annotations

import pytest
import sympy as sp

from switchpot import models
from switchpot.models.core import NonholonomicModel, reduce_lagrangian
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from tests.conftest import symbolic_model

LAGRANGIAN_MODELS = ["unicycle", "tricycle", "wheeled_pendulum"]


@pytest.mark.parametrize("name", LAGRANGIAN_MODELS)
def test_mdot_minus_2c_is_skew_symmetric(name):
    """(2.6): z^T (Mdot - 2C) z = 0 for every z, i.e. N + N^T = 0 identically."""
    model = symbolic_model(name)
    assert isinstance(model, NonholonomicModel)
    Mdot = sp.zeros(model.n, model.n)
    for qi, qdi in zip(model.coordinates, model.velocities, strict=True):
        Mdot += model.M.diff(qi) * qdi
    N = Mdot - 2 * model.C
    assert (N + N.T).applyfunc(sp.expand) == sp.zeros(model.n, model.n)
    # and C is not trivially zero where M depends on q (the check has teeth)
    if any(model.M.diff(q) != sp.zeros(model.n, model.n) for q in model.coordinates):
        assert model.C != sp.zeros(model.n, model.n)


def test_unicycle_B_matches_spec():
    model = symbolic_model("unicycle")
    rw, bw = sp.Symbol("rw", positive=True), sp.Symbol("bw", positive=True)
    expected = rw / 2 * sp.Matrix([[1, 1 / bw], [1, -1 / bw]])
    assert (model.B - expected).applyfunc(sp.simplify) == sp.zeros(2, 2)


def test_unicycle_reduced_inertia_and_zero_drift():
    model = symbolic_model("unicycle")
    m, Iz = sp.Symbol("m", positive=True), sp.Symbol("Iz", positive=True)
    assert model.STMS == sp.Matrix([[m, 0], [0, Iz]])
    assert model.bias == sp.zeros(2, 1)


def test_tricycle_E_is_eq_2_21():
    model = symbolic_model("tricycle")
    th = sp.Symbol("theta", real=True)
    r = sp.Symbol("r", positive=True)
    expected = sp.Matrix([[0, sp.cos(th) / r], [0, sp.sin(th) / r], [0, 0], [1, 0]])
    assert (model.E - expected).applyfunc(sp.simplify) == sp.zeros(4, 2)


def test_tricycle_null_space_is_checked_against_constraints():
    model = symbolic_model("tricycle")
    assert (model.A * model.S).applyfunc(sp.simplify) == sp.zeros(2, 2)


def test_null_space_is_computed_when_not_given():
    """Same unicycle without S: the computed S spans the same space (A S = 0, rank 2)."""
    x, y, th = sp.symbols("xc yc theta", real=True)
    v, w = sp.symbols("v thetadot", real=True)
    tr, tl = sp.symbols("tau_r tau_l", real=True)
    m, Iz, rw, bw, Ri = sp.symbols("m Iz rw bw Ri", positive=True)
    xd, yd, thd = sp.symbols("xc_dot yc_dot theta_dot", real=True)
    A = sp.Matrix([[sp.sin(th), -sp.cos(th), 0]])
    model = reduce_lagrangian(
        "unicycle_noS",
        (x, y, th),
        velocities=(xd, yd, thd),
        lagrangian=m * (xd**2 + yd**2) / 2 + Iz * thd**2 / 2,
        constraints=A,
        speeds=(v, w),
        inputs=(tr, tl),
        input_map=sp.Matrix([[1, 1], [0, 0], [bw, -bw]]) / rw,
        parameters=UNICYCLE_TABLE_3_1,
        parameter_symbols=(m, Iz, rw, bw, Ri),
    )
    assert (A * model.S).applyfunc(sp.simplify) == sp.zeros(1, 2)
    assert model.S.rank(simplify=True) == 2


# -- bad input ----------------------------------------------------------------------------------


def test_unknown_model_lists_known_ones():
    with pytest.raises(models.UnknownModelError) as err:
        models.get("hovercraft")
    assert "unicycle" in str(err.value) and "helicopter" in str(err.value)
    assert isinstance(err.value, ValueError)


@pytest.mark.parametrize(
    "name, override",
    [
        ("unicycle", {"m": -1.0}),
        ("unicycle", {"Iz": 0.0}),
        ("unicycle", {"rw": -0.1}),
        ("tricycle", {"r": 0.0}),
        ("wheeled_pendulum", {"Mb": -35.0}),
        ("wheeled_pendulum", {"R": 0.0}),
        ("unicycle", {"m": float("nan")}),
    ],
)
def test_nonpositive_physical_parameters_are_refused(name, override):
    with pytest.raises(models.InvalidParameterError) as err:
        models.get(name, **override)
    assert next(iter(override)) in str(err.value)


def test_unknown_parameter_name_is_refused():
    with pytest.raises(models.InvalidParameterError, match="known parameters"):
        models.get("unicycle", mass=3.0)


def _unicycle_pieces():
    x, y, th = sp.symbols("xc yc theta", real=True)
    xd, yd, thd = sp.symbols("xc_dot yc_dot theta_dot", real=True)
    m, Iz, rw, bw, Ri = sp.symbols("m Iz rw bw Ri", positive=True)
    return dict(
        name="broken",
        coordinates=(x, y, th),
        velocities=(xd, yd, thd),
        lagrangian=m * (xd**2 + yd**2) / 2 + Iz * thd**2 / 2,
        speeds=sp.symbols("v thetadot", real=True),
        inputs=sp.symbols("tau_r tau_l", real=True),
        input_map=sp.Matrix([[sp.cos(th), sp.cos(th)], [sp.sin(th), sp.sin(th)], [bw, -bw]]) / rw,
        parameters=UNICYCLE_TABLE_3_1,
        parameter_symbols=(m, Iz, rw, bw, Ri),
    ), (x, y, th)


def test_rank_deficient_constraints_are_refused():
    pieces, (x, y, th) = _unicycle_pieces()
    row = [sp.sin(th), -sp.cos(th), 0]
    with pytest.raises(models.ModelDefinitionError, match="rank"):
        reduce_lagrangian(**pieces, constraints=sp.Matrix([row, [2 * r for r in row]]))


def test_wrong_null_space_is_refused():
    pieces, (x, y, th) = _unicycle_pieces()
    A = sp.Matrix([[sp.sin(th), -sp.cos(th), 0]])
    wrong_S = sp.Matrix([[sp.sin(th), 0], [sp.cos(th), 0], [0, 1]])
    with pytest.raises(models.ModelDefinitionError, match="not a null space"):
        reduce_lagrangian(**pieces, constraints=A, null_space=wrong_S)


def test_singular_input_matrix_is_refused_for_B():
    pieces, (x, y, th) = _unicycle_pieces()
    rw = sp.Symbol("rw", positive=True)
    pieces["input_map"] = (
        sp.Matrix([[sp.cos(th), sp.cos(th)], [sp.sin(th), sp.sin(th)], [0, 0]]) / rw
    )
    model = reduce_lagrangian(**pieces, constraints=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]))
    with pytest.raises(models.SingularInputMatrixError, match="identically zero"):
        _ = model.B


def test_underactuated_model_has_no_B():
    with pytest.raises(models.SingularInputMatrixError, match="not square"):
        _ = symbolic_model("wheeled_pendulum").B


def test_lagrangian_with_gyroscopic_term_is_refused():
    pieces, (x, y, th) = _unicycle_pieces()
    xd = pieces["velocities"][0]
    pieces["lagrangian"] = pieces["lagrangian"] + 3 * xd * x
    model = reduce_lagrangian(**pieces, constraints=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]))
    with pytest.raises(models.ModelDefinitionError, match="linear in qdot"):
        _ = model.M


def test_missing_pieces_are_refused():
    pieces, _ = _unicycle_pieces()
    with pytest.raises(models.ModelDefinitionError, match="constraints"):
        reduce_lagrangian(**pieces)
