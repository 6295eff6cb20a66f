"""Figures of the inverted wheeled pendulum (dissertation Ch. 4): one function per figure, each
returns the :class:`matplotlib.figure.Figure` (the caller saves or shows it).

* :func:`plot_fss_cz` - Fig. 4.2, ``f_ss(alpha_r)`` for several heights ``cz`` of the centre of
  mass;
* :func:`plot_fss_thetadot` - Fig. 4.5, ``f_ss(alpha_r, thetadot)`` for several yaw rates, with
  ``+-alpha_max`` and ``+-f_max``;
* :func:`plot_velocity_runs` - Figs. 4.3 and 4.4, pitch, speed and heading of velocity runs;
* :func:`plot_position_paths` and :func:`plot_position_signals` - Fig. 4.6 style position runs;
* :func:`plot_maze` and :func:`plot_maze_signals` - the bubble-chain crossing;
* :func:`animate_maze` - a GIF of it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from switchpot.codegen.compiled import CompiledModel
from switchpot.geometry import Scene
from switchpot.planner import BubbleChain
from switchpot.plots import draw_plan, draw_scene
from switchpot.vehicles.wheeled_pendulum.control import ALPHA, THETA, V
from switchpot.vehicles.wheeled_pendulum.simulation import PendulumRun

__all__ = [
    "animate_maze",
    "plot_fss_cz",
    "plot_fss_thetadot",
    "plot_maze",
    "plot_maze_signals",
    "plot_position_paths",
    "plot_position_signals",
    "plot_velocity_runs",
]

_GRID = np.linspace(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3, 301)


def _fss_curve(compiled: CompiledModel, p: np.ndarray, thetadot: float) -> np.ndarray:
    f = compiled.parametric["f_ss"]
    # one call on the whole grid: the Function maps over columns
    return np.array(f.map(_GRID.size)(_GRID[None, :], thetadot, p)).ravel()


def plot_fss_cz(
    compiled: CompiledModel,
    cz_over_R: Sequence[float] = (-0.75, -0.25, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0),
    *,
    alpha_m: float | None = math.pi / 9,
) -> Figure:
    """Fig. 4.2: ``f_ss(alpha_r, 0)`` on ``(-pi/2, pi/2)`` for several ``cz`` (as multiples of
    ``R``; negative ones dotted).

    Parameters
    ----------
    compiled : CompiledModel
        The compiled pendulum (its ``parametric["f_ss"]`` is evaluated with ``cz`` replaced).
    cz_over_R : sequence of float, optional
        ``cz / R`` values.
    alpha_m : float or None, optional
        Draw ``+-alpha_m`` [rad].

    Returns
    -------
    matplotlib.figure.Figure
    """
    R = float(compiled.parameter_values[compiled.parameter_names.index("R")])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    cmap = plt.get_cmap("viridis")
    for k, ratio in enumerate(cz_over_R):
        p = compiled.parameter_vector(cz=ratio * R)
        style = ":" if ratio < 0 else "-"
        ax.plot(
            _GRID,
            _fss_curve(compiled, p, 0.0),
            style,
            color=cmap(k / max(1, len(cz_over_R) - 1)),
            label=f"cz = {ratio:g} R",
        )
    if alpha_m is not None:
        for s in (-1, 1):
            ax.axvline(s * alpha_m, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel(r"$\alpha_r$ (rad)")
    ax.set_ylabel(r"$f_{ss}(\alpha_r)$ (m/s$^2$)")
    ax.set_title("Steady-state acceleration (Fig. 4.2)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def plot_fss_thetadot(
    compiled: CompiledModel,
    thetadots: Sequence[float] = (0.0, 1.25, 2.5, 3.75, 5.0),
    *,
    alpha_max: float = math.pi / 9,
    cz_over_R: float = 2.0,
) -> Figure:
    """Fig. 4.5: ``f_ss(alpha_r, thetadot)`` (4.60) for several yaw rates, with ``+-alpha_max``
    and the points ``+-f_max = f_ss(+-alpha_max, 0)``.

    Parameters
    ----------
    compiled : CompiledModel
        The compiled pendulum.
    thetadots : sequence of float, optional
        Yaw rates [rad/s].
    alpha_max : float, optional
        Reference pitch bound [rad].
    cz_over_R : float, optional
        Height of the centre of mass as a multiple of the wheel radius: 2, the caption's
        ``cz = 2R`` (Table 4.1's vehicle has ``cz = R``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    R = float(compiled.parameter_values[compiled.parameter_names.index("R")])
    p = compiled.parameter_vector(cz=cz_over_R * R)
    for w in thetadots:
        ax.plot(_GRID, _fss_curve(compiled, p, w), label=rf"$\dot\theta$ = {w:g} rad/s")
    f_max = float(compiled.parametric["f_ss"](alpha_max, 0.0, p))
    for s in (-1, 1):
        ax.axvline(s * alpha_max, color="0.4", lw=0.8, ls="--")
        ax.plot([s * alpha_max], [s * f_max], "ko")
    ax.annotate(r"$f_{max}$", (alpha_max, f_max), textcoords="offset points", xytext=(6, -12))
    ax.set_xlabel(r"$\alpha_r$ (rad)")
    ax.set_ylabel(r"$f_{ss}(\alpha_r, \dot\theta)$ (m/s$^2$)")
    ax.set_title(f"Steady-state acceleration while turning, cz = {cz_over_R:g} R (Fig. 4.5)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_velocity_runs(
    runs: Mapping[str, PendulumRun], *, v_d: float, theta_d: float, title: str = ""
) -> Figure:
    """Figs. 4.3 / 4.4: pitch (with ``+-alpha_m``), speed and heading of velocity runs.

    Parameters
    ----------
    runs : mapping of label to PendulumRun
        Runs to compare.
    v_d, theta_d : float
        Set-points [m/s], [rad] (drawn dashed).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 6.4), sharex=True)
    for label, run in runs.items():
        (line,) = axes[0].plot(run.t, np.degrees(run.x[:, ALPHA]), label=label)
        for s in (-1, 1):
            axes[0].axhline(
                s * math.degrees(run.alpha_m), color=line.get_color(), lw=0.7, ls="--"
            )
        axes[1].plot(run.t, run.x[:, V], color=line.get_color())
        axes[2].plot(run.t, run.x[:, THETA], color=line.get_color())
    axes[1].axhline(v_d, color="k", lw=0.7, ls=":")
    axes[2].axhline(theta_d, color="k", lw=0.7, ls=":")
    axes[0].set_ylabel(r"$\alpha$ (deg)")
    axes[1].set_ylabel("v (m/s)")
    axes[2].set_ylabel(r"$\theta$ (rad)")
    axes[2].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_position_paths(
    runs: Mapping[str, PendulumRun], target: Sequence[float] = (0.0, 0.0)
) -> Figure:
    """Fig. 4.6 style: paths of position runs in the plane, with headings every few seconds.

    Parameters
    ----------
    runs : mapping of label to PendulumRun
        Position runs.
    target : sequence of float, optional
        Target point [m].

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    for label, run in runs.items():
        (line,) = ax.plot(run.x[:, 0], run.x[:, 1], lw=1.2, label=label)
        every = max(1, len(run.t) // 12)
        pts = run.x[::every]
        ax.quiver(
            pts[:, 0], pts[:, 1], np.cos(pts[:, THETA]), np.sin(pts[:, THETA]),
            color=line.get_color(), scale=25, width=0.004,
        )
        ax.plot(run.x[0, 0], run.x[0, 1], "o", color=line.get_color())
    ax.plot(*target, "k*", ms=12, label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Position control (Sec. 4.6)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_position_signals(runs: Mapping[str, PendulumRun]) -> Figure:
    """Distance to the target (log scale), pitch with ``+-alpha_m`` and speed of position runs.

    Parameters
    ----------
    runs : mapping of label to PendulumRun
        Position runs (with ``monitor["rho"]``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 6.4), sharex=True)
    for label, run in runs.items():
        (line,) = axes[0].semilogy(run.t, np.maximum(run.monitor["rho"], 1e-5), label=label)
        axes[1].plot(run.t, np.degrees(run.x[:, ALPHA]), color=line.get_color())
        axes[2].plot(run.t, run.x[:, V], color=line.get_color())
    alpha_m = math.degrees(next(iter(runs.values())).alpha_m)
    for s in (-1, 1):
        axes[1].axhline(s * alpha_m, color="k", lw=0.7, ls="--")
    axes[0].axhline(0.01, color="k", lw=0.7, ls=":")
    axes[0].set_ylabel(r"$\rho$ (m)")
    axes[1].set_ylabel(r"$\alpha$ (deg)")
    axes[2].set_ylabel("v (m/s)")
    axes[2].set_xlabel("t (s)")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_maze(
    scene: Scene,
    chain: BubbleChain,
    run: PendulumRun,
    *,
    robot_radius: float,
    where: str = "the maze",
) -> Figure:
    """The bubble-chain crossing over a map: plan, path, a few robot discs and bubbles.

    Parameters
    ----------
    scene : Scene
        The map (the maze for ``iwp-maze``).
    chain : BubbleChain
        The plan.
    run : PendulumRun
        From :func:`switchpot.vehicles.wheeled_pendulum.simulate_bubble_chain`.
    robot_radius : float
        Radius of the robot's disc [m].
    where : str, optional
        What the title says the robot went through.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(8.6, 4.8))
    draw_scene(ax, scene)
    draw_plan(ax, chain)
    ax.plot(run.x[:, 0], run.x[:, 1], color="tab:red", lw=1.3, label="pendulum's path")
    shown = np.linspace(0, len(run.t) - 1, 9).astype(int)
    for i in shown:
        ax.add_patch(Circle(run.x[i, :2], robot_radius, fill=False, color="tab:red", lw=0.6))
        bx, by, bR = (run.monitor[k][i] for k in ("bubble_x", "bubble_y", "bubble_R"))
        ax.add_patch(Circle((bx, by), bR, fill=False, color="tab:orange", lw=0.6))
    # the circles drawn above, named once each in the legend
    ring = {"ls": "", "marker": "o", "mfc": "none", "ms": 9, "mew": 0.8}
    ax.plot([], [], color="tab:red", label=f"robot's disc (r = {robot_radius:g} m), "
            f"{len(shown)} times", **ring)
    ax.plot([], [], color="tab:orange", label="its active bubble then", **ring)  # fmt: skip
    ax.plot(*chain.start, "go", label="start")
    ax.plot(*chain.goal, "k*", ms=10, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        rf"IWP through {where}: max $|\alpha|$ = {math.degrees(run.max_abs_alpha):.1f} deg "
        rf"($\alpha_m$ = {math.degrees(run.alpha_m):.0f} deg), {run.duration:.0f} s"
    )
    # beside the map: inside it, it hid part of the maze
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def plot_maze_signals(run: PendulumRun, *, robot_radius: float) -> Figure:
    """Pitch against ``+-alpha_m``, speed, containment margin and obstacle clearance over the
    bubble-chain crossing.

    Parameters
    ----------
    run : PendulumRun
        From :func:`switchpot.vehicles.wheeled_pendulum.simulate_bubble_chain`.
    robot_radius : float
        Radius of the robot's disc [m] (the clearance must stay above it).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(4, 1, figsize=(6.4, 7.2), sharex=True)
    axes[0].plot(run.t, np.degrees(run.x[:, ALPHA]), label=r"$\alpha$")
    axes[0].plot(run.t, np.degrees(run.x[:, 7]), lw=0.8, label=r"$\alpha_r$")
    for s in (-1, 1):
        axes[0].axhline(s * math.degrees(run.alpha_m), color="k", lw=0.7, ls="--")
    axes[1].plot(run.t, run.x[:, V])
    axes[2].plot(run.t, run.monitor["containment"])
    axes[2].axhline(0.0, color="k", lw=0.7, ls="--")
    axes[3].plot(run.t, run.monitor["clearance"])
    axes[3].axhline(robot_radius, color="k", lw=0.7, ls="--")
    axes[0].set_ylabel("pitch (deg)")
    axes[0].legend(fontsize=7)
    axes[1].set_ylabel("v (m/s)")
    axes[2].set_ylabel("containment (m)")
    axes[3].set_ylabel("clearance (m)")
    axes[3].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def animate_maze(
    scene: Scene,
    chain: BubbleChain,
    run: PendulumRun,
    path: str | Path,
    *,
    robot_radius: float,
    frames: int = 120,
) -> Path:
    """Write a GIF of the bubble-chain crossing (robot disc, heading, active bubble).

    Parameters
    ----------
    scene, chain, run
        As :func:`plot_maze`.
    path : path
        Output ``.gif``.
    robot_radius : float
        Radius of the robot's disc [m].
    frames : int, optional
        Frames, sampled evenly over the run.

    Returns
    -------
    pathlib.Path
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(6, 4))
    draw_scene(ax, scene)
    draw_plan(ax, chain)
    ax.set_aspect("equal")
    robot = Circle(run.x[0, :2], robot_radius, fill=False, color="tab:red", lw=1.5)
    bubble = Circle(run.x[0, :2], robot_radius, fill=False, color="tab:orange", lw=1)
    ax.add_patch(robot)
    ax.add_patch(bubble)
    (trail,) = ax.plot([], [], color="tab:red", lw=1)
    (heading,) = ax.plot([], [], color="k", lw=1.5)
    index = np.linspace(0, len(run.t) - 1, frames).astype(int)

    def update(k):
        i = index[k]
        x = run.x[i]
        robot.center = x[:2]
        bubble.center = (run.monitor["bubble_x"][i], run.monitor["bubble_y"][i])
        bubble.radius = max(run.monitor["bubble_R"][i], 1e-3)
        trail.set_data(run.x[: i + 1, 0], run.x[: i + 1, 1])
        heading.set_data(
            [x[0], x[0] + robot_radius * np.cos(x[THETA])],
            [x[1], x[1] + robot_radius * np.sin(x[THETA])],
        )
        return robot, bubble, trail, heading

    animation = FuncAnimation(fig, update, frames=frames, blit=True)
    path = Path(path)
    animation.save(path, writer=PillowWriter(fps=12))
    plt.close(fig)
    return path
