"""Figures of Ch. 6, one function per figure, each returning a :class:`matplotlib.figure.Figure`.

The figures are built on ``matplotlib.figure.Figure`` directly (no pyplot state), so they work
headless and in notebooks alike; save them with ``fig.savefig(path)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from matplotlib.figure import Figure

from switchpot.nmpc.ocp import check_times
from switchpot.nmpc.plan import IWPPlan
from switchpot.nmpc.receding import RecedingResult
from switchpot.nmpc.sinc import interpolate, lagrange_interpolation_matrix
from switchpot.nmpc.tracking import TrackingResult


def runge(x: np.ndarray) -> np.ndarray:
    """The test function of Fig. 6.2 (the dissertation does not name its function; Runge's
    ``1 / (1 + 25 x^2)`` shows the same effect)."""
    return 1.0 / (1.0 + 25.0 * np.asarray(x, dtype=float) ** 2)


def _interpolants(
    samples: int, function: Callable[[np.ndarray], np.ndarray]
) -> tuple[np.ndarray, ...]:
    """Fig. 6.2's data: the nodes, 801 points of [-1, 1], ``function`` there, and its sinc and
    Lagrange interpolants from ``samples`` equispaced nodes."""
    nodes = np.linspace(-1.0, 1.0, samples)
    x = np.linspace(-1.0, 1.0, 801)
    sinc_fit = interpolate(function(nodes), x, nodes[1] - nodes[0], t0=-1.0)
    poly_fit = lagrange_interpolation_matrix(x, nodes) @ function(nodes)
    return nodes, x, function(x), sinc_fit, poly_fit


def interpolation_errors(
    samples: int = 15, function: Callable[[np.ndarray], np.ndarray] = runge
) -> dict[str, float]:
    """Fig. 6.2's comparison as numbers: the largest errors of the sinc and the Lagrange
    interpolant of ``function`` on ``samples`` equispaced points of [-1, 1] (on 801 points).

    Returns
    -------
    dict
        ``samples``, ``sinc_max_error``, ``lagrange_max_error``.
    """
    _, x, f, sinc_fit, poly_fit = _interpolants(samples, function)
    return {
        "samples": samples,
        "sinc_max_error": float(np.abs(f - sinc_fit).max()),
        "lagrange_max_error": float(np.abs(f - poly_fit).max()),
    }


def fig6_2(
    samples: int = 15, function: Callable[[np.ndarray], np.ndarray] = runge
) -> Figure:
    """Fig. 6.2: sinc versus Lagrange-polynomial interpolation on equispaced samples of [-1, 1].

    Parameters
    ----------
    samples : int, optional
        Number of samples (15 in the dissertation).
    function : callable, optional
        The interpolated function, ``x -> f(x)``.

    Returns
    -------
    matplotlib.figure.Figure
        Top: ``f`` and both interpolants; bottom: their errors.
    """
    nodes, x, f, sinc_fit, poly_fit = _interpolants(samples, function)
    fig = Figure(figsize=(6.5, 5.5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(x, f, "k", label="f(x)")
    top.plot(x, sinc_fit, "C0--", label="sinc")
    top.plot(x, poly_fit, "C3:", label="Lagrange polynomial")
    top.plot(nodes, function(nodes), "ko", mfc="none", label=f"{samples} samples")
    top.set_ylabel("f(x)")
    top.set_ylim(min(f.min(), -0.5) - 0.5, max(f.max(), 1.0) + 0.5)
    top.legend(fontsize=8)
    bottom.plot(x, f - sinc_fit, "C0", label="f - sinc")
    bottom.plot(x, f - poly_fit, "C3:", label="f - polynomial")
    bottom.set_xlabel("x")
    bottom.set_ylabel("error f(x) - f_a(x)")
    bottom.legend(fontsize=8)
    fig.suptitle("Fig. 6.2: sinc vs polynomial interpolation")
    return fig


def _plan_panels(
    plan: IWPPlan, title: str, figure: Figure | None = None, alpha_max: float | None = None
) -> Figure:
    t = np.linspace(plan.t_start, plan.t_end, 601)
    d = plan.dense(t)
    n, tk = plan.nodes, plan.t_start + plan.grid.times
    if figure is None:
        fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    else:
        fig = figure
        fig.clear()
    (ax_xy, ax_a), (ax_th, ax_v) = fig.subplots(2, 2)
    if alpha_max is not None:
        for bound in (-alpha_max, alpha_max):
            ax_a.axhline(bound, color="k", lw=0.8, ls=":")
    ax_xy.plot(d["xo"], d["yo"], "C0")
    ax_xy.plot(n["xo"], n["yo"], "o", mfc="none", color="C0")
    ax_xy.plot(*plan.goal, "k*", ms=10, label="goal")
    ax_xy.plot([plan.start[0], plan.goal[0]], [plan.start[1], plan.goal[1]], "k:", lw=0.8)
    ax_xy.set_xlabel("x (m)")
    ax_xy.set_ylabel("y (m)")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.legend(fontsize=8)
    for ax, name, label in (
        (ax_a, "alpha", "α (rad)"),
        (ax_th, "theta", "θ (rad)"),
        (ax_v, "v", "v (m/s)"),
    ):
        ax.plot(t, d[name], "C0")
        ax.plot(tk, n[name], "o", mfc="none", color="C0")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
    fig.suptitle(title)
    return fig


def fig6_3(
    plan: IWPPlan, *, figure: Figure | None = None, alpha_max: float | None = None
) -> Figure:
    """Fig. 6.3: the planned x-y path and ``alpha(t)``, ``theta(t)``, ``v(t)``; circles mark the
    collocation nodes, joined by the band-limited sinc interpolant.

    Parameters
    ----------
    plan : IWPPlan
        A converged plan.
    figure : matplotlib.figure.Figure, optional
        Draw into this figure (cleared first) instead of a new one: a figure redrawn in place.
    alpha_max : float, optional
        The pitch bound [rad], drawn as dotted lines on the ``alpha`` panel.

    Returns
    -------
    matplotlib.figure.Figure
        ``figure`` when given.
    """
    r = plan.result
    return _plan_panels(
        plan,
        f"Fig. 6.3: planned trajectory ({r.status}, {r.iterations} IPOPT iterations, "
        f"{1e3 * r.solve_time:.0f} ms)",
        figure,
        alpha_max,
    )


def fig6_4(plan: IWPPlan) -> Figure:
    """Fig. 6.4: the plan after a small iteration budget (IPOPT stopped early).

    Parameters
    ----------
    plan : IWPPlan
        A plan solved with a small ``max_iter`` (10 in the dissertation).

    Returns
    -------
    matplotlib.figure.Figure
    """
    r = plan.result
    return _plan_panels(
        plan, f"Fig. 6.4: after {r.iterations} IPOPT iterations ({r.status}, "
        f"{1e3 * r.solve_time:.0f} ms)"
    )


def fig6_5(plan: IWPPlan, tau_m: float = 0.7, check_points: int = 0) -> Figure:
    """Fig. 6.5: planned normalised torque ``|tau| / tau_m``.

    Parameters
    ----------
    plan : IWPPlan
        A plan carrying its model maps.
    tau_m : float, optional
        Normalisation [N m].
    check_points : int, optional
        The plan's check points per interval (marked, as the bound is enforced there too).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.linspace(plan.t_start, plan.t_end, 1201)
    tau = plan.dense_torque(t)
    tk = plan.t_start + plan.grid.times
    fig = Figure(figsize=(6.5, 3.5), layout="constrained")
    ax = fig.subplots()
    ax.plot(t, np.hypot(*tau.T) / tau_m, "C0", label="between nodes")
    ax.plot(tk, np.hypot(plan.nodes["tau_r"], plan.nodes["tau_l"]) / tau_m, "o", mfc="none",
            color="C0", label="nodes (bound enforced)")
    if check_points:
        tc = plan.t_start + check_times(plan.grid, check_points)
        tau_c = np.hypot(*plan.dense_torque(tc).T) / tau_m
        ax.plot(tc, tau_c, "x", color="C1", ms=4, label="check points (bound enforced)")
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("normalised torque |τ|/τm")
    ax.legend(fontsize=8)
    fig.suptitle(f"Fig. 6.5: planned torque, τm = {tau_m} N m")
    return fig


def fig6_6(results: Sequence[TrackingResult], labels: Sequence[str] | None = None) -> Figure:
    """Fig. 6.6: simulated minus planned ``x, y``, ``alpha``, ``theta`` and ``v``.

    Parameters
    ----------
    results : sequence of TrackingResult
        One or more tracking runs of the same plan (e.g. with and without feed-forward).
    labels : sequence of str, optional
        Legend entries.

    Returns
    -------
    matplotlib.figure.Figure
    """
    labels = list(labels) if labels is not None else [f"run {i}" for i in range(len(results))]
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    (ax_xy, ax_a), (ax_th, ax_v) = fig.subplots(2, 2)
    for i, (res, label) in enumerate(zip(results, labels, strict=True)):
        t, e = res.trajectory.t, res.errors
        ax_xy.plot(t, e["xo"], color=f"C{i}", label=f"x error, {label}")
        ax_xy.plot(t, e["yo"], color=f"C{i}", ls="--", label=f"y error, {label}")
        ax_a.plot(t, e["alpha"], color=f"C{i}", label=label)
        ax_th.plot(t, e["theta"], color=f"C{i}", label=label)
        ax_v.plot(t, e["v"], color=f"C{i}", label=label)
    for ax, label in (
        (ax_xy, "x, y error (m)"),
        (ax_a, "α error (rad)"),
        (ax_th, "θ error (rad)"),
        (ax_v, "v error (m/s)"),
    ):
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    ax_xy.legend(fontsize=7)
    ax_a.legend(fontsize=7)
    fig.suptitle("Fig. 6.6: tracking errors (simulated − planned)")
    return fig


def shown_plans(count: int, plans: int) -> list[int]:
    """The indices of the plans a receding-horizon figure draws: all of them up to ``plans``,
    else ``plans`` spread evenly from the first to the last (a real-time run makes a hundred;
    its first four alone showed the first seconds of it).

    Parameters
    ----------
    count : int
        Plans made.
    plans : int
        Plans to draw.

    Returns
    -------
    list of int
    """
    if count <= plans:
        return list(range(count))
    return sorted({round(float(k)) for k in np.linspace(0, count - 1, plans)})


def fig6_7(result: RecedingResult, state: str = "xo", plans: int = 4) -> Figure:
    """Fig. 6.7: plans of the receding horizon for one state component (the first ``plans``,
    or ``plans`` spread over a longer run: :func:`shown_plans`).

    Each plan's prediction is drawn over its horizon; the dots are the estimated start states
    (step 3 of Sec. 6.4) and the shaded bands the computation intervals.

    Parameters
    ----------
    result : RecedingResult
        A receding-horizon run.
    state : str, optional
        State to show (``"xo"``, ``"yo"``, ``"theta"``, ``"v"`` ...).
    plans : int, optional
        Number of plans drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from switchpot.nmpc.problems import IWP_STATE

    i_state = IWP_STATE.index(state)
    fig = Figure(figsize=(8.0, 4.0), layout="constrained")
    ax = fig.subplots()
    tr = result.trajectory
    ax.plot(tr.t, tr.x[:, i_state], "k", lw=1.5, label=f"{state}(t), simulated")
    index = shown_plans(len(result.plans), plans)
    shown = [result.plans[i] for i in index]
    for k, (i, plan) in enumerate(zip(index, shown, strict=True)):
        t = np.linspace(plan.t_start, plan.t_end, 301)
        label = f"plan {i} of {len(result.plans)}, from {plan.t_start:.1f} s"
        ax.plot(t, plan.dense(t)[state], color=f"C{k}", label=label)
        ax.plot(plan.t_start, plan.start[i_state], "o", color=f"C{k}")
    for k, i in enumerate(i for i in index if i < len(result.events)):
        # computation interval of each plan drawn, in its colour, slightly below the next one
        e = result.events[i]
        ax.axvspan(e.t_compute, e.t_start, ymin=0.0, ymax=0.04, color=f"C{k}", alpha=0.6)
    if shown:
        ax.set_xlim(0.0, shown[-1].t_end + 0.1 * result.horizon)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(state)
    ax.legend(fontsize=7)
    fig.suptitle(
        # two lines: in one, the title ran past the figure's edges
        "Fig. 6.7: NMPC with computation delay\n(bars: computation of each plan, "
        "dots: estimated start states)",
        fontsize=10,
    )
    return fig


def fig6_8(result: RecedingResult, plans: int = 4) -> Figure:
    """Fig. 6.8: plans (the first ``plans``, or ``plans`` spread over a longer run:
    :func:`shown_plans`) and the vehicle's path in the plane, with the way-points.

    Parameters
    ----------
    result : RecedingResult
        A receding-horizon run.
    plans : int, optional
        Number of plans drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(6.5, 5.5), layout="constrained")
    ax = fig.subplots()
    tr = result.trajectory
    count = len(result.plans)
    for k, i in enumerate(shown_plans(count, plans)):
        plan = result.plans[i]
        t = np.linspace(plan.t_start, plan.t_end, 301)
        d = plan.dense(t)
        label = f"plan {i} of {count} ({plan.t_start:.1f} s)"
        ax.plot(d["xo"], d["yo"], color=f"C{k}", lw=1, label=label)
        ax.plot(*plan.goal, "x", color=f"C{k}")
    ax.plot(tr.state("xo"), tr.state("yo"), "k", lw=1.5, label="simulated (perturbed plant)")
    wp = result.waypoints
    ax.plot(wp[:, 0], wp[:, 1], "ks--", mfc="none", lw=0.8, label="way-points")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    o = result.options
    fig.suptitle(
        f"Fig. 6.8: receding horizon, {o.mode} mode, Tp = {result.horizon:g} s, "
        f"model perturbed {100 * o.perturbation:g} %"
    )
    return fig
