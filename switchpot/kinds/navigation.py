"""``kind = "navigation"``: the unicycle of Ch. 3 crossing a map with switched bounded
potentials (Alg. 3.5.1), the default kind; the built-in ``maze`` (Fig. 3.6).

:func:`navigate` plans and simulates a :class:`Scenario`; :func:`run_unicycle_scenario` also
certifies it and writes ``map.png`` (Fig. 3.6a), ``limits.png`` (Fig. 3.6b) and
``summary.json``. Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`).

Outputs are written atomically, and every output is rendered before any is written, so a run
that fails (bad input, a diverged simulation, a plotting error) writes nothing at all.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from switchpot.geometry import Scene
from switchpot.kinds import tables
from switchpot.kinds.kind import Builtin, Kind
from switchpot.maps import default_maze
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1, UnicycleParameters
from switchpot.outputs import figure_png, remove_stale_staging, staging_prefix
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationResult,
    NavigationSettings,
    UnicycleControlParameters,
    UnicycleNavigator,
)

__all__ = ["KIND", "Scenario", "default_scenario", "navigate", "run_unicycle_scenario", "summary"]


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


def default_scenario() -> Scenario:
    """The built-in maze (like Fig. 3.6) with Table 3.1; the goal heading is +y."""
    problem = default_maze()
    return Scenario(
        name="maze",
        scene=problem.scene,
        start=np.array([*problem.start, 0.0]),
        goal=np.array([*problem.goal, math.pi / 2]),
    )



def navigate(scenario: Scenario, *, progress: bool = False) -> NavigationResult:
    """Plan and simulate ``scenario``; returns the :class:`NavigationResult`."""
    from switchpot import codegen, models

    compiled = codegen.compile(models.get("unicycle", **scenario.vehicle.as_dict()))
    navigator = UnicycleNavigator(compiled, scenario.scene, scenario.control, scenario.settings)
    return navigator.run(scenario.start, scenario.goal, progress=progress)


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
    }


def run_unicycle_scenario(
    scenario: Scenario, out_dir: str | Path, *, gif: bool = False, progress: bool = False
) -> dict[str, Any]:
    """Plan, navigate and write ``map.png`` (Fig. 3.6a), ``limits.png`` (Fig. 3.6b),
    ``summary.json`` and optionally ``navigation.gif`` into ``out_dir``.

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
    outputs = {
        "map.png": figure_png(plots.plot_navigation_map(scenario.scene, result)),
        "limits.png": figure_png(plots.plot_limits(result)),
    }
    names = [*outputs, *(["navigation.gif"] if gif else []), "summary.json"]
    info["files"] = [str(out / name) for name in names]
    outputs["summary.json"] = json.dumps(info, indent=2).encode()
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(out)
    with tempfile.TemporaryDirectory(prefix=staging_prefix(), dir=out) as tmp:
        staged = Path(tmp)
        if gif:  # the animation writes a file itself: stage it next to the others
            plots.animate_navigation(scenario.scene, result, staged / "navigation.gif")
        for name, data in outputs.items():
            (staged / name).write_bytes(data)  # plain open(): the usual permissions
        for name in names:
            os.replace(staged / name, out / name)
    if not gif:
        # an animation of an earlier run would pass for this run's
        (out / "navigation.gif").unlink(missing_ok=True)
    return info


def read(source: str, data: dict, name: str) -> Scenario:
    """A navigation file's table (see :mod:`switchpot.scenario`) as a :class:`Scenario`."""
    return Scenario(name, *tables.unicycle_run(source, data, set(), NavigationSettings()), source)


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
        "chi_m_A": unicycle_chi_m("A").value,
        "chi_m_B": unicycle_chi_m("B").value,
        "chi_m_B_last": unicycle_chi_m("B", R=P.R_last).value,
        "table_3_2": {"A": [a.v_s, a.w_s], "B": [b.v_s, b.w_s]},
    }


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
    figure_sets={"fig3_2_table3_2": _chi_figures, "fig3_6": _maze_figures},
    tables=(
        tables.START_POSE,
        tables.GOAL_POSE,
        tables.MAP_2D,
        tables.VEHICLE,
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
