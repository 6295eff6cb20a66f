"""Figures of the unicycle navigation (Figs. 3.2, 3.3 and 3.6 style): one function per figure,
each returns the :class:`matplotlib.figure.Figure`; the CLI saves them. Also the GIF of a run
and :func:`draw_run`, a robot's run on a map (shared with :mod:`.experiment_plots`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from switchpot.geometry import Scene
from switchpot.plots import draw_plan, draw_scene

if TYPE_CHECKING:
    from PIL import Image

__all__ = [
    "animate_navigation",
    "draw_run",
    "kinematic_speed_grid",
    "plot_chi",
    "plot_kinematic_speeds",
    "plot_limits",
    "plot_navigation_map",
    "plot_potential_surfaces",
]


def draw_run(ax, q: np.ndarray, segments, Ri: float, *, count: int = 60) -> None:
    """A robot's run on ``ax``: its bubble at (up to ``count``) switches, the path of its centre,
    start and end markers and its disc at the end.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    q : numpy.ndarray
        Poses (or states) with ``x, y`` in the first two columns, shape ``(N, >= 2)`` [m].
    segments : sequence of switchpot.navigation.results.Segment
    Ri : float
        Robot radius [m].
    count : int, optional
    """
    switched = [s for s in segments if s.switched]
    for s in switched[:: max(1, len(switched) // count)]:
        ax.add_patch(
            Circle(
                (s.bubble.x, s.bubble.y),
                s.bubble.R + Ri,
                fill=False,
                lw=0.5,
                color="tab:orange",
                alpha=0.5,
            )
        )
    ax.plot(q[:, 0], q[:, 1], color="tab:red", lw=1.5, label="robot centre")
    ax.plot(*q[0, :2], "go", label="start")
    ax.plot(*q[-1, :2], "k*", ms=10, label="end")
    ax.add_patch(Circle(q[-1, :2], Ri, fill=False, color="k"))


def plot_navigation_map(scene: Scene, result) -> Figure:
    """Fig. 3.6(a): map, planned bubbles, the robot's bubbles at each switch and its path.

    Parameters
    ----------
    scene : Scene
    result : switchpot.navigation.results.NavigationResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(7, 5))
    draw_scene(ax, scene)
    draw_plan(ax, result.plan)
    draw_run(ax, result.positions, result.segments, result.parameters.Ri)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    c = result.certificate
    ax.set_title(
        f"switched potentials: {c.switches} switches, {c.time:.0f} s, "
        f"min clearance {100 * c.min_clearance:.1f} cm"
    )
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def plot_limits(result) -> Figure:
    """Fig. 3.6(b): ``|tau| / |tau|max`` and ``U_KE / U_KE_max`` over time, with the three
    regions (controller B running, A in the goal bubble, B in the final bubble) marked.

    Parameters
    ----------
    result : switchpot.navigation.results.NavigationResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    p = result.parameters
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(
        result.t, np.linalg.norm(result.tau, axis=1) / p.tau_max, label=r"$|\tau|/|\tau|_{max}$"
    )
    ax.plot(result.t, result.kinetic_energy / p.U_KE_max, label=r"$U_{KE}/U_{KE,max}$")
    for mode, t0 in result.mode_times().items():
        if mode != "run":
            ax.axvline(t0, color="k", lw=0.8, ls="--")
            ax.text(t0, 1.02, mode, fontsize=8)
    ax.axhline(1.0, color="tab:red", lw=0.8, ls=":", label="limit")
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("fraction of limit")
    # above the axes: inside, the legend covered the last mode's marker ("final")
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, frameon=False, fontsize=9)
    fig.tight_layout()
    return fig


def animate_navigation(
    scene: Scene,
    result,
    path: str | Path,
    *,
    frames: int = 64,
    fps: int = 8,
    dpi: int = 80,
    title: str = "switched-potential navigation",
) -> Path:
    """Write a GIF of the run to ``path``: the map with its plan, the robot's disc, heading,
    path so far and active bubble, a title, axes in metres, a legend and the simulated time.

    The frames are drawn by blitting onto one static background and share one palette, so the
    animation costs a fraction of the run (under 1 s for the maze) and stays small (about
    0.15 MB for the maze at the defaults; GIF stores only what changes between frames).

    Parameters
    ----------
    scene : Scene
    result : switchpot.navigation.results.NavigationResult
    path : path
        Output ``.gif``.
    frames : int, optional
        Number of frames (sampled evenly over the simulated time).
    fps : int, optional
        Frames per second of the animation.
    dpi : int, optional
        Pixels per inch of the 7.2 x 4 inch frame (80: 576 x 320 pixels).
    title : str, optional

    Returns
    -------
    pathlib.Path
    """
    from matplotlib import font_manager
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from PIL import Image, ImageDraw, ImageFont

    # a Figure of its own on Agg (not pyplot): nothing to close, and blitting is Agg's
    fig = Figure(figsize=(7.2, 4.0), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_scene(ax, scene)
    draw_plan(ax, result.plan)
    Ri = result.parameters.Ri
    points, headings = result.positions, result.x[:, result.heading]
    ax.plot(*points[-1], "k*", ms=9, zorder=3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=10)
    # the moving artists are left out of the background and drawn over it in every frame
    robot = Circle(points[0], Ri, fill=False, color="tab:red", lw=1.5, animated=True)
    bubble = Circle(points[0], Ri, fill=False, color="tab:orange", lw=1.5, animated=True)
    ax.add_patch(robot)
    ax.add_patch(bubble)
    (trail,) = ax.plot([], [], color="tab:red", lw=1, animated=True)
    (heading,) = ax.plot([], [], color="k", lw=1.5, animated=True)

    ax.legend(
        handles=[
            Patch(color="0.45", label="obstacle"),
            Line2D([], [], ls=":", color="tab:blue", label="plan (bubble chain)"),
            Line2D([], [], color="tab:red", lw=1.5, label="robot (disc, heading)\nand its path"),
            Line2D([], [], color="tab:orange", lw=1.5, label="active bubble\n(+ robot radius)"),
            Line2D([], [], color="k", marker="*", ls="", label="goal"),
        ],
        # beside the map, where it hides nothing
        loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False,
    )  # fmt: skip
    # fixed margins (room for the labels and the legend at the right): tight_layout would cost
    # a tenth of the animation
    fig.subplots_adjust(left=0.08, right=0.74, bottom=0.13, top=0.92)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    width, height = canvas.get_width_height()
    font = ImageFont.truetype(font_manager.findfont("DejaVu Sans"), round(9 * dpi / 72))
    index = np.linspace(0, len(result.t) - 1, frames).astype(int)

    def frame(i: int) -> Image.Image:
        p, h = points[i], headings[i]
        robot.center = p
        seg = result.segments[result.segment_index[i]]
        bubble.center, bubble.radius = (seg.bubble.x, seg.bubble.y), seg.bubble.R + Ri
        # the trail through every 10th sample: the same line at a tenth of the drawing cost
        trail.set_data(points[: i + 1 : 10, 0], points[: i + 1 : 10, 1])
        heading.set_data([p[0], p[0] + Ri * np.cos(h)], [p[1], p[1] + Ri * np.sin(h)])
        canvas.restore_region(background)
        for artist in (bubble, trail, robot, heading):
            ax.draw_artist(artist)
        image = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        # the simulated time in the bottom-right margin, drawn by PIL in matplotlib's font: a
        # matplotlib text would cost more than the rest of the frame
        clock = f"simulated t = {result.t[i]:5.1f} s of {result.t[-1]:.1f} s"
        ImageDraw.Draw(image).text((width - 6, height - 4), clock, fill="black", font=font,
                                   anchor="rb")  # fmt: skip
        return image

    # one palette for every frame: no per-frame quantising, and unchanged pixels keep their
    # index, so GIF stores only what moved
    palette = _gif_palette(("tab:blue", "tab:red", "tab:orange", "tab:green"))
    images = [frame(i).quantize(palette=palette, dither=Image.Dither.NONE) for i in index]
    path = Path(path)
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
    )
    return path


def _sector_ticks(ax, half_width: float) -> str:
    """A polar sector ``[-half_width, half_width]`` [rad] of radius 1 with ticks that do not
    collide: the radial tick labels run along the lower edge, where the edge's own angle label
    and the outermost and innermost radii would sit on them, so those are left out (the title
    gives the edges). Returns the edge angle as text (``"90°"``)."""
    edge = float(np.degrees(half_width))
    ax.set_thetamin(-edge)
    ax.set_thetamax(edge)
    step = 30.0 if edge > 45.0 else 15.0
    angles = np.arange(-edge + step, edge - step / 2, step)
    ax.set_thetagrids(angles, [f"{a:.0f}°" for a in angles])
    ax.set_rlim(0.0, 1.0)
    ax.set_rticks([0.25, 0.5, 0.75])
    ax.tick_params(axis="y", labelsize=8)
    return f"{edge:.0f}°"


def _gif_palette(colours: tuple[str, ...]) -> Image.Image:
    """A palette image of a grey ramp and, for each of ``colours``, its blends with white and
    black: what an antialiased drawing of those colours on white holds (an adaptive palette
    built from one frame merges the orange into the red)."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    ramps = [np.linspace(0.0, 1.0, 40)[:, None] * np.ones(3)]
    for colour in colours:
        c = np.array(to_rgb(colour))
        towards_white = c + np.linspace(0.0, 1.0, 24)[:, None] * (1.0 - c)
        towards_black = c * np.linspace(0.3, 0.9, 8)[:, None]
        ramps += [towards_white, towards_black]
    rgb = np.round(255 * np.vstack(ramps)).astype(np.uint8)
    palette = Image.new("P", (1, 1))
    palette.putpalette(rgb.ravel().tolist() + [0] * (768 - rgb.size))
    return palette


def plot_potential_surfaces(parameters=None, *, rings: int = 40, spokes: int = 60) -> Figure:
    """The bounded potentials ``U_Sigma = h_lam(U_inf)`` of controllers A and B over the
    bubble, at heading ``theta = 0``, as two 3-D surfaces (below 1 inside, tending to 1 at the
    rim).

    Parameters
    ----------
    parameters : UnicycleControlParameters, optional
        Default Table 3.1 (``R``, ``gamma``, ``lam``).
    rings, spokes : int, optional
        Grid of radii (up to ``0.98 R``) and angles.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import casadi as ca

    from switchpot.potentials import analytical_switch
    from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1
    from switchpot.vehicles.unicycle.potentials import potential_a, potential_b

    p = parameters or UNICYCLE_CONTROL_TABLE_3_1
    q, R = ca.SX.sym("q", 3), ca.SX.sym("R")
    r = np.linspace(0, 0.98, rings)[:, None] * p.R
    phi = np.linspace(-np.pi, np.pi, spokes)[None, :]
    X, Y = r * np.cos(phi), r * np.sin(phi)
    points = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), subplot_kw={"projection": "3d"})
    for ax, (name, build) in zip(axes, (("A", potential_a), ("B", potential_b)), strict=True):
        U = ca.Function("U", [q, R], [analytical_switch(build(q, R, p.gamma), p.lam)])
        Z = np.array(U.map(X.size)(points, p.R)).reshape(X.shape)
        ax.plot_surface(X, Y, Z, cmap="viridis", linewidth=0)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel(r"$U_\Sigma$ [1]")
        ax.set_title(rf"controller {name}: $U_\Sigma$ at $\theta$ = 0, R = {p.R:.3f} m", fontsize=9)
    fig.tight_layout()
    return fig


def plot_chi(
    kind: str, parameters=None, *, R: float | None = None, resolution: int = 121
) -> Figure:
    """Fig. 3.2: ``chi(p) = chi1 + alpha_hat_m chi2bar / sqrt(mu)`` over the bubble, as a polar map
    with radius ``eps = rho / R`` and angle ``(theta - phi)/2`` (controller A, which depends on
    nothing else) or ``theta/4`` (controller B, maximised over ``phi``), with ``chi_m`` marked.

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional
        Default Table 3.1.
    R : float, optional
        Free radius [m]; default ``Ro - Ri``.
    resolution : int, optional
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import casadi as ca

    from switchpot.bounds import chi_function, mu
    from switchpot.vehicles.unicycle.gains import (
        UNICYCLE_CONTROL_TABLE_3_1,
        default_unicycle,
        unicycle_chi_m,
    )
    from switchpot.vehicles.unicycle.potentials import potential_a, potential_b

    p = parameters or UNICYCLE_CONTROL_TABLE_3_1
    R = p.R if R is None else R
    model = default_unicycle()
    q, Rs = ca.SX.sym("q", 3), ca.SX.sym("R")
    build = potential_a if kind == "A" else potential_b
    potential = ca.Function("U", [q, Rs], [build(q, Rs, p.gamma)])
    chi = chi_function(
        model, potential, lam=p.lam, alpha_hat_m=p.alpha_hat_m(kind), mu=mu(model, np.zeros((1, 3)))
    )
    eps = np.linspace(0.0, 0.99, resolution)
    # the plotted angle covers theta - phi (A) or theta (B) in [-pi, pi] exactly once
    half_width = np.pi / 2 if kind == "A" else np.pi / 4
    angle = np.linspace(-half_width, half_width, resolution)
    E, W = np.meshgrid(eps, angle, indexing="ij")
    if kind == "A":  # phi = 0, theta = 2 w: chi depends on eps and theta - phi only
        pts = np.stack([R * E.ravel(), 0 * E.ravel(), 2 * W.ravel()])
        values = np.array(chi.map(pts.shape[1])(pts, R)[0]).reshape(E.shape)
    else:  # theta = 4 w, maximise over phi
        values = np.full(E.shape, -np.inf)
        for phi in np.linspace(-np.pi, np.pi, 25):
            pts = np.stack(
                [R * E.ravel() * np.cos(phi), R * E.ravel() * np.sin(phi), 4 * W.ravel()]
            )
            values = np.maximum(values, np.array(chi.map(pts.shape[1])(pts, R)[0]).reshape(E.shape))
    best = unicycle_chi_m(kind, p, R=R, model=model).value
    fig = plt.figure(figsize=(5, 4.5))
    ax = fig.add_subplot(projection="polar")
    mesh = ax.pcolormesh(W, E, values, shading="auto", cmap="viridis")
    edge = _sector_ticks(ax, half_width)
    fig.colorbar(mesh, ax=ax, pad=0.1, label=r"$\chi(p)$ [1/m]")
    label = r"$(\theta-\phi)/2$" if kind == "A" else r"$\theta/4$ (max over $\phi$)"
    ax.set_title(
        f"controller {kind}, R = {R:.4f} m: $\\chi_m$ = {best:.2f}\nangle: {label} "
        rf"($\pm${edge}), radius: $\epsilon = \rho/R$",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def kinematic_speed_grid(kind: str, parameters=None, *, resolution: int = 81):
    """``|v|`` and ``|thetadot|`` of the kinematic controller (3.26) at ``kv = kw = 1`` on the
    polar grid of Fig. 3.3 (see :func:`plot_kinematic_speeds`).

    Returns
    -------
    tuple of numpy.ndarray
        ``(eps, angle, speeds)``, shapes ``(n, n)``, ``(n, n)``, ``(2, n, n)`` [-, rad, (m/s,
        rad/s)].
    """
    from switchpot.vehicles.unicycle.control import unicycle_kinematic_law
    from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1, default_unicycle

    p = parameters or UNICYCLE_CONTROL_TABLE_3_1
    law = unicycle_kinematic_law(kind, p, default_unicycle())
    half_width = np.pi / 2 if kind == "A" else np.pi / 4
    E, W = np.meshgrid(
        np.linspace(0.0, 0.99, resolution),
        np.linspace(-half_width, half_width, resolution),
        indexing="ij",
    )
    params = np.array([1.0, 1.0, 0.0, 0.0, 0.0, p.R])  # kv, kw, bubble at the origin, axis +x
    phis = [0.0] if kind == "A" else np.linspace(-np.pi, np.pi, 25)
    speeds = np.zeros((2, *E.shape))
    for phi in phis:
        theta = 2 * W + phi if kind == "A" else 4 * W  # A: theta - phi = 2 w
        q = np.stack([p.R * E.ravel() * np.cos(phi), p.R * E.ravel() * np.sin(phi), theta.ravel()])
        nu = np.abs(np.array(law.map(q.shape[1])(q, params)))
        speeds = np.maximum(speeds, nu.reshape(2, *E.shape))
    return E, W, speeds


def plot_kinematic_speeds(kind: str, parameters=None, *, resolution: int = 81) -> Figure:
    """Fig. 3.3: ``|v|`` and ``|thetadot|`` of the kinematic controller (3.26) at
    ``kv = kw = 1`` over the bubble, polar maps with radius ``eps`` and angle ``(theta - phi)/2``
    (controller A) or ``theta/4`` (controller B, maximised over ``phi``), with the suprema of
    Table 3.2 in the titles.

    Parameters
    ----------
    kind : {"A", "B"}
    parameters : UnicycleControlParameters, optional
        Default Table 3.1.
    resolution : int, optional
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from switchpot.vehicles.unicycle.gains import (
        UNICYCLE_CONTROL_TABLE_3_1,
        default_unicycle,
        unicycle_speed_suprema,
    )

    p = parameters or UNICYCLE_CONTROL_TABLE_3_1
    E, W, speeds = kinematic_speed_grid(kind, p, resolution=resolution)
    half_width = np.pi / 2 if kind == "A" else np.pi / 4
    suprema = unicycle_speed_suprema(kind, p, model=default_unicycle())
    fig = plt.figure(figsize=(9, 4))
    for i, (label, sup) in enumerate(
        ((r"$|v|$ [m/s]", suprema.v_s), (r"$|\dot\theta|$ [rad/s]", suprema.w_s))
    ):
        ax = fig.add_subplot(1, 2, i + 1, projection="polar")
        mesh = ax.pcolormesh(W, E, speeds[i], shading="auto", cmap="magma")
        edge = _sector_ticks(ax, half_width)
        fig.colorbar(mesh, ax=ax, pad=0.12, label=label)
        ax.set_title(
            f"controller {kind}: sup = {sup:.6g}\nangle to $\\pm${edge}, radius $\\epsilon$",
            fontsize=9,
        )
    fig.tight_layout()
    return fig
