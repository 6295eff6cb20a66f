"""Figures of the Sec. 3.6 experiment loop, the multi-robot runs (Figs. 3.8-3.10 style) and the
kinematic switching: one function per figure, each returns the :class:`matplotlib.figure.Figure`
(:func:`animate_experiment` writes a GIF).

Apart from what they draw: the simulation modules never import their plots; the runs that draw
and write files (:mod:`switchpot.vehicles.unicycle.jobs`) import both."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from switchpot.geometry import Scene
from switchpot.plots import draw_plan, draw_scene
from switchpot.vehicles.unicycle.experiment import ExperimentResult, RobotRun
from switchpot.vehicles.unicycle.kinematic import KinematicResult
from switchpot.vehicles.unicycle.plots import draw_run

__all__ = [
    "animate_experiment",
    "plot_experiment_map",
    "plot_experiment_speeds",
    "plot_kinematic_map",
    "plot_kinematic_speeds",
    "plot_robot_separation",
]

_COLOURS = ("tab:red", "tab:green", "tab:purple", "tab:brown", "tab:cyan")


def _draw_unknown(ax: Axes, unknown: Scene | None) -> None:
    """Obstacles only the sensors see: hatched, so they stand apart from the known map."""
    if unknown is None:
        return
    for c, r in zip(unknown.ball_centres, unknown.ball_radii, strict=True):
        ax.add_patch(Circle(c, r, facecolor="none", edgecolor="k", hatch="////", lw=1.0, zorder=3))
    for a, b in unknown.segments:
        ax.plot([a[0], b[0]], [a[1], b[1]], color="k", lw=2, ls="--", zorder=3)


def _draw_bubbles(ax: Axes, run: RobotRun, colour: str, count: int = 50) -> None:
    """A subsample of the bubbles the robot switched to (radius ``Ro``)."""
    Ri = run.certificate.robot_radius
    switched = [s for s in run.segments if s.switched]
    for s in switched[:: max(1, len(switched) // count)]:
        ax.add_patch(
            Circle(
                (s.bubble.x, s.bubble.y),
                s.bubble.R + Ri,
                fill=False,
                lw=0.4,
                color=colour,
                alpha=0.45,
            )
        )


def plot_experiment_map(result: ExperimentResult) -> Figure:
    """Map of a Sec. 3.6 run: known obstacles, unknown ones (hatched), each robot's plan,
    path, bubbles at switches, sensed points, start and end discs.

    Parameters
    ----------
    result : switchpot.vehicles.unicycle.experiment.ExperimentResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    lo, hi = result.known.extent(0.1)
    fig, ax = plt.subplots(figsize=(7.5, 7.5 * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 0.8))
    draw_scene(ax, result.known)
    _draw_unknown(ax, result.unknown)
    several = len(result.robots) > 1
    for i, run in enumerate(result.robots):
        colour = _COLOURS[i % len(_COLOURS)]
        Ri = run.certificate.robot_radius
        if several:  # every plan's circles at once would hide the paths: centres only
            c = run.plan.centres()
            ax.plot(c[:, 0], c[:, 1], ":", color=colour, lw=1)
        else:
            draw_plan(ax, run.plan)
        _draw_bubbles(ax, run, colour, count=20 if several else 50)
        pts = run.sensed_points()
        if len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "x", ms=2.5, mew=0.6, color=colour, zorder=4)
        status = "reached" if run.certificate.goal_reached else "not reached"
        ax.plot(run.x[:, 0], run.x[:, 1], color=colour, lw=1.5, label=f"{run.name} ({status})")
        ax.add_patch(Circle(run.x[0, :2], Ri, fill=False, color=colour, ls=":"))
        ax.add_patch(Circle(run.x[-1, :2], Ri, fill=False, color=colour, lw=1.5))
        ax.plot(*run.task.goal[:2], "*", color=colour, ms=10)
    ax.plot([], [], "x", color="0.3", label="sensed hits the map does not explain")
    ax.set_aspect("equal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    reached = sum(r.certificate.goal_reached for r in result.robots)
    title = f"Sec. 3.6 loop: {reached}/{len(result.robots)} reached, {result.t[-1]:.0f} s"
    if len(result.robots) > 1:
        title += f", min centre distance {result.min_robot_distance():.3f} m"
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    return fig


def plot_experiment_speeds(result: ExperimentResult) -> Figure:
    """Speeds against their limits over time (Fig. 3.8b style), one column per robot: the
    physical robot's ``v`` and ``thetadot`` with the kinetic-energy speed limits, and
    ``U_KE / U_KE_max`` and ``|tau| / |tau|max`` of the onboard model.

    Parameters
    ----------
    result : switchpot.vehicles.unicycle.experiment.ExperimentResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    p = result.parameters
    n = len(result.robots)
    fig, axes = plt.subplots(3, n, figsize=(4.2 * n + 1, 6.5), sharex="col", squeeze=False)
    for j, run in enumerate(result.robots):
        v_lim, w_lim = result.speed_limits  # from U_KE <= U_KE_max (not both at once)
        ax_v, ax_w, ax_e = axes[:, j]
        ax_v.plot(run.t, run.x[:, 3], lw=1, label="robot")
        ax_v.step(
            run.setpoint_t, run.setpoints[:, 0], where="post", lw=0.6, alpha=0.7, label="set-point"
        )
        for sign in (1, -1):
            ax_v.axhline(sign * v_lim, color="k", ls="--", lw=0.8)
        ax_v.set_ylabel("v [m/s]")
        ax_v.set_title(run.name, fontsize=10)
        ax_v.legend(fontsize=7, loc="lower right")
        ax_w.plot(run.t, np.degrees(run.x[:, 4]), lw=1)
        ax_w.step(run.setpoint_t, np.degrees(run.setpoints[:, 1]), where="post", lw=0.6, alpha=0.7)
        for sign in (1, -1):
            ax_w.axhline(sign * np.degrees(w_lim), color="k", ls="--", lw=0.8)
        ax_w.set_ylabel("thetadot [deg/s]")
        ax_e.plot(
            run.onboard_t, run.kinetic_energy / p.U_KE_max, lw=1, label=r"$U_{KE}/U_{KE,max}$"
        )
        ax_e.plot(
            run.onboard_t,
            np.linalg.norm(run.tau, axis=1) / p.tau_max,
            lw=1,
            label=r"$|\tau|/|\tau|_{max}$",
        )
        ax_e.axhline(1.0, color="k", ls="--", lw=0.8)
        ax_e.set_ylim(0, 1.1)
        ax_e.set_xlabel("t [s]")
        ax_e.set_ylabel("fraction of limit")
        ax_e.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def plot_robot_separation(result: ExperimentResult) -> Figure:
    """Centre-to-centre distance of every pair of robots over time, against ``2 Ri``.

    Parameters
    ----------
    result : switchpot.vehicles.unicycle.experiment.ExperimentResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(7, 3.2))
    n = len(result.robots)
    Ri = result.parameters.Ri
    for i in range(n):
        for j in range(i + 1, n):
            ax.plot(
                result.t,
                result.distances[:, i, j],
                lw=1,
                label=f"{result.robots[i].name} - {result.robots[j].name}",
            )
    ax.axhline(2 * Ri, color="k", ls="--", lw=0.8, label=r"$2 R_i$ (contact)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("centre distance [m]")
    ax.set_ylim(0, None)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_kinematic_map(scene: Scene, result: KinematicResult) -> Figure:
    """Map of a kinematic run: obstacles, plan, bubbles at switches, the path.

    Parameters
    ----------
    scene : Scene
    result : switchpot.vehicles.unicycle.kinematic.KinematicResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(7, 5))
    draw_scene(ax, scene)
    draw_plan(ax, result.plan)
    draw_run(ax, result.q, result.segments, result.parameters.Ri)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    c = result.certificate
    ax.set_title(
        f"kinematic switching: {c.switches} switches, {c.time:.0f} s, "
        f"min clearance {100 * c.min_clearance:.1f} cm",
        fontsize=10,
    )
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def plot_kinematic_speeds(result: KinematicResult) -> Figure:
    """Commanded ``v`` and ``thetadot`` of a kinematic run against ``v_m``, ``w_m`` (3.29), and
    ``rho / R`` in the active bubble.

    Parameters
    ----------
    result : switchpot.vehicles.unicycle.kinematic.KinematicResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    lim = result.limits
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    axes[0].plot(result.t, result.nu[:, 0], lw=1)
    axes[1].plot(result.t, np.degrees(result.nu[:, 1]), lw=1)
    for sign in (1, -1):
        axes[0].axhline(sign * lim.v_max, color="k", ls="--", lw=0.8)
        axes[1].axhline(sign * np.degrees(lim.w_max), color="k", ls="--", lw=0.8)
    axes[0].set_ylabel("v [m/s]")
    axes[1].set_ylabel("thetadot [deg/s]")
    axes[2].plot(result.t, result.rho_ratio, lw=1)
    axes[2].axhline(1.0, color="k", ls="--", lw=0.8)
    axes[2].axhline(lim.eps_max, color="0.5", ls=":", lw=0.8)
    axes[2].set_ylim(0, 1.05)
    axes[2].set_ylabel(r"$\rho / R$")
    axes[2].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def animate_experiment(result: ExperimentResult, path: str | Path, *, frames: int = 150) -> Path:
    """Write a GIF of the run: every robot's disc, heading, active bubble and trail.

    Parameters
    ----------
    result : switchpot.vehicles.unicycle.experiment.ExperimentResult
    path : path
        Output ``.gif``.
    frames : int, optional

    Returns
    -------
    pathlib.Path
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    lo, hi = result.known.extent(0.1)
    fig, ax = plt.subplots(figsize=(6, 6 * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 0.3))
    draw_scene(ax, result.known)
    _draw_unknown(ax, result.unknown)
    ax.set_aspect("equal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    Ri = result.parameters.Ri
    artists = []
    for i, run in enumerate(result.robots):
        colour = _COLOURS[i % len(_COLOURS)]
        robot = Circle(run.x[0, :2], Ri, fill=False, color=colour, lw=1.5)
        bubble = Circle(run.x[0, :2], Ri, fill=False, color=colour, lw=0.8, ls="--")
        ax.add_patch(robot)
        ax.add_patch(bubble)
        (trail,) = ax.plot([], [], color=colour, lw=1)
        (heading,) = ax.plot([], [], color="k", lw=1.5)
        artists.append((robot, bubble, trail, heading))
    index = np.linspace(0, len(result.t) - 1, frames).astype(int)

    def update(k: int):
        out = []
        i = index[k]
        for run, (robot, bubble, trail, heading) in zip(result.robots, artists, strict=True):
            x = run.x[i]
            robot.center = x[:2]
            j = run.plant_segment_index[i]
            seg = run.segments[j if j >= 0 else -1]  # -1: parked, in its last bubble
            bubble.center, bubble.radius = (seg.bubble.x, seg.bubble.y), seg.bubble.R + Ri
            trail.set_data(run.x[: i + 1, 0], run.x[: i + 1, 1])
            heading.set_data([x[0], x[0] + Ri * np.cos(x[2])], [x[1], x[1] + Ri * np.sin(x[2])])
            out += [robot, bubble, trail, heading]
        return out

    animation = FuncAnimation(fig, update, frames=frames, blit=True)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    animation.save(path, writer=PillowWriter(fps=12))
    plt.close(fig)
    return path
