"""Bubble plans of Alg. 1.2.1 on their own (Figs. 1.2 and 1.3): planar, spatial and over a terrain.

The dissertation shows its planner's output before any controller uses it: a string of
obstacle-free bubbles from the start to the goal among circles and lines (Fig. 1.2a), spheres
and planes (Fig. 1.2b), and over an uneven terrain of triangular plates (Fig. 1.3). These are
the same pictures from :func:`switchpot.planner.plan_bubbles`, with :func:`plan_summary`, the
numbers that show a plan is what it claims (every bubble free, each overlapping the next, the
start and the goal inside the chain's ends).
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from switchpot.geometry import Scene
from switchpot.planner import BubbleChain
from switchpot.plots import draw_plan, draw_scene

__all__ = ["plan_summary", "plot_plan_2d", "plot_plan_3d"]


def plan_summary(scene: Scene, plan: BubbleChain) -> dict[str, Any]:
    """What a bubble plan claims, measured.

    Parameters
    ----------
    scene : Scene
        The scene the plan was made in (2-D or 3-D).
    plan : BubbleChain
        From :func:`switchpot.planner.plan_bubbles`.

    Returns
    -------
    dict
        ``bubbles``, ``length_m``, ``min_radius_m``, ``max_radius_m``; ``all_free`` (every
        bubble's radius at most its centre's clearance, to 1e-9 m), ``min_free_margin_m``
        (clearance minus radius, smallest), ``connected`` (each bubble overlaps the next),
        ``ends_inside`` (the start in the first bubble, the goal in the last).
    """
    centres, radii = plan.centres(), plan.radii()
    clearance = scene.clearance(centres)
    gaps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    overlap = gaps < radii[:-1] + radii[1:]
    return {
        "bubbles": len(plan),
        "length_m": plan.length(),
        "min_radius_m": float(radii.min()),
        "max_radius_m": float(radii.max()),
        "all_free": bool((radii <= clearance + 1e-9).all()),
        "min_free_margin_m": float((clearance - radii).min()),
        "connected": bool(overlap.all()),
        "ends_inside": bool(
            plan.bubbles[0].contains(plan.start) and plan.bubbles[-1].contains(plan.goal)
        ),
    }


def plot_plan_2d(scene: Scene, plan: BubbleChain, title: str = "") -> Figure:
    """Fig. 1.2(a): a planar plan among circles and lines.

    Parameters
    ----------
    scene : Scene
        2-D scene.
    plan : BubbleChain
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    draw_scene(ax, scene)
    draw_plan(ax, plan)
    ax.plot(*plan.start, "go", label="start")
    ax.plot(*plan.goal, "r*", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"Bubble plan: {len(plan)} bubbles, {plan.length():.1f} m")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def _sphere(ax, centre: np.ndarray, radius: float, n: int = 12, **style: Any) -> None:
    u, v = np.meshgrid(np.linspace(0, 2 * math.pi, n), np.linspace(0, math.pi, n // 2 + 1))
    x = centre[0] + radius * np.cos(u) * np.sin(v)
    y = centre[1] + radius * np.sin(u) * np.sin(v)
    z = centre[2] + radius * np.cos(v)
    ax.plot_wireframe(x, y, z, **style)


def plot_plan_3d(scene: Scene, plan: BubbleChain, title: str = "") -> Figure:
    """Fig. 1.2(b) / Fig. 1.3: a spatial plan among spheres, over a terrain if the scene has
    triangles.

    Parameters
    ----------
    scene : Scene
        3-D scene (spheres as ``ball_centres``/``ball_radii``, terrain as ``triangles``).
    plan : BubbleChain
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot(projection="3d")
    if scene.ball_centres is not None:
        for c, r in zip(scene.ball_centres, scene.ball_radii, strict=True):
            _sphere(ax, c, r, color="0.45", lw=0.4, alpha=0.6)
    if scene.triangles is not None and len(scene.triangles):
        terrain = Poly3DCollection(scene.triangles, facecolor="tan", edgecolor="0.4", lw=0.2,
                                   alpha=0.45)  # fmt: skip
        ax.add_collection3d(terrain)
    for b in plan.bubbles:
        _sphere(ax, b.centre, b.radius, n=10, color="tab:blue", lw=0.3, alpha=0.35)
    c = plan.centres()
    ax.plot(c[:, 0], c[:, 1], c[:, 2], "-", color="tab:blue", lw=1.2, label="plan (centres)")
    ax.plot(*plan.start, "go", label="start")
    ax.plot(*plan.goal, "r*", ms=12, label="goal")
    if scene.bounds is not None:
        lo, hi = scene.bounds
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title or f"Bubble plan: {len(plan)} bubbles, {plan.length():.1f} m")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig
