"""Fault injection in the Sec. 3.6 loop (issue 7, "Reliability"): localisation noise (1 cm,
1 deg), plant parameters off by 5 %, actuator saturation exactly at (and below) the limit,
set-points one sample late, an obstacle appearing inside the robot's next bubble, and all of
them at once.

Every run is audited against its own trajectories (:func:`audit`): each bound the certificate
reports is recomputed from the onboard and plant trajectories, and ``violations`` must name
exactly the bounds that failed, with the size recomputed here. Then each test asserts no
collision, and either that the bounds held or what the fault is known to break.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from switchpot.bounds import kinetic_energy_speed_limits
from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1
from switchpot.vehicles.unicycle.experiment import (
    Experiment,
    ExperimentResult,
    ExperimentSettings,
    Faults,
    InjectedObstacle,
    RobotCertificate,
    RobotRun,
    experiment_problem,
    multi_robot_problem,
)
from tests.conftest import compiled_model
from tests.properties.conftest import record

P = UNICYCLE_CONTROL_TABLE_3_1
M_ROBOT, IZ_ROBOT = 18.2, 0.39375  # Table 3.1
STMS = np.diag([M_ROBOT, IZ_ROBOT])
NOISE = Faults(position_noise=0.01, heading_noise=math.radians(1.0))

FAULT_TALLY: dict[str, str] = {}


def _kinetic(nu: np.ndarray) -> np.ndarray:
    return 0.5 * M_ROBOT * nu[:, 0] ** 2 + 0.5 * IZ_ROBOT * nu[:, 1] ** 2


@functools.cache
def run_experiment(faults: Faults, t_max: float = 600.0) -> ExperimentResult:
    """The ``experiment`` scenario (maze + 3 unknown circles) under ``faults``."""
    known, unknown, task = experiment_problem()
    settings_ = ExperimentSettings(t_max=t_max, faults=faults)
    return Experiment(compiled_model("unicycle"), known, unknown, settings=settings_).run([task])


def audit(result: ExperimentResult, robot: int = 0) -> RobotCertificate:
    """Recompute every bound of one robot's certificate from its trajectories; check that the
    certificate reports them and that ``violations`` names exactly the failed ones.

    Returns
    -------
    RobotCertificate
    """
    run: RobotRun = result.robots[robot]
    c = run.certificate
    assert np.isfinite(run.x).all()  # the plant never diverged
    # onboard model: torque, kinetic energy, Lyapunov level
    torque = np.linalg.norm(run.tau, axis=1).max() / P.tau_max
    assert c.max_torque_ratio == pytest.approx(torque, rel=1e-12)
    np.testing.assert_allclose(_kinetic(run.onboard_x[:, 3:5]), run.kinetic_energy, rtol=1e-9)
    kinetic = run.kinetic_energy.max() / P.U_KE_max
    assert c.max_kinetic_ratio == pytest.approx(kinetic, rel=1e-12)
    # what was commanded: the integrations the guard let through start inside V < Kp and keep
    # V from rising, so (2.45) and (2.33) bound them by 1 under every fault (measured: 0.946
    # torque with noise, seed 2, in the 2.5 cm final bubble)
    sent = run.onboard_sent
    assert sent is not None and sent.shape == (len(run.tau),)
    sent_torque = np.linalg.norm(run.tau[sent], axis=1).max(initial=0.0) / P.tau_max
    sent_kinetic = run.kinetic_energy[sent].max(initial=0.0) / P.U_KE_max
    assert c.max_sent_torque_ratio == pytest.approx(sent_torque, rel=1e-12)
    assert c.max_sent_kinetic_ratio == pytest.approx(sent_kinetic, rel=1e-12)
    assert sent_torque <= 1.0 and sent_kinetic <= 1.0
    if not c.faults:
        assert sent.all()  # the guard never rejects without a fault
    Kp = np.array([run.segments[j].Kp for j in run.segment_index])
    level = (run.lyapunov / Kp).max()
    assert c.max_lyapunov_level >= level * (1 - 1e-12)  # plus the levels the guard braked at
    # the physical robot: energy, containment in the active bubble, clearance
    plant_kinetic = _kinetic(run.x[:, 3:5]).max() / P.U_KE_max
    assert c.max_plant_kinetic_ratio == pytest.approx(plant_kinetic, rel=1e-12)
    distance, radius = plant_in_bubble(run)
    rho = distance / radius
    assert c.max_rho_ratio == pytest.approx(rho.max(), rel=1e-12)
    assert c.left_bubble == bool((rho >= 1).any())
    clearance = true_clearance(result, run)
    assert c.min_clearance == pytest.approx(clearance, rel=1e-9, abs=1e-12)
    # violations: exactly the failed bounds, with their sizes
    expected = {}
    if torque > 1:
        expected["torque"] = torque - 1
    if kinetic > 1:
        expected["kinetic_energy"] = kinetic - 1
    if plant_kinetic > 1:
        expected["plant_kinetic_energy"] = plant_kinetic - 1
    if c.max_lyapunov_level >= 1:
        expected["lyapunov_level"] = c.max_lyapunov_level - 1
    if c.max_lyapunov_increase > c.lyapunov_tolerance:
        expected["lyapunov_increase"] = c.max_lyapunov_increase - c.lyapunov_tolerance
    if (rho >= 1).any():
        expected["containment"] = rho.max() - 1
    if clearance <= 0:
        expected["clearance"] = -clearance
    if c.min_robot_distance <= 2 * P.Ri:
        expected["robot_distance"] = 2 * P.Ri - c.min_robot_distance
    assert set(c.violations) == set(expected), (c.violations, expected)
    for name, size in expected.items():
        assert c.violations[name] == pytest.approx(size, rel=1e-9, abs=1e-12), name
        assert c.violations[name] >= 0
    assert c.bounds_hold == (not expected)
    assert c.as_dict()["violations"] == pytest.approx(c.violations)
    return c


def plant_in_bubble(run: RobotRun) -> tuple[np.ndarray, np.ndarray]:
    """At every plant sample of a travelling robot: its centre's distance from its active
    bubble's centre and that bubble's radius [m] (a parked robot has no active bubble)."""
    moving = run.plant_segment_index >= 0
    frames = np.array([[s.bubble.x, s.bubble.y, s.bubble.R] for s in run.segments])
    active = frames[run.plant_segment_index[moving]]
    return np.hypot(*(run.x[moving, :2] - active[:, :2]).T), active[:, 2]


def true_clearance(result: ExperimentResult, run: RobotRun) -> float:
    """Smallest clearance of the robot's disc from everything physical [m]; an injected obstacle
    counts only from the sample it appeared at."""
    static, unknown = result.known, result.unknown
    if unknown is not None and unknown.n_obstacles:
        centres, radii = unknown.ball_centres, unknown.ball_radii
        if result.injected_obstacle is not None:  # appended last to `unknown`
            centres, radii = centres[:-1], radii[:-1]
        static = static.extended(ball_centres=centres, ball_radii=radii, segments=unknown.segments)
    gap = float((static.clearance(run.x[:, :2]) - P.Ri).min())
    if result.injected_obstacle is not None:
        t0, centre, radius = result.injected_obstacle
        after = run.x[run.t >= t0 - 1e-9, :2]
        gap = min(gap, float((np.linalg.norm(after - centre, axis=1) - radius - P.Ri).min()))
    return gap


def note(name: str, c: RobotCertificate) -> None:
    """One line of the fault tally (printed in the terminal summary)."""
    broken = ", ".join(f"{k} +{v:.3g}" for k, v in c.violations.items()) or "all bounds held"
    FAULT_TALLY[name] = (
        f"tau {c.max_torque_ratio:.3f}, U_KE {c.max_kinetic_ratio:.3f}, plant U_KE "
        f"{c.max_plant_kinetic_ratio:.3f}, rho/R {c.max_rho_ratio:.3f}, clearance "
        f"{100 * c.min_clearance:.1f} cm, reached {c.goal_reached}, guard stops {c.guard_stops}"
        f" [{broken}]"
    )
    record("fault runs", FAULT_TALLY)


# -- no fault, and the dynamic plant -----------------------------------------------------------
def test_without_faults_every_bound_holds_and_nothing_is_reported():
    c = audit(run_experiment(Faults()))
    note("none", c)
    assert c.holds and not c.violations and c.guard_stops == 0
    assert c.faults == () and c.clipped_setpoints == 0 and c.max_localisation_error == 0
    assert math.isnan(c.max_plant_torque_ratio)  # the kinematic plant has no torques


def test_dynamic_plant_with_nominal_parameters_is_the_speed_loop_plant():
    """``tau = B S^T M S (nu_sp - nu) / T`` on the nominal model is the first-order speed loop,
    so the two plants agree to rounding: the dynamic plant is the speed loop plus physics."""
    kinematic = run_experiment(Faults(), 60.0).robots[0]
    dynamic = run_experiment(Faults(plant_parameters={"m": M_ROBOT}), 60.0).robots[0]
    assert dynamic.certificate.faults  # it really ran the other plant
    np.testing.assert_allclose(dynamic.x, kinematic.x, rtol=0, atol=1e-9)
    assert not math.isnan(dynamic.certificate.max_plant_torque_ratio)


# -- localisation noise ------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [1, 2])
def test_localisation_noise_never_collides_and_reports_what_it_breaks(seed):
    result = run_experiment(dataclasses.replace(NOISE, seed=seed))
    run = result.robots[0]
    c = audit(result)
    note(f"noise 1 cm, 1 deg (seed {seed})", c)
    assert c.collision_free and c.min_unknown_clearance > 0
    # the noise is what was asked for: measured minus true pose at every sample
    true_pose = run.x[:: result.settings.plant_steps, :3][: len(run.measured)]
    error = run.measured - true_pose
    assert np.std(error[:, :2]) == pytest.approx(0.01, rel=0.1)
    assert np.std(error[:, 2]) == pytest.approx(math.radians(1.0), rel=0.1)
    assert c.max_localisation_error == pytest.approx(np.hypot(*error[:, :2].T).max())
    # the set-points sent are those of certified integrations, so the physical robot's kinetic
    # energy stays bounded (a convex combination of set-points under U_KE_max)
    assert c.max_plant_kinetic_ratio <= 1.0
    # 1 cm of noise in the final bubble (R = delta Ri = 2.5 cm) breaks containment there: the
    # certificate must say so (and the guard must have braked), not hide it
    assert not c.bounds_hold
    assert "lyapunov_level" in c.violations and c.guard_stops > 0
    # ... and how far: the onboard excesses (torque 57.6 / 287.7, U_KE 610 / 78 times their
    # bounds, seeds 1 / 2) are all in integrations the guard rejected (audit: what was sent
    # stays within 1), and the physical robot left its bubble by at most 2 noise deviations
    # (measured 0.93 cm / none)
    assert c.max_sent_torque_ratio <= 1.0 < c.max_torque_ratio
    distance, radius = plant_in_bubble(run)
    excursion = float((distance - radius).max())
    assert excursion <= 2 * NOISE.position_noise
    FAULT_TALLY[f"noise 1 cm, 1 deg (seed {seed}): how far"] = (
        f"onboard |tau| {c.max_torque_ratio:.1f}x, U_KE {c.max_kinetic_ratio:.1f}x their bounds "
        f"in integrations the guard rejected ({c.guard_stops} guard stops); sent |tau| "
        f"{c.max_sent_torque_ratio:.3f}, U_KE {c.max_sent_kinetic_ratio:.3f}; plant left its "
        "bubble by "
        f"{100 * max(excursion, 0.0):.2f} cm"
    )
    record("fault runs", FAULT_TALLY)
    # the same seed gives the same run; another seed another one
    again = run_experiment.__wrapped__(dataclasses.replace(NOISE, seed=seed), 30.0).robots[0]
    np.testing.assert_array_equal(again.x, run.x[: len(again.x)])


# -- plant parameters off by 5 % ------------------------------------------------------------------
@pytest.mark.parametrize("factor", [1.05, 0.95])
def test_plant_parameters_off_by_5_percent_keep_every_bound(factor):
    faults = Faults(plant_parameters={"m": factor * M_ROBOT, "Iz": factor * IZ_ROBOT})
    c = audit(run_experiment(faults))
    note(f"plant m, Iz x {factor}", c)
    assert c.collision_free and c.bounds_hold and c.goal_reached, c.violations
    assert c.torque_saturated_fraction == 0.0  # no limit: nothing clipped


# -- actuator saturation ---------------------------------------------------------------------------
def speed_loop_torque(result: ExperimentResult, faults: Faults) -> tuple[np.ndarray, np.ndarray]:
    """The speed loop's commanded torque ``|tau|_2`` [N m] at every plant RK4 step, recomputed
    from the plant states and the applied set-points, and the applied (clipped) one."""
    run, s = result.robots[0], result.settings
    model = compiled_model("unicycle")
    applied_sp = run.applied_setpoints if run.applied_setpoints is not None else run.setpoints
    steps = s.plant_steps
    x = run.x[: len(applied_sp) * steps]
    sp = np.repeat(applied_sp, steps, axis=0)
    B = np.asarray(model.B(np.zeros(3)))  # constant for the unicycle
    command = (B @ (STMS @ (sp - x[:, 3:5]).T)).T / s.speed_time_constant
    size = np.linalg.norm(command, axis=1)
    limit = faults.torque_limit if faults.torque_limit is not None else math.inf
    return size, np.minimum(size, limit)


@pytest.mark.parametrize("fraction", [1.0, 0.2])
def test_torque_saturation_clips_exactly_at_the_limit_and_is_reported(fraction):
    faults = Faults(plant_parameters={"m": M_ROBOT}, torque_limit=fraction * P.tau_max)
    result = run_experiment(faults)
    c = audit(result)
    note(f"torque limit {fraction:g} |tau|max", c)
    assert c.collision_free
    command, applied = speed_loop_torque(result, faults)
    # the certificate's plant numbers are the recomputed ones
    assert c.max_plant_command_ratio == pytest.approx(command.max() / P.tau_max, rel=1e-9)
    assert c.max_plant_torque_ratio == pytest.approx(applied.max() / P.tau_max, rel=1e-9)
    saturated = float((command > faults.torque_limit).mean())
    assert c.torque_saturated_fraction == pytest.approx(saturated, abs=1e-12)
    # clipped exactly at the limit, never beyond; and it did clip (the loop asks for more)
    assert c.max_plant_torque_ratio <= fraction * (1 + 1e-12)
    assert c.max_plant_command_ratio > fraction and c.torque_saturated_fraction > 0
    # the certified controller itself stays within |tau|max
    assert c.max_torque_ratio <= 1 + 1e-12
    assert c.bounds_hold and c.goal_reached, c.violations  # this scenario's outcome


def test_setpoint_saturation_exactly_at_the_energy_limits_never_clips():
    """The certified onboard model keeps ``U_KE <= U_KE_max``, so its speeds never exceed the
    speed limits that bound implies: an actuator saturating exactly there never acts, and the
    run is the nominal one bit for bit."""
    limits = tuple(float(v) for v in kinetic_energy_speed_limits(P.U_KE_max, STMS))
    result = run_experiment(Faults(setpoint_limits=limits))
    c = audit(result)
    note("set-point limits at U_KE_max", c)
    ratios = np.max(np.abs(result.robots[0].setpoints) / np.array(limits), axis=1)
    assert c.max_setpoint_ratio == pytest.approx(ratios.max(), rel=1e-12)
    assert c.max_setpoint_ratio <= 1 + 1e-12 and c.clipped_setpoints == 0
    np.testing.assert_array_equal(result.robots[0].x, run_experiment(Faults()).robots[0].x)
    assert c.holds


def test_setpoint_saturation_below_the_limit_is_reported():
    limits = tuple(0.5 * float(v) for v in kinetic_energy_speed_limits(P.U_KE_max, STMS))
    result = run_experiment(Faults(setpoint_limits=limits), 120.0)
    run, c = result.robots[0], audit(result)
    note("set-point limits at half the energy limits (120 s)", c)
    assert c.collision_free
    clipped = np.max(np.abs(run.setpoints) / np.array(limits), axis=1) > 1
    assert c.clipped_setpoints == int(clipped.sum()) > 0
    assert (np.abs(run.applied_setpoints) <= np.array(limits) * (1 + 1e-15)).all()


# -- sampled / delayed control ---------------------------------------------------------------------
def test_setpoints_one_sample_late_never_collide_and_the_loss_is_reported():
    result = run_experiment(Faults(setpoint_delay=1), 200.0)
    run = result.robots[0]
    c = audit(result)
    note("set-points 1 sample late (200 s)", c)
    assert c.collision_free and c.min_unknown_clearance > 0
    # the plant really got each set-point one sample late
    np.testing.assert_array_equal(run.applied_setpoints[0], [0.0, 0.0])
    np.testing.assert_array_equal(run.applied_setpoints[1:], run.setpoints[:-1])
    # the delay makes the plant overshoot what the model planned: containment is no longer
    # proven, the guard brakes, and the certificate says by how much the level went over
    assert c.guard_stops > 0
    assert c.max_plant_kinetic_ratio <= 1.0  # still convex combinations of certified speeds


# -- an obstacle appears inside the next bubble ----------------------------------------------------
@pytest.mark.parametrize("time, radius", [(10.0, 0.05), (20.0, 0.1), (35.0, 0.15), (80.0, 0.1)])
def test_obstacle_appearing_in_the_next_bubble_is_avoided(time, radius):
    result = run_experiment(Faults(obstacle=InjectedObstacle(time, radius)), time + 30.0)
    run = result.robots[0]
    c = audit(result)
    note(f"obstacle r = {radius} m at {time:g} s", c)
    assert result.injected_obstacle is not None
    t0, centre, r = result.injected_obstacle
    assert t0 >= time and r == radius
    # where it appeared: outside the bubble the robot was in (that of the sample before the
    # decision it appeared at), within reach of the next one
    k = int(np.flatnonzero(run.t >= t0 - 1e-9)[0])
    bubble = run.segments[run.plant_segment_index[k - 1]].bubble
    gap = np.hypot(*(centre - [bubble.x, bubble.y]))
    assert P.Ro + radius <= gap < P.Ro + radius + P.xi_m
    assert np.hypot(*(centre - run.x[k, :2])) - radius > P.Ri  # not on the robot
    # no collision with it (or anything), every bound held; the sensors saw it
    assert c.collision_free and c.min_unknown_clearance > 0
    assert c.bounds_hold, c.violations
    seen = np.vstack([p for t, p in run.sensed if t >= t0 and len(p)])
    assert (np.abs(np.linalg.norm(seen - centre, axis=1) - radius) < 1e-9).any()
    assert (result.unknown.clearance(centre[None]) <= 0).all()  # it is part of `unknown`


# -- everything at once, and several robots --------------------------------------------------------
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_all_faults_at_once_never_collide_and_never_crash(seed):
    faults = Faults(
        position_noise=0.01,
        heading_noise=math.radians(1.0),
        seed=seed,
        plant_parameters={"m": 1.05 * M_ROBOT, "Iz": 0.95 * IZ_ROBOT},
        torque_limit=P.tau_max,
        setpoint_delay=1,
        obstacle=InjectedObstacle(30.0, 0.1),
    )
    result = run_experiment(faults, 300.0)
    c = audit(result)
    note(f"all faults at once (seed {seed}, 300 s)", c)
    assert len(c.faults) == 5
    assert c.collision_free and c.min_unknown_clearance > 0
    assert c.max_plant_torque_ratio <= 1 + 1e-12


def test_several_robots_under_noise_report_every_contact():
    """Reactive avoidance between robots (the dissertation's, by sensing alone) is not
    certified: under noise two robots may touch. Static obstacles are still never hit, and a
    contact is reported, with its depth. (``reserve_bubbles`` prevents it: see below.)"""
    known, tasks = multi_robot_problem()
    settings_ = ExperimentSettings(t_max=120.0, faults=dataclasses.replace(NOISE, seed=3))
    result = Experiment(compiled_model("unicycle"), known, settings=settings_).run(tasks)
    distance = result.min_robot_distance()
    for i in range(len(result.robots)):
        c = audit(result, i)
        assert c.min_clearance > 0  # the walls and pillars
        others = [j for j in range(len(result.robots)) if j != i]
        own = float(result.distances[:, i, others].min())
        assert c.min_robot_distance == pytest.approx(own)
        assert ("robot_distance" in c.violations) == (own <= 2 * P.Ri)
    assert distance == pytest.approx(0.394, abs=0.001)  # README: 39.4 cm, inside contact
    FAULT_TALLY["3 robots, noise (120 s)"] = (
        f"min robot distance {100 * distance:.1f} cm (contact below {200 * P.Ri:.1f} cm)"
    )
    record("fault runs", FAULT_TALLY)


def reserved_gaps(result: ExperimentResult) -> np.ndarray:
    """Smallest gap between the discs (radius ``R + Ri``) of two robots' active bubbles at
    every plant sample [m]; a parked robot keeps the bubble it stopped in."""
    discs = []
    for run in result.robots:
        index = np.where(
            run.plant_segment_index >= 0, run.plant_segment_index, len(run.segments) - 1
        )
        bubbles = [run.segments[j].bubble for j in index]
        discs.append(np.array([[b.x, b.y, b.R + P.Ri] for b in bubbles]))
    gaps = [
        np.linalg.norm(a[:, :2] - b[:, :2], axis=1) - a[:, 2] - b[:, 2]
        for i, a in enumerate(discs)
        for b in discs[i + 1 :]
    ]
    return np.min(gaps, axis=0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_reserved_bubbles_keep_robots_apart_under_noise(seed):
    """With ``reserve_bubbles`` the robots' bubbles stay ``reservation_margin`` apart at every
    sample, so under the same noise that lets them touch without it, they never do."""
    known, tasks = multi_robot_problem()
    settings_ = ExperimentSettings(
        t_max=120.0, faults=dataclasses.replace(NOISE, seed=seed), reserve_bubbles=True
    )
    result = Experiment(compiled_model("unicycle"), known, settings=settings_).run(tasks)
    assert reserved_gaps(result).min() >= settings_.reservation_margin - 1e-12
    assert result.min_robot_distance() > 2 * P.Ri
    assert 0.555 < result.min_robot_distance() < 0.675  # README: 56-67 cm over seeds 1-3
    for i in range(len(result.robots)):
        c = audit(result, i)
        assert c.min_clearance > 0 and "robot_distance" not in c.violations
        # how far the noise took the body out of its bubble [m]: less than half the margin
        distance, radius = plant_in_bubble(result.robots[i])
        assert (distance - radius).max() < settings_.reservation_margin / 2
    FAULT_TALLY[f"3 robots, noise, reserved bubbles (seed {seed})"] = (
        f"min robot distance {100 * result.min_robot_distance():.1f} cm, bubbles at least "
        f"{100 * reserved_gaps(result).min():.1f} cm apart"
    )
    record("fault runs", FAULT_TALLY)


# -- the certificate's verdicts --------------------------------------------------------------------
finite_or_nan = st.one_of(st.floats(-2.0, 3.0), st.just(math.nan))


@settings(max_examples=200, derandomize=True, database=None, deadline=None)
@given(
    torque=finite_or_nan,
    kinetic=finite_or_nan,
    plant=finite_or_nan,
    level=finite_or_nan,
    increase=finite_or_nan,
    rho=finite_or_nan,
    clearance=finite_or_nan,
    distance=st.one_of(finite_or_nan, st.just(math.inf)),
)
def test_violations_name_exactly_the_failed_bounds(
    torque, kinetic, plant, level, increase, rho, clearance, distance
):
    """``violations`` is empty exactly when ``bounds_hold``; a NaN never passes for a bound."""
    c = RobotCertificate(
        max_torque_ratio=torque,
        max_kinetic_ratio=kinetic,
        max_plant_kinetic_ratio=plant,
        max_lyapunov_level=level,
        max_lyapunov_increase=increase,
        max_reset_increase=0.0,
        max_rho_ratio=rho,
        left_bubble=not rho < 1.0,
        min_clearance=clearance,
        min_unknown_clearance=math.inf,
        min_robot_distance=distance,
        unsafe_bubbles=0,
        goal_reached=True,
        final_position_error=0.0,
        final_heading_error=0.0,
        switches=1,
        time=1.0,
        robot_radius=P.Ri,
    )
    assert c.bounds_hold == (not c.violations)
    for name, value in (("torque", torque), ("kinetic_energy", kinetic), ("clearance", clearance)):
        if math.isnan(value):
            assert name in c.violations and math.isnan(c.violations[name])
    assert all(math.isnan(v) or v >= 0 for v in c.violations.values())
    assert c.as_dict()["holds"] == c.holds


def test_faults_are_validated():
    from switchpot.errors import SwitchpotError

    for bad in (
        {"position_noise": -0.01},
        {"heading_noise": math.nan},
        {"position_noise": "1 cm"},
        {"seed": -1},
        {"seed": 1.5},
        {"setpoint_delay": math.inf},
        {"torque_limit": 0.0},
        {"torque_limit": math.nan},
        {"setpoint_limits": (0.1,)},
        {"setpoint_limits": (0.1, -1.0)},
        {"plant_parameters": {"m": -1.0}},
        {"plant_parameters": {"m": "heavy"}},
        {"obstacle": "a rock"},
    ):
        with pytest.raises(SwitchpotError, match="Faults"):
            Faults(**bad)
    for bad in ({"time": -1.0}, {"time": math.inf}, {"radius": 0.0}, {"robot": -1}):
        with pytest.raises(SwitchpotError, match="InjectedObstacle"):
            InjectedObstacle(**{"time": 1.0, **bad})
    with pytest.raises(SwitchpotError, match="speed_time_constant"):
        ExperimentSettings(speed_time_constant=0.0, faults=Faults(torque_limit=0.7))
    known, unknown, task = experiment_problem()
    with pytest.raises(SwitchpotError, match="unknown parameter"):
        Experiment(
            compiled_model("unicycle"),
            known,
            settings=ExperimentSettings(faults=Faults(plant_parameters={"mass": 19.0})),
        )
    far = Faults(obstacle=InjectedObstacle(1.0, robot=3))
    with pytest.raises(SwitchpotError, match="robot"):
        Experiment(
            compiled_model("unicycle"), known, settings=ExperimentSettings(t_max=1.0, faults=far)
        ).run([task])
