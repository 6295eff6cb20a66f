"""Settings and tasks of the Sec. 3.6 loop: timing, sensing and search
(:class:`ExperimentSettings`), the injected faults (:class:`Faults`, :class:`InjectedObstacle`;
what each does is in :mod:`switchpot.vehicles.unicycle.experiment`) and one robot's job
(:class:`RobotTask`).

Frozen dataclasses that check their own fields (declared with :func:`switchpot.fields.field`);
apart from the loop because the scenario files (:mod:`switchpot.scenario`) build them without
compiling or running anything.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Literal

import numpy as np

from switchpot.errors import InvalidParameterError, shown
from switchpot.fields import check_fields, field
from switchpot.navigation.settings import NavigationSettings
from switchpot.vehicles.unicycle.experiment.sensing import SensorRing

__all__ = ["ExperimentSettings", "Faults", "InjectedObstacle", "RobotTask"]



#: The doc of the fields that mean what they mean for a navigation.
_AS_NAVIGATION = "As in :class:`switchpot.navigation.settings.NavigationSettings`."

@dataclasses.dataclass(frozen=True)
class InjectedObstacle:
    """A circle that appears in the true scene during a run, inside a robot's next bubble.

    At the first decision at or after ``time`` at which the robot is travelling (mode ``run``),
    the loop looks at the bubble ``FindFreeBubble`` proposes next, centre ``c`` at a step ``s =
    |c - b|`` from the current bubble's centre ``b``, and puts the circle's centre at ``b + (Ro +
    radius + s / 2) w`` with ``w = (c - b) / s``: it does not touch the current bubble (the robot,
    contained in it, cannot already overlap it) and reaches ``s / 2`` deep into the next one.
    With a zero step it goes ``1 cm`` beyond the current bubble along the measured heading.
    Only the sensor ring can see it; collisions with it count from the moment it appears. Each
    field's unit, bound and meaning are declared with it.
    """

    time: float = field(ge=0, unit="s", doc="Earliest appearance.")
    radius: float = field(0.1, gt=0, unit="m", doc="Radius of the circle.")
    robot: int = field(
        0,
        integer=True,
        ge=0,
        doc="Index (in the task list) of the robot whose next bubble it lands in.",
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)


@dataclasses.dataclass(frozen=True)
class Faults:
    """Faults injected into the Sec. 3.6 loop; the defaults inject none. Each field's unit, bound
    and meaning are declared with it."""

    position_noise: float = field(
        0.0, ge=0, unit="m", doc="Standard deviation of the measured ``x`` and ``y`` (each)."
    )
    heading_noise: float = field(
        0.0, ge=0, unit="rad", doc="Standard deviation of the measured ``theta``."
    )
    seed: int = field(
        0,
        integer=True,
        ge=0,
        doc="Seed of the noise generator (one generator per run: same seed, same noise).",
    )
    plant_parameters: Mapping[str, float] | tuple[tuple[str, float], ...] = field(
        (),
        checked=False,
        doc="Parameters of the physical robot that differ from the controller's model (e.g. "
        '``{"m": 1.05 * 18.2, "Iz": 1.05 * 0.39375}``), each finite and > 0; makes the '
        "plant the dynamic unicycle of :func:`dynamic_speed_loop_plant`. Stored as sorted "
        "``(name, value)`` pairs.",
    )
    torque_limit: float | None = field(
        None,
        gt=0,
        unit="N m",
        doc="The plant's actuators clip ``|tau|_2`` here (dynamic plant); ``None``: no limit.",
    )
    setpoint_limits: tuple[float, float] | None = field(
        None,
        checked=False,
        unit="m/s, rad/s",
        doc="``(v_lim, w_lim)``, both finite and > 0: the plant clips ``|v_sp|`` and "
        "``|thetadot_sp|`` there.",
    )
    setpoint_delay: int = field(
        0,
        integer=True,
        ge=0,
        doc="Samples by which each set-point reaches the plant late (zero speeds before the "
        "first).",
    )
    obstacle: InjectedObstacle | None = field(
        None, kind=InjectedObstacle, doc="A circle that appears during the run."
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # plant_parameters and setpoint_limits are converted (sorted pairs, a float pair), not
        # only bounded: checked here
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
    """Timing, plant, sensing and search settings of the Sec. 3.6 loop. Each field's unit, bound
    and meaning are declared with it; ``dt``, ``kp_fraction``, ``directions``,
    ``radial_steps``, ``settle_speed`` and ``settle_heading`` are bounded by
    :class:`switchpot.navigation.settings.NavigationSettings` (:meth:`navigation`)."""

    sample_period: float = field(
        0.075, gt=0, unit="s", doc="Set-point period (0.075 s in Sec. 3.6)."
    )
    decision_period: float = field(
        0.15,
        gt=0,
        unit="s",
        doc="Bubble-creation period (0.15 s), a whole number of sample periods.",
    )
    dt: float = field(0.015, unit="s", doc="Onboard RK4 step; a whole number of steps per sample.")
    plant_steps: int = field(
        10,
        integer=True,
        ge=1,
        le=100_000,
        doc="RK4 steps of the plant per sample (also the resolution of the collision checks).",
        why="one sample of the plant is compiled into one function with its whole trajectory",
    )
    speed_time_constant: float = field(
        0.02,
        ge=0,
        unit="s",
        doc="``T`` of the plant's speed loop; 0 is exact set-point following.",
        why="0 is exact set-point following",
    )
    t_max: float = field(600.0, gt=0, unit="s", doc="Give up after this much simulated time.")
    sensor: SensorRing = field(SensorRing(), kind=SensorRing, doc="The range sensors.")
    hit_radius: float = field(
        0.05, gt=0, unit="m", doc="Radius of the disc put at each unexplained hit."
    )
    # finite: an infinite tolerance would explain every hit away (the sensors would be off)
    explained_tolerance: float = field(
        0.02, ge=0, unit="m", doc="A hit this close to a known obstacle is that obstacle."
    )
    join_distance: float = field(
        0.4,
        ge=0,
        finite=False,
        unit="m",
        doc="Hits of neighbouring rays closer than this are joined by a segment (default "
        "``0.4 m ~ 2 Ri``: a gap the robot could not pass anyway; ``inf``: join every pair).",
    )
    memory: float = field(
        3.0,
        ge=0,
        finite=False,
        unit="s",
        doc="Hits of the last ``memory`` seconds stay obstacles (0: the current scan only; "
        "``inf``: every hit).",
    )
    kp_fraction: float = field(0.95, doc=_AS_NAVIGATION)
    directions: int = field(
        48, integer=True, doc=_AS_NAVIGATION
    )
    radial_steps: int = field(
        6, integer=True, doc=_AS_NAVIGATION
    )
    settle_speed: float = field(
        1e-3, unit="rad/s", doc=_AS_NAVIGATION
    )
    settle_heading: float = field(
        math.radians(1.0),
        unit="rad",
        doc=_AS_NAVIGATION,
    )
    bubble_axis: Literal["target", "step"] = field(
        "step",
        choices=("target", "step"),
        doc="X axis of new travelling bubbles, see "
        ":meth:`switchpot.navigation.navigator.UnicycleNavigator.decide`.",
    )
    containment_margin: float = field(
        0.1,
        ge=0,
        lt=1,
        doc="``CheckDynamicFeasibility`` keeps ``V0 <= (1 - margin) Kp`` (see "
        ":meth:`Experiment.check_feasibility`), room for the jumps of ``V`` at the samples.",
    )
    reserve_bubbles: bool = field(
        False,
        flag=True,
        doc="Robots share their active bubbles (say by radio) and a robot switches only to a "
        "bubble whose disc (radius ``R + Ri`` [m], the room its body may use) stays at least "
        "``reservation_margin`` away from the disc of every other robot's active bubble. Each "
        "robot stays inside its own bubble (containment), so two robots can never touch: the "
        "avoidance of Sec. 3.6, by sensing alone, is reactive and not certified (under noise two "
        "robots may touch; the certificate reports it). The price is waiting: a robot whose way "
        "is reserved keeps its bubble, and a deadlock lasts until ``t_max`` (goal not reached, "
        "and reported so) or until ``stall_time`` stops both. Default off (the dissertation's "
        "loop).",
    )
    reservation_margin: float = field(
        0.05,
        ge=0,
        unit="m",
        doc="Gap kept between reserved discs: room for a measured pose that is off (the noise) "
        "or a plant that lags, which can take a robot's body a little out of its bubble. Two "
        "robots each out by less than half of it still do not touch.",
    )
    stall_time: float = field(
        60.0,
        gt=0,
        unit="s",
        doc="A robot still travelling (mode ``run``) whose measured centre has moved less than "
        "``Ri`` over the last ``stall_time`` seconds is stopped as *stalled*: parked where it is "
        "(zero set-points) in the bubble it has, which it keeps (it stays an obstacle, and with "
        "``reserve_bubbles`` a reservation, for the others); the other robots carry on. Like "
        ":attr:`switchpot.vehicles.unicycle.NavigationSettings.stall_time`: a deadlock of reserved "
        "bubbles, or a robot held by what it senses, then ends instead of running to ``t_max``. "
        "``t_max`` or more never stops a robot early.",
    )
    faults: Faults = field(Faults(), kind=Faults, doc="Injected faults (default none).")

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # across fields
        if self.faults.dynamic_plant and not self.speed_time_constant > 0:
            raise InvalidParameterError(
                "the dynamic plant (Faults.plant_parameters / torque_limit) needs a speed loop "
                "with ExperimentSettings.speed_time_constant > 0 s."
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
