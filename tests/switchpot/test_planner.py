"""The bubble planner (Alg. 1.2.1), its errors, densify_chain and the ready-made maps."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from switchpot.errors import (
    GoalInsideObstacleError,
    InvalidParameterError,
    NoPathError,
    PlannerError,
    StartInsideObstacleError,
    SwitchpotError,
)
from switchpot.geometry import Scene
from switchpot.maps import (
    MAZE_ROBOT_RADIUS,
    default_maze,
    random_circles,
    random_spheres,
    terrain_mesh,
)
from switchpot.planner import BubbleChain, densify_chain, fibonacci_sphere, plan_bubbles

TOL = 1e-9


def assert_valid_chain(
    chain: BubbleChain,
    scene: Scene,
    start: np.ndarray,
    goal: np.ndarray,
    robot_radius: float,
    delta_offset: float = 0.1,
) -> None:
    """Everything Alg. 1.2.1 guarantees about its output."""
    c, r = chain.centres(), chain.radii()
    n = len(chain)
    assert n >= 2
    # Joins start and goal: ordered start -> goal.
    np.testing.assert_array_equal(c[0], start)
    np.testing.assert_array_equal(c[-1], goal)
    assert chain[0].contains(start)
    # Parent links point one step towards the goal.
    assert [b.parent for b in chain] == [*range(1, n), None]
    # Every bubble is free: radius <= clearance of its centre (and within the cap).
    clear = scene.clearance(c)
    assert np.all(r <= clear + TOL)
    np.testing.assert_allclose([b.clearance for b in chain], clear, atol=TOL)
    if chain.radius_cap is not None:
        assert np.all(r <= chain.radius_cap + TOL)
    assert np.all(clear > robot_radius)
    # Inner bubbles passed the size test of the algorithm.
    assert np.all(clear[1:-1] > (1 + delta_offset) * robot_radius)
    gaps = np.linalg.norm(np.diff(c, axis=0), axis=1)
    # Consecutive bubbles overlap ...
    assert np.all(gaps < r[:-1] + r[1:])
    # ... and more strongly, each centre lies in the closure of the next bubble: children are
    # sampled on the boundary of their parent, and the start lies strictly inside the popped
    # bubble whose priority turned negative.
    assert np.all(gaps <= r[1:] * (1 + TOL) + TOL)
    np.testing.assert_allclose(gaps[1:], r[2:], rtol=TOL, atol=TOL)
    assert gaps[0] < r[1]
    # So the centre polyline stays inside the free union of the closed bubbles.
    assert scene.path_clearance(c, spacing=0.01 * r.min()) > 0.0
    assert chain.tree_size >= n - 1
    assert chain.time_total_s >= chain.time_clearance_s >= 0.0


# -- 2-D --------------------------------------------------------------------------------------


def test_default_maze_plan_is_valid_and_winding():
    scene, start, goal = default_maze()
    chain = plan_bubbles(scene, start, goal, MAZE_ROBOT_RADIUS)
    assert_valid_chain(chain, scene, start, goal, MAZE_ROBOT_RADIUS)
    assert 8.0 < chain.length() < 14.0
    heading = np.unwrap(np.arctan2(*np.diff(chain.centres(), axis=0).T[::-1]))
    turns = np.abs(np.diff(heading)) > math.radians(30)
    assert turns.sum() >= 3
    # The robot's fixed bubble Ro = 2 Ri fits through every passage the route needs.
    big = plan_bubbles(scene, start, goal, 2 * MAZE_ROBOT_RADIUS)
    assert_valid_chain(big, scene, start, goal, 2 * MAZE_ROBOT_RADIUS)


def test_same_seed_same_chain_and_cap_respected():
    scene, start, goal = random_circles(40, 10.0, seed=3)
    a = plan_bubbles(scene, start, goal, 0.2, seed=7)
    b = plan_bubbles(scene, start, goal, 0.2, seed=7)
    np.testing.assert_array_equal(a.centres(), b.centres())
    capped = plan_bubbles(scene, start, goal, 0.2, radius_cap=0.5)
    assert_valid_chain(capped, scene, start, goal, 0.2)
    assert capped.radii().max() <= 0.5


def test_start_inside_root_bubble_gives_two_bubbles():
    scene = Scene(2, ball_centres=[[5.0, 5.0]], ball_radii=[1.0])
    start, goal = np.array([0.0, 0.0]), np.array([1.0, 0.5])
    chain = plan_bubbles(scene, start, goal, 0.2)
    assert len(chain) == 2 and chain.tree_size == 2
    assert_valid_chain(chain, scene, start, goal, 0.2)


def test_empty_scene_needs_a_radius_cap():
    scene = Scene(2)
    with pytest.raises(PlannerError, match="radius_cap"):
        plan_bubbles(scene, [0, 0], [10, 0], 0.2)
    chain = plan_bubbles(scene, [0, 0], [10, 0], 0.2, radius_cap=1.0)
    assert_valid_chain(chain, scene, np.zeros(2), np.array([10.0, 0.0]), 0.2)


def ring(centre, ring_radius, k, r, dim=2):
    a = 2 * np.pi * np.arange(k) / k
    pts = np.column_stack([np.cos(a), np.sin(a)]) * ring_radius + centre
    return pts, np.full(k, r)


def test_goal_enclosed_by_ring_raises_no_path():
    centres, radii = ring(np.array([5.0, 5.0]), 2.0, 24, 0.4)  # overlapping: closed ring
    scene = Scene(2, ball_centres=centres, ball_radii=radii, bounds=([0, 0], [10, 10]))
    with pytest.raises(NoPathError, match="queue emptied") as info:
        plan_bubbles(scene, [1.0, 1.0], [5.0, 5.0], 0.2)
    assert isinstance(info.value, PlannerError) and isinstance(info.value, SwitchpotError)
    assert "(1, 1)" in str(info.value) and "(5, 5)" in str(info.value)
    # The same ring with a gap (three circles removed) lets the robot in.
    scene_gap = Scene(2, ball_centres=centres[3:], ball_radii=radii[3:], bounds=([0, 0], [10, 10]))
    chain = plan_bubbles(scene_gap, [1.0, 1.0], [5.0, 5.0], 0.2)
    assert_valid_chain(chain, scene_gap, np.array([1.0, 1.0]), np.array([5.0, 5.0]), 0.2)


def test_max_bubbles_reached_says_so():
    scene, start, goal = default_maze()
    with pytest.raises(NoPathError, match="max_bubbles=5"):
        plan_bubbles(scene, start, goal, MAZE_ROBOT_RADIUS, max_bubbles=5)


@pytest.mark.parametrize(
    ("start", "goal", "error"),
    [
        ([5.0, 5.0], [9.0, 9.0], StartInsideObstacleError),  # inside the circle
        ([6.1, 5.0], [9.0, 9.0], StartInsideObstacleError),  # clear by 0.1 < robot radius
        ([0.1, 3.0], [9.0, 9.0], StartInsideObstacleError),  # too close to the bounds
        ([9.0, 9.0], [5.5, 5.0], GoalInsideObstacleError),
        ([9.0, 9.0], [9.9, 9.9], GoalInsideObstacleError),
    ],
)
def test_start_or_goal_in_collision_raises(start, goal, error):
    scene = Scene(2, ball_centres=[[5.0, 5.0]], ball_radii=[1.0], bounds=([0, 0], [10, 10]))
    with pytest.raises(error) as info:
        plan_bubbles(scene, start, goal, 0.2)
    msg = str(info.value)
    assert "clearance" in msg and "robot radius 0.2" in msg
    assert isinstance(info.value, PlannerError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"robot_radius": 0.0},
        {"delta_offset": -0.1},
        {"samples": 2},
        {"radius_cap": 0.21},
        {"max_bubbles": 0},
    ],
)
def test_bad_arguments_raise(kwargs):
    scene = Scene(2, ball_centres=[[5.0, 5.0]], ball_radii=[1.0])
    args = {"robot_radius": 0.2, **kwargs}
    with pytest.raises(InvalidParameterError):
        plan_bubbles(scene, [0.0, 0.0], [9.0, 9.0], **args)
    with pytest.raises(InvalidParameterError):
        plan_bubbles(scene, [0.0, 0.0, 0.0], [9.0, 9.0], 0.2)


@settings(max_examples=50, deadline=None, derandomize=True)
@given(
    n=st.integers(0, 60),
    seed=st.integers(0, 2**31 - 1),
    coverage=st.floats(0.05, 0.45),
    robot_radius=st.floats(0.1, 0.35),
)
def test_random_circle_scenes_give_a_valid_chain_or_no_path(n, seed, coverage, robot_radius):
    scene, start, goal = random_circles(n, 10.0, seed, coverage=coverage, robot_radius=robot_radius)
    try:
        chain = plan_bubbles(scene, start, goal, robot_radius, seed=seed, max_bubbles=20_000)
    except NoPathError as e:
        assert "queue emptied" in str(e)
        return
    assert_valid_chain(chain, scene, start, goal, robot_radius)


# -- 3-D --------------------------------------------------------------------------------------


def test_fibonacci_sphere_is_unit_and_balanced():
    d = fibonacci_sphere(200)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.abs(d.mean(axis=0)).max() < 0.02


@pytest.mark.parametrize("terrain_cells", [0, 10])
def test_3d_spheres_and_terrain_plan_is_valid(terrain_cells):
    scene, start, goal = random_spheres(60, 10.0, seed=2, terrain_cells=terrain_cells)
    assert scene.triangles.shape[0] == 2 * terrain_cells**2
    chain = plan_bubbles(scene, start, goal, 0.5)
    assert_valid_chain(chain, scene, start, goal, 0.5)
    assert chain.dim == 3


def test_3d_goal_in_closed_box_of_triangles_raises_no_path():
    # A closed cube of 12 triangles around the goal, in a bounded room.
    corners = np.array(list(itertools.product((4.0, 6.0), repeat=3)))  # index 4x + 2y + z
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    tris = np.array([corners[[q[0], q[1], q[2]]] for q in quads]
                    + [corners[[q[0], q[2], q[3]]] for q in quads])
    scene = Scene(3, triangles=tris, bounds=(np.zeros(3), np.full(3, 10.0)))
    with pytest.raises(NoPathError):
        plan_bubbles(scene, [1.0, 1.0, 1.0], [5.0, 5.0, 5.0], 0.3)
    # A tiny robot inside the box still plans to the goal from inside.
    chain = plan_bubbles(scene, [4.5, 4.5, 4.5], [5.0, 5.0, 5.0], 0.3)
    assert_valid_chain(chain, scene, np.full(3, 4.5), np.full(3, 5.0), 0.3)


def test_terrain_mesh_is_a_height_field():
    tris = terrain_mesh(6, 10.0, 2.0, seed=1, base=1.0)
    assert tris.shape == (72, 3, 3)
    z = tris[..., 2]
    assert z.min() == pytest.approx(1.0) and z.max() == pytest.approx(3.0)
    # Every triangle's footprint is half of a 10/6 m grid cell.
    e1, e2 = tris[:, 1, :2] - tris[:, 0, :2], tris[:, 2, :2] - tris[:, 0, :2]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    np.testing.assert_allclose(area, 0.5 * (10 / 6) ** 2)


# -- densify_chain (Sec. 5.4.1) ---------------------------------------------------------------


@pytest.mark.parametrize("dim", [2, 3])
def test_densify_shrinks_and_makes_each_centre_well_inside_the_next(dim):
    if dim == 2:
        scene, start, goal = default_maze()
        robot, half = MAZE_ROBOT_RADIUS, MAZE_ROBOT_RADIUS
    else:
        scene, start, goal = random_spheres(60, 10.0, seed=4, terrain_cells=6)
        robot, half = 0.5, 0.5
    chain = plan_bubbles(scene, start, goal, robot)
    dense = densify_chain(chain, scene, shrink=half, enclose=0.5)
    c, r = dense.centres(), dense.radii()
    assert len(dense) > len(chain) and dense.shrink == half
    np.testing.assert_array_equal(c[0], start)
    np.testing.assert_array_equal(c[-1], goal)
    assert np.all(r > 0.0)
    assert np.all(r <= scene.clearance(c) - half + TOL)
    assert np.all(np.linalg.norm(np.diff(c, axis=0), axis=1) <= 0.5 * r[1:] + TOL)
    # The planner's own bubbles are all kept, in order, shrunk by the half size.
    orig = [b for b in dense if not b.auxiliary]
    np.testing.assert_allclose([b.radius for b in orig], chain.radii() - half)
    assert [b.parent for b in dense] == [*range(1, len(dense)), None]


def test_densify_rejects_a_vehicle_that_does_not_fit():
    scene, start, goal = default_maze()
    chain = plan_bubbles(scene, start, goal, MAZE_ROBOT_RADIUS)
    with pytest.raises(PlannerError, match="does not fit"):
        densify_chain(chain, scene, shrink=2 * chain.radii().min())
    with pytest.raises(InvalidParameterError):
        densify_chain(chain, scene, enclose=0.0)
