"""Hover-mode helicopter control (Ch. 5): the LLC on SO(3), the HLC, the 3-D bubble path, the
sampled loops and their errors.

Each test asserts a property the text proves or requires, on the compiled controllers: Lyapunov
functions that never increase, exponential decay at least at the rate of App. B, containment in
the current bubble, the tilt bound (5.42)/(5.45), Table 5.1's input ranges, ``W_path`` (5.46)
dropping at every switch.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from switchpot.errors import (
    FlipCommandError,
    HelicopterControlError,
    HeliGainError,
    InvalidParameterError,
    NoPathError,
    SwitchpotError,
    UnreachableGoalError,
)
from switchpot.geometry import Scene
from switchpot.vehicles.helicopter import (
    HeliControlParameters,
    HelicopterController,
    certificate,
    controller_for,
    default_path_problem,
    fly_bubble,
    fly_path,
    heading_of,
    kt_upper_bound,
    plan_heli_path,
    rotation_angle,
    s_delta,
    simulate_attitude,
    tilt_limit,
    vr_of,
)
from switchpot.vehicles.helicopter.jobs import run_heli_scenario
from tests.conftest import compiled_model

P0 = HeliControlParameters()


@pytest.fixture(scope="module")
def ctrl() -> HelicopterController:
    return controller_for(compiled_model("helicopter"))


@pytest.fixture(scope="module")
def path():
    scene, start, goal = default_path_problem()
    return plan_heli_path(scene, start, goal, goal_yaw=math.radians(10.0))


@pytest.fixture(scope="module", params=[False, True], ids=["continuous", "sampled"])
def path_run(request, ctrl, path):
    return fly_path(ctrl, path, sampled=request.param)


def random_rotation(rng: np.random.Generator, max_angle: float | None = None) -> np.ndarray:
    if max_angle is None:
        return Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(rng.uniform(0, max_angle) * axis).as_matrix()


def hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def col(R: np.ndarray) -> np.ndarray:
    return R.ravel(order="F")


# -- parameters and closed forms ------------------------------------------------------------------
def test_table_5_1_control_defaults_and_bounds(ctrl):
    assert (P0.kr, P0.k_w, P0.delta_sq, P0.Rb, P0.kv, P0.kt) == (
        25.0,
        28.087,
        0.5,
        2.0,
        0.891,
        0.131,
    )
    assert (P0.beta_h, P0.lambda_u, P0.dTl, P0.dTh) == (0.1, 0.8, 0.03, 0.3)
    assert (P0.lambda_f, P0.eps_f, P0.lambda_s, P0.eps_s) == (0.704, 0.1913, 0.0808, 0.1757)
    # (5.45): beta_h = 0.1 -> gamma_i = 5.73 deg (the text's example).
    assert 5.73 <= math.degrees(tilt_limit(0.1)) < 5.74
    # (5.42) at Table 5.1: Table's kt = 0.131 sits well inside the bound for Rb = 2 m ...
    bound = kt_upper_bound(4.9, 9.81, 2.0, 0.1, 0.8)
    assert bound == pytest.approx(0.1 * 4.9 * 9.81 * 2.0 * 0.8 / (2 * 2.44))
    assert ctrl.kt_bound(2.0) == pytest.approx(bound)
    # ... and the bound is linear in Rb, reached by kt = 0.131 at Rb = 0.166 m.
    assert ctrl.kt_bound(2.0 * 0.131 / bound) == pytest.approx(0.131)
    # The LLC's sample time resolves its damping only with Kw = k_w Im (see the docstring).
    assert P0.k_w * P0.dTl < 2.0 < P0.k_w * P0.dTl / 0.271256


@pytest.mark.parametrize(
    "kwargs",
    [{"kr": -1.0}, {"lambda_u": 1.5}, {"beta_h": 1.0}, {"dTl": 0.025}, {"dTh": 0.31}],
)
def test_bad_parameters_raise(kwargs):
    with pytest.raises(InvalidParameterError):
        HeliControlParameters(**kwargs)


# -- LLC on SO(3) ---------------------------------------------------------------------------------
def test_attitude_error_functions_satisfy_their_definitions(ctrl, rng):
    """(5.13), (5.17), the implicit definition of s_delta (5.7), and Wf' = -Omega^T Kw Omega."""
    law = ctrl.attitude_law
    for _ in range(20):
        R, Rr = random_rotation(rng), random_rotation(rng)
        Om = rng.normal(size=3)
        # Vr = 1/2 sum |(R - Rr) e_i|^2 = 3 - tr(Rr^T R) = 2 (1 - cos phi).
        assert vr_of(R, Rr) == pytest.approx(0.5 * np.sum((R - Rr) ** 2), abs=1e-12)
        assert vr_of(R, Rr) == pytest.approx(2 * (1 - math.cos(rotation_angle(R, Rr))), abs=1e-9)
        s = s_delta(R, Rr)
        implicit = sum(
            np.eye(3)[i] @ (np.eye(3) - Rr.T @ R) @ hat(Om) @ np.eye(3)[i] for i in range(3)
        )
        assert Om @ s == pytest.approx(implicit, abs=1e-12)
        assert np.linalg.norm(s) == pytest.approx(2 * math.sin(rotation_angle(R, Rr)), abs=1e-9)
        tau, s_c, Vr, Wf = (np.asarray(v).ravel() for v in law(col(R), Om, Rr))
        np.testing.assert_allclose(s_c, s, atol=1e-14)
        np.testing.assert_allclose(tau, -P0.kr * s - P0.k_w * ctrl.Im @ Om, atol=1e-12)
        # Wf' along the rigid-body dynamics driven by the law equals -Omega^T Kw Omega.
        x = np.concatenate([np.zeros(6), col(R), Om])
        xdot = np.asarray(ctrl.rigid_body(x, tau)).ravel()
        h = 1e-6
        Wf_plus = float(law(col(R) + h * xdot[6:15], Om + h * xdot[15:18], Rr)[3])
        Wf_minus = float(law(col(R) - h * xdot[6:15], Om - h * xdot[15:18], Rr)[3])
        dWf = (Wf_plus - Wf_minus) / (2 * h)
        assert dWf == pytest.approx(-Om @ (P0.k_w * ctrl.Im) @ Om, rel=1e-6, abs=1e-8)


def test_attitude_law_has_no_parametrisation_singularity(ctrl, rng):
    """The law depends on (R, Rr) only through Rr^T R: the same at the ZYX gimbal lock."""
    law = ctrl.attitude_law
    lock = Rotation.from_euler("ZYX", [0.3, math.pi / 2, -0.2]).as_matrix()  # pitch 90 deg
    for _ in range(5):
        R, Rr, Om = random_rotation(rng), random_rotation(rng), rng.normal(size=3)
        here = np.asarray(law(col(R), Om, Rr)[0]).ravel()
        there = np.asarray(law(col(lock @ R), Om, lock @ Rr)[0]).ravel()
        assert np.all(np.isfinite(there))
        np.testing.assert_allclose(there, here, atol=1e-12)


def test_torque_inversion_exact_at_hlc_thrust_and_raises_tm_only_when_it_must(ctrl, rng):
    trim = ctrl.trim
    # At the HLC's Tm the largest positive yaw torque is |Qm| (about 2.1 N m, at Tt = 0).
    Qm = float(np.asarray(ctrl.compiled.rotor_torques([trim.Tm, 0.0])).ravel()[0])
    checked = 0
    while checked < 10:
        R = trim.R @ random_rotation(rng, math.radians(4.0))
        Om = rng.normal(scale=0.1, size=3)
        tau = np.asarray(ctrl.attitude_law(col(R), Om, trim.R)[0]).ravel()
        if tau[2] > Qm - 0.3:
            continue  # that demand needs more Tm (the second half of this test)
        checked += 1
        u, res = ctrl.torque_inverse(tau, trim.inputs)
        u = np.asarray(u).ravel()
        np.testing.assert_allclose(np.asarray(ctrl.compiled.body_torque(u)).ravel(), tau, atol=1e-9)
        assert float(res) < 1e-9
        assert u[0] == pytest.approx(trim.Tm, abs=1e-9)  # Tm stays at the HLC's value
        assert u[1] > 0.0
    # A positive yaw torque beyond what Tt >= 0 leaves can only come from a larger main-rotor
    # reaction torque: Tm must rise.
    tau = np.array([0.0, 0.0, Qm + 0.5])
    u, res = ctrl.torque_inverse(tau, trim.inputs)
    u = np.asarray(u).ravel()
    assert float(res) < 1e-3
    assert u[0] > trim.Tm + 5.0
    assert 0.0 <= u[1] < 0.01


def test_llc_alone_30_degrees_and_spin(ctrl):
    """Sec. 5.3.1 with an ideal torque actuator: Wf never increases, Vr decays exponentially at
    no less than App. B's lambda_f, and the error never approaches a flip."""
    axis = np.array([1.0, -0.6, 0.4]) / np.linalg.norm([1.0, -0.6, 0.4])
    R0 = ctrl.trim.R @ Rotation.from_rotvec(math.radians(30.0) * axis).as_matrix()
    spin = np.array([0.4, -0.3, 0.8])
    run = simulate_attitude(ctrl, R0, spin, duration=2.0, dt=0.002, actuation="torque")
    assert run.angle[0] == pytest.approx(math.radians(30.0))
    assert np.all(np.diff(run.Wf) <= 1e-12 * run.Wf[0])
    rate, deviation = run.decay_rate()
    # Measured: 20.1 1/s (about twice the slow pitch pole -10.5 1/s of the linearisation),
    # deviation 0.11.
    assert rate >= P0.lambda_f
    assert deviation < 0.5
    # No flip: the error stays below the a-priori bound acos(1 - Wf0 / (2 kr)) < 180 deg.
    assert run.angle.max() <= math.radians(run.start["max_error_deg"]) + 1e-9
    assert run.start["delta_ok"]  # (B.10): the error never exceeds 90 deg either
    assert run.angle[-1] < math.radians(1e-3)


def test_llc_alone_through_the_rotor_model(ctrl):
    """The same law realised by the torque inversion (5 deg and a spin are within the rotor's
    authority at hover thrust; 30 deg needs ~25 N m, see the module notes)."""
    axis = np.array([-0.3, 1.0, 0.5]) / np.linalg.norm([-0.3, 1.0, 0.5])
    R0 = ctrl.trim.R @ Rotation.from_rotvec(math.radians(5.0) * axis).as_matrix()
    run = simulate_attitude(ctrl, R0, np.array([0.1, -0.1, 0.2]), duration=2.0, dt=0.002)
    assert run.residual.max() < 1e-9
    assert np.all(np.diff(run.Wf) <= 1e-12 * run.Wf[0])
    assert run.decay_rate()[0] >= P0.lambda_f
    np.testing.assert_allclose(run.U[:, 0], ctrl.trim.Tm, atol=1e-9)
    np.testing.assert_allclose(run.U[-1], ctrl.trim.inputs, atol=1e-6)  # back to trim


def test_flip_commands_are_refused(ctrl):
    R0 = ctrl.trim.R
    flipped = R0 @ Rotation.from_rotvec([math.pi, 0.0, 0.0]).as_matrix()  # phi(R_p) = pi
    with pytest.raises(FlipCommandError, match=r"\(5.19\)"):
        simulate_attitude(ctrl, R0, np.zeros(3), flipped)
    assert issubclass(FlipCommandError, SwitchpotError)
    # 90 deg away is fine at rest, but not with a spin whose energy exceeds kr (4 - Vr).
    quarter = R0 @ Rotation.from_rotvec([0.0, math.pi / 2, 0.0]).as_matrix()
    assert ctrl.check_attitude_start(R0, np.zeros(3), quarter)["flip_margin"] > 0
    with pytest.raises(FlipCommandError, match="spin"):
        ctrl.check_attitude_start(R0, np.array([0.0, 0.0, 40.0]), quarter)


# -- HLC ------------------------------------------------------------------------------------------
def test_hlc_reference_solves_5_24_with_steady_torques_and_heading(ctrl, rng):
    m, kt, kv, lam = ctrl.m, P0.kt, P0.kv, P0.lambda_u
    vmax = math.sqrt(2 * kt / m)  # (5.40)
    for _ in range(20):
        Rb = rng.uniform(0.3, 2.0)
        centre = rng.normal(size=3)
        rho = rng.normal(size=3)
        rho *= rng.uniform(0.0, 0.98) / np.linalg.norm(rho)
        v = rng.normal(size=3)
        v *= rng.uniform(0.0, vmax) / np.linalg.norm(v)
        phi_r, phi_h = rng.uniform(-math.pi, math.pi, size=2)
        theta = np.array([*centre, Rb, phi_h])
        out = ctrl.hlc(centre + Rb * rho, v, phi_r, theta)
        R_r, u_ss, f_d = np.asarray(out[0]), np.asarray(out[1]).ravel(), np.asarray(out[3]).ravel()
        phi_dot = float(out[2])
        n2 = rho @ rho
        den = n2 + lam * (1 - n2)
        expected = -(
            ctrl.weight * np.array([0, 0, 1.0]) + kt / Rb * 2 * lam * rho / den**2 + kv * v
        )
        np.testing.assert_allclose(f_d, expected, atol=1e-12)
        np.testing.assert_allclose(R_r.T @ R_r, np.eye(3), atol=1e-12)
        assert np.linalg.det(R_r) == pytest.approx(1.0, abs=1e-12)
        # (5.24): Rr (Tm G + Tt e2)_ss = f_d, and (5.16): zero torque at the steady inputs.
        f_b = np.asarray(ctrl.compiled.body_force(u_ss)).ravel()
        np.testing.assert_allclose(R_r @ f_b, f_d, atol=1e-9)
        np.testing.assert_allclose(
            np.asarray(ctrl.compiled.body_torque(u_ss)).ravel(), 0, atol=1e-10
        )
        assert float(out[7]) < 1e-12
        # Yaw freedom used for the heading: the heading of Rr is phi_r (5.37)-(5.38).
        dh = (heading_of(R_r) - phi_r + math.pi) % (2 * math.pi) - math.pi
        assert abs(dh) < 1e-6
        # (5.36) with the difference wrapped: turns the short way.
        diff = (phi_r - phi_h + math.pi) % (2 * math.pi) - math.pi
        assert phi_dot == pytest.approx(-P0.k_phi * math.sin(diff / 2))
        # (5.39)-(5.45): inside the bubble with |v| <= sqrt(2 kt / m), f_d tilts <= gamma_i.
        tilt = math.acos(-f_d[2] / np.linalg.norm(f_d))
        assert tilt <= P0.gamma_i * kt / ctrl.kt_bound(Rb) + 1e-12


# -- one bubble (Fig. 5.4) -------------------------------------------------------------------------
@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "sampled"])
def test_single_bubble_fig_5_4(ctrl, sampled):
    run = fly_bubble(ctrl, sampled=sampled, duration=60.0)
    np.testing.assert_allclose(run.X[0, 3:6], [0.05, -0.05, 0.04])
    rho = run.rho()
    assert rho[0] == pytest.approx(np.linalg.norm([0.5, 0.3, -0.2]))
    assert rho.max() < 1.0  # never leaves the bubble
    # Converges to the centre: measured rho(60 s) = 0.0016 (continuous), 0.0013 (sampled).
    assert rho[-1] < 0.005
    assert np.linalg.norm(run.X[-1, 3:6]) < 0.002
    assert run.monitors["Ws"][-1] < 1e-3 * run.monitors["Ws"][0]
    assert math.degrees(heading_of(run.X[-1, 6:15])) == pytest.approx(5.0, abs=0.01)
    cert = certificate(run)
    assert cert["reached"] and cert["holds"]
    assert cert["tilt_within_bound"]
    assert cert["max_thrust_tilt_deg"] <= cert["trim_thrust_tilt_deg"] + math.degrees(P0.gamma_i)
    assert cert["max_force_tilt_deg"] <= cert["gamma_i_deg"]
    assert cert["inputs_within_limits"]
    assert cert["max_llc_residual_Nm"] < 1e-9 and cert["max_hlc_residual"] < 1e-12
    # Table 5.1's 0.03 s / 0.3 s are covered by App. B in the 2 m bubble (sampling.py).
    assert cert["sample_times"]["holds"] if sampled else "sample_times" not in cert


# -- the 3-D path ---------------------------------------------------------------------------------
def test_path_is_shrunk_densified_and_headed(path):
    raw, chain = path.raw, path.chain
    assert len(chain) > len(raw) and any(b.auxiliary for b in chain)
    np.testing.assert_allclose(path.centres_ned[0], raw.start * [1, -1, -1])
    np.testing.assert_allclose(path.centres_ned[-1], raw.goal * [1, -1, -1])
    cap = path.half_length + P0.Rb
    for b in chain:  # radius = min(clearance, cap) - half length, so the vehicle fits
        assert b.radius == pytest.approx(min(b.clearance, cap) - path.half_length)
        assert path.scene.clearance(b.centre[None])[0] >= b.radius + path.half_length - 1e-9
    c, r = path.centres_ned, path.radii
    assert np.all(np.linalg.norm(c[:-1] - c[1:], axis=1) <= 0.5 * r[1:] + 1e-9)
    for i in range(len(c) - 1):  # heading = direction of the next centre in the x-y plane
        d = c[i + 1] - c[i]
        if math.hypot(d[0], d[1]) > 1e-6:
            assert path.headings[i] == pytest.approx(math.atan2(d[1], d[0]))
    assert path.headings[-1] == pytest.approx(path.headings[-2] + math.radians(10.0))


def test_full_path(path_run, path, ctrl):
    run = path_run
    N = len(path)
    assert run.reached
    assert run.bubble[-1] == N - 1
    # Switches one bubble at a time, in order, each only when (5.25) holds in the next bubble.
    assert [(s["from"], s["to"]) for s in run.switches] == [(i, i + 1) for i in range(N - 1)]
    assert all(s["Ws_after"] < P0.kt for s in run.switches)
    # W_path (5.46) drops at every switch.
    assert all(s["W_after"] < s["W_before"] for s in run.switches)
    # Arrived: within 5 cm and 1 cm/s of the goal, so W_path = Ws in the goal bubble is at most
    # 1/2 m (0.01)^2 + kt Un(0.05 / R_goal).
    r2 = (0.05 / path.radii[-1]) ** 2
    assert run.monitors["W_path"][-1] <= 0.5 * ctrl.m * 1e-4 + P0.kt * r2 / (r2 + 0.8 * (1 - r2))
    # Never leaves the current bubble, so the centre of mass keeps its half length clear.
    assert run.rho().max() < 1.0
    clearance = path.scene.clearance(run.position_map)
    assert clearance.min() > path.half_length
    # Table 5.1's input ranges.
    U, mg = run.U, ctrl.weight
    assert np.all((U[:, 0] >= 0.5 * mg) & (U[:, 0] <= 2.0 * mg))
    assert np.all((U[:, 1] >= 0.0) & (U[:, 1] <= 0.5 * mg))
    cert = certificate(run, path)
    assert cert["tilt_within_bound"] and not cert["collision"] and not cert["left_bubble"]
    assert cert["max_llc_residual_Nm"] < 1e-9
    # The rotor force stays within gamma_i of the vertical (5.45), and the body within trim +
    # gamma_i, while leaning into the motion.
    assert cert["max_force_tilt_deg"] <= cert["gamma_i_deg"]
    assert cert["max_body_tilt_deg"] <= cert["trim_body_tilt_deg"] + cert["gamma_i_deg"]
    # Faces its heading: the yaw compensator has brought the nose to the goal bubble's phi_h.
    yaw_error = (heading_of(run.X[-1, 6:15]) - path.headings[-1] + math.pi) % (2 * math.pi)
    assert abs(yaw_error - math.pi) < math.radians(0.5)
    assert cert["holds"]
    # App. B's sample times (sampling.py): the path's smallest bubble (0.260 m) needs dTh <=
    # 0.206 s, so Table 5.1's 0.3 s is not covered there; reported, not counted in holds.
    if run.sampled:
        entry = cert["sample_times"]
        assert entry["Rb_m"] == pytest.approx(path.radii.min())
        assert not entry["holds"] and entry["dTh_max_s"] == pytest.approx(0.2064, abs=1e-4)
    else:
        assert "sample_times" not in cert


def test_kt_above_5_42_is_refused(path):
    compiled = compiled_model("helicopter")
    big = HelicopterController(compiled, HeliControlParameters(kt=2.0))  # bound 1.58 at 2 m
    with pytest.raises(HeliGainError, match=r"\(5.42\)"):
        fly_bubble(big, duration=1.0)
    # kt = 0.25 fits a 2 m bubble but not the path's smallest (0.26 m: bound 0.205).
    mid = HelicopterController(compiled, HeliControlParameters(kt=0.25))
    fly_bubble(mid, duration=0.3)
    with pytest.raises(HeliGainError, match="radius"):
        fly_path(mid, path, t_max=1.0)


def test_start_outside_5_25_is_refused(ctrl):
    with pytest.raises(HeliGainError, match=r"\(5.25\)"):
        fly_bubble(ctrl, v0=(0.3, 0.0, 0.0), duration=1.0)


def test_unreachable_goal_is_a_clear_error():
    lo, hi = np.zeros(3), np.full(3, 10.0)
    wall = np.array(  # a plane x = 5 across the whole box
        [[[5, 0, 0], [5, 10, 0], [5, 10, 10]], [[5, 0, 0], [5, 10, 10], [5, 0, 10]]], float
    )
    scene = Scene(3, triangles=wall, bounds=(lo, hi))
    with pytest.raises(UnreachableGoalError, match="no helicopter path") as info:
        plan_heli_path(scene, [2.5, 5, 5], [7.5, 5, 5])
    assert isinstance(info.value, NoPathError) and isinstance(info.value, SwitchpotError)
    inside = Scene(3, ball_centres=[[7.5, 5, 5]], ball_radii=[1.0], bounds=(lo, hi))
    with pytest.raises(UnreachableGoalError, match="goal"):
        plan_heli_path(inside, [2.5, 5, 5], [7.5, 5, 5])


# -- scenario entry point -------------------------------------------------------------------------
def test_run_heli_scenario_writes_figures_and_json(tmp_path):
    info = run_heli_scenario("heli-bubble", tmp_path, sampled=True)
    json.dumps(info)
    assert info["mode"] == "sampled"
    assert not info["certificate"]["left_bubble"]
    for name in ("states.png", "inputs.png", "lyapunov.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    with pytest.raises(HelicopterControlError, match="heli-path"):
        run_heli_scenario("heli-nowhere", tmp_path)
