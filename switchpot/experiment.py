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

Faults (:class:`Faults`, ``ExperimentSettings(faults=...)``; the default injects none, and the
loop is then exactly the one described above):

* localisation noise: the measured pose is the true one plus Gaussian noise (seeded; std in m
  and rad), fresh at every sample. The onboard model restarts from it, the decisions use it, and
  the sensor ring's hits are placed on the map from it (the rays themselves are cast from the
  true pose: the sensors are on the physical robot);
* a plant whose parameters differ from the controller's model: the physical robot becomes the
  *dynamic* unicycle (``compiled.parametric["dynamics"]`` with its own ``m``, ``Iz``...) behind a
  wheel-speed loop designed on the nominal model, ``tau = B (S^T M S) (nu_sp - nu) / T``; with
  nominal parameters and no torque limit this is exactly the first-order speed loop above;
* actuator saturation: that speed loop's torque is clipped at ``|tau|_2 <= torque_limit``, and/or
  the set-points at ``|v_sp| <= v_lim``, ``|thetadot_sp| <= w_lim``; the certificate reports how
  often and how far beyond the limit the command went, and what was applied;
* sampled/delayed control: each set-point reaches the plant ``setpoint_delay`` samples late;
* an obstacle (:class:`InjectedObstacle`) that appears in the true scene at a given time, inside
  the robot's next bubble but outside its current one; only the sensors can see it.

One safeguard serves every fault: a measured state outside the level set ``V < Kp`` of its
bubble (where containment and the torque bound are proven; without faults the containment margin
keeps every sample below ``1 - margin``) is not fed to the law, and the speeds of an onboard
integration that is not itself certified (``V`` rose, or it ended outside that set: RK4 from a
state near the boundary of the small final bubble) are not sent. The robot brakes for that
sample (zero set-points) and the next decision looks for a bubble the state is feasible in. The
certificate never hides a consequence: it counts these stops, includes their levels in
``max_lyapunov_level``, and :attr:`RobotCertificate.violations` names every bound that failed
and by how much.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import numbers
import time
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.bounds import (
    UNICYCLE_CONTROL_TABLE_3_1,
    UnicycleControlParameters,
    kinetic_energy_speed_limits,
)
from switchpot.codegen.compiled import CompiledModel
from switchpot.control import BubbleFrame
from switchpot.geometry import Scene
from switchpot.models.errors import InvalidParameterError, shown
from switchpot.planner import BubbleChain
from switchpot.potentials import wrap_angle
from switchpot.simulate import ClosedLoop, closed_loop
from switchpot.switching import NavigationError, NavigationSettings, Segment, UnicycleNavigator

__all__ = [
    "Experiment",
    "ExperimentResult",
    "ExperimentSettings",
    "Faults",
    "InjectedObstacle",
    "RobotCertificate",
    "RobotRun",
    "RobotTask",
    "Scan",
    "SensorRing",
    "cast_rays",
    "cast_rays_in_scene",
    "dynamic_speed_loop_plant",
    "experiment_problem",
    "multi_robot_problem",
    "sensed_obstacles",
    "speed_loop_plant",
]

FloatArray = NDArray[np.float64]

#: Relative rise of ``V`` within one onboard integration still counted as integration error
#: (:attr:`RobotCertificate.lyapunov_tolerance`).
_LYAPUNOV_TOLERANCE = 1e-6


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
        _whole(self.rays, "SensorRing.rays", 3, 10_000)
        if isinstance(self.range, bool) or not isinstance(self.range, numbers.Real):
            raise InvalidParameterError(f"SensorRing.range = {shown(self.range)} is not a number.")
        if not (math.isfinite(self.range) and self.range > 0):
            raise InvalidParameterError(f"SensorRing.range = {shown(self.range)} must be > 0 [m].")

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
        angles, origins, u = self._rays(pose, robot_radius)
        distances = cast_rays_in_scene(scene, origins, u, self.range)
        reach = np.where(np.isfinite(distances), distances, self.range)
        return Scan(angles, origins, distances, origins + reach[:, None] * u)

    def _rays(self, pose: ArrayLike, robot_radius: float) -> tuple[FloatArray, ...]:
        x, y, theta = (float(v) for v in np.asarray(pose, dtype=float)[:3])
        angles = np.asarray(wrap_angle(theta + 2 * np.pi * np.arange(self.rays) / self.rays))
        u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return angles, np.array([x, y]) + robot_radius * u, u

    def reading(self, pose: ArrayLike, robot_radius: float, distances: ArrayLike) -> Scan:
        """Place measured ranges on the map from a (possibly wrong) pose.

        The ranges come from the physical ring (:meth:`scan` at the true pose); a robot that
        believes it is at ``pose`` puts the hits where that pose says they are. With localisation
        noise this is how the sensed obstacles inherit the pose error.

        Parameters
        ----------
        pose : array_like
            ``[x, y, theta]`` the robot believes [m, m, rad] (extra entries ignored).
        robot_radius : float
            ``Ri`` [m].
        distances : array_like, shape (rays,)
            Ranges from the rim [m], ``inf`` for misses.

        Returns
        -------
        Scan
        """
        d = np.asarray(distances, dtype=float).reshape(-1)
        if d.shape != (self.rays,):
            raise InvalidParameterError(
                f"a reading of this ring needs {self.rays} ranges, got shape {d.shape}."
            )
        angles, origins, u = self._rays(pose, robot_radius)
        reach = np.where(np.isfinite(d), d, self.range)
        return Scan(angles, origins, d, origins + reach[:, None] * u)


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
        raise InvalidParameterError(
            f"speed-loop time constant {shown(time_constant)} must be >= 0 s."
        )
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


def dynamic_speed_loop_plant(
    model: CompiledModel,
    sample_period: float,
    steps: int,
    time_constant: float,
    *,
    parameters: Mapping[str, float] | None = None,
    torque_limit: float | None = None,
) -> ClosedLoop:
    """The physical robot as the *dynamic* unicycle behind a wheel-speed loop (for faults).

    The loop is designed on the controller's (nominal) model: ``tau = B(q) S^T M S(q) (nu_sp -
    nu) / T``, so on the nominal model ``nu`` follows the set-point with the one time constant
    ``T`` of :func:`speed_loop_plant` (the unicycle has no velocity-dependent bias terms). The
    plant itself is ``model.parametric["dynamics"]`` with its own parameters, so a heavier
    robot answers more slowly, and ``|tau|_2`` can be clipped at ``torque_limit`` (the direction
    is kept, the norm is cut to exactly the limit).

    Parameters
    ----------
    model : CompiledModel
        The controller's compiled unicycle (nominal parameters).
    sample_period : float
        [s].
    steps : int
        RK4 steps per period.
    time_constant : float
        ``T`` of the speed loop [s], > 0.
    parameters : mapping of str to float, optional
        Plant parameters that differ from the model's, e.g. ``{"m": 19.11, "Iz": 0.413}`` (SI);
        passed to :meth:`~switchpot.codegen.compiled.CompiledModel.parameter_vector`.
    torque_limit : float, optional
        Actuator limit on ``|tau|_2`` [N m]; ``None`` for none.

    Returns
    -------
    ClosedLoop
        ``(x[5], setpoint[2]) -> (X[5, steps], TAU[2, steps], MON[1, steps], x_end[5])``: ``TAU``
        the applied wheel torques [N m], ``MON`` the commanded ``|tau|_2`` before clipping [N m],
        both at the start of each RK4 step.

    Raises
    ------
    InvalidParameterError
        ``T <= 0``, a non-positive or non-finite limit, an unknown or non-finite parameter.
    """
    if not (math.isfinite(time_constant) and time_constant > 0):
        raise InvalidParameterError(
            f"the dynamic plant's speed loop needs a time constant > 0 s, got "
            f"{shown(time_constant)}."
        )
    if torque_limit is not None and not (math.isfinite(torque_limit) and torque_limit > 0):
        raise InvalidParameterError(
            f"torque_limit = {shown(torque_limit)} must be finite and > 0 N m."
        )
    values = model.parameter_vector(**dict(parameters or {}))
    x, setpoint, u = ca.SX.sym("x", 5), ca.SX.sym("setpoint", 2), ca.SX.sym("u", 2)
    q, nu = x[:3], x[3:5]
    command = ca.mtimes(model.B(q), ca.mtimes(model.STMS(q), setpoint - nu)) / time_constant
    size = ca.norm_2(command)
    applied = command
    if torque_limit is not None:
        # size > limit > 0 in the clipped branch, so the division is safe
        applied = command * ca.if_else(size > torque_limit, torque_limit / size, 1.0)
    law = ca.Function("speed_loop", [x, setpoint], [applied])
    dynamics = ca.Function("plant", [x, u], [model.parametric["dynamics"](x, u, ca.DM(values))])
    monitor = ca.Function("monitor", [x, u, setpoint], [size])
    return closed_loop(dynamics, law, sample_period / steps, steps, monitor, ("tau_command",))


# -- settings, tasks, results ---------------------------------------------------------------------
def _whole(value: Any, what: str, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int >= ``minimum``, or an :class:`InvalidParameterError` saying so (a
    float is accepted only when it is integral: ``int(2.5)`` would silently truncate, ``int(nan)``
    and ``int(inf)`` would raise ``ValueError`` / ``OverflowError``)."""
    ok = (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(value)
        and value == int(value)
    )
    if not ok or int(value) < minimum or (maximum is not None and int(value) > maximum):
        upto = f" and <= {maximum}" if maximum is not None else ""
        raise InvalidParameterError(
            f"{what} = {shown(value)} must be a whole number >= {minimum}{upto}."
        )
    return int(value)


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
        ``max V / Kp`` of the onboard model over all samples (< 1 keeps it in its bubble),
        including the measured states at which the guard braked (see ``guard_stops``).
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
        Ended within ``delta Ri`` of the goal, heading within ``settle_heading`` (never for a
        stalled robot).
    final_position_error, final_heading_error : float
        [m], [rad] (wrapped).
    switches : int
    time : float
        Time the robot finished, was stopped as stalled, or the run ended [s].
    robot_radius : float
        ``Ri`` [m], for the collision test.
    lyapunov_tolerance : float
        Tolerance of ``max_lyapunov_increase``.
    max_plant_torque_ratio : float
        ``max |tau|_2 / |tau|max`` applied by the plant's speed loop, at its RK4 steps (dynamic
        plant only, ``nan`` for the kinematic one, which has no torques). The speed loop is not
        the certified controller, so this is reported, not a bound: with a torque limit it is at
        most ``torque_limit / |tau|max``.
    max_plant_command_ratio : float
        The same for the command before the actuator clipped it (``nan`` without torques).
    torque_saturated_fraction : float
        Fraction of the plant's RK4 steps at which the commanded torque exceeded the limit and
        was clipped (0 without a limit).
    max_setpoint_ratio : float
        ``max(|v_sp| / v_lim, |thetadot_sp| / w_lim)`` of the commanded set-points, before any
        clipping (``nan`` without set-point limits); > 1 means the actuator clipped.
    clipped_setpoints : int
        Set-points the actuator clipped.
    max_localisation_error : float
        Largest distance between measured and true position [m] (0 without noise).
    max_heading_measurement_error : float
        Largest ``|measured - true|`` heading [rad].
    faults : tuple of str
        The active faults (:meth:`Faults.describe`).
    guard_stops : int
        Samples at which the robot braked (zero set-points) instead of following the law: the
        measured state lay outside the level set ``V < Kp`` of its bubble (where containment
        and the torque bound are proven), or the onboard integration from it was not itself
        certified (``V`` rose, or it ended outside that set); 0 without faults.
    stalled : bool
        The robot was stopped, while travelling, for making no progress: its centre moved less
        than ``Ri`` in ``ExperimentSettings.stall_time`` (a deadlock, or held by what it
        sensed); it was parked in its bubble, and the goal counts as not reached.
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
    lyapunov_tolerance: float = _LYAPUNOV_TOLERANCE
    max_plant_torque_ratio: float = math.nan
    max_plant_command_ratio: float = math.nan
    torque_saturated_fraction: float = 0.0
    max_setpoint_ratio: float = math.nan
    clipped_setpoints: int = 0
    max_localisation_error: float = 0.0
    max_heading_measurement_error: float = 0.0
    faults: tuple[str, ...] = ()
    guard_stops: int = 0
    stalled: bool = False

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
    def violations(self) -> dict[str, float]:
        """Every bound of :attr:`bounds_hold` that failed, with the size of the failure.

        Empty exactly when :attr:`bounds_hold` is true. A measurement that is ``nan`` (a run
        that diverged) counts as failed, with size ``nan``.

        Returns
        -------
        dict of str to float
            ``torque``, ``kinetic_energy``, ``plant_kinetic_energy``: ratio - 1 (relative
            excess); ``lyapunov_level``: ``max V / Kp - 1`` (containment no longer proven);
            ``lyapunov_increase``: increase minus its tolerance (relative to ``V``);
            ``containment``: ``max rho / R - 1``; ``clearance``: penetration into an obstacle
            [m]; ``robot_distance``: ``2 Ri`` minus the smallest centre distance [m].
        """
        out: dict[str, float] = {}

        def check(name: str, ok: bool, size: float) -> None:
            if not ok:
                out[name] = float(size)

        check("torque", self.max_torque_ratio <= 1.0, self.max_torque_ratio - 1.0)
        check("kinetic_energy", self.max_kinetic_ratio <= 1.0, self.max_kinetic_ratio - 1.0)
        check(
            "plant_kinetic_energy",
            self.max_plant_kinetic_ratio <= 1.0,
            self.max_plant_kinetic_ratio - 1.0,
        )
        check("lyapunov_level", self.max_lyapunov_level < 1.0, self.max_lyapunov_level - 1.0)
        check(
            "lyapunov_increase",
            self.max_lyapunov_increase <= self.lyapunov_tolerance,
            self.max_lyapunov_increase - self.lyapunov_tolerance,
        )
        # left_bubble is rho >= R on the plant, the same samples max_rho_ratio is taken over
        check("containment", not self.left_bubble, self.max_rho_ratio - 1.0)
        check("clearance", self.min_clearance > 0.0, -self.min_clearance)
        check(
            "robot_distance",
            self.min_robot_distance > 2 * self.robot_radius,
            2 * self.robot_radius - self.min_robot_distance,
        )
        return out

    @property
    def holds(self) -> bool:
        """Every bound held and the goal was reached (so never for a stalled robot)."""
        return self.bounds_hold and self.goal_reached and not self.stalled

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
        out["faults"] = list(self.faults)
        out.update(
            collision_free=self.collision_free,
            bounds_hold=self.bounds_hold,
            holds=self.holds,
            violations={k: (v if math.isfinite(v) else None) for k, v in self.violations.items()},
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
    applied_setpoints : numpy.ndarray or None, shape (K, 2)
        What the plant actually received for each period (after delay and clipping); ``None``
        when it is ``setpoints`` itself (no set-point fault).
    measured : numpy.ndarray or None, shape (K, 3)
        The measured pose at the start of each period [m, m, rad]; ``None`` without noise (it is
        then the true pose, ``x[::plant_steps, :3]``).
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
    applied_setpoints: FloatArray | None = None
    measured: FloatArray | None = None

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
    injected_obstacle : tuple or None
        ``(time [s], centre [m] shape (2,), radius [m])`` of the :class:`InjectedObstacle` once
        it appeared (it is then part of ``unknown``), ``None`` otherwise.
    """

    robots: list[RobotRun]
    known: Scene
    unknown: Scene | None
    parameters: UnicycleControlParameters
    settings: ExperimentSettings
    distances: FloatArray
    wall_time: float
    speed_limits: tuple[float, float]
    injected_obstacle: tuple[float, FloatArray, float] | None = None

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
class _World:
    """The true scene of one run (internal); it grows when an obstacle is injected."""

    scene: Scene  # everything physical now (known, unknown, injected)
    base: Scene  # the true scene at the start of the run
    unknown: Scene | None  # what the planner does not know, the injected obstacle included
    injected: tuple[float, FloatArray, float] | None = None
    injected_row: int = 0  # first plant sample (row of every robot's trajectory) it exists at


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
    # faults
    measured: list[FloatArray] = dataclasses.field(default_factory=list)
    applied: list[FloatArray] = dataclasses.field(default_factory=list)
    pending: collections.deque[FloatArray] = dataclasses.field(default_factory=collections.deque)
    setpoint_ratios: list[float] = dataclasses.field(default_factory=list)
    clipped: int = 0
    plant_torque: list[FloatArray] = dataclasses.field(default_factory=list)
    plant_command: list[FloatArray] = dataclasses.field(default_factory=list)
    localisation_error: float = 0.0
    heading_error: float = 0.0
    stop_levels: list[float] = dataclasses.field(default_factory=list)
    rejected: int = 0
    # stall detection: (time, measured centre) at every decision, the next check, the verdict
    track: collections.deque[tuple[float, FloatArray]] = dataclasses.field(
        default_factory=collections.deque
    )
    next_stall_check: float = 0.0
    stalled: bool = False


class Experiment:
    """The Sec. 3.6 loop for one or several robots among known and unknown obstacles.

    Parameters
    ----------
    model : CompiledModel
        The compiled unicycle (``switchpot.codegen.compile(models.get("unicycle"))``).
    known : Scene
        The map the planners know (2-D).
    unknown : Scene, optional
        Static obstacles the planners do not know; only the sensors see them.
    parameters : UnicycleControlParameters, optional
        Table 3.1 by default; the same for every robot.
    settings : ExperimentSettings, optional
        Its ``faults`` choose the plant (:func:`speed_loop_plant`, or
        :func:`dynamic_speed_loop_plant` for other plant parameters or a torque limit), the
        measurement noise, the actuator limits, the delay and an injected obstacle.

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
        s, f = self.settings, self.settings.faults
        if f.dynamic_plant:
            self.plant = dynamic_speed_loop_plant(
                model,
                s.sample_period,
                s.plant_steps,
                s.speed_time_constant,
                parameters=dict(f.plant_parameters),
                torque_limit=f.torque_limit,
            )
        else:
            self.plant = speed_loop_plant(s.sample_period, s.plant_steps, s.speed_time_constant)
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
        # the navigator's chi_m cache: prepare() already filled it, so the run computes none
        return self.navigator.check_dynamic_feasibility(
            x, bubble, kind, margin=self.settings.containment_margin
        )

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
        nav = self.navigator
        V, _, _ = nav.energies(kind, x, nav.controllers[kind].params(seg.Kp, seg.bubble))
        return float(V[0, 0]) / seg.Kp

    def _measure(self, robot: _Robot, rng: np.random.Generator | None) -> FloatArray:
        """The state the robot measures: the plant's, with noise on the pose if any."""
        measured = robot.x.copy()
        if rng is not None:
            f = self.settings.faults
            noise = rng.normal(0.0, [f.position_noise, f.position_noise, f.heading_noise])
            measured[:3] += noise
            robot.localisation_error = max(robot.localisation_error, float(np.hypot(*noise[:2])))
            robot.heading_error = max(robot.heading_error, abs(float(noise[2])))
            robot.measured.append(measured[:3].copy())
        return measured

    def _memory_scene(self, robot: _Robot, segments: FloatArray | None = None) -> Scene:
        """The known map plus the hits of the last ``memory`` seconds (and ``segments``)."""
        recent = [c for _, c in robot.recent if len(c)]
        if not recent:
            return self.known
        remembered = np.vstack(recent)
        return self.known.extended(
            ball_centres=remembered,
            ball_radii=np.full(len(remembered), self.settings.hit_radius),
            segments=segments,
        )

    def _sense(
        self, robot: _Robot, measured: FloatArray, others: list[_Robot], t: float, world: _World
    ) -> Scene:
        """Scan against the true scene and the other robots; the scene ``FindFreeBubble`` uses.

        The rays are cast from the true pose (the ring is on the physical robot); the hits are
        placed on the map from the measured pose, as the robot would place them."""
        s, Ri = self.settings, self.parameters.Ri
        visible = world.scene
        if others:
            visible = world.scene.extended(
                ball_centres=np.array([o.x[:2] for o in others]),
                ball_radii=np.full(len(others), Ri),
            )
        scan = s.sensor.reading(measured, Ri, s.sensor.scan(robot.x, Ri, visible).distances)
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
        return self._memory_scene(robot, segments)

    def _inject(self, robot: _Robot, measured: FloatArray, t: float, k: int, world: _World) -> None:
        """Put the :class:`InjectedObstacle` into the true scene, inside the robot's next bubble
        and outside its current one (see there for the placement)."""
        spec = self.settings.faults.obstacle
        assert spec is not None and robot.segment is not None
        bubble = robot.segment.bubble
        b = np.array([bubble.x, bubble.y])
        # the bubble decide() would propose from what the robot knows now: the target of the
        # current bubble, FindFreeBubble on the known map plus the remembered hits
        target = self.navigator.target(robot.plan, b)
        c = self.navigator.find_free_bubble(measured[:2], target, scene=self._memory_scene(robot))
        step = float(np.hypot(*(c - b))) if c is not None else 0.0
        if step > 1e-9:
            w, beyond = (c - b) / step, 0.5 * step
        else:
            w, beyond = np.array([math.cos(measured[2]), math.sin(measured[2])]), 0.01
        centre = b + (self.parameters.Ro + spec.radius + beyond) * w
        radius = np.array([spec.radius])
        world.scene = world.scene.extended(ball_centres=centre[None], ball_radii=radius)
        if world.unknown is None:
            world.unknown = Scene(2, ball_centres=centre[None], ball_radii=radius)
        else:
            world.unknown = world.unknown.extended(ball_centres=centre[None], ball_radii=radius)
        world.injected = (t, centre, float(spec.radius))
        world.injected_row = k * self.settings.plant_steps

    def _stalled(self, robot: _Robot, measured: FloatArray, t: float) -> bool:
        """Record the measured centre at this decision; whether it moved less than ``Ri`` over
        the last ``stall_time`` seconds (as ``UnicycleNavigator._stalled``; only samples of
        that window are kept, so a check is cheap)."""
        window = self.settings.stall_time
        robot.track.append((t, measured[:2].copy()))
        while robot.track and robot.track[0][0] < t - window - 1e-9:
            robot.track.popleft()
        # checked once per simulated second, as the navigator does: progress is slow by nature
        if robot.segment is None or robot.segment.mode != "run" or t < robot.next_stall_check:
            return False
        robot.next_stall_check = t + 1.0
        if t < window - 1e-9:
            return False
        recent = np.array([xy for _, xy in robot.track])
        return bool(np.linalg.norm(recent - recent[-1], axis=1).max() < self.parameters.Ri)

    def _reserved_discs(self, robots: Sequence[_Robot]) -> tuple[FloatArray, FloatArray]:
        """Centres [m], shape ``(n, 2)``, and radii ``R + Ri`` [m], shape ``(n,)``, of the
        robots' active bubbles (the room each body may use)."""
        segments = [r.segment for r in robots if r.segment is not None]
        centres = np.array([[g.bubble.x, g.bubble.y] for g in segments]).reshape(-1, 2)
        radii = np.array([g.bubble.R + self.parameters.Ri for g in segments])
        return centres, radii

    def _with_reservations(self, scene: Scene, others: list[_Robot]) -> Scene:
        """``scene`` plus the other robots' reserved discs, grown by the margin: a bubble of
        radius ``Ro`` is free of them exactly when it keeps ``reservation_margin`` off each."""
        centres, radii = self._reserved_discs(others)
        if not len(centres):
            return scene
        return scene.extended(
            ball_centres=centres, ball_radii=radii + self.settings.reservation_margin
        )

    def _check_reservations(self, robots: list[_Robot]) -> None:
        """With ``reserve_bubbles``: the first bubbles must already be apart, and so must the
        goal bubbles (else the later robot could never enter its own)."""
        s, p = self.settings, self.parameters
        centres, radii = self._reserved_discs(robots)
        goals = [r.goal[:2] for r in robots]
        for i in range(len(robots)):
            for j in range(i + 1, len(robots)):
                a, b = robots[i].task.name, robots[j].task.name
                gap = float(np.hypot(*(centres[i] - centres[j])) - radii[i] - radii[j])
                if gap < s.reservation_margin:
                    raise NavigationError(
                        f"robots {shown(a)} and {shown(b)} start with bubbles "
                        f"{gap:.3f} m apart, less than "
                        f"ExperimentSettings.reservation_margin = {s.reservation_margin} m: start "
                        f"them at least 2 Ro + margin = {2 * p.Ro + s.reservation_margin:.3f} m "
                        "apart, or lower the margin."
                    )
                gap = float(np.hypot(*(goals[i] - goals[j])) - 2 * p.Ro)
                if gap < s.reservation_margin:
                    raise NavigationError(
                        f"the goals of robots {shown(a)} and {shown(b)} are closer "
                        "than 2 Ro + margin = "
                        f"{2 * p.Ro + s.reservation_margin:.3f} m: with reserve_bubbles the one "
                        "that arrives second could never enter its goal bubble. Move the goals "
                        "apart or switch the reservation off."
                    )

    def _unsafe(self, seg: Segment, others: list[_Robot], scene: Scene) -> bool:
        """Whether a freshly switched-to bubble meets a true obstacle or another robot."""
        Ro, Ri = self.parameters.Ro, self.parameters.Ri
        centre = np.array([seg.bubble.x, seg.bubble.y])
        if scene.clearance(centre)[0] < Ro * (1 - 1e-12):
            return True
        return any(np.hypot(*(o.x[:2] - centre)) < Ro + Ri for o in others)

    def _onboard(self, robot: _Robot, measured: FloatArray, t: float) -> tuple[FloatArray, bool]:
        """Integrate the dynamic closed loop over one sample from the measured state; the
        speeds it ends with are the set-points. Also says whether that integration is itself
        certified: ``V`` non-increasing (within the tolerance) and the end inside the level set
        ``V < Kp``; RK4 can fail that from a state near the boundary of a small bubble."""
        seg = robot.segment
        assert seg is not None
        nav = self.navigator
        loop = nav.loop(seg.kind)
        params = nav.controllers[seg.kind].params(seg.Kp, seg.bubble)
        key = (seg.kind, seg.Kp, seg.bubble.x, seg.bubble.y, seg.bubble.angle)
        if key == robot.end_key:
            # V at the measured state vs V where the model ended, same bubble: the plant's lag
            robot.reset_rises.append(self._level(seg.kind, measured, seg) - robot.end_level)
        X, TAU, MON, x_end = loop(measured, params)
        robot.onboard_x.append(X.T)
        robot.tau.append(TAU.T)
        robot.mon.append(MON.T)
        robot.onboard_t.append(t + loop.dt * np.arange(loop.steps))
        robot.seg_index.append(np.full(loop.steps, len(robot.segments) - 1))
        robot.end_level, robot.end_key = self._level(seg.kind, x_end, seg), key
        V = MON[2]
        rise = float(np.max((V[1:] - V[:-1]) / np.maximum(np.abs(V[:-1]), 1e-300), initial=0.0))
        certified = bool(robot.end_level < 1.0 and rise <= _LYAPUNOV_TOLERANCE)
        return x_end[3:5].copy(), certified

    def _actuate(self, robot: _Robot, setpoint: FloatArray) -> FloatArray:
        """What reaches the plant: the set-point clipped at the actuator's limits, and late."""
        f = self.settings.faults
        command = setpoint
        if f.setpoint_limits is not None:
            limits = np.asarray(f.setpoint_limits)
            ratio = float(np.max(np.abs(setpoint) / limits))
            robot.setpoint_ratios.append(ratio)
            if ratio > 1.0:
                robot.clipped += 1
                command = np.clip(setpoint, -limits, limits)
        if f.setpoint_delay:
            robot.pending.append(command)
            late = len(robot.pending) > f.setpoint_delay
            command = robot.pending.popleft() if late else np.zeros(2)
        return command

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
            whose first bubble meets an unknown obstacle or another robot, plans that do not
            match the tasks.
        InvalidParameterError
            An injected obstacle for a robot that is not in ``tasks``.
        """
        s, p, f = self.settings, self.parameters, self.settings.faults
        tasks = list(tasks)
        if not tasks:
            raise NavigationError("give at least one RobotTask.")
        if not all(isinstance(task, RobotTask) for task in tasks):
            raise NavigationError("tasks must be RobotTask instances.")
        if f.obstacle is not None and f.obstacle.robot >= len(tasks):
            raise InvalidParameterError(
                f"Faults.obstacle.robot = {f.obstacle.robot} but there are {len(tasks)} robots."
            )
        plans = list(plans) if plans is not None else [self.plan(task) for task in tasks]
        if len(plans) != len(tasks):
            raise NavigationError(f"{len(plans)} plans for {len(tasks)} tasks: give one per task.")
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
                    f"robot {shown(r.task.name)} starts {clearance:.3f} m from an obstacle and "
                    f"{gap:.3f} m from another robot; its first bubble (radius Ro = {p.Ro:.3f} m) "
                    f"needs clearance >= Ro and >= Ro + Ri from the others."
                )
        self.prepare()
        world = _World(self.scene, self.scene, self.unknown)
        rng = np.random.default_rng(f.seed) if f.noisy else None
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
                measured = self._measure(r, rng)
                if k == 0:
                    r.segment = nav.first_segment(measured, r.plan, feasibility=feasibility)
                    r.segments.append(r.segment)
                    r.track.append((t, measured[:2].copy()))  # where progress is counted from
                    if s.reserve_bubbles and i == len(robots) - 1:
                        self._check_reservations(robots)
                elif k % per_decision == 0:
                    if self._stalled(r, measured, t):
                        # no progress for stall_time (a deadlock of reserved bubbles, or held
                        # by what it senses): park it in the bubble it has, which it keeps, so
                        # it is still an obstacle (and a reservation) the others plan around
                        r.done, r.stalled, r.finished_at = True, True, t
                        setpoints.append(np.zeros(2))
                        continue
                    if (
                        f.obstacle is not None
                        and world.injected is None
                        and i == f.obstacle.robot
                        and t >= f.obstacle.time - 1e-9
                        and r.segment is not None
                        and r.segment.mode == "run"
                    ):
                        self._inject(r, measured, t, k, world)
                    sensed = self._sense(r, measured, others, t, world)
                    if s.reserve_bubbles:
                        sensed = self._with_reservations(sensed, others)
                    following = nav.decide(
                        r.segment,
                        measured,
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
                    if following.switched and self._unsafe(following, others, world.scene):
                        r.unsafe += 1
                level = self._level(r.segment.kind, measured, r.segment)
                if not level < 1.0:
                    # Outside the level set V < Kp of its bubble (possible only under faults:
                    # noise, delay, a slow plant) neither containment nor the torque bound is
                    # proven, and outside the bubble the law is not even defined: brake, and let
                    # the next decision find a bubble the measured state is feasible in.
                    r.stop_levels.append(level)
                    r.end_key = None
                    setpoints.append(np.zeros(2))
                    continue
                setpoint, certified = self._onboard(r, measured, t)
                if not certified:
                    # the model's own trajectory broke its bounds (recorded, so the certificate
                    # reports it): its speeds are not sent
                    r.rejected += 1
                    r.end_key = None
                    setpoint = np.zeros(2)
                setpoints.append(setpoint)
            for r, sp in zip(robots, setpoints, strict=True):
                r.setpoints.append(sp)
                applied = self._actuate(r, sp)
                r.applied.append(applied)
                x0 = r.x.copy()
                if exact:
                    x0[3:5] = applied
                X, U, MON, x_end = self.plant(x0, applied)
                if f.dynamic_plant:
                    r.plant_torque.append(np.linalg.norm(U, axis=0))
                    r.plant_command.append(MON[0].copy())
                r.plant_x.append(X.T)
                # a parked robot that still receives a (late) non-zero set-point keeps its bubble;
                # a stalled one keeps it for good (it stopped short of its goal, and containment
                # is still measured while it brakes)
                parked = r.done and not r.stalled and not np.any(applied)
                r.plant_seg.append(-1 if parked else len(r.segments) - 1)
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
        runs = [self._result(i, r, robots, D, t_end, world) for i, r in enumerate(robots)]
        limits = kinetic_energy_speed_limits(p.U_KE_max, self._STMS)
        return ExperimentResult(
            runs,
            self.known,
            world.unknown,
            p,
            s,
            D,
            wall,
            (float(limits[0]), float(limits[1])),
            world.injected,
        )

    @staticmethod
    def _final_distances(robots: list[_Robot]) -> FloatArray:
        c = np.stack([r.x[:2] for r in robots])
        return np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)[None]

    def _result(
        self, i: int, r: _Robot, robots: list[_Robot], D: FloatArray, t_end: float, world: _World
    ) -> RobotRun:
        s, p, f = self.settings, self.parameters, self.settings.faults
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
        clearance = float((world.base.clearance(X[:, :2]) - p.Ri).min())
        if self.unknown is not None and self.unknown.n_obstacles:
            unknown_clearance = float((self.unknown.clearance(X[:, :2]) - p.Ri).min())
        else:
            unknown_clearance = math.inf
        if world.injected is not None:
            # the injected obstacle exists only from the sample it appeared at
            _, c_inj, r_inj = world.injected
            after = X[world.injected_row :, :2]
            if len(after):
                gap = float((np.linalg.norm(after - c_inj, axis=1) - r_inj - p.Ri).min())
                clearance = min(clearance, gap)
                unknown_clearance = min(unknown_clearance, gap)
        others = [j for j in range(len(robots)) if j != i]
        robot_distance = float(D[:, i, others].min()) if others else math.inf
        position_error = float(np.hypot(*(X[-1, :2] - r.goal[:2])))
        heading_error = abs(float(wrap_angle(X[-1, 2] - r.goal[2])))
        torque_stats: dict[str, Any] = {}
        if r.plant_torque:
            applied = np.concatenate(r.plant_torque)
            command = np.concatenate(r.plant_command)
            limit = f.torque_limit
            torque_stats = dict(
                max_plant_torque_ratio=float(applied.max() / p.tau_max),
                max_plant_command_ratio=float(command.max() / p.tau_max),
                torque_saturated_fraction=float((command > limit).mean()) if limit else 0.0,
            )
        certificate = RobotCertificate(
            max_torque_ratio=float(MON[:, 0].max() / p.tau_max),
            max_kinetic_ratio=float(MON[:, 1].max() / p.U_KE_max),
            max_plant_kinetic_ratio=float(self._kinetic(X[:, 3:5]).max() / p.U_KE_max),
            max_lyapunov_level=float(np.concatenate([V / Kp, r.stop_levels]).max()),
            max_lyapunov_increase=max(max_rise, 0.0),
            max_reset_increase=max([0.0, *r.reset_rises]),
            max_rho_ratio=float(rho_ratio.max()),
            left_bubble=bool((rho_ratio >= 1.0).any()),
            min_clearance=clearance,
            min_unknown_clearance=unknown_clearance,
            min_robot_distance=robot_distance,
            unsafe_bubbles=r.unsafe,
            goal_reached=bool(
                r.done
                and not r.stalled
                and position_error <= p.delta * p.Ri
                and heading_error <= s.settle_heading
            ),
            final_position_error=position_error,
            final_heading_error=heading_error,
            switches=int(sum(sg.switched for sg in r.segments)) - 1,
            time=float(r.finished_at if r.done else t_end),
            robot_radius=p.Ri,
            max_setpoint_ratio=max(r.setpoint_ratios) if r.setpoint_ratios else math.nan,
            clipped_setpoints=r.clipped,
            max_localisation_error=r.localisation_error,
            max_heading_measurement_error=r.heading_error,
            faults=f.describe(),
            guard_stops=len(r.stop_levels) + r.rejected,
            stalled=r.stalled,
            **torque_stats,
        )
        late_or_clipped = f.setpoint_limits is not None or f.setpoint_delay > 0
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
            applied_setpoints=np.array(r.applied) if late_or_clipped else None,
            measured=np.array(r.measured) if r.measured else None,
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
