"""Switching navigation of the dynamic unicycle (Alg. 3.5.1, SPEC section 3).

The robot is always inside a bubble of fixed radius ``Ro = sigma_o Ri`` (or, with
``NavigationSettings(bubble_size="adaptive")``, of one of a few radii up to ``Ro``, each with
its own ``chi_m``) and runs controller B (or A in the goal bubble) of :mod:`switchpot.control`
with a gain ``Kp`` from the certified interval of :mod:`switchpot.bounds`. Every decision
period ``Delta Ts`` it

1. ``FindFreeBubble``: proposes the obstacle-free bubble of radius ``Ro`` centred within
   ``xi_m = sigma_s (sigma_o - 1) Ri`` of the robot that is closest to the *target* (the parent,
   in the plan, of the plan bubble enclosing the current bubble's centre; Fig. 3.5), with its X
   axis pointing at the target (adaptive: the largest size free at the centre, within that
   size's step ``sigma_s R_k``, see :meth:`UnicycleNavigator.find_sized_bubble`);
2. ``CheckDynamicFeasibility``: (2.24), (2.34) and (2.46) for the robot's state in that bubble;
3. ``SwitchTo`` it with a feasible ``Kp`` if so, otherwise keeps the current bubble, whose
   Lyapunov function keeps decreasing (damping slows the robot until a switch is feasible);
4. ``HandleLastBubble``: in the bubble centred at the goal, controller A until
   ``rho < delta Ri``, then controller B in a bubble of radius ``(1 + delta) Ri`` whose X axis
   is the goal heading, as soon as that is feasible.

Between decisions the closed loop runs inside one compiled CasADi function
(:func:`switchpot.simulate.closed_loop`). The run returns the trajectory and a
:class:`Certificate` of every bound.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import numbers
import time
from collections.abc import Callable, Sequence
from typing import Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.bounds import (
    UNICYCLE_CONTROL_TABLE_3_1,
    UnicycleControlParameters,
    gain_interval,
)
from switchpot.certificates import Check
from switchpot.codegen.compiled import CompiledModel
from switchpot.control import BubbleFrame, unicycle_controller
from switchpot.errors import (
    GoalInsideObstacleError,
    NoPathError,
    PlannerError,
    StartInsideObstacleError,
)
from switchpot.geometry import Scene
from switchpot.models.errors import InvalidParameterError, shown
from switchpot.planner import BubbleChain, plan_bubbles
from switchpot.potentials import wrap_angle
from switchpot.simulate import ClosedLoop, FastFunction, SimulationError, closed_loop

#: ``(x, bubble, kind) -> gain or None``: the feasibility test of a prospective bubble.
Feasibility = Callable[[np.ndarray, BubbleFrame, str], float | None]

#: Largest ``decision_period / dt`` (RK4 steps compiled into one decision's function).
MAX_STEPS = 100_000

#: Largest ``directions`` / ``radial_steps`` of ``FindFreeBubble``.
MAX_SAMPLES = 10_000

#: Largest ``NavigationSettings.bubble_levels`` (each level costs ~0.4 s of ``chi_m``).
MAX_BUBBLE_LEVELS = 16


class NavigationError(PlannerError):
    """A navigation request that cannot be carried out (goal too close to obstacles for the
    robot's bubble, start state infeasible in every bubble...)."""


@dataclasses.dataclass(frozen=True)
class NavigationSettings:
    """Timing and search settings of the switching navigation.

    Attributes
    ----------
    dt : float
        RK4 integration step [s].
    decision_period : float
        ``Delta Ts`` between switching decisions [s] (0.15 s in Sec. 3.6).
    t_max : float
        Give up after this much simulated time [s].
    kp_fraction : float
        Where in the feasible ``Kp`` interval ``(lower, upper)`` to pick: ``lower + f (upper -
        lower)``; close to 1 runs near the torque limit.
    directions : int
        Directions ``beta`` sampled by ``FindFreeBubble`` when the straight step is blocked.
    radial_steps : int
        Step lengths ``xi in (0, xi_m]`` sampled by ``FindFreeBubble``.
    settle_speed : float
        The run ends in the final bubble once ``|thetadot| < settle_speed`` [rad/s] and the
        heading error is under ``settle_heading`` (the bubble itself holds the centre within
        ``delta Ri`` of the goal).
    settle_heading : float
        [rad].
    stall_time : float
        While running, end the run as *stalled* when the robot's centre has moved less than
        ``Ri`` over the last ``stall_time`` seconds [s] (a local minimum of ``FindFreeBubble``:
        the robot sits safely in its bubble but makes no progress; see docs/DEVELOPMENT.md).
        Finite; set it to ``t_max`` or more to never stop early.
    plan_for : {"bubble", "robot"}
        Plan (Alg. 1.2.1) for the robot's fixed bubble, radius ``Ro`` (default: a plan through
        gaps the bubble cannot pass would end in a stall), or for the robot's disc ``Ri`` as the
        dissertation does.
    bubble_axis : {"step", "target"}
        Where a new bubble's X axis points: along the step from the robot to the new centre
        (default), or at the target as in Sec. 3.5.1 (see :meth:`UnicycleNavigator.decide`).
        On 60 seeded random rooms, ("bubble", "step") reached 40 goals, 20 had no path for the
        bubble, none stalled; ("robot", "target") stalled in about a third of them.
    bubble_size : {"adaptive", "fixed"}
        "adaptive" (default): a new bubble takes the largest of ``bubble_levels`` free radii in
        ``[bubble_min_fraction R, R]`` that is free at its centre, so passages narrower than
        ``2 Ro`` (but wider than ``2 (Ri + bubble_min_fraction R)``) can be passed; the plan is
        made for the largest of these sizes that has a path (``Ro`` first, so a map the fixed
        bubble passes keeps its route). Each radius has its own ``chi_m`` (computed once, in
        :meth:`UnicycleNavigator.prepare`) and its own step limit ``sigma_s R_k`` (see
        :meth:`UnicycleNavigator.step_limit`). "fixed": every travelling bubble has the
        workspace radius ``Ro = sigma_o Ri`` (Sec. 3.5.1). On 1000 random rooms
        (``benchmarks/bench_adaptive_bubbles.py``) "adaptive" reaches 952 goals, "fixed" 653
        (345 without a path for the fixed bubble); none is unsafe with either, and the default
        maze is the same run.
    bubble_min_fraction : float
        Smallest free radius of an adaptive bubble as a fraction of ``R = Ro - Ri``, in
        ``(0, 1]``. The default 0.1 (with Table 3.1, a smallest bubble of radius ``1.1 Ri``)
        passes the narrowest gaps the dissertation's plan for the robot's disc
        (``plan_for="robot"``, clearance ``> 1.1 Ri``) uses; smaller bubbles have a larger
        ``chi_m`` (82 for B at ``R = 0.125 Ri``, 24.8 at ``R = Ri``), hence a smaller gain.
    bubble_levels : int
        Number of free radii of an adaptive bubble, equally spaced from
        ``bubble_min_fraction R`` to ``R`` (so ``chi_m`` is computed for a few radii only:
        about 0.4 s per extra radius, once per navigator).
    bubble_preference : float
        Adaptive ``FindFreeBubble`` takes the largest bubble whose step makes at least this
        fraction, in ``[0, 1]``, of the best progress towards the target that any size makes
        (larger bubbles allow larger gains and steps; 1 always takes the best progress).
        On the 1000-room sweep (``benchmarks/bench_adaptive_bubbles.py``) 0.5 and 0.8 reach
        the same goals within a few rooms.
    goal_bubble : {"fixed", "shrink"}
        "fixed" (default): A keeps the goal bubble until the final one (Sec. 3.5.1).
        "shrink": while controller A runs in the goal bubble and the final bubble is not yet
        feasible, A moves to the smallest adaptive radius ``R_k`` below its current one with
        the centre within ``sigma_s R_k`` of the goal (the margin every travelling bubble
        starts with), concentric with the goal bubble (so obstacle-free), once
        CheckDynamicFeasibility certifies a gain there. Why: A's pull near the centre
        (``~ Kp rho / R^2``) is weak in the full bubble, so the robot creeps into the final
        bubble (free radius ``delta Ri``) and enters it near its edge, where the barrier makes
        ``h'(U_inf)``, hence B's heading gradient, tiny (4 of the 1000 sweep rooms were still
        turning at ``t_max``). The smaller bubbles' ``chi_m`` grows more slowly than
        ``1 / R^2`` (so they pull harder), and the robot enters the final bubble deep inside.
        Measured (``switchpot sweep random:200 --seed 2005``): no room worse, one timeout
        fewer, but 9 s (5 %) longer to the goal on average (the default maze 251 s instead of
        237 s), hence opt-in. No-op with ``bubble_size="fixed"`` (one radius).
    """

    dt: float = 0.01
    decision_period: float = 0.15
    t_max: float = 600.0
    kp_fraction: float = 0.95
    directions: int = 48
    radial_steps: int = 6
    settle_speed: float = 1e-3
    settle_heading: float = math.radians(1.0)
    stall_time: float = 60.0
    plan_for: Literal["bubble", "robot"] = "bubble"
    bubble_axis: Literal["step", "target"] = "step"
    bubble_size: Literal["fixed", "adaptive"] = "adaptive"
    bubble_min_fraction: float = 0.1
    bubble_levels: int = 6
    bubble_preference: float = 0.5
    goal_bubble: Literal["fixed", "shrink"] = "fixed"

    def __post_init__(self) -> None:
        numeric = (
            "dt",
            "decision_period",
            "t_max",
            "settle_speed",
            "settle_heading",
            "kp_fraction",
            "stall_time",
            "bubble_min_fraction",
            "bubble_preference",
        )
        for name in numeric:
            value = getattr(self, name)
            # math.isfinite would raise a bare TypeError on a string or None
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InvalidParameterError(
                    f"NavigationSettings.{name} = {shown(value)} is not a number."
                )
        positive = (
            "dt",
            "decision_period",
            "t_max",
            "settle_speed",
            "settle_heading",
            "stall_time",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(
                    f"NavigationSettings.{name} = {shown(value)} must be > 0."
                )
        for name in ("directions", "radial_steps"):
            value = getattr(self, name)
            # linspace(.., n) needs a whole n >= 0 (a negative one raises a bare ValueError,
            # 2.5 would be truncated); FindFreeBubble needs at least one sample
            whole = isinstance(value, numbers.Integral) and not isinstance(value, bool)
            if not whole or not 1 <= value <= MAX_SAMPLES:
                raise InvalidParameterError(
                    f"NavigationSettings.{name} = {shown(value)} must be a whole number in "
                    f"[1, {MAX_SAMPLES}]."
                )
        levels = self.bubble_levels
        if (
            isinstance(levels, bool)
            or not isinstance(levels, numbers.Integral)
            or not 1 <= levels <= MAX_BUBBLE_LEVELS
        ):
            raise InvalidParameterError(
                f"NavigationSettings.bubble_levels = {shown(levels)} must be a whole number in "
                f"[1, {MAX_BUBBLE_LEVELS}] (each level costs one chi_m maximisation per "
                "controller)."
            )
        if not 0.0 < self.bubble_min_fraction <= 1.0:
            raise InvalidParameterError(
                "NavigationSettings.bubble_min_fraction = "
                f"{shown(self.bubble_min_fraction)} must be "
                "in (0, 1]: the smallest adaptive bubble's free radius as a fraction of Ro - Ri."
            )
        if not 0.0 <= self.bubble_preference <= 1.0:
            raise InvalidParameterError(
                f"NavigationSettings.bubble_preference = {shown(self.bubble_preference)} must be "
                "in [0, 1]."
            )
        for name, allowed in (
            ("plan_for", ("bubble", "robot")),
            ("bubble_axis", ("step", "target")),
            ("bubble_size", ("fixed", "adaptive")),
            ("goal_bubble", ("fixed", "shrink")),
        ):
            if getattr(self, name) not in allowed:
                raise InvalidParameterError(
                    f"NavigationSettings.{name} = {shown(getattr(self, name))}: choose one of "
                    f"{allowed}."
                )
        if not 0.0 < self.kp_fraction < 1.0:
            raise InvalidParameterError(
                f"NavigationSettings.kp_fraction = {shown(self.kp_fraction)} must be in (0, 1): "
                "the ends of the Kp interval are excluded by (2.24) and (2.46)."
            )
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


@dataclasses.dataclass(frozen=True)
class Segment:
    """One decision period: which bubble and controller ran, and from when."""

    t0: float
    kind: str
    bubble: BubbleFrame
    Kp: float
    mode: Literal["run", "goal", "final"]
    switched: bool


@dataclasses.dataclass(frozen=True)
class Certificate:
    """Every bound of the run, measured on the simulated trajectory.

    Attributes
    ----------
    max_torque_ratio : float
        ``max |tau|_2 / |tau|max`` (must be <= 1).
    max_kinetic_ratio : float
        ``max U_KE / U_KE_max`` (must be <= 1).
    min_clearance : float
        Smallest distance between the robot's disc (radius ``Ri``) and any obstacle [m] (> 0: no
        collision).
    left_bubble : bool
        Whether ``rho >= R`` ever held in the active bubble (``R`` that bubble's own free
        radius: adaptive bubbles differ in size).
    max_lyapunov_increase : float
        Largest increase of ``V = Kp U_Sigma + U_KE`` between consecutive steps inside one bubble,
        relative to ``V`` (<= ``lyapunov_tolerance``: integration error only).
    lyapunov_tolerance : float
        The tolerance used for ``lyapunov_monotone``.
    goal_reached : bool
        The robot's centre ended within ``delta Ri`` of the goal, heading within
        ``settle_heading`` of the goal heading.
    final_position_error : float
        [m].
    final_heading_error : float
        [rad], wrapped.
    switches : int
        Bubble switches.
    time : float
        Simulated time [s].
    stalled : bool
        The run ended early because the robot made no progress (it stayed safely inside its
        bubble; ``goal_reached`` is then False).
    """

    max_torque_ratio: float
    max_kinetic_ratio: float
    min_clearance: float
    left_bubble: bool
    max_lyapunov_increase: float
    lyapunov_tolerance: float
    goal_reached: bool
    final_position_error: float
    final_heading_error: float
    switches: int
    time: float
    stalled: bool = False

    @property
    def lyapunov_monotone(self) -> bool:
        return self.max_lyapunov_increase <= self.lyapunov_tolerance

    @property
    def holds(self) -> bool:
        """All bounds held and the goal was reached."""
        return (
            self.max_torque_ratio <= 1.0
            and self.max_kinetic_ratio <= 1.0
            and self.min_clearance > 0.0
            and not self.left_bubble
            and self.lyapunov_monotone
            and self.goal_reached
        )

    @property
    def violations(self) -> dict[str, float | None]:
        """Every part of :attr:`holds` that failed, with the size of the failure.

        Empty exactly when :attr:`holds` is true. ``torque``, ``kinetic_energy``: ratio - 1
        (relative excess); ``clearance``: penetration into an obstacle [m]; ``left_bubble``:
        ``None`` (the run records that it left, not by how much); ``lyapunov_increase``: the
        largest increase minus its tolerance; ``goal``: the final position error [m] (or the
        heading error [rad] when the position was reached).
        """
        out: dict[str, float | None] = {}
        if not self.max_torque_ratio <= 1.0:
            out["torque"] = self.max_torque_ratio - 1.0
        if not self.max_kinetic_ratio <= 1.0:
            out["kinetic_energy"] = self.max_kinetic_ratio - 1.0
        if not self.min_clearance > 0.0:
            out["clearance"] = -self.min_clearance
        if self.left_bubble:
            out["left_bubble"] = None
        if not self.lyapunov_monotone:
            out["lyapunov_increase"] = self.max_lyapunov_increase - self.lyapunov_tolerance
        if not self.goal_reached:
            out["goal"] = self.final_position_error or self.final_heading_error
        return out

    @property
    def checks(self) -> tuple[Check, ...]:
        """The parts of :attr:`holds`, as named checks (:mod:`switchpot.certificates`); their
        names are those of :attr:`violations`."""
        return (
            Check("torque", self.max_torque_ratio, 1.0, self.max_torque_ratio <= 1.0, "",
                  "max |tau|_2 / |tau|max <= 1"),
            Check("kinetic_energy", self.max_kinetic_ratio, 1.0, self.max_kinetic_ratio <= 1.0,
                  "", "max U_KE / U_KE_max <= 1"),
            Check("clearance", self.min_clearance, 0.0, self.min_clearance > 0.0, "m",
                  "the robot's disc never touched an obstacle (> 0)"),
            Check("left_bubble", self.left_bubble, None, not self.left_bubble, "",
                  "the robot's centre never left its active bubble"),
            Check("lyapunov_increase", self.max_lyapunov_increase, self.lyapunov_tolerance,
                  self.lyapunov_monotone, "",
                  "V = Kp U_Sigma + U_KE never rose within a bubble (relative increase)"),
            Check("goal", self.final_position_error, None, self.goal_reached, "m",
                  "the robot settled at the goal (position error shown)"),
        )  # fmt: skip

    def as_dict(self) -> dict[str, float | bool | int]:
        out = dataclasses.asdict(self)
        out["lyapunov_monotone"] = self.lyapunov_monotone
        out["holds"] = self.holds
        out["checks"] = [check.as_dict() for check in self.checks]
        return out


@dataclasses.dataclass(frozen=True)
class NavigationResult:
    """A navigation run.

    Attributes
    ----------
    t : numpy.ndarray
        Times [s], shape ``(N,)``.
    x : numpy.ndarray
        States ``[xc, yc, theta, v, thetadot]``, shape ``(N, 5)``.
    tau : numpy.ndarray
        Wheel torques [N m], shape ``(N, 2)``.
    kinetic_energy, lyapunov, rho_ratio : numpy.ndarray
        ``U_KE`` [J], ``V`` and ``rho / R`` in the active bubble, shape ``(N,)``.
    segment_index : numpy.ndarray
        Index into ``segments`` of the segment active at each sample, shape ``(N,)``.
    segments : list of Segment
    plan : BubbleChain
    certificate : Certificate
    wall_time : float
        Wall-clock time of the simulation (planning excluded) [s].
    """

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    kinetic_energy: np.ndarray
    lyapunov: np.ndarray
    rho_ratio: np.ndarray
    segment_index: np.ndarray
    segments: list[Segment]
    plan: BubbleChain
    certificate: Certificate
    wall_time: float
    parameters: UnicycleControlParameters

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    def mode_times(self) -> dict[str, float]:
        """Start time of each mode (``run``, ``goal``, ``final``) [s] (Fig. 3.6b's regions)."""
        out: dict[str, float] = {}
        for s in self.segments:
            out.setdefault(s.mode, s.t0)
        return out


class UnicycleNavigator:
    """Alg. 3.5.1 for the dynamic unicycle among known obstacles.

    Parameters
    ----------
    model : CompiledModel
        The compiled unicycle (``switchpot.codegen.compile(models.get("unicycle"))``).
    scene : Scene
        2-D obstacles.
    parameters : UnicycleControlParameters, optional
        Table 3.1 by default; ``Ri`` is the robot radius.
    settings : NavigationSettings, optional
    """

    def __init__(
        self,
        model: CompiledModel,
        scene: Scene,
        parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
        settings: NavigationSettings | None = None,
    ) -> None:
        if scene.dim != 2:
            raise NavigationError(f"the unicycle navigates in 2-D; the scene is {scene.dim}-D.")
        self.model = model
        self.scene = scene
        self.parameters = parameters
        self.settings = settings or NavigationSettings()
        self.controllers = {k: unicycle_controller(k, parameters, model) for k in ("A", "B")}
        # |B|_m is configuration-independent for the unicycle and chi_m depends only on the
        # controller and R: compute them once, not at every decision
        self._B_norm = self.controllers["B"].B_norm
        self._chi_m: dict[tuple[str, float], float] = {}
        self._lyapunov = {k: FastFunction(c.lyapunov) for k, c in self.controllers.items()}
        self._loops: dict[str, ClosedLoop] = {}
        self._radii = self._bubble_radii()
        self._steps = tuple(self.step_limit(R) for R in self._radii)

    def _bubble_radii(self) -> tuple[float, ...]:
        p, s = self.parameters, self.settings
        if s.bubble_size == "fixed" or s.bubble_levels == 1:
            return (p.R,)
        n, f = s.bubble_levels, s.bubble_min_fraction
        # the top level is R itself, not R (f + (1 - f)): chi_m is cached by the exact radius
        # and the full bubble must share it (and its step xi_m) with the fixed navigator
        lower = [p.R * (f + (1.0 - f) * k / (n - 1)) for k in range(n - 2, -1, -1)]
        return tuple(dict.fromkeys([p.R, *lower]))  # f = 1 collapses the levels into one

    @property
    def bubble_radii(self) -> tuple[float, ...]:
        """Free radii ``R_k`` (robot-centre radii, workspace radius ``Ri + R_k``) a travelling
        bubble may have, largest first: ``(R,)`` with ``bubble_size="fixed"``."""
        return self._radii

    @property
    def min_bubble_radius(self) -> float:
        """Workspace radius of the smallest travelling bubble, ``Ri + min R_k`` [m] (``Ro``
        with ``bubble_size="fixed"``): the clearance the start, the goal and every bubble of a
        ``plan_for="bubble"`` plan need."""
        if len(self._radii) == 1:  # "fixed", or a single adaptive size: exactly Ro
            return self.parameters.Ro
        return self.parameters.Ri + self._radii[-1]

    def step_limit(self, R: float) -> float:
        """Largest step of a new bubble's centre from the robot for a bubble of free radius
        ``R``: ``xi_m R / (Ro - Ri) = sigma_s R`` [m].

        ``xi_m = sigma_s (sigma_o - 1) Ri`` is ``sigma_s`` times the full bubble's free radius;
        keeping the same *fraction* in a smaller bubble starts the robot at ``eps <= sigma_s``
        in every bubble, whatever its size, so the containment margin ``1 - U_Sigma(q0)`` of
        (2.24) and (2.46) is the same as in the full bubble. A step fixed in metres would put
        the robot outside a bubble smaller than ``xi_m``.
        """
        return self.parameters.xi_m * (float(R) / self.parameters.R)

    def prepare(self) -> None:
        """Compile both closed loops and compute ``chi_m`` for the run and last bubbles (about
        0.5 s; done once, before a run is timed; an adaptive navigator adds about 0.4 s per
        extra bubble radius)."""
        for kind in ("A", "B"):
            self.loop(kind)
        needed = [("B", self.parameters.R), ("A", self.parameters.R), ("B", self.parameters.R_last)]
        needed += [(kind, R) for R in self._radii[1:] for kind in ("B", "A")]
        for kind, R in needed:
            if (kind, R) not in self._chi_m:
                self._chi_m[(kind, R)] = self.controllers[kind].chi_m(R)

    # -- compiled loops ---------------------------------------------------------------------
    def loop(self, kind: str) -> ClosedLoop:
        """The compiled closed loop of controller ``kind`` over one decision period."""
        if kind not in self._loops:
            controller = self.controllers[kind]
            x, u = ca.SX.sym("x", 5), ca.SX.sym("u", 2)
            theta = ca.SX.sym("theta", controller.law.size1_in(1))
            V, _, U_KE = controller.lyapunov(x, theta)
            monitor = ca.Function("monitor", [x, u, theta], [ca.vertcat(ca.norm_2(u), U_KE, V)])
            self._loops[kind] = closed_loop(
                self.model.dynamics,
                controller.law,
                self.settings.dt,
                self.settings.steps,
                monitor,
                ("tau_norm", "U_KE", "V"),
            )
        return self._loops[kind]

    def energies(self, kind: str, x: np.ndarray, params: np.ndarray) -> list[np.ndarray]:
        """Controller ``kind``'s Lyapunov function and its parts at state ``x``, by a fast call of
        its compiled :attr:`~switchpot.control.UnicycleController.lyapunov`.

        Parameters
        ----------
        kind : {"A", "B"}
        x : numpy.ndarray, shape (5,)
            ``[xc, yc, theta, v, thetadot]`` [m, m, rad, m/s, rad/s].
        params : numpy.ndarray
            The controller's parameters, ``controllers[kind].params(Kp, bubble)``.

        Returns
        -------
        list of numpy.ndarray, each shape (1, 1)
            ``V`` [J], ``U_Sigma`` and ``U_KE`` [J].
        """
        return self._lyapunov[kind](x, params)

    # -- Alg. 3.5.1 procedures ----------------------------------------------------------------
    @property
    def xi_m(self) -> float:
        """Largest step of a new full-size bubble's centre from the robot, ``sigma_s (sigma_o -
        1) Ri`` (a smaller adaptive bubble's is :meth:`step_limit`)."""
        return self.parameters.xi_m

    def find_free_bubble(
        self, position: ArrayLike, target: ArrayLike, *, scene: Scene | None = None
    ) -> np.ndarray | None:
        """``FindFreeBubble``: the free bubble centre within ``xi_m`` of ``position`` closest to
        ``target`` (``None`` if no sampled centre is free).

        Parameters
        ----------
        position : array_like, shape (2,)
            Robot centre [m].
        target : array_like, shape (2,)
            Target bubble centre [m].
        scene : Scene, optional
            Obstacles the bubble must not intersect; default the navigator's known scene. The
            experiment loop (:mod:`switchpot.vehicles.unicycle.experiment`) passes the known
            scene extended with the obstacles its range sensors see.

        Returns
        -------
        numpy.ndarray or None
            Shape ``(2,)``.
        """
        scene = self.scene if scene is None else scene
        r = np.asarray(position, dtype=float)
        g = np.asarray(target, dtype=float)
        Ro = self.parameters.Ro
        gap = g - r
        distance = float(np.hypot(*gap))
        if distance <= self.xi_m:
            straight = g.copy()  # the target itself is reachable: exact, so BNext.rG = rg/G
        else:
            straight = r + gap * (self.xi_m / distance)
        if scene.bubble_is_free(straight, Ro):
            return straight
        s = self.settings
        xi = np.linspace(0.0, self.xi_m, s.radial_steps + 1)
        beta = np.linspace(-np.pi, np.pi, s.directions, endpoint=False)
        heading = math.atan2(gap[1], gap[0])
        offsets = np.stack(
            [
                np.outer(xi, np.cos(beta + heading)).ravel(),
                np.outer(xi, np.sin(beta + heading)).ravel(),
            ],
            axis=1,
        )
        centres = r + offsets
        free = scene.bubbles_are_free(centres, np.full(len(centres), Ro))
        if not free.any():
            return None
        centres = centres[free]
        return centres[np.argmin(np.linalg.norm(centres - g, axis=1))]

    def find_sized_bubble(
        self, position: ArrayLike, target: ArrayLike, *, scene: Scene | None = None
    ) -> tuple[np.ndarray, float] | None:
        """``FindFreeBubble`` with the bubble's size: a free centre and its free radius ``R``.

        With ``bubble_size="fixed"`` this is :meth:`find_free_bubble` with ``R = Ro - Ri``.
        With "adaptive", for each size ``R_k`` of :attr:`bubble_radii` the candidates are the
        straight step and the ``directions x radial_steps`` grid within that size's step limit
        :meth:`step_limit`, free for that size. The target itself, when a size is free there
        and in reach, is taken at the largest such size (that is how the goal bubble is
        recognised). Otherwise the largest size whose best centre brings the robot at least
        ``bubble_preference`` of the way that the best centre of any size does is taken, at its
        centre closest to the target, with the largest radius free there (larger bubbles allow
        larger gains and steps, but one that cannot enter a narrow passage must not hold the
        robot at its entrance). Sizes are searched largest first and the search stops as soon
        as the smaller ones (whose steps are shorter) cannot change the choice.

        Parameters
        ----------
        position : array_like, shape (2,)
            Robot centre [m].
        target : array_like, shape (2,)
            Target bubble centre [m].
        scene : Scene, optional
            As in :meth:`find_free_bubble`.

        Returns
        -------
        tuple of (numpy.ndarray, float) or None
            The centre, shape ``(2,)``, and the free radius ``R`` [m] (workspace radius
            ``Ri + R``: the bubble with that radius is obstacle-free), or ``None`` when no
            sampled centre is free for any size.
        """
        p, s = self.parameters, self.settings
        if s.bubble_size == "fixed":
            centre = self.find_free_bubble(position, target, scene=scene)
            return None if centre is None else (centre, p.R)
        scene = self.scene if scene is None else scene
        r = np.asarray(position, dtype=float)
        g = np.asarray(target, dtype=float)
        radii, steps = self._radii, self._steps
        gap = g - r
        distance = float(np.hypot(*gap))

        def straight(xi: float) -> np.ndarray:
            # the target itself when in reach: exact, so decide() recognises the goal bubble
            return g.copy() if distance <= xi else r + gap * (xi / distance)

        # the largest bubble's straight step makes the most progress any size can (the smaller
        # ones have shorter steps): take it when free, as the fixed navigator does
        first = straight(steps[0])
        if scene.bubble_is_free(first, p.Ri + radii[0]):
            return first, radii[0]
        if distance <= steps[0]:
            # the target itself at the largest size free there and in reach: reaching it is
            # what recognises the goal bubble (controller A then pulls the robot to a point,
            # where B only pulls it to its bubble's Y axis)
            room = float(scene.clearance(g[None, :])[0])
            for R, xi in zip(radii, steps, strict=True):
                if distance <= xi and room >= p.Ri + R:
                    return g.copy(), R
        fractions = np.linspace(0.0, 1.0, s.radial_steps + 1)
        beta = np.linspace(-np.pi, np.pi, s.directions, endpoint=False)
        beta = beta + math.atan2(gap[1], gap[0])
        unit = np.stack(
            [np.outer(fractions, np.cos(beta)).ravel(), np.outer(fractions, np.sin(beta)).ravel()],
            axis=1,
        )
        # per size: (progress towards the target, centre, its clearance) of its best centre
        best: list[tuple[float, np.ndarray | None, float]] = []
        for k, (R, xi) in enumerate(zip(radii, steps, strict=True)):
            centres = np.vstack([straight(xi)[None, :], r + xi * unit])
            room = scene.clearance(centres)
            free = room >= p.Ri + R
            if free.any():
                d = np.linalg.norm(centres[free] - g, axis=1)
                i = int(np.argmin(d))
                best.append((distance - float(d[i]), centres[free][i], float(room[free][i])))
            else:
                best.append((-np.inf, None, 0.0))
            # the sizes left can make at most their (shorter) step of progress; after the
            # smallest size nothing is left and the choice is made
            rest = min(steps[k + 1], distance) if k + 1 < len(radii) else -np.inf
            chosen = self._preferred([b[0] for b in best], rest)
            if chosen is not None:
                break
        assert chosen is not None
        _, centre, room = best[chosen]
        if centre is None:
            return None
        # the largest size free at that centre (each larger size's step limit is longer)
        size = next(R for R in radii[: chosen + 1] if room >= p.Ri + R)
        return centre.copy(), size

    def _preferred(self, progress: list[float], rest: float) -> int | None:
        """Which of the sizes searched so far (``progress`` of each one's best centre, largest
        size first) to take, or ``None`` while the sizes not yet searched (progress at most
        ``rest``) could still change the choice.

        The choice is the first size whose progress is at least ``threshold(best)``, with
        ``threshold(b) = b - (1 - bubble_preference) max(b, 0)`` ("at least that fraction of
        the best progress"; when nothing gets closer only the best will do) and ``best`` the
        largest progress of all sizes. ``threshold`` grows with ``best``, and ``best`` lies
        between ``max(progress)`` and ``max(max(progress), rest)``: a size that passes the
        upper threshold, preceded only by sizes that fail the lower one, is the choice whatever
        the rest holds.
        """
        f = self.settings.bubble_preference
        known = max(progress)

        def threshold(b: float) -> float:
            return b - (1.0 - f) * max(b, 0.0)

        if known == -np.inf and rest == -np.inf:
            return 0  # no size has a free centre: the caller reports None
        high, low = threshold(max(known, rest)), threshold(known)
        for i, value in enumerate(progress):
            if value >= high:
                return i
            if value >= low:
                return None  # passes or fails depending on the sizes not yet searched
        return None

    def largest_free_radius(self, centre: ArrayLike, scene: Scene | None = None) -> float | None:
        """The largest of :attr:`bubble_radii` whose bubble centred at ``centre`` is free
        (``None`` if none is).

        Parameters
        ----------
        centre : array_like, shape (2,)
            [m].
        scene : Scene, optional
            Default the navigator's known scene.

        Returns
        -------
        float or None
            Free radius ``R`` [m].
        """
        scene = self.scene if scene is None else scene
        for R in self._radii:
            if scene.bubble_is_free(np.asarray(centre, dtype=float), self.parameters.Ri + R):
                return R
        return None

    def check_dynamic_feasibility(
        self, x: np.ndarray, bubble: BubbleFrame, kind: str, *, margin: float = 0.0
    ) -> float | None:
        """``CheckDynamicFeasibility``: a certified ``Kp`` for state ``x`` in ``bubble`` under
        controller ``kind``, or ``None`` when (2.24), (2.34) or (2.46) fails.

        Parameters
        ----------
        x : numpy.ndarray, shape (5,)
        bubble : BubbleFrame
        kind : {"A", "B"}
        margin : float, optional
            Test the state as if its ``U_Sigma(q0)`` were ``margin`` higher (room for the jumps
            of ``V`` of a sampled loop, see :meth:`switchpot.vehicles.unicycle.experiment.
            Experiment.check_feasibility`); 0 is exactly (2.24), (2.34), (2.46).

        Returns
        -------
        float or None
            ``Kp`` [J] picked at ``settings.kp_fraction`` of the interval.
        """
        controller = self.controllers[kind]
        key = (kind, bubble.R)
        if key not in self._chi_m:
            self._chi_m[key] = controller.chi_m(bubble.R)
        _, U_sigma, U_KE = self.energies(kind, x, controller.params(0.0, bubble))
        p = self.parameters
        interval = gain_interval(
            float(U_sigma[0, 0]) + margin,
            float(U_KE[0, 0]),
            U_KE_max=p.U_KE_max,
            tau_max=p.tau_max,
            B_norm=self._B_norm,
            chi_m=self._chi_m[key],
        )
        if not interval.feasible:
            return None
        return interval.pick(self.settings.kp_fraction)

    def _frame(
        self, centre: np.ndarray, axis_towards: np.ndarray, fallback_angle: float, R: float
    ) -> BubbleFrame:
        d = np.asarray(axis_towards, dtype=float) - centre
        angle = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-9 else fallback_angle
        return BubbleFrame(float(centre[0]), float(centre[1]), float(wrap_angle(angle)), float(R))

    def target(self, plan: BubbleChain, centre: np.ndarray) -> np.ndarray:
        """The switching target of Fig. 3.5 for a bubble centred at ``centre``: the centre of the
        parent (towards the goal) of the plan bubble nearest the goal that encloses ``centre``
        (:meth:`~switchpot.planner.BubbleChain.enclosing`).

        Parameters
        ----------
        plan : BubbleChain
        centre : numpy.ndarray, shape (2,)
            The current bubble's centre [m].

        Returns
        -------
        numpy.ndarray, shape (2,)
            [m]. The goal bubble's own centre when that is the enclosing one; when ``centre``
            left the plan's union (a detour around a sensed obstacle), the parent of the plan
            bubble whose centre is nearest to it.
        """
        i = plan.enclosing(centre)
        if i is None:
            # the current bubble's centre left the plan's union (a detour around a sensed
            # obstacle): head for the plan bubble nearest to it
            i = int(np.argmin(np.linalg.norm(plan.centres() - centre, axis=1)))
        nxt = plan.bubbles[i].parent
        return plan.bubbles[nxt if nxt is not None else i].centre

    def first_segment(
        self, x: np.ndarray, plan: BubbleChain, *, feasibility: Feasibility | None = None
    ) -> Segment:
        """The first bubble of a run: centred on the robot, X axis at the first target, with
        controller B.

        Parameters
        ----------
        x : numpy.ndarray, shape (5,)
            ``[xc, yc, theta, v, thetadot]`` [m, m, rad, m/s, rad/s].
        plan : BubbleChain
        feasibility : callable, optional
            ``(x, bubble, kind) -> gain or None``; default :meth:`check_dynamic_feasibility`
            (the kinematic navigator passes its geometric check).

        Returns
        -------
        Segment
            Starting at ``t0 = 0``, ``switched=True``.

        Raises
        ------
        NavigationError
            The start state is infeasible in that bubble (too fast).
        """
        feasibility = self.check_dynamic_feasibility if feasibility is None else feasibility
        centre = np.asarray(x[:2], dtype=float).copy()
        target = self.target(plan, centre)
        R = self.parameters.R
        if self.settings.bubble_size == "adaptive":
            R = self.largest_free_radius(centre)
            if R is None:
                raise NavigationError(
                    f"the start {centre.tolist()} has no free bubble: its clearance is below "
                    f"the smallest bubble's radius {self.min_bubble_radius:.3f} m."
                )
        bubble = self._frame(centre, target, x[2], R)
        Kp = feasibility(x, bubble, "B")
        if Kp is None:
            raise NavigationError(
                f"the start state (v = {x[3]:.3f} m/s, thetadot = {x[4]:.3f} rad/s) is infeasible "
                "for the first bubble ((2.34)/(2.46)); start slower (brake first)."
            )
        return Segment(0.0, "B", bubble, Kp, "run", True)

    def decide(
        self,
        current: Segment,
        x: np.ndarray,
        t: float,
        plan: BubbleChain,
        goal: np.ndarray,
        *,
        scene: Scene | None = None,
        feasibility: Feasibility | None = None,
        bubble_axis: Literal["target", "step"] | None = None,
    ) -> Segment | None:
        """One decision of Alg. 3.5.1 (``FindFreeBubble``, ``CheckDynamicFeasibility``,
        ``SwitchTo``, ``HandleLastBubble``) for state ``x`` at time ``t``.

        The navigator keeps no per-run state (it all lives in ``current``), so one instance can
        serve several robots stepped in lock-step.

        Parameters
        ----------
        current : Segment
            The segment that has just run.
        x : numpy.ndarray, shape (5,)
            State now, ``[xc, yc, theta, v, thetadot]``.
        t : float
            Time now [s] (the new segment's ``t0``).
        plan : BubbleChain
        goal : numpy.ndarray, shape (3,)
            ``[x, y, theta]`` [m, m, rad].
        scene : Scene, optional
            Obstacles for ``FindFreeBubble`` (default the known scene).
        feasibility : callable, optional
            As in :meth:`first_segment`.
        bubble_axis : {"target", "step"}, optional
            Where a new travelling bubble's X axis points (default ``settings.bubble_axis``):
            at the target (Sec. 3.5.1), or along the step from the robot to the new centre
            (the direction ``v`` of Fig. 3.4). Controller B's equilibria fill its bubble's
            whole Y axis, so after a sideways step (a detour the plan did not foresee) a slow
            robot already sits on it and stalls under "target"; under "step" it drives to the
            new centre. The kinematic navigator and the experiment loop use "step".

        Returns
        -------
        Segment or None
            The segment to run next (``switched=False`` when the bubble is kept), or ``None``
            once the robot has settled in the final bubble (the run is over).
        """
        feasibility = self.check_dynamic_feasibility if feasibility is None else feasibility
        p, s = self.parameters, self.settings
        bubble_axis = s.bubble_axis if bubble_axis is None else bubble_axis
        kind, bubble, Kp, mode = current.kind, current.bubble, current.Kp, current.mode
        switched = False
        if mode == "run":
            target = self.target(plan, np.array([bubble.x, bubble.y]))
            found = self.find_sized_bubble(x[:2], target, scene=scene)
            if found is not None:
                candidate, R_new = found
                # exact: FindFreeBubble returns the target itself when it is in reach (and
                # np.allclose costs ~40 us, a tenth of a decision)
                at_goal = math.hypot(candidate[0] - goal[0], candidate[1] - goal[1]) <= 1e-12
                new_kind = "A" if at_goal else "B"
                towards = target
                # "step": the X axis continues the step robot -> centre (undefined for a
                # zero step, which keeps the target)
                if bubble_axis == "step" and np.hypot(*(candidate - x[:2])) > 1e-9:
                    towards = candidate + (candidate - x[:2])
                new_bubble = self._frame(candidate, towards, x[2], R_new)
                if at_goal:  # A is heading-free; orient its frame along the approach
                    approach = candidate + (candidate - x[:2])
                    new_bubble = self._frame(candidate, approach, x[2], R_new)
                new_Kp = feasibility(x, new_bubble, new_kind)
                if new_Kp is not None:
                    kind, bubble, Kp, switched = new_kind, new_bubble, new_Kp, True
                    mode = "goal" if at_goal else "run"
        elif mode == "goal":
            rho = float(np.hypot(*(x[:2] - goal[:2])))
            if rho < p.delta * p.Ri:
                final = BubbleFrame(
                    float(goal[0]), float(goal[1]), float(wrap_angle(goal[2])), p.R_last
                )
                new_Kp = feasibility(x, final, "B")
                if new_Kp is not None:
                    kind, bubble, Kp, switched, mode = "B", final, new_Kp, True, "final"
            if not switched and s.goal_bubble == "shrink":
                # A's pull near the centre is weak in the full bubble, so the robot would creep
                # into the final bubble and enter it at its edge (where B hardly turns it):
                # move A to the smallest concentric (hence obstacle-free) adaptive bubble that
                # holds the robot at the margin a travelling bubble starts with (eps < sigma_s).
                # Radii only shrink, so this switches at most once per radius.
                for R_k in sorted(self._radii):
                    if R_k >= bubble.R:
                        break
                    if rho < p.sigma_s * R_k:
                        smaller = BubbleFrame(bubble.x, bubble.y, bubble.angle, R_k)
                        new_Kp = feasibility(x, smaller, "A")
                        if new_Kp is not None:
                            bubble, Kp, switched = smaller, new_Kp, True
                            break
        elif mode == "final":
            # The final bubble (R = delta Ri) already holds the centre within delta Ri of
            # the goal; controller B's damping is lowest along the heading, so the robot may
            # shuttle inside it for minutes. Done once the heading has converged.
            heading_error = abs(float(wrap_angle(x[2] - goal[2])))
            if abs(x[4]) < s.settle_speed and heading_error < s.settle_heading:
                return None
        return Segment(t, kind, bubble, Kp, mode, switched)

    # -- the run ------------------------------------------------------------------------------
    def plan(self, start: ArrayLike, goal: ArrayLike) -> BubbleChain:
        """Alg. 1.2.1 from ``start`` to ``goal`` for the robot's bubble (radius ``Ro``; with
        ``bubble_size="adaptive"`` the largest of its sizes that has a path, down to
        :attr:`min_bubble_radius`) or its disc (``Ri``), as ``settings.plan_for`` says."""
        adaptive = self.settings.bubble_size == "adaptive"
        p = self.parameters
        for label, point in (("start", start), ("goal", goal)):
            xy = np.asarray(point, dtype=float)[:2]
            clearance = float(self.scene.clearance(xy[None, :])[0])
            if adaptive:
                needed = self.min_bubble_radius
                if label == "goal":
                    # the final bubble (free radius delta Ri) is centred on the goal and is not
                    # searched for: it must be free there, and it can be larger than the
                    # smallest adaptive bubble
                    needed = max(needed, p.Ri + p.R_last)
                what = (
                    "the radius of the final bubble ((1 + delta) Ri) centred on it; lower delta"
                    if needed > self.min_bubble_radius
                    else "the radius of the robot's smallest adaptive bubble (Ri + "
                    "bubble_min_fraction (Ro - Ri)); lower bubble_min_fraction"
                )
            else:
                needed = p.Ro
                what = "Ro, the radius of the robot's bubble (sigma_o Ri); lower sigma_o"
            if clearance < needed:
                raise NavigationError(
                    _not_free(label, xy, clearance, needed, p.Ri, what, self.scene)
                )
        ends = np.asarray(start)[:2], np.asarray(goal)[:2]
        if self.settings.plan_for == "robot":
            return plan_bubbles(self.scene, *ends, self.parameters.Ri, delta_offset=0.1)
        # bubble centres need clearance >= the bubble radius, exactly what the robot's bubble
        # needs. Adaptive: the largest size with a path, Ro first (the fixed navigator's own
        # plan), so the route keeps to wide passages where there are some and uses narrow ones
        # only where it must (a plan for the smallest size alone took the default maze through
        # narrower passages: 291 s instead of 237 s). Planning costs ~1 ms a size.
        sizes = [self.parameters.Ro] + [self.parameters.Ri + R for R in self._radii[1:]]
        for radius in sizes[:-1]:
            try:
                return plan_bubbles(self.scene, *ends, radius, delta_offset=0.0)
            except (NoPathError, StartInsideObstacleError, GoalInsideObstacleError):
                continue  # a smaller bubble may pass (or fit at the start / goal)
        try:
            return plan_bubbles(self.scene, *ends, sizes[-1], delta_offset=0.0)
        except NoPathError as exc:
            # the planner's advice names its own knobs (samples, delta_offset), which a
            # navigation scenario does not have: say what this navigator can change
            fix = (
                "lower bubble_min_fraction under [simulation]"
                if adaptive
                else 'set bubble_size = "adaptive" under [simulation] (smaller bubbles in narrow '
                "passages)"
            )
            raise NoPathError(
                f"no path: no chain of bubbles of radius {sizes[-1]:.3g} m (the robot's "
                f"{'smallest adaptive ' if adaptive else ''}bubble) joins the start "
                f"({ends[0][0]:.3g}, {ends[0][1]:.3g}) and the goal ({ends[1][0]:.3g}, "
                f"{ends[1][1]:.3g}): a passage on every route is narrower than "
                f"{2 * sizes[-1]:.3g} m, or one of them is walled in. Widen the passages, move "
                f"the start or the goal, or {fix}."
            ) from exc

    def run(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        *,
        plan: BubbleChain | None = None,
        progress: bool = False,
    ) -> NavigationResult:
        """Navigate from ``start = [x, y, theta]`` (at rest, or ``[x, y, theta, v, thetadot]``)
        to ``goal = [x, y, theta]``.

        Parameters
        ----------
        start : sequence of float
            Initial pose [m, m, rad], optionally with speeds [m/s, rad/s].
        goal : sequence of float
            Goal position and heading [m, m, rad].
        plan : BubbleChain, optional
            A plan from :meth:`plan`; computed when omitted.
        progress : bool, optional
            Show a tqdm progress bar over simulated time.

        Returns
        -------
        NavigationResult

        Raises
        ------
        NavigationError
            Start or goal too close to an obstacle for the robot's bubble, or a start state that
            is infeasible in every bubble (too fast), or malformed ``start`` / ``goal``.
        SimulationError
            The closed loop diverged (a non-finite state).
        """
        s = self.settings
        try:
            start_v = np.asarray(start, dtype=float)
            goal_v = np.asarray(goal, dtype=float)
        except (TypeError, ValueError):
            start_v, goal_v = np.empty(0), np.empty(0)  # not numbers: reported just below
        if (
            start_v.shape not in ((3,), (5,))
            or goal_v.shape != (3,)
            or not np.isfinite(goal_v).all()
            or not np.isfinite(start_v).all()
        ):
            raise NavigationError(
                "start must be [x, y, theta(, v, thetadot)] and goal [x, y, theta], all finite; "
                f"got start={shown(start)}, goal={shown(goal)}."
            )
        goal = goal_v
        x = np.zeros(5)
        x[: len(start_v)] = start_v
        plan = plan if plan is not None else self.plan(x[:2], goal[:2])

        self.prepare()
        started = time.perf_counter()
        segments: list[Segment] = [self.first_segment(x, plan)]
        # (time, centre) at every decision, to notice a robot that no longer makes progress
        track: collections.deque[tuple[float, np.ndarray]] = collections.deque(
            [(0.0, x[:2].copy())]
        )
        stalled, next_stall_check = False, 0.0
        chunks_x, chunks_tau, chunks_mon, chunks_seg = [], [], [], []
        t = 0.0
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=round(s.t_max), unit="sim s", desc="navigating", leave=False, mininterval=0.25
            )
        while t < s.t_max:
            current = segments[-1]
            loop = self.loop(current.kind)
            params = self.controllers[current.kind].params(current.Kp, current.bubble)
            X, TAU, MON, x_end = loop(x, params)
            chunks_x.append(X.T)
            chunks_tau.append(TAU.T)
            chunks_mon.append(MON.T)
            chunks_seg.append(np.full(X.shape[1], len(segments) - 1))
            x, t = x_end, t + loop.period
            if bar is not None and int(t) > bar.n:
                bar.update(min(int(t), bar.total) - bar.n)  # tqdm throttles the redraws
            if not np.isfinite(x).all():
                if bar is not None:
                    bar.close()
                raise SimulationError(
                    f"the closed loop diverged at t = {t:.4g} s (non-finite state) in bubble "
                    f"{current.bubble}: the RK4 step dt = {s.dt} s is too large for this vehicle "
                    "(a very small mass or inertia makes the dynamics stiff); lower dt or check "
                    "the vehicle parameters."
                )
            following = self.decide(current, x, t, plan, goal)
            if following is None:
                break
            segments.append(following)
            track.append((t, x[:2].copy()))
            # checked once per simulated second: progress is slow by nature, checks cost time
            if following.mode == "run" and t >= next_stall_check:
                next_stall_check = t + 1.0
                if self._stalled(track, t):
                    stalled = True
                    break
        if bar is not None:
            bar.close()
        wall = time.perf_counter() - started

        # the final state, with the torque and energies of the segment that produced it
        last = int(chunks_seg[-1][-1])
        active = segments[last]
        theta = self.controllers[active.kind].params(active.Kp, active.bubble)
        tau_end = np.asarray(self.controllers[active.kind].law(x, theta)).ravel()
        V_end, _, U_KE_end = self.energies(active.kind, x, theta)
        X = np.vstack(chunks_x + [x[None, :]])
        TAU = np.vstack(chunks_tau + [tau_end[None, :]])
        end = np.array([[np.linalg.norm(tau_end), U_KE_end[0, 0], V_end[0, 0]]])
        MON = np.vstack(chunks_mon + [end])
        seg = np.concatenate(chunks_seg + [np.array([last])])
        times = np.arange(len(X)) * s.dt
        return self._result(times, X, TAU, MON, seg, segments, plan, goal, wall, stalled)

    def _stalled(self, track: collections.deque[tuple[float, np.ndarray]], t: float) -> bool:
        """Whether the centre moved less than ``Ri`` during the last ``stall_time`` seconds;
        drops the samples older than that window from ``track`` (so each check is cheap)."""
        window = self.settings.stall_time
        while track and track[0][0] < t - window - 1e-9:
            track.popleft()
        if t < window:
            return False
        recent = np.array([xy for _, xy in track])
        spread = np.linalg.norm(recent - recent[-1], axis=1).max()
        return bool(spread < self.parameters.Ri)

    def _result(
        self, times, X, TAU, MON, seg, segments, plan, goal, wall, stalled=False
    ) -> NavigationResult:
        p = self.parameters
        centres = np.array([[segments[i].bubble.x, segments[i].bubble.y] for i in seg])
        radii = np.array([segments[i].bubble.R for i in seg])
        rho_ratio = np.linalg.norm(X[:, :2] - centres, axis=1) / radii
        V = MON[:, 2]
        # V must not increase while the bubble and gain stay the same: compare consecutive
        # samples that belong to the same bubble (a "stay" decision keeps the bubble)
        bubble_id = np.cumsum([s.switched for s in segments])[seg]
        same = bubble_id[1:] == bubble_id[:-1]
        rise = (V[1:] - V[:-1]) / np.maximum(np.abs(V[:-1]), 1e-300)
        max_rise = float(rise[same].max()) if same.any() else 0.0
        clearance = self.scene.clearance(X[:, :2]) - p.Ri
        position_error = float(np.hypot(*(X[-1, :2] - goal[:2])))
        heading_error = abs(float(wrap_angle(X[-1, 2] - goal[2])))
        certificate = Certificate(
            max_torque_ratio=float(MON[:, 0].max() / p.tau_max),
            max_kinetic_ratio=float(MON[:, 1].max() / p.U_KE_max),
            min_clearance=float(clearance.min()),
            left_bubble=bool((rho_ratio >= 1.0).any()),
            max_lyapunov_increase=max(max_rise, 0.0),
            lyapunov_tolerance=1e-6,
            goal_reached=bool(
                position_error <= p.delta * p.Ri and heading_error <= self.settings.settle_heading
            ),
            final_position_error=position_error,
            final_heading_error=heading_error,
            switches=int(sum(s.switched for s in segments)) - 1,
            time=float(times[-1]),
            stalled=stalled,
        )
        return NavigationResult(
            t=times,
            x=X,
            tau=TAU,
            kinetic_energy=MON[:, 1],
            lyapunov=V,
            rho_ratio=rho_ratio,
            segment_index=seg,
            segments=segments,
            plan=plan,
            certificate=certificate,
            wall_time=wall,
            parameters=p,
        )


def _not_free(
    label: str, xy: np.ndarray, clearance: float, needed: float, Ri: float, what: str, scene: Scene
) -> str:
    """Why a start or goal cannot be used, in the words of what is wrong there: outside the map,
    inside an obstacle, closer to one than the robot's radius, or too close for the bubble the
    controller needs (and only then the setting that can change it)."""
    where = f"the {label} ({xy[0]:.3g}, {xy[1]:.3g})"
    if scene.bounds is not None:
        lo, hi = (np.asarray(b, dtype=float)[:2] for b in scene.bounds)
        if np.any(xy < lo) or np.any(xy > hi):
            return (
                f"{where} lies outside the map's bounds ({lo[0]:.3g}, {lo[1]:.3g}) to "
                f"({hi[0]:.3g}, {hi[1]:.3g}); put the {label} inside them."
            )
    if clearance <= 0.0:
        return f"{where} lies inside an obstacle (clearance {clearance:.3g} m); move it out."
    if clearance < Ri:
        return (
            f"{where} has clearance {clearance:.3g} m, less than the robot's radius Ri = "
            f"{Ri:.3g} m: the robot would overlap an obstacle; move the {label} further away."
        )
    fix = what.rsplit("; ", 1)
    return (
        f"{where} has clearance {clearance:.3g} m < {needed:.3g} m, {fix[0]}; move the {label} "
        f"further from every obstacle or {fix[1]}."
    )
