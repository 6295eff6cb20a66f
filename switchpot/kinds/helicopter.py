"""``kind = "helicopter"``: the helicopter of Ch. 5 flying a 3-D path of bubbles (z up), with
continuous or sampled control loops; the built-ins ``heli-bubble`` (Fig. 5.4) and ``heli-path``
(Figs. 5.5-5.7).

Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`); the run is
:func:`switchpot.vehicles.helicopter.jobs.run_heli_path`.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from switchpot import scenario_fields as check
from switchpot.geometry import Scene
from switchpot.kinds import tables
from switchpot.kinds.kind import Builtin, Kind, Table, numbers

if TYPE_CHECKING:
    from switchpot.models.helicopter import HelicopterParameters
    from switchpot.vehicles.helicopter import HeliControlParameters, HeliPathSettings

__all__ = ["KIND", "HelicopterScenario"]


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


def read(source: str, data: dict, name: str) -> HelicopterScenario:
    """A helicopter file's table (see :mod:`switchpot.scenario`) as a
    :class:`HelicopterScenario`."""
    from switchpot.models.helicopter import HELICOPTER_TABLE_5_1, HelicopterParameters
    from switchpot.vehicles.helicopter import HeliControlParameters, HeliPathSettings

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
    scene = tables.map_3d(source, "map", data["map"])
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


def _run(
    scenario: HelicopterScenario, out: Path, *, gif: bool, progress: bool, sampled: bool | None
) -> dict[str, Any]:
    from switchpot import codegen
    from switchpot.vehicles.helicopter.jobs import run_heli_path

    return run_heli_path(
        scenario.name,
        scenario.scene,
        scenario.start,
        scenario.goal,
        out,
        sampled=scenario.sampled if sampled is None else sampled,
        settings=scenario.settings,
        params=scenario.control,
        compiled=codegen.compile_named("helicopter", **scenario.vehicle.as_dict()),
        gif=gif,
        source=scenario.source,
    )


def _builtin(name: str):
    def run(out: Path, *, gif: bool = False, sampled: bool = False) -> dict[str, Any]:
        from switchpot.vehicles.helicopter.jobs import run_heli_scenario

        options = {"gif": gif}
        if sampled:
            options["sampled"] = True
        return run_heli_scenario(name, out, **options)

    return run


def _figures(name: str, sampled: bool):
    def run(out: Path) -> dict[str, Any]:
        from switchpot.vehicles.helicopter.jobs import run_heli_scenario

        folder = f"ch5_{name}" + ("_sampled" if sampled else "")
        return run_heli_scenario(name, out / folder, sampled=sampled)

    return run


def _trim(out: Path) -> dict[str, Any]:
    """Table 5.1: the hover trim."""
    from switchpot import codegen
    from switchpot.vehicles.helicopter import hover_trim

    trim = hover_trim(codegen.compile_named("helicopter"))
    return {
        "Tm_N": trim.Tm,
        "Tt_N": trim.Tt,
        "a_deg": math.degrees(trim.a),
        "b_deg": math.degrees(trim.b),
        "roll_deg": math.degrees(trim.roll),
        "pitch_deg": math.degrees(trim.pitch),
    }


KIND = Kind(
    name="helicopter",
    scenario_type=HelicopterScenario,
    read=read,
    run=_run,
    builtins=(
        Builtin(
            "heli-bubble",
            "Fig. 5.4: the helicopter flies to the centre of one bubble",
            run=_builtin("heli-bubble"),
            sampled=True,
        ),
        Builtin(
            "heli-path",
            "Figs. 5.5-5.7: the helicopter flies a 3-D path of bubbles",
            run=_builtin("heli-path"),
            sampled=True,
        ),
    ),
    figure_sets={
        "table5_1_trim": _trim,
        "fig5_4": _figures("heli-bubble", sampled=False),
        "fig5_5-5_6": _figures("heli-path", sampled=False),
        "fig5_5b-5_7": _figures("heli-path", sampled=True),
    },
    sampled=True,
    tables=(
        Table(
            "start",
            "The start ``[x, y, z]`` [m] (map coordinates, z up).",
            required=True,
            schema=numbers(3),
        ),
        Table("goal", "The goal ``[x, y, z]`` [m].", required=True, schema=numbers(3)),
        Table(
            "sampled",
            "``true``: the LLC runs every ``dTl`` and the HLC every ``dTh``, inputs held "
            "(default ``false``: continuous; ``--sampled`` overrides it).",
            schema={"type": "boolean"},
        ),
        tables.MAP_3D,
        tables.MAP_TERRAIN,
        Table(
            "[helicopter]",
            "How the path is planned and flown.",
            fills="switchpot.vehicles.helicopter:HeliPathSettings",
        ),
        Table(
            "[control]",
            "Control gains and sample times (default Table 5.1).",
            fills="switchpot.vehicles.helicopter:HeliControlParameters",
        ),
        Table(
            "[vehicle]",
            "The physical constants (default Table 5.1).",
            fills="switchpot.models.helicopter:HelicopterParameters",
            base="switchpot.models.helicopter:HELICOPTER_TABLE_5_1",
        ),
    ),
    example="""\
kind = "helicopter"
start = [2.0, 2.0, 3.0]          # x, y, z [m] (map coordinates, z up)
goal = [10.0, 8.0, 3.0]
sampled = false

[map]
bounds = [[0.0, 0.0, 0.0], [12.0, 10.0, 6.0]]
spheres = [[6.0, 5.0, 3.0, 1.2]]             # x, y, z, r
segments = [[4.0, 0.0, 0.0, 4.0, 0.0, 6.0]]  # x1, y1, z1, x2, y2, z2
triangles = [[0, 0, 0, 12, 0, 0, 0, 10, 0]]  # the three vertices, 9 numbers

[map.terrain]
cells = 6
""",
)
