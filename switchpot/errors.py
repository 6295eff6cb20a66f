"""Errors raised by the switched-potential machinery (geometry and planner).

All of them derive from :class:`models.errors.SwitchpotError` (itself a :class:`ValueError`), so
callers can catch one type for every bad-input condition of the toolkit. Each message names the
problem, the numbers behind it (coordinates, clearances) and a fix.
"""

from __future__ import annotations

from models.errors import SwitchpotError

__all__ = [
    "GeometryError",
    "GoalInsideObstacleError",
    "NoPathError",
    "PlannerError",
    "StartInsideObstacleError",
    "SwitchpotError",
]


class GeometryError(SwitchpotError):
    """An obstacle or scene that is malformed: a negative radius, a degenerate triangle, points of
    the wrong dimension, bounds with ``lo >= hi``."""


class PlannerError(SwitchpotError):
    """Base class of the bubble planner's errors (Alg. 1.2.1)."""


class NoPathError(PlannerError):
    """The planner's queue emptied (no chain of free bubbles joins start and goal for this robot
    radius), or the tree reached ``max_bubbles`` before the start was enclosed."""


class StartInsideObstacleError(PlannerError):
    """The start point's clearance does not exceed the robot radius: the robot there already
    touches or overlaps an obstacle (or leaves the workspace bounds)."""


class GoalInsideObstacleError(PlannerError):
    """The goal point's clearance does not exceed the robot radius, so no root bubble can be placed
    at the goal."""


# -- gain feasibility (Sec. 2.3.2): appended by the bounds/control module -------------------------
__all__ += ["InfeasibleGainError"]  # extends the list above without editing it


class InfeasibleGainError(SwitchpotError):
    """No proportional gain ``Kp`` satisfies the containment (2.24), kinetic-energy (2.33)/(2.34)
    and torque (2.45)/(2.46) bounds together for this state in this bubble. The message names the
    binding constraint, its numbers, and the fix (usually: brake until the speeds are lower)."""
