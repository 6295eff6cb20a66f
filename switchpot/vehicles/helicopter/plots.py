"""Figures of the hover-mode helicopter (Figs. 5.4-5.7): one function per figure, each returns
the :class:`matplotlib.figure.Figure` (the caller saves or shows it).

Euler angles appear here and only here: the figures of the dissertation show yaw, pitch and roll
(yaw about z, pitch about y', roll about x''), so :func:`euler_zyx` turns the rotation matrices
of a run into them for display. No controller reads them.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from switchpot.vehicles.helicopter.flight import HeliPath
from switchpot.vehicles.helicopter.rotations import MAP_TO_NED
from switchpot.vehicles.helicopter.simulation import AttitudeRun, HeliRun

__all__ = [
    "animate_flight",
    "euler_zyx",
    "plot_attitude",
    "plot_inputs",
    "plot_lyapunov",
    "plot_path_3d",
    "plot_states",
]

FloatArray = NDArray[np.float64]


def euler_zyx(R_columns: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Yaw, pitch, roll [rad] of rotations stored column-major (for plots only).

    Parameters
    ----------
    R_columns : ndarray, shape (n, 9)
        ``[R11, R21, R31, R12, ...]`` per row (the state's layout).

    Returns
    -------
    (ndarray, ndarray, ndarray)
        Yaw (unwrapped, so a turn through +-180 deg plots as a continuous line), pitch and
        roll, each shape ``(n,)``.
    """
    R = np.asarray(R_columns, dtype=float).reshape(-1, 3, 3, order="F")
    yaw = np.unwrap(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
    pitch = -np.arcsin(np.clip(R[:, 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    return yaw, pitch, roll


def _switch_lines(ax, run: HeliRun) -> None:
    for s in run.switches:
        ax.axvline(s["t"], color="0.85", lw=0.6, zorder=0)


def plot_states(run: HeliRun) -> Figure:
    """Figs. 5.4(a), 5.6(a), 5.7(a): position and Euler angles over time.

    Single bubble: ``xi / Rb`` (offset from the centre over the radius). Path: the position
    relative to the goal [m], NED, with the switching instants as faint vertical lines.

    Parameters
    ----------
    run : HeliRun

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    t = run.t
    single = len(run.radii) == 1
    p = run.X[:, 0:3] - run.centres_ned[-1]
    if single:
        p = p / run.radii[0]
    for k, name in enumerate("xyz"):
        axes[0, 0].plot(t, p[:, k], label=name)
    axes[0, 0].set_ylabel("xi / Rb" if single else "p - goal, NED (m)")
    axes[0, 0].legend(loc="best", fontsize=8)
    yaw, pitch, roll = euler_zyx(run.X[:, 6:15])
    for ax, value, name in (
        (axes[0, 1], pitch, "pitch theta (deg)"),
        (axes[1, 0], roll, "roll psi (deg)"),
        (axes[1, 1], yaw, "yaw phi (deg)"),
    ):
        ax.plot(t, np.degrees(value), color="tab:blue")
        ax.set_ylabel(name)
    # The reference heading phi_r of the yaw compensator (5.36), for comparison.
    axes[1, 1].plot(t, np.degrees(run.X[:, 18]), "--", color="tab:orange", lw=1, label="phi_r")
    axes[1, 1].legend(loc="best", fontsize=8)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        if not single:
            _switch_lines(ax, run)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    mode = "sampled (dTl, dTh)" if run.sampled else "continuous"
    fig.suptitle(f"Helicopter states, {mode}")
    fig.tight_layout()
    return fig


def plot_inputs(run: HeliRun) -> Figure:
    """Figs. 5.4(b), 5.6(b), 5.7(b): ``Tm``, ``Tt`` [N] and flapping ``a``, ``b`` [deg].

    Table 5.1's thrust limits are drawn when they are within a factor 2 of the plotted range.

    Parameters
    ----------
    run : HeliRun

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    t = run.t
    series = (
        (axes[0, 0], run.U[:, 0], "Tm (N)"),
        (axes[0, 1], run.U[:, 1], "Tt (N)"),
        (axes[1, 0], np.degrees(run.U[:, 2]), "a (deg)"),
        (axes[1, 1], np.degrees(run.U[:, 3]), "b (deg)"),
    )
    for ax, value, name in series:
        ax.step(t, value, where="post", lw=0.9)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        if len(run.radii) > 1:
            _switch_lines(ax, run)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    mode = "sampled, inputs held" if run.sampled else "continuous"
    fig.suptitle(f"Helicopter inputs, {mode}")
    fig.tight_layout()
    return fig


def plot_lyapunov(run: HeliRun) -> Figure:
    """``W_path`` (5.46) with its values at the switches, and ``|rho|`` in the current bubble.

    Parameters
    ----------
    run : HeliRun

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    ax1.plot(run.t, run.monitors["W_path"], lw=1)
    for s in run.switches:
        ax1.plot([s["t"], s["t"]], [s["W_before"], s["W_after"]], color="tab:red", lw=1.5)
    ax1.set_ylabel("W_path = index kt + Ws (J)")
    ax1.grid(alpha=0.3)
    ax2.plot(run.t, run.rho(), lw=1, label="|rho| in current bubble")
    ax2.axhline(1.0, color="k", lw=0.8, ls="--", label="bubble boundary")
    ax2.set_ylim(0, 1.1)
    ax2.set_ylabel("|p - c_i| / R_i")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="best", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _sphere_mesh(c: FloatArray, r: float, n: int = 14) -> tuple[FloatArray, ...]:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2 + 1))
    return (
        c[0] + r * np.cos(u) * np.sin(v),
        c[1] + r * np.sin(u) * np.sin(v),
        c[2] + r * np.cos(v),
    )


def _draw_world(ax, path: HeliPath | None, run: HeliRun, *, bubbles: bool = True) -> None:
    if path is not None:
        scene = path.scene
        if scene.ball_centres is not None:
            for c, r in zip(scene.ball_centres, scene.ball_radii, strict=True):
                ax.plot_surface(*_sphere_mesh(c, r), color="0.45", alpha=0.5, linewidth=0)
        if scene.triangles is not None and len(scene.triangles):
            tri = scene.triangles
            ax.plot_trisurf(
                tri[:, :, 0].ravel(),
                tri[:, :, 1].ravel(),
                tri[:, :, 2].ravel(),
                triangles=np.arange(tri.shape[0] * 3).reshape(-1, 3),
                color="tan",
                alpha=0.45,
                linewidth=0,
            )
    if bubbles:
        centres = run.centres_ned @ MAP_TO_NED.T
        for c, r in zip(centres, run.radii, strict=True):
            ax.plot_wireframe(*_sphere_mesh(c, r, 12), color="tab:blue", lw=0.25, alpha=0.35)
        ax.plot(*centres.T, ":", color="tab:blue", lw=0.8)


def plot_path_3d(path: HeliPath | None, run: HeliRun) -> Figure:
    """Fig. 5.5: the path of the centre of mass through the augmented plan (z up).

    Parameters
    ----------
    path : HeliPath or None
        The plan and its scene (None for a single bubble: only the bubble is drawn).
    run : HeliRun

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    _draw_world(ax, path, run)
    p = run.position_map
    ax.plot(*p.T, color="tab:red", lw=1.6, label="centre of mass")
    ax.scatter(*p[0], color="tab:green", s=30, label="start")
    ax.scatter(*(run.centres_ned[-1] @ MAP_TO_NED.T), color="k", marker="*", s=60, label="goal")
    switch_idx = [int(round(s["t"] / run.params.dt)) for s in run.switches]
    if switch_idx:
        ax.scatter(*p[switch_idx].T, color="tab:orange", s=8, label="switches")
    lo, hi = p.min(axis=0), p.max(axis=0)
    if path is not None and path.scene.bounds is not None:
        lo, hi = (np.asarray(b, float) for b in path.scene.bounds)
    span = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z up (m)")
    mode = "sampled LLC/HLC" if run.sampled else "continuous LLC/HLC"
    ax.set_title(f"Helicopter path through {len(run.radii)} bubbles ({mode})")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def plot_attitude(run: AttitudeRun) -> Figure:
    """LLC alone: attitude error, ``Vr`` and ``Wf`` (log scale) over time.

    Parameters
    ----------
    run : AttitudeRun

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(run.t, np.degrees(run.angle))
    ax1.set_ylabel("attitude error (deg)")
    ax1.grid(alpha=0.3)
    floor = 1e-14
    ax2.semilogy(run.t, np.maximum(run.Vr, floor), label="Vr = 3 - tr(Rr^T R)")
    ax2.semilogy(run.t, np.maximum(run.Wf, floor), label="Wf = kr Vr + Vk")
    rate, _ = run.decay_rate()
    ax2.semilogy(
        run.t, run.Vr[0] * np.exp(-rate * run.t), "--", lw=0.8, label=f"exp(-{rate:.1f} t)"
    )
    ax2.set_ylim(1e-10, None)
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="best", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def animate_flight(
    run: HeliRun, out: Path, *, path: HeliPath | None = None, frames: int = 60
) -> Path:
    """A GIF of the flight: the path drawn so far, the vehicle's body axes and current bubble.

    Parameters
    ----------
    run : HeliRun
    out : pathlib.Path
        Output ``.gif``.
    path : HeliPath, optional
        Scene and plan to draw behind.
    frames : int, optional
        Number of frames (spread evenly over the run).

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    _draw_world(ax, path, run, bubbles=False)
    p = run.position_map
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = max(float(run.radii.max()), 0.5)
    span = (hi - lo).max() / 2 + pad
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z up (m)")
    (trail,) = ax.plot([], [], [], color="tab:red", lw=1.5)
    axes_lines = [ax.plot([], [], [], color=c, lw=2)[0] for c in ("tab:red", "tab:green", "k")]
    bubble_art: list = []
    idx = np.linspace(0, len(run.t) - 1, frames).astype(int)
    scale = 0.4 * pad

    def update(k: int):
        j = idx[k]
        trail.set_data_3d(p[: j + 1, 0], p[: j + 1, 1], p[: j + 1, 2])
        # Body axes in map coordinates: x forward (red), y right (green), z down (black).
        R = MAP_TO_NED @ run.X[j, 6:15].reshape(3, 3, order="F")
        for line, axis in zip(axes_lines, R.T, strict=True):
            end = p[j] + scale * axis
            line.set_data_3d([p[j, 0], end[0]], [p[j, 1], end[1]], [p[j, 2], end[2]])
        while bubble_art:
            bubble_art.pop().remove()
        i = int(run.bubble[j])
        c = run.centres_ned[i] @ MAP_TO_NED.T
        bubble_art.append(
            ax.plot_wireframe(*_sphere_mesh(c, run.radii[i], 12), color="tab:blue", lw=0.3)
        )
        ax.set_title(f"t = {run.t[j]:.1f} s, bubble {i + 1}/{len(run.radii)}")
        return [trail, *axes_lines]

    animation = FuncAnimation(fig, update, frames=len(idx), blit=False)
    animation.save(out, writer=PillowWriter(fps=10))
    plt.close(fig)
    return Path(out)
