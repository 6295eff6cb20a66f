"""``switchpot nmpc plan``: a sinc-collocation NMPC plan for any planar vehicle, through a map.

The job of the command line above :mod:`switchpot.nmpc.vehicle` (which sees plain arrays only):
it reads the ``[map]`` table of a TOML file as the navigation scenario files do
(:func:`switchpot.kinds.tables.map_2d`), plans the chain of bubbles from the start's reference
point to the goal's with Alg. 1.2.1 (:func:`switchpot.planner.plan_bubbles`), shrinks it by the
robot's radius and densifies it so that each centre lies well inside the next bubble
(:func:`switchpot.planner.densify_chain`, as for the helicopter), and hands that chain to
:func:`switchpot.nmpc.vehicle.plan_vehicle` as the corridor. It writes the figures and
``summary.json`` (atomically) and returns the summary with its ``certificate``: the plan holds
when IPOPT solved it, it reaches the goal at rest, and every bound (inputs, states, corridor)
holds on the whole band-limited plan.

Defaults per vehicle (:data:`VEHICLE_DEFAULTS`): the unicycle's ``|tau|_2 <= 0.7 N m`` (Table
3.1's ``tau_max``); the tricycle's ``|tau|_2 <= 0.5 N m`` and ``|beta| <= 1 rad``. Any other
registered model needs its input bound (``u_max``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from switchpot.errors import (
    LayoutError,
    ProblemDefinitionError,
    ScenarioError,
    shown,
)
from switchpot.outputs import save_figure
from switchpot.summary import write_summary

__all__ = [
    "VEHICLE_DEFAULTS",
    "default_horizon",
    "describe_failure",
    "plan_corridor",
    "read_map",
    "run_vehicle_plan",
]


def _unicycle_tau_max() -> float:
    from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1

    return float(UNICYCLE_CONTROL_TABLE_3_1.tau_max)


#: Input and state bounds per built-in vehicle when the command line gives none: callables so
#: that reading this table imports no vehicle.
VEHICLE_DEFAULTS: dict[str, dict[str, Any]] = {
    "unicycle": {"u_max": _unicycle_tau_max, "state_bounds": ()},
    # the tricycle's disc is centred at its steered wheel, a wheelbase l ahead (as navigated)
    "tricycle": {"u_max": lambda: 0.5, "state_bounds": (("beta", -1.0, 1.0),), "offset": "l"},
}

#: Bubble planning for the corridor: bubbles need clearance ``> (1 + 0.25) Ri`` (so a shrunk
#: bubble has a radius of at least ``0.25 Ri``), radii capped at ``Ri + 1 m``, each centre within
#: half the next shrunk bubble's radius (then :meth:`Corridor.simplified` drops the bubbles the
#: chain can do without).
DELTA_OFFSET, RADIUS_CAP, ENCLOSE, SIMPLIFY_DEPTH = 0.25, 1.0, 0.5, 0.8


def read_map(path: str | Path):
    """The ``[map]`` table of a TOML file as a 2-D :class:`~switchpot.geometry.Scene`.

    Only ``[map]`` is read (``circles``, ``segments``, ``bounds``: docs/SCENARIO_FILES.md), so
    a navigation scenario file serves as a map; its other tables are ignored.

    Raises
    ------
    ScenarioError
        The file cannot be read, is not TOML, has no ``[map]``, or its map is malformed.
    """
    from switchpot.kinds.tables import map_2d

    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ScenarioError(
            f"--map {source}: no such file; give a TOML file with a [map] table."
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"--map {source}: cannot read it ({exc}).") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"--map {source}: not valid TOML ({exc}).") from exc
    if "map" not in data:
        raise ScenarioError(
            f"{source}: no [map] table; give circles = [[x, y, r], ...], segments = [[x1, y1, "
            "x2, y2], ...] and/or bounds = [[xmin, ymin], [xmax, ymax]] under [map] "
            "(docs/SCENARIO_FILES.md)."
        )
    return map_2d(source, "map", data["map"])


def plan_corridor(scene, start: np.ndarray, goal: np.ndarray, radius: float):
    """The corridor from ``start`` to ``goal`` (reference points, (2,) [m]) for a robot disc of
    ``radius`` [m]: Alg. 1.2.1's chain, shrunk by the radius, densified and simplified.

    Returns
    -------
    tuple
        ``(corridor, chain)``: the :class:`switchpot.nmpc.vehicle.Corridor` and the shrunk,
        densified :class:`switchpot.planner.BubbleChain` it came from.

    Raises
    ------
    StartInsideObstacleError, GoalInsideObstacleError, NoPathError, PlannerError
        The planner's own errors: the start or goal too close to an obstacle for the robot,
        no chain of bubbles, a bubble too small after shrinking.
    """
    from switchpot.nmpc.vehicle import Corridor
    from switchpot.planner import densify_chain, plan_bubbles

    raw = plan_bubbles(
        scene, start, goal, radius, delta_offset=DELTA_OFFSET, radius_cap=radius + RADIUS_CAP
    )
    chain = densify_chain(raw, scene, shrink=radius, enclose=ENCLOSE)
    return Corridor(chain.centres(), chain.radii()).simplified(SIMPLIFY_DEPTH), chain


def _pose(value: Sequence[float] | None, what: str, default: Sequence[float]) -> np.ndarray:
    v = np.asarray(default if value is None else value, dtype=float).reshape(-1)
    if v.size != 3 or not np.all(np.isfinite(v)):
        raise ProblemDefinitionError(
            f"{what} must be a pose X Y THETA (m, m, rad), three finite numbers; got "
            f"{shown(value)}."
        )
    return v


def default_horizon(length: float) -> float:
    """Horizon [s] for a route of ``length`` [m]: ``max(6 s, 2.5 s/m * length)``."""
    return max(6.0, 2.5 * float(length))


def run_vehicle_plan(
    vehicle: str,
    goal: Sequence[float],
    out_dir: str | Path,
    *,
    start: Sequence[float] | None = None,
    map_file: str | Path | None = None,
    u_max: float | None = None,
    state_bounds: Sequence[tuple[str, float, float]] | None = None,
    check_points: int = 1,
    horizon: float | None = None,
    nodes: int = 30,
    radius: float | None = None,
    offset: float | None = None,
    figures: bool = True,
) -> dict[str, Any]:
    """Plan ``vehicle`` from ``start`` to ``goal`` (through the map, if any) and write the plan.

    Parameters
    ----------
    vehicle : str
        A registered model name (``unicycle``, ``tricycle``, ...).
    goal : sequence of float
        Goal pose ``X Y THETA`` [m, m, rad] of the position coordinates.
    out_dir : path
        Folder for ``path.png``, ``inputs.png``, ``states.png`` and ``summary.json``.
    start : sequence of float, optional
        Start pose; default the origin, heading 0 (at rest, other coordinates at 0).
    map_file : path, optional
        A TOML file whose ``[map]`` is the map (:func:`read_map`); default open space.
    u_max : float, optional
        ``|u|_2 <= u_max`` [input units]; default :data:`VEHICLE_DEFAULTS`.
    state_bounds : sequence of (name, lower, upper), optional
        Boxes on named states; default :data:`VEHICLE_DEFAULTS` (replaced when given).
    check_points : int, optional
        Check points per node interval (default 1).
    horizon : float, optional
        ``N T`` [s]; default :func:`default_horizon` of the route's length.
    nodes : int, optional
        ``N`` (default 30).
    radius : float, optional
        The robot disc's radius [m] for the bubbles; default the model's parameter ``Ri``.
    offset : float, optional
        Reference point ahead of the position along the heading [m]: the centre of the robot
        disc, the point the corridor constrains; default :data:`VEHICLE_DEFAULTS` (the
        tricycle's wheelbase ``l``, its steered wheel), else 0.
    figures : bool, optional
        Write the figures.

    Returns
    -------
    dict
        JSON-able: the plan's summary (``plan``), its ``certificate`` (``holds``,
        ``violations``, ``checks``), the corridor, timings and ``files``.

    Raises
    ------
    SwitchpotError
        Bad input, each naming the problem and the fix: an unknown vehicle, a model that is
        not planar, no input bound, a malformed map, a start or goal inside an obstacle (or too
        close to one for the robot), no path, infeasible bounds.
    """
    import time

    from switchpot import codegen, models
    from switchpot.nmpc.vehicle import VehiclePlanParameters, plan_vehicle

    out = Path(out_dir)
    start_pose = _pose(start, "--start", (0.0, 0.0, 0.0))
    goal_pose = _pose(goal, "--goal", (0.0, 0.0, 0.0))
    source = models.locate(vehicle)  # an unknown name: said now, before anything is built
    scene = read_map(map_file) if map_file is not None else None  # before any compiling
    defaults = VEHICLE_DEFAULTS.get(vehicle, {})
    if u_max is None:
        if "u_max" not in defaults:
            raise ProblemDefinitionError(
                f"{vehicle} has no default input bound: give --u-max (the bound on |u|_2 in its "
                "inputs' units)."
            )
        u_max = float(defaults["u_max"]())
    if state_bounds is None:
        state_bounds = defaults.get("state_bounds", ())
    compiled = codegen.compile(source.build())
    started = time.perf_counter()
    if offset is None:
        named = defaults.get("offset")
        names = tuple(compiled.parameter_names)
        offset = float(compiled.parameter_values[names.index(named)]) if named in names else 0.0
    if radius is None:
        names = tuple(compiled.parameter_names)
        if "Ri" not in names:
            if scene is not None:
                raise LayoutError(
                    f"{vehicle} has no parameter Ri (the radius of the disc that encloses it): "
                    "give --radius R [m] for the bubbles of the map."
                )
            radius = 0.0
        else:
            radius = float(compiled.parameter_values[names.index("Ri")])

    def reference(pose: np.ndarray) -> np.ndarray:
        return pose[:2] + offset * np.array([math.cos(pose[2]), math.sin(pose[2])])

    corridor = chain = None
    if scene is not None:
        corridor, chain = plan_corridor(
            scene, reference(start_pose), reference(goal_pose), float(radius)
        )
        length = float(np.linalg.norm(np.diff(
            np.vstack([reference(start_pose), corridor.centres, reference(goal_pose)]), axis=0
        ), axis=1).sum())  # fmt: skip
    else:
        length = float(np.hypot(*(goal_pose[:2] - start_pose[:2])))
    Tp = default_horizon(length) if horizon is None else float(horizon)
    if not (math.isfinite(Tp) and Tp > 0):
        raise ProblemDefinitionError(f"--horizon must be a positive number of seconds, got {Tp}.")
    parameters = VehiclePlanParameters(
        N=nodes,
        T=Tp / nodes,
        u_max=u_max,
        state_bounds=tuple((str(n), float(lo), float(hi)) for n, lo, hi in state_bounds),
        check_points=check_points,
        offset=offset,
    )
    setup = time.perf_counter() - started
    plan = plan_vehicle(compiled, start_pose, goal_pose, parameters, corridor=corridor)
    wall = time.perf_counter() - started
    info: dict[str, Any] = {
        "vehicle": vehicle,
        "map": None if map_file is None else str(map_file),
        "start": start_pose.tolist(),
        "start_units": ["m", "m", "rad"],
        "goal": goal_pose.tolist(),
        "goal_units": ["m", "m", "rad"],
        "robot_radius_m": float(radius),
        "route_length_m": length,
        "corridor_bubbles": 0 if corridor is None else len(corridor),
        "planner_bubbles": 0 if chain is None else len(chain),
        "setup_time_ms": 1e3 * setup,
        "wall_time_ms": 1e3 * wall,
        "cost_choice": (
            "effort int sum_i (u_i / u_max)^2 dt (exact sinc quadrature); terminal equality on "
            "the goal pose and the other coordinates' rest values, nu = 0 and nudot = 0 at the "
            "end; after a failed equality plan the weighted pose error (100 / m, smoothed by "
            "1 mm) gives the closest plan (closest_plan)"
        ),
        "plan": plan.summary(),
        "certificate": plan.certificate(),
    }
    if not plan.success:
        info["certificate"]["advice"] = describe_failure(plan.status)
    files: list[str] = []
    if figures:
        obstacles: dict[str, Any] = {}
        if scene is not None:
            obstacles = {
                "circles": np.column_stack([scene.ball_centres, scene.ball_radii]),
                "segments": scene.segments,
                "bounds": scene.bounds,
            }
        for which in ("path", "inputs", "states"):
            options = obstacles if which == "path" else {}
            files.append(str(save_figure(plan.plot(which, **options), out / f"{which}.png")))
    files.append(str(out / "summary.json"))
    info["files"] = files
    return write_summary(out, info)


def describe_failure(status: str) -> str:
    """What an IPOPT status means for a vehicle plan, and what to change."""
    advice = {
        "Infeasible_Problem_Detected": "the goal cannot be reached at rest within the horizon "
        "under these bounds: lengthen --horizon or loosen the bounds",
        "Maximum_Iterations_Exceeded": "IPOPT did not converge in its iteration budget: the goal "
        "is probably out of reach within the horizon; lengthen --horizon",
        "Restoration_Failed": "IPOPT could not find a feasible point: the goal is probably out "
        "of reach within the horizon; lengthen --horizon or loosen the bounds",
    }
    return advice.get(status, "see IPOPT's documentation of this status")
