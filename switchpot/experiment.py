"""The experiment loop of Sec. 3.6: speed set-points, range sensors, reactive multi-robot avoidance.

The Magellan Pro robots of the dissertation accept only speed set-points ``(v, thetadot)``. Each
robot therefore runs, every sample period ``Ts = 0.075 s``, the *dynamic* closed loop (unicycle
model + controller B or A of its active bubble, Sec. 3.3) from its measured state over one
period by fixed-step RK4 (one compiled CasADi call), and sends the speeds at the end of that
integration as the set-points for the interval that starts now. A slower process, every
``0.15 s``, runs one decision of Alg. 3.5.1 (:meth:`switchpot.switching.UnicycleNavigator.decide`)
and so creates new feasible bubbles.

The *physical* robot (the plant) is the same unicycle driven by a wheel-speed loop. Both wheels
have the same first-order loop, so ``v`` and ``thetadot`` (linear combinations of the wheel
speeds, (3.24)) follow their set-points with one time constant ``T`` (default 0.02 s)::

    xdot = v cos theta,  ydot = v sin theta,  thetadot' = w,
    vdot = (v_sp - v) / T,  wdot = (w_sp - w) / T,

integrated by RK4 (one compiled call per sample). ``T = 0`` is exact set-point following:
the speeds jump to the set-points and the pose moves along the arc of constant speeds. Because
both speeds share ``T``, the plant's ``(v, w)`` is always a convex combination of past set-points,
so its kinetic energy never exceeds the largest set-point energy (``U_KE`` is convex in ``nu``).

The robot measures its full state (pose and speeds; odometry corrected by the overhead cameras
in the experiment) at every sample, and the onboard integration restarts from it. The onboard
model's Lyapunov function can therefore jump at a sample (the plant lags the model). Two things
keep the bounds: ``CheckDynamicFeasibility`` is run with a containment margin (a new bubble is
taken only if ``V0 <= (1 - margin) Kp``, :meth:`Experiment.check_feasibility`), and the
certificate measures the largest level ``V / Kp`` the onboard model reached (containment needs
``< 1``) and checks containment, energy and clearance on the *plant's* trajectory too. The
speed loop must be fast against the sample period: with ``T = 0.05 s`` the jumps in the final
bubble (radius ``(1 + delta) Ri``, where a millimetre is a large fraction of ``R``) exceed the
margin and the certificate fails there.

Obstacles the global planner does not know (and other robots) are seen only by a ring of
infrared range sensors (:class:`SensorRing`: 16 rays from the robot's rim, computed by the
vectorised ray caster :func:`cast_rays` against the true scene). Hits that the known map does
not explain become obstacles for ``FindFreeBubble`` (:func:`sensed_obstacles`): a small disc at
each such hit of the last few seconds (the sparse ring sweeps over an object as the robot moves,
so a short memory fills in its outline) and segments joining neighbouring hits, so a new bubble
never intersects what the sensors saw. New travelling bubbles point their X axis along the step
from the robot to their centre (``bubble_axis="step"`` of
:meth:`~switchpot.switching.UnicycleNavigator.decide`, the direction ``v`` of Fig. 3.4): with
the X axis at the target, a detour step sideways leaves a slow robot on controller B's
equilibrium line and it stalls in front of the obstacle.

Several robots (Sec. 3.6.1, Figs. 3.9, 3.10) each have their own plan (made on the known map
only), their own bubble and scan; they are stepped in lock-step by sample periods and see each
other only through their sensors (each robot's disc is an obstacle in the others' ray casting).
Reactive avoidance does not guarantee that every robot reaches its goal; each robot's
:class:`RobotCertificate` says whether it did and whether every bound held.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from codegen.compiled import CompiledModel
from models.errors import InvalidParameterError
from switchpot.bounds import (
    UNICYCLE_CONTROL_TABLE_3_1,
    UnicycleControlParameters,
    gain_interval,
    kinetic_energy_speed_limits,
)
from switchpot.control import BubbleFrame
from switchpot.geometry import Scene
from switchpot.planner import BubbleChain
from switchpot.potentials import wrap_angle
from switchpot.simulate import ClosedLoop, FastFunction, closed_loop
from switchpot.switching import NavigationError, NavigationSettings, Segment, UnicycleNavigator

__all__ = [
    "Experiment",
    "ExperimentResult",
    "ExperimentSettings",
    "RobotCertificate",
    "RobotRun",
    "RobotTask",
    "Scan",
    "SensorRing",
    "cast_rays",
    "cast_rays_in_scene",
    "experiment_problem",
    "multi_robot_problem",
    "run_experiment_scenario",
    "sensed_obstacles",
    "speed_loop_plant",
]

FloatArray = NDArray[np.float64]


# -- ray casting ---------------------------------------------------------------------------------
def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """z-component of the 2-D cross product, broadcasting over leading axes."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def cast_rays(
    origins: ArrayLike,
    directions: ArrayLike,
    max_range: float,
    *,
    centres: ArrayLike | None = None,
    radii: ArrayLike | None = None,
    segments: ArrayLike | None = None,
) -> FloatArray:
    """Distance along each ray to the first solid circle or segment it meets (vectorised).

    Parameters
    ----------
    origins : array_like, shape (N, 2)
        Ray origins [m].
    directions : array_like, shape (N, 2)
        Ray directions (normalised here; must be non-zero).
    max_range : float
        Hits farther than this are reported as misses [m].
    centres : array_like, shape (K, 2), optional
        Circle centres [m]; the circles are solid.
    radii : array_like, shape (K,), optional
        Circle radii [m], > 0.
    segments : array_like, shape (S, 2, 2), optional
        Zero-thickness segments ``[[ax, ay], [bx, by]]`` [m].

    Returns
    -------
    numpy.ndarray, shape (N,)
        Distance [m] from the origin to the first hit, ``inf`` for a miss within ``max_range``.
        An origin inside (or on) a circle has distance 0. A ray running exactly along a segment
        (parallel and collinear) does not hit it: the wall has no thickness to hit.
    """
    o = np.asarray(origins, dtype=float).reshape(-1, 2)
    d = np.asarray(directions, dtype=float).reshape(-1, 2)
    if d.shape != o.shape:
        raise InvalidParameterError(
            f"origins {o.shape} and directions {d.shape} must both have shape (N, 2)."
        )
    norm = np.hypot(d[:, 0], d[:, 1])
    if not (norm > 0).all():
        raise InvalidParameterError("ray directions must be non-zero.")
    d = d / norm[:, None]
    best = np.full(o.shape[0], np.inf)
    if centres is not None and np.size(centres):
        c = np.asarray(centres, dtype=float).reshape(-1, 2)
        r = np.asarray(radii, dtype=float).reshape(-1)
        oc = o[:, None, :] - c[None, :, :]  # (N, K, 2)
        b = np.einsum("nkj,nj->nk", oc, d)  # (o - c) . d
        cc = np.einsum("nkj,nkj->nk", oc, oc) - r[None, :] ** 2  # > 0: origin outside
        disc = b * b - cc
        # nearer root of |o + t d - c|^2 = r^2; both roots share the sign of -b when cc > 0,
        # so t < 0 there means the circle is behind the origin
        t = -b - np.sqrt(np.maximum(disc, 0.0))
        inside = cc <= 0.0
        t = np.where(inside, 0.0, t)
        hit = inside | ((disc >= 0.0) & (t >= 0.0))
        np.minimum(best, np.where(hit, t, np.inf).min(axis=1), out=best)
    if segments is not None and np.size(segments):
        s = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
        a, e = s[:, 0, :], s[:, 1, :] - s[:, 0, :]  # (S, 2)
        w = a[None, :, :] - o[:, None, :]  # (N, S, 2): o + t d = a + u e  <=>  t d - u e = w
        den = _cross(d[:, None, :], e[None, :, :])  # d x e
        scale = np.hypot(e[:, 0], e[:, 1])[None, :]
        ok = np.abs(den) > 1e-12 * np.maximum(scale, 1e-300)
        safe = np.where(ok, den, 1.0)
        t = _cross(w, e[None, :, :]) / safe
        u = _cross(w, d[:, None, :]) / safe
        hit = ok & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        np.minimum(best, np.where(hit, t, np.inf).min(axis=1), out=best)
    best[best > max_range] = np.inf
    return best


def _bounds_segments(scene: Scene) -> FloatArray:
    """The four walls of a 2-D scene's bounds as segments, shape (4, 2, 2) (or (0, 2, 2))."""
    if scene.bounds is None:
        return np.empty((0, 2, 2))
    (x0, y0), (x1, y1) = scene.bounds
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)


def cast_rays_in_scene(
    scene: Scene, origins: ArrayLike, directions: ArrayLike, max_range: float
) -> FloatArray:
    """:func:`cast_rays` against every obstacle of a 2-D scene, its bounds' walls included.

    Parameters
    ----------
    scene : Scene
        2-D.
    origins, directions : array_like, shape (N, 2)
    max_range : float
        [m].

    Returns
    -------
    numpy.ndarray, shape (N,)
        Distances [m], ``inf`` for misses.
    """
    if scene.dim != 2:
        raise InvalidParameterError(f"ray casting is 2-D; the scene is {scene.dim}-D.")
    segments = np.concatenate([scene.segments, _bounds_segments(scene)])
    return cast_rays(
        origins,
        directions,
        max_range,
        centres=scene.ball_centres,
        radii=scene.ball_radii,
        segments=segments,
    )


@dataclasses.dataclass(frozen=True)
class Scan:
    """One reading of the sensor ring.

    Attributes
    ----------
    angles : numpy.ndarray, shape (n,)
        World angle of each ray [rad], wrapped.
    origins : numpy.ndarray, shape (n, 2)
        Ray origins on the robot's rim [m].
    distances : numpy.ndarray, shape (n,)
        Measured range from the rim [m], ``inf`` where nothing is within range.
    points : numpy.ndarray, shape (n, 2)
        End points: the hit, or the ray's end at full range [m].
    """

    angles: FloatArray
    origins: FloatArray
    distances: FloatArray
    points: FloatArray

    @property
    def hit(self) -> NDArray[np.bool_]:
        """Rays that hit something within range, shape ``(n,)``."""
        return np.isfinite(self.distances)


@dataclasses.dataclass(frozen=True)
class SensorRing:
    """A ring of range sensors on the robot's periphery (16 IR sensors on the Magellan Pro).

    Attributes
    ----------
    rays : int
        Number of sensors, equally spaced in angle from the heading.
    range : float
        Range from the robot's rim [m]. The default, 0.6 m, reaches 0.8 m from the centre,
        beyond the farthest point ``xi_m + Ro = 0.55 m`` a new bubble can cover.
    """

    rays: int = 16
    range: float = 0.6

    def __post_init__(self) -> None:
        if int(self.rays) < 3:
            raise InvalidParameterError(f"SensorRing.rays = {self.rays!r} must be >= 3.")
        if not (math.isfinite(self.range) and self.range > 0):
            raise InvalidParameterError(f"SensorRing.range = {self.range!r} must be > 0 [m].")

    def scan(self, pose: ArrayLike, robot_radius: float, scene: Scene) -> Scan:
        """Read the ring at ``pose`` against the true ``scene``.

        Parameters
        ----------
        pose : array_like
            ``[x, y, theta]`` [m, m, rad] (extra entries ignored).
        robot_radius : float
            ``Ri`` [m]: the rays start on the rim.
        scene : Scene
            Everything the sensors can see (static obstacles, other robots' discs).

        Returns
        -------
        Scan
        """
        x, y, theta = (float(v) for v in np.asarray(pose, dtype=float)[:3])
        angles = wrap_angle(theta + 2 * np.pi * np.arange(self.rays) / self.rays)
        u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        origins = np.array([x, y]) + robot_radius * u
        distances = cast_rays_in_scene(scene, origins, u, self.range)
        reach = np.where(np.isfinite(distances), distances, self.range)
        return Scan(np.asarray(angles), origins, distances, origins + reach[:, None] * u)


def sensed_obstacles(
    scan: Scan,
    known: Scene,
    *,
    hit_radius: float,
    explained_tolerance: float,
    join_distance: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Obstacles for ``FindFreeBubble`` from one scan: what the known map does not explain.

    A hit within ``explained_tolerance`` of a known obstacle is that obstacle (the bubble
    already avoids it exactly). Every other hit becomes a disc of radius ``hit_radius``, and
    hits of neighbouring rays closer than ``join_distance`` are joined by a segment: they are
    most likely one object's surface, and a gap that narrow is one the robot could not use
    anyway, so the segment closes the angular gap between the rays without losing a passage.

    Parameters
    ----------
    scan : Scan
    known : Scene
        The map the planner knows.
    hit_radius : float
        [m].
    explained_tolerance : float
        [m].
    join_distance : float
        [m].

    Returns
    -------
    centres : numpy.ndarray, shape (K, 2)
    radii : numpy.ndarray, shape (K,)
    segments : numpy.ndarray, shape (S, 2, 2)
        [m].
    """
    hit = scan.hit
    unexplained = np.zeros_like(hit)
    if hit.any():
        unexplained[hit] = known.clearance(scan.points[hit]) > explained_tolerance
    centres = scan.points[unexplained]
    following = np.roll(np.arange(len(hit)), -1)
    gap = np.linalg.norm(scan.points[following] - scan.points, axis=1)
    edge = unexplained & unexplained[following] & (gap < join_distance)
    segments = np.stack([scan.points[edge], scan.points[following[edge]]], axis=1)
    return centres, np.full(len(centres), float(hit_radius)), segments.reshape(-1, 2, 2)


# -- the physical robot ---------------------------------------------------------------------------
def speed_loop_plant(sample_period: float, steps: int, time_constant: float) -> ClosedLoop:
    """The physical robot over one sample period: unicycle kinematics behind a speed loop.

    Parameters
    ----------
    sample_period : float
        [s].
    steps : int
        RK4 steps per period.
    time_constant : float
        ``T`` of the first-order speed loop [s]; 0 for exact set-point following (then the
        caller sets the state's speeds to the set-points at the start of the period).

    Returns
    -------
    ClosedLoop
        ``(x[5], setpoint[2]) -> (X[5, steps], U[2, steps], MON[0, steps], x_end[5])`` with
        ``x = [xc, yc, theta, v, thetadot]`` [m, m, rad, m/s, rad/s].
    """
    if not (math.isfinite(time_constant) and time_constant >= 0):
        raise InvalidParameterError(f"speed-loop time constant {time_constant!r} must be >= 0 s.")
    x, u = ca.SX.sym("x", 5), ca.SX.sym("setpoint", 2)
    if time_constant > 0:
        accel = (u - x[3:5]) / time_constant
    else:
        accel = ca.SX.zeros(2)
    xdot = ca.vertcat(x[3] * ca.cos(x[2]), x[3] * ca.sin(x[2]), x[4], accel)
    dynamics = ca.Function("plant", [x, u], [xdot])
    xs, setpoint = ca.SX.sym("x", 5), ca.SX.sym("theta", 2)
    passthrough = ca.Function("setpoint", [xs, setpoint], [setpoint])
    return closed_loop(dynamics, passthrough, sample_period / steps, steps)


# -- settings, tasks, results ---------------------------------------------------------------------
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

    def __post_init__(self) -> None:
        for name in ("sample_period", "decision_period", "t_max", "hit_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"ExperimentSettings.{name} = {value!r} must be > 0.")
        if not 0 <= self.containment_margin < 1:
            raise InvalidParameterError("ExperimentSettings.containment_margin must be in [0, 1).")
        for name in ("explained_tolerance", "join_distance", "memory"):
            if not getattr(self, name) >= 0:
                raise InvalidParameterError(f"ExperimentSettings.{name} must be >= 0.")
        if int(self.plant_steps) < 1:
            raise InvalidParameterError("ExperimentSettings.plant_steps must be >= 1.")
        if not (math.isfinite(self.speed_time_constant) and self.speed_time_constant >= 0):
            raise InvalidParameterError(
                f"ExperimentSettings.speed_time_constant = {self.speed_time_constant!r} must be "
                ">= 0 s (0: exact set-point following)."
            )
        if self.bubble_axis not in ("target", "step"):
            raise InvalidParameterError(
                f"ExperimentSettings.bubble_axis = {self.bubble_axis!r}: choose 'target' or 'step'."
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


@dataclasses.dataclass(frozen=True)
class RobotCertificate:
    """Every bound of one robot's run, measured on the onboard model and on the plant.

    Attributes
    ----------
    max_torque_ratio : float
        ``max |tau|_2 / |tau|max`` of the onboard model (<= 1).
    max_kinetic_ratio : float
        ``max U_KE / U_KE_max`` of the onboard model (<= 1).
    max_plant_kinetic_ratio : float
        The same for the physical robot's speeds (<= 1).
    max_lyapunov_level : float
        ``max V / Kp`` of the onboard model over all samples (< 1 keeps it in its bubble).
    max_lyapunov_increase : float
        Largest relative increase of ``V`` between RK4 steps of one onboard integration
        (integration error only; resets at samples are excluded).
    max_reset_increase : float
        Largest increase of ``V / Kp`` from the end of one onboard integration to the measured
        state at the next sample, same bubble (the plant's lag).
    max_rho_ratio : float
        ``max rho / R`` of the physical robot in its active bubble (< 1).
    left_bubble : bool
        ``rho >= R`` ever held for the physical robot.
    min_clearance : float
        Smallest distance between the robot's disc and the true static scene (known and
        unknown obstacles) [m] (> 0: no collision).
    min_unknown_clearance : float
        The same for the unknown obstacles only [m] (``inf`` without any).
    min_robot_distance : float
        Smallest distance between this robot's centre and another robot's [m] (``inf`` alone;
        > ``2 Ri``: no collision).
    unsafe_bubbles : int
        Switched-to bubbles that intersected an obstacle (static, known or not, or another
        robot's disc) at the moment of the switch: what the sensors missed.
    goal_reached : bool
        Ended within ``delta Ri`` of the goal, heading within ``settle_heading``.
    final_position_error, final_heading_error : float
        [m], [rad] (wrapped).
    switches : int
    time : float
        Time the robot finished (or the run ended) [s].
    robot_radius : float
        ``Ri`` [m], for the collision test.
    """

    max_torque_ratio: float
    max_kinetic_ratio: float
    max_plant_kinetic_ratio: float
    max_lyapunov_level: float
    max_lyapunov_increase: float
    max_reset_increase: float
    max_rho_ratio: float
    left_bubble: bool
    min_clearance: float
    min_unknown_clearance: float
    min_robot_distance: float
    unsafe_bubbles: int
    goal_reached: bool
    final_position_error: float
    final_heading_error: float
    switches: int
    time: float
    robot_radius: float
    lyapunov_tolerance: float = 1e-6

    @property
    def collision_free(self) -> bool:
        """No contact with a static obstacle or another robot."""
        return self.min_clearance > 0.0 and self.min_robot_distance > 2 * self.robot_radius

    @property
    def bounds_hold(self) -> bool:
        """Torque, kinetic energy (model and plant), containment, Lyapunov and no collision."""
        return (
            self.max_torque_ratio <= 1.0
            and self.max_kinetic_ratio <= 1.0
            and self.max_plant_kinetic_ratio <= 1.0
            and self.max_lyapunov_level < 1.0
            and self.max_lyapunov_increase <= self.lyapunov_tolerance
            and not self.left_bubble
            and self.collision_free
        )

    @property
    def holds(self) -> bool:
        """Every bound held and the goal was reached."""
        return self.bounds_hold and self.goal_reached

    def as_dict(self) -> dict[str, float | bool | int | None]:
        """The fields and the derived verdicts.

        Returns
        -------
        dict
            JSON-able (infinite distances become ``None``).
        """
        out: dict[str, Any] = dataclasses.asdict(self)
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
        out.update(
            collision_free=self.collision_free, bounds_hold=self.bounds_hold, holds=self.holds
        )
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class RobotRun:
    """One robot's run.

    Attributes
    ----------
    task : RobotTask
    plan : BubbleChain
        Made on the known map only.
    t : numpy.ndarray, shape (N,)
        Plant sample times [s] (``plant_steps`` per sample period).
    x : numpy.ndarray, shape (N, 5)
        Physical robot ``[xc, yc, theta, v, thetadot]``.
    plant_segment_index : numpy.ndarray, shape (N,)
        Segment whose bubble the robot was in at each plant sample (-1 once parked at the
        goal).
    onboard_t : numpy.ndarray, shape (M,)
        Onboard RK4 sample times [s].
    onboard_x : numpy.ndarray, shape (M, 5)
        Onboard model states (restarted from the measurement at every sample period).
    tau : numpy.ndarray, shape (M, 2)
        Onboard wheel torques [N m].
    kinetic_energy, lyapunov : numpy.ndarray, shape (M,)
        Onboard ``U_KE`` [J] and ``V`` [J].
    setpoint_t : numpy.ndarray, shape (K,)
        Start of each sample period [s].
    setpoints : numpy.ndarray, shape (K, 2)
        ``(v, thetadot)`` sent for it [m/s, rad/s].
    segment_index : numpy.ndarray, shape (M,)
        Segment of each onboard sample.
    segments : list of Segment
    sensed : list of (float, numpy.ndarray)
        Decision time [s] and the unexplained hits seen then, shape ``(k, 2)`` [m].
    certificate : RobotCertificate
    """

    task: RobotTask
    plan: BubbleChain
    t: FloatArray
    x: FloatArray
    plant_segment_index: NDArray[np.intp]
    onboard_t: FloatArray
    onboard_x: FloatArray
    tau: FloatArray
    kinetic_energy: FloatArray
    lyapunov: FloatArray
    setpoint_t: FloatArray
    setpoints: FloatArray
    segment_index: NDArray[np.intp]
    segments: list[Segment]
    sensed: list[tuple[float, FloatArray]]
    certificate: RobotCertificate

    @property
    def name(self) -> str:
        return self.task.name

    def sensed_points(self) -> FloatArray:
        """Every unexplained hit of the run, shape ``(k, 2)`` [m]."""
        pts = [p for _, p in self.sensed if len(p)]
        return np.vstack(pts) if pts else np.empty((0, 2))


@dataclasses.dataclass(frozen=True, eq=False)
class ExperimentResult:
    """A run of one or several robots.

    Attributes
    ----------
    robots : list of RobotRun
    known : Scene
        The map the planners knew.
    unknown : Scene or None
        Static obstacles only the sensors could see.
    parameters : UnicycleControlParameters
    settings : ExperimentSettings
    distances : numpy.ndarray, shape (N, R, R)
        Centre-to-centre distances between robots at every plant sample [m].
    wall_time : float
        Wall-clock time of the loop (planning and compilation excluded) [s].
    speed_limits : tuple of float
        Largest ``|v|`` [m/s] and ``|thetadot|`` [rad/s] that ``U_KE <= U_KE_max`` allows
        (not both at once).
    """

    robots: list[RobotRun]
    known: Scene
    unknown: Scene | None
    parameters: UnicycleControlParameters
    settings: ExperimentSettings
    distances: FloatArray
    wall_time: float
    speed_limits: tuple[float, float]

    @property
    def t(self) -> FloatArray:
        """Plant sample times [s], shape ``(N,)`` (shared by every robot)."""
        return self.robots[0].t

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds (of all robots together, stepped in lock-step) per wall second."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    def min_robot_distance(self) -> float:
        """Smallest centre-to-centre distance between any two robots over the run.

        Returns
        -------
        float
            [m]; ``inf`` for a single robot.
        """
        n = len(self.robots)
        if n < 2:
            return math.inf
        iu = np.triu_indices(n, 1)
        return float(self.distances[:, iu[0], iu[1]].min())


def _true_scene(known: Scene, unknown: Scene | None) -> Scene:
    if unknown is None or unknown.n_obstacles == 0:
        return known
    return known.extended(
        ball_centres=unknown.ball_centres, ball_radii=unknown.ball_radii, segments=unknown.segments
    )


@dataclasses.dataclass
class _Robot:
    """Mutable per-robot state of a run (internal)."""

    task: RobotTask
    plan: BubbleChain
    goal: FloatArray
    x: FloatArray
    segment: Segment | None = None
    done: bool = False
    finished_at: float = math.nan
    segments: list[Segment] = dataclasses.field(default_factory=list)
    onboard_x: list[FloatArray] = dataclasses.field(default_factory=list)
    tau: list[FloatArray] = dataclasses.field(default_factory=list)
    mon: list[FloatArray] = dataclasses.field(default_factory=list)
    seg_index: list[NDArray[np.intp]] = dataclasses.field(default_factory=list)
    onboard_t: list[FloatArray] = dataclasses.field(default_factory=list)
    plant_x: list[FloatArray] = dataclasses.field(default_factory=list)
    plant_seg: list[int] = dataclasses.field(default_factory=list)
    setpoints: list[FloatArray] = dataclasses.field(default_factory=list)
    sensed: list[tuple[float, FloatArray]] = dataclasses.field(default_factory=list)
    recent: collections.deque[tuple[float, FloatArray]] = dataclasses.field(
        default_factory=collections.deque
    )
    end_level: float = math.nan
    end_key: tuple[str, float, float, float, float] | None = None
    reset_rises: list[float] = dataclasses.field(default_factory=list)
    unsafe: int = 0


class Experiment:
    """The Sec. 3.6 loop for one or several robots among known and unknown obstacles.

    Parameters
    ----------
    model : CompiledModel
        The compiled unicycle (``codegen.compile(models.get("unicycle"))``).
    known : Scene
        The map the planners know (2-D).
    unknown : Scene, optional
        Static obstacles the planners do not know; only the sensors see them.
    parameters : UnicycleControlParameters, optional
        Table 3.1 by default; the same for every robot.
    settings : ExperimentSettings, optional

    Notes
    -----
    The :class:`~switchpot.switching.UnicycleNavigator` holds no per-run state (each robot's
    active bubble, gain and mode live in its own :class:`~switchpot.switching.Segment`), so one
    instance, and its compiled loops, serves every robot; each robot has its own plan, bubble
    and scan.
    """

    def __init__(
        self,
        model: CompiledModel,
        known: Scene,
        unknown: Scene | None = None,
        parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
        settings: ExperimentSettings | None = None,
    ) -> None:
        self.settings = settings or ExperimentSettings()
        self.parameters = parameters
        self.known = known
        self.unknown = unknown
        self.scene = _true_scene(known, unknown)
        self.navigator = UnicycleNavigator(model, known, parameters, self.settings.navigation())
        s = self.settings
        self.plant = speed_loop_plant(s.sample_period, s.plant_steps, s.speed_time_constant)
        self._energy = {k: FastFunction(c.lyapunov) for k, c in self.navigator.controllers.items()}
        self._B_norm = self.navigator.controllers["B"].B_norm  # constant for the unicycle
        self._chi_m: dict[tuple[str, float], float] = {}
        # S^T M S = diag(m, Iz) is configuration-independent for the unicycle
        self._STMS = np.asarray(model.STMS(np.zeros(3)), dtype=float)

    def prepare(self) -> None:
        """Compile the onboard loops and compute ``chi_m`` (done before a run is timed)."""
        self.navigator.prepare()

    def check_feasibility(self, x: np.ndarray, bubble: BubbleFrame, kind: str) -> float | None:
        """``CheckDynamicFeasibility`` with a containment margin for the plant's lag.

        The state is tested as if its ``U_Sigma(q0)`` were ``margin`` higher: (2.24) then
        gives ``V0 <= (1 - margin) Kp`` and (2.33) ``V0 <= U_KE_max - margin Kp``, so the
        jumps of ``V`` at the samples (the onboard model restarts from the measured state) have
        ``margin Kp`` of room before containment or the energy bound could be lost. ``margin =
        0`` is exactly (2.24), (2.34), (2.46).

        Parameters
        ----------
        x : numpy.ndarray, shape (5,)
            Measured state.
        bubble : BubbleFrame
        kind : {"A", "B"}

        Returns
        -------
        float or None
            ``Kp`` [J] at ``kp_fraction`` of the (narrowed) interval, ``None`` if empty.
        """
        controller = self.navigator.controllers[kind]
        key = (kind, bubble.R)
        if key not in self._chi_m:
            self._chi_m[key] = controller.chi_m(bubble.R)
        _, U_sigma, U_KE = self._energy[kind](x, controller.params(0.0, bubble))
        p = self.parameters
        interval = gain_interval(
            float(U_sigma[0, 0]) + self.settings.containment_margin,
            float(U_KE[0, 0]),
            U_KE_max=p.U_KE_max,
            tau_max=p.tau_max,
            B_norm=self._B_norm,
            chi_m=self._chi_m[key],
        )
        if not interval.feasible:
            return None
        return interval.pick(self.settings.kp_fraction)

    def plan(self, task: RobotTask) -> BubbleChain:
        """Alg. 1.2.1 on the known map for ``task`` (robot radius ``Ri``).

        Parameters
        ----------
        task : RobotTask

        Returns
        -------
        BubbleChain

        Raises
        ------
        NavigationError
            Start or goal closer than ``Ro`` to a known obstacle.
        """
        return self.navigator.plan(task.start[:2], task.goal[:2])

    # -- one robot, one sample -------------------------------------------------------------------
    def _kinetic(self, nu: FloatArray) -> FloatArray:
        return 0.5 * np.einsum("ni,ij,nj->n", nu, self._STMS, nu)

    def _level(self, kind: str, x: FloatArray, seg: Segment) -> float:
        V, _, _ = self._energy[kind](x, self.navigator.controllers[kind].params(seg.Kp, seg.bubble))
        return float(V[0, 0]) / seg.Kp

    def _sense(self, robot: _Robot, others: list[_Robot], t: float) -> Scene:
        """Scan against the true scene and the other robots; the scene ``FindFreeBubble`` uses."""
        s, Ri = self.settings, self.parameters.Ri
        visible = self.scene
        if others:
            visible = self.scene.extended(
                ball_centres=np.array([o.x[:2] for o in others]),
                ball_radii=np.full(len(others), Ri),
            )
        scan = s.sensor.scan(robot.x, Ri, visible)
        centres, _, segments = sensed_obstacles(
            scan,
            self.known,
            hit_radius=s.hit_radius,
            explained_tolerance=s.explained_tolerance,
            join_distance=s.join_distance,
        )
        robot.sensed.append((t, centres))
        # hits of the last `memory` seconds: the sparse ring sweeps over an object as the robot
        # moves and turns, so a short memory fills in its outline (and lets moving robots go)
        robot.recent.append((t, centres))
        while t - robot.recent[0][0] > s.memory + 1e-9:
            robot.recent.popleft()
        recent = [c for _, c in robot.recent if len(c)]
        if not recent:
            return self.known
        remembered = np.vstack(recent)
        return self.known.extended(
            ball_centres=remembered,
            ball_radii=np.full(len(remembered), s.hit_radius),
            segments=segments,
        )

    def _unsafe(self, seg: Segment, others: list[_Robot]) -> bool:
        """Whether a freshly switched-to bubble meets a true obstacle or another robot."""
        Ro, Ri = self.parameters.Ro, self.parameters.Ri
        centre = np.array([seg.bubble.x, seg.bubble.y])
        if self.scene.clearance(centre)[0] < Ro * (1 - 1e-12):
            return True
        return any(np.hypot(*(o.x[:2] - centre)) < Ro + Ri for o in others)

    def _onboard(self, robot: _Robot, t: float) -> FloatArray:
        """Integrate the dynamic closed loop over one sample from the measured state; the
        speeds it ends with are the set-points."""
        seg = robot.segment
        assert seg is not None
        nav = self.navigator
        loop = nav.loop(seg.kind)
        params = nav.controllers[seg.kind].params(seg.Kp, seg.bubble)
        key = (seg.kind, seg.Kp, seg.bubble.x, seg.bubble.y, seg.bubble.angle)
        if key == robot.end_key:
            # V at the measured state vs V where the model ended, same bubble: the plant's lag
            robot.reset_rises.append(self._level(seg.kind, robot.x, seg) - robot.end_level)
        X, TAU, MON, x_end = loop(robot.x, params)
        robot.onboard_x.append(X.T)
        robot.tau.append(TAU.T)
        robot.mon.append(MON.T)
        robot.onboard_t.append(t + loop.dt * np.arange(loop.steps))
        robot.seg_index.append(np.full(loop.steps, len(robot.segments) - 1))
        robot.end_level, robot.end_key = self._level(seg.kind, x_end, seg), key
        return x_end[3:5].copy()

    # -- the run ---------------------------------------------------------------------------------
    def run(
        self, tasks: Sequence[RobotTask], *, plans: Sequence[BubbleChain] | None = None
    ) -> ExperimentResult:
        """Run every robot to its goal (or until ``t_max``) in lock-step.

        Parameters
        ----------
        tasks : sequence of RobotTask
        plans : sequence of BubbleChain, optional
            One per task, from :meth:`plan`; planned on the known map when omitted.

        Returns
        -------
        ExperimentResult

        Raises
        ------
        NavigationError
            A start or goal too close to a known obstacle (from the planner's check), a start
            whose first bubble meets an unknown obstacle or another robot.
        """
        s, p = self.settings, self.parameters
        if not tasks:
            raise NavigationError("give at least one RobotTask.")
        plans = list(plans) if plans is not None else [self.plan(task) for task in tasks]
        robots = []
        for task, plan in zip(tasks, plans, strict=True):
            x = np.zeros(5)
            x[:3] = np.asarray(task.start, dtype=float)
            robots.append(_Robot(task, plan, np.asarray(task.goal, dtype=float), x))
        for i, r in enumerate(robots):
            clearance = float(self.scene.clearance(r.x[:2])[0])
            near = [o for j, o in enumerate(robots) if j != i]
            gap = min((np.hypot(*(o.x[:2] - r.x[:2])) for o in near), default=math.inf)
            if clearance < p.Ro or gap < p.Ro + p.Ri:
                raise NavigationError(
                    f"robot {r.task.name!r} starts {clearance:.3f} m from an obstacle and "
                    f"{gap:.3f} m from another robot; its first bubble (radius Ro = {p.Ro:.3f} m) "
                    f"needs clearance >= Ro and >= Ro + Ri from the others."
                )
        self.prepare()
        started = time.perf_counter()
        nav, per_decision = self.navigator, s.samples_per_decision
        feasibility = self.check_feasibility
        exact = s.speed_time_constant == 0
        distances = []
        k, t = 0, 0.0
        while True:
            t = k * s.sample_period
            setpoints = []
            for i, r in enumerate(robots):
                others = [o for j, o in enumerate(robots) if j != i]
                if r.done:
                    setpoints.append(np.zeros(2))  # parked at its goal
                    continue
                if k == 0:
                    r.segment = nav.first_segment(r.x, r.plan, feasibility=feasibility)
                    r.segments.append(r.segment)
                elif k % per_decision == 0:
                    sensed = self._sense(r, others, t)
                    following = nav.decide(
                        r.segment,
                        r.x,
                        t,
                        r.plan,
                        r.goal,
                        scene=sensed,
                        feasibility=feasibility,
                        bubble_axis=s.bubble_axis,
                    )
                    if following is None:
                        r.done, r.finished_at = True, t
                        setpoints.append(np.zeros(2))
                        continue
                    r.segment = following
                    r.segments.append(following)
                    if following.switched and self._unsafe(following, others):
                        r.unsafe += 1
                setpoints.append(self._onboard(r, t))
            for r, sp in zip(robots, setpoints, strict=True):
                r.setpoints.append(sp)
                x0 = r.x.copy()
                if exact:
                    x0[3:5] = sp
                X, _, _, x_end = self.plant(x0, sp)
                r.plant_x.append(X.T)
                r.plant_seg.append(len(r.segments) - 1 if not r.done else -1)
                r.x = x_end
            centres = np.stack([r.plant_x[-1][:, :2] for r in robots], axis=1)  # (steps, R, 2)
            distances.append(
                np.linalg.norm(centres[:, :, None, :] - centres[:, None, :, :], axis=3)
            )
            k += 1
            if all(r.done for r in robots) or (k * s.sample_period >= s.t_max - 1e-9):
                break
            if not all(np.isfinite(r.x).all() for r in robots):
                break
        wall = time.perf_counter() - started
        t_end = k * s.sample_period
        D = np.concatenate(distances + [self._final_distances(robots)])
        runs = [self._result(i, r, robots, D, t_end) for i, r in enumerate(robots)]
        limits = kinetic_energy_speed_limits(p.U_KE_max, self._STMS)
        return ExperimentResult(
            runs, self.known, self.unknown, p, s, D, wall, (float(limits[0]), float(limits[1]))
        )

    @staticmethod
    def _final_distances(robots: list[_Robot]) -> FloatArray:
        c = np.stack([r.x[:2] for r in robots])
        return np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)[None]

    def _result(
        self, i: int, r: _Robot, robots: list[_Robot], D: FloatArray, t_end: float
    ) -> RobotRun:
        s, p = self.settings, self.parameters
        steps = s.plant_steps
        X = np.vstack(r.plant_x + [r.x[None, :]])
        t = np.arange(len(X)) * (s.sample_period / steps)
        # the bubble of each plant sample: the one the onboard model used for that sample
        seg_of_sample = np.repeat(np.array(r.plant_seg), steps)
        seg_of_sample = np.append(seg_of_sample, seg_of_sample[-1])
        moving = seg_of_sample >= 0
        centres = np.array(
            [[r.segments[j].bubble.x, r.segments[j].bubble.y] for j in seg_of_sample[moving]]
        )
        radii = np.array([r.segments[j].bubble.R for j in seg_of_sample[moving]])
        rho_ratio = np.linalg.norm(X[moving, :2] - centres, axis=1) / radii
        OX = np.vstack(r.onboard_x)
        TAU = np.vstack(r.tau)
        MON = np.vstack(r.mon)
        seg = np.concatenate(r.seg_index)
        Kp = np.array([r.segments[j].Kp for j in seg])
        V = MON[:, 2]
        # V must not increase between RK4 steps of one onboard integration (one sample)
        chunk = np.repeat(np.arange(len(r.mon)), [len(m) for m in r.mon])
        same = chunk[1:] == chunk[:-1]
        rise = (V[1:] - V[:-1]) / np.maximum(np.abs(V[:-1]), 1e-300)
        max_rise = float(rise[same].max()) if same.any() else 0.0
        clearance = self.scene.clearance(X[:, :2]) - p.Ri
        if self.unknown is not None and self.unknown.n_obstacles:
            unknown_clearance = float((self.unknown.clearance(X[:, :2]) - p.Ri).min())
        else:
            unknown_clearance = math.inf
        others = [j for j in range(len(robots)) if j != i]
        robot_distance = float(D[:, i, others].min()) if others else math.inf
        position_error = float(np.hypot(*(X[-1, :2] - r.goal[:2])))
        heading_error = abs(float(wrap_angle(X[-1, 2] - r.goal[2])))
        certificate = RobotCertificate(
            max_torque_ratio=float(MON[:, 0].max() / p.tau_max),
            max_kinetic_ratio=float(MON[:, 1].max() / p.U_KE_max),
            max_plant_kinetic_ratio=float(self._kinetic(X[:, 3:5]).max() / p.U_KE_max),
            max_lyapunov_level=float((V / Kp).max()),
            max_lyapunov_increase=max(max_rise, 0.0),
            max_reset_increase=max([0.0, *r.reset_rises]),
            max_rho_ratio=float(rho_ratio.max()),
            left_bubble=bool((rho_ratio >= 1.0).any()),
            min_clearance=float(clearance.min()),
            min_unknown_clearance=unknown_clearance,
            min_robot_distance=robot_distance,
            unsafe_bubbles=r.unsafe,
            goal_reached=bool(
                r.done and position_error <= p.delta * p.Ri and heading_error <= s.settle_heading
            ),
            final_position_error=position_error,
            final_heading_error=heading_error,
            switches=int(sum(sg.switched for sg in r.segments)) - 1,
            time=float(r.finished_at if r.done else t_end),
            robot_radius=p.Ri,
        )
        return RobotRun(
            task=r.task,
            plan=r.plan,
            t=t,
            x=X,
            plant_segment_index=seg_of_sample,
            onboard_t=np.concatenate(r.onboard_t),
            onboard_x=OX,
            tau=TAU,
            kinetic_energy=MON[:, 1],
            lyapunov=V,
            setpoint_t=np.arange(len(r.setpoints)) * s.sample_period,
            setpoints=np.array(r.setpoints),
            segment_index=seg,
            segments=r.segments,
            sensed=r.sensed,
            certificate=certificate,
        )


# -- scenarios -------------------------------------------------------------------------------------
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


def _summary(result: ExperimentResult) -> dict[str, Any]:
    return {
        "robots": [
            {
                "name": r.name,
                "reached": r.certificate.goal_reached,
                "certificate": r.certificate.as_dict(),
                "plan_bubbles": len(r.plan),
                "sensed_points": int(len(r.sensed_points())),
            }
            for r in result.robots
        ],
        "min_robot_distance_m": (result.min_robot_distance() if len(result.robots) > 1 else None),
        "simulated_time_s": float(result.t[-1]),
        "wall_time_s": result.wall_time,
        "real_time_factor": result.real_time_factor,
        "sample_period_s": result.settings.sample_period,
        "decision_period_s": result.settings.decision_period,
        "speed_time_constant_s": result.settings.speed_time_constant,
        "sensor": dataclasses.asdict(result.settings.sensor),
    }


def run_experiment_scenario(name: str, out_dir: Path, *, gif: bool = False) -> dict[str, Any]:
    """Run a built-in Sec. 3.5-3.6 scenario, write its figures and ``summary.json``.

    Parameters
    ----------
    name : {"experiment", "multi-robot", "kinematic"}
        ``experiment``: one robot, the default maze plus three unknown circles, the Sec. 3.6
        loop. ``multi-robot``: three robots with crossing routes avoiding each other by sensing
        (Figs. 3.9, 3.10). ``kinematic``: the default maze with the kinematic unicycle and
        controller (3.26) switched on geometric feasibility (end of Sec. 3.5.1).
    out_dir : pathlib.Path
        Created if needed; ``map.png``, ``speeds.png`` (and ``separation.png`` for several
        robots, ``experiment.gif`` with ``gif=True``) and ``summary.json`` go there.
    gif : bool, optional
        Also write an animation.

    Returns
    -------
    dict
        JSON-able summary (also in ``summary.json``), with ``files``.

    Raises
    ------
    InvalidParameterError
        Unknown scenario name.
    """
    import codegen
    import models
    from switchpot import plots_experiment as plots
    from switchpot.runner import save_figure, write_atomically

    out = Path(out_dir)
    known_names = ("experiment", "multi-robot", "kinematic")
    if name not in known_names:
        raise InvalidParameterError(
            f"unknown experiment scenario {name!r}; choose one of {', '.join(known_names)}."
        )
    model = codegen.compile(models.get("unicycle"))
    started = time.perf_counter()
    files: list[Path] = []
    if name == "kinematic":
        from switchpot.kinematic import KinematicNavigator, kinematic_problem

        scene, start, goal = kinematic_problem()
        navigator = KinematicNavigator(model, scene)
        result = navigator.run(start, goal)
        info: dict[str, Any] = {"scenario": name, **result.summary()}
        files += [
            save_figure(plots.plot_kinematic_map(scene, result), out / "map.png"),
            save_figure(plots.plot_kinematic_speeds(result), out / "speeds.png"),
        ]
    else:
        if name == "experiment":
            known, unknown, task = experiment_problem()
            tasks = [task]
        else:
            known, tasks = multi_robot_problem()
            unknown = None
        experiment = Experiment(model, known, unknown)
        result = experiment.run(tasks)
        info = {"scenario": name, **_summary(result)}
        files += [
            save_figure(plots.plot_experiment_map(result), out / "map.png"),
            save_figure(plots.plot_experiment_speeds(result), out / "speeds.png"),
        ]
        if len(tasks) > 1:
            files.append(save_figure(plots.plot_robot_separation(result), out / "separation.png"))
        if gif:
            files.append(plots.animate_experiment(result, out / "experiment.gif"))
    info["total_time_s"] = time.perf_counter() - started
    info["files"] = [str(f) for f in files] + [str(out / "summary.json")]
    write_atomically(out / "summary.json", json.dumps(info, indent=2).encode())
    return info
