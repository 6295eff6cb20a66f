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
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from models.errors import SwitchpotError
from models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1
from switchpot.maps import default_maze
from switchpot.planner import plan_bubbles
from switchpot.potentials import wrap_angle
from switchpot.vehicles import wheeled_pendulum as iwp
from switchpot.vehicles import wheeled_pendulum_plots as plots_iwp

__all__ = ["MAZE_ROBOT_RADIUS", "SCENARIOS", "UnknownScenarioError", "run_iwp_scenario"]

#: Robot radius used to plan the maze for the pendulum [m] (see the module docstring).
MAZE_ROBOT_RADIUS = 0.3

#: Initial states of the ``iwp-position`` scenario: ``[xo, yo, theta, alpha, alphadot, v,
#: thetadot]``; the target is the origin with heading 0.
POSITION_STARTS = {
    "(2, 1), heading 0": [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "(-3, 0.5), heading 1": [-3.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0],
    "(0, -2), heading 2.5, v 0.8": [0.0, -2.0, 2.5, 0.0, 0.0, 0.8, 0.0],
    "(1, 1), heading -2, v -0.5, turning": [1.0, 1.0, -2.0, 0.05, 0.0, -0.5, 0.3],
    "(5, -4), heading 0": [5.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}


class UnknownScenarioError(SwitchpotError):
    """A scenario name that is not one of :data:`SCENARIOS`."""


def _save(fig, out_dir: Path, name: str, written: list[str]) -> None:
    path = out_dir / name
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(str(path))


def _seconds(value: float) -> float | None:
    """A time for JSON: ``None`` when it never happened (``inf``)."""
    return round(value, 3) if math.isfinite(value) else None


def _done(run: iwp.PendulumRun) -> bool:
    return any(what.startswith("done") for _, what in run.events)


def _run_summary(run: iwp.PendulumRun) -> dict:
    return {
        "max_abs_alpha_deg": round(math.degrees(run.max_abs_alpha), 4),
        "alpha_m_deg": round(math.degrees(run.alpha_m), 4),
        "alpha_within_limit": bool(run.max_abs_alpha <= run.alpha_m),
        "max_abs_tau_Nm": round(float(np.abs(run.tau).max()), 3),
        "simulated_s": round(run.duration, 3),
        "wall_s": round(run.wall_time_s, 4),
        "real_time_factor": round(run.real_time_factor, 1),
    }


def _velocity(out_dir: Path, written: list[str]) -> dict:
    deg = math.radians
    runs, summary = {}, {}
    fig43 = {}
    for label, cz in (("cz = R", 0.25), ("cz = 3R", 0.75)):
        run = iwp.simulate_velocity(
            [0, 0, 0, deg(10), 0, 1.0, 0], 0.0, math.pi / 6, alpha_m=deg(20), duration=25.0,
            parameters=WHEELED_PENDULUM_TABLE_4_1.replace(cz=cz),
        )
        fig43[label] = run
        s = _run_summary(run)
        s.update(
            final_speed=round(float(run.x[-1, iwp.V]), 6),
            final_heading_error=round(float(wrap_angle(run.x[-1, iwp.THETA] - math.pi / 6)), 6),
            speed_settling_s_2cm=_seconds(run.settling_time(run.x[:, iwp.V], 0.02)),
            heading_settling_s_1deg=_seconds(
                run.settling_time(wrap_angle(run.x[:, iwp.THETA] - math.pi / 6), deg(1))
            ),
        )
        summary[f"stop, {label}"] = s
    runs.update(fig43)
    fig44 = {}
    for am in (20, 45):
        run = iwp.simulate_velocity(
            [0, 0, 0, 0, 0, 0, 0], 7.0, math.pi / 6, alpha_m=deg(am), duration=30.0
        )
        fig44[f"alpha_m = {am} deg"] = run
        s = _run_summary(run)
        s.update(
            final_speed=round(float(run.x[-1, iwp.V]), 6),
            speed_settling_s_2pc=_seconds(run.settling_time(run.x[:, iwp.V] - 7.0, 0.14)),
        )
        summary[f"step to 7 m/s, alpha_m = {am} deg"] = s
    compiled = iwp.compiled_pendulum()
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


def _position(out_dir: Path, written: list[str]) -> dict:
    runs, summary = {}, {}
    for label, x0 in POSITION_STARTS.items():
        run = iwp.simulate_position(x0, (0.0, 0.0), 0.0, alpha_m=math.radians(20), duration=90.0)
        runs[label] = run
        s = _run_summary(run)
        e = run.x[-1]
        s.update(
            final_position_error_m=round(float(math.hypot(e[0], e[1])), 6),
            final_heading_error_rad=round(float(wrap_angle(e[iwp.THETA])), 6),
            done=_done(run),
            events=len(run.events),
        )
        summary[label] = s
    compiled = iwp.compiled_pendulum()
    alpha_max = iwp.PositionGains().alpha_margin * math.radians(20)
    _save(plots_iwp.plot_position_paths(runs), out_dir, "iwp_position_paths.png", written)
    _save(plots_iwp.plot_position_signals(runs), out_dir, "iwp_position_signals.png", written)
    _save(
        plots_iwp.plot_fss_thetadot(compiled, alpha_max=alpha_max),
        out_dir, "iwp_fss_thetadot.png", written,
    )
    return summary


def _maze(out_dir: Path, written: list[str], gif: bool) -> dict:
    scene, start, goal = default_maze()
    t0 = time.perf_counter()
    chain = plan_bubbles(scene, start, goal, MAZE_ROBOT_RADIUS)
    plan_s = time.perf_counter() - t0
    run = iwp.simulate_bubble_chain(
        chain, scene, alpha_m=math.radians(20), robot_radius=MAZE_ROBOT_RADIUS, duration=300.0
    )
    s = _run_summary(run)
    e = run.x[-1]
    s.update(
        robot_radius_m=MAZE_ROBOT_RADIUS,
        plan_bubbles=len(chain),
        plan_length_m=round(chain.length(), 3),
        plan_s=round(plan_s, 4),
        final_goal_error_m=round(float(np.hypot(*(e[:2] - goal))), 6),
        reached_goal=_done(run),
        min_clearance_m=round(float(run.monitor["clearance"].min()), 4),
        collision_free=bool(run.monitor["clearance"].min() > MAZE_ROBOT_RADIUS),
        min_containment_margin_m=round(float(run.monitor["containment"].min()), 4),
        max_speed_m_s=round(float(np.abs(run.x[:, iwp.V]).max()), 4),
    )
    _save(
        plots_iwp.plot_maze(scene, chain, run, robot_radius=MAZE_ROBOT_RADIUS),
        out_dir, "iwp_maze.png", written,
    )
    _save(
        plots_iwp.plot_maze_signals(run, robot_radius=MAZE_ROBOT_RADIUS),
        out_dir, "iwp_maze_signals.png", written,
    )
    if gif:
        path = plots_iwp.animate_maze(
            scene, chain, run, out_dir / "iwp_maze.gif", robot_radius=MAZE_ROBOT_RADIUS
        )
        written.append(str(path))
    return {"maze crossing": s}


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
        ``figures`` (paths written), ``total_s`` (wall time including compilation).

    Raises
    ------
    UnknownScenarioError
        ``name`` is not a scenario.
    """
    if name not in SCENARIOS:
        raise UnknownScenarioError(
            f"unknown scenario {name!r}; the pendulum scenarios are {', '.join(SCENARIOS)}."
        )
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[str] = []
    t0 = time.perf_counter()
    if name == "iwp-velocity":
        runs = _velocity(out_dir, written)
    elif name == "iwp-position":
        runs = _position(out_dir, written)
    else:
        runs = _maze(out_dir, written, gif)
    summary = {
        "scenario": name,
        "runs": runs,
        "figures": written,
        "total_s": round(time.perf_counter() - t0, 3),
    }
    json.dumps(summary)  # fail here, not in the caller, if something is not JSON-able
    return summary
