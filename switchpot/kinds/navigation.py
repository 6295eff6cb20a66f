"""``kind = "navigation"``: a planar vehicle crossing a map with switched bounded potentials
(Alg. 3.5.1), the default kind; the built-in ``maze`` (Fig. 3.6) with the unicycle of Ch. 3.

The vehicle is the unicycle unless ``[vehicle] model`` names another (a registered name such as
``"tricycle"``, an entry point of an installed package, or ``"module:callable"``): any compiled,
fully actuated reduced model with a planar position and a heading
(:mod:`switchpot.navigation`). A vehicle's wing may declare its navigation defaults
(:data:`PROFILES`: the tricycle's damping and reported goal heading); other models start from
Table 3.1.

:func:`navigate` plans and simulates a :class:`Scenario`; :func:`run_unicycle_scenario` also
certifies it and writes ``map.png`` (Fig. 3.6a), ``limits.png`` (Fig. 3.6b) and
``summary.json``. Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`).

Outputs are written atomically, and every output is rendered before any is written, so a run
that fails (bad input, a diverged simulation, a plotting error) writes nothing at all.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from switchpot import models
from switchpot.errors import ScenarioError, shown
from switchpot.geometry import Scene
from switchpot.kinds import tables
from switchpot.kinds.kind import Builtin, Kind, Table
from switchpot.maps import default_maze
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1, UnicycleParameters
from switchpot.navigation import Navigator
from switchpot.navigation.vehicle import NavigationProfile, VehicleLayout
from switchpot.outputs import (
    FIGURE_FORMATS,
    figure_bytes,
    figure_name,
    remove_stale_staging,
    staging_prefix,
)
from switchpot.results import unit_of
from switchpot.scenario_fields import is_number
from switchpot.scenario_fields import table as read_table
from switchpot.summary import labelled, summary_bytes
from switchpot.vehicles.tricycle import TRICYCLE_PROFILE
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationResult,
    NavigationSettings,
    UnicycleControlParameters,
    UnicycleNavigator,
)

__all__ = [
    "GENERIC_PROFILE",
    "KIND",
    "PROFILES",
    "Scenario",
    "default_scenario",
    "navigate",
    "run_unicycle_scenario",
    "summary",
    "with_vehicle",
]

#: Navigation defaults of a model no wing declares: Table 3.1 and the default settings.
GENERIC_PROFILE = NavigationProfile(
    UNICYCLE_CONTROL_TABLE_3_1, NavigationSettings(), {}, "Table 3.1's control entries"
)

#: Navigation defaults by registered model name (the vehicle wings' profiles).
PROFILES: dict[str, NavigationProfile] = {
    "unicycle": NavigationProfile(
        UNICYCLE_CONTROL_TABLE_3_1, NavigationSettings(), {}, "the unicycle of Ch. 3, Table 3.1"
    ),
    "tricycle": TRICYCLE_PROFILE,
}

#: The ``[vehicle]`` keys that say how the model is navigated (:class:`VehicleLayout`).
_LAYOUT_KEYS = frozenset(f.name for f in dataclasses.fields(VehicleLayout))


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A navigation problem (``kind = "navigation"``).

    Attributes
    ----------
    name : str
    scene : Scene
    start, goal : numpy.ndarray
        ``[x, y, heading]`` [m, m, rad] of the vehicle's reference point, shape ``(3,)``.
    vehicle : PhysicalParameters or dict
        The model's physical parameters (a registered model's dataclass, default Table 3.1's
        unicycle), or the keyword overrides of a model from outside switchpot (checked when it
        is built: reading a file imports nothing).
    control : UnicycleControlParameters
    settings : NavigationSettings
    source : str
        File path or ``"built-in"``.
    model : str
        The model: a registered name, an entry point's name or ``"module:callable"``.
    layout : VehicleLayout
        How it is navigated (the ``[vehicle]`` keys beside the physical parameters).
    """

    name: str
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    vehicle: UnicycleParameters | Any = UNICYCLE_TABLE_3_1
    control: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1
    settings: NavigationSettings = NavigationSettings()
    source: str = "built-in"
    model: str = "unicycle"
    layout: VehicleLayout = VehicleLayout()
    kind: ClassVar[str] = "navigation"

    @property
    def profile(self) -> NavigationProfile:
        """The model's navigation defaults (:data:`PROFILES`, else :data:`GENERIC_PROFILE`)."""
        return PROFILES.get(self.model, GENERIC_PROFILE)


def default_scenario() -> Scenario:
    """The built-in maze (like Fig. 3.6) with Table 3.1; the goal heading is +y."""
    problem = default_maze()
    return Scenario(
        name="maze",
        scene=problem.scene,
        start=np.array([*problem.start, 0.0]),
        goal=np.array([*problem.goal, math.pi / 2]),
    )



def navigator_for(scenario: Scenario) -> Navigator:
    """The navigator of ``scenario``'s vehicle (the model compiled, or read from the cache).

    Builds (imports) a model from outside switchpot: refuse those first where the scenario's
    source is not trusted (``switchpot run --no-import``, :func:`check_imports`).
    """
    from switchpot import codegen

    if scenario.model == "unicycle" and scenario.layout == VehicleLayout():
        compiled = codegen.compile_named("unicycle", **scenario.vehicle.as_dict())
        return UnicycleNavigator(compiled, scenario.scene, scenario.control, scenario.settings)
    overrides = (
        scenario.vehicle.as_dict()
        if hasattr(scenario.vehicle, "as_dict")
        else dict(scenario.vehicle or {})
    )
    # a registered model from the cache without sympy; another spec built, then compiled
    compiled = codegen.compile_named(scenario.model, **overrides)
    vehicle = scenario.layout.vehicle(compiled, **scenario.profile.layout)
    return Navigator(vehicle, scenario.scene, scenario.control, scenario.settings)


def check_imports(scenario: Scenario, *, allow_import: bool) -> str | None:
    """Refuse ``scenario``'s model if it would import a module from outside switchpot and
    ``allow_import`` is false; else the line saying which module is imported (``None`` when
    none is).

    Raises
    ------
    ModelImportRefusedError
    """
    source = models.locate(
        scenario.model,
        allow_import=allow_import,
        requested_by=f"the scenario {scenario.source}",
        remedy="run it without --no-import if you trust the file and that module",
    )
    return source.import_note()


def navigate(scenario: Scenario, *, progress: bool = False) -> NavigationResult:
    """Plan and simulate ``scenario``; returns the :class:`NavigationResult`."""
    return navigator_for(scenario).run(scenario.start, scenario.goal, progress=progress)


def with_vehicle(scenario: Scenario, spec: str) -> Scenario:
    """``scenario`` with another vehicle (``switchpot run maze --vehicle tricycle``): the
    model's defaults and navigation profile; the map, start, goal and ``[simulation]`` times
    kept.

    Raises
    ------
    ScenarioError
        The scenario sets its own ``[vehicle]`` or ``[control]`` (they belong to its model).
    """
    if spec == scenario.model:
        return scenario
    if (
        scenario.model != "unicycle"
        or scenario.vehicle != UNICYCLE_TABLE_3_1
        or scenario.control != UNICYCLE_CONTROL_TABLE_3_1
        or scenario.layout != VehicleLayout()
    ):
        raise ScenarioError(
            f"{scenario.source}: --vehicle {spec} cannot replace the {scenario.model} of a "
            "scenario that sets its own [vehicle] or [control] (they belong to that model): "
            f'set [vehicle] model = "{spec}" in the file instead.'
        )
    found = models.locate(spec)
    profile = PROFILES.get(spec, GENERIC_PROFILE)
    vehicle = models.default_parameters(spec) if found.kind == "registered" else {}
    settings = scenario.settings
    if settings == NavigationSettings():
        settings = profile.settings
    return dataclasses.replace(
        scenario,
        model=spec,
        vehicle=vehicle,
        control=_control_for(profile, vehicle, {}, None),
        settings=settings,
    )


def _control_for(
    profile: NavigationProfile,
    vehicle: Any,
    raw: Any,
    layout: VehicleLayout | None,
    source: str = "",
) -> UnicycleControlParameters:
    """The profile's control entries with ``Ri`` the vehicle's radius (``[vehicle] radius``,
    else the model's ``Ri``; the navigator replaces it by the radius it finds otherwise) and
    the file's ``[control]`` keys."""
    radius = layout.radius if layout is not None else None
    if radius is None and hasattr(vehicle, "Ri"):
        radius = float(vehicle.Ri)
    base = profile.control
    if radius is not None:
        base = dataclasses.replace(base, Ri=radius)
    if not raw:
        return base
    return read_table(
        source,
        "control",
        raw,
        UnicycleControlParameters,
        base,
        exclude={"Ri": "the radius is the vehicle's: set [vehicle] radius"},
    )


def summary(scenario: Scenario, result: NavigationResult, setup_time: float) -> dict[str, Any]:
    """JSON-able summary: the certificate, timings and the plan's size."""
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "certificate": result.certificate.as_dict(),
        # what failed and by how much (empty when the certificate holds), as in experiment runs
        "violations": result.certificate.violations,
        "plan_bubbles": len(result.plan),
        "setup_time_s": setup_time,
        "simulated_time_s": float(result.t[-1]),
        "wall_time_s": result.wall_time,
        "real_time_factor": result.real_time_factor,
        "mode_start_times_s": result.mode_times(),
        "final_state": result.x[-1].tolist(),
        "final_state_units": [unit_of(name) for name in result.state_names],
        "vehicle": {
            "model": scenario.model,
            "state": list(result.state_names),
            "goal_heading": scenario.settings.goal_heading,
        },
    }


def run_unicycle_scenario(
    scenario: Scenario, out_dir: str | Path, *, gif: bool = False, progress: bool = False
) -> dict[str, Any]:
    """Plan, navigate and write ``map.png`` (Fig. 3.6a), ``limits.png`` (Fig. 3.6b),
    ``trajectory.npz`` and ``trajectory.csv`` (:meth:`~switchpot.results.SimulationResult.
    trajectory_files`), ``summary.json`` and optionally ``navigation.gif`` into ``out_dir``.

    Parameters
    ----------
    scenario : Scenario
    out_dir : path
    gif : bool, optional
        Also write an animation (a few seconds more).
    progress : bool, optional
        Progress bar over simulated time.

    Returns
    -------
    dict
        The summary written to ``summary.json`` plus the list of files.
    """
    from switchpot.vehicles.unicycle import plots

    out = Path(out_dir)
    start = time.perf_counter()
    result = navigate(scenario, progress=progress)
    total = time.perf_counter() - start
    info = summary(scenario, result, setup_time=max(total - result.wall_time, 0.0))
    # Everything is rendered before anything is written: a failure on the way leaves `out`
    # untouched instead of holding map.png without its summary.
    figure = plots.plot_navigation_map(scenario.scene, result)
    outputs = {
        str(figure_name("map.png")): figure_bytes(figure),
        str(figure_name("limits.png")): figure_bytes(plots.plot_limits(result)),
        **result.trajectory_files(),  # t, the states, the torques, the monitors
    }
    names = [*outputs, *(["navigation.gif"] if gif else []), "summary.json"]
    info["files"] = [str(out / name) for name in names]
    info = labelled(info)
    outputs["summary.json"] = summary_bytes(info)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(out)
    with tempfile.TemporaryDirectory(prefix=staging_prefix(), dir=out) as tmp:
        staged = Path(tmp)
        if gif:  # the animation writes a file itself: stage it next to the others
            title = f"{scenario.name}: {scenario.model}, switched potentials (Alg. 3.5.1)"
            plots.animate_navigation(scenario.scene, result, staged / "navigation.gif", title=title)
        for name, data in outputs.items():
            (staged / name).write_bytes(data)  # plain open(): the usual permissions
        for name in names:
            os.replace(staged / name, out / name)
    if not gif:
        # an animation of an earlier run would pass for this run's
        (out / "navigation.gif").unlink(missing_ok=True)
    for name in ("map", "limits"):  # so would its figures in another --format
        for suffix in FIGURE_FORMATS:
            if f"{name}.{suffix}" not in names:
                (out / f"{name}.{suffix}").unlink(missing_ok=True)
    return info


def read(source: str, data: dict, name: str) -> Scenario:
    """A navigation file's table (see :mod:`switchpot.scenario`) as a :class:`Scenario`.

    ``[vehicle] model`` other than the unicycle: the model's parameters (a registered model's
    checked here, an external model's when it is built), the :class:`VehicleLayout` keys, and
    its profile's defaults; nothing is imported here.
    """
    raw_vehicle = data.get("vehicle", {})
    spec = raw_vehicle.get("model", "unicycle") if isinstance(raw_vehicle, dict) else "unicycle"
    layout_given = isinstance(raw_vehicle, dict) and bool(_LAYOUT_KEYS & set(raw_vehicle))
    if spec == "unicycle" and not layout_given:
        stripped = dict(data)  # a `vehicle` that is not a table: the reader below names it
        if isinstance(raw_vehicle, dict) and "vehicle" in data:
            stripped["vehicle"] = {k: v for k, v in raw_vehicle.items() if k != "model"}
        return Scenario(
            name, *tables.unicycle_run(source, stripped, set(), NavigationSettings()), source
        )
    if not isinstance(spec, str) or not spec:
        raise ScenarioError(
            f"{source}: `vehicle.model` must be a model name or \"module:callable\", "
            f"got {shown(spec)}."
        )
    layout_raw = {k: v for k, v in raw_vehicle.items() if k in _LAYOUT_KEYS}
    physical = {k: v for k, v in raw_vehicle.items() if k not in _LAYOUT_KEYS and k != "model"}
    layout = read_table(source, "vehicle", layout_raw, VehicleLayout, VehicleLayout())
    profile = PROFILES.get(spec, GENERIC_PROFILE)
    if spec in models.available():  # a registered model: its parameters are checked now
        defaults = models.default_parameters(spec)
        vehicle: Any = read_table(source, "vehicle", physical, type(defaults), defaults)
    else:
        for key, value in physical.items():
            if not is_number(value):
                raise ScenarioError(
                    f"{source}: `vehicle.{key}` must be a number (a physical parameter of "
                    f"{spec}), got {shown(value)}."
                )
        vehicle = {k: float(v) for k, v in physical.items()}
    check_keys = {**data, "vehicle": {}}
    scene, start, goal, _, _, settings = tables.unicycle_run(
        source, {k: v for k, v in check_keys.items() if k != "control"}, set(), profile.settings
    )
    control = _control_for(profile, vehicle, data.get("control", {}), layout, source)
    return Scenario(name, scene, start, goal, vehicle, control, settings, source, spec, layout)


def _run(
    scenario: Scenario, out: Path, *, gif: bool, progress: bool, sampled: bool | None
) -> dict[str, Any]:
    return run_unicycle_scenario(scenario, out, gif=gif, progress=progress)


def _chi_figures(out: Path) -> dict[str, Any]:
    """Figs. 3.2 and 3.3 and Table 3.2: chi of controllers A and B, the kinematic speeds."""
    from switchpot.outputs import save_figure
    from switchpot.vehicles.unicycle import plots, unicycle_chi_m, unicycle_speed_suprema

    P = UNICYCLE_CONTROL_TABLE_3_1
    save_figure(plots.plot_chi("A"), out / "fig3_2a_chi_A.png")
    save_figure(plots.plot_chi("B"), out / "fig3_2b_chi_B.png")
    save_figure(plots.plot_chi("B", R=P.R_last), out / "fig3_2c_chi_B_last.png")
    save_figure(plots.plot_kinematic_speeds("A"), out / "fig3_3a_kinematic_speeds_A.png")
    save_figure(plots.plot_kinematic_speeds("B"), out / "fig3_3b_kinematic_speeds_B.png")
    a, b = unicycle_speed_suprema("A"), unicycle_speed_suprema("B")
    return {
        # chi_m bounds |tau|max / (|B|m Kp) (2.45): [N m] / ([m] [J]); the suprema of Table
        # 3.2 are those of the dimensionless U_Sigma's gradient, per m and per rad
        "chi_m_A_per_m": unicycle_chi_m("A").value,
        "chi_m_B_per_m": unicycle_chi_m("B").value,
        "chi_m_B_last_per_m": unicycle_chi_m("B", R=P.R_last).value,
        "table_3_2": {
            kind: {"v_s_per_m": s.v_s, "w_s_per_rad": s.w_s} for kind, s in (("A", a), ("B", b))
        },
    }


def plan_figure_problems() -> tuple[tuple[str, str, Any, float], ...]:
    """The scenes of Figs. 1.2 and 1.3: ``(label, file stem, PlanningProblem, robot radius
    [m])`` for the maze (circles and lines), spheres, and spheres over a terrain."""
    from switchpot.maps import MAZE_ROBOT_RADIUS, default_maze, random_spheres

    return (
        ("planar", "fig1_2a_planar", default_maze(), MAZE_ROBOT_RADIUS),
        ("spatial", "fig1_2b_spatial", random_spheres(60, seed=3, coverage=0.12), 0.5),
        ("terrain", "fig1_3_terrain",
         random_spheres(6, seed=5, terrain_cells=14, terrain_amplitude=3.0), 0.5),
    )  # fmt: skip


def _plan_figures(out: Path) -> dict[str, Any]:
    """Figs. 1.2 and 1.3: bubble plans (Alg. 1.2.1) among circles and lines (the maze), among
    spheres, and over an uneven terrain of triangles, with what each plan claims measured."""
    from switchpot import plan_plots
    from switchpot.outputs import save_figure
    from switchpot.planner import plan_bubbles

    summary: dict[str, Any] = {}
    for label, stem, (scene, start, goal), radius in plan_figure_problems():
        plan = plan_bubbles(scene, start, goal, radius)
        draw = plan_plots.plot_plan_2d if scene.dim == 2 else plan_plots.plot_plan_3d
        save_figure(draw(scene, plan), out / "ch1_plans" / f"{stem}.png")
        summary[label] = {"robot_radius_m": radius, **plan_plots.plan_summary(scene, plan)}
    return summary


def _maze_figures(out: Path) -> dict[str, Any]:
    """Fig. 3.6: the default maze."""
    return run_unicycle_scenario(default_scenario(), out / "fig3_6_maze")


KIND = Kind(
    name="navigation",
    scenario_type=Scenario,
    read=read,
    run=_run,
    builtins=(
        Builtin(
            "maze",
            "the default: the unicycle crosses the Fig. 3.6 maze (Table 3.1)",
            scenario=default_scenario,
        ),
    ),
    figure_sets={
        "fig1_2-1_3": _plan_figures,
        "fig3_2_table3_2": _chi_figures,
        "fig3_6": _maze_figures,
    },
    tables=(
        tables.START_POSE,
        tables.GOAL_POSE,
        tables.MAP_2D,
        Table(
            "[vehicle]",
            "The vehicle: ``model`` (default ``\"unicycle\"``; a registered name such as "
            "``\"tricycle\"``, an installed package's entry point of the group "
            "``switchpot.models``, or ``\"module:callable\"`` of an importable module, which is "
            "imported when the file runs, not when it is read, and refused by ``switchpot run "
            "--no-import``), then that model's physical parameters (the unicycle's below, "
            "default Table 3.1; ``switchpot models`` lists every model's) and the navigation "
            "keys of the next table. A vehicle's navigation defaults (``[control]``, "
            "``[simulation]``, the keys below) are its wing's: the tricycle's damping and "
            "reported goal heading.",
            fills="switchpot.models.unicycle:UnicycleParameters",
            base="switchpot.models.unicycle:UNICYCLE_TABLE_3_1",
        ),
        Table(
            "[vehicle] (navigation keys)",
            "How the model is navigated, for a model other than the unicycle (all optional: "
            "read from the model by default).",
            fills="switchpot.navigation.vehicle:VehicleLayout",
        ),
        tables.CONTROL,
        tables.SIMULATION,
    ),
    example="""\
name = "corridor"                # optional; default the file's stem (also the out folder)
start = [0.8, 0.8, 0.0]          # x [m], y [m], theta [rad]
goal = [5.2, 3.2, 1.5708]

[map]
bounds = [[0.0, 0.0], [6.0, 4.0]]
circles = [[3.0, 2.0, 0.3]]
segments = [[2.0, 0.0, 2.0, 2.8]]

[control]
tau_max = 4.0

[simulation]
t_max = 300.0
""",
)
