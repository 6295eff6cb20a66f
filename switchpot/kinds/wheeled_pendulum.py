"""``kind = "wheeled_pendulum"``: the wheeled inverted pendulum of Ch. 4 crossing a 2-D map
along bubbles; the built-ins ``iwp-velocity`` (Figs. 4.2-4.4), ``iwp-position`` (Figs. 4.5,
4.6) and ``iwp-maze``.

Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`); the run is
:func:`switchpot.vehicles.wheeled_pendulum.jobs.run_crossing`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from switchpot import scenario_fields as check
from switchpot.geometry import Scene
from switchpot.kinds import tables
from switchpot.kinds.kind import Builtin, Kind, Table, numbers

if TYPE_CHECKING:
    from switchpot.models.wheeled_pendulum import WheeledPendulumParameters
    from switchpot.vehicles.wheeled_pendulum import PositionGains
    from switchpot.vehicles.wheeled_pendulum.navigation import CrossingSettings

__all__ = ["KIND", "PendulumScenario"]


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


def read(source: str, data: dict, name: str) -> PendulumScenario:
    """A wheeled-pendulum file's table (see :mod:`switchpot.scenario`) as a
    :class:`PendulumScenario`."""
    from switchpot.models.wheeled_pendulum import (
        WHEELED_PENDULUM_TABLE_4_1,
        WheeledPendulumParameters,
    )
    from switchpot.vehicles.wheeled_pendulum import BUBBLE_GAINS, PositionGains
    from switchpot.vehicles.wheeled_pendulum.navigation import CrossingSettings

    check.keys(
        source,
        "",
        data,
        {"kind", "name", "start", "goal", "map", "pendulum", "gains", "vehicle", "plant"},
        ("start", "goal", "map"),
    )
    start = check.vector(source, "start", data["start"], 2)
    goal = check.vector(source, "goal", data["goal"], 2)
    scene = tables.map_2d(source, "map", data["map"])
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


def _run(
    scenario: PendulumScenario, out: Path, *, gif: bool, progress: bool, sampled: bool | None
) -> dict[str, Any]:
    from switchpot.vehicles.wheeled_pendulum.jobs import run_crossing

    return run_crossing(
        scenario.name,
        scenario.scene,
        scenario.start,
        scenario.goal,
        out,
        settings=scenario.settings,
        parameters=scenario.vehicle,
        plant=dict(scenario.plant),
        gains=scenario.gains,
        gif=gif,
        source=scenario.source,
    )


def _builtin(name: str):
    def run(out: Path, *, gif: bool = False, sampled: bool = False) -> dict[str, Any]:
        from switchpot.vehicles.wheeled_pendulum.jobs import run_iwp_scenario

        return run_iwp_scenario(name, out, gif=gif)

    return run


def _figures(name: str):
    def run(out: Path) -> dict[str, Any]:
        from switchpot.vehicles.wheeled_pendulum.jobs import run_iwp_scenario

        return run_iwp_scenario(name, out / f"ch4_{name}")

    return run


KIND = Kind(
    name="wheeled_pendulum",
    scenario_type=PendulumScenario,
    read=read,
    run=_run,
    builtins=(
        Builtin(
            "iwp-velocity",
            "Figs. 4.2-4.4: the velocity controller's gain study",
            run=_builtin("iwp-velocity"),
            animates=False,
        ),
        Builtin(
            "iwp-position",
            "Figs. 4.5, 4.6: the position controller inside one bubble",
            run=_builtin("iwp-position"),
            animates=False,
        ),
        Builtin(
            "iwp-maze",
            "the pendulum crosses the default maze along bubbles",
            run=_builtin("iwp-maze"),
        ),
    ),
    figure_sets={
        "fig4_2-4_4": _figures("iwp-velocity"),
        "fig4_5-4_6": _figures("iwp-position"),
        "ch4_maze": _figures("iwp-maze"),
    },
    tables=(
        Table(
            "start",
            "The start ``[x, y]`` [m]; the robot starts at rest.",
            required=True,
            schema=numbers(2),
        ),
        Table("goal", "The goal ``[x, y]`` [m].", required=True, schema=numbers(2)),
        tables.MAP_2D,
        Table(
            "[pendulum]",
            "How the map is planned and crossed.",
            fills="switchpot.vehicles.wheeled_pendulum.navigation:CrossingSettings",
        ),
        Table(
            "[gains]",
            "The position controller's gains (default ``BUBBLE_GAINS``).",
            fills="switchpot.vehicles.wheeled_pendulum:PositionGains",
            base="switchpot.vehicles.wheeled_pendulum:BUBBLE_GAINS",
        ),
        Table(
            "[vehicle]",
            "The physical constants of the controller's model (default Table 4.1).",
            fills="switchpot.models.wheeled_pendulum:WheeledPendulumParameters",
            base="switchpot.models.wheeled_pendulum:WHEELED_PENDULUM_TABLE_4_1",
        ),
        Table(
            "[plant]",
            "The same fields as ``[vehicle]`` for the physical pendulum, where they differ "
            "(model mismatch; default: ``[vehicle]``'s values).",
            schema={"type": "object"},
        ),
    ),
    example="""\
kind = "wheeled_pendulum"
start = [0.6, 0.6]               # x [m], y [m]; the robot starts at rest
goal = [5.4, 0.6]

[map]
bounds = [[0.0, 0.0], [6.0, 1.2]]

[pendulum]
duration = 200.0

[plant]
Iyy = 1.914
""",
)
