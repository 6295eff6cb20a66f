"""The settings of the switching navigation (Alg. 3.5.1): :class:`NavigationSettings`.

Timing (RK4 step, decision period, time limit), the ``FindFreeBubble`` sampling, when a run has
settled or stalled, and the design choices the dissertation leaves open (what the plan is made
for, where a new bubble's X axis points, fixed or adaptive bubble sizes, the goal bubble). Apart
from :mod:`~switchpot.navigation.navigator` because scenario files, the sweep and the
experiment loop read and build them without running a navigator.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Literal

from switchpot.errors import InvalidParameterError
from switchpot.fields import check_fields, field

__all__ = ["MAX_BUBBLE_LEVELS", "MAX_SAMPLES", "MAX_STEPS", "NavigationSettings"]

#: Largest ``decision_period / dt`` (RK4 steps compiled into one decision's function).
MAX_STEPS = 100_000

#: Largest ``directions`` / ``radial_steps`` of ``FindFreeBubble``.
MAX_SAMPLES = 10_000

#: Largest ``NavigationSettings.bubble_levels`` (each level costs ~0.4 s of ``chi_m``).
MAX_BUBBLE_LEVELS = 16


@dataclasses.dataclass(frozen=True)
class NavigationSettings:
    """Timing and search settings of the switching navigation. Each field's unit, bound and
    meaning are declared with it; ``decision_period`` must also be a whole number of steps
    ``dt``, at most :data:`MAX_STEPS`."""

    dt: float = field(0.01, gt=0, unit="s", doc="RK4 integration step.")
    decision_period: float = field(
        0.15,
        gt=0,
        unit="s",
        doc="``Delta Ts`` between switching decisions (0.15 s in Sec. 3.6).",
    )
    t_max: float = field(600.0, gt=0, unit="s", doc="Give up after this much simulated time.")
    kp_fraction: float = field(
        0.95,
        gt=0,
        lt=1,
        doc="Where in the feasible ``Kp`` interval ``(lower, upper)`` to pick: ``lower + f "
        "(upper - lower)``; close to 1 runs near the torque limit.",
        why="the ends of the Kp interval are excluded by (2.24) and (2.46)",
    )
    # linspace(.., n) needs a whole n >= 0 (a negative one raises a bare ValueError, 2.5 would be
    # truncated); FindFreeBubble needs at least one sample
    directions: int = field(
        48,
        integer=True,
        ge=1,
        le=MAX_SAMPLES,
        doc="Directions ``beta`` sampled by ``FindFreeBubble`` when the straight step is blocked.",
    )
    radial_steps: int = field(
        6,
        integer=True,
        ge=1,
        le=MAX_SAMPLES,
        doc="Step lengths ``xi in (0, xi_m]`` sampled by ``FindFreeBubble``.",
    )
    settle_speed: float = field(
        1e-3,
        gt=0,
        unit="rad/s",
        doc="The run ends in the final bubble once ``|thetadot| < settle_speed`` and the heading "
        "error is under ``settle_heading`` (the bubble itself holds the centre within "
        "``delta Ri`` of the goal).",
    )
    settle_heading: float = field(
        math.radians(1.0),
        gt=0,
        unit="rad",
        doc="The heading error under which the run may end (see ``settle_speed``).",
    )
    stall_time: float = field(
        60.0,
        gt=0,
        unit="s",
        doc="While running, end the run as *stalled* when the robot's centre has moved less "
        "than ``Ri`` over the last ``stall_time`` seconds (a local minimum of "
        "``FindFreeBubble``: the robot sits safely in its bubble but makes no progress; see "
        "docs/DEVELOPMENT.md). Finite; set it to ``t_max`` or more to never stop early.",
    )
    plan_for: Literal["bubble", "robot"] = field(
        "bubble",
        choices=("bubble", "robot"),
        doc="Plan (Alg. 1.2.1) for the robot's fixed bubble, radius ``Ro`` (default: a plan "
        "through gaps the bubble cannot pass would end in a stall), or for the robot's disc "
        "``Ri`` as the dissertation does.",
    )
    bubble_axis: Literal["step", "target"] = field(
        "step",
        choices=("step", "target"),
        doc="Where a new bubble's X axis points: along the step from the robot to the new "
        "centre (default), or at the target as in Sec. 3.5.1 (see "
        ":meth:`~switchpot.navigation.navigator.Navigator.decide`). On 60 "
        'seeded random rooms, ("bubble", "step") reached 40 goals, 20 had no path for the '
        'bubble, none stalled; ("robot", "target") stalled in about a third of them.',
    )
    bubble_size: Literal["fixed", "adaptive"] = field(
        "adaptive",
        choices=("fixed", "adaptive"),
        doc='"adaptive" (default): a new bubble takes the largest of ``bubble_levels`` free '
        "radii in ``[bubble_min_fraction R, R]`` that is free at its centre, so passages "
        "narrower than ``2 Ro`` (but wider than ``2 (Ri + bubble_min_fraction R)``) can be "
        "passed; the plan is made for the largest of these sizes that has a path (``Ro`` "
        "first, so a map the fixed bubble passes keeps its route). Each radius has its own "
        "``chi_m`` (computed once, in "
        ":meth:`~switchpot.navigation.navigator.Navigator.prepare`) and its own "
        "step limit ``sigma_s R_k`` (see :func:`~switchpot.navigation.bubbles.step_limit`"
        '). "fixed": every travelling bubble has the workspace radius ``Ro = sigma_o Ri`` (Sec. '
        '3.5.1). On 1000 random rooms (``benchmarks/bench_adaptive_bubbles.py``) "adaptive" '
        'reaches 952 goals, "fixed" 653 (345 without a path for the fixed bubble); none is '
        "unsafe with either, and the default maze is the same run.",
    )
    bubble_min_fraction: float = field(
        0.1,
        gt=0,
        le=1,
        doc="Smallest free radius of an adaptive bubble as a fraction of ``R = Ro - Ri``. The "
        "default 0.1 (with Table 3.1, a smallest bubble of radius ``1.1 Ri``) passes the "
        "narrowest gaps the dissertation's plan for the robot's disc (``plan_for=\"robot\"``, "
        "clearance ``> 1.1 Ri``) uses; smaller bubbles have a larger ``chi_m`` (82 for B at "
        "``R = 0.125 Ri``, 24.8 at ``R = Ri``), hence a smaller gain.",
        why="the smallest adaptive bubble's free radius as a fraction of Ro - Ri",
    )
    bubble_levels: int = field(
        6,
        integer=True,
        ge=1,
        le=MAX_BUBBLE_LEVELS,
        doc="Number of free radii of an adaptive bubble, equally spaced from "
        "``bubble_min_fraction R`` to ``R`` (so ``chi_m`` is computed for a few radii only: "
        "about 0.4 s per extra radius, the first time: later runs load them from the cache).",
        why="each level costs one chi_m maximisation per controller",
    )
    bubble_preference: float = field(
        0.5,
        ge=0,
        le=1,
        doc="Adaptive ``FindFreeBubble`` takes the largest bubble whose step makes at least this "
        "fraction of the best progress towards the target that any size makes (larger bubbles "
        "allow larger gains and steps; 1 always takes the best progress). On the 1000-room "
        "sweep (``benchmarks/bench_adaptive_bubbles.py``) 0.5 and 0.8 reach the same goals "
        "within a few rooms.",
    )
    goal_bubble: Literal["fixed", "shrink"] = field(
        "fixed",
        choices=("fixed", "shrink"),
        doc='"fixed" (default): A keeps the goal bubble until the final one (Sec. 3.5.1). '
        '"shrink": while controller A runs in the goal bubble and the final bubble is not yet '
        "feasible, A moves to the smallest adaptive radius ``R_k`` below its current one with "
        "the centre within ``sigma_s R_k`` of the goal (the margin every travelling bubble "
        "starts with), concentric with the goal bubble (so obstacle-free), once "
        "CheckDynamicFeasibility certifies a gain there. Why: A's pull near the centre "
        "(``~ Kp rho / R^2``) is weak in the full bubble, so the robot creeps into the final "
        "bubble (free radius ``delta Ri``) and enters it near its edge, where the barrier makes "
        "``h'(U_inf)``, hence B's heading gradient, tiny (4 of the 1000 sweep rooms were still "
        "turning at ``t_max``). The smaller bubbles' ``chi_m`` grows more slowly than "
        "``1 / R^2`` (so they pull harder), and the robot enters the final bubble deep inside. "
        "Measured (``switchpot sweep random:200 --seed 2005``): no room worse, one timeout "
        "fewer, but 9 s (5 %) longer to the goal on average (the default maze 251 s instead of "
        '237 s), hence opt-in. No-op with ``bubble_size="fixed"`` (one radius).',
    )
    goal_heading: Literal["required", "reported"] = field(
        "required",
        choices=("required", "reported"),
        doc='"required" (default): the final bubble runs controller B, which turns the vehicle '
        "to the goal heading, and the goal is reached when the heading error is under "
        '``settle_heading``. "reported": the final bubble runs controller A, which only holds '
        "the reference point at the goal, and the heading error is reported, not required. For "
        "a vehicle that cannot turn in place (a steered one, such as the tricycle: no smooth "
        "feedback can stabilise a car to a pose, and its steering turns its steered heading by "
        "at most the steering range once it is at the goal).",
    )

    fast_start: Literal["refuse", "brake"] = field(
        "refuse",
        choices=("refuse", "brake"),
        doc='What a start too fast for its first bubble does (Remark 2.2: (2.24), (2.34) or '
        '(2.46) fails for it). "refuse" (default): the run raises ``NavigationError``. '
        '"brake": the robot brakes with the torque bound held (``tau = -0.95 |tau|max B M nu / '
        "|B M nu|``, ``M = S^T M S``, which lowers ``U_KE``; "
        ":func:`~switchpot.navigation.braking.braking_law`), one decision period at a time, "
        "and switches to the first bubble as soon as CheckDynamicFeasibility certifies a gain "
        "there; it refuses when braking would hit an obstacle or ends at rest without a "
        "feasible bubble. The braking phase is in the result (segments of kind "
        '``"brake"``) and its certificate (``braking``).',
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # the whole numbers are counts (linspace, range): an integral float, which the
        # declaration accepts (48.0), is stored as an int
        for name in ("directions", "radial_steps", "bubble_levels"):
            if not isinstance(getattr(self, name), numbers.Integral):
                object.__setattr__(self, name, int(getattr(self, name)))
        # across fields
        ratio = self.decision_period / self.dt
        if not math.isfinite(ratio) or abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise InvalidParameterError(
                f"decision_period {self.decision_period} s must be a whole number of steps "
                f"dt = {self.dt} s."
            )
        if round(ratio) > MAX_STEPS:
            # one decision period is compiled into one CasADi function with its whole trajectory
            # as output: 1e300 steps would exhaust memory instead of failing clearly
            raise InvalidParameterError(
                f"decision_period / dt = {self.decision_period} / {self.dt} = {ratio:.4g} steps "
                f"per decision; at most {MAX_STEPS} are allowed: raise dt or shorten the period."
            )

    @property
    def steps(self) -> int:
        """Integration steps per decision period."""
        return round(self.decision_period / self.dt)
