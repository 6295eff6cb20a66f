"""Helicopter paths and flights (Sec. 5.4): a 3-D plan (Alg. 1.2.1) shrunk by half the vehicle
length with auxiliary bubbles, flown bubble to bubble by (5.25) at constant ``kt``
(``W_path = index kt + Ws``, (5.46)); the single-bubble flight of Fig. 5.4; the built-in path
problem of ``heli-path`` and the settings a scenario file gives the planner and the flight.

Apart from the simulation because it knows bubble chains and scenes; the loop it calls knows
only centres, radii and headings.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from switchpot.errors import InvalidParameterError, SwitchpotError, UnreachableGoalError, shown
from switchpot.fields import check_fields, field
from switchpot.geometry import Scene
from switchpot.planner import BubbleChain, densify_chain, plan_bubbles
from switchpot.vehicles.helicopter.control import HelicopterController
from switchpot.vehicles.helicopter.rotations import MAP_TO_NED, FloatArray, _rot_z, heading_of
from switchpot.vehicles.helicopter.simulation import HeliRun, _fly
from switchpot.vehicles.helicopter.trim import HoverTrim


@dataclasses.dataclass(frozen=True, eq=False)
class HeliPath:
    """A helicopter plan: the planner's chain, shrunk and densified (Sec. 5.4.1).

    Attributes
    ----------
    scene : Scene
        Obstacles, z-up map coordinates [m].
    raw : BubbleChain
        Alg. 1.2.1's chain (planned for ``robot_radius = half_length``).
    chain : BubbleChain
        After :func:`switchpot.planner.densify_chain` (radii reduced by ``half_length``,
        auxiliary bubbles so each centre lies ``enclose``-deep in the next).
    half_length : float
        Half the vehicle length [m]: the clearance the centre of mass keeps.
    centres_ned : ndarray, shape (N, 3)
        Bubble centres in NED, start first.
    radii : ndarray, shape (N,)
        Shrunk radii [m].
    headings : ndarray, shape (N,)
        ``phi_h`` per bubble (Sec. 5.4.2): direction of the next centre in the NED x-y plane;
        the goal bubble keeps the previous heading plus ``goal_yaw``.
    """

    scene: Scene
    raw: BubbleChain
    chain: BubbleChain
    half_length: float
    centres_ned: FloatArray
    radii: FloatArray
    headings: FloatArray

    def __len__(self) -> int:
        return len(self.radii)

    @property
    def start_ned(self) -> FloatArray:
        return self.centres_ned[0]

    @property
    def goal_ned(self) -> FloatArray:
        return self.centres_ned[-1]


def _headings(centres_ned: FloatArray, initial: float, goal_yaw: float) -> FloatArray:
    out = np.empty(len(centres_ned))
    prev = initial
    for i in range(len(centres_ned) - 1):
        d = centres_ned[i + 1] - centres_ned[i]
        # A next centre straight above or below says nothing about the heading: keep it.
        if math.hypot(d[0], d[1]) > 1e-6 * max(1.0, float(np.linalg.norm(d))):
            prev = math.atan2(d[1], d[0])
        out[i] = prev
    out[-1] = prev + goal_yaw
    return out


def plan_heli_path(
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    half_length: float = 1.0,
    delta_offset: float = 0.3,
    radius_cap: float | None = None,
    enclose: float = 0.5,
    goal_yaw: float = 0.0,
    initial_heading: float = 0.0,
    samples: int | None = None,
    seed: int | None = 0,
    Rb: float = 2.0,
) -> HeliPath:
    """Plan a 3-D path for the helicopter's centre of mass (Alg. 1.2.1 + Sec. 5.4.1).

    Parameters
    ----------
    scene : Scene
        3-D obstacles (spheres, triangles, bounds), z-up [m].
    start, goal : array_like, shape (3,)
        Map points [m].
    half_length : float, optional
        Half the vehicle length [m]; the plan is made for ``robot_radius = half_length`` and
        every radius is then reduced by it. The default 1.0 m covers the tail rotor hub at
        ``|lt| = 0.88 m`` plus a small rotor.
    delta_offset : float, optional
        Planner's minimum bubble factor; shrunk radii exceed ``delta_offset * half_length``.
    radius_cap : float, optional
        Cap on planned radii [m]; default ``half_length + Rb`` so no shrunk bubble exceeds
        ``Rb`` (Table 5.1's bubble radius).
    enclose : float, optional
        Depth of each centre in the next bubble (fraction of its radius), ``densify_chain``.
    goal_yaw : float, optional
        Extra heading of the goal bubble [rad] (Fig. 5.6 uses 10 deg).
    initial_heading : float, optional
        Heading used until the path gives one [rad].
    samples, seed : optional
        Planner sampling (see :func:`switchpot.planner.plan_bubbles`).
    Rb : float, optional
        See ``radius_cap``.

    Returns
    -------
    HeliPath

    Raises
    ------
    UnreachableGoalError
        The planner finds no chain (goal enclosed, inside an obstacle, passages too narrow) or
        the vehicle does not fit in the shrunk bubbles. Also a :class:`NoPathError`.
    """
    if scene.dim != 3:
        raise InvalidParameterError(f"the helicopter plans in 3-D; got a {scene.dim}-D scene.")
    half = float(half_length)
    cap = half + float(Rb) if radius_cap is None else float(radius_cap)
    try:
        raw = plan_bubbles(
            scene,
            start,
            goal,
            half,
            samples=samples,
            delta_offset=delta_offset,
            radius_cap=cap,
            seed=seed,
        )
        chain = densify_chain(raw, scene, shrink=half, enclose=enclose)
    except SwitchpotError as exc:
        if isinstance(exc, InvalidParameterError):
            raise
        raise UnreachableGoalError(
            f"no helicopter path from {np.round(np.asarray(start, float), 3).tolist()} to "
            f"{np.round(np.asarray(goal, float), 3).tolist()} for a vehicle of half length "
            f"{half} m: {exc}"
        ) from exc
    centres = chain.centres() @ MAP_TO_NED.T
    return HeliPath(
        scene=scene,
        raw=raw,
        chain=chain,
        half_length=half,
        centres_ned=centres,
        radii=chain.radii(),
        headings=_headings(centres, initial_heading, goal_yaw),
    )


def _initial_state(trim: HoverTrim, p: FloatArray, v: FloatArray, yaw: float) -> FloatArray:
    R = _rot_z(yaw) @ trim.R
    return np.concatenate([p, v, R.ravel(order="F"), np.zeros(3), [heading_of(R)]])


def fly_bubble(
    controller: HelicopterController,
    rho0: ArrayLike = (0.5, 0.3, -0.2),
    v0: ArrayLike = (0.05, -0.05, 0.04),
    *,
    yaw_target: float = math.radians(5.0),
    initial_yaw: float = 0.0,
    Rb: float | None = None,
    duration: float = 60.0,
    sampled: bool = False,
    goal_tolerance: float = 0.05,
    speed_tolerance: float = 0.01,
) -> HeliRun:
    """Stabilise at the centre of one bubble (Fig. 5.4).

    Parameters
    ----------
    controller : HelicopterController
    rho0 : array_like, shape (3,)
        Initial offset from the centre as a fraction of ``Rb`` (NED).
    v0 : array_like, shape (3,)
        Initial velocity [m/s] (Fig. 5.4: ``[0.05, -0.05, 0.04]``).
    yaw_target : float, optional
        ``phi_h`` [rad] (Fig. 5.4: 5 deg).
    initial_yaw : float, optional
        Initial heading [rad]; the attitude is the trim's rotated to it.
    Rb : float, optional
        Bubble radius [m]; default ``params.Rb`` (2 m). Centre at the NED origin.
    duration : float, optional
        Simulated time [s].
    sampled : bool, optional
        Sampled LLC/HLC (``dTl``, ``dTh``) instead of continuous.
    goal_tolerance, speed_tolerance : float, optional
        ``reached`` means within these of the centre and of rest at the end [m], [m/s].

    Returns
    -------
    HeliRun

    Raises
    ------
    HeliGainError
        ``kt`` above (5.42) for ``Rb``, or the start violates (5.25).
    """
    P = controller.params
    Rb = P.Rb if Rb is None else float(Rb)
    p0 = Rb * np.asarray(rho0, dtype=float)
    x0 = _initial_state(controller.trim, p0, np.asarray(v0, dtype=float), initial_yaw)
    return _fly(
        controller,
        x0,
        np.zeros((1, 3)),
        np.array([Rb]),
        np.array([float(yaw_target)]),
        sampled=sampled,
        t_max=duration,
        goal_tolerance=goal_tolerance,
        speed_tolerance=speed_tolerance,
        min_time=duration,  # fly the whole duration; "reached" is judged at its end
    )


def fly_path(
    controller: HelicopterController,
    path: HeliPath,
    *,
    sampled: bool = False,
    t_max: float = 900.0,
    goal_tolerance: float = 0.05,
    speed_tolerance: float = 0.01,
    v0: ArrayLike = (0.0, 0.0, 0.0),
    initial_yaw: float | None = None,
) -> HeliRun:
    """Fly a :class:`HeliPath` from its start bubble to its goal bubble (Sec. 5.4.2).

    Switches from bubble ``i`` to ``i + 1`` (towards the goal) at the first HLC instant where
    (5.25) holds in ``i + 1`` with the same ``kt``, i.e. ``Ws_{i+1} < kt``; so
    ``W_path = (N - 1 - i) kt + Ws_i`` drops at every switch.

    Parameters
    ----------
    controller : HelicopterController
    path : HeliPath
    sampled : bool, optional
        Sampled LLC/HLC instead of continuous.
    t_max : float, optional
        Give up after this simulated time [s] (``reached`` is then False).
    goal_tolerance, speed_tolerance : float, optional
        Arrival test in the goal bubble [m], [m/s].
    v0 : array_like, shape (3,), optional
        Initial velocity, NED [m/s].
    initial_yaw : float, optional
        Initial heading [rad]; default the first bubble's ``phi_h``.

    Returns
    -------
    HeliRun

    Raises
    ------
    HeliGainError
        ``kt`` above (5.42) for the smallest bubble, or the start violates (5.25).
    """
    yaw = float(path.headings[0]) if initial_yaw is None else float(initial_yaw)
    x0 = _initial_state(controller.trim, path.start_ned, np.asarray(v0, dtype=float), yaw)
    return _fly(
        controller,
        x0,
        path.centres_ned,
        path.radii,
        path.headings,
        sampled=sampled,
        t_max=t_max,
        goal_tolerance=goal_tolerance,
        speed_tolerance=speed_tolerance,
        min_time=0.0,
    )


def default_path_problem() -> tuple[Scene, FloatArray, FloatArray]:
    """The scene of ``heli-path``: 30 random spheres above a terrain mesh in a 14 m cube.

    :func:`switchpot.maps.random_spheres` with seed 4, 8 % sphere coverage, an 8 x 8 terrain of
    3 m relief, start and goal 2 m clear of everything. The plan for a half length of 1 m climbs
    about 5 m between spheres and comes back down (22 m, 106 bubbles after augmentation, the
    smallest of radius 0.26 m, so ``kt = 0.131`` sits within (5.42) down to 0.17 m).

    Returns
    -------
    (Scene, ndarray, ndarray)
        Scene (z up), start and goal (map coordinates) [m].
    """
    from switchpot.maps import random_spheres

    problem = random_spheres(
        30, size=14.0, seed=4, coverage=0.08, robot_radius=1.0, free_radius=2.0,
        terrain_cells=8, terrain_amplitude=3.0,
    )  # fmt: skip
    return problem.scene, problem.start, problem.goal


@dataclasses.dataclass(frozen=True)
class HeliPathSettings:
    """How :func:`run_heli_path` plans and flies a path (``heli-path``: ``goal_yaw = 10 deg``).

    The ``plan`` fields are the keyword arguments of :func:`plan_heli_path`, the ``flight`` fields
    those of :func:`fly_path` (see there for the details). Each field's unit, bound and meaning
    are declared with it.
    """

    half_length: float = field(1.0, gt=0, unit="m", doc="Half the vehicle length (plan).")
    delta_offset: float = field(0.3, ge=0, doc="Planner's minimum bubble factor (plan).")
    radius_cap: float | None = field(
        None,
        unit="m",
        doc="Cap on planned radii, > ``half_length``; ``None``: ``half_length + Rb`` (plan).",
    )
    enclose: float = field(0.5, gt=0, lt=1, doc="Depth of each centre in the next bubble (plan).")
    goal_yaw: float = field(0.0, unit="rad", doc="Extra heading of the goal bubble (plan).")
    initial_heading: float = field(
        0.0, unit="rad", doc="Heading used until the path gives one (plan)."
    )
    samples: int | None = field(
        None,
        integer=True,
        ge=4,
        doc="Planner samples per bubble; ``None``: its 3-D default (plan).",
    )
    seed: int = field(0, integer=True, ge=0, doc="Planner seed (plan).")
    t_max: float = field(900.0, gt=0, unit="s", doc="Give up after this simulated time (flight).")
    goal_tolerance: float = field(
        0.05, gt=0, unit="m", doc="Arrival test in the goal bubble: distance (flight)."
    )
    speed_tolerance: float = field(
        0.01, gt=0, unit="m/s", doc="Arrival test in the goal bubble: speed (flight)."
    )

    _PLAN = (
        "half_length", "delta_offset", "radius_cap", "enclose", "goal_yaw", "initial_heading",
        "samples", "seed",
    )  # fmt: skip

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # across fields
        if self.radius_cap is not None and not self.radius_cap > self.half_length:
            raise InvalidParameterError(
                f"HeliPathSettings.radius_cap = {shown(self.radius_cap)} must be > half_length [m]."
            )

    def plan(self) -> dict[str, Any]:
        """Keyword arguments of :func:`plan_heli_path`."""
        return {name: getattr(self, name) for name in self._PLAN}

    def flight(self) -> dict[str, Any]:
        """Keyword arguments of :func:`fly_path`."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in self._PLAN
        }
