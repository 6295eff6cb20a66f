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
    [pendulum]       # switchpot.vehicles.wheeled_pendulum.CrossingSettings:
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
    [helicopter]     # switchpot.vehicles.helicopter.HeliPathSettings: half_length,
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

import tomllib
import typing
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from switchpot import kinds
from switchpot import scenario_fields as check
from switchpot.errors import ScenarioError, shown
from switchpot.kinds.experiment import ExperimentScenario
from switchpot.kinds.helicopter import HelicopterScenario
from switchpot.kinds.kinematic import KinematicScenario
from switchpot.kinds.navigation import Scenario, default_scenario
from switchpot.kinds.nmpc import NmpcScenario
from switchpot.kinds.wheeled_pendulum import PendulumScenario

__all__ = [
    "BUILTIN",
    "KINDS",
    "AnyScenario",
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

#: The values of a scenario file's ``kind`` (the table :data:`switchpot.kinds.KINDS`).
KINDS = tuple(kinds.KINDS)

#: Any scenario :func:`load_scenario_file` returns: the scenario type of every kind.
AnyScenario = typing.Union[tuple(kind.scenario_type for kind in kinds.KINDS.values())]  # noqa: UP007

#: The built-in scenarios that are scenarios of their kind (run like a file): name -> factory.
BUILTIN = {
    name: entry.scenario for name, (_, entry) in kinds.builtins().items() if entry.scenario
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
    return kinds.KINDS[kind].read(source, data, name)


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
    name = check.name(source, "name", data.get("name", Path(path).stem))
    return kinds.KINDS["navigation"].read(source, data, name)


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


def resolve_any_scenario(spec: str | None, *, others: Iterable[str] | None = None) -> AnyScenario:
    """As :func:`resolve_scenario`, but a file may be of any ``kind``; ``others`` are built-in
    names the caller handles itself (listed when ``spec`` is unknown; default the built-ins
    that run on their own, :attr:`switchpot.kinds.Builtin.run`)."""
    if others is None:
        others = [name for name, (_, entry) in kinds.builtins().items() if entry.run]
    return _resolve(spec, load_scenario_file, others)
