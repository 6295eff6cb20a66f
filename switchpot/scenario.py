"""Scenario files (TOML) for every scenario kind, and the built-in default maze.

A scenario file says what to run; ``switchpot run FILE.toml`` runs it
(:func:`switchpot.runner.run_scenario`) and writes its figures and ``summary.json``. Its
top-level ``kind`` (default ``"navigation"``) chooses the format. Lengths are in m, angles in
rad, times in s; every number must be finite. Every key is checked: a wrong one raises
:class:`ScenarioError` naming the file, the dotted key (``faults.obstacle.radius``,
``robots[1].start``) and what was expected; an unknown key is reported with the known ones; a
value a dataclass refuses (its own ``__post_init__``) is reported with the file and the table.

Tables that hold the fields of a dataclass take any subset of its fields (the others keep their
defaults), with the field's type: a number, a whole number, ``true``/``false``, one of the
listed strings, a list of numbers for a tuple, a table for a nested dataclass or a mapping
(:mod:`switchpot.scenario_fields` reads them from the fields' annotations, so a field added to
one of these classes is accepted at once; a test asks for its name in the lists below).

Shared tables
-------------
``[map]`` (2-D kinds)
    ``circles = [[x, y, r], ...]``, ``segments = [[x1, y1, x2, y2], ...]`` (walls),
    ``bounds = [[xmin, ymin], [xmax, ymax]]`` (walls of the workspace); at least one of them.

``kind = "navigation"`` (:class:`Scenario`; the unicycle of Ch. 3, the default kind)
-------------------------------------------------------------------------------------------
::

    name = "corridor"                # optional; default the file's stem (also the out folder)
    start = [0.8, 0.8, 0.0]          # x [m], y [m], theta [rad]
    goal = [5.2, 3.2, 1.5708]

    [map]
    bounds = [[0.0, 0.0], [6.0, 4.0]]
    circles = [[3.0, 2.0, 0.3]]
    segments = [[2.0, 0.0, 2.0, 2.8]]

    [vehicle]        # models.unicycle.UnicycleParameters: m, Iz, rw, bw, Ri
    [control]        # switchpot.bounds.UnicycleControlParameters: gamma, lam, tau_max,
                     # U_KE_max, sigma_s, sigma_o, delta, alpha_hat_A = [a0, a1, k],
                     # alpha_hat_m_A, alpha_hat_B, alpha_hat_m_B, Ri (default vehicle.Ri)
    [simulation]     # switchpot.switching.NavigationSettings: dt, decision_period, t_max,
                     # kp_fraction, directions, radial_steps, settle_speed, settle_heading,
                     # stall_time, plan_for = "bubble" | "robot", bubble_axis = "step" | "target",
                     # bubble_size = "fixed" | "adaptive", bubble_min_fraction, bubble_levels,
                     # bubble_preference, goal_bubble = "fixed" | "shrink"

``kind = "kinematic"`` (:class:`KinematicScenario`; the kinematic unicycle, end of Sec. 3.5.1)
---------------------------------------------------------------------------------------------
::

    kind = "kinematic"
    start = [0.8, 0.8, 0.0]          # x [m], y [m], theta [rad]
    goal = [5.2, 3.2, 1.5708]
    [map]            # as above
    [kinematic]      # switchpot.vehicles.unicycle.kinematic.KinematicSettings: v_max, w_max,
                     # eps_max
    [vehicle]        # as for navigation
    [control]        # as for navigation
    [simulation]     # as for navigation, but the bubbles are fixed (no bubble_size here)

``kind = "experiment"`` (:class:`ExperimentScenario`; the Sec. 3.6 loop, one or more robots)
---------------------------------------------------------------------------------------------
::

    kind = "experiment"
    [map]            # the map the planners know (as above)
    [unknown]        # optional: circles, segments only the range sensors see (no bounds)
    [[robots]]       # one table per robot, at least one
    name = "robot 1" # optional; default "robot <i + 1>", unique
    start = [0.6, 0.6, 0.785]
    goal = [3.4, 3.4, 0.785]
    [experiment]     # switchpot.vehicles.unicycle.experiment.ExperimentSettings:
                     # sample_period, decision_period, dt, plant_steps, speed_time_constant,
                     # t_max, hit_radius, explained_tolerance, join_distance, memory,
                     # kp_fraction, directions, radial_steps, settle_speed, settle_heading,
                     # bubble_axis, containment_margin, reserve_bubbles, reservation_margin,
                     # stall_time
    [sensor]         # switchpot.vehicles.unicycle.experiment.SensorRing: rays, range
    [faults]         # switchpot.vehicles.unicycle.experiment.Faults: position_noise,
                     # heading_noise, seed, torque_limit, setpoint_limits = [v_lim, w_lim],
                     # setpoint_delay
    [faults.plant_parameters]   # the physical robot's m, Iz, rw, bw, Ri where they differ
    [faults.obstacle]           # switchpot.vehicles.unicycle.experiment.InjectedObstacle:
                                # time (required), radius, robot (an index into [[robots]])
    [vehicle]        # as for navigation (the controller's model)
    [control]        # as for navigation

``kind = "wheeled_pendulum"`` (:class:`PendulumScenario`; Ch. 4, crossing a map along bubbles)
-----------------------------------------------------------------------------------------------
::

    kind = "wheeled_pendulum"
    start = [0.6, 0.6]               # x [m], y [m]; the robot starts at rest
    goal = [5.4, 0.6]
    [map]            # as above
    [pendulum]       # switchpot.vehicles.wheeled_pendulum_scenarios.CrossingSettings:
                     # alpha_m, robot_radius, heading0, duration, dt, decision_period,
                     # containment, lookahead, radius_cap, spacing, tangent_window,
                     # goal_tolerance, centre_path, plan_samples, plan_seed
    [gains]          # switchpot.vehicles.wheeled_pendulum.PositionGains (default
                     # BUBBLE_GAINS): sigma, zeta_v, zeta_w, kw_floor, yaw_weight,
                     # heading_stiffness, alpha_margin, k_sigma_max, k_sigma_safety,
                     # tracking_rate, eps, terminal_radius, k_hold, c_hold, rotate_radius,
                     # rotate_speed, turn_error_max, heading_tolerance
    [gains.lower]    # LowerLevelGains: kq, kqv, ka, kav
    [vehicle]        # models.wheeled_pendulum.WheeledPendulumParameters of the controller's
                     # model: Mb, Mw, R, cz, b, Ixx, Iyy, Izz, Iwa, Iwd, g
    [plant]          # the same fields for the physical pendulum, where they differ

``kind = "nmpc"`` (:class:`NmpcScenario`; Ch. 6, one sinc-collocation plan of the wheeled pendulum)
------------------------------------------------------------------------------------------------
::

    kind = "nmpc"
    goal = [0.5, 1.3]                # x, y [m] from rest at the origin, heading 0 (Table 6.1)
    [plan]           # nmpc.problems.IWPPlanParameters (default Table 6.1, no goal here): N,
                     # T, alpha_max, tau_max, thetadot_max, tau_norm, kp, kv, terminal_weight,
                     # terminal_smoothing, effort_weight, yaw_rate_weight, rest_inputs_at_end,
                     # terminal = "equality" | "weighted", formulation = "condensed" |
                     # "lifted", max_iter, check_points, bound_margin
    [job]            # nmpc.jobs.PlanJobSettings: early_iterations, perturbation

``kind = "helicopter"`` (:class:`HelicopterScenario`; Ch. 5, a 3-D path, z up)
------------------------------------------------------------------------------
::

    kind = "helicopter"
    start = [2.0, 2.0, 3.0]          # x, y, z [m] (map coordinates, z up)
    goal = [10.0, 8.0, 3.0]
    sampled = false                  # true: LLC every dTl, HLC every dTh, inputs held
    [map]
    bounds = [[0.0, 0.0, 0.0], [12.0, 10.0, 6.0]]
    spheres = [[6.0, 5.0, 3.0, 1.2]]             # x, y, z, r
    segments = [[4.0, 0.0, 0.0, 4.0, 0.0, 6.0]]  # x1, y1, z1, x2, y2, z2
    triangles = [[0, 0, 0, 12, 0, 0, 0, 10, 0]]  # the three vertices, 9 numbers
    [map.terrain]    # optional height field (switchpot.maps.terrain_mesh) over
                     # [0, size]^2: cells, size, amplitude, seed, base, bumps
    [helicopter]     # switchpot.vehicles.helicopter_control.HeliPathSettings: half_length,
                     # delta_offset, radius_cap, enclose, goal_yaw, initial_heading,
                     # samples, seed, t_max, goal_tolerance, speed_tolerance
    [control]        # HeliControlParameters (Table 5.1): kr, k_w, delta_sq, lambda_f, eps_f,
                     # Rb, kv, kt, beta_h, lambda_u, lambda_s, eps_s, dTl, dTh, k_phi, dt,
                     # hlc_iterations, llc_iterations, llc_thrust_weight, llc_damping
    [vehicle]        # models.helicopter.HelicopterParameters: m, g, Ixx, Iyy, Izz, lm1..lm3,
                     # lt1..lt3, CQm, CQt, DQm, DQt

Examples of every kind are in ``scenarios/`` (installed as ``switchpot.scenarios``: ``switchpot run
two_rooms``, ``switchpot examples``). :func:`load_scenario_file` reads any kind;
:func:`load_scenario` (what the sweep uses) only navigation scenarios.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from switchpot import scenario_fields as check
from switchpot.bounds import UNICYCLE_CONTROL_TABLE_3_1, UnicycleControlParameters
from switchpot.geometry import Scene
from switchpot.maps import default_maze
from switchpot.models.errors import SwitchpotError, shown
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1, UnicycleParameters
from switchpot.scenario_fields import ScenarioError
from switchpot.switching import NavigationSettings

if TYPE_CHECKING:
    from switchpot.models.helicopter import HelicopterParameters
    from switchpot.models.wheeled_pendulum import WheeledPendulumParameters
    from switchpot.nmpc.jobs import PlanJobSettings
    from switchpot.nmpc.problems import IWPPlanParameters
    from switchpot.vehicles.helicopter_control import HeliControlParameters, HeliPathSettings
    from switchpot.vehicles.unicycle.experiment import ExperimentSettings, RobotTask
    from switchpot.vehicles.unicycle.kinematic import KinematicSettings
    from switchpot.vehicles.wheeled_pendulum import PositionGains
    from switchpot.vehicles.wheeled_pendulum_scenarios import CrossingSettings

__all__ = [
    "BUILTIN",
    "KINDS",
    "ExperimentScenario",
    "HelicopterScenario",
    "KinematicScenario",
    "NmpcScenario",
    "PendulumScenario",
    "Scenario",
    "ScenarioError",
    "default_scenario",
    "load_scenario",
    "load_scenario_file",
    "resolve_any_scenario",
    "resolve_scenario",
    "scenario_kind",
]

#: The values of a scenario file's ``kind``.
KINDS = ("navigation", "kinematic", "experiment", "wheeled_pendulum", "helicopter", "nmpc")


# -- the scenarios ---------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Scenario:
    """A unicycle navigation problem (``kind = "navigation"``).

    Attributes
    ----------
    name : str
    scene : Scene
    start, goal : numpy.ndarray
        ``[x, y, theta]`` [m, m, rad], shape ``(3,)``.
    vehicle : UnicycleParameters
    control : UnicycleControlParameters
    settings : NavigationSettings
    source : str
        File path or ``"built-in"``.
    """

    name: str
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    vehicle: UnicycleParameters = UNICYCLE_TABLE_3_1
    control: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1
    settings: NavigationSettings = NavigationSettings()
    source: str = "built-in"
    kind: ClassVar[str] = "navigation"


@dataclasses.dataclass(frozen=True)
class KinematicScenario:
    """The kinematic unicycle switched on geometric feasibility (``kind = "kinematic"``).

    Attributes
    ----------
    name : str
    scene : Scene
    start, goal : numpy.ndarray
        ``[x, y, theta]`` [m, m, rad], shape ``(3,)``.
    vehicle : UnicycleParameters
    control : UnicycleControlParameters
    settings : NavigationSettings
        With fixed bubbles.
    limits : KinematicSettings
        The speed limits (3.29).
    source : str
    """

    name: str
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    vehicle: UnicycleParameters
    control: UnicycleControlParameters
    settings: NavigationSettings
    limits: KinematicSettings
    source: str = "built-in"
    kind: ClassVar[str] = "kinematic"


@dataclasses.dataclass(frozen=True)
class ExperimentScenario:
    """The Sec. 3.6 loop for one or several robots (``kind = "experiment"``).

    Attributes
    ----------
    name : str
    known : Scene
        The map the planners know.
    unknown : Scene or None
        Obstacles only the sensors see.
    tasks : tuple of RobotTask
    vehicle : UnicycleParameters
        The controller's model.
    control : UnicycleControlParameters
    settings : ExperimentSettings
        With its ``sensor`` and ``faults``.
    source : str
    """

    name: str
    known: Scene
    unknown: Scene | None
    tasks: tuple[RobotTask, ...]
    vehicle: UnicycleParameters
    control: UnicycleControlParameters
    settings: ExperimentSettings
    source: str = "built-in"
    kind: ClassVar[str] = "experiment"


@dataclasses.dataclass(frozen=True)
class PendulumScenario:
    """The wheeled pendulum crossing a 2-D map along bubbles (``kind = "wheeled_pendulum"``).

    Attributes
    ----------
    name : str
    scene : Scene
    start, goal : numpy.ndarray
        ``[x, y]`` [m], shape ``(2,)``.
    settings : CrossingSettings
    gains : PositionGains
    vehicle : WheeledPendulumParameters
        The controller's model.
    plant : tuple of (str, float)
        The physical pendulum's parameters that differ from ``vehicle`` (model mismatch).
    source : str
    """

    name: str
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    settings: CrossingSettings
    gains: PositionGains
    vehicle: WheeledPendulumParameters
    plant: tuple[tuple[str, float], ...] = ()
    source: str = "built-in"
    kind: ClassVar[str] = "wheeled_pendulum"


@dataclasses.dataclass(frozen=True)
class HelicopterScenario:
    """The helicopter flying a 3-D path (``kind = "helicopter"``).

    Attributes
    ----------
    name : str
    scene : Scene
        3-D, z up.
    start, goal : numpy.ndarray
        ``[x, y, z]`` map coordinates [m], shape ``(3,)``.
    sampled : bool
        Sampled LLC/HLC instead of continuous.
    settings : HeliPathSettings
    control : HeliControlParameters
    vehicle : HelicopterParameters
    source : str
    """

    name: str
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    sampled: bool
    settings: HeliPathSettings
    control: HeliControlParameters
    vehicle: HelicopterParameters
    source: str = "built-in"
    kind: ClassVar[str] = "helicopter"


@dataclasses.dataclass(frozen=True)
class NmpcScenario:
    """One sinc-collocation plan of the wheeled pendulum, tracked (``kind = "nmpc"``).

    Attributes
    ----------
    name : str
    plan : IWPPlanParameters
        With the file's ``goal`` [m].
    job : PlanJobSettings
    source : str
    """

    name: str
    plan: IWPPlanParameters
    job: PlanJobSettings
    source: str = "built-in"
    kind: ClassVar[str] = "nmpc"


#: Any scenario :func:`load_scenario_file` returns.
AnyScenario = (
    Scenario
    | KinematicScenario
    | ExperimentScenario
    | PendulumScenario
    | HelicopterScenario
    | NmpcScenario
)


def default_scenario() -> Scenario:
    """The built-in maze (like Fig. 3.6) with Table 3.1; the goal heading is +y."""
    problem = default_maze()
    return Scenario(
        name="maze",
        scene=problem.scene,
        start=np.array([*problem.start, 0.0]),
        goal=np.array([*problem.goal, math.pi / 2]),
    )


BUILTIN = {"maze": default_scenario}


# -- maps ------------------------------------------------------------------------------------------
def _bounds(source: str, key: str, value: Any, dim: int) -> tuple[np.ndarray, np.ndarray]:
    b = check.rows(source, key, value, dim)
    if b.shape != (2, dim) or not (b[0] < b[1]).all():
        lo, hi = (", ".join(f"{axis}{end}" for axis in "xyz"[:dim]) for end in ("min", "max"))
        raise check.fail(source, key, f"must be [[{lo}], [{hi}]] with min < max.")
    return b[0], b[1]


def _map_2d(source: str, key: str, raw: Any, *, bounds: bool = True) -> Scene | None:
    """A 2-D scene from ``[map]`` (or ``[unknown]``: no bounds, may be empty -> ``None``)."""
    allowed = {"circles", "segments"} | ({"bounds"} if bounds else set())
    if not isinstance(raw, dict):
        raise check.fail(source, key, f"must be a table with {' / '.join(sorted(allowed))}.")
    for k in raw:
        if k not in allowed:
            raise check.fail(
                source, f"{key}.{k}", f"is unknown; known keys: {', '.join(sorted(allowed))}."
            )
    circles = check.rows(source, f"{key}.circles", raw.get("circles", []), 3)
    segments = check.rows(source, f"{key}.segments", raw.get("segments", []), 4)
    box = _bounds(source, f"{key}.bounds", raw["bounds"], 2) if "bounds" in raw else None
    for i, (_, _, r) in enumerate(circles):
        if r <= 0:
            raise check.fail(source, f"{key}.circles[{i}]", f"radius must be > 0, got {shown(r)}.")
    for i, (x1, y1, x2, y2) in enumerate(segments):
        if x1 == x2 and y1 == y2:
            # a wall of zero length is almost surely a typo (a post is a small circle)
            raise check.fail(
                source, f"{key}.segments[{i}]", "has zero length; give two distinct end points."
            )
    if not len(circles) and not len(segments) and box is None:
        if not bounds:
            return None
        raise check.fail(source, key, "has no obstacles and no bounds; give at least one.")
    try:
        return Scene(
            2,
            ball_centres=circles[:, :2] if len(circles) else None,
            ball_radii=circles[:, 2] if len(circles) else None,
            segments=segments.reshape(-1, 2, 2) if len(segments) else None,
            bounds=box,
        )
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{key}] {exc}") from exc


#: ``[map.terrain]`` keys: (default, is whole, check, what the check says).
_TERRAIN = {
    "cells": (8, True, lambda v: 1 <= v <= 64, "in [1, 64]"),
    "size": (10.0, False, lambda v: v > 0, "> 0 [m]"),
    "amplitude": (1.0, False, lambda v: v >= 0, ">= 0 [m]"),
    "seed": (0, True, lambda v: v >= 0, ">= 0"),
    "base": (0.0, False, lambda v: True, "finite [m]"),
    "bumps": (5, True, lambda v: 1 <= v <= 100, "in [1, 100]"),
}


def _terrain(source: str, key: str, raw: Any) -> np.ndarray:
    from switchpot.maps import terrain_mesh

    if not isinstance(raw, dict):
        raise check.fail(source, key, f"must be a table with {', '.join(_TERRAIN)}.")
    values = {}
    for k, v in raw.items():
        if k not in _TERRAIN:
            raise check.fail(source, f"{key}.{k}", f"is unknown; known keys: {sorted(_TERRAIN)}.")
        _, integral, ok, what = _TERRAIN[k]
        read = check.whole if integral else check.number
        values[k] = read(source, f"{key}.{k}", v)
        if not ok(values[k]):
            raise check.fail(source, f"{key}.{k}", f"must be {what}, got {shown(v)}.")
    p = {k: values.get(k, default) for k, (default, *_) in _TERRAIN.items()}
    try:
        return terrain_mesh(
            p["cells"], p["size"], p["amplitude"], p["seed"], base=p["base"], bumps=p["bumps"]
        )
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{key}] {exc}") from exc


def _map_3d(source: str, key: str, raw: Any) -> Scene:
    """A 3-D scene (z up) from the helicopter's ``[map]``."""
    allowed = {"spheres", "segments", "triangles", "bounds", "terrain"}
    if not isinstance(raw, dict):
        raise check.fail(source, key, f"must be a table with {' / '.join(sorted(allowed))}.")
    for k in raw:
        if k not in allowed:
            raise check.fail(
                source, f"{key}.{k}", f"is unknown; known keys: {', '.join(sorted(allowed))}."
            )
    spheres = check.rows(source, f"{key}.spheres", raw.get("spheres", []), 4)
    segments = check.rows(source, f"{key}.segments", raw.get("segments", []), 6).reshape(-1, 2, 3)
    triangles = check.rows(source, f"{key}.triangles", raw.get("triangles", []), 9).reshape(
        -1, 3, 3
    )
    box = _bounds(source, f"{key}.bounds", raw["bounds"], 3) if "bounds" in raw else None
    for i, r in enumerate(spheres[:, 3]):
        if r <= 0:
            raise check.fail(source, f"{key}.spheres[{i}]", f"radius must be > 0, got {shown(r)}.")
    for i, (a, b) in enumerate(segments):
        if (a == b).all():
            raise check.fail(
                source, f"{key}.segments[{i}]", "has zero length; give two distinct end points."
            )
    for i, (a, b, c) in enumerate(triangles):
        e1, e2 = b - a, c - a
        scale = max(float(e1 @ e1), float(e2 @ e2), np.finfo(float).tiny)
        if float(np.linalg.norm(np.cross(e1, e2))) <= 1e-12 * scale:  # as the Scene's own test
            raise check.fail(source, f"{key}.triangles[{i}]", "is degenerate (zero area).")
    if "terrain" in raw:
        triangles = np.concatenate([triangles, _terrain(source, f"{key}.terrain", raw["terrain"])])
    if not len(spheres) and not len(segments) and not len(triangles) and box is None:
        raise check.fail(source, key, "has no obstacles and no bounds; give at least one.")
    try:
        return Scene(
            3,
            ball_centres=spheres[:, :3] if len(spheres) else None,
            ball_radii=spheres[:, 3] if len(spheres) else None,
            segments=segments if len(segments) else None,
            triangles=triangles if len(triangles) else None,
            bounds=box,
        )
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{key}] {exc}") from exc


# -- the kinds -------------------------------------------------------------------------------------
def _unicycle(source: str, data: dict) -> tuple[UnicycleParameters, UnicycleControlParameters]:
    """``[vehicle]`` and ``[control]`` of the unicycle kinds; ``control.Ri`` defaults to the
    vehicle's."""
    vehicle = check.table(
        source, "vehicle", data.get("vehicle", {}), UnicycleParameters, UNICYCLE_TABLE_3_1
    )
    raw = data.get("control", {})
    extra = {} if isinstance(raw, dict) and "Ri" in raw else {"Ri": vehicle.Ri}
    control = check.table(
        source, "control", raw, UnicycleControlParameters, UNICYCLE_CONTROL_TABLE_3_1, extra=extra
    )
    return vehicle, control


def _unicycle_run(
    source: str, data: dict, extra_keys: set[str], base: NavigationSettings, **simulation: Any
) -> tuple[Scene, np.ndarray, np.ndarray, UnicycleParameters, UnicycleControlParameters, Any]:
    """What navigation and kinematic files share: ``start``, ``goal``, ``[map]``,
    ``[vehicle]``, ``[control]`` and ``[simulation]`` (over ``base``, with ``simulation`` as
    :func:`check.table`'s keywords), in the field order of both scenario classes."""
    check.keys(
        source,
        "",
        data,
        {"kind", "name", "start", "goal", "map", "vehicle", "control", "simulation", *extra_keys},
        ("start", "goal", "map"),
    )
    start = check.vector(source, "start", data["start"], 3)
    goal = check.vector(source, "goal", data["goal"], 3)
    scene = _map_2d(source, "map", data["map"])
    vehicle, control = _unicycle(source, data)
    settings = check.table(
        source, "simulation", data.get("simulation", {}), NavigationSettings, base, **simulation
    )
    return scene, start, goal, vehicle, control, settings


def _navigation(source: str, data: dict, name: str) -> Scenario:
    return Scenario(name, *_unicycle_run(source, data, set(), NavigationSettings()), source)


def _kinematic(source: str, data: dict, name: str) -> KinematicScenario:
    from switchpot.vehicles.unicycle.kinematic import KinematicSettings

    common = _unicycle_run(
        source,
        data,
        {"kinematic"},
        NavigationSettings(bubble_size="fixed"),
        # its speed suprema (3.29) are computed per bubble radius; adaptive sizes are untried
        exclude={"bubble_size": "the kinematic navigator uses fixed bubbles"},
        extra={"bubble_size": "fixed"},
    )
    limits = check.table(
        source, "kinematic", data.get("kinematic", {}), KinematicSettings, KinematicSettings()
    )
    return KinematicScenario(name, *common, limits, source)


def _robots(source: str, raw: Any) -> tuple[RobotTask, ...]:
    from switchpot.vehicles.unicycle.experiment import RobotTask

    if not isinstance(raw, list) or not raw or not all(isinstance(r, dict) for r in raw):
        raise check.fail(
            source,
            "robots",
            f"must be an array of tables ([[robots]] with start, goal and an optional name), "
            f"at least one; got {shown(raw)}.",
        )
    tasks: list[RobotTask] = []
    for i, robot in enumerate(raw):
        key = f"robots[{i}]"
        check.keys(source, f"{key}.", robot, {"name", "start", "goal"}, ("start", "goal"))
        name = check.name(source, f"{key}.name", robot.get("name", f"robot {i + 1}"))
        if any(t.name == name for t in tasks):
            raise check.fail(
                source, f"{key}.name", f"repeats {shown(name)}; give each robot its own name."
            )
        start = check.vector(source, f"{key}.start", robot["start"], 3)
        goal = check.vector(source, f"{key}.goal", robot["goal"], 3)
        tasks.append(RobotTask(name, tuple(start.tolist()), tuple(goal.tolist())))
    return tuple(tasks)


def _experiment(source: str, data: dict, name: str) -> ExperimentScenario:
    from switchpot.vehicles.unicycle.experiment import ExperimentSettings, Faults, SensorRing

    check.keys(
        source,
        "",
        data,
        {
            "kind",
            "name",
            "map",
            "unknown",
            "robots",
            "experiment",
            "sensor",
            "faults",
            "vehicle",
            "control",
        },
        ("map", "robots"),
    )
    known = _map_2d(source, "map", data["map"])
    unknown = (
        _map_2d(source, "unknown", data["unknown"], bounds=False) if "unknown" in data else None
    )
    tasks = _robots(source, data["robots"])
    vehicle, control = _unicycle(source, data)
    sensor = check.table(source, "sensor", data.get("sensor", {}), SensorRing, SensorRing())
    faults = check.table(source, "faults", data.get("faults", {}), Faults, Faults())
    parameters = [f.name for f in dataclasses.fields(UnicycleParameters)]
    for k, _ in faults.plant_parameters:
        if k not in parameters:
            raise check.fail(
                source,
                f"faults.plant_parameters.{k}",
                f"is unknown; known keys: {sorted(parameters)}.",
            )
    if faults.obstacle is not None and faults.obstacle.robot >= len(tasks):
        raise check.fail(
            source,
            "faults.obstacle.robot",
            f"must be the index of a robot, < {len(tasks)} (the number of [[robots]]), "
            f"got {faults.obstacle.robot}.",
        )
    settings = check.table(
        source,
        "experiment",
        data.get("experiment", {}),
        ExperimentSettings,
        ExperimentSettings(),
        exclude={
            "sensor": "give the top-level table [sensor]",
            "faults": "give the top-level table [faults]",
        },
        extra={"sensor": sensor, "faults": faults},
    )
    return ExperimentScenario(name, known, unknown, tasks, vehicle, control, settings, source)


def _pendulum(source: str, data: dict, name: str) -> PendulumScenario:
    from switchpot.models.wheeled_pendulum import (
        WHEELED_PENDULUM_TABLE_4_1,
        WheeledPendulumParameters,
    )
    from switchpot.vehicles.wheeled_pendulum import BUBBLE_GAINS, PositionGains
    from switchpot.vehicles.wheeled_pendulum_scenarios import CrossingSettings

    check.keys(
        source,
        "",
        data,
        {"kind", "name", "start", "goal", "map", "pendulum", "gains", "vehicle", "plant"},
        ("start", "goal", "map"),
    )
    start = check.vector(source, "start", data["start"], 2)
    goal = check.vector(source, "goal", data["goal"], 2)
    scene = _map_2d(source, "map", data["map"])
    settings = check.table(
        source, "pendulum", data.get("pendulum", {}), CrossingSettings, CrossingSettings()
    )
    gains = check.table(source, "gains", data.get("gains", {}), PositionGains, BUBBLE_GAINS)
    vehicle = check.table(
        source,
        "vehicle",
        data.get("vehicle", {}),
        WheeledPendulumParameters,
        WHEELED_PENDULUM_TABLE_4_1,
    )
    raw_plant = data.get("plant", {})
    plant = check.table(source, "plant", raw_plant, WheeledPendulumParameters, vehicle)
    differs = tuple(sorted((k, float(getattr(plant, k))) for k in raw_plant))
    return PendulumScenario(name, scene, start, goal, settings, gains, vehicle, differs, source)


def _helicopter(source: str, data: dict, name: str) -> HelicopterScenario:
    from switchpot.models.helicopter import HELICOPTER_TABLE_5_1, HelicopterParameters
    from switchpot.vehicles.helicopter_control import HeliControlParameters, HeliPathSettings

    check.keys(
        source,
        "",
        data,
        {"kind", "name", "start", "goal", "sampled", "map", "helicopter", "control", "vehicle"},
        ("start", "goal", "map"),
    )
    start = check.vector(source, "start", data["start"], 3)
    goal = check.vector(source, "goal", data["goal"], 3)
    sampled = check.convert(source, "sampled", data.get("sampled", False), bool)
    scene = _map_3d(source, "map", data["map"])
    settings = check.table(
        source, "helicopter", data.get("helicopter", {}), HeliPathSettings, HeliPathSettings()
    )
    control = check.table(
        source, "control", data.get("control", {}), HeliControlParameters, HeliControlParameters()
    )
    vehicle = check.table(
        source, "vehicle", data.get("vehicle", {}), HelicopterParameters, HELICOPTER_TABLE_5_1
    )
    return HelicopterScenario(name, scene, start, goal, sampled, settings, control, vehicle, source)


def _nmpc(source: str, data: dict, name: str) -> NmpcScenario:
    from switchpot.nmpc.jobs import PlanJobSettings
    from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, IWPPlanParameters

    check.keys(source, "", data, {"kind", "name", "goal", "plan", "job"}, ("goal",))
    goal = check.vector(source, "goal", data["goal"], 2)
    plan = check.table(
        source,
        "plan",
        data.get("plan", {}),
        IWPPlanParameters,
        IWP_PLAN_TABLE_6_1,
        exclude={"goal": "give the top-level goal = [x, y]"},
        extra={"goal": (float(goal[0]), float(goal[1]))},
    )
    job = check.table(source, "job", data.get("job", {}), PlanJobSettings, PlanJobSettings())
    return NmpcScenario(name, plan, job, source)


_LOADERS = {
    "navigation": _navigation,
    "kinematic": _kinematic,
    "experiment": _experiment,
    "wheeled_pendulum": _pendulum,
    "helicopter": _helicopter,
    "nmpc": _nmpc,
}


# -- reading files ---------------------------------------------------------------------------------
def _read(path: str | Path) -> tuple[str, dict, str]:
    """The file's text as TOML, and its ``kind``."""
    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the scenario file ({exc}).") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{source}: not a UTF-8 text file, so not TOML ({exc}).") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML ({exc}).") from exc
    kind = data.get("kind", "navigation")
    if kind not in KINDS:
        raise check.fail(
            source, "kind", f"must be one of {', '.join(map(repr, KINDS))}, got {shown(kind)}."
        )
    return source, data, kind


def scenario_kind(path: str | Path) -> str:
    """The ``kind`` of a scenario file (one of :data:`KINDS`), without validating the rest.

    Raises
    ------
    ScenarioError
        Unreadable file, invalid TOML or an unknown ``kind``.
    """
    return _read(path)[2]


def load_scenario_file(path: str | Path) -> AnyScenario:
    """Read and validate a scenario TOML file of any kind.

    Parameters
    ----------
    path : path
        The ``.toml`` file.

    Returns
    -------
    Scenario, KinematicScenario, ExperimentScenario, PendulumScenario, HelicopterScenario or
        NmpcScenario
        By the file's ``kind``.

    Raises
    ------
    ScenarioError
        Unreadable file, invalid TOML, an unknown ``kind``, a missing, unknown or ill-typed
        key, or values out of range (the message names the file and the key or table).
    """
    source, data, kind = _read(path)
    name = check.name(source, "name", data.get("name", Path(path).stem))
    return _LOADERS[kind](source, data, name)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a navigation scenario TOML file (the unicycle of Ch. 3).

    Parameters
    ----------
    path : path
        The ``.toml`` file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        As :func:`load_scenario_file`, and for a file of another ``kind``.
    """
    source, data, kind = _read(path)
    if kind != "navigation":
        raise check.fail(
            source,
            "kind",
            f"is {shown(kind)}: only navigation scenarios are read here (and swept); run it with "
            "`switchpot run` (switchpot.scenario.load_scenario_file reads every kind).",
        )
    return _navigation(source, data, check.name(source, "name", data.get("name", Path(path).stem)))


def _resolve(spec: str | None, load, others: Iterable[str] = ()) -> Any:
    """A built-in scenario, an example file by name (:mod:`switchpot.examples`), or
    ``load(spec)`` for a file; an unknown name lists the built-ins (``others``: those the caller
    runs itself, such as the CLI's other vehicles) and the examples, and suggests the closest."""
    from switchpot import examples

    if spec is None or spec in BUILTIN:
        return BUILTIN[spec or "maze"]()
    if spec.endswith(".toml"):
        return load(spec)
    if spec in examples.names():
        return load(examples.path(spec))
    if Path(spec).exists():
        return load(spec)
    import difflib

    names = [*sorted(BUILTIN), *others]
    close = difflib.get_close_matches(spec, [*names, *examples.names()], n=1)
    raise ScenarioError(
        f"unknown scenario {shown(spec)}"
        + (f" (did you mean {shown(close[0])}?)" if close else "")
        + f": give a built-in name ({', '.join(names)}), an example ("
        + ", ".join(examples.names())
        + ", see `switchpot examples`) or the path of a .toml scenario file."
    )


def resolve_scenario(spec: str | None) -> Scenario:
    """A built-in scenario name (``maze``) or a path to a navigation TOML file; ``None`` is the
    default maze."""
    return _resolve(spec, load_scenario)


def resolve_any_scenario(spec: str | None, *, others: Iterable[str] = ()) -> AnyScenario:
    """As :func:`resolve_scenario`, but a file may be of any ``kind``; ``others`` are built-in
    names the caller handles itself (listed when ``spec`` is unknown)."""
    return _resolve(spec, load_scenario_file, others)
