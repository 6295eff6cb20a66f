"""Alg. 3.5.1 on the default maze: the certificate is earned (recomputed here independently),
FindFreeBubble's contract, and the errors for starts and goals the robot's bubble cannot hold."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from switchpot.geometry import Scene
from switchpot.maps import default_maze
from switchpot.scenario import default_scenario
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    Certificate,
    NavigationError,
    NavigationSettings,
    UnicycleNavigator,
)
from tests.conftest import compiled_model

P = UNICYCLE_CONTROL_TABLE_3_1


@functools.cache
def navigator() -> UnicycleNavigator:
    return UnicycleNavigator(compiled_model("unicycle"), default_maze().scene)


@functools.cache
def maze_run():
    scenario = default_scenario()
    return navigator().run(scenario.start, scenario.goal)


def test_default_maze_reaches_the_goal_with_every_bound():
    result = maze_run()
    c = result.certificate
    assert c.holds, c.as_dict()
    assert c.goal_reached and c.final_position_error <= P.delta * P.Ri
    assert c.final_heading_error <= math.radians(1.0)
    assert c.switches > 20  # it really switched its way through the maze
    assert [s.mode for s in result.segments][-1] == "final"


def test_the_maze_numbers_the_readme_and_report_give():
    """README / report.json: 237.0 s, 195 switches, |tau|/|tau|max 0.153, U_KE/U_KE_max 0.538,
    clearance 11.9 cm, 1.76 cm from the goal (the same run the generic navigator reproduces bit
    for bit: tests/switchpot/test_navigation_vehicles.py)."""
    result = maze_run()
    c = result.certificate
    assert (round(float(result.t[-1]), 2), c.switches) == (237.0, 195)
    assert (round(c.max_torque_ratio, 3), round(c.max_kinetic_ratio, 3)) == (0.153, 0.538)
    assert (round(100 * c.min_clearance, 1), round(100 * c.final_position_error, 2)) == (11.9, 1.76)


def test_certificate_numbers_are_recomputed_from_the_trajectory():
    """The bounds the certificate reports, recomputed from states and torques alone."""
    result = maze_run()
    m, Iz = 18.2, 0.39375
    torque = np.linalg.norm(result.tau, axis=1)
    kinetic = 0.5 * m * result.x[:, 3] ** 2 + 0.5 * Iz * result.x[:, 4] ** 2
    assert torque.max() <= P.tau_max
    assert kinetic.max() <= P.U_KE_max
    np.testing.assert_allclose(kinetic, result.kinetic_energy, rtol=1e-9, atol=1e-15)
    assert result.certificate.max_torque_ratio == pytest.approx(torque.max() / P.tau_max)
    # no collision: the robot's disc never touches an obstacle
    scene = default_maze().scene
    assert (scene.clearance(result.x[:, :2]) > P.Ri).all()
    # the robot never left its active bubble, at any sample
    frames = np.array([[s.bubble.x, s.bubble.y, s.bubble.R] for s in result.segments])
    active = frames[result.segment_index]
    assert (np.hypot(*(result.x[:, :2] - active[:, :2]).T) < active[:, 2]).all()


def test_lyapunov_never_increases_inside_a_bubble():
    result = maze_run()
    bubble_id = np.cumsum([s.switched for s in result.segments])[result.segment_index]
    same = bubble_id[1:] == bubble_id[:-1]
    dV = np.diff(result.lyapunov)[same]
    assert (dV <= 1e-9 * np.abs(result.lyapunov[:-1][same])).all()
    assert (dV < 0).mean() > 0.99  # strictly decreasing almost everywhere (Vdot = -Kd |nu|^2)


# (2.24), (2.33) and (2.45) at every switch, recomputed from the trajectory:
# tests/switchpot/test_switch_conditions.py


def test_find_free_bubble_contract():
    nav = navigator()
    scene = default_maze().scene
    robot = np.array([0.8, 0.8])
    target = np.array([1.3, 1.5])  # clearance 0.6 m > Ro
    centre = nav.find_free_bubble(robot, target)
    assert np.linalg.norm(centre - robot) <= nav.xi_m + 1e-12
    assert scene.bubble_is_free(centre, P.Ro)
    # straight towards the target when that is free
    direction = (target - robot) / np.linalg.norm(target - robot)
    np.testing.assert_allclose(centre, robot + nav.xi_m * direction, atol=1e-12)
    # the target itself when it is within reach: that is how the goal bubble is recognised
    near = target - 0.5 * nav.xi_m * direction
    np.testing.assert_array_equal(nav.find_free_bubble(near, target), target)


def test_find_free_bubble_detours_and_reports_a_blocked_robot():
    wall = Scene(2, segments=np.array([[[1.0, -5.0], [1.0, 5.0]]]))
    nav = UnicycleNavigator(compiled_model("unicycle"), wall)
    robot = np.array([1.0 - P.Ro - 0.05, 0.0])
    centre = nav.find_free_bubble(robot, np.array([3.0, 0.0]))
    assert centre is not None and wall.bubble_is_free(centre, P.Ro)
    assert centre[0] <= robot[0] + 0.05 + 1e-9  # cannot step through the wall
    boxed = Scene(2, bounds=([0.0, 0.0], [2 * P.Ro - 0.01, 2 * P.Ro - 0.01]))
    nav = UnicycleNavigator(compiled_model("unicycle"), boxed)
    assert nav.find_free_bubble(np.array([P.Ro, P.Ro]), np.array([5.0, 5.0])) is None


@pytest.mark.parametrize("which", ["start", "goal"])
def test_start_or_goal_too_close_to_an_obstacle_is_refused(which):
    scenario = default_scenario()
    start, goal = scenario.start.copy(), scenario.goal.copy()
    # 0.2 m from wall A: less than Ro = 0.406 m and than the smallest adaptive bubble's 0.223 m
    point = np.array([2.0 - 0.2, 1.0])
    if which == "start":
        start[:2] = point
    else:
        goal[:2] = point
    with pytest.raises(NavigationError, match=f"the {which}.*clearance") as err:
        navigator().run(start, goal)
    assert isinstance(err.value, ValueError)


def test_too_fast_start_is_refused():
    scenario = default_scenario()
    fast = np.array([*scenario.start, 0.5, 0.0])  # 2.3 J > U_KE_max
    with pytest.raises(NavigationError, match="infeasible"):
        navigator().run(fast, scenario.goal)


def test_settings_are_validated():
    with pytest.raises(ValueError, match="whole number"):
        NavigationSettings(dt=0.01, decision_period=0.155)
    with pytest.raises(ValueError, match="kp_fraction"):
        NavigationSettings(kp_fraction=1.0)


def test_certificate_fails_when_any_bound_fails():
    good = maze_run().certificate
    assert good.holds
    for change in (
        {"max_torque_ratio": 1.01},
        {"max_kinetic_ratio": 1.2},
        {"min_clearance": -0.01},
        {"left_bubble": True},
        {"max_lyapunov_increase": 1e-3},
        {"goal_reached": False},
    ):
        assert not dataclasses.replace(good, **change).holds
    assert isinstance(good, Certificate)


def test_a_robot_that_makes_no_progress_is_stopped_and_reported_as_stalled():
    """With the dissertation's choices (plan for the robot's disc, X axis at the target) this
    random room has a gap the robot's bubble cannot pass: the run ends early (not at t_max),
    safely inside the bubble, and says it stalled. Planned for the fixed bubble the same room is
    refused up front; with the default adaptive bubbles the robot passes the gap and arrives."""
    from switchpot.kinds.navigation import navigate
    from switchpot.planner import NoPathError
    from switchpot.sweep import random_scenario, scene_seed

    scenario = random_scenario(scene_seed(2005, 0))
    dissertation = dataclasses.replace(
        scenario.settings, plan_for="robot", bubble_axis="target", bubble_size="fixed"
    )
    c = navigate(dataclasses.replace(scenario, settings=dissertation)).certificate
    assert c.stalled and not c.goal_reached and not c.holds
    assert c.time < scenario.settings.t_max / 2
    assert not c.left_bubble and c.max_torque_ratio <= 1 and c.max_kinetic_ratio <= 1
    assert c.min_clearance > 0
    fixed = dataclasses.replace(scenario.settings, bubble_size="fixed")
    with pytest.raises(NoPathError):
        navigate(dataclasses.replace(scenario, settings=fixed))
    assert navigate(scenario).certificate.holds


@pytest.mark.parametrize(
    "point, message",
    [
        ([1.0, 1.7], r"the start \(1, 1.7\) lies inside an obstacle \(clearance -0.25 m\)"),
        ([5.0, 0.6], r"the start \(5, 0.6\) lies outside the map's bounds \(0, 0\) to \(4, 2.4\)"),
        ([-0.1, 0.6], r"outside the map's bounds"),
    ],
)
def test_a_start_inside_an_obstacle_or_off_the_map_is_named_as_such(point, message):
    from switchpot.examples import path
    from switchpot.scenario import load_scenario

    scenario = load_scenario(path("two_rooms"))
    start = scenario.start.copy()
    start[:2] = point
    model = compiled_model("unicycle")
    with pytest.raises(NavigationError, match=message) as error:
        UnicycleNavigator(model, scenario.scene).run(start, scenario.goal)
    assert "bubble_min_fraction" not in str(error.value) and "np.float64" not in str(error.value)


@pytest.mark.parametrize("bubble_size, fix", [("adaptive", "bubble_min_fraction"),
                                              ("fixed", 'bubble_size = "adaptive"')])  # fmt: skip
def test_no_path_advice_names_what_a_navigation_file_can_change(bubble_size, fix):
    from switchpot.errors import NoPathError
    from switchpot.examples import path
    from switchpot.scenario import load_scenario

    scenario = load_scenario(path("two_rooms"))
    from switchpot.geometry import Segment

    walled = Scene.from_obstacles(  # the door closed: a wall across the whole room
        [Segment([2.0, 0.0], [2.0, 2.4])], bounds=scenario.scene.bounds
    )
    settings = NavigationSettings(bubble_size=bubble_size)
    with pytest.raises(NoPathError, match="no path") as error:
        UnicycleNavigator(compiled_model("unicycle"), walled, settings=settings).run(
            scenario.start, scenario.goal
        )
    message = str(error.value)
    assert fix in message and "samples" not in message and "delta_offset" not in message
