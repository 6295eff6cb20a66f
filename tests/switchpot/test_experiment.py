"""Sec. 3.6 experiment loop, reactive multi-robot avoidance and kinematic switching: the runs
reach their goals with every bound, recomputed here from the trajectories; the ray caster
against analytic distances and an independent sphere tracer; the sensing is what keeps the
robot off the obstacles the plan ignored."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from switchpot.control import BubbleFrame
from switchpot.geometry import Scene
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationError,
    UnicycleNavigator,
    kinematic_gains,
    unicycle_speed_suprema,
)
from switchpot.vehicles.unicycle.experiment import (
    Experiment,
    ExperimentSettings,
    RobotTask,
    SensorRing,
    cast_rays,
    cast_rays_in_scene,
    experiment_problem,
    multi_robot_problem,
    sensed_obstacles,
)
from switchpot.vehicles.unicycle.jobs import run_experiment_scenario
from switchpot.vehicles.unicycle.kinematic import (
    KinematicNavigator,
    KinematicSettings,
    kinematic_problem,
)
from tests.conftest import compiled_model
from tests.properties.test_faults import reserved_gaps

P = UNICYCLE_CONTROL_TABLE_3_1
M_ROBOT, IZ_ROBOT = 18.2, 0.39375  # Table 3.1


# -- cached runs ---------------------------------------------------------------------------------
@functools.cache
def experiment_run():
    known, unknown, task = experiment_problem()
    return Experiment(compiled_model("unicycle"), known, unknown).run([task])


@functools.cache
def multi_run():
    known, tasks = multi_robot_problem()
    return Experiment(compiled_model("unicycle"), known).run(tasks)


@functools.cache
def blind_run():
    """The plain navigator on the known maze: what the robot does without its sensors."""
    known, _, task = experiment_problem()
    return UnicycleNavigator(compiled_model("unicycle"), known).run(task.start, task.goal)


@functools.cache
def kinematic_run():
    scene, start, goal = kinematic_problem()
    navigator = KinematicNavigator(compiled_model("unicycle"), scene)
    return navigator, navigator.run(start, goal)


def _kinetic(nu: np.ndarray) -> np.ndarray:
    return 0.5 * M_ROBOT * nu[:, 0] ** 2 + 0.5 * IZ_ROBOT * nu[:, 1] ** 2


def _plant_rho_ratio(run) -> np.ndarray:
    moving = run.plant_segment_index >= 0
    bubbles = [run.segments[j].bubble for j in run.plant_segment_index[moving]]
    centres = np.array([[b.x, b.y] for b in bubbles])
    radii = np.array([b.R for b in bubbles])
    return np.linalg.norm(run.x[moving, :2] - centres, axis=1) / radii


# -- ray caster ----------------------------------------------------------------------------------
def _sphere_trace(scene: Scene, origins, directions, max_range, iterations=3000):
    """First hit by sphere tracing on ``Scene.clearance`` (independent of the caster): step by
    the clearance, which can never jump over an obstacle. Returns distances (inf: miss) and
    whether each ray converged (grazing rays converge slowly)."""
    t = np.zeros(len(origins))
    active = np.ones(len(origins), dtype=bool)
    hit = np.zeros(len(origins), dtype=bool)
    for _ in range(iterations):
        if not active.any():
            break
        c = scene.clearance(origins[active] + t[active, None] * directions[active])
        idx = np.flatnonzero(active)
        done = c < 1e-10
        hit[idx[done]] = True
        t[idx[~done]] += c[~done]
        gone = t[idx] > max_range
        active[idx[done | gone]] = False
    out = np.where(hit, t, np.inf)
    return out, ~active


@seed(20051)
@settings(max_examples=60, deadline=None)
@given(
    centre=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    radius=st.floats(0.05, 1.0),
    distance=st.floats(1.05, 4.0),
    impact=st.floats(-1.5, 1.5),
    bearing=st.floats(-math.pi, math.pi),
)
def test_ray_meets_a_circle_at_the_analytic_distance(centre, radius, distance, impact, bearing):
    c = np.array(centre)
    u = np.array([math.cos(bearing), math.sin(bearing)])
    n = np.array([-u[1], u[0]])
    b = impact * radius  # signed offset of the ray's line from the centre
    origin = c - distance * radius * u + b * n
    t = cast_rays(origin[None], u[None], 10.0, centres=c[None], radii=[radius])[0]
    if abs(b) < radius * (1 - 1e-9):
        expected = distance * radius - math.sqrt(radius**2 - b**2)
        assert t == pytest.approx(expected, rel=1e-9, abs=1e-12)
    elif abs(b) > radius * (1 + 1e-9):
        assert t == math.inf
    # pointing away never hits
    assert cast_rays(origin[None], -u[None], 10.0, centres=c[None], radii=[radius])[0] == math.inf


@seed(20052)
@settings(max_examples=60, deadline=None)
@given(
    a=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    b=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    s=st.floats(-0.5, 1.5),
    t_hit=st.floats(0.01, 3.0),
    bearing=st.floats(-math.pi, math.pi),
)
def test_ray_meets_a_segment_at_the_analytic_distance(a, b, s, t_hit, bearing):
    a, b = np.array(a), np.array(b)
    e = b - a
    u = np.array([math.cos(bearing), math.sin(bearing)])
    length = float(np.hypot(*e))
    if length < 0.05 or abs(u[0] * e[1] - u[1] * e[0]) < 0.05 * length:
        return  # degenerate segment or a ray nearly along it
    point = a + s * e  # where the ray crosses the segment's line
    origin = point - t_hit * u
    t = cast_rays(origin[None], u[None], 10.0, segments=np.array([[a, b]]))[0]
    if 1e-9 < s < 1 - 1e-9:
        assert t == pytest.approx(t_hit, rel=1e-9, abs=1e-12)
    elif s < -1e-9 or s > 1 + 1e-9:
        assert t == math.inf
    assert cast_rays(origin[None], u[None], 0.99 * t_hit, segments=np.array([[a, b]]))[0] == (
        math.inf
    )  # out of range


def test_ray_from_inside_the_bounds_exits_at_the_nearest_wall():
    scene = Scene(2, bounds=([0.0, 0.0], [4.0, 3.0]))
    rng = np.random.default_rng(7)
    origins = rng.uniform([0.1, 0.1], [3.9, 2.9], size=(200, 2))
    angles = rng.uniform(-np.pi, np.pi, 200)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    with np.errstate(divide="ignore"):
        tx = np.where(u[:, 0] > 0, (4.0 - origins[:, 0]) / u[:, 0], -origins[:, 0] / u[:, 0])
        ty = np.where(u[:, 1] > 0, (3.0 - origins[:, 1]) / u[:, 1], -origins[:, 1] / u[:, 1])
    expected = np.minimum(np.abs(tx), np.abs(ty))
    np.testing.assert_allclose(cast_rays_in_scene(scene, origins, u, 10.0), expected, rtol=1e-12)


@seed(20053)
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_ray_caster_agrees_with_sphere_tracing_in_a_cluttered_scene(data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31 - 1)))
    k = data.draw(st.integers(1, 6))
    centres = rng.uniform(0.5, 4.5, size=(k, 2))
    radii = rng.uniform(0.1, 0.5, size=k)
    segs = rng.uniform(0.2, 4.8, size=(data.draw(st.integers(0, 4)), 2, 2))
    scene = Scene(
        2, ball_centres=centres, ball_radii=radii, segments=segs, bounds=([0.0, 0.0], [5.0, 5.0])
    )
    origins = rng.uniform(0.05, 4.95, size=(64, 2))
    origins = origins[scene.clearance(origins) > 0.01]
    angles = rng.uniform(-np.pi, np.pi, len(origins))
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    cast = cast_rays_in_scene(scene, origins, u, 3.0)
    traced, converged = _sphere_trace(scene, origins, u, 3.0)
    assert converged.mean() > 0.9  # only grazing rays may still be creeping
    np.testing.assert_allclose(cast[converged], traced[converged], rtol=0, atol=1e-8)
    hits = np.isfinite(cast)
    points = origins[hits] + cast[hits, None] * u[hits]
    np.testing.assert_allclose(scene.clearance(points), 0.0, atol=1e-9)  # on a surface


def test_sensor_ring_sees_unknown_obstacles_and_ignores_the_known_map():
    known, unknown, _ = experiment_problem()
    true = known.extended(ball_centres=unknown.ball_centres, ball_radii=unknown.ball_radii)
    c, r = unknown.ball_centres[0], unknown.ball_radii[0]
    pose = [c[0] - 0.55, c[1], 0.0]  # facing the first unknown circle, 0.55 m away
    ring = SensorRing()
    scan = ring.scan(pose, P.Ri, true)
    assert scan.distances[0] == pytest.approx(0.55 - r - P.Ri, abs=1e-12)  # the ray ahead
    np.testing.assert_allclose(
        np.linalg.norm(scan.origins - np.array(pose[:2]), axis=1), P.Ri, rtol=1e-12
    )
    centres, radii, segments = sensed_obstacles(
        scan, known, hit_radius=0.05, explained_tolerance=0.02, join_distance=0.4
    )
    # every hit on the unknown circle is kept, every hit on the known map dropped
    on_unknown = np.abs(np.linalg.norm(scan.points - c, axis=1) - r) < 1e-9
    assert len(centres) == int((scan.hit & on_unknown).sum()) >= 1
    np.testing.assert_allclose(np.abs(np.linalg.norm(centres - c, axis=1) - r), 0, atol=1e-9)
    assert (radii == 0.05).all() and segments.shape[1:] == (2, 2)


# -- the Sec. 3.6 experiment ---------------------------------------------------------------------
def test_experiment_reaches_the_goal_with_every_bound():
    run = experiment_run().robots[0]
    c = run.certificate
    assert c.holds, c.as_dict()
    assert c.goal_reached and c.final_position_error <= P.delta * P.Ri
    assert c.final_heading_error <= math.radians(1.0)
    assert c.max_torque_ratio <= 1 and c.max_kinetic_ratio <= 1
    assert c.max_plant_kinetic_ratio <= 1
    assert c.max_lyapunov_level < 1 and not c.left_bubble
    assert c.min_unknown_clearance > 0 and c.min_clearance > 0
    assert c.unsafe_bubbles == 0  # no bubble ever met an obstacle, known or sensed
    assert [s.mode for s in run.segments][-1] == "final"


def test_experiment_bounds_recomputed_from_the_trajectories():
    result = experiment_run()
    run = result.robots[0]
    # onboard model: torque and energy bounds
    assert np.linalg.norm(run.tau, axis=1).max() <= P.tau_max
    np.testing.assert_allclose(
        _kinetic(run.onboard_x[:, 3:5]), run.kinetic_energy, rtol=1e-9, atol=1e-15
    )
    assert run.kinetic_energy.max() <= P.U_KE_max
    # the physical robot: energy, containment in its active bubble, no collision
    assert _kinetic(run.x[:, 3:5]).max() <= P.U_KE_max
    assert (_plant_rho_ratio(run) < 1).all()
    true = result.known.extended(
        ball_centres=result.unknown.ball_centres, ball_radii=result.unknown.ball_radii
    )
    assert (true.clearance(run.x[:, :2]) > P.Ri).all()
    assert (result.unknown.clearance(run.x[:, :2]) > P.Ri).all()
    # V never rises between RK4 steps of one onboard integration (resets excluded)
    steps = round(result.settings.sample_period / result.settings.dt)
    V = run.lyapunov.reshape(-1, steps)
    assert (np.diff(V, axis=1) <= 1e-9 * np.abs(V[:, :-1])).all()


def test_experiment_loop_restarts_from_the_measurement_and_sends_end_speeds():
    result = experiment_run()
    run, s = result.robots[0], result.settings
    steps = round(s.sample_period / s.dt)
    per_sample = s.plant_steps
    starts = run.onboard_x[::steps]  # onboard state at the start of each sample
    measured = run.x[:-1:per_sample][: len(starts)]
    np.testing.assert_array_equal(starts, measured)  # re-seeded from the plant
    # the plant's speed loop is linear and decoupled, so RK4 shrinks the gap to the set-point
    # by exactly its stability polynomial per step, close to exp(-Ts / T) per sample
    before = run.x[:-1:per_sample, 3:5][: len(run.setpoints)]
    after = run.x[per_sample::per_sample, 3:5][: len(run.setpoints)]
    z = -s.sample_period / per_sample / s.speed_time_constant
    rk4 = (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** per_sample
    assert rk4 == pytest.approx(math.exp(-s.sample_period / s.speed_time_constant), rel=2e-3)
    np.testing.assert_allclose(
        after - run.setpoints, rk4 * (before - run.setpoints), rtol=1e-9, atol=1e-15
    )


def test_sensing_matters():
    """The plan ignores the unknown circles: its bubbles intersect them and the blind robot
    drives into them; the sensing robot saw each of them and kept clear."""
    result = experiment_run()
    run = result.robots[0]
    unknown = result.unknown
    plan_c, plan_r = run.plan.centres(), run.plan.radii()
    gap = np.linalg.norm(plan_c[:, None] - unknown.ball_centres[None], axis=2)
    assert (gap < plan_r[:, None] + unknown.ball_radii[None]).any()
    blind = blind_run()
    assert (unknown.clearance(blind.x[:, :2]) - P.Ri).min() < 0  # collides without sensors
    assert run.certificate.min_unknown_clearance > 0
    seen = run.sensed_points()
    for c, r in zip(unknown.ball_centres, unknown.ball_radii, strict=True):
        assert (np.abs(np.linalg.norm(seen - c, axis=1) - r) < 1e-9).any()


def test_experiment_refuses_a_start_on_an_unknown_obstacle():
    known, unknown, task = experiment_problem()
    c = unknown.ball_centres[0]
    bad = RobotTask("robot", (c[0] - 0.3, c[1], 0.0), task.goal)
    with pytest.raises(NavigationError, match="first bubble"):
        Experiment(compiled_model("unicycle"), known, unknown).run([bad])


def test_experiment_settings_are_validated():
    with pytest.raises(ValueError, match="whole number of sample"):
        ExperimentSettings(decision_period=0.1)
    with pytest.raises(ValueError, match="time constant|speed"):
        Experiment(
            compiled_model("unicycle"),
            experiment_problem()[0],
            settings=dataclasses.replace(ExperimentSettings(), speed_time_constant=-1.0),
        )
    with pytest.raises(ValueError, match="rays"):
        SensorRing(rays=2)
    with pytest.raises(ValueError, match="containment_margin"):
        ExperimentSettings(containment_margin=1.0)


# -- several robots ------------------------------------------------------------------------------
def test_multi_robot_no_collision_and_who_reached():
    result = multi_run()
    robots = result.robots
    assert len(robots) == 3
    centres = np.stack([r.x[:, :2] for r in robots], axis=1)  # same time grid for all
    for i in range(3):
        for j in range(i + 1, 3):
            d = np.linalg.norm(centres[:, i] - centres[:, j], axis=1)
            assert d.min() > 2 * P.Ri, (robots[i].name, robots[j].name, d.min())
    assert result.min_robot_distance() == pytest.approx(
        min(
            np.linalg.norm(centres[:, i] - centres[:, j], axis=1).min()
            for i in range(3)
            for j in range(i + 1, 3)
        )
    )
    assert result.min_robot_distance() < 1.0  # the routes cross: they did meet
    for r in robots:
        c = r.certificate
        assert c.bounds_hold, (r.name, c.as_dict())
        assert (result.known.clearance(r.x[:, :2]) > P.Ri).all()
        assert (_plant_rho_ratio(r) < 1).all()
        assert len(r.sensed_points()) > 0  # each saw the others
        assert not c.stalled  # stall detection (stall_time 60 s) leaves this scenario alone
        # "reached" is what the final state says
        assert c.goal_reached == (
            c.final_position_error <= P.delta * P.Ri
            and c.final_heading_error <= math.radians(1.0)
            and c.time < result.t[-1] + 1e-9
        )
    reached = {r.name: r.certificate.goal_reached for r in robots}
    print("multi-robot reached:", reached)
    assert all(reached.values())  # this scenario's outcome (not guaranteed in general)


def test_reserved_bubbles_all_robots_reach_their_goals_with_bubbles_apart():
    """Bubble reservation (``reserve_bubbles``): the three crossing robots still reach their
    goals with every bound held, and their bubbles never come within the margin of each other
    (checked at every plant sample from the segments each robot used)."""
    known, tasks = multi_robot_problem()
    settings_ = ExperimentSettings(reserve_bubbles=True)
    result = Experiment(compiled_model("unicycle"), known, settings=settings_).run(tasks)
    for r in result.robots:
        c = r.certificate
        assert c.goal_reached and c.bounds_hold, (r.name, c.violations)
    assert reserved_gaps(result).min() >= settings_.reservation_margin - 1e-12
    assert result.min_robot_distance() > 2 * P.Ri + settings_.reservation_margin


@pytest.mark.parametrize(
    ("starts", "goals", "match"),
    [
        ([(1.0, 1.0), (1.7, 1.0)], [(1.0, 3.0), (3.0, 3.0)], "start with bubbles"),
        ([(1.0, 1.0), (3.0, 1.0)], [(1.8, 3.0), (2.4, 3.0)], "goals of robots"),
    ],
)
def test_reserved_bubbles_refuse_starts_or_goals_too_close(starts, goals, match):
    scene = Scene(2, bounds=([0.0, 0.0], [4.0, 4.0]))
    tasks = [
        RobotTask(f"r{i}", (*s, 0.0), (*g, 0.0))
        for i, (s, g) in enumerate(zip(starts, goals, strict=True))
    ]
    experiment = Experiment(
        compiled_model("unicycle"), scene, settings=ExperimentSettings(reserve_bubbles=True)
    )
    with pytest.raises(NavigationError, match=match):
        experiment.run(tasks)
    # without the reservation the same tasks are accepted (the avoidance is then reactive)
    free = Experiment(compiled_model("unicycle"), scene, settings=ExperimentSettings(t_max=0.3))
    assert len(free.run(tasks).robots) == 2


def test_reservation_settings_are_checked():
    with pytest.raises(ValueError, match="reserve_bubbles"):
        ExperimentSettings(reserve_bubbles=1)
    with pytest.raises(ValueError, match="reservation_margin"):
        ExperimentSettings(reservation_margin=-0.01)
    with pytest.raises(ValueError, match="reservation_margin"):
        ExperimentSettings(reservation_margin=math.inf)


def _corridor_deadlock(stall_time: float, t_max: float):
    """Two robots with reserved bubbles meeting head-on in a 1 m corridor: a bubble of radius
    ``Ro = 0.406 m`` fits only with its centre within 0.094 m of the centre line, so neither
    can pass the other's reserved disc, and each one's goal lies beyond the other robot."""
    scene = Scene(2, bounds=([0.0, 0.0], [5.0, 1.0]))
    tasks = [
        RobotTask("east", (0.6, 0.5, 0.0), (4.0, 0.5, 0.0)),
        RobotTask("west", (4.4, 0.5, math.pi), (1.0, 0.5, math.pi)),
    ]
    settings_ = ExperimentSettings(reserve_bubbles=True, stall_time=stall_time, t_max=t_max)
    return Experiment(compiled_model("unicycle"), scene, settings=settings_).run(tasks)


def test_a_deadlock_of_reserved_bubbles_runs_to_t_max_without_stall_detection():
    """The deadlock is real: with ``stall_time >= t_max`` (never stop early) neither robot
    reaches its goal, and the run lasts until ``t_max`` with both still trying."""
    result = _corridor_deadlock(stall_time=60.0, t_max=60.0)
    assert result.t[-1] == pytest.approx(60.0)
    for r in result.robots:
        c = r.certificate
        assert not c.goal_reached and not c.stalled and c.time == pytest.approx(60.0)
        assert c.bounds_hold, (r.name, c.violations)
        # each is still far from its goal, on the near side of the other robot
        assert c.final_position_error > 1.0


def test_stall_detection_ends_a_deadlock_of_reserved_bubbles():
    """With ``stall_time = 5 s`` each deadlocked robot is stopped as stalled once its centre
    has moved less than ``Ri`` in 5 s; the run ends long before ``t_max``, with no collision and
    every bound held, and each stalled robot stays parked in the bubble it had."""
    stall_time, t_max = 5.0, 120.0
    result = _corridor_deadlock(stall_time, t_max)
    assert result.t[-1] < 40.0  # they meet after ~20 s: well before t_max
    for r in result.robots:
        c = r.certificate
        assert c.stalled and not c.goal_reached and not c.holds, (r.name, c.as_dict())
        assert c.as_dict()["stalled"] is True and c.as_dict()["holds"] is False
        assert c.bounds_hold and c.collision_free, (r.name, c.violations)
        assert stall_time <= c.time < result.t[-1] + 1e-9
        # the verdict, recomputed from the trajectory at the decisions of the last window
        decisions = np.isclose(np.mod(r.t + 1e-9, 0.15), 0.0, atol=1e-6)
        window = decisions & (r.t >= c.time - stall_time - 1e-9) & (r.t <= c.time + 1e-9)
        stop = np.flatnonzero(window)[-1]
        assert np.linalg.norm(r.x[window, :2] - r.x[stop, :2], axis=1).max() < P.Ri
        # parked from then on: zero set-points, the same bubble (kept, and still checked)
        after = r.setpoint_t >= c.time - 1e-9
        assert after.any() and not r.setpoints[after].any()
        kept = r.plant_segment_index[stop:]
        assert (kept == len(r.segments) - 1).all()
        assert (_plant_rho_ratio(r)[stop:] < 1).all()
        assert np.linalg.norm(r.x[stop:, :2] - r.x[stop, :2], axis=1).max() < 0.05
    assert result.min_robot_distance() > 2 * P.Ri


def test_stall_time_is_validated():
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="stall_time"):
            ExperimentSettings(stall_time=bad)
    with pytest.raises(ValueError, match="stall_time"):
        ExperimentSettings(stall_time="60")


# -- kinematic switching -------------------------------------------------------------------------
def test_kinematic_switching_reaches_the_goal_within_the_speed_limits():
    navigator, result = kinematic_run()
    c = result.certificate
    lim = result.limits
    assert c.holds, c.as_dict()
    assert np.abs(result.nu[:, 0]).max() <= lim.v_max
    assert np.abs(result.nu[:, 1]).max() <= lim.w_max
    assert (result.rho_ratio < 1).all()
    scene = kinematic_problem()[0]
    assert (scene.clearance(result.q[:, :2]) > P.Ri).all()
    assert c.goal_reached and c.final_position_error <= P.delta * P.Ri
    assert c.switches > 20
    # V = U_Sigma never rises inside one bubble
    bubble_id = np.cumsum([s.switched for s in result.segments])[result.segment_index]
    same = bubble_id[1:] == bubble_id[:-1]
    assert (np.diff(result.potential)[same] <= 1e-12).all()


def test_kinematic_gains_follow_3_29_and_table_3_2():
    navigator, result = kinematic_run()
    lim = KinematicSettings()
    for kind, v_table, w_table in (("A", 10.65178, 0.306647), ("B", 9.75369, 0.504752)):
        sup = unicycle_speed_suprema(kind, P)
        assert sup.v_s == pytest.approx(v_table, rel=1e-3)
        assert sup.w_s == pytest.approx(w_table, rel=1e-3)
        assert navigator.gains(kind, P.R) == kinematic_gains(lim.v_max, lim.w_max, sup.v_s, sup.w_s)
    # the commanded speeds are the law's at the recorded configurations
    k = np.arange(0, len(result.t) - 1, 997)
    for i in k:
        seg = result.segments[result.segment_index[i]]
        nu = np.asarray(
            navigator.laws[seg.kind](result.q[i], navigator.params(seg.kind, seg.bubble))
        )
        np.testing.assert_allclose(nu.ravel(), result.nu[i], rtol=1e-12, atol=1e-15)


def test_kinematic_feasibility_is_geometric_only():
    navigator, _ = kinematic_run()
    bubble = BubbleFrame(0.0, 0.0, 0.0, P.R)
    deep = np.array([0.5 * P.R, 0.0, 0.0, 5.0, 5.0])  # any speed: the kinematic robot has none
    assert navigator.check_geometric_feasibility(deep, bubble, "B") == navigator.gains("B", P.R)[0]
    edge = np.array([0.995 * P.R, 0.0, 0.0, 0.0, 0.0])  # beyond eps_max = 0.99
    assert navigator.check_geometric_feasibility(edge, bubble, "B") is None
    outside = np.array([1.2 * P.R, 0.0, 0.0, 0.0, 0.0])
    assert navigator.check_geometric_feasibility(outside, bubble, "A") is None


# -- scenarios and figures -----------------------------------------------------------------------
def test_kinematic_scenario_writes_figures_and_summary(tmp_path):
    import json

    info = run_experiment_scenario("kinematic", tmp_path)
    assert info["certificate"]["holds"]
    for name in ("map.png", "speeds.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "summary.json").read_text())["scenario"] == "kinematic"
    with pytest.raises(ValueError, match="unknown experiment scenario"):
        run_experiment_scenario("nope", tmp_path)


def test_experiment_figures(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from switchpot.vehicles.unicycle import experiment_plots as plots

    for result in (experiment_run(), multi_run()):
        figures = [plots.plot_experiment_map(result), plots.plot_experiment_speeds(result)]
        if len(result.robots) > 1:
            figures.append(plots.plot_robot_separation(result))
        for fig in figures:
            assert fig.axes
            plt.close(fig)
    assert len(plots.plot_experiment_speeds(multi_run()).axes) == 9
    plt.close("all")
    gif = plots.animate_experiment(multi_run(), tmp_path / "run.gif", frames=3)
    assert gif.stat().st_size > 0
