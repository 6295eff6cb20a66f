"""Figures of a vehicle plan (:class:`~switchpot.nmpc.vehicle_plan.VehiclePlan`), one function per
figure, each returning a :class:`matplotlib.figure.Figure` (no pyplot state: headless and in
notebooks alike; save with ``fig.savefig(path)``).

- :func:`path_figure`: the path in the plane, the poses at the nodes, start and goal, the
  corridor's bubbles;
- :func:`inputs_figure`: the inputs between the nodes and at them, with their bounds;
- :func:`states_figure`: every state against time, with its bounds.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from switchpot.nmpc.vehicle_plan import VehiclePlan

__all__ = ["inputs_figure", "path_figure", "states_figure"]


def _dense_times(plan: VehiclePlan, per_interval: int = 20) -> np.ndarray:
    return np.linspace(plan.t_start, plan.t_end, plan.grid.N * per_interval + 1)


def _verdict(plan: VehiclePlan) -> str:
    if plan.holds:
        return "every bound holds on the whole plan"
    return "NOT MET: " + ", ".join(plan.violations)


def path_figure(
    plan: VehiclePlan,
    *,
    circles: np.ndarray | None = None,
    segments: np.ndarray | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> Figure:
    """The planned path in the plane.

    Parameters
    ----------
    plan : VehiclePlan
    circles : numpy.ndarray, optional
        ``(k, 3)`` obstacle circles ``[x, y, r]`` [m] to draw.
    segments : numpy.ndarray, optional
        ``(s, 2, 2)`` walls [m] to draw.
    bounds : (numpy.ndarray, numpy.ndarray), optional
        ``(lo (2,), hi (2,))`` of the workspace box [m].

    Returns
    -------
    matplotlib.figure.Figure
        The position (and the reference point, when it is ahead of it) between the nodes, the
        heading at every node as an arrow, start and goal, and the corridor's bubbles.
    """
    lay = plan.layout
    t = _dense_times(plan)
    X = plan.dense_states(t)
    px, py = lay.position
    fig = Figure(figsize=(6.5, 5.5), layout="constrained")
    ax = fig.subplots()
    for i, (x, y, r) in enumerate(np.reshape(circles if circles is not None else [], (-1, 3))):
        label = "obstacles" if i == 0 else None
        ax.add_patch(Circle((x, y), r, color="0.3", alpha=0.6, label=label))
    for a, b in np.reshape(segments if segments is not None else [], (-1, 2, 2)):
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.3", lw=2)
    if bounds is not None:
        (x0, y0), (x1, y1) = bounds
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.3", lw=2)
    if plan.corridor is not None:
        for k, (c, r) in enumerate(zip(plan.corridor.centres, plan.corridor.radii, strict=True)):
            ax.add_patch(
                Circle(c, r, fill=False, color="0.6", lw=0.8, label="corridor" if k == 0 else None)
            )
    ax.plot(X[:, px], X[:, py], "C0", label="position")
    if plan.offset:
        ref = plan.reference_points(X)
        ax.plot(ref[:, 0], ref[:, 1], "C2--", lw=0.9, label=f"reference point ({plan.offset:g} m)")
    nodes = plan.states
    span = max(np.ptp(X[:, px]), np.ptp(X[:, py]), 0.5)
    arrow = 0.04 * span
    h = nodes[:, lay.heading]
    ax.quiver(nodes[:, px], nodes[:, py], arrow * np.cos(h), arrow * np.sin(h), color="C0",
              angles="xy", scale_units="xy", scale=1, width=0.003, label="nodes (heading)")
    ax.plot(*plan.start[[px, py]], "ks", label="start")
    ax.plot(*plan.goal[:2], "r*", ms=12, label="goal")
    g = plan.goal
    ax.annotate("", xy=(g[0] + 3 * arrow * math.cos(g[2]), g[1] + 3 * arrow * math.sin(g[2])),
                xytext=(g[0], g[1]), arrowprops={"arrowstyle": "->", "color": "r"})
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"{lay.coordinates[px]} [m]")
    ax.set_ylabel(f"{lay.coordinates[py]} [m]")
    ax.set_title(
        f"{plan.model_name}: sinc NMPC plan, N = {plan.grid.N}, T = {plan.grid.T:.3g} s "
        f"({plan.status})\n{_verdict(plan)}",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="best")
    return fig


def inputs_figure(plan: VehiclePlan) -> Figure:
    """The planned inputs against their bounds.

    Parameters
    ----------
    plan : VehiclePlan

    Returns
    -------
    matplotlib.figure.Figure
        Top: each input between the nodes (band-limited) and at the nodes, with its box;
        bottom (with a norm bound): ``|u|_2`` and ``u_max``.
    """
    t = _dense_times(plan, 40)
    U = plan.dense_inputs(t)
    rel = t - plan.t_start
    rows = 2 if plan.bounds.u_max is not None else 1
    fig = Figure(figsize=(6.5, 2.6 * rows + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    ax = axes[0]
    for i, name in enumerate(plan.input_names):
        ax.plot(rel, U[:, i], f"C{i}", label=name)
        ax.plot(plan.times - plan.t_start, plan.inputs[:, i], f"C{i}o", ms=3)
        if plan.bounds.box is not None:
            for side in (plan.bounds.box[0][i], plan.bounds.box[1][i]):
                ax.axhline(side, color=f"C{i}", ls=":", lw=0.8)
    ax.set_ylabel("input")
    ax.legend(fontsize=8)
    ax.set_title(f"inputs (dots: nodes; {plan.check_points} check point(s) per interval)",
                 fontsize=9)
    if plan.bounds.u_max is not None:
        ax = axes[1]
        ax.plot(rel, np.linalg.norm(U, axis=1), "k", label="|u|_2 between the nodes")
        ax.plot(plan.times - plan.t_start, np.linalg.norm(plan.inputs, axis=1), "ko", ms=3,
                label="at the nodes")
        ax.axhline(plan.bounds.u_max, color="r", ls="--", label="u_max")
        ax.set_ylabel("|u|_2")
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    return fig


def states_figure(plan: VehiclePlan) -> Figure:
    """Every planned state against time, with its bounds.

    Parameters
    ----------
    plan : VehiclePlan

    Returns
    -------
    matplotlib.figure.Figure
        One panel per state: between the nodes and at them; dotted lines at a state's bounds.
    """
    t = _dense_times(plan)
    X = plan.dense_states(t)
    rel = t - plan.t_start
    n = len(plan.state_names)
    fig = Figure(figsize=(6.5, 1.5 * n + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
    for i, (ax, name) in enumerate(zip(axes, plan.state_names, strict=True)):
        ax.plot(rel, X[:, i], "C0")
        ax.plot(plan.times - plan.t_start, plan.states[:, i], "C0o", ms=2.5)
        for side in plan.bounds.state.get(name, ()):
            if math.isfinite(side):
                ax.axhline(side, color="r", ls=":", lw=0.8)
        ax.set_ylabel(name, fontsize=8)
    axes[0].set_title(f"{plan.model_name}: states of the plan", fontsize=9)
    axes[-1].set_xlabel("t [s]")
    return fig
