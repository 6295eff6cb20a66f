"""Drawing what the core plans on: a 2-D scene's obstacles and a bubble chain (Alg. 1.2.1).

Every vehicle's map figures draw these the same way; the figures themselves are the wings'
(:mod:`switchpot.vehicles.unicycle.plots`, :mod:`switchpot.vehicles.wheeled_pendulum.plots`...).
"""

from __future__ import annotations

from matplotlib.patches import Circle

from switchpot.geometry import Scene
from switchpot.planner import BubbleChain

__all__ = ["draw_plan", "draw_scene"]


def draw_scene(ax, scene: Scene) -> None:
    """Obstacles of a 2-D scene on ``ax`` (circles filled grey, walls as thick lines)."""
    if scene.ball_centres is not None:
        for c, r in zip(scene.ball_centres, scene.ball_radii, strict=True):
            ax.add_patch(Circle(c, r, color="0.45", zorder=2))
    if scene.segments is not None:
        for a, b in scene.segments:
            ax.plot([a[0], b[0]], [a[1], b[1]], color="0.2", lw=3, zorder=2)
    if scene.bounds is not None:
        lo, hi = scene.bounds
        ax.plot(
            [lo[0], hi[0], hi[0], lo[0], lo[0]],
            [lo[1], lo[1], hi[1], hi[1], lo[1]],
            color="0.2",
            lw=2,
        )


def draw_plan(ax, plan: BubbleChain) -> None:
    """The planned bubble chain (Alg. 1.2.1) as dashed circles with their centres joined."""
    for b in plan.bubbles:
        ax.add_patch(
            Circle(b.centre, b.radius, fill=False, ls="--", lw=0.7, color="tab:blue", alpha=0.6)
        )
    c = plan.centres()
    ax.plot(c[:, 0], c[:, 1], ":", color="tab:blue", lw=1, label="plan")
