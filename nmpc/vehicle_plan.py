"""A solved vehicle plan (:class:`VehiclePlan`): node samples, the plan between the nodes, and
the dense verification of its bounds that decides its verdict.

:class:`~switchpot.nmpc.vehicle.VehiclePlanner` returns one per solve. Between the nodes the
plan is the band-limited one the NLP describes: the inputs are the sinc interpolants of their
samples, the states the exact integrals of the sinc interpolants of their derivatives
``f(x_k, u_k)`` (at the nodes these are the node samples, by the collocation equalities).
:attr:`VehiclePlan.checks` measures every bound on that whole plan (refined maxima,
:func:`switchpot.nmpc.dense.refined_max`), not only at the nodes and check points where it was
enforced; :attr:`VehiclePlan.holds` is true when IPOPT solved the plan and every check holds.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from switchpot.errors import ProblemDefinitionError, shown
from switchpot.models.layout import PlanarLayout
from switchpot.nmpc.dense import refined_max
from switchpot.nmpc.sinc import SincGrid
from switchpot.nmpc.transcription import SolveResult

if TYPE_CHECKING:  # matplotlib is imported by the figure functions only: it is slow to import
    from matplotlib.figure import Figure

__all__ = [
    "FIGURES",
    "BoundCheck",
    "BoundSpec",
    "VehiclePlan",
    "inputs_figure",
    "path_figure",
    "states_figure",
]

#: Relative tolerance of the dense checks: IPOPT's constraint tolerance is 1e-6 and the peaks
#: are refined maxima.
CHECK_TOLERANCE = 1e-6

#: The figures :meth:`VehiclePlan.plot` draws (one function per figure, at the end).
FIGURES = ("path", "inputs", "states")


@dataclasses.dataclass(frozen=True)
class BoundSpec:
    """The bounds of a vehicle plan, as given (not backed off).

    Attributes
    ----------
    u_max : float or None
        ``|u|_2 <= u_max`` [input units].
    box : (tuple of float, tuple of float) or None
        ``u_lower <= u <= u_upper``, one number per input each.
    state : dict of str to (float, float)
        ``lower <= x_name <= upper`` per named state.
    input_names : tuple of str
        The inputs, in order.
    """

    u_max: float | None
    box: tuple[tuple[float, ...], tuple[float, ...]] | None
    state: Mapping[str, tuple[float, float]]
    input_names: tuple[str, ...]

    def input_scale(self) -> np.ndarray:
        """Scale ``s_i`` of each input in the effort cost: the tighter of ``u_max`` and the
        larger side of its box, 1 without a bound, shape ``(nu,)``."""
        s = np.full(len(self.input_names), np.inf)
        if self.u_max is not None:
            s[:] = self.u_max
        if self.box is not None:
            lo, hi = np.asarray(self.box[0]), np.asarray(self.box[1])
            s = np.minimum(s, np.maximum(np.abs(lo), np.abs(hi)))
        return np.where(np.isfinite(s), s, 1.0)

    def clip_inputs(self, U: np.ndarray) -> np.ndarray:
        """Input samples ``(K, nu)`` moved into the box and the norm ball."""
        U = np.asarray(U, dtype=float).copy()
        if self.box is not None:
            U = np.clip(U, self.box[0], self.box[1])
        if self.u_max is not None:
            norm = np.linalg.norm(U, axis=1, keepdims=True)
            U = np.where(norm > self.u_max, U * self.u_max / np.maximum(norm, 1e-300), U)
        return U


@dataclasses.dataclass(frozen=True)
class BoundCheck:
    """One verified bound of a plan (a row of its certificate table).

    Attributes
    ----------
    name : str
        ``"ipopt"``, ``"goal"``, ``"rest"``, ``"input_norm"``, ``"input[<name>]"``,
        ``"state[<name>]"`` or ``"corridor"``.
    value : float or str
        The measured quantity on the whole plan (IPOPT's status for ``"ipopt"``).
    limit : float or None
        Its limit (``value <= limit`` holds, to :data:`CHECK_TOLERANCE`).
    holds : bool
    unit : str
    meaning : str
        What ``value`` is.
    at_nodes : float or None
        The same quantity at the nodes only (where the bound is enforced), for comparison.
    time : float or None
        When ``value`` occurs [s, absolute].
    """

    name: str
    value: float | str
    limit: float | None
    holds: bool
    unit: str
    meaning: str
    at_nodes: float | None = None
    time: float | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-able, in the certificate-table layout (name, value, limit, holds, unit,
        meaning; plus ``at_nodes`` and ``time``)."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class VehiclePlan:
    """A solved vehicle plan: solver report, node samples, dense plan and verdict.

    Attributes
    ----------
    result : SolveResult
        IPOPT's report (status, iterations, times) and the raw node samples.
    grid : SincGrid
        The plan's grid; ``t_start`` shifts it to absolute time.
    t_start : float
        Absolute time of node 0 [s].
    model_name : str
        The compiled model's name.
    state_names, input_names : tuple of str
        Names of the columns of :attr:`states` and :attr:`inputs`.
    layout : PlanarLayout
        Position and heading of the state.
    start : numpy.ndarray
        Start state ``(nx,)``.
    goal : numpy.ndarray
        Goal pose ``(3,)`` [m, m, rad] (heading as used, wrapped).
    rest : numpy.ndarray
        Goal values of the other coordinates ``(n - 3,)``.
    states : numpy.ndarray
        ``(N + 1, nx)`` state samples at the nodes (row 0 is the start).
    inputs : numpy.ndarray
        ``(N + 1, nu)`` input samples at the nodes.
    derivatives : numpy.ndarray
        ``(N + 1, nx)`` ``f(x_k, u_k)`` at the nodes.
    bounds : BoundSpec
        The bounds as given.
    corridor : Corridor or None
        The bubbles the plan was asked to stay in (:class:`switchpot.nmpc.vehicle.Corridor`).
    offset : float
        Reference point ahead of the position [m].
    check_points : int
        Check points per interval the plan was solved with.
    margin : float
        Relative back-off of the enforced bounds [-].
    goal_tolerance : float
        Largest end-pose error that counts as reaching the goal [m, rad].
    terminal : str
        ``"equality"`` or ``"weighted"``.
    closest : VehiclePlan or None
        When an equality plan failed: the weighted plan closest to the goal
        (:func:`switchpot.nmpc.vehicle.plan_vehicle`).
    dynamics : casadi.Function or None
        The model's ``(x, u) -> xdot``, for :meth:`simulate`.
    """

    result: SolveResult
    grid: SincGrid
    t_start: float
    model_name: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    layout: PlanarLayout
    start: np.ndarray
    goal: np.ndarray
    rest: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    derivatives: np.ndarray
    bounds: BoundSpec
    corridor: object | None = None
    offset: float = 0.0
    check_points: int = 0
    margin: float = 0.0
    goal_tolerance: float = 1e-4
    terminal: str = "equality"
    closest: VehiclePlan | None = dataclasses.field(default=None, repr=False)
    dynamics: object | None = dataclasses.field(default=None, repr=False, compare=False)

    # -- solver report --------------------------------------------------------------------
    @property
    def status(self) -> str:
        """IPOPT's return status."""
        return self.result.status

    @property
    def success(self) -> bool:
        """Whether IPOPT reported a usable solution."""
        return self.result.success

    @property
    def iterations(self) -> int:
        """IPOPT iterations."""
        return self.result.iterations

    @property
    def solve_time(self) -> float:
        """Wall time of the solve [s]."""
        return self.result.solve_time

    @property
    def times(self) -> np.ndarray:
        """Absolute node times ``(N + 1,)`` [s]."""
        return self.t_start + self.grid.T * np.arange(self.grid.N + 1)

    @property
    def t_end(self) -> float:
        """Absolute time of the last node [s]."""
        return self.t_start + self.grid.horizon

    # -- the plan between the nodes -------------------------------------------------------
    def _relative(self, times: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float)) - self.t_start
        return np.clip(t, 0.0, self.grid.horizon)

    def dense_states(self, times: np.ndarray) -> np.ndarray:
        """Planned states ``(m, nx)`` at absolute ``times`` ``(m,)`` [s]: ``x_0 + int_0^t``
        of the sinc interpolant of ``f(x_k, u_k)``; outside the horizon the end (or start)
        state."""
        g = SincGrid(self.grid.N, self.grid.T)
        return self.start[None, :] + g.integration(self._relative(times), 1) @ self.derivatives

    def dense_inputs(self, times: np.ndarray) -> np.ndarray:
        """Planned inputs ``(m, nu)`` at absolute ``times`` [s]: the sinc interpolants of the
        input samples (clipped to the horizon)."""
        g = SincGrid(self.grid.N, self.grid.T)
        return g.interpolation(self._relative(times)) @ self.inputs

    def dense(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """Every state and input at absolute ``times`` ``(m,)``, by name, each ``(m,)``."""
        X, U = self.dense_states(times), self.dense_inputs(times)
        out = {name: X[:, i] for i, name in enumerate(self.state_names)}
        out.update({name: U[:, i] for i, name in enumerate(self.input_names)})
        return out

    def reference_points(self, states: np.ndarray) -> np.ndarray:
        """Reference points ``(m, 2)`` [m] of states ``(m, nx)``: the position, ``offset``
        ahead along the heading."""
        X = np.atleast_2d(states)
        p = X[:, list(self.layout.position)]
        if self.offset == 0.0:
            return p
        h = X[:, self.layout.heading]
        return p + self.offset * np.column_stack([np.cos(h), np.sin(h)])

    def simulate(self, steps_per_interval: int = 20) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the planned inputs through the model with classical RK4 (open loop).

        Parameters
        ----------
        steps_per_interval : int, optional
            RK4 steps per node interval.

        Returns
        -------
        tuple of numpy.ndarray
            Absolute times ``(M,)`` [s] and states ``(M, nx)``, ``M = N steps + 1``.
        """
        if self.dynamics is None:
            raise ProblemDefinitionError(
                "this plan carries no model dynamics to simulate (build it with a planner)."
            )
        fn = self.dynamics

        def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
            return np.asarray(fn(x, u)).ravel()

        h = self.grid.T / steps_per_interval
        t = self.t_start + h * np.arange(self.grid.N * steps_per_interval + 1)
        # the inputs at every step's start, middle and end
        half = self.dense_inputs(np.r_[t, t[:-1] + h / 2])
        u_at, u_mid = half[: t.size], half[t.size :]
        X = np.empty((t.size, self.start.size))
        X[0] = self.start
        for i in range(t.size - 1):
            x, ua, um, ub = X[i], u_at[i], u_mid[i], u_at[i + 1]
            k1 = f(x, ua)
            k2 = f(x + h / 2 * k1, um)
            k3 = f(x + h / 2 * k2, um)
            k4 = f(x + h * k3, ub)
            X[i + 1] = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return t, X

    # -- verification ---------------------------------------------------------------------
    @functools.cached_property
    def end_errors(self) -> dict[str, float]:
        """End-pose errors: ``position`` [m], ``heading`` [rad], ``others`` (largest, in the
        coordinates' units) and ``speed`` (largest ``|nu_N|``)."""
        lay, x = self.layout, self.states[-1]
        return {
            "position": float(np.hypot(*(x[list(lay.position)] - self.goal[:2]))),
            "heading": float(abs(x[lay.heading] - self.goal[2])),
            "others": float(np.max(np.abs(x[list(lay.others)] - self.rest), initial=0.0)),
            "speed": float(np.max(np.abs(x[lay.n :]), initial=0.0)),
        }

    @functools.cached_property
    def checks(self) -> tuple[BoundCheck, ...]:
        """Every bound verified on the whole band-limited plan (module docstring)."""
        N, T0, Tp = self.grid.N, self.t_start, self.grid.horizon
        out = [
            BoundCheck("ipopt", self.status, None, self.success, "", "IPOPT solved the plan")
        ]
        e = self.end_errors
        goal_error = max(e["position"], e["heading"], e["others"])
        out.append(
            BoundCheck(
                "goal", goal_error, self.goal_tolerance, goal_error <= self.goal_tolerance,
                "m, rad", "largest end error of the position [m], heading and other "
                "coordinates [rad] against the goal pose",
            )
        )
        rest_tol = 1e-5
        out.append(
            BoundCheck(
                "rest", e["speed"], rest_tol, e["speed"] <= rest_tol, "",
                "largest |nu| at the end (the plan ends at rest)",
            )
        )  # fmt: skip

        def add(name: str, value_fn, limit: float, unit: str, meaning: str, nodes: float):
            value, when = refined_max(value_fn, T0, Tp, N)
            tol = CHECK_TOLERANCE * max(1.0, abs(limit))
            out.append(
                BoundCheck(name, value, limit, value <= limit + tol, unit, meaning, nodes, when)
            )

        bs = self.bounds
        if bs.u_max is not None:
            add(
                "input_norm",
                lambda t: np.linalg.norm(self.dense_inputs(t), axis=1),
                bs.u_max,
                "input units",
                "max |u|_2 on the whole plan, nodes and between them",
                float(np.linalg.norm(self.inputs, axis=1).max()),
            )
        if bs.box is not None:
            for i, (name, lo, hi) in enumerate(zip(self.input_names, *bs.box, strict=True)):
                add(
                    f"input[{name}]",
                    lambda t, i=i, lo=lo, hi=hi: _excess(self.dense_inputs(t)[:, i], lo, hi),
                    0.0,
                    "input units",
                    f"largest excess of {name} beyond [{lo:g}, {hi:g}] on the whole plan "
                    "(negative: the least room left)",
                    float(_excess(self.inputs[:, i], lo, hi).max()),
                )
        for name, (lo, hi) in bs.state.items():
            i = self.state_names.index(name)
            add(
                f"state[{name}]",
                lambda t, i=i, lo=lo, hi=hi: _excess(self.dense_states(t)[:, i], lo, hi),
                0.0,
                "",
                f"largest excess of {name} beyond [{lo:g}, {hi:g}] on the whole plan "
                "(negative: the least room left)",
                float(_excess(self.states[:, i], lo, hi).max()),
            )
        if self.corridor is not None:
            corridor = self.corridor
            add(
                "corridor",
                lambda t: corridor.excess(self.reference_points(self.dense_states(t))),
                0.0,
                "m",
                "largest distance of the reference point outside the union of the bubbles "
                "(negative: the least clearance to their boundary)",
                float(corridor.excess(self.reference_points(self.states)).max()),
            )
        return tuple(out)

    @property
    def holds(self) -> bool:
        """IPOPT solved the plan, it reaches the goal at rest, and every bound holds on the
        whole plan."""
        return all(c.holds for c in self.checks)

    @property
    def violations(self) -> list[str]:
        """Names of the checks that do not hold."""
        return [c.name for c in self.checks if not c.holds]

    def check(self, name: str) -> BoundCheck:
        """The check called ``name``.

        Raises
        ------
        ProblemDefinitionError
            No such check on this plan.
        """
        for c in self.checks:
            if c.name == name:
                return c
        raise ProblemDefinitionError(
            f"no check {shown(name)} on this plan; it has {[c.name for c in self.checks]}."
        )

    # -- reports --------------------------------------------------------------------------
    def summary(self) -> dict[str, object]:
        """JSON-able: solver report, start and goal, end errors, checks and verdict."""
        lay = self.layout
        end = self.states[-1]
        out: dict[str, object] = {
            **self.result.summary(),
            "model": self.model_name,
            "states": list(self.state_names),
            "inputs": list(self.input_names),
            "N": self.grid.N,
            "T_s": self.grid.T,
            "horizon_s": self.grid.horizon,
            "check_points": self.check_points,
            "bound_margin": self.margin,
            "terminal": self.terminal,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "end_pose": [float(end[lay.position[0]]), float(end[lay.position[1]]),
                         float(end[lay.heading])],
            "end_errors": dict(self.end_errors),
            "max_input_norm_nodes": float(np.linalg.norm(self.inputs, axis=1).max()),
            "offset_m": self.offset,
            "checks": [c.as_dict() for c in self.checks],
            "holds": self.holds,
            "violations": self.violations,
        }  # fmt: skip
        if self.corridor is not None:
            out["corridor"] = {
                "bubbles": len(self.corridor),
                "centres": self.corridor.centres.tolist(),
                "radii": self.corridor.radii.tolist(),
            }
        if self.closest is not None:
            out["closest_plan"] = self.closest.summary()
        return out

    def certificate(self) -> dict[str, object]:
        """The verdict in the layout every certificate of the toolkit has (``holds``,
        ``violations``, ``checks``; :mod:`switchpot.certificates` reads it by structure)."""
        return {
            "holds": self.holds,
            "violations": self.violations,
            "checks": [
                {k: v for k, v in c.as_dict().items() if k in ("name", "value", "limit",
                                                               "holds", "unit", "meaning")}
                for c in self.checks
            ],
            "ipopt_status": self.status,
            "iterations": self.iterations,
            "solve_time_ms": 1e3 * self.solve_time,
        }  # fmt: skip

    def plot(self, which: str = "path", **options: object) -> Figure:
        """One figure of the plan: :func:`path_figure`, :func:`inputs_figure` or
        :func:`states_figure`.

        Parameters
        ----------
        which : {"path", "inputs", "states"}
            The path in the plane (with the corridor), the inputs against their bounds, or the
            states.
        **options
            Passed to the figure's function (the path's ``circles``, ``segments``,
            ``bounds``: obstacles to draw).

        Returns
        -------
        matplotlib.figure.Figure
        """
        if which not in FIGURES:
            raise ProblemDefinitionError(f"unknown figure {shown(which)}; use one of {FIGURES}.")
        return _FIGURE_FUNCTIONS[which](self, **options)


def _excess(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``max(x - hi, lo - x)`` elementwise (an open side counts as never exceeded)."""
    up = values - hi if math.isfinite(hi) else np.full_like(values, -np.inf)
    down = lo - values if math.isfinite(lo) else np.full_like(values, -np.inf)
    out = np.maximum(up, down)
    return np.where(np.isfinite(out), out, -1e300)


# -- figures: one function per figure, each returning a matplotlib Figure (no pyplot state:
# headless and in notebooks alike; save with fig.savefig(path)) -----------------------------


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
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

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
    from matplotlib.figure import Figure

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
    from matplotlib.figure import Figure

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


_FIGURE_FUNCTIONS = {"path": path_figure, "inputs": inputs_figure, "states": states_figure}
