"""The inverted-wheeled-pendulum scenarios ``iwp-velocity``, ``iwp-position`` and ``iwp-maze``.

:func:`run_iwp_scenario` runs one, writes its PNG figures (and optionally a GIF) to a folder and
returns a JSON-able summary: for every run the largest ``|alpha|`` against ``alpha_m``, the final
errors, settling times, simulated and wall-clock times and the real-time factor (simulated time
per second of the compiled loop, construction excluded).

* ``iwp-velocity``: Fig. 4.3 (stop from 1 m/s at 10 deg pitch, ``theta_d = pi/6``, ``alpha_m =
  20`` deg, ``cz = R`` and ``3R``), Fig. 4.4 (step to 7 m/s, ``alpha_m = 20`` and 45 deg), and
  Fig. 4.2 (``f_ss`` for ``cz`` from ``-0.75 R`` to ``10 R``).
* ``iwp-position``: position control to the origin from five initial positions and headings
  (two moving), then the in-place rotation to heading 0 (Fig. 4.6 style), and Fig. 4.5.
* ``iwp-maze``: the default maze (:func:`switchpot.maps.default_maze`) planned with a robot
  radius of :data:`MAZE_ROBOT_RADIUS` = 0.3 m (the wheel track ``2 b = 0.4 m`` and wheel
  diameter ``2 R = 0.5 m`` give a footprint of half-diagonal ``sqrt(0.2^2 + 0.25^2) = 0.32 m``,
  rounded down because the pitch-bounded body leans at most ``cz sin(alpha_m) = 8.6`` cm), crossed
  by the bubble-chain controller with ``alpha_m = 20`` deg.

``iwp-maze`` is one instance of :func:`run_crossing` (plan a map, cross it along bubbles, certify,
write figures and ``summary.json``), which also runs the ``kind = "wheeled_pendulum"`` scenario
files (:mod:`switchpot.scenario`) with their own map and :class:`CrossingSettings`
(:mod:`~switchpot.vehicles.wheeled_pendulum.navigation`, with :data:`MAZE_ROBOT_RADIUS`). Apart from
the controllers because here runs are drawn (:mod:`~switchpot.vehicles.wheeled_pendulum.plots`) and
files written: no controller module imports this one (the CLI, :mod:`switchpot.runner` and
:mod:`switchpot.figures` do).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from switchpot.certificates import Check, as_table
from switchpot.errors import UnknownScenarioError, shown
from switchpot.geometry import Scene
from switchpot.maps import default_maze
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1, WheeledPendulumParameters
from switchpot.planner import plan_bubbles
from switchpot.potentials import wrap_angle
from switchpot.summary import overrides_of, write_summary
from switchpot.vehicles.wheeled_pendulum import plots as plots_iwp
from switchpot.vehicles.wheeled_pendulum.control import THETA, V, compiled_pendulum, fss_slope
from switchpot.vehicles.wheeled_pendulum.gains import (
    BUBBLE_GAINS,
    PositionGains,
    VelocityGains,
    position_time_scales,
    velocity_time_scales,
)
from switchpot.vehicles.wheeled_pendulum.navigation import (
    MAZE_ROBOT_RADIUS,
    CrossingSettings,
    simulate_bubble_chain,
)
from switchpot.vehicles.wheeled_pendulum.simulation import (
    PendulumRun,
    simulate_position,
    simulate_velocity,
)

# MAZE_ROBOT_RADIUS and CrossingSettings are defined in .navigation (the crossing's defaults) and
# listed here too, beside the runs they configure.
__all__ = [
    "MAZE_ROBOT_RADIUS",
    "SCENARIOS",
    "CrossingSettings",
    "run_crossing",
    "run_iwp_scenario",
]

#: Initial states of the ``iwp-position`` scenario: ``[xo, yo, theta, alpha, alphadot, v,
#: thetadot]``; the target is the origin with heading 0.
POSITION_STARTS = {
    "(2, 1), heading 0": [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "(-3, 0.5), heading 1": [-3.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0],
    "(0, -2), heading 2.5, v 0.8": [0.0, -2.0, 2.5, 0.0, 0.0, 0.8, 0.0],
    "(1, 1), heading -2, v -0.5, turning": [1.0, 1.0, -2.0, 0.05, 0.0, -0.5, 0.3],
    "(5, -4), heading 0": [5.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}


def _save(fig, out_dir: Path, name: str, written: list[str]) -> None:
    from switchpot.outputs import save_figure

    # atomic (an interrupted run leaves no half-written figure), in the run's --format
    written.append(str(save_figure(fig, out_dir / name, dpi=120)))


def _seconds(value: float) -> float | None:
    """A time for JSON: ``None`` when it never happened (``inf``)."""
    return round(value, 3) if math.isfinite(value) else None


def _done(run: PendulumRun) -> bool:
    return any(what.startswith("done") for _, what in run.events)


def _pitch_check(run: PendulumRun) -> Check:
    return Check(
        "pitch",
        round(math.degrees(run.max_abs_alpha), 4),
        round(math.degrees(run.alpha_m), 4),
        bool(run.max_abs_alpha <= run.alpha_m),
        "deg",
        "max |alpha| <= alpha_m: the pitch bound held",
    )


def _run_summary(run: PendulumRun) -> dict:
    return {
        "max_abs_alpha_deg": round(math.degrees(run.max_abs_alpha), 4),
        "alpha_m_deg": round(math.degrees(run.alpha_m), 4),
        "alpha_within_limit": bool(run.max_abs_alpha <= run.alpha_m),
        "max_abs_tau_Nm": round(float(np.abs(run.tau).max()), 3),
        "simulated_s": round(run.duration, 3),
        "wall_s": round(run.wall_time_s, 4),
        "real_time_factor": round(run.real_time_factor, 1),
    }


def _gain_study_summary(run: PendulumRun) -> dict:
    """A gain study's run: its summary, certifying its pitch bound (containment in a bubble is
    the crossing's)."""
    return {**_run_summary(run), "certificate": as_table([_pitch_check(run)])}


def _velocity(out_dir: Path, written: list[str], runs_made: dict[str, PendulumRun]) -> dict:
    deg = math.radians
    runs, summary = {}, {}
    fig43 = {}
    for label, cz in (("cz = R", 0.25), ("cz = 3R", 0.75)):
        run = simulate_velocity(
            [0, 0, 0, deg(10), 0, 1.0, 0], 0.0, math.pi / 6, alpha_m=deg(20), duration=25.0,
            parameters=WHEELED_PENDULUM_TABLE_4_1.replace(cz=cz),
        )
        fig43[label] = run
        s = _gain_study_summary(run)
        s.update(
            final_speed=round(float(run.x[-1, V]), 6),
            final_heading_error=round(float(wrap_angle(run.x[-1, THETA] - math.pi / 6)), 6),
            speed_settling_2cm_s=_seconds(run.settling_time(run.x[:, V], 0.02)),
            heading_settling_1deg_s=_seconds(
                run.settling_time(wrap_angle(run.x[:, THETA] - math.pi / 6), deg(1))
            ),
        )
        summary[f"stop, {label}"] = s
        runs_made[f"stop, {label}"] = run
    runs.update(fig43)
    fig44 = {}
    for am in (20, 45):
        run = simulate_velocity(
            [0, 0, 0, 0, 0, 0, 0], 7.0, math.pi / 6, alpha_m=deg(am), duration=30.0
        )
        fig44[f"alpha_m = {am} deg"] = run
        s = _gain_study_summary(run)
        s.update(
            final_speed=round(float(run.x[-1, V]), 6),
            speed_settling_2pc_s=_seconds(run.settling_time(run.x[:, V] - 7.0, 0.14)),
        )
        summary[f"step to 7 m/s, alpha_m = {am} deg"] = s
        runs_made[f"step to 7 m/s, alpha_m = {am} deg"] = run
    compiled = compiled_pendulum()
    _save(plots_iwp.plot_fss_cz(compiled), out_dir, "iwp_fss_cz.png", written)
    _save(
        plots_iwp.plot_velocity_runs(
            fig43, v_d=0.0, theta_d=math.pi / 6, title="Stop command (Fig. 4.3)"
        ),
        out_dir, "iwp_velocity_stop.png", written,
    )
    _save(
        plots_iwp.plot_velocity_runs(
            fig44, v_d=7.0, theta_d=math.pi / 6, title="Step to 7 m/s (Fig. 4.4)"
        ),
        out_dir, "iwp_velocity_step.png", written,
    )
    return summary


def _position(out_dir: Path, written: list[str], runs_made: dict[str, PendulumRun]) -> dict:
    runs, summary = {}, {}
    for label, x0 in POSITION_STARTS.items():
        run = simulate_position(x0, (0.0, 0.0), 0.0, alpha_m=math.radians(20), duration=90.0)
        runs[label] = run
        s = _gain_study_summary(run)
        e = run.x[-1]
        s.update(
            final_position_error_m=round(float(math.hypot(e[0], e[1])), 6),
            final_heading_error_rad=round(float(wrap_angle(e[THETA])), 6),
            done=_done(run),
            events=len(run.events),
        )
        summary[label] = s
        runs_made[label] = run
    compiled = compiled_pendulum()
    alpha_max = PositionGains().alpha_margin * math.radians(20)
    _save(plots_iwp.plot_position_paths(runs), out_dir, "iwp_position_paths.png", written)
    _save(plots_iwp.plot_position_signals(runs), out_dir, "iwp_position_signals.png", written)
    _save(
        plots_iwp.plot_fss_thetadot(compiled, alpha_max=alpha_max),
        out_dir, "iwp_fss_thetadot.png", written,
    )
    return summary


def run_crossing(
    name: str,
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    out_dir: Path,
    *,
    settings: CrossingSettings = CrossingSettings(),  # noqa: B008 (frozen, immutable)
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: Mapping[str, float] | None = None,
    gains: PositionGains = BUBBLE_GAINS,
    gif: bool = False,
    source: str = "built-in",
    label: str = "crossing",
    stem: str = "crossing",
    where: str | None = None,
) -> dict[str, Any]:
    """Plan a 2-D map for the pendulum, cross it along bubbles, certify, write the outputs.

    Parameters
    ----------
    name : str
        Scenario name (in the summary and the map's title).
    scene : Scene
        2-D obstacles.
    start, goal : array_like, shape (2,)
        Positions [m]; the robot starts at rest.
    out_dir : pathlib.Path
        ``{stem}.png`` (plan, path, bubbles), ``{stem}_signals.png``, optionally ``{stem}.gif``,
        and ``summary.json`` go there (each written atomically).
    settings : CrossingSettings, optional
    parameters : WheeledPendulumParameters, optional
        The controller's model (Table 4.1 by default; another set is compiled once, cached).
    plant : mapping of str to float, optional
        Parameters of the physical pendulum that differ from the model (model mismatch).
    gains : PositionGains, optional
        Default :data:`~switchpot.vehicles.wheeled_pendulum.BUBBLE_GAINS`.
    gif : bool, optional
        Also write an animation.
    source : str, optional
        Where the scenario came from (a file path or ``"built-in"``), for the summary.
    label, stem, where : str, optional
        The run's key in ``runs``, the stem of the figure files, and what the map's title says
        the robot went through (default: the scenario's name).

    Returns
    -------
    dict
        JSON-able: ``scenario``, ``source``, ``runs`` (``{label: ...}``: ``max_abs_alpha_deg``,
        ``reached_goal``, ``min_clearance_m``, ``min_containment_margin_m`` ...),
        ``certificate`` (``goal_reached``, ``alpha_within_limit``, ``collision_free``,
        ``contained`` and ``holds``, all of them), ``time_scales`` (Sec. 2.4's separation of
        ``gains``: :func:`~switchpot.vehicles.wheeled_pendulum.gains.position_time_scales`, not
        part of the certificate), ``figures``, ``files`` (figures and ``summary.json``),
        ``total_s``.

    Raises
    ------
    SwitchpotError
        No plan (:class:`~switchpot.errors.NoPathError`...), a start not certified in any
        bubble (:class:`~switchpot.errors.InfeasibleGainError`), a bad model.
    """

    s = settings
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    # plan and run before anything is written: a refused scenario leaves the folder untouched
    chain = plan_bubbles(scene, start, goal, s.robot_radius, samples=s.plan_samples,
                         seed=s.plan_seed)  # fmt: skip
    plan_s = time.perf_counter() - t0
    run = simulate_bubble_chain(
        chain, scene, gains=gains, parameters=parameters, plant=dict(plant) if plant else None,
        **s.simulation(),
    )  # fmt: skip
    summary = _run_summary(run)
    e = run.x[-1]
    clearance = float(run.monitor["clearance"].min())
    containment = float(run.monitor["containment"].min())
    summary.update(
        robot_radius_m=s.robot_radius,
        plan_bubbles=len(chain),
        plan_length_m=round(chain.length(), 3),
        plan_s=round(plan_s, 4),
        final_goal_error_m=round(float(np.hypot(*(e[:2] - np.asarray(goal, float)))), 6),
        reached_goal=_done(run),
        min_clearance_m=round(clearance, 4),
        collision_free=bool(clearance > s.robot_radius),
        min_containment_margin_m=round(containment, 4),
        max_speed_m_per_s=round(float(np.abs(run.x[:, V]).max()), 4),
    )
    checks = (
        Check("goal", summary["final_goal_error_m"], None, summary["reached_goal"], "m",
              "the pendulum settled at the goal (position error shown)"),
        _pitch_check(run),
        Check("collision", summary["min_clearance_m"], s.robot_radius,
              summary["collision_free"], "m",
              "the robot's disc never touched an obstacle (centre clearance > radius)"),
        # the robot's centre stayed in its active bubble at every sample
        Check("left_bubble", summary["min_containment_margin_m"], 0.0, bool(containment >= 0.0),
              "m", "the centre never left its active bubble (margin >= 0)"),
    )  # fmt: skip
    certificate = as_table(
        checks,
        goal_reached=summary["reached_goal"],
        alpha_within_limit=summary["alpha_within_limit"],
        collision_free=summary["collision_free"],
        contained=bool(containment >= 0.0),
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[str] = []
    _save(
        plots_iwp.plot_maze(scene, chain, run, robot_radius=s.robot_radius,
                            where=where or f"'{name}'"),
        out_dir, f"{stem}.png", written,
    )  # fmt: skip
    _save(
        plots_iwp.plot_maze_signals(run, robot_radius=s.robot_radius),
        out_dir, f"{stem}_signals.png", written,
    )  # fmt: skip
    if gif:
        path = plots_iwp.animate_maze(
            scene, chain, run, out_dir / f"{stem}.gif", robot_radius=s.robot_radius
        )
        written.append(str(path))
    trajectory = [str(path) for path in run.write_trajectory(out_dir)]
    info = {
        "scenario": name,
        "source": source,
        "runs": {label: summary},
        "certificate": certificate,
        # Sec. 2.4's separation of the two levels (a statement about the gains, beside the
        # certificate's checks of the run)
        "time_scales": position_time_scales(gains).report(),
        "plant": overrides_of(WheeledPendulumParameters, plant or {}),
        "figures": written,
        "files": [*written, *trajectory, str(out_dir / "summary.json")],
        "total_s": round(time.perf_counter() - t0, 3),
    }
    return write_summary(out_dir, info)


#: Scenario names accepted by :func:`run_iwp_scenario`.
SCENARIOS = ("iwp-velocity", "iwp-position", "iwp-maze")


def run_iwp_scenario(name: str, out_dir: Path, *, gif: bool = False) -> dict:
    """Run an inverted-wheeled-pendulum scenario, write its figures, return its summary.

    Parameters
    ----------
    name : str
        One of :data:`SCENARIOS`.
    out_dir : pathlib.Path
        Folder for the PNG (and GIF) files; created if missing.
    gif : bool, optional
        Also write an animation (``iwp-maze`` only; ignored otherwise).

    Returns
    -------
    dict
        JSON-able: ``scenario``, ``runs`` (per run: ``max_abs_alpha_deg``, ``alpha_m_deg``,
        ``alpha_within_limit``, final errors, settling times, ``real_time_factor`` ...),
        ``figures`` (paths written), ``files`` (the figures, ``trajectory.npz`` and
        ``trajectory.csv``: every run of the study stacked, its column ``run`` indexing
        ``trajectory_runs``), ``total_s`` (wall time including compilation), ``time_scales``
        (Sec. 2.4's separation of the study's default gains).
        ``iwp-maze`` is :func:`run_crossing` on the default maze: its summary also has
        ``certificate`` and ``files`` (it writes ``summary.json`` itself).

    Raises
    ------
    UnknownScenarioError
        ``name`` is not a scenario.
    """
    if name not in SCENARIOS:
        raise UnknownScenarioError(
            f"unknown scenario {shown(name)}; the pendulum scenarios are {', '.join(SCENARIOS)}."
        )
    out_dir = Path(out_dir)
    if name == "iwp-maze":
        scene, start, goal = default_maze()
        return run_crossing(
            name, scene, start, goal, out_dir, gif=gif, label="maze crossing", stem="iwp_maze",
            where="the maze",
        )  # fmt: skip
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[str] = []
    t0 = time.perf_counter()
    from switchpot.outputs import write_atomically
    from switchpot.results import UNITS, stacked_columns, trajectory_files

    made: dict[str, PendulumRun] = {}
    study = _velocity if name == "iwp-velocity" else _position
    runs = study(out_dir, written, made)
    # the study's runs in one long table: its column `run` indexes `trajectory_runs`
    trajectory = []
    units = {**UNITS, **PendulumRun.UNITS}
    for file, data in trajectory_files(stacked_columns(made), units).items():
        write_atomically(out_dir / file, data)
        trajectory.append(str(out_dir / file))
    summary = {
        "scenario": name,
        "runs": runs,
        "trajectory_runs": list(made),
        "figures": written,
        "files": [*written, *trajectory],
        "total_s": round(time.perf_counter() - t0, 3),
    }
    if name == "iwp-velocity":
        # Fig. 4.2 / (4.55): the slope of f_ss at alpha = 0 for Table 4.1 (cz = R)
        summary["fss_slope_m_s2_per_rad"] = fss_slope(compiled_pendulum())
    # Sec. 2.4's separation of the study's two levels, for its default gains (the velocity
    # controller's speed loop is (omega, zeta) whatever the model and alpha_m)
    summary["time_scales"] = (
        velocity_time_scales(VelocityGains(), summary["fss_slope_m_s2_per_rad"], math.radians(20))
        if name == "iwp-velocity"
        else position_time_scales(PositionGains())
    ).report()
    json.dumps(summary)  # fail here, not in the caller, if something is not JSON-able
    return summary
