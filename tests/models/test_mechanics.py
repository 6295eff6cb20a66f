"""The adapters from ``sympy.physics.mechanics`` (:mod:`switchpot.models.mechanics`) against
:func:`reduce_lagrangian`, and their bad-input errors.

The unicycle and the tricycle are set up here from scratch with frames, points, rigid bodies,
the no-slip constraints of the wheels' contact points and the wheel torques as loads, once for
``LagrangesMethod`` (velocities in ``qdot``) and once for ``KanesMethod`` (body-frame speeds,
the dependent ones solved from the constraints). The tricycle keeps its wheel angles as
coordinates (cyclic in the model), so its wheel spin comes from rolling constraints rather than
from the substituted rolling relations of :mod:`switchpot.models.tricycle`. The reduced
dynamics ``xdot = f(x, u)`` of each adapter's model must equal those of the built-in model
(compiled), numerically at random states and inputs; a wrong sign in a load must be caught by
the same comparison.
"""

from __future__ import annotations

import dataclasses
import functools
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me

from switchpot import codegen
from switchpot.errors import ModelDefinitionError
from switchpot.models.core import NonholonomicModel
from switchpot.models.mechanics import from_kanes_method, from_lagranges_method
from switchpot.models.parameters import PhysicalParameters
from switchpot.models.tricycle import TRICYCLE_DEFAULT
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from tests.conftest import compiled_model, symbolic_model

REPO = Path(__file__).resolve().parents[2]
SAMPLES = 20
RTOL = 1e-9


# -- the comparison ------------------------------------------------------------------------------


def _numeric_rhs(model: NonholonomicModel):
    """``(x, u) -> xdot`` of ``model`` by lambdify of its implicit form ``W xdot = F``, with
    the default parameters (independent of :mod:`codegen`)."""
    W, F = (m.xreplace(model.parameter_values) for m in model.implicit_form())
    args = [list(model.state), list(model.inputs)]
    W, F = sp.lambdify(args, W, "numpy", cse=True), sp.lambdify(args, F, "numpy", cse=True)
    return lambda x, u: np.linalg.solve(
        np.asarray(W(x, u), float), np.asarray(F(x, u), float).ravel()
    )


def _random_points(name: str, count: int = SAMPLES, seed: int = 13):
    """``count`` states and inputs of the built-in model ``name`` (headings over a full turn,
    steering inside +-1 rad)."""
    rng = np.random.default_rng(seed)
    names = compiled_model(name).state_names
    for _ in range(count):
        x = rng.uniform(-1.0, 1.0, len(names))
        x[names.index("theta")] = rng.uniform(-np.pi, np.pi)
        yield x, rng.uniform(-2.0, 2.0, 2)


def _worst_relative_error(model: NonholonomicModel, name: str) -> float:
    """Largest ``|f_model - f_builtin| / max(1, |f_builtin|)`` over the random points."""
    reference = compiled_model(name)
    assert model.state_names == reference.state_names
    assert model.input_names == reference.input_names
    ours = _numeric_rhs(model)
    worst = 0.0
    for x, u in _random_points(name):
        want = np.asarray(reference.dynamics(x, u), float).ravel()
        got = ours(x, u)
        worst = max(worst, float(np.max(np.abs(got - want)) / max(1.0, np.max(np.abs(want)))))
    return worst


# -- the unicycle ----------------------------------------------------------------------------------

XC, YC, TH = me.dynamicsymbols("xc yc theta")
TAU_R, TAU_L = sp.symbols("tau_r tau_l", real=True)
M, IZ, RW, BW = sp.symbols("m Iz rw bw", positive=True)
V_, W_ = sp.symbols("v thetadot", real=True)
UNICYCLE_S = sp.Matrix([[sp.cos(TH), 0], [sp.sin(TH), 0], [0, 1]])


def _unicycle_loads(C: me.Point, V: me.ReferenceFrame, N: me.ReferenceFrame, sign: int = 1):
    """Ground forces ``tau / rw`` along the heading at the wheels (massless wheels), the right
    one at ``-bw y_V``; ``sign=-1`` flips the right wheel's (the deliberate mistake)."""
    right, left = C.locatenew("Pr", -BW * V.y), C.locatenew("Pl", BW * V.y)
    right.v2pt_theory(C, N, V)
    left.v2pt_theory(C, N, V)
    return [(right, sign * TAU_R / RW * V.x), (left, TAU_L / RW * V.x)]


def _unicycle_lagrange(
    sign: int = 1, *, form: bool = True, potential: sp.Expr = 0, extra_loads=None, **overrides
) -> me.LagrangesMethod:
    """The unicycle by ``LagrangesMethod``; ``potential`` is subtracted from its Lagrangian,
    ``extra_loads(C, N)`` adds loads at its centre ``C``."""
    N = me.ReferenceFrame("N")
    V = N.orientnew("V", "Axis", (TH, N.z))
    C = me.Point("C")
    C.set_vel(N, XC.diff() * N.x + YC.diff() * N.y)
    robot = me.RigidBody("robot", C, V, M, (me.inertia(V, 0, 0, IZ), C))
    loads = _unicycle_loads(C, V, N, sign) + (extra_loads(C, N) if extra_loads else [])
    options = dict(frame=N, forcelist=loads, nonhol_coneqs=[C.vel(N).dot(V.y)])
    options.update(overrides)
    method = me.LagrangesMethod(me.Lagrangian(N, robot) - potential, [XC, YC, TH], **options)
    if form:
        method.form_lagranges_equations()
    return method


def _unicycle_kane_parts(offset: sp.Expr = 0, lateral: bool = True):
    """Frames, bodies and kinematics of a Kane unicycle with speeds ``v`` (forward), ``s``
    (lateral, dependent: ``s = 0``) and ``thetadot``; its centre of mass ``offset`` ahead of
    the axle. ``lateral=False`` writes the axle's velocity without ``s`` (the constraint built
    into the velocity: the mistake :func:`from_kanes_method`'s check exists for)."""
    v, s, w = me.dynamicsymbols("v s thetadot")
    N = me.ReferenceFrame("N")
    V = N.orientnew("V", "Axis", (TH, N.z))
    V.set_ang_vel(N, w * N.z)
    O = me.Point("O")
    O.set_vel(N, v * V.x + (s * V.y if lateral else 0))
    C = O.locatenew("C", offset * V.x)
    C.v2pt_theory(O, N, V)
    robot = me.RigidBody("robot", C, V, M, (me.inertia(V, 0, 0, IZ), C))
    kd = [
        XC.diff() - (v * sp.cos(TH) - s * sp.sin(TH)),
        YC.diff() - (v * sp.sin(TH) + s * sp.cos(TH)),
        TH.diff() - w,
    ]
    return N, V, O, robot, (v, s, w), kd


def _unicycle_kane(sign: int = 1, **overrides) -> me.KanesMethod:
    N, V, O, robot, (v, s, w), kd = _unicycle_kane_parts()
    options = dict(kd_eqs=kd, u_dependent=[s], velocity_constraints=[O.vel(N).dot(V.y)])
    options.update(overrides)
    method = me.KanesMethod(N, [XC, YC, TH], [v, w], **options)
    method.kanes_equations([robot], _unicycle_loads(O, V, N, sign))
    return method


UNICYCLE = dict(name="unicycle", inputs=(TAU_R, TAU_L), parameters=UNICYCLE_TABLE_3_1)


# -- the tricycle ----------------------------------------------------------------------------------

TRI_Q = me.dynamicsymbols("x y theta beta phi_l phi_r phi_f")
X, Y, TTH, BE, PHL, PHR, PHF = TRI_Q
TAU_S, TAU_M = sp.symbols("tau_s tau_m", real=True)
MP, IP, MW, IW, ID, JS, R, B, L, D = sp.symbols("mp Ip mw Iw Id Js r b l d", positive=True)


def _tricycle_parts(N: me.ReferenceFrame, O: me.Point, V: me.ReferenceFrame, sign: int = 1):
    """Bodies, loads and no-slip constraints of the back-driven tricycle, given its frame ``V``
    and the rear-axle midpoint ``O``: the frame's centre of mass ``d`` ahead of ``O``, rear wheels
    at ``O -+ b y_V``, the steered front wheel at ``O + l x_V``, each wheel a rigid body with spin
    inertia ``Iw`` and diametral inertia ``Id``. The steering torque acts between fork and frame,
    the drive torque through a differential, half to each rear wheel, reacting on the frame. The
    steering servo's reflected inertia ``Js`` turns with the steering rate ``betadot`` (a rotor
    with ``1/2 Js betadot^2`` of kinetic energy, as in the built-in model)."""
    F = V.orientnew("F", "Axis", (BE, V.z))
    wheels = {
        "l": (O.locatenew("Pl", B * V.y), V.orientnew("Wl", "Axis", (PHL, V.y))),
        "r": (O.locatenew("Pr", -B * V.y), V.orientnew("Wr", "Axis", (PHR, V.y))),
        "f": (O.locatenew("Pf", L * V.x), F.orientnew("Wf", "Axis", (PHF, F.y))),
    }
    C = O.locatenew("C", D * V.x)
    C.v2pt_theory(O, N, V)
    bodies = [me.RigidBody("frame", C, V, MP, (me.inertia(V, 0, 0, IP), C))]
    servo = N.orientnew("Servo", "Axis", (BE, N.z))  # angular velocity betadot: the geared rotor
    bodies.append(me.RigidBody("servo", O, servo, 0, (me.inertia(servo, 0, 0, JS), O)))
    contact = {}
    for key, (centre, wheel) in wheels.items():
        centre.v2pt_theory(O, N, V)
        contact[key] = centre.locatenew(f"K{key}", -R * N.z)
        contact[key].v2pt_theory(centre, N, wheel)
        inertia = (me.inertia(wheel, ID, IW, ID), centre)
        bodies.append(me.RigidBody(f"wheel_{key}", centre, wheel, MW, inertia))
    Wl, Wr = wheels["l"][1], wheels["r"][1]
    loads = [
        (F, sign * TAU_S * V.z), (V, -sign * TAU_S * V.z),
        (Wl, TAU_M / 2 * V.y), (Wr, TAU_M / 2 * V.y), (V, -TAU_M * V.y),
    ]
    slip = [
        contact["l"].vel(N).dot(V.x),
        contact["r"].vel(N).dot(V.x),
        contact["l"].vel(N).dot(V.y),  # the right wheel's lateral slip is the same
        contact["f"].vel(N).dot(F.x),
        contact["f"].vel(N).dot(F.y),
    ]
    return bodies, loads, slip


def _tricycle_lagrange() -> me.LagrangesMethod:
    N = me.ReferenceFrame("N")
    V = N.orientnew("V", "Axis", (TTH, N.z))
    O = me.Point("O")
    O.set_vel(N, X.diff() * N.x + Y.diff() * N.y)
    bodies, loads, slip = _tricycle_parts(N, O, V)
    # equations not formed: the comparison with the built-in model is the check here
    return me.LagrangesMethod(
        me.Lagrangian(N, *bodies), TRI_Q, frame=N, forcelist=loads, nonhol_coneqs=slip
    )


#: qdot = S(q) [v, betadot] on the tricycle's constraints, wheel spins included
TRICYCLE_S = sp.Matrix(
    [
        [sp.cos(TTH), 0],
        [sp.sin(TTH), 0],
        [sp.tan(BE) / L, 0],
        [0, 1],
        [(1 - B * sp.tan(BE) / L) / R, 0],
        [(1 + B * sp.tan(BE) / L) / R, 0],
        [1 / (R * sp.cos(BE)), 0],
    ]
)


def _tricycle_kane() -> me.KanesMethod:
    v, betadot, s, w, wl, wr, wf = me.dynamicsymbols("v betadot s w w_l w_r w_f")
    N = me.ReferenceFrame("N")
    V = N.orientnew("V", "Axis", (TTH, N.z))
    V.set_ang_vel(N, w * N.z)
    O = me.Point("O")
    O.set_vel(N, v * V.x + s * V.y)
    bodies, loads, slip = _tricycle_parts(N, O, V)
    kd = [
        X.diff() - (v * sp.cos(TTH) - s * sp.sin(TTH)),
        Y.diff() - (v * sp.sin(TTH) + s * sp.cos(TTH)),
        TTH.diff() - w, BE.diff() - betadot,
        PHL.diff() - wl, PHR.diff() - wr, PHF.diff() - wf,
    ]
    method = me.KanesMethod(
        N, TRI_Q, [v, betadot], kd_eqs=kd, u_dependent=[s, w, wl, wr, wf],
        velocity_constraints=slip,
    )
    method.kanes_equations(bodies, loads)
    return method


TRICYCLE = dict(
    name="tricycle", inputs=(TAU_S, TAU_M), parameters=TRICYCLE_DEFAULT, cyclic=(PHL, PHR, PHF)
)


# -- the models, built once ------------------------------------------------------------------------


@functools.cache
def _adapted(vehicle: str, method: str, sign: int = 1) -> NonholonomicModel:
    if vehicle == "unicycle" and method == "lagrange":
        return from_lagranges_method(
            _unicycle_lagrange(sign), speeds=(V_, W_), null_space=UNICYCLE_S, **UNICYCLE
        )
    if vehicle == "unicycle":
        return from_kanes_method(_unicycle_kane(sign), **UNICYCLE)
    assert sign == 1
    if method == "lagrange":
        speeds = sp.symbols("v betadot", real=True)
        return from_lagranges_method(
            _tricycle_lagrange(), speeds=speeds, null_space=TRICYCLE_S, **TRICYCLE
        )
    return from_kanes_method(_tricycle_kane(), **TRICYCLE)


# -- agreement with reduce_lagrangian --------------------------------------------------------------


@pytest.mark.parametrize("vehicle", ["unicycle", "tricycle"])
@pytest.mark.parametrize("method", ["lagrange", "kane"])
def test_reduced_dynamics_equal_the_builtin_model(vehicle, method):
    model = _adapted(vehicle, method)
    assert isinstance(model, NonholonomicModel)
    assert _worst_relative_error(model, vehicle) < RTOL


@pytest.mark.parametrize("method", ["lagrange", "kane"])
def test_a_wrong_sign_in_a_load_is_caught_by_the_same_comparison(method):
    # the method's own equations carry the same mistake, so the adapter's check passes
    assert _worst_relative_error(_adapted("unicycle", method, sign=-1), "unicycle") > 1e-2


def test_kanes_tricycle_kinematics_and_input_map():
    """Kane's tricycle: S solved from the kinematics and constraints is the one written by
    hand for Lagrange, S^T E equals the built-in model's (from (2.20)-(2.21)), the wheel angles
    are cyclic."""
    model = _adapted("tricycle", "kane")
    plain = {qi: sp.Symbol(qi.func.__name__, real=True) for qi in TRI_Q}
    assert (model.S - TRICYCLE_S.xreplace(plain)).applyfunc(sp.simplify) == sp.zeros(7, 2)
    builtin = symbolic_model("tricycle")
    assert (model.STE - builtin.STE).applyfunc(sp.simplify) == sp.zeros(2, 2)
    assert model.cyclic == tuple(plain[q] for q in (PHL, PHR, PHF))


def test_adapted_model_compiles_like_a_builtin(tmp_path):
    compiled = codegen.compile(_adapted("unicycle", "kane"), cache_dir=tmp_path)
    builtin = compiled_model("unicycle")
    assert compiled.state_names == builtin.state_names
    for x, u in _random_points("unicycle", count=5):
        np.testing.assert_allclose(
            np.asarray(compiled.dynamics(x, u), float),
            np.asarray(builtin.dynamics(x, u), float),
            rtol=RTOL, atol=1e-12,
        )
    np.testing.assert_allclose(
        np.asarray(compiled.B([0.1, 0.2, 0.3]), float),
        np.asarray(builtin.B([0.1, 0.2, 0.3]), float),
        rtol=RTOL,
    )


# -- what the adapters read besides inputs: loads free of them ---------------------------------


@dataclasses.dataclass(frozen=True)
class InclineParameters(PhysicalParameters):
    """A unicycle on a slope: ``g_x`` [m/s^2] is gravity's component along ``-x`` of N."""

    positive = ("m", "Iz", "rw", "bw", "g_x")
    m: float = 18.2
    Iz: float = 0.39375
    rw: float = 0.0825
    bw: float = 0.1624
    g_x: float = 1.7


G_X = sp.Symbol("g_x", positive=True)


def test_gravity_as_a_load_becomes_the_potential():
    """A slope as a load (Kane, Lagrange) or in the Lagrangian gives U = m g_x xc."""
    N, V, O, robot, (v, s, w), kd = _unicycle_kane_parts()
    kane = me.KanesMethod(
        N, [XC, YC, TH], [v, w], kd_eqs=kd, u_dependent=[s],
        velocity_constraints=[O.vel(N).dot(V.y)],
    )
    kane.kanes_equations([robot], [*_unicycle_loads(O, V, N), (O, -M * G_X * N.x)])
    common = dict(name="incline", inputs=(TAU_R, TAU_L), parameters=InclineParameters())
    lagrange = dict(speeds=(V_, W_), null_space=UNICYCLE_S, **common)
    models = [
        from_kanes_method(kane, **common),  # check=True: against Kane's own equations
        from_lagranges_method(_unicycle_lagrange(potential=M * G_X * XC), **lagrange),
        from_lagranges_method(
            _unicycle_lagrange(extra_loads=lambda C, N: [(C, -M * G_X * N.x)]), **lagrange
        ),
    ]
    xc, th = sp.symbols("xc theta", real=True)
    for model in models:
        assert sp.simplify(model.U - M * G_X * xc) == 0
        assert (model.bias - sp.Matrix([M * G_X * sp.cos(th), 0])).applyfunc(
            sp.simplify
        ) == sp.zeros(2, 1)


# -- the Kane check ------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class OffsetParameters(PhysicalParameters):
    """A unicycle whose centre of mass is ``d`` [m] ahead of the axle."""

    positive = ("m", "Iz", "rw", "bw", "d")
    m: float = 18.2
    Iz: float = 0.39375
    rw: float = 0.0825
    bw: float = 0.1624
    d: float = 0.1


def _offset_kane(lateral: bool) -> me.KanesMethod:
    N, V, O, robot, (v, s, w), kd = _unicycle_kane_parts(offset=sp.Symbol("d", positive=True),
                                                          lateral=lateral)
    kane = me.KanesMethod(
        N, [XC, YC, TH], [v, w], kd_eqs=kd, u_dependent=[s],
        velocity_constraints=[O.vel(N).dot(V.y) if lateral else s],
    )
    kane.kanes_equations([robot], _unicycle_loads(O, V, N))
    return kane


def test_kane_check_catches_velocities_written_on_the_constraint():
    """With the centre of mass ahead of the axle, the kinetic energy on the constraint loses
    the centripetal coupling -m d thetadot^2 (see models/tricycle.py); Kane's own equations do
    not, and the check sees the difference."""
    common = dict(name="offset", inputs=(TAU_R, TAU_L), parameters=OffsetParameters())
    model = from_kanes_method(_offset_kane(lateral=True), **common)
    m, d = M, sp.Symbol("d", positive=True)
    w = sp.Symbol("thetadot", real=True)
    assert sp.simplify(model.bias[0] + m * d * w**2) == 0  # m (vdot - d thetadot^2) = F
    with pytest.raises(ModelDefinitionError, match="every speed"):
        from_kanes_method(_offset_kane(lateral=False), **common)


# -- bad input -------------------------------------------------------------------------------------

LAGRANGE = dict(speeds=(V_, W_), null_space=UNICYCLE_S, check=False, **UNICYCLE)
KANE = dict(check=False, **UNICYCLE)


def test_a_lagranges_method_without_nonholonomic_constraints_is_refused():
    with pytest.raises(ModelDefinitionError, match="no nonholonomic constraints.*nonhol_coneqs"):
        from_lagranges_method(_unicycle_lagrange(form=False, nonhol_coneqs=None), **LAGRANGE)


def test_holonomic_constraints_are_refused():
    method = _unicycle_lagrange(form=False, hol_coneqs=[XC - YC])
    with pytest.raises(ModelDefinitionError, match="holonomic constraints"):
        from_lagranges_method(method, **LAGRANGE)


def test_a_kanes_method_without_dependent_speeds_is_refused():
    N, V, O, robot, (v, s, w), kd = _unicycle_kane_parts()
    method = me.KanesMethod(N, [XC, YC, TH], [v, s, w], kd_eqs=kd)
    with pytest.raises(ModelDefinitionError, match="no nonholonomic constraints.*u_dependent"):
        from_kanes_method(method, bodies=[robot], loads=_unicycle_loads(O, V, N), **KANE)


def test_constraints_built_into_kanes_kinematics_are_refused():
    """Two speeds for three coordinates: the unconstrained kinetic energy is not there."""
    N, V, O, robot, (v, s, w), _ = _unicycle_kane_parts(lateral=False)
    kd = [XC.diff() - v * sp.cos(TH), YC.diff() - v * sp.sin(TH), TH.diff() - w]
    method = me.KanesMethod(N, [XC, YC, TH], [v, w], kd_eqs=kd)
    method.kanes_equations([robot], _unicycle_loads(O, V, N))
    with pytest.raises(ModelDefinitionError, match="2 speeds for 3 coordinates"):
        from_kanes_method(method, **KANE)


def test_the_wrong_method_type_is_refused():
    with pytest.raises(ModelDefinitionError, match="use from_lagranges_method"):
        from_kanes_method(_unicycle_lagrange(form=False), **KANE)
    with pytest.raises(ModelDefinitionError, match="use from_kanes_method"):
        from_lagranges_method(_unicycle_kane(), **LAGRANGE)


def test_an_input_missing_from_inputs_is_named():
    with pytest.raises(ModelDefinitionError, match=r"\[tau_l\].*add them to `inputs`"):
        from_lagranges_method(_unicycle_lagrange(), **{**LAGRANGE, "inputs": (TAU_R,)})
    tau = me.dynamicsymbols("tau_r tau_l")
    method = _unicycle_kane()
    loads = [(point, vec.subs({TAU_R: tau[0], TAU_L: tau[1]})) for point, vec in method.loads]
    with pytest.raises(ModelDefinitionError, match=r"dynamic symbol\(s\) \['tau_l\(t\)'\]"):
        from_kanes_method(method, **{**KANE, "loads": loads, "inputs": (tau[0],)})
    # declared as dynamic symbols they become the model's plain inputs
    model = from_kanes_method(method, **{**KANE, "loads": loads, "inputs": tau})
    assert model.input_names == ("tau_r", "tau_l")


def test_an_input_that_drives_nothing_is_refused():
    extra = sp.Symbol("tau_x", real=True)
    with pytest.raises(ModelDefinitionError, match=r"\[tau_x\] appear in no load"):
        from_kanes_method(_unicycle_kane(), **{**KANE, "inputs": (TAU_R, TAU_L, extra)})


def test_an_input_map_of_the_wrong_width_is_refused():
    method = _unicycle_lagrange(form=False, forcelist=None)
    E = sp.Matrix([sp.cos(TH), sp.sin(TH), BW]) / RW
    with pytest.raises(ModelDefinitionError, match=r"shape \(3, 1\).*2 inputs"):
        from_lagranges_method(method, **{**LAGRANGE, "input_map": E})
    model = from_lagranges_method(method, **{**LAGRANGE, "input_map": E.row_join(-E)})
    assert model.E.shape == (3, 2)


def test_inputs_both_in_loads_and_in_an_input_map_are_refused():
    E = sp.Matrix([[1, 1], [0, 0], [0, 0]])
    with pytest.raises(ModelDefinitionError, match="both in the loads and in `input_map`"):
        from_lagranges_method(_unicycle_lagrange(), **{**LAGRANGE, "input_map": E})


def test_a_null_space_that_does_not_annihilate_the_constraints_is_refused():
    wrong = sp.Matrix([[sp.sin(TH), 0], [sp.cos(TH), 0], [0, 1]])
    with pytest.raises(ModelDefinitionError, match="not a null space"):
        from_lagranges_method(_unicycle_lagrange(), **{**LAGRANGE, "null_space": wrong})


def test_a_wrong_number_of_speeds_is_refused():
    with pytest.raises(ModelDefinitionError, match=r"1 speeds .* n - k = 3 - 1 = 2"):
        from_lagranges_method(_unicycle_lagrange(), **{**LAGRANGE, "speeds": (V_,)})


def test_constraints_not_linear_in_qdot_are_refused():
    method = _unicycle_lagrange(form=False, nonhol_coneqs=[XC.diff() ** 2 - 1])
    with pytest.raises(ModelDefinitionError, match="A\\(q\\) qdot = 0"):
        from_lagranges_method(method, **LAGRANGE)


def test_velocity_dependent_and_non_conservative_loads_are_refused():
    damped = _unicycle_lagrange(form=False, extra_loads=lambda C, N: [(C, -0.5 * C.vel(N))])
    with pytest.raises(ModelDefinitionError, match="friction and damping"):
        from_lagranges_method(damped, **LAGRANGE)
    curl = _unicycle_lagrange(form=False, extra_loads=lambda C, N: [(C, 0.3 * YC * N.x)])
    with pytest.raises(ModelDefinitionError, match="not the gradient of a potential"):
        from_lagranges_method(curl, **LAGRANGE)


def test_loads_not_linear_in_the_inputs_are_refused():
    method = _unicycle_kane()
    point, vector = method.loads[0]
    loads = [(point, vector * TAU_R), *method.loads[1:]]
    with pytest.raises(ModelDefinitionError, match="not linear in the inputs"):
        from_kanes_method(method, **{**KANE, "loads": loads})


def test_a_parameter_symbol_with_other_assumptions_is_named():
    m_plain = sp.Symbol("m")  # the method's m; the model's default symbol is positive
    method = _unicycle_lagrange(form=False, potential=0)
    method._L = method._L.subs(M, m_plain)
    symbols = (M, IZ, RW, BW, sp.Symbol("Ri", positive=True))
    with pytest.raises(ModelDefinitionError, match="share a name .* assumptions"):
        from_lagranges_method(method, **{**LAGRANGE, "parameter_symbols": symbols})
    # by default the method's own symbol named m is taken
    assert m_plain in from_lagranges_method(method, **LAGRANGE).parameter_symbols


def test_a_symbol_that_is_no_parameter_is_named():
    c = sp.Symbol("c", positive=True)
    method = _unicycle_lagrange(form=False, potential=c * XC)
    with pytest.raises(ModelDefinitionError, match=r"\[c\] .* neither coordinates"):
        from_lagranges_method(method, **LAGRANGE)


def test_a_gyroscopic_lagrangian_is_refused():
    method = _unicycle_lagrange(form=False, potential=-3 * XC * YC.diff())
    with pytest.raises(ModelDefinitionError, match="terms linear in qdot"):
        from_lagranges_method(method, **LAGRANGE)


def test_the_documented_example_runs(tmp_path, monkeypatch, capsys):
    text = (REPO / "docs" / "ADDING_A_VEHICLE.md").read_text()
    section = text.split("## From sympy.physics.mechanics", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.setenv("SWITCHPOT_CACHE_DIR", str(tmp_path))
    exec(compile(code, "ADDING_A_VEHICLE.md", "exec"), {})
    assert "('xc', 'yc', 'theta', 'v', 'thetadot')" in capsys.readouterr().out
