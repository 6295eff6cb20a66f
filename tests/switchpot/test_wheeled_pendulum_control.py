"""Two-time-scale control of the inverted wheeled pendulum (SPEC 5, dissertation Secs. 4.4-4.6):
the compiled feedback maps, f_ss and its inverse, the velocity and position controllers (also
against a plant whose Iyy, Izz, cz are 5 % off), bad input, the bubble-chain crossing of the
default maze, and the scenarios.

Every closed loop here runs in compiled CasADi functions; runs are shared through module
fixtures so each is simulated once.
"""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from switchpot.errors import PitchIneffectiveError, PitchLimitError, SwitchpotError
from switchpot.maps import default_maze
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1 as TABLE
from switchpot.planner import plan_bubbles
from switchpot.potentials import wrap_angle
from switchpot.vehicles import wheeled_pendulum as iwp
from switchpot.vehicles.wheeled_pendulum import jobs as iwp_scenarios

DEG = math.pi / 180
ALPHA, ALPHADOT, V, THETA, THETADOT = iwp.ALPHA, iwp.ALPHADOT, iwp.V, iwp.THETA, iwp.THETADOT
#: The plant of the model-mismatch runs: the three parameters the issue names, 5 % off.
MISMATCH = {"Iyy": 1.05 * TABLE.Iyy, "Izz": 1.05 * TABLE.Izz, "cz": 1.05 * TABLE.cz}


@pytest.fixture(scope="module")
def cm():
    return iwp.compiled_pendulum()


def _random_states(rng, n):
    x = rng.uniform(-2, 2, (n, 7))
    x[:, THETA] = rng.uniform(-math.pi, math.pi, n)
    x[:, ALPHA] = rng.uniform(-1.3, 1.3, n)
    return x


# -- feedback maps (4.23), (4.32)-(4.33), (4.41) ----------------------------------------------


def test_tau_from_w_realises_w_in_the_full_dynamics(cm, rng):
    """Through the model's own dynamics, tau_from_w(x, w) gives thetaddot = w1, alphaddot = w2,
    and w_from_tau inverts it."""
    for x in _random_states(rng, 20):
        w = rng.uniform(-5, 5, 2)
        tau = np.array(cm.tau_from_w(x, w)).ravel()
        xdot = np.array(cm.dynamics(x, tau)).ravel()
        np.testing.assert_allclose([xdot[THETADOT], xdot[ALPHADOT]], w, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(np.array(cm.w_from_tau(x, tau)).ravel(), w, atol=1e-9)
        v12 = np.array(cm.v12_from_tau(x, tau)).ravel()
        np.testing.assert_allclose(np.array(cm.tau_from_v12(x, v12)).ravel(), tau, atol=1e-9)


def test_in_z_coordinates_the_inputs_appear_only_in_z2_and_z4(cm, rng):
    """zdot = dT/dx * dynamics(x, tau_from_w(x, w)) numerically (independent of the symbolic
    z_dynamics): d zdot / d w is [e2, e4], and the compiled z_dynamics agrees."""
    x, w = ca.SX.sym("x", 7), ca.SX.sym("w", 2)
    zdot = ca.jtimes(cm.T(x), x, cm.dynamics(x, cm.tau_from_w(x, w)))
    jac = ca.Function("zdot_jacobian", [x, w], [ca.jacobian(zdot, w), zdot])
    expected = np.zeros((7, 2))
    expected[1, 0] = expected[3, 1] = 1.0
    for xi in _random_states(rng, 15):
        wi = rng.uniform(-3, 3, 2)
        J, zd = (np.array(a) for a in jac(xi, wi))
        np.testing.assert_allclose(J, expected, atol=1e-9)
        z = np.array(cm.T(xi)).ravel()
        np.testing.assert_allclose(np.array(cm.T_inv(z)).ravel(), xi, atol=1e-12)
        np.testing.assert_allclose(np.array(cm.z_dynamics(z, wi)).ravel(), zd.ravel(),
                                   rtol=1e-9, atol=1e-9)


# -- f_ss (4.48), (4.60), (4.55) ------------------------------------------------------------


@pytest.mark.parametrize("cz_over_R", [0.5, 1.0, 3.0, 10.0])
def test_fss_is_odd_and_increasing_and_has_the_slope_4_55(cm, cz_over_R):
    p = cm.parameter_vector(cz=cz_over_R * TABLE.R)
    f = cm.parametric["f_ss"].map(999)
    a = np.linspace(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3, 999)
    for thetadot in (0.0, 2.0):
        vals = np.array(f(a[None, :], thetadot, p)).ravel()
        np.testing.assert_allclose(vals, -vals[::-1], atol=1e-12)  # odd
        assert np.all(np.diff(vals) > 0)  # increasing
    Mb, Mw, R, Iwa, g = TABLE.Mb, TABLE.Mw, TABLE.R, TABLE.Iwa, TABLE.g
    cz = cz_over_R * R
    limit = Mb * R * cz * g / (Mb * R**2 + 2 * Mw * R**2 + cz * R * Mb + 2 * Iwa)  # (4.55)
    small = 1e-6
    assert float(cm.parametric["f_ss"](small, 0.0, p)) / small == pytest.approx(limit, rel=1e-9)


def test_fss_matches_4_48_from_the_compiled_drift_and_grows_with_the_yaw_rate(cm, rng):
    for _ in range(20):
        x = _random_states(rng, 1)[0]
        x[ALPHADOT] = 0.0
        f2 = np.array(cm.f2(x)).ravel()
        g5, g6 = float(cm.g1_5(x)), float(cm.g1_6(x))
        expected = (g5 * f2[1] - f2[0] * g6) / g5
        assert float(cm.f_ss(x[ALPHA], x[THETADOT])) == pytest.approx(expected, rel=1e-10)
    assert float(cm.f_ss(0.1, 0.0)) / 0.1 == pytest.approx(4.0393, rel=2e-3)  # SPEC 5 check
    f_max = float(cm.f_ss(16 * DEG, 0.0))
    for w in (0.5, 1.0, 3.0):  # Fig. 4.5: turning widens the range, used by the kv reduction
        assert float(cm.f_ss(16 * DEG, w)) > f_max


def test_fss_inverse_brentq_and_unrolled_newton_agree_and_saturate(cm, rng):
    am = 16 * DEG
    inverse = iwp.fss_inverse_function(cm, am)
    for _ in range(60):
        w = rng.uniform(-3, 3)
        a = rng.uniform(-0.99, 0.99) * float(cm.f_ss(am, w))
        alpha = iwp.fss_inverse(cm, a, w, am)
        assert float(cm.f_ss(alpha, w)) == pytest.approx(a, abs=1e-12)
        assert float(inverse(a, w)) == pytest.approx(alpha, abs=1e-12)
    assert float(inverse(1e3, 0.0)) == am and float(inverse(-1e3, 0.0)) == -am
    assert iwp.fss_inverse(cm, 1e3, 0.0, am) == am


def test_pitch_zero_is_in_the_right_half_plane_where_the_gains_keep_away(cm):
    """vdot = f_ss'(0) alpha + (g1[6]/g1[5]) alphaddot has a real zero at +3.7 rad/s (cz = R),
    +3.0 rad/s (cz = 3R); the default loops through the pitch stay near half of it or below."""
    z = iwp.pitch_zero(cm)
    assert z == pytest.approx(3.72, abs=0.01)
    z3 = iwp.pitch_zero(iwp.compiled_pendulum(TABLE.replace(cz=3 * TABLE.R)))
    assert z3 == pytest.approx(3.03, abs=0.01)
    for g in (iwp.PositionGains(), iwp.BUBBLE_GAINS):
        kv_at_cap = 2 * g.zeta_v * math.sqrt(2 * g.k_sigma_max / (g.sigma + 1))
        assert kv_at_cap < 0.6 * z3 and g.c_hold < 0.45 * z3
    assert iwp.VelocityGains().omega < 0.35 * z3


def test_k_sigma_interval_certifies_4_77_on_the_whole_reachable_disc():
    """With kSigma = k_hi and kv = 0, the largest request of (4.76) over every state with
    rho <= rho_m equals f_max (checked by brute force over xi); rho_m from the Lyapunov bound."""
    sigma, f_max = 2.0, 1.1
    assert iwp.max_potential_slope(sigma) == 2.0
    xi = np.linspace(-1, 1, 20001)
    h = np.abs((3 * xi**2 + 2 * sigma * xi - 1) / (sigma + xi) ** 2)
    assert h.max() == pytest.approx(iwp.max_potential_slope(sigma), rel=1e-9)
    rho0, xi0, v0, w0 = 2.0, 0.3, 0.4, 0.2
    k_lo, k_hi = iwp.k_sigma_interval(rho0, xi0, v0, w0, f_max, sigma)
    assert k_lo == 0.0
    V0 = k_hi * rho0**2 / (sigma + xi0) + 0.5 * v0**2 + 0.5 * w0**2
    rho_m = math.sqrt((sigma + 1) * V0 / k_hi)
    assert k_hi * rho_m * h.max() == pytest.approx(f_max, rel=1e-9)
    k_lo, k_hi2 = iwp.k_sigma_interval(rho0, xi0, v0, w0, f_max, sigma, rho_limit=rho_m * 1.01)
    assert k_hi2 == k_hi and k_lo < k_hi
    assert iwp.k_sigma_interval(rho0, xi0, v0, w0, f_max, sigma, rho_limit=rho0)[0] == math.inf


# -- velocity controller (Sec. 4.5, Figs. 4.3, 4.4) -----------------------------------------


@pytest.fixture(scope="module")
def stop_runs():
    runs = {}
    for cz in (TABLE.R, 3 * TABLE.R):
        runs[cz] = iwp.simulate_velocity(
            [0, 0, 0, 10 * DEG, 0, 1.0, 0], 0.0, math.pi / 6, alpha_m=20 * DEG,
            duration=25.0, parameters=TABLE.replace(cz=cz),
        )
    return runs


@pytest.mark.parametrize("cz", [TABLE.R, 3 * TABLE.R], ids=["cz=R", "cz=3R"])
def test_stop_command_of_fig_4_3(stop_runs, cz):
    run = stop_runs[cz]
    assert run.max_abs_alpha <= 20 * DEG
    assert np.abs(run.x[:, 7]).max() < 20 * DEG  # alpha_r inside the barrier
    # measured 8.43 s (cz = R) and 8.72 s (3R) to |v| < 1 cm/s, 0.53 s to 1 deg of heading:
    # ceilings ~15 % above, floors ~15 % below (the dissertation's vehicle takes ~15 s)
    assert 7.2 < run.settling_time(run.x[:, V], 0.01) < 10.0
    assert 0.45 < run.settling_time(wrap_angle(run.x[:, THETA] - math.pi / 6), 1 * DEG) < 0.6
    assert abs(run.x[-1, V]) < 1e-3
    assert abs(wrap_angle(run.x[-1, THETA] - math.pi / 6)) < 1e-3
    assert run.real_time_factor > 50  # compiled loop (the benchmark measures it properly)


def test_pitch_bound_carries_over_from_the_reference(stop_runs):
    """Critically/over-damped pitch loop on the nominal model: alpha is a weighted mean of
    alpha(0) and past alpha_r, so it never exceeds them."""
    for run in stop_runs.values():
        bound = max(abs(run.x[0, ALPHA]), np.abs(run.x[:, 7]).max())
        assert run.max_abs_alpha <= bound + 1e-9


def test_halving_the_step_changes_the_run_by_rk4_truncation_only(stop_runs):
    run = stop_runs[TABLE.R]
    fine = iwp.simulate_velocity(
        [0, 0, 0, 10 * DEG, 0, 1.0, 0], 0.0, math.pi / 6, alpha_m=20 * DEG, duration=5.0,
        dt=iwp.DEFAULT_DT / 2,
    )
    coarse = run.x[: int(round(5.0 / iwp.DEFAULT_DT)) + 1]
    assert np.abs(fine.x[::2] - coarse).max() < 1e-5


@pytest.mark.parametrize("alpha_m_deg", [20, 45])
@pytest.mark.parametrize("plant", [None, MISMATCH], ids=["nominal", "mismatch"])
def test_step_to_7_m_s_of_fig_4_4(alpha_m_deg, plant):
    run = iwp.simulate_velocity(
        [0, 0, 0, 0, 0, 0, 0], 7.0, math.pi / 6, alpha_m=alpha_m_deg * DEG, duration=30.0,
        plant=plant,
    )
    assert run.max_abs_alpha <= alpha_m_deg * DEG
    assert abs(run.x[-1, V] - 7.0) < 1e-6  # measured <= 1.4e-9 after 30 s
    # to within 2 % of 7 m/s: measured 11.07 / 10.71 s (20 deg, nominal / mismatch) and
    # 7.30 / 7.04 s (45 deg); floors and ceilings ~15 % outside. A larger alpha_m settles
    # sooner here (the dissertation's text says the opposite: see the README's Fig. 4.4 status)
    floor, ceiling = {20: (9.1, 12.7), 45: (6.0, 8.4)}[alpha_m_deg]
    assert floor < run.settling_time(run.x[:, V] - 7.0, 0.14) < ceiling
    assert abs(wrap_angle(run.x[-1, THETA] - math.pi / 6)) < 1e-3
    # overshoot: measured 0.0005 % / 0.009 % (20 deg) and 1.25 % / 1.63 % (45 deg)
    assert run.x[:, V].max() < 7.0 * {20: 1.001, 45: 1.025}[alpha_m_deg]


def test_stop_command_with_model_mismatch():
    run = iwp.simulate_velocity(
        [0, 0, 0, 10 * DEG, 0, 1.0, 0], 0.0, math.pi / 6, alpha_m=20 * DEG, duration=25.0,
        plant=MISMATCH,
    )
    assert run.max_abs_alpha <= 20 * DEG
    assert abs(run.x[-1, V]) < 1e-3
    assert 6.8 < run.settling_time(run.x[:, V], 0.01) < 9.2  # measured 8.02 s
    assert abs(wrap_angle(run.x[-1, THETA] - math.pi / 6)) < 1e-3


# -- position controller (Sec. 4.6) --------------------------------------------------------

STARTS = {
    "at rest, heading away": [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "moving off": [0.0, -2.0, 2.5, 0.0, 0.0, 0.8, 0.0],
    "reversing and turning, pitched": [1.0, 1.0, -2.0, 0.05, 0.0, -0.5, 0.3],
    "far": [5.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}


@pytest.mark.parametrize("start", list(STARTS), ids=list(STARTS))
@pytest.mark.parametrize("plant", [None, MISMATCH], ids=["nominal", "mismatch"])
def test_position_control_ends_within_a_centimetre_with_the_pitch_bounded(start, plant):
    heading = 0.7
    run = iwp.simulate_position(
        STARTS[start], (0.5, -0.25), heading, alpha_m=20 * DEG, duration=90.0, plant=plant
    )
    end = run.x[-1]
    assert math.hypot(end[0] - 0.5, end[1] + 0.25) < 0.01
    assert abs(wrap_angle(end[THETA] - heading)) < 1 * DEG
    assert run.max_abs_alpha <= 20 * DEG
    assert np.abs(run.x[:, 7]).max() <= 0.8 * 20 * DEG + 1e-12  # alpha_r within alpha_max
    assert run.events[-1][1].startswith("done")
    phases = [what.split()[0] for _, what in run.events]
    assert phases.index("terminal:") < phases.index("rotate")


def test_position_gain_never_decreases_and_kv_reduction_stays_in_range():
    run = iwp.simulate_position(STARTS["moving off"], (0, 0), 0.0, alpha_m=20 * DEG)
    k = run.monitor["k_sigma"]
    assert np.all(np.diff(k) >= 0) and k.max() <= iwp.PositionGains().k_sigma_max
    approach = run.monitor["mode"] == iwp.APPROACH
    kv_nominal = 2 * np.sqrt(2 * k / 3)
    kv = run.monitor["kv_eff"]
    assert np.all(kv[approach] >= 0) and np.all(kv[approach] <= kv_nominal[approach] + 1e-12)


# -- bad input --------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha_m", [math.pi / 2, 2.0, 0.0, -0.1, float("nan")])
def test_pitch_limits_outside_0_to_half_pi_are_refused(cm, alpha_m):
    with pytest.raises(PitchLimitError, match="pi/2"):
        iwp.velocity_law(cm, alpha_m)
    with pytest.raises(PitchLimitError):
        iwp.position_law(cm, alpha_m)
    with pytest.raises(PitchLimitError):
        iwp.simulate_velocity(np.zeros(7), 0.0, 0.0, alpha_m=alpha_m)


def test_an_initial_pitch_outside_the_limit_is_refused():
    with pytest.raises(PitchLimitError, match="initial pitch"):
        iwp.simulate_velocity([0, 0, 0, 0.4, 0, 0, 0], 0.0, 0.0, alpha_m=20 * DEG)


def test_a_centre_of_mass_on_the_axle_is_refused_for_the_velocity_controller():
    """cz = 0: f_ss(alpha, 0) = 0, the pitch cannot accelerate the vehicle."""
    flat = iwp.compiled_pendulum(TABLE.replace(cz=0.0))
    assert float(flat.f_ss(0.3, 0.0)) == 0.0
    with pytest.raises(PitchIneffectiveError, match="cz = 0"):
        iwp.velocity_law(flat, 20 * DEG)
    with pytest.raises(PitchIneffectiveError):
        iwp.simulate_velocity(np.zeros(7), 1.0, 0.0, alpha_m=20 * DEG,
                              parameters=TABLE.replace(cz=0.0))
    with pytest.raises(PitchIneffectiveError):
        iwp.position_law(flat, 20 * DEG)
    assert issubclass(PitchIneffectiveError, SwitchpotError)
    assert issubclass(PitchLimitError, SwitchpotError)


# -- the maze (beyond the text) ---------------------------------------------------------------


@pytest.fixture(scope="module")
def maze_run():
    scene, start, goal = default_maze()
    chain = plan_bubbles(scene, start, goal, iwp_scenarios.MAZE_ROBOT_RADIUS)
    run = iwp.simulate_bubble_chain(
        chain, scene, alpha_m=20 * DEG, robot_radius=iwp_scenarios.MAZE_ROBOT_RADIUS,
        duration=300.0,
    )
    return run, goal


def test_maze_crossing_reaches_the_goal_with_the_pitch_bounded_and_no_contact(maze_run):
    run, goal = maze_run
    assert np.hypot(*(run.x[-1, :2] - goal)) < 0.01
    assert any(what.startswith("done") for _, what in run.events)
    assert run.max_abs_alpha <= 20 * DEG
    assert run.monitor["clearance"].min() > iwp_scenarios.MAZE_ROBOT_RADIUS
    assert run.monitor["containment"].min() >= 0.0  # robot centre always in its bubble
    assert abs(run.x[-1, V]) < 0.01


# -- scenarios ---------------------------------------------------------------------------------


def test_velocity_scenario_writes_figures_and_a_json_summary(tmp_path):
    summary = iwp_scenarios.run_iwp_scenario("iwp-velocity", tmp_path)
    json.dumps(summary)
    assert len(summary["figures"]) == 3
    assert all((tmp_path / p.split("/")[-1]).stat().st_size > 1000 for p in summary["figures"])
    for run in summary["runs"].values():
        assert run["alpha_within_limit"] and run["max_abs_alpha_deg"] <= run["alpha_m_deg"]
        assert run["real_time_factor"] > 0


def test_maze_scenario_summary(tmp_path):
    summary = iwp_scenarios.run_iwp_scenario("iwp-maze", tmp_path)
    run = summary["runs"]["maze crossing"]
    assert run["reached_goal"] and run["collision_free"] and run["alpha_within_limit"]
    assert run["robot_radius_m"] == 0.3
    assert {p.split("/")[-1] for p in summary["figures"]} == {"iwp_maze.png",
                                                             "iwp_maze_signals.png"}


def test_unknown_scenario_is_refused(tmp_path):
    with pytest.raises(iwp_scenarios.UnknownScenarioError, match="iwp-velocity"):
        iwp_scenarios.run_iwp_scenario("iwp-nothing", tmp_path)
