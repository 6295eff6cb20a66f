"""The built-in problems of the Sec. 3.6 loop: the ``experiment`` maze with circles the planner
does not know (:func:`experiment_problem`), Fig. 3.8's own limits for it (:func:`fig3_8_limits`)
and the ``multi-robot`` room of three crossing robots (:func:`multi_robot_problem`).

Apart from the loop because they are data (scenes and tasks), read by the jobs, the benchmarks
and the tests.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from switchpot.geometry import Scene
from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1, BubbleControlParameters
from switchpot.vehicles.unicycle.experiment.settings import ExperimentSettings, RobotTask

__all__ = ["experiment_problem", "fig3_8_limits", "multi_robot_problem"]


def experiment_problem() -> tuple[Scene, Scene, RobotTask]:
    """The ``experiment`` scenario: the default maze, plus unknown circles on the planned route.

    Returns
    -------
    known : Scene
        :func:`switchpot.maps.default_maze`.
    unknown : Scene
        Circles the planner does not know, placed where the blind route passes.
    task : RobotTask
        The maze's start and goal (goal heading +y, as :func:`switchpot.scenario.default_scenario`).
    """
    from switchpot.maps import default_maze

    maze = default_maze()
    unknown = Scene(
        2,
        ball_centres=np.array(_UNKNOWN_CIRCLES)[:, :2],
        ball_radii=np.array(_UNKNOWN_CIRCLES)[:, 2],
    )
    task = RobotTask("robot", (*maze.start, 0.0), (*maze.goal, math.pi / 2))
    return maze.scene, unknown, task


def fig3_8_limits() -> tuple[BubbleControlParameters, ExperimentSettings]:
    """Fig. 3.8's own parameters for :func:`experiment_problem`: ``U_KE_max = 0.00375 J`` and
    ``delta = 0.5`` (the rest Table 3.1), the stall stop off.

    The 36x smaller kinetic-energy bound makes the robot about 6x slower, so in the maze's
    narrow passages it moves less than ``Ri`` in the default ``stall_time`` of 60 s (stopped as
    stalled at 69.45 s, 4.81 m from the goal, ``docs/DEPARTURES.md`` 5): ``stall_time = t_max =
    3000 s`` lets it run (the text has no stall stop); it arrives after 1321.2 s.

    Returns
    -------
    control : BubbleControlParameters
    settings : ExperimentSettings
    """
    control = dataclasses.replace(UNICYCLE_CONTROL_TABLE_3_1, U_KE_max=0.00375, delta=0.5)
    return control, ExperimentSettings(t_max=3000.0, stall_time=3000.0)


#: (x, y, r) [m] of the unknown obstacles of :func:`experiment_problem`.
_UNKNOWN_CIRCLES = [[1.5, 0.95, 0.12], [2.6, 0.9, 0.12], [4.55, 3.0, 0.12]]


def multi_robot_problem() -> tuple[Scene, list[RobotTask]]:
    """The ``multi-robot`` scenario (like Fig. 3.10): three robots whose routes cross.

    A 4 m x 4 m room with a pillar off the centre; the robots start at three corners and go
    to the opposite sides, so all three routes cross near the middle.

    Returns
    -------
    known : Scene
    tasks : list of RobotTask
    """
    scene = Scene(
        2,
        ball_centres=np.array(_ROOM_PILLARS)[:, :2],
        ball_radii=np.array(_ROOM_PILLARS)[:, 2],
        bounds=([0.0, 0.0], [4.0, 4.0]),
    )
    return scene, [RobotTask(*t) for t in _ROOM_TASKS]


_ROOM_PILLARS = [[1.0, 2.3, 0.25], [3.1, 1.6, 0.2]]
_ROOM_TASKS = [
    ("robot 1", (0.6, 0.6, math.pi / 4), (3.4, 3.4, math.pi / 4)),
    ("robot 2", (3.4, 0.6, 3 * math.pi / 4), (0.6, 3.4, 3 * math.pi / 4)),
    ("robot 3", (2.0, 0.5, math.pi / 2), (2.0, 3.5, math.pi / 2)),
]
