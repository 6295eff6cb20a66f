"""The Sec. 3.6 runs that write files: the built-in scenarios ``experiment``, ``multi-robot``,
``kinematic`` and the scenario files of kinds ``experiment`` and ``kinematic``.

Each plans and simulates with :mod:`switchpot.vehicles.unicycle.experiment` (or
:mod:`switchpot.vehicles.unicycle.kinematic`), then draws with
:mod:`switchpot.vehicles.unicycle.experiment_plots` and writes the figures and ``summary.json``;
the simulation modules themselves write nothing and import no plotting.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import InvalidParameterError, shown
from switchpot.geometry import Scene
from switchpot.navigation.settings import NavigationSettings
from switchpot.results import trajectory_files
from switchpot.summary import fields_of, write_summary
from switchpot.vehicles.unicycle.experiment import (
    Experiment,
    ExperimentResult,
    ExperimentSettings,
    RobotTask,
    experiment_problem,
    multi_robot_problem,
)
from switchpot.vehicles.unicycle.experiment.results import FloatArray
from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1, UnicycleControlParameters

#: The physical robot's states in :attr:`RobotRun.x`.
PLANT_STATES = ("xc", "yc", "theta", "v", "thetadot")


def experiment_columns(result: ExperimentResult) -> dict[str, np.ndarray]:
    """The plant's trajectory of every robot, for ``trajectory.npz`` and ``trajectory.csv``.

    Parameters
    ----------
    result : ExperimentResult

    Returns
    -------
    dict of str to numpy.ndarray
        ``t`` (the plant samples, shared by the robots), then each robot's physical state
        ``xc, yc, theta, v, thetadot``; with several robots each name is prefixed by the
        robot's (``robot 1.xc``). The onboard torques live on another grid and are left out.
    """
    columns = {"t": np.asarray(result.t, dtype=float)}
    several = len(result.robots) > 1
    for robot in result.robots:
        for i, state in enumerate(PLANT_STATES):
            columns[f"{robot.name}.{state}" if several else state] = robot.x[:, i]
    return columns


def _summary(result: ExperimentResult) -> dict[str, Any]:
    return {
        "robots": [
            {
                "name": r.name,
                "reached": r.certificate.goal_reached,
                "certificate": r.certificate.as_dict(),
                "plan_bubbles": len(r.plan),
                "sensed_points": int(len(r.sensed_points())),
            }
            for r in result.robots
        ],
        "min_robot_distance_m": (result.min_robot_distance() if len(result.robots) > 1 else None),
        "simulated_time_s": float(result.t[-1]),
        "wall_time_s": result.wall_time,
        "real_time_factor": result.real_time_factor,
        "sample_period_s": result.settings.sample_period,
        "decision_period_s": result.settings.decision_period,
        "speed_time_constant_s": result.settings.speed_time_constant,
        "sensor": fields_of(result.settings.sensor),
        "faults": list(result.settings.faults.describe()),
        "injected_obstacle": _injected(result.injected_obstacle),
        "settings": fields_of(result.settings),
    }


def _injected(obstacle: tuple[float, FloatArray, float] | None) -> dict[str, Any] | None:
    if obstacle is None:
        return None
    time_s, centre, radius = obstacle
    return {
        "time_s": float(time_s),
        "centre_m": [float(c) for c in centre],
        "radius_m": float(radius),
    }


def run_experiment_problem(
    name: str,
    known: Scene,
    unknown: Scene | None,
    tasks: Sequence[RobotTask],
    out_dir: Path,
    *,
    parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    settings: ExperimentSettings | None = None,
    model: CompiledModel | None = None,
    gif: bool = False,
    source: str = "built-in",
) -> dict[str, Any]:
    """Run the Sec. 3.6 loop on one problem, write its figures and ``summary.json``.

    The built-in ``experiment`` and ``multi-robot`` scenarios and the ``kind = "experiment"``
    scenario files (:mod:`switchpot.scenario`) all run through here.

    Parameters
    ----------
    name : str
        Scenario name (in the summary).
    known, unknown : Scene, Scene or None
        As :class:`Experiment`.
    tasks : sequence of RobotTask
    out_dir : pathlib.Path
        ``map.png``, ``speeds.png`` (``separation.png`` for several robots, ``experiment.gif``
        with ``gif=True``) and ``summary.json`` go there; nothing is written before the run
        has finished.
    parameters : UnicycleControlParameters, optional
    settings : ExperimentSettings, optional
    model : CompiledModel, optional
        The compiled unicycle; the default-parameter one when omitted.
    gif : bool, optional
        Also write an animation.
    source : str, optional
        A file path or ``"built-in"``, for the summary.

    Returns
    -------
    dict
        JSON-able summary (also in ``summary.json``): ``robots`` (each with its
        :meth:`RobotCertificate.as_dict`), timings, ``faults``, ``settings``, ``files``.
    """
    from switchpot import codegen, models
    from switchpot.outputs import save_figure, write_atomically
    from switchpot.vehicles.unicycle import experiment_plots as plots

    out = Path(out_dir)
    model = model or codegen.compile(models.get("unicycle"))
    started = time.perf_counter()
    experiment = Experiment(model, known, unknown, parameters=parameters, settings=settings)
    result = experiment.run(tasks)
    info: dict[str, Any] = {"scenario": name, "source": source, **_summary(result)}
    files = [
        save_figure(plots.plot_experiment_map(result), out / "map.png"),
        save_figure(plots.plot_experiment_speeds(result), out / "speeds.png"),
    ]
    if len(result.robots) > 1:
        files.append(save_figure(plots.plot_robot_separation(result), out / "separation.png"))
    if gif:
        files.append(plots.animate_experiment(result, out / "experiment.gif"))
    for file, data in trajectory_files(experiment_columns(result)).items():
        write_atomically(out / file, data)
        files.append(out / file)
    info["total_time_s"] = time.perf_counter() - started
    info["files"] = [str(f) for f in files] + [str(out / "summary.json")]
    return write_summary(out, info)


def run_experiment_scenario(name: str, out_dir: Path, *, gif: bool = False) -> dict[str, Any]:
    """Run a built-in Sec. 3.5-3.6 scenario, write its figures and ``summary.json``.

    ``experiment`` and ``multi-robot`` are :func:`run_experiment_problem` on
    :func:`experiment_problem` and :func:`multi_robot_problem`.

    Parameters
    ----------
    name : {"experiment", "multi-robot", "kinematic"}
        ``experiment``: one robot, the default maze plus three unknown circles, the Sec. 3.6
        loop. ``multi-robot``: three robots with crossing routes avoiding each other by sensing
        (Figs. 3.9, 3.10). ``kinematic``: the default maze with the kinematic unicycle and
        controller (3.26) switched on geometric feasibility (end of Sec. 3.5.1).
    out_dir : pathlib.Path
        Created if needed; ``map.png``, ``speeds.png`` (and ``separation.png`` for several
        robots, ``experiment.gif`` with ``gif=True``) and ``summary.json`` go there.
    gif : bool, optional
        Also write an animation.

    Returns
    -------
    dict
        JSON-able summary (also in ``summary.json``), with ``files``.

    Raises
    ------
    InvalidParameterError
        Unknown scenario name.
    """
    from switchpot import codegen, models
    out = Path(out_dir)
    known_names = ("experiment", "multi-robot", "kinematic")
    if name not in known_names:
        raise InvalidParameterError(
            f"unknown experiment scenario {shown(name)}; choose one of {', '.join(known_names)}."
        )
    model = codegen.compile(models.get("unicycle"))
    if name == "experiment":
        known, unknown, task = experiment_problem()
        return run_experiment_problem(name, known, unknown, [task], out, model=model, gif=gif)
    if name == "multi-robot":
        known, tasks = multi_robot_problem()
        return run_experiment_problem(name, known, None, tasks, out, model=model, gif=gif)
    from switchpot.vehicles.unicycle.kinematic import kinematic_problem

    scene, start, goal = kinematic_problem()
    return run_kinematic_problem(name, scene, start, goal, out, model=model)


def run_kinematic_problem(
    name: str,
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    out_dir: Path,
    *,
    parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
    settings: NavigationSettings | None = None,
    limits: Any = None,
    model: CompiledModel | None = None,
    source: str = "built-in",
) -> dict[str, Any]:
    """Run the kinematic unicycle switched on geometric feasibility (end of Sec. 3.5.1), write
    ``map.png``, ``speeds.png`` and ``summary.json``.

    The built-in ``kinematic`` scenario and the ``kind = "kinematic"`` scenario files
    (:mod:`switchpot.scenario`) run through here.

    Parameters
    ----------
    name : str
        Scenario name (in the summary).
    scene : Scene
        2-D.
    start, goal : array_like, shape (3,)
        ``[x, y, theta]`` [m, m, rad].
    out_dir : pathlib.Path
        Nothing is written before the run has finished.
    parameters : UnicycleControlParameters, optional
    settings : NavigationSettings, optional
        Fixed bubbles (the default of
        :class:`~switchpot.vehicles.unicycle.kinematic.KinematicNavigator`).
    limits : KinematicSettings, optional
        The speed limits (3.29).
    model : CompiledModel, optional
        The compiled unicycle; the default-parameter one when omitted.
    source : str, optional
        A file path or ``"built-in"``, for the summary.

    Returns
    -------
    dict
        JSON-able summary (also in ``summary.json``), with ``certificate`` and ``files``.
    """
    from switchpot import codegen, models
    from switchpot.outputs import save_figure
    from switchpot.vehicles.unicycle import experiment_plots as plots
    from switchpot.vehicles.unicycle.kinematic import KinematicNavigator

    out = Path(out_dir)
    model = model or codegen.compile(models.get("unicycle"))
    started = time.perf_counter()
    navigator = KinematicNavigator(model, scene, parameters, settings=settings, limits=limits)
    result = navigator.run(start, goal)
    info: dict[str, Any] = {"scenario": name, "source": source, **result.summary()}
    files = [
        save_figure(plots.plot_kinematic_map(scene, result), out / "map.png"),
        save_figure(plots.plot_kinematic_speeds(result), out / "speeds.png"),
        *result.write_trajectory(out),
    ]
    info["total_time_s"] = time.perf_counter() - started
    info["files"] = [str(f) for f in files] + [str(out / "summary.json")]
    return write_summary(out, info)
