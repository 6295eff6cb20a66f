"""``kind = "experiment"``: the Sec. 3.6 loop (range sensors, unknown obstacles, faults) for one
or several unicycles; the built-ins ``experiment`` (Fig. 3.8) and ``multi-robot`` (Figs. 3.9,
3.10).

Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`); the run is
:func:`switchpot.vehicles.unicycle.jobs.run_experiment_problem`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from switchpot import scenario_fields as check
from switchpot.errors import shown
from switchpot.geometry import Scene
from switchpot.kinds import tables
from switchpot.kinds.kind import Builtin, Kind, Table, numbers
from switchpot.models.unicycle import UnicycleParameters
from switchpot.vehicles.unicycle import UnicycleControlParameters

if TYPE_CHECKING:
    from switchpot.vehicles.unicycle.experiment import ExperimentSettings, RobotTask

__all__ = ["KIND", "ExperimentScenario"]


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


def read(source: str, data: dict, name: str) -> ExperimentScenario:
    """An experiment file's table (see :mod:`switchpot.scenario`) as an
    :class:`ExperimentScenario`."""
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
    known = tables.map_2d(source, "map", data["map"])
    unknown = None
    if "unknown" in data:
        unknown = tables.map_2d(source, "unknown", data["unknown"], bounds=False)
    tasks = _robots(source, data["robots"])
    vehicle, control = tables.unicycle_tables(source, data)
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


def _run(
    scenario: ExperimentScenario, out: Path, *, gif: bool, progress: bool, sampled: bool | None
) -> dict[str, Any]:
    from switchpot import codegen
    from switchpot.vehicles.unicycle.jobs import run_experiment_problem

    model = codegen.compile_named("unicycle", **scenario.vehicle.as_dict())
    return run_experiment_problem(
        scenario.name,
        scenario.known,
        scenario.unknown,
        scenario.tasks,
        out,
        parameters=scenario.control,
        settings=scenario.settings,
        model=model,
        gif=gif,
        source=scenario.source,
    )


def _builtin(name: str):
    def run(out: Path, *, gif: bool = False, sampled: bool = False) -> dict[str, Any]:
        from switchpot.vehicles.unicycle.jobs import run_experiment_scenario

        return run_experiment_scenario(name, out, gif=gif)

    return run


def _figures(name: str):
    def run(out: Path) -> dict[str, Any]:
        from switchpot.vehicles.unicycle.jobs import run_experiment_scenario

        return run_experiment_scenario(name, out / f"fig3_8-10_{name}")

    return run


def _fig3_8_own(out: Path) -> dict[str, Any]:
    """Fig. 3.8 with its own limits (``U_KE_max = 0.00375 J``, ``delta = 0.5``:
    :func:`~switchpot.vehicles.unicycle.experiment.fig3_8_limits`), the ``experiment`` problem
    otherwise; about 40 s (1321 s simulated)."""
    from switchpot import codegen, models
    from switchpot.vehicles.unicycle.experiment import experiment_problem, fig3_8_limits
    from switchpot.vehicles.unicycle.jobs import run_experiment_problem

    known, unknown, task = experiment_problem()
    control, settings = fig3_8_limits()
    return run_experiment_problem(
        "experiment (Fig. 3.8's limits)", known, unknown, [task], out / "fig3_8_own",
        parameters=control, settings=settings, model=codegen.compile(models.get("unicycle")),
    )  # fmt: skip


KIND = Kind(
    name="experiment",
    scenario_type=ExperimentScenario,
    read=read,
    run=_run,
    builtins=(
        Builtin(
            "experiment",
            "Fig. 3.8: one robot, the maze and three obstacles only its sensors see",
            run=_builtin("experiment"),
        ),
        Builtin(
            "multi-robot",
            "Figs. 3.9, 3.10: three robots on crossing routes avoid each other by sensing",
            run=_builtin("multi-robot"),
        ),
    ),
    figure_sets={
        "fig3_8_experiment": _figures("experiment"),
        "fig3_8_own": _fig3_8_own,
        "fig3_9_10_multi_robot": _figures("multi-robot"),
    },
    tables=(
        dataclasses.replace(tables.MAP_2D, doc="The map the planners know. " + tables.MAP_2D.doc),
        Table(
            "[unknown]",
            "Optional: ``circles`` and ``segments`` (no ``bounds``) that only the range sensors "
            "see.",
            schema=tables.map_schema(2, bounds=False),
        ),
        Table(
            "[[robots]]",
            "One table per robot, at least one: ``start`` and ``goal`` ``[x, y, theta]`` [m, m, "
            'rad] (at rest), and an optional ``name`` (default ``"robot <i + 1>"``, unique).',
            required=True,
            schema={
                "type": "object",
                "properties": {
                    "name": {"type": "string"},
                    "start": numbers(3),
                    "goal": numbers(3),
                },
                "required": ["start", "goal"],
                "additionalProperties": False,
            },
        ),
        Table(
            "[experiment]",
            "Timing, plant, sensing and search settings of the loop.",
            fills="switchpot.vehicles.unicycle.experiment:ExperimentSettings",
            exclude=("sensor", "faults"),
        ),
        Table(
            "[sensor]",
            "The ring of range sensors.",
            fills="switchpot.vehicles.unicycle.experiment:SensorRing",
        ),
        Table(
            "[faults]",
            "Injected faults (default none); ``[faults.plant_parameters]`` gives the physical "
            "robot's ``[vehicle]`` parameters where they differ, ``[faults.obstacle]`` a circle "
            "that appears during the run (``robot``: an index into ``[[robots]]``).",
            fills="switchpot.vehicles.unicycle.experiment:Faults",
        ),
        dataclasses.replace(
            tables.VEHICLE, doc="The controller's model of the unicycle (default Table 3.1)."
        ),
        tables.CONTROL,
    ),
    example="""\
kind = "experiment"

[map]
bounds = [[0.0, 0.0], [4.0, 4.0]]

[[robots]]
name = "robot 1"
start = [0.6, 0.6, 0.785]
goal = [3.4, 3.4, 0.785]

[faults]
position_noise = 0.01
""",
)
