"""Errors raised by the switched-potential machinery (geometry and planner).

All of them derive from :class:`switchpot.models.errors.SwitchpotError` (itself a
:class:`ValueError`), so
callers can catch one type for every bad-input condition of the toolkit. Each message names the
problem, the numbers behind it (coordinates, clearances) and a fix.
"""

from __future__ import annotations

from switchpot.models.errors import SwitchpotError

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


# -- inverted wheeled pendulum controllers (Ch. 4): appended by switchpot.vehicles.wheeled_pendulum
__all__ += ["PendulumControlError", "PitchLimitError", "PitchIneffectiveError"]


class PendulumControlError(SwitchpotError):
    """Base class of the wheeled pendulum controllers' bad-input errors (Secs. 4.5-4.6)."""


class PitchLimitError(PendulumControlError):
    """A pitch limit ``alpha_m`` outside ``(0, pi/2)``: at ``|alpha| = pi/2`` the body lies flat,
    ``g1[5]``'s sign argument and the barrier of (4.50) no longer hold."""


class PitchIneffectiveError(PendulumControlError):
    """The body's centre of mass is not above the axle (``cz <= 0``), so the steady-state
    acceleration ``f_ss`` is zero (``cz = 0``: pitch has no effect on the forward acceleration)
    or decreasing in the pitch (``cz < 0``), and the "pitch as a gas pedal" controllers of
    Secs. 4.5-4.6 cannot work."""


# -- hover-mode helicopter control (Ch. 5): appended by switchpot.vehicles.helicopter ------------
__all__ += [
    "FlipCommandError",
    "HeliGainError",
    "HelicopterControlError",
    "UnreachableGoalError",
]


class HelicopterControlError(SwitchpotError):
    """Base class of the helicopter controllers' errors (LLC, HLC, path switching, scenarios)."""


class FlipCommandError(HelicopterControlError):
    """The commanded attitude violates Remark 5.3's (5.19) ``kr (4 - Vr(t0)) > Vk(t0)``: the
    reference is a half turn (``phi(R_p) = pi``) away, or the vehicle spins too fast for ``kr``,
    so the attitude loop could pass through a flip."""


class HeliGainError(HelicopterControlError):
    """A gain or a start outside the helicopter's certified range: ``kt`` above the tilt bound
    (5.42) for some bubble radius, or a start where (5.25) fails (the vehicle could leave its
    first bubble)."""


class UnreachableGoalError(HelicopterControlError, NoPathError):
    """No helicopter path: the planner found no chain of bubbles (goal enclosed or inside an
    obstacle, passages too narrow for the vehicle's half length), or the shrunk bubbles are too
    small. Also a :class:`NoPathError`, so planner-level handlers catch it too."""
