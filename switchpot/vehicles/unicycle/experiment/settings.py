"""Settings and tasks of the Sec. 3.6 loop: timing, sensing and search
(:class:`ExperimentSettings`), the injected faults (:class:`Faults`, :class:`InjectedObstacle`;
what each does is in :mod:`switchpot.vehicles.unicycle.experiment`) and one robot's job
(:class:`RobotTask`).

Frozen dataclasses that check their own fields; apart from the loop because the scenario files
(:mod:`switchpot.scenario`) build them without compiling or running anything.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from typing import Literal

import numpy as np

from switchpot.errors import InvalidParameterError, shown
from switchpot.switching import NavigationSettings
from switchpot.vehicles.unicycle.experiment.sensing import SensorRing, _whole

__all__ = ["ExperimentSettings", "Faults", "InjectedObstacle", "RobotTask"]


@dataclasses.dataclass(frozen=True)
class InjectedObstacle:
    """A circle that appears in the true scene during a run, inside a robot's next bubble.

    At the first decision at or after ``time`` at which the robot is travelling (mode ``run``),
    the loop looks at the bubble ``FindFreeBubble`` proposes next, centre ``c`` at a step ``s =
    |c - b|`` from the current bubble's centre ``b``, and puts the circle's centre at ``b + (Ro +
    radius + s / 2) w`` with ``w = (c - b) / s``: it does not touch the current bubble (the robot,
    contained in it, cannot already overlap it) and reaches ``s / 2`` deep into the next one.
    With a zero step it goes ``1 cm`` beyond the current bubble along the measured heading.
    Only the sensor ring can see it; collisions with it count from the moment it appears.

    Attributes
    ----------
    time : float
        Earliest appearance [s], >= 0.
    radius : float
        [m], > 0.
    robot : int
        Index (in the task list) of the robot whose next bubble it lands in.
    """

    time: float
    radius: float = 0.1
    robot: int = 0

    def __post_init__(self) -> None:
        for name in ("time", "radius"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Real) or isinstance(value, bool):
                raise InvalidParameterError(
                    f"InjectedObstacle.{name} = {shown(value)} is not a number."
                )
        if not (math.isfinite(self.time) and self.time >= 0):
            raise InvalidParameterError(
                f"InjectedObstacle.time = {shown(self.time)} must be >= 0 s."
            )
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise InvalidParameterError(
                f"InjectedObstacle.radius = {shown(self.radius)} must be > 0 m."
            )
        _whole(self.robot, "InjectedObstacle.robot", 0)


@dataclasses.dataclass(frozen=True)
class Faults:
    """Faults injected into the Sec. 3.6 loop; the defaults inject none.

    Attributes
    ----------
    position_noise : float
        Standard deviation of the measured ``x`` and ``y`` (each) [m].
    heading_noise : float
        Standard deviation of the measured ``theta`` [rad].
    seed : int
        Seed of the noise generator (one generator per run: same seed, same noise).
    plant_parameters : mapping of str to float
        Parameters of the physical robot that differ from the controller's model (e.g.
        ``{"m": 1.05 * 18.2, "Iz": 1.05 * 0.39375}``); makes the plant the dynamic unicycle of
        :func:`dynamic_speed_loop_plant`. Stored as sorted ``(name, value)`` pairs.
    torque_limit : float or None
        The plant's actuators clip ``|tau|_2`` here [N m] (dynamic plant); ``None``: no limit.
    setpoint_limits : tuple of float or None
        ``(v_lim, w_lim)``: the plant clips ``|v_sp|`` [m/s] and ``|thetadot_sp|`` [rad/s] there.
    setpoint_delay : int
        Samples by which each set-point reaches the plant late (zero speeds before the first).
    obstacle : InjectedObstacle or None
    """

    position_noise: float = 0.0
    heading_noise: float = 0.0
    seed: int = 0
    plant_parameters: Mapping[str, float] | tuple[tuple[str, float], ...] = ()
    torque_limit: float | None = None
    setpoint_limits: tuple[float, float] | None = None
    setpoint_delay: int = 0
    obstacle: InjectedObstacle | None = None

    def __post_init__(self) -> None:
        for name in ("position_noise", "heading_noise"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InvalidParameterError(f"Faults.{name} = {shown(value)} is not a number.")
            if not (math.isfinite(value) and value >= 0):
                raise InvalidParameterError(
                    f"Faults.{name} = {shown(value)} must be finite and >= 0."
                )
        _whole(self.seed, "Faults.seed", 0)
        _whole(self.setpoint_delay, "Faults.setpoint_delay", 0)
        raw = self.plant_parameters
        try:
            pairs = list(raw.items() if isinstance(raw, Mapping) else raw)
            if any(isinstance(v, str | bytes | bool) for _, v in pairs):
                raise TypeError  # float("19") would pass
            items = tuple(sorted((str(k), float(v)) for k, v in pairs))
        except (TypeError, ValueError, OverflowError):
            raise InvalidParameterError(
                f"Faults.plant_parameters = {shown(raw)} must map parameter names to numbers."
            ) from None
        for k, v in items:
            if not (math.isfinite(v) and v > 0):
                raise InvalidParameterError(
                    f"Faults.plant_parameters[{shown(k)}] = {shown(v)} must be finite and > 0."
                )
        object.__setattr__(self, "plant_parameters", items)
        if self.torque_limit is not None:
            t = self.torque_limit
            if (
                isinstance(t, bool)
                or not isinstance(t, numbers.Real)
                or not (math.isfinite(t) and t > 0)
            ):
                raise InvalidParameterError(
                    f"Faults.torque_limit = {shown(t)} must be finite and > 0."
                )
        if self.setpoint_limits is not None:
            try:
                if isinstance(self.setpoint_limits, str | bytes):
                    raise TypeError  # "12" would read as (1.0, 2.0)
                limits = tuple(float(v) for v in self.setpoint_limits)
            except (TypeError, ValueError, OverflowError):
                limits = ()
            if len(limits) != 2 or not all(math.isfinite(v) and v > 0 for v in limits):
                raise InvalidParameterError(
                    f"Faults.setpoint_limits = {shown(self.setpoint_limits)} must be (v_lim, "
                    "w_lim), both finite and > 0 [m/s, rad/s]."
                )
            object.__setattr__(self, "setpoint_limits", limits)
        if self.obstacle is not None and not isinstance(self.obstacle, InjectedObstacle):
            raise InvalidParameterError(
                f"Faults.obstacle = {shown(self.obstacle)} must be an InjectedObstacle or None."
            )

    @property
    def noisy(self) -> bool:
        """Whether the measured pose is noisy."""
        return self.position_noise > 0 or self.heading_noise > 0

    @property
    def dynamic_plant(self) -> bool:
        """Whether the plant is the dynamic unicycle (other parameters or a torque limit)."""
        return bool(self.plant_parameters) or self.torque_limit is not None

    def describe(self) -> tuple[str, ...]:
        """One line per active fault (empty without faults).

        Returns
        -------
        tuple of str
        """
        out = []
        if self.noisy:
            out.append(
                f"localisation noise {self.position_noise:g} m, {self.heading_noise:g} rad "
                f"(seed {self.seed})"
            )
        if self.plant_parameters:
            out.append(
                "plant parameters " + ", ".join(f"{k}={v:g}" for k, v in self.plant_parameters)
            )
        if self.torque_limit is not None:
            out.append(f"plant torque limit |tau|_2 <= {self.torque_limit:g} N m")
        if self.setpoint_limits is not None:
            v, w = self.setpoint_limits
            out.append(f"set-point limits |v| <= {v:g} m/s, |thetadot| <= {w:g} rad/s")
        if self.setpoint_delay:
            out.append(f"set-points {self.setpoint_delay} sample(s) late")
        if self.obstacle is not None:
            o = self.obstacle
            out.append(
                f"obstacle of radius {o.radius:g} m in robot {o.robot}'s next bubble at "
                f"t >= {o.time:g} s"
            )
        return tuple(out)


@dataclasses.dataclass(frozen=True)
class ExperimentSettings:
    """Timing, plant, sensing and search settings of the Sec. 3.6 loop.

    Attributes
    ----------
    sample_period : float
        Set-point period [s] (0.075 s in Sec. 3.6).
    decision_period : float
        Bubble-creation period [s] (0.15 s), a whole number of sample periods.
    dt : float
        Onboard RK4 step [s]; a whole number of steps per sample.
    plant_steps : int
        RK4 steps of the plant per sample (also the resolution of the collision checks).
    speed_time_constant : float
        ``T`` of the plant's speed loop [s]; 0 is exact set-point following.
    t_max : float
        Give up after this much simulated time [s].
    sensor : SensorRing
    hit_radius : float
        Radius of the disc put at each unexplained hit [m].
    explained_tolerance : float
        A hit this close to a known obstacle is that obstacle [m].
    join_distance : float
        Hits of neighbouring rays closer than this are joined by a segment [m] (default
        ``0.4 m ~ 2 Ri``: a gap the robot could not pass anyway).
    memory : float
        Hits of the last ``memory`` seconds stay obstacles [s] (0: the current scan only).
    containment_margin : float
        ``CheckDynamicFeasibility`` keeps ``V0 <= (1 - margin) Kp`` (see
        :meth:`Experiment.check_feasibility`), room for the jumps of ``V`` at the samples.
    bubble_axis : {"target", "step"}
        X axis of new travelling bubbles, see :meth:`switchpot.switching.UnicycleNavigator.decide`.
    kp_fraction, directions, radial_steps, settle_speed, settle_heading
        As in :class:`switchpot.switching.NavigationSettings`.
    reserve_bubbles : bool
        Robots share their active bubbles (say by radio) and a robot switches only to a bubble
        whose disc (radius ``R + Ri`` [m], the room its body may use) stays at least
        ``reservation_margin`` away from the disc of every other robot's active bubble. Each
        robot stays inside its own bubble (containment), so two robots can never touch: the
        avoidance of Sec. 3.6, by sensing alone, is reactive and not certified (under noise two
        robots may touch; the certificate reports it). The price is waiting: a robot whose way
        is reserved keeps its bubble, and a deadlock lasts until ``t_max`` (goal not reached, and
        reported so) or until ``stall_time`` stops both. Default off (the dissertation's loop).
    reservation_margin : float
        Gap kept between reserved discs [m] (>= 0): room for a measured pose that is off (the
        noise) or a plant that lags, which can take a robot's body a little out of its bubble.
        Two robots each out by less than half of it still do not touch.
    stall_time : float
        A robot still travelling (mode ``run``) whose measured centre has moved less than
        ``Ri`` over the last ``stall_time`` seconds [s] is stopped as *stalled*: parked where
        it is (zero set-points) in the bubble it has, which it keeps (it stays an obstacle, and
        with ``reserve_bubbles`` a reservation, for the others); the other robots carry on.
        Like :attr:`switchpot.switching.NavigationSettings.stall_time`: a deadlock of reserved
        bubbles, or a robot held by what it senses, then ends instead of running to ``t_max``.
        Finite and > 0; ``t_max`` or more never stops a robot early.
    faults : Faults
        Injected faults (default none).
    """

    sample_period: float = 0.075
    decision_period: float = 0.15
    dt: float = 0.015
    plant_steps: int = 10
    speed_time_constant: float = 0.02
    t_max: float = 600.0
    sensor: SensorRing = SensorRing()
    hit_radius: float = 0.05
    explained_tolerance: float = 0.02
    join_distance: float = 0.4
    memory: float = 3.0
    kp_fraction: float = 0.95
    directions: int = 48
    radial_steps: int = 6
    settle_speed: float = 1e-3
    settle_heading: float = math.radians(1.0)
    bubble_axis: Literal["target", "step"] = "step"
    containment_margin: float = 0.1
    reserve_bubbles: bool = False
    reservation_margin: float = 0.05
    stall_time: float = 60.0
    faults: Faults = Faults()

    def __post_init__(self) -> None:
        numeric = (
            "sample_period", "decision_period", "t_max", "hit_radius", "containment_margin",
            "explained_tolerance", "join_distance", "memory", "speed_time_constant",
            "reservation_margin", "stall_time",
        )  # fmt: skip
        for name in numeric:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InvalidParameterError(
                    f"ExperimentSettings.{name} = {shown(value)} is not a number."
                )
        for name in ("sample_period", "decision_period", "t_max", "hit_radius", "stall_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(
                    f"ExperimentSettings.{name} = {shown(value)} must be > 0."
                )
        if not 0 <= self.containment_margin < 1:
            raise InvalidParameterError("ExperimentSettings.containment_margin must be in [0, 1).")
        if not isinstance(self.reserve_bubbles, bool):
            raise InvalidParameterError(
                f"ExperimentSettings.reserve_bubbles = {shown(self.reserve_bubbles)}: give True or "
                "False."
            )
        if not (math.isfinite(self.reservation_margin) and self.reservation_margin >= 0):
            raise InvalidParameterError(
                f"ExperimentSettings.reservation_margin = {shown(self.reservation_margin)} must "
                "be a finite distance >= 0 m."
            )
        for name in ("explained_tolerance", "join_distance", "memory"):
            if not getattr(self, name) >= 0:
                raise InvalidParameterError(f"ExperimentSettings.{name} must be >= 0.")
        if not math.isfinite(self.explained_tolerance):
            # an infinite tolerance would explain every hit away: the sensors would be off
            raise InvalidParameterError("ExperimentSettings.explained_tolerance must be finite.")
        # one sample of the plant is compiled into one function with its whole trajectory
        _whole(self.plant_steps, "ExperimentSettings.plant_steps", 1, 100_000)
        if not isinstance(self.sensor, SensorRing):
            raise InvalidParameterError(
                f"ExperimentSettings.sensor = {shown(self.sensor)}: give a SensorRing."
            )
        if not isinstance(self.faults, Faults):
            raise InvalidParameterError(
                f"ExperimentSettings.faults = {shown(self.faults)}: give a Faults."
            )
        if not (math.isfinite(self.speed_time_constant) and self.speed_time_constant >= 0):
            raise InvalidParameterError(
                f"ExperimentSettings.speed_time_constant = {shown(self.speed_time_constant)} must "
                "be >= 0 s (0: exact set-point following)."
            )
        if self.faults.dynamic_plant and not self.speed_time_constant > 0:
            raise InvalidParameterError(
                "the dynamic plant (Faults.plant_parameters / torque_limit) needs a speed loop "
                "with ExperimentSettings.speed_time_constant > 0 s."
            )
        if self.bubble_axis not in ("target", "step"):
            raise InvalidParameterError(
                f"ExperimentSettings.bubble_axis = {shown(self.bubble_axis)}: "
                "choose 'target' or 'step'."
            )
        ratio = self.decision_period / self.sample_period
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise InvalidParameterError(
                f"decision_period {self.decision_period} s must be a whole number of sample "
                f"periods {self.sample_period} s."
            )
        self.navigation()  # validates dt, kp_fraction... with NavigationSettings' messages

    @property
    def samples_per_decision(self) -> int:
        """Sample periods per decision."""
        return round(self.decision_period / self.sample_period)

    def navigation(self) -> NavigationSettings:
        """Settings of the navigator: its compiled loop covers one *sample* period (its
        ``decision_period`` is the sample period; decisions are timed here).

        Returns
        -------
        NavigationSettings
        """
        return NavigationSettings(
            dt=self.dt,
            decision_period=self.sample_period,
            t_max=self.t_max,
            kp_fraction=self.kp_fraction,
            directions=self.directions,
            radial_steps=self.radial_steps,
            settle_speed=self.settle_speed,
            settle_heading=self.settle_heading,
            # the Sec. 3.6 scenes and fault studies were designed with the dissertation's plan
            # for the robot's disc (the unknown obstacles sit on that plan); the sensed
            # obstacles make this loop re-route anyway
            plan_for="robot",
            # so are its bubbles: fixed (the unknown obstacles and faults were placed for them)
            bubble_size="fixed",
        )


@dataclasses.dataclass(frozen=True)
class RobotTask:
    """One robot's job.

    Attributes
    ----------
    name : str
    start : tuple of float
        ``(x, y, theta)`` at rest [m, m, rad].
    goal : tuple of float
        ``(x, y, theta)`` [m, m, rad].
    """

    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def __post_init__(self) -> None:
        for label in ("start", "goal"):
            value = getattr(self, label)
            try:
                v = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                v = np.empty(0)
            if v.shape != (3,) or not np.isfinite(v).all():
                raise InvalidParameterError(
                    f"RobotTask {shown(self.name)}: {label} = {shown(value)} must be (x, y, "
                    "theta), three finite numbers [m, m, rad]."
                )
