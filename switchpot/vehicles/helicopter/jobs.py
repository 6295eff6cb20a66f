"""The helicopter runs that write files: the built-in scenarios ``heli-bubble``, ``heli-path`` and
scenario files of kind ``helicopter``.

Each plans and flies with :mod:`switchpot.vehicles.helicopter.flight`, certifies with
:mod:`switchpot.vehicles.helicopter.certificate`, then draws with
:mod:`switchpot.vehicles.helicopter.plots` and writes the figures and ``summary.json``; the
controller itself writes nothing and imports no plotting.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import (
    HelicopterControlError,
    shown,
)
from switchpot.geometry import Scene
from switchpot.summary import fields_of, write_summary
from switchpot.vehicles.helicopter.certificate import certificate
from switchpot.vehicles.helicopter.control import HelicopterController, controller_for
from switchpot.vehicles.helicopter.flight import (
    HeliPath,
    HeliPathSettings,
    default_path_problem,
    fly_bubble,
    fly_path,
    plan_heli_path,
)
from switchpot.vehicles.helicopter.gains import HeliControlParameters
from switchpot.vehicles.helicopter.simulation import HeliRun

#: Scenario names understood by :func:`run_heli_scenario`.
SCENARIOS = ("heli-bubble", "heli-path")


def run_heli_path(
    name: str,
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    out_dir: Path,
    *,
    sampled: bool = False,
    settings: HeliPathSettings = HeliPathSettings(),  # noqa: B008 (frozen, immutable)
    params: HeliControlParameters | None = None,
    compiled: CompiledModel | None = None,
    gif: bool = False,
    source: str = "built-in",
) -> dict[str, Any]:
    """Plan a 3-D path through ``scene``, fly it, certify it, write figures and ``summary.json``.

    Parameters
    ----------
    name : str
        Scenario name (in the summary).
    scene : Scene
        3-D obstacles, z-up map coordinates [m].
    start, goal : array_like, shape (3,)
        Map points [m]; the vehicle starts in hover at rest.
    out_dir : pathlib.Path
        As :func:`run_heli_scenario` (``path3d.png`` included).
    sampled : bool, optional
        LLC every ``dTl``, HLC every ``dTh``, inputs held, instead of continuous.
    settings : HeliPathSettings, optional
    params : HeliControlParameters, optional
        Table 5.1 by default; ``params.Rb`` also caps the planned radii.
    compiled : CompiledModel, optional
        The compiled helicopter (default parameters when omitted).
    gif : bool, optional
        Also write an animation.
    source : str, optional
        A file path or ``"built-in"``, for the summary.

    Returns
    -------
    dict
        As :func:`run_heli_scenario`, with ``source``, ``plan`` and ``path_settings``.

    Raises
    ------
    SwitchpotError
        No path (:class:`UnreachableGoalError`), ``kt`` above (5.42) for the smallest bubble
        (:class:`HeliGainError`), a non-3-D scene.
    """
    from switchpot import codegen, models
    tic = time.perf_counter()
    params = params or HeliControlParameters()
    ctrl = controller_for(compiled or codegen.compile(models.get("helicopter")), params)
    path = plan_heli_path(scene, start, goal, Rb=params.Rb, **settings.plan())
    run = fly_path(ctrl, path, sampled=sampled, **settings.flight())
    extra = {"source": source, "path_settings": fields_of(settings)}
    return _write_flight(name, ctrl, run, path, Path(out_dir), sampled, gif, tic, extra)


def _write_flight(
    name: str,
    ctrl: HelicopterController,
    run: HeliRun,
    path: HeliPath | None,
    out: Path,
    sampled: bool,
    gif: bool,
    tic: float,
    extra: dict[str, Any],
) -> dict[str, Any]:
    """The figures and summary of a finished flight (the runs are done before anything is
    written, so a refused scenario leaves ``out`` untouched)."""
    from switchpot.outputs import save_figure
    from switchpot.vehicles.helicopter import plots as plots_heli

    def _save(fig, target: Path) -> str:
        return str(save_figure(fig, target))

    total = time.perf_counter() - tic
    info: dict[str, Any] = {
        "scenario": name,
        "mode": "sampled" if sampled else "continuous",
        "certificate": certificate(run, path),
        "setup_time_s": max(total - run.wall_time, 0.0),
        "simulated_time_s": float(run.t[-1]),
        "wall_time_s": float(run.wall_time),
        "real_time_factor": float(run.real_time_factor),
        "parameters": fields_of(ctrl.params),
        **extra,
    }
    files = [
        _save(plots_heli.plot_states(run), out / "states.png"),
        _save(plots_heli.plot_inputs(run), out / "inputs.png"),
        _save(plots_heli.plot_lyapunov(run), out / "lyapunov.png"),
    ]
    if path is not None:
        info["plan"] = {
            "planner_bubbles": len(path.raw),
            "bubbles": len(path),
            "auxiliary": int(sum(b.auxiliary for b in path.chain)),
            "min_radius_m": float(path.radii.min()),
            "max_radius_m": float(path.radii.max()),
            "length_m": path.chain.length(),
        }
        files.append(_save(plots_heli.plot_path_3d(path, run), out / "path3d.png"))
    if gif:
        with tempfile.TemporaryDirectory(dir=out) as tmp:
            made = plots_heli.animate_flight(run, Path(tmp) / "flight.gif", path=path)
            os.replace(made, out / "flight.gif")
        files.append(str(out / "flight.gif"))
    files += [str(f) for f in run.write_trajectory(out)]
    info["files"] = files + [str(out / "summary.json")]
    return write_summary(out, info)


def run_heli_scenario(
    name: str, out_dir: Path, *, sampled: bool = False, gif: bool = False
) -> dict[str, Any]:
    """Run ``heli-bubble`` (Fig. 5.4) or ``heli-path`` (Figs. 5.5-5.7); write figures and JSON.

    ``heli-path`` is :func:`run_heli_path` on :func:`default_path_problem` with a goal yaw of
    10 deg (the code path of the ``kind = "helicopter"`` scenario files).

    Parameters
    ----------
    name : str
        One of :data:`SCENARIOS`.
    out_dir : pathlib.Path
        Folder for ``states.png``, ``inputs.png``, ``lyapunov.png`` (and ``path3d.png`` for the
        path), ``summary.json`` and optionally ``flight.gif``.
    sampled : bool, optional
        LLC every ``dTl``, HLC every ``dTh``, inputs held (Fig. 5.7) instead of continuous.
    gif : bool, optional
        Also write an animation of the flight.

    Returns
    -------
    dict
        JSON-able summary: scenario, mode, :func:`certificate`, the plan's size, timings and
        the files written.

    Raises
    ------
    SwitchpotError
        Unknown scenario name (and whatever the planner or controllers raise on bad input).
    """
    from switchpot import codegen, models
    if name not in SCENARIOS:
        raise HelicopterControlError(
            f"unknown helicopter scenario {shown(name)}; choose one of {list(SCENARIOS)}."
        )
    if name == "heli-path":
        scene, start, goal = default_path_problem()
        return run_heli_path(
            name, scene, start, goal, out_dir, sampled=sampled, gif=gif,
            settings=HeliPathSettings(goal_yaw=math.radians(10.0)),
        )  # fmt: skip
    tic = time.perf_counter()
    ctrl = controller_for(codegen.compile(models.get("helicopter")))
    run = fly_bubble(ctrl, sampled=sampled)
    return _write_flight(name, ctrl, run, None, Path(out_dir), sampled, gif, tic, {})
