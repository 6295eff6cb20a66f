"""``kind = "kinematic"``: the kinematic unicycle of the end of Sec. 3.5.1, controller (3.26)
switched on geometric feasibility with the speed suprema (3.29); the built-in ``kinematic`` (the
default maze).

Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`); the run is
:func:`switchpot.vehicles.unicycle.jobs.run_kinematic_problem`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from switchpot import scenario_fields as check
from switchpot.geometry import Scene
from switchpot.kinds import tables
from switchpot.kinds.kind import Builtin, Kind, Table
from switchpot.models.unicycle import UnicycleParameters
from switchpot.vehicles.unicycle import NavigationSettings, UnicycleControlParameters

if TYPE_CHECKING:
    from switchpot.vehicles.unicycle.kinematic import KinematicSettings

__all__ = ["KIND", "KinematicScenario"]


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


def _fixed_bubbles() -> NavigationSettings:
    """The ``[simulation]`` defaults of a kinematic file: fixed bubbles."""
    return NavigationSettings(bubble_size="fixed")


def read(source: str, data: dict, name: str) -> KinematicScenario:
    """A kinematic file's table (see :mod:`switchpot.scenario`) as a :class:`KinematicScenario`."""
    from switchpot.vehicles.unicycle.kinematic import KinematicSettings

    common = tables.unicycle_run(
        source,
        data,
        {"kinematic"},
        _fixed_bubbles(),
        # its speed suprema (3.29) are computed per bubble radius; adaptive sizes are untried
        exclude={"bubble_size": "the kinematic navigator uses fixed bubbles"},
        extra={"bubble_size": "fixed"},
    )
    limits = check.table(
        source, "kinematic", data.get("kinematic", {}), KinematicSettings, KinematicSettings()
    )
    return KinematicScenario(name, *common, limits, source)


def _run(
    scenario: KinematicScenario, out: Path, *, gif: bool, progress: bool, sampled: bool | None
) -> dict[str, Any]:
    from switchpot import codegen
    from switchpot.vehicles.unicycle.jobs import run_kinematic_problem

    return run_kinematic_problem(
        scenario.name,
        scenario.scene,
        scenario.start,
        scenario.goal,
        out,
        parameters=scenario.control,
        settings=scenario.settings,
        limits=scenario.limits,
        model=codegen.compile_named("unicycle", **scenario.vehicle.as_dict()),
        source=scenario.source,
    )


def _builtin(out: Path, *, gif: bool = False, sampled: bool = False) -> dict[str, Any]:
    from switchpot.vehicles.unicycle.jobs import run_experiment_scenario

    return run_experiment_scenario("kinematic", out, gif=gif)


def _figures(out: Path) -> dict[str, Any]:
    """Sec. 3.5.1: the kinematic unicycle in the default maze."""
    from switchpot.vehicles.unicycle.jobs import run_experiment_scenario

    return run_experiment_scenario("kinematic", out / "fig3_8-10_kinematic")


KIND = Kind(
    name="kinematic",
    scenario_type=KinematicScenario,
    read=read,
    run=_run,
    builtins=(
        Builtin(
            "kinematic",
            "the kinematic unicycle (3.26) in the default maze (end of Sec. 3.5.1)",
            run=_builtin,
            animates=False,
        ),
    ),
    figure_sets={"sec3_5_kinematic": _figures},
    animates=False,
    tables=(
        tables.START_POSE,
        tables.GOAL_POSE,
        tables.MAP_2D,
        Table(
            "[kinematic]",
            "The speed limits (3.29).",
            fills="switchpot.vehicles.unicycle.kinematic:KinematicSettings",
        ),
        tables.VEHICLE,
        tables.CONTROL,
        Table(
            "[simulation]",
            "As for navigation, but the bubbles are fixed (the speed suprema (3.29) are computed "
            "per bubble radius; adaptive sizes are untried).",
            fills="switchpot.navigation.settings:NavigationSettings",
            base=_fixed_bubbles,
            exclude=("bubble_size",),
        ),
    ),
    example="""\
kind = "kinematic"
start = [0.8, 0.8, 0.0]          # x [m], y [m], theta [rad]
goal = [5.2, 3.2, 1.5708]

[map]
bounds = [[0.0, 0.0], [6.0, 4.0]]

[kinematic]
v_max = 0.12
""",
)
