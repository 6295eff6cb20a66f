"""Hover-mode helicopter (SPEC section 8): the compiled equations, their structure, the hover
trim of Fig. 5.4, and the dissertation's surviving closed forms (5.30)-(5.32)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from switchpot import codegen, models
from switchpot.models.helicopter import HELICOPTER_TABLE_5_1, HelicopterModel
from switchpot.vehicles.helicopter import HoverTrim, TrimError, hover_trim
from tests.conftest import compiled_model, symbolic_model

P = HELICOPTER_TABLE_5_1
E2, E3 = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
LM = np.array([P.lm1, P.lm2, P.lm3])
LT = np.array([P.lt1, P.lt2, P.lt3])
IM = np.diag([P.Ixx, P.Iyy, P.Izz])


# -- an independent numpy implementation of SPEC section 8 --------------------------------------
def np_G(a: float, b: float) -> np.ndarray:
    return np.array([-np.sin(a) * np.cos(b), np.sin(b), -np.cos(a) * np.cos(b)])


def np_Q(Tm: float, Tt: float) -> tuple[float, float]:
    return P.CQm * abs(Tm) ** 1.5 + P.DQm, P.CQt * abs(Tt) ** 1.5 + P.DQt


def np_force_torque(u: np.ndarray, G: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    Tm, Tt, a, b = u
    G = np_G(a, b) if G is None else G
    Qm, Qt = np_Q(Tm, Tt)
    f_b = abs(Tm) * G + abs(Tt) * E2
    tau_b = abs(Tm) * np.cross(LM, G) + abs(Tt) * np.cross(LT, E2) - Qm * G - Qt * E2
    return f_b, tau_b


def hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def np_dynamics(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    v, R, Om = x[3:6], x[6:15].reshape(3, 3, order="F"), x[15:18]
    f_b, tau_b = np_force_torque(u)
    vdot = P.g * E3 + R @ f_b / P.m
    Rdot = R @ hat(Om)
    wdot = np.linalg.solve(IM, -np.cross(Om, IM @ Om) + tau_b)
    return np.concatenate([v, vdot, Rdot.ravel(order="F"), wdot])


def random_state(rng: np.random.Generator) -> np.ndarray:
    R = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
    return np.concatenate(
        [rng.normal(size=3), rng.normal(size=3), R.ravel(order="F"), rng.normal(size=3)]
    )


def random_input(rng: np.random.Generator) -> np.ndarray:
    # Signs of the thrusts are random on purpose: the model uses |Tm|, |Tt|.
    return np.array(
        [
            rng.choice([-1, 1]) * rng.uniform(0.5, 2.0) * P.m * P.g,
            rng.choice([-1, 1]) * rng.uniform(0.1, 0.5) * P.m * P.g,
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
        ]
    )


def as_np(value) -> np.ndarray:
    return np.asarray(value, dtype=float).squeeze()


# -- model layout and parameters --------------------------------------------------------------
def test_layout_and_table_5_1():
    model = symbolic_model("helicopter")
    assert isinstance(model, HelicopterModel)
    assert model.state_names == (
        "px", "py", "pz", "vx", "vy", "vz",
        "R11", "R21", "R31", "R12", "R22", "R32", "R13", "R23", "R33",
        "wx", "wy", "wz",
    )  # fmt: skip
    assert model.input_names == ("Tm", "Tt", "a", "b")
    assert model.rhs.shape == (18, 1)
    assert P.as_dict() == {
        "m": 4.9, "g": 9.81, "Ixx": 0.142413, "Iyy": 0.271256, "Izz": 0.271492,
        "lm1": 0.015, "lm2": 0.0, "lm3": -0.2943, "lt1": -0.8715, "lt2": 0.0, "lt3": -0.1154,
        "CQm": 0.004452, "CQt": 0.005066, "DQm": 0.6304, "DQt": 0.008488,
    }  # fmt: skip
    compiled = compiled_model("helicopter")
    for name in ("thrust_direction", "body_force", "body_torque", "rotation_rate"):
        assert name in compiled.functions


@pytest.mark.parametrize("override", [{"m": -1.0}, {"Ixx": -0.1}, {"Izz": 0.0}, {"CQm": -1e-3}])
def test_nonpositive_mass_inertia_or_coefficient_is_rejected(override):
    with pytest.raises(models.InvalidParameterError):
        models.get("helicopter", **override)


def test_lever_arms_may_have_either_sign_and_change_the_fingerprint():
    flipped = models.get("helicopter", lm1=-0.015, lt3=0.1154)
    assert flipped.fingerprint() != symbolic_model("helicopter").fingerprint()
    assert models.get("helicopter").fingerprint() == symbolic_model("helicopter").fingerprint()


# -- compiled equations ---------------------------------------------------------------------------
def test_compiled_dynamics_match_numpy_reference(rng):
    compiled = compiled_model("helicopter")
    for _ in range(20):
        x, u = random_state(rng), random_input(rng)
        # A non-orthonormal "R" too: the equations are linear in R, so it must match as well.
        if rng.random() < 0.3:
            x[6:15] = rng.normal(size=9)
        np.testing.assert_allclose(
            as_np(compiled.dynamics(x, u)), np_dynamics(x, u), rtol=1e-12, atol=1e-12
        )


def test_compiled_force_torque_functions_match_numpy_reference(rng):
    compiled = compiled_model("helicopter")
    for _ in range(20):
        u = random_input(rng)
        f_b, tau_b = np_force_torque(u)
        np.testing.assert_allclose(
            as_np(compiled.thrust_direction(u[2:])), np_G(*u[2:]), atol=1e-14
        )
        np.testing.assert_allclose(as_np(compiled.body_force(u)), f_b, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(as_np(compiled.body_torque(u)), tau_b, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(as_np(compiled.rotor_torques(u[:2])), np_Q(*u[:2]), rtol=1e-13)
        G = rng.normal(size=3)  # the *_G variants take G as given, unit or not
        f_G, tau_G = np_force_torque(u, G)
        np.testing.assert_allclose(
            as_np(compiled.body_force_G(u[:2], G)), f_G, rtol=1e-13, atol=1e-12
        )
        np.testing.assert_allclose(
            as_np(compiled.body_torque_G(u[:2], G)), tau_G, rtol=1e-13, atol=1e-12
        )
        x = random_state(rng)
        R, Om = x[6:15].reshape(3, 3, order="F"), x[15:18]
        np.testing.assert_allclose(
            np.asarray(compiled.rotation_rate(x[6:15], Om)), R @ hat(Om), atol=1e-13
        )


def test_rotation_kinematics_preserve_orthonormality(rng):
    """``R' = R S(Omega)`` gives ``d/dt (R^T R) = S^T + S = 0`` on SO(3)."""
    compiled = compiled_model("helicopter")
    for _ in range(20):
        x, u = random_state(rng), random_input(rng)
        R = x[6:15].reshape(3, 3, order="F")
        Rdot = as_np(compiled.dynamics(x, u))[6:15].reshape(3, 3, order="F")
        assert np.abs(Rdot).max() > 1e-3  # not trivially zero
        np.testing.assert_allclose(Rdot.T @ R + R.T @ Rdot, np.zeros((3, 3)), atol=1e-12)


# -- hover trim (Fig. 5.4) ----------------------------------------------------------------------
def test_hover_trim_reproduces_spec_numbers():
    trim = hover_trim(compiled_model("helicopter"))
    assert isinstance(trim, HoverTrim)
    # Measured: Tm 48.0377 N, Tt 2.4109 N, a -2.9100 deg, b -0.6929 deg, roll -2.1845 deg,
    # pitch 2.9079 deg.
    assert trim.Tm == pytest.approx(48.04, abs=0.01)
    assert trim.Tt == pytest.approx(2.41, abs=0.01)
    assert np.degrees(trim.a) == pytest.approx(-2.91, abs=0.01)
    assert np.degrees(trim.b) == pytest.approx(-0.69, abs=0.01)
    # SPEC gives the attitude only to 0.1 deg ("about +2.9", "about -2.2"): the check is that
    # it rounds to those figures.
    assert round(float(np.degrees(trim.pitch)), 1) == 2.9
    assert round(float(np.degrees(trim.roll)), 1) == -2.2
    # Physical sanity: both thrusts inside Table 5.1's ranges, |f_b| = m g.
    assert 0.5 * P.m * P.g <= trim.Tm <= 2 * P.m * P.g
    assert 0.0 <= trim.Tt <= 0.5 * P.m * P.g
    f_b, _ = np_force_torque(trim.inputs)
    assert np.linalg.norm(f_b) == pytest.approx(P.m * P.g, rel=1e-12)


@pytest.mark.parametrize("yaw", [0.0, np.radians(5.0), 1.3, -2.7, np.pi])
def test_trim_is_an_equilibrium_of_the_compiled_dynamics(yaw):
    compiled = compiled_model("helicopter")
    trim = hover_trim(compiled, yaw=yaw)
    R = trim.R
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    xdot = as_np(compiled.dynamics(trim.state(position=(1.0, -2.0, -3.0)), trim.inputs))
    np.testing.assert_allclose(xdot, np.zeros(18), atol=1e-9)
    # Yaw leaves the inputs and the tilt alone: R(yaw) = Rz(yaw) R(0).
    level = hover_trim(compiled, yaw=0.0)
    np.testing.assert_allclose(trim.inputs, level.inputs, atol=1e-10)
    Rz = Rotation.from_euler("z", yaw).as_matrix()
    np.testing.assert_allclose(R, Rz @ level.R, atol=1e-10)


def test_trim_attitude_matches_zyx_euler_convention_of_fig_5_4():
    trim = hover_trim(compiled_model("helicopter"), yaw=np.radians(5.0))
    # Fig. 5.4: yaw about z, pitch about y', roll about x'' (intrinsic ZYX).
    expected = Rotation.from_euler("ZYX", [np.radians(5.0), trim.pitch, trim.roll]).as_matrix()
    np.testing.assert_allclose(trim.R, expected, atol=1e-14)


def test_trim_satisfies_dissertation_closed_forms():
    """(5.31)-(5.32): the G solving tau_b = 0 for given thrusts, and (5.30) with v = 0, rho = 0."""
    trim = hover_trim(compiled_model("helicopter"))
    Tm, Tt = trim.Tm, trim.Tt
    Qm, Qt = np_Q(Tm, Tt)
    (l1, l2, l3), (t1, _, t3) = LM, LT
    fm = Qm * (Qm**2 + Tm**2 * LM @ LM)
    G_531 = (
        np.array(
            [
                -(l1 * t3 * Tt - l3 * t1 * Tt + l2 * Qt) * l1 * Tm**2
                - (-l3 * Qt - l2 * t1 * Tt) * Qm * Tm
                - t3 * Tt * Qm**2,
                -Qt * Qm**2
                - (l1 * t1 + l3 * t3) * Tt * Tm * Qm
                - (-l1 * t3 * Tt + l3 * t1 * Tt - Qt * l2) * l2 * Tm**2,
                Tt * t1 * Qm**2
                + (-l1 * Qt + l2 * t3 * Tt) * Tm * Qm
                + (-l1 * t3 * Tt + l3 * t1 * Tt - l2 * Qt) * l3 * Tm**2,
            ]
        )
        / fm
    )
    np.testing.assert_allclose(G_531, np_G(trim.a, trim.b), atol=1e-12)
    assert np.linalg.norm(G_531) == pytest.approx(1.0, abs=1e-12)  # (5.33)
    # (5.30): |m g e3|^2 = Tm^2 + Tt^2 + 2 |Tt| |Tm| G2
    assert (P.m * P.g) ** 2 == pytest.approx(Tm**2 + Tt**2 + 2 * Tt * Tm * G_531[1], rel=1e-12)


def test_trim_errors_are_clear():
    assert issubclass(TrimError, models.SwitchpotError)
    with pytest.raises(TrimError, match="body_force"):
        hover_trim(compiled_model("unicycle"))
    with pytest.raises(TrimError, match="not finite"):
        hover_trim(compiled_model("helicopter"), yaw=float("nan"))
    # Without a tail-rotor lever arm nothing balances the main-rotor torque: no hover exists
    # (the only roots lie on their side, with the tail rotor carrying the weight).
    no_tail_arm = codegen.compile(models.get("helicopter", lt1=0.0, lt3=0.0), cache=False)
    with pytest.raises(TrimError, match="not a hover"):
        hover_trim(no_tail_arm)
    with pytest.raises(TrimError, match="did not converge"):
        hover_trim(compiled_model("helicopter"), tol=-1.0)
