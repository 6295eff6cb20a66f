"""Sinc-collocation NMPC for any planar vehicle, from its compiled model (SPEC section 7).

:class:`VehiclePlanner` poses a rest-to-rest plan for a compiled model whose state is ``x = [q;
nu]`` (coordinates ``q``, reduced speeds ``nu``) and whose inputs are ``u``, on the same
machinery as the wheeled pendulum's planner: an :class:`~switchpot.nmpc.ocp.OptimalControlProblem`
collocated on a :class:`~switchpot.nmpc.sinc.SincGrid` and solved by IPOPT through
:class:`~switchpot.nmpc.transcription.Transcription` (every solve under the interrupt guard of
:mod:`switchpot.nmpc.solver_interrupts`).

The problem. Every state is a slow state of the OCP: its samples at the nodes ``1..N`` are
decisions, tied by the exact integral form of ``xdot = f(x, u)`` (the model's own
``dynamics``) at every node, ``x_j = x_0 + sum_k W[j, k] f(x_k, u_k)``; the inputs ``u`` are
decision samples, band-limited between the nodes (sinc interpolation). The positions are OCP
quadratures instead (known at the end only) when nothing needs them at the nodes
(:attr:`VehiclePlanner.quadrature_names`): fewer decisions, the same plan. Nothing is
vehicle-specific: the unicycle with its wheel torques, the tricycle with its steering and drive
torques, and any registered model with ``x = [q; nu]`` and a planar position and heading
(:func:`switchpot.models.layout.planar_layout`, by name or given) plan alike.

- Ends: the start state ``x_0`` (a pose with the other coordinates at their rest values and
  ``nu = 0``, or a full state) is a parameter of the NLP; at the end ``nu_N = 0``, and (with
  ``hold_at_end``) ``nudot_N = f(x_N, u_N)[n:] = 0``, so that the vehicle stays at rest after
  the plan. The goal pose ``[x, y, heading]`` with the other coordinates at their rest values
  is a terminal *equality* (``terminal = "equality"``, the default: the end point is exact and
  an unreachable goal is reported by IPOPT), or the pose error enters the cost as a weighted,
  smoothed norm (``"weighted"``: the closest plan to a goal that cannot be reached, as the
  wheeled-pendulum planner does; the other coordinates stay equalities).
- Cost: the effort ``int sum_i (u_i / s_i)^2 dt`` with the exact sinc quadrature, ``s_i`` the
  input's bound (``u_max`` or the larger side of its box). Rest to rest in a fixed horizon, the
  minimum-effort plan is unique in the directions that matter; turning is not free.
- Bounds: the inputs in a 2-norm ball ``|u|_2 <= u_max`` (a path constraint) or in a box
  ``u_lower <= u <= u_upper`` (simple bounds), named states in boxes (``state_bounds``). With
  ``check_points = c`` they are imposed at ``c`` more points per node interval too, backed off
  by :func:`vehicle_bound_margin`; the plan's own dense verification
  (:class:`~switchpot.nmpc.vehicle_plan.VehiclePlan`) measures every bound on the whole plan
  and decides its ``holds``.
- Corridor (optional): a chain of bubbles ``(centres (K, 2), radii (K,))`` from start to goal
  (each radius already reduced by the robot's radius: the reference point's free disc) becomes
  the convex constraints ``|p(t) - c_k|^2 <= R_k^2`` at the nodes and check points of the time
  slot given to bubble ``k`` (:func:`bubble_slots`); ``p`` is the position, or a reference point
  ``offset`` metres ahead along the heading. The plan then goes through a map, not only across
  open space.

Slot assignment (:func:`bubble_slots`). The initial guess travels the polyline ``start -> c_0
-> ... -> c_{K-1} -> goal`` with a raised-cosine speed (at rest at both ends, so its timing is
the path length through the chain under a rest-to-rest time law), after turning on the spot
towards it. Bubble ``k`` gets the times between the guess passing ``c_{k-1}`` and passing
``c_k`` (bubble 0 from the start, the last bubble to the end), widened by half a constraint
spacing ``h = T / (c + 1)`` on both sides: so the constraint point nearest each slot boundary
carries both neighbouring bubbles, and every bubble, however short its slot, gets a point. At
each boundary the guess sits at ``c_k``, inside both bubbles (the chain must have each centre
strictly inside the next bubble, as :func:`switchpot.planner.densify_chain` makes it), and in
between it runs from ``c_{k-1}`` (inside bubble ``k``) to ``c_k`` (its centre): the guess meets
the corridor constraints (but for the half-spacing widening of the slots).

The bubble centres and radii are NLP parameters, one set of ``corridor_bubbles`` (the most
bubbles a point carries, :func:`bubbles_per_point`) per constraint point: a planner built once
plans through any chain that needs no more. This module imports only the floors below
``switchpot.nmpc`` (no :mod:`switchpot.planner`): a corridor is plain arrays; reading a map and
planning its chain is :mod:`switchpot.kinds.nmpc_vehicle`'s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from switchpot import codegen
from switchpot.errors import (
    InfeasibleProblemError,
    LayoutError,
    ProblemDefinitionError,
    shown,
)
from switchpot.fields import check_fields, field
from switchpot.models.layout import PlanarLayout, planar_layout
from switchpot.nmpc.collocation import FORMULATIONS
from switchpot.nmpc.ocp import (
    MAX_CHECK_POINTS,
    Constraint,
    NodeVariables,
    OptimalControlProblem,
    check_check_points,
)
from switchpot.nmpc.sinc import SincGrid
from switchpot.nmpc.transcription import SolveResult, Transcription
from switchpot.nmpc.vehicle_plan import BoundSpec, VehiclePlan

__all__ = [
    "Corridor",
    "Guess",
    "VehicleMaps",
    "VehiclePlanParameters",
    "VehiclePlanner",
    "bubble_slots",
    "bubbles_per_point",
    "goal_pose_of",
    "initial_guess",
    "plan_vehicle",
    "vehicle_bound_margin",
]

#: A constraint point's unused corridor slots repeat its first bubble with the radius grown by
#: this much [m]: never active (the point lies in the first bubble), yet of the same scale as
#: the active rows (a huge padding radius would put a 1e8 slack into IPOPT's barrier).
PAD_GROWTH = 1.0

#: Worst ``|u|_2`` overshoot between the nodes without check points, measured on the unicycle's
#: rest-to-rest plans with an active torque bound (15.3 % over 8 goals, ``T = 0.13 s``), rounded
#: up: the constant of :func:`vehicle_bound_margin`.
VEHICLE_OVERSHOOT_BETWEEN_NODES = 0.17


def vehicle_bound_margin(check_points: int) -> float:
    """Back-off of a vehicle plan's bounds: ``0.17 / (c + 1)^1.5``, 0 for ``c = 0``.

    The wheeled pendulum's rule (:func:`switchpot.nmpc.problems.auto_bound_margin`, peaks
    shrinking as ``1 / (c + 1)^2``) is too small here: a vehicle plan's inputs are sampled
    directly, and its largest overshoot is the ringing of the band-limited input next to the
    ends of the plan (the first and last intervals, where an input at its bound meets the rest
    before and after the plan), which falls more slowly with the check points. Measured on the
    unicycle (8 goals at an active torque bound, ``T = 0.13 s``): the dense peak exceeds the
    enforced bound by 15 % without check points, by 4.8 % with one, 1.7 % with two; with this
    back-off (6.0 % and 3.3 %) every plan stays within ``u_max`` (peaks 0.985 and 0.991 of
    it). An empirical rule, not a proof: every plan's own dense checks decide its verdict.

    Parameters
    ----------
    check_points : int
        Check points per node interval.

    Returns
    -------
    float
        Relative margin [-].
    """
    c = check_check_points(check_points)
    return 0.0 if c == 0 else VEHICLE_OVERSHOOT_BETWEEN_NODES / (c + 1) ** 1.5


@dataclasses.dataclass(frozen=True)
class VehiclePlanParameters:
    """Grid, bounds and cost choices of a vehicle plan; each field's unit, bound and meaning
    are declared with it. Units of the inputs are the model's own (N m for wheel torques)."""

    N: int = field(
        30,
        integer=True,
        doc="Number of sinc intervals (``N + 1`` nodes), ``>= 2`` (the grid's own check).",
    )
    T: float = field(
        0.2, unit="s", doc="Sample spacing, ``> 0`` (the grid's own check); horizon ``N T``."
    )
    u_max: float | None = field(
        None,
        gt=0,
        optional=True,
        error=InfeasibleProblemError,
        unit="input units",
        doc="2-norm input bound ``|u|_2 <= u_max`` (the unicycle's Table 3.1: 0.7 N m); None: "
        "no norm bound.",
    )
    u_lower: tuple[float, ...] | None = field(
        None,
        checked=False,
        unit="input units",
        doc="Lower side of a box on the inputs, one number per input (with ``u_upper``).",
    )
    u_upper: tuple[float, ...] | None = field(
        None,
        checked=False,
        unit="input units",
        doc="Upper side of a box on the inputs, one number per input (with ``u_lower``).",
    )
    state_bounds: tuple[tuple[str, float, float], ...] = field(
        (),
        checked=False,
        doc="Boxes on named states, ``((name, lower, upper), ...)``, e.g. ``(('beta', -1.0, "
        "1.0),)`` [the state's unit]; -inf / inf leave a side open.",
    )
    terminal: str = field(
        "equality",
        choices=("equality", "weighted"),
        doc="Goal pose as a terminal equality (exact end point), or as the weighted, smoothed "
        "norm of the pose error in the cost (the closest plan to an unreachable goal).",
    )
    terminal_weight: float = field(
        100.0,
        gt=0,
        unit="1/m",
        doc="Weight of the pose error in the cost with ``terminal = 'weighted'`` (100: a "
        "centimetre of miss costs as much as one second at full effort).",
    )
    heading_scale: float = field(
        0.2,
        gt=0,
        unit="m/rad",
        doc="Length that makes the heading error comparable to the position error in the "
        "weighted terminal cost.",
    )
    terminal_smoothing: float = field(
        1e-3, gt=0, unit="m", doc="``eps`` of the smoothed terminal norm ``sqrt(e^2 + eps^2)``."
    )
    goal_tolerance: float = field(
        1e-4,
        gt=0,
        unit="m (rad)",
        doc="Largest end-point (and end-heading) error for which a plan counts as reaching "
        "the goal.",
    )
    hold_at_end: bool = field(
        True,
        flag=True,
        doc="Also require ``nudot = f(x_N, u_N)[n:] = 0`` at the end, so the vehicle stays at "
        "rest after the plan (zero torque for a vehicle without gravity).",
    )
    wrap_heading: bool = field(
        True,
        flag=True,
        doc="Take the goal heading modulo 2 pi: the equivalent nearest to the heading with "
        "which the initial guess arrives (no needless full turns).",
    )
    check_points: int = field(
        1,
        integer=True,
        doc="Extra points per node interval where the bounds and the corridor are also "
        f"imposed, ``0..{MAX_CHECK_POINTS}``; 0 = at the nodes only (the plan then overshoots "
        "between them, and its verdict says so).",
    )
    bound_margin: float | None = field(
        None,
        ge=0,
        lt=0.5,
        doc="Relative back-off of the input and state bounds where they are enforced; None: "
        ":func:`vehicle_bound_margin` of ``check_points``.",
        why="a relative back-off of the enforced bounds (None: the automatic one)",
    )
    offset: float = field(
        0.0,
        unit="m",
        doc="Distance of the corridor's reference point ahead of the position, along the "
        "heading (0: the position itself).",
    )
    corridor_bubbles: int = field(
        0,
        integer=True,
        ge=0,
        le=16,
        doc="Bubbles per constraint point the NLP is built for (0: no corridor); "
        ":func:`bubbles_per_point` says how many a chain needs (2 unless its slots are "
        "shorter than the constraint spacing).",
    )
    formulation: str = field(
        "condensed",
        choices=FORMULATIONS,
        doc="NLP formulation of :class:`~switchpot.nmpc.transcription.Transcription`.",
    )
    max_iter: int = field(200, integer=True, ge=1, doc="IPOPT iteration cap.")

    def __post_init__(self) -> None:
        SincGrid(self.N, self.T)  # raises GridError with a clear message
        check_check_points(self.check_points)
        check_fields(self, ProblemDefinitionError)
        if (self.u_lower is None) != (self.u_upper is None):
            raise ProblemDefinitionError(
                "an input box needs both sides: give u_lower and u_upper (one number per "
                "input each), or neither."
            )
        if self.u_lower is not None:
            lo = np.asarray(self.u_lower, dtype=float).reshape(-1)
            hi = np.asarray(self.u_upper, dtype=float).reshape(-1)
            if lo.size != hi.size or np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
                raise ProblemDefinitionError(
                    f"u_lower = {shown(self.u_lower)} and u_upper = {shown(self.u_upper)} must "
                    "be numbers, as many on each side."
                )
            if not np.all(lo < hi) or not np.all(lo <= 0) or not np.all(hi >= 0):
                raise InfeasibleProblemError(
                    f"the input box [{shown(self.u_lower)}, {shown(self.u_upper)}] must have "
                    "lower < upper and contain 0 (the vehicle rests with zero input at the "
                    "ends); widen it."
                )
        for entry in self.state_bounds:
            if (
                not isinstance(entry, (tuple, list))
                or len(entry) != 3
                or not isinstance(entry[0], str)
            ):
                raise ProblemDefinitionError(
                    f"state_bounds entry {shown(entry)} must be (name, lower, upper)."
                )
            name, lo, hi = entry
            if math.isnan(float(lo)) or math.isnan(float(hi)) or not float(lo) < float(hi):
                raise InfeasibleProblemError(
                    f"the bound of {name} is [{shown(lo)}, {shown(hi)}]: it needs lower < upper "
                    "(use -inf / inf for an open side)."
                )
        names = [entry[0] for entry in self.state_bounds]
        if len(set(names)) != len(names):
            raise ProblemDefinitionError(f"state_bounds names a state twice: {names}.")
        if not math.isfinite(self.offset):
            raise ProblemDefinitionError(f"offset = {shown(self.offset)} must be finite [m].")

    @property
    def horizon(self) -> float:
        """``Tp = N T`` [s]."""
        return self.N * self.T

    @property
    def margin(self) -> float:
        """The relative back-off in use: ``bound_margin``, or the automatic one [-]."""
        if self.bound_margin is not None:
            return self.bound_margin
        return vehicle_bound_margin(self.check_points)

    @property
    def spacing(self) -> float:
        """Spacing of the constraint points (nodes and check points), ``T / (c + 1)`` [s]."""
        return self.T / (self.check_points + 1)


# -- corridor ---------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class Corridor:
    """A chain of bubbles from the start (index 0) to the goal (last), as plain arrays.

    Attributes
    ----------
    centres : numpy.ndarray
        ``(K, 2)`` bubble centres [m].
    radii : numpy.ndarray
        ``(K,)`` free radii [m] *for the reference point* (a bubble's clearance less the robot
        radius), ``> 0``.

    Raises
    ------
    ProblemDefinitionError
        Wrong shapes, non-finite values, a radius ``<= 0``, or a centre that does not lie
        strictly inside the next bubble (a chain straight from
        :func:`switchpot.planner.plan_bubbles` has each centre on the next bubble's boundary:
        shrink and densify it with :func:`switchpot.planner.densify_chain`).
    """

    centres: np.ndarray
    radii: np.ndarray

    def __post_init__(self) -> None:
        c = np.array(self.centres, dtype=float)
        r = np.array(self.radii, dtype=float).reshape(-1)
        if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] != r.size or r.size < 1:
            raise ProblemDefinitionError(
                f"a corridor is centres (K, 2) and radii (K,) with K >= 1; got shapes "
                f"{c.shape} and {r.shape}."
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r))):
            raise ProblemDefinitionError("the corridor's centres and radii must be finite.")
        if np.any(r <= 0):
            k = int(np.flatnonzero(r <= 0)[0])
            raise ProblemDefinitionError(
                f"bubble {k} of the corridor has radius {r[k]:.4g} m <= 0: the robot does not "
                "fit there (radii are the clearance less the robot radius)."
            )
        gaps = np.linalg.norm(np.diff(c, axis=0), axis=1)
        bad = np.flatnonzero(gaps >= r[1:])
        if bad.size:
            k = int(bad[0])
            raise ProblemDefinitionError(
                f"the centre of bubble {k} ({c[k, 0]:.4g}, {c[k, 1]:.4g}) is not strictly inside "
                f"bubble {k + 1} (distance {gaps[k]:.4g} m, radius {r[k + 1]:.4g} m): consecutive "
                "bubbles must overlap around each centre; shrink and densify the chain "
                "(switchpot.planner.densify_chain(chain, scene, shrink=robot_radius))."
            )
        c.setflags(write=False)
        r.setflags(write=False)
        object.__setattr__(self, "centres", c)
        object.__setattr__(self, "radii", r)

    def __len__(self) -> int:
        return int(self.radii.size)

    def simplified(self, depth: float = 0.8) -> Corridor:
        """The same corridor with the bubbles it can do without: from each kept bubble, the
        farthest later bubble whose ``depth`` share of its radius still contains the kept
        bubble's centre is kept next (so each kept centre lies inside the next kept bubble, and
        the polyline through the kept centres stays in their union).

        Parameters
        ----------
        depth : float, optional
            In ``(0, 1)``: how deep a kept centre must lie in the next kept bubble.

        Returns
        -------
        Corridor
            With the first and last bubbles, and fewer in between (fewer, longer time slots:
            fewer constraints and an easier NLP).
        """
        if not 0.0 < depth < 1.0:
            raise ProblemDefinitionError(f"depth = {shown(depth)} must lie in (0, 1).")
        c, r = self.centres, self.radii
        kept = [0]
        while kept[-1] < len(r) - 1:
            a = kept[-1]
            reach = np.flatnonzero(np.linalg.norm(c[a + 1 :] - c[a], axis=1) < depth * r[a + 1 :])
            kept.append(a + 1 + int(reach[-1]) if reach.size else a + 1)
        return Corridor(c[kept], r[kept])

    def excess(self, points: np.ndarray) -> np.ndarray:
        """How far each point lies outside the union of the bubbles [m], ``(m,)`` (``<= 0``:
        inside one of them).

        Parameters
        ----------
        points : numpy.ndarray
            ``(m, 2)`` points [m].
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        d = np.linalg.norm(p[:, None, :] - self.centres[None, :, :], axis=2) - self.radii
        return d.min(axis=1)


def bubble_slots(
    boundaries: np.ndarray, times: np.ndarray, spacing: float
) -> list[tuple[int, ...]]:
    """The bubbles each constraint point must lie in (module docstring: slot assignment).

    Parameters
    ----------
    boundaries : numpy.ndarray
        ``(K - 1,)`` non-decreasing times [s] at which the guess passes the centres ``c_0 ..
        c_{K-2}``: bubble ``k`` owns ``[boundaries[k - 1], boundaries[k]]`` (bubble 0 from
        ``-inf``, the last to ``+inf``).
    times : numpy.ndarray
        ``(P,)`` constraint-point times [s] (nodes and check points, increasing).
    spacing : float
        Constraint spacing ``h`` [s]: each slot is widened by ``h / 2`` on both sides.

    Returns
    -------
    list of tuple of int
        For every point the (increasing) bubble indices it must lie in; each bubble appears at
        least once, and the point nearest each boundary carries both neighbours.
    """
    b = np.asarray(boundaries, dtype=float).reshape(-1)
    lo = np.r_[-np.inf, b] - spacing / 2  # slot k: [lo_k, hi_k]
    hi = np.r_[b, np.inf] + spacing / 2
    t = np.asarray(times, dtype=float).reshape(-1)
    inside = (t[:, None] >= lo[None, :] - 1e-12) & (t[:, None] <= hi[None, :] + 1e-12)
    return [tuple(int(k) for k in np.flatnonzero(row)) for row in inside]


def bubbles_per_point(slots: Sequence[Sequence[int]]) -> int:
    """The most bubbles one constraint point carries (the ``corridor_bubbles`` a planner needs
    for these slots)."""
    return max((len(s) for s in slots), default=0)


# -- the route of the initial guess -------------------------------------------------------


class _Route:
    """A polyline with its arclength: the path of the initial guess."""

    def __init__(self, points: np.ndarray) -> None:
        given = np.asarray(points, dtype=float)
        pts = [given[0]]
        vertex = [0]  # the vertex of the route each given point became (repeats merged)
        for p in given[1:]:
            if np.linalg.norm(p - pts[-1]) > 1e-9:
                pts.append(p)
            vertex.append(len(pts) - 1)
        self.points = np.array(pts)
        seg = np.diff(self.points, axis=0)
        self.lengths = np.linalg.norm(seg, axis=1)
        self.s = np.r_[0.0, np.cumsum(self.lengths)]
        self.length = float(self.s[-1])
        self.tangents = np.arctan2(seg[:, 1], seg[:, 0]) if seg.size else np.zeros(0)
        #: arclength [m] at each given point, in order
        self.given_s = self.s[vertex]

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points ``(m, 2)`` and segment indices ``(m,)`` at arclengths ``s``."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        if self.lengths.size == 0:
            return np.repeat(self.points[:1], s.size, axis=0), np.zeros(s.size, dtype=int)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.lengths.size - 1)
        frac = (s - self.s[i]) / self.lengths[i]
        return self.points[i] + frac[:, None] * (self.points[i + 1] - self.points[i]), i


def _unwrapped(angles: np.ndarray, start: float) -> np.ndarray:
    """``angles`` made continuous, starting from the equivalent of ``angles[0]`` nearest
    ``start``."""
    out = np.empty(len(angles))
    prev = start
    for i, a in enumerate(angles):
        prev = prev + math.remainder(a - prev, 2 * math.pi)
        out[i] = prev
    return out


def _smoothstep(s: np.ndarray) -> np.ndarray:
    """``0 -> 1`` with zero slope at both ends (raised cosine)."""
    s = np.clip(s, 0.0, 1.0)
    return (1.0 - np.cos(np.pi * s)) / 2.0


@dataclasses.dataclass(frozen=True)
class Guess:
    """A cold-start guess (:func:`initial_guess`).

    Attributes
    ----------
    samples : dict of str to numpy.ndarray
        Node samples ``(N + 1,)`` of every state and input, by name.
    goal_heading : float
        The goal heading used [rad] (wrapped when ``wrap_heading``).
    boundaries : numpy.ndarray
        ``(K - 1,)`` times [s] at which the guess passes the corridor's centres but the last
        (the slot boundaries of :func:`bubble_slots`); empty without a corridor.
    """

    samples: dict[str, np.ndarray]
    goal_heading: float
    boundaries: np.ndarray


# -- the model's maps -----------------------------------------------------------------------


class VehicleMaps:
    """What the planner reads from a compiled model: layout, dynamics, rest values.

    Parameters
    ----------
    compiled : codegen.CompiledModel
        A reduced model with ``x = [q; nu]`` (it has ``S(q)``, shape ``(n, m)``, and ``nx = n +
        m``).
    position : sequence of two str, optional
        Position coordinates; default by name (``x, y`` or ``xc, yc``).
    heading : str, optional
        Heading coordinate; default ``theta``.
    rest : mapping of str to float, optional
        Rest value of every coordinate other than the position and heading (default 0).

    Attributes
    ----------
    layout : PlanarLayout
        Which coordinates are the position and the heading.
    n, m : int
        Sizes of ``q`` and ``nu``.
    state_names, input_names : tuple of str
        The model's, in vector order.
    f : casadi.Function
        ``(x[nx], u[nu]) -> xdot[nx]``, the model's ``dynamics``.
    drift, gain : casadi.Function
        ``x -> nudot(x, 0)`` ``(m,)`` and ``x -> d nudot / du (x, 0)`` ``(m, nu)``: the speed
        rows linearised in the inputs (for initial guesses).
    rest : numpy.ndarray
        Rest values of :attr:`PlanarLayout.other_names`.

    Raises
    ------
    LayoutError
        Not a planar ``x = [q; nu]`` model, or ``rest`` naming a coordinate it does not have.
    """

    def __init__(
        self,
        compiled: codegen.CompiledModel,
        *,
        position: Sequence[str] | None = None,
        heading: str | None = None,
        rest: Mapping[str, float] | None = None,
    ) -> None:
        self.compiled = compiled
        self.layout = _layout(compiled, position, heading)
        self.n, self.m = self.layout.n, self.layout.m
        self.state_names = tuple(compiled.state_names)
        self.input_names = tuple(compiled.input_names)
        self.rest = np.array(self.layout.per_other(rest, 0.0, "rest", compiled.name))
        x, u = ca.SX.sym("x", compiled.nx), ca.SX.sym("u", compiled.nu)
        xdot = compiled.dynamics(x, u)
        zero = ca.DM.zeros(compiled.nu)
        n = self.n
        self.f = ca.Function("vehicle_f", [x, u], [xdot], ["x", "u"], ["xdot"])
        self.drift = ca.Function("vehicle_drift", [x], [ca.substitute(xdot[n:], u, zero)])
        self.gain = ca.Function(
            "vehicle_gain", [x], [ca.substitute(ca.jacobian(xdot[n:], u), u, zero)]
        )
        self.S = compiled.functions["S"]

    def start_state(
        self, start: Sequence[float] | np.ndarray | None, bounds: BoundSpec | None = None
    ) -> np.ndarray:
        """The full start state ``(nx,)`` of a pose ``(3,)`` [m, m, rad] (other coordinates at
        rest, ``nu = 0``) or of a full state ``(nx,)``; default the origin at rest.

        Raises
        ------
        InfeasibleProblemError
            Not 3 or ``nx`` finite numbers, or a state outside its bound in ``bounds``.
        """
        lay, nx = self.layout, len(self.state_names)
        if start is None:
            start = (0.0, 0.0, 0.0)
        s = np.asarray(start, dtype=float).reshape(-1)
        if s.size not in (3, nx) or not np.all(np.isfinite(s)):
            raise InfeasibleProblemError(
                f"start must be a pose (x, y, heading) or a full state of {nx} numbers "
                f"({', '.join(self.state_names)}), all finite; got {shown(start)}."
            )
        if s.size == 3:
            x = np.zeros(nx)
            x[list(lay.position)], x[lay.heading] = s[:2], s[2]
            x[list(lay.others)] = self.rest
        else:
            x = s.copy()
        for name, (lo, hi) in (bounds.state if bounds is not None else {}).items():
            value = x[self.state_names.index(name)]
            if not lo <= value <= hi:
                raise InfeasibleProblemError(
                    f"the start has {name} = {value:g}, outside its bound [{lo:g}, {hi:g}]: no "
                    "plan can start there; move the start or widen the bound."
                )
        return x

    def goal_coordinates(self, pose: np.ndarray) -> np.ndarray:
        """The coordinates ``q`` ``(n,)`` of a goal pose ``(3,)``, the others at rest."""
        lay = self.layout
        q = np.zeros(self.n)
        q[list(lay.position)], q[lay.heading] = pose[:2], pose[2]
        q[list(lay.others)] = self.rest
        return q

    def reference_of(self, state: np.ndarray, offset: float = 0.0) -> np.ndarray:
        """The reference point (2,) [m] of a state (or of ``q``): the position, ``offset``
        ahead along the heading."""
        lay = self.layout
        x = np.asarray(state, dtype=float)
        h = float(x[lay.heading])
        return x[list(lay.position)] + offset * np.array([math.cos(h), math.sin(h)])


def goal_pose_of(goal: Sequence[float]) -> np.ndarray:
    """A goal pose ``(3,)`` [m, m, rad], checked.

    Raises
    ------
    ProblemDefinitionError
        Not three finite numbers.
    """
    g = np.asarray(goal, dtype=float).reshape(-1)
    if g.size != 3 or not np.all(np.isfinite(g)):
        raise ProblemDefinitionError(
            f"goal must be a pose of three finite numbers (x [m], y [m], heading [rad]); got "
            f"{shown(goal)}."
        )
    return g


def initial_guess(
    maps: VehicleMaps,
    parameters: VehiclePlanParameters,
    bounds: BoundSpec,
    x0: np.ndarray,
    goal: np.ndarray,
    corridor: Corridor | None = None,
) -> Guess:
    """A cold-start guess along the route ``start -> bubble centres -> goal``.

    Turn on the spot towards the route (the first 15 % of the horizon, if needed), drive it
    with a raised-cosine speed (backwards when both ends face away from it), turn to the goal
    heading (the last 15 %). The route is the reference point's; the positions sit ``offset``
    behind it. Speeds are the least-squares ``nu`` of ``qdot = S(q) nu``, inputs the
    least-squares ``u`` of the speed rows linearised in ``u`` (clipped to the bounds), so the
    guess is nearly dynamically consistent.

    Parameters
    ----------
    maps : VehicleMaps
        The vehicle.
    parameters : VehiclePlanParameters
        Grid, offset, heading wrap.
    bounds : BoundSpec
        Input bounds the guessed inputs are clipped to.
    x0 : numpy.ndarray
        Start state ``(nx,)``.
    goal : numpy.ndarray
        Goal pose ``(3,)`` [m, m, rad].
    corridor : Corridor, optional
        Its centres join the route.

    Returns
    -------
    Guess
    """
    pp, lay = parameters, maps.layout
    grid = SincGrid(pp.N, pp.T)
    off = pp.offset
    theta0, theta_goal = float(x0[lay.heading]), float(goal[2])
    start_ref = maps.reference_of(x0, off)
    goal_ref = np.asarray(goal[:2], dtype=float) + off * np.array(
        [math.cos(theta_goal), math.sin(theta_goal)]
    )
    centres = corridor.centres if corridor is not None else np.zeros((0, 2))
    route = _Route(np.vstack([start_ref, centres, goal_ref]))
    Tp = grid.horizon
    t = grid.times - grid.t0
    tangents = route.tangents if route.tangents.size else np.array([theta0])
    backwards = (
        abs(math.remainder(tangents[0] - theta0, 2 * math.pi)) > math.pi / 2
        and abs(math.remainder(tangents[-1] - theta_goal, 2 * math.pi)) > math.pi / 2
    )
    along = _unwrapped(tangents + (math.pi if backwards else 0.0), theta0)
    moving = route.length > 0
    turn1 = along[0] - theta0 if moving else 0.0
    arrive = along[-1] if moving else theta0
    if pp.wrap_heading:
        theta_goal = arrive + math.remainder(theta_goal - arrive, 2 * math.pi)
    turn2 = theta_goal - arrive
    t1 = 0.15 * Tp if abs(turn1) > 1e-3 else 0.0
    t2 = Tp - (0.15 * Tp if abs(turn2) > 1e-3 else 0.0)
    drive = np.clip((t - t1) / max(t2 - t1, 1e-9), 0.0, 1.0)
    ref, seg = route.at(route.length * (drive - np.sin(2 * np.pi * drive) / (2 * np.pi)))
    heading = np.where(
        t < t1,
        theta0 + turn1 * _smoothstep(t / max(t1, 1e-9)),
        np.where(
            t > t2, arrive + turn2 * _smoothstep((t - t2) / max(Tp - t2, 1e-9)), along[seg]
        ),
    )
    K, n, m = grid.N + 1, maps.n, maps.m
    nu_count = len(maps.input_names)
    X = np.zeros((K, len(maps.state_names)))
    X[:, list(lay.position)] = ref - off * np.column_stack([np.cos(heading), np.sin(heading)])
    X[:, lay.heading] = heading
    X[:, list(lay.others)] = maps.rest
    X[0] = x0
    qdot = np.gradient(X[:, :n], grid.T, axis=0)
    S = np.array(maps.S.map(K)(X[:, :n].T)).reshape(n, m, K, order="F")
    for k in range(1, K - 1):  # at rest at both ends
        X[k, n:] = np.linalg.lstsq(S[:, :, k], qdot[k], rcond=None)[0]
    nudot = np.gradient(X[:, n:], grid.T, axis=0)
    drift = np.array(maps.drift.map(K)(X.T)).T
    gain = np.array(maps.gain.map(K)(X.T)).reshape(m, nu_count, K, order="F")
    U = np.array(
        [np.linalg.lstsq(gain[:, :, k], nudot[k] - drift[k], rcond=None)[0] for k in range(K)]
    )
    U = bounds.clip_inputs(U)
    samples = {name: X[:, i].copy() for i, name in enumerate(maps.state_names)}
    samples.update({name: U[:, i].copy() for i, name in enumerate(maps.input_names)})
    passed = route.given_s[1 : len(centres)] / max(route.length, 1e-12)  # at c_0 .. c_{K-2}
    boundaries = t1 + (t2 - t1) * _inverse_raised_cosine(passed)
    return Guess(samples, float(theta_goal), boundaries)


# -- the planner ------------------------------------------------------------------------------


class VehiclePlanner:
    """A rest-to-rest sinc-collocation plan for a compiled planar vehicle, built once.

    Parameters
    ----------
    compiled : codegen.CompiledModel
        ``switchpot.codegen.compile(models.get(name))`` of a reduced model with ``x = [q; nu]``.
    parameters : VehiclePlanParameters, optional
        Grid, bounds and cost choices; default :class:`VehiclePlanParameters` (no input bound:
        give ``u_max`` or a box).
    position, heading, rest
        See :class:`VehicleMaps`.
    ipopt_options : mapping, optional
        Extra ``nlpsol`` options.

    Attributes
    ----------
    maps : VehicleMaps
        Layout, dynamics and rest values.
    bounds : BoundSpec
        The input and state bounds (full, not backed off).
    transcription : Transcription
        The NLP, built once; start, goal and corridor are its parameters.

    Raises
    ------
    LayoutError
        The model is not planar (see :class:`VehicleMaps`).
    ProblemDefinitionError, InfeasibleProblemError
        Bounds that do not fit the model (wrong number of inputs, an unknown state) or cannot
        hold (the goal's rest values outside a state bound).
    """

    def __init__(
        self,
        compiled: codegen.CompiledModel,
        parameters: VehiclePlanParameters | None = None,
        *,
        position: Sequence[str] | None = None,
        heading: str | None = None,
        rest: Mapping[str, float] | None = None,
        ipopt_options: Mapping[str, object] | None = None,
    ) -> None:
        self.compiled = compiled
        self.parameters = pp = parameters if parameters is not None else VehiclePlanParameters()
        self.maps = VehicleMaps(compiled, position=position, heading=heading, rest=rest)
        self.bounds = _bound_spec(pp, self.maps)
        self.grid = SincGrid(pp.N, pp.T)
        self.point_times = _point_times(pp)
        options = {"ipopt.max_iter": pp.max_iter, **(ipopt_options or {})}
        self.transcription = Transcription(self.problem(), options, formulation=pp.formulation)

    @property
    def layout(self) -> PlanarLayout:
        """The model's :class:`PlanarLayout`."""
        return self.maps.layout

    # -- the problem ------------------------------------------------------------------------
    @functools.cached_property
    def quadrature_names(self) -> tuple[str, ...]:
        """The position coordinates decided as quadratures of the OCP (``p_N = p_0 + sum_k
        W[N, k] pdot_k``, lifted at the end only) rather than as slow states: when no corridor
        and no state bound needs them at the nodes and the dynamics do not depend on them (a
        planar vehicle's are invariant under translation). The NLP then has ``2 N`` fewer
        decisions and dense rows (measured on the unicycle: about a third less time per IPOPT
        iteration)."""
        lay, maps, pp = self.layout, self.maps, self.parameters
        position = [lay.coordinates[i] for i in lay.position]
        if pp.corridor_bubbles or any(name in self.bounds.state for name in position):
            return ()
        x, u = ca.SX.sym("x", len(maps.state_names)), ca.SX.sym("u", len(maps.input_names))
        xdot = maps.f(x, u)
        if any(ca.depends_on(xdot, x[i]) for i in lay.position):
            return ()
        return tuple(position)

    @property
    def slow_names(self) -> tuple[str, ...]:
        """The states decided at the nodes (every state but :attr:`quadrature_names`)."""
        return tuple(n for n in self.maps.state_names if n not in self.quadrature_names)

    @property
    def goal_names(self) -> tuple[str, ...]:
        """NLP parameters of the goal: one per coordinate, ``goal[<name>]``."""
        return tuple(f"goal[{name}]" for name in self.layout.coordinates)

    @property
    def corridor_names(self) -> tuple[str, ...]:
        """NLP parameters of the corridor: per constraint point ``j`` and slot ``i`` the
        centre and squared radius, ``corridor[j,i].cx``, ``.cy``, ``.r2``."""
        slots = self.parameters.corridor_bubbles
        return tuple(
            f"corridor[{j},{i}].{part}"
            for j in range(self.point_times.size)
            for i in range(slots)
            for part in ("cx", "cy", "r2")
        )

    def reference_point(self, v: NodeVariables) -> ca.SX:
        """The corridor's reference point ``p`` (2,) [m] at a node: the position, moved
        ``offset`` ahead along the heading."""
        lay, off = self.layout, self.parameters.offset
        px, py = v.x[lay.position[0]], v.x[lay.position[1]]
        if off == 0.0:
            return ca.vertcat(px, py)
        h = v.x[lay.heading]
        return ca.vertcat(px + off * ca.cos(h), py + off * ca.sin(h))

    def problem(self) -> OptimalControlProblem:
        """The :class:`OptimalControlProblem` of this planner (module docstring)."""
        pp, lay, grid, bs, maps = self.parameters, self.layout, self.grid, self.bounds, self.maps
        N, n, f = grid.N, maps.n, maps.f
        keep = 1.0 - pp.margin
        path: list[Constraint] = []
        if bs.u_max is not None:
            path.append(
                Constraint("input_norm", lambda v: ca.sumsqr(v.u), -np.inf, (keep * bs.u_max) ** 2)
            )
        slots = pp.corridor_bubbles
        if slots:
            h, base = pp.spacing, n

            def corridor(v: NodeVariables) -> ca.SX:
                j = int(round(v.t / h))  # the constraint point (node or check point)
                p = self.reference_point(v)
                rows = []
                for i in range(slots):
                    k = base + 3 * (j * slots + i)
                    rows.append(ca.sumsqr(p - ca.vertcat(v.p[k], v.p[k + 1])) - v.p[k + 2])
                return ca.vertcat(*rows)

            path.append(Constraint("corridor", corridor, -np.inf, 0.0))

        names = maps.state_names
        quadratures = self.quadrature_names

        def state(v: NodeVariables) -> ca.SX:
            """The full state at a node; a position decided as a quadrature is known at the end
            only, and nothing but the goal depends on it (:attr:`quadrature_names`)."""
            if not quadratures:
                return v.x
            return ca.vertcat(*[
                (v.q[quadratures.index(name)] if v.q.numel() else 0.0)
                if name in quadratures else v[name]
                for name in names
            ])  # fmt: skip

        def goal_error(v: NodeVariables) -> ca.SX:
            return state(v)[:n] - v.p[:n]

        terminal: list[Constraint] = []
        terminal_cost = None
        if pp.terminal == "equality":
            terminal.append(Constraint("goal", goal_error, 0.0, 0.0))
        else:
            pose = [*lay.position, lay.heading]
            if lay.others:
                others = list(lay.others)
                terminal.append(
                    Constraint("goal_rest", lambda v: goal_error(v)[others], 0.0, 0.0)
                )
            eps, ell = pp.terminal_smoothing, pp.heading_scale

            def terminal_cost(v: NodeVariables) -> ca.SX:
                e = goal_error(v)[pose]
                e2 = e[0] ** 2 + e[1] ** 2 + (ell * e[2]) ** 2
                return pp.terminal_weight * (ca.sqrt(e2 + eps**2) - eps)

        if pp.hold_at_end:
            terminal.append(Constraint("hold", lambda v: f(state(v), v.u)[n:], 0.0, 0.0))

        bounds: dict[str, tuple[object, object]] = {}
        for name in self.slow_names:
            lo, hi = np.full(N + 1, -np.inf), np.full(N + 1, np.inf)
            if name in bs.state:
                lo[:], hi[:] = _backed_off(*bs.state[name], keep)
            if name in lay.speeds:
                lo[-1] = hi[-1] = 0.0  # at rest at the end
            if np.isfinite(lo).any() or np.isfinite(hi).any():
                bounds[name] = (lo, hi)
        if bs.box is not None:
            for name, lo, hi in zip(maps.input_names, *bs.box, strict=True):
                bounds[name] = _backed_off(lo, hi, keep)
        scale = ca.DM(bs.input_scale())
        slow = [names.index(name) for name in self.slow_names]
        moved = [names.index(name) for name in quadratures]
        return OptimalControlProblem(
            grid=grid,
            inputs=maps.input_names,
            input_orders=(0,) * len(maps.input_names),
            states=self.slow_names,
            ode=lambda v: f(state(v), v.u)[slow],
            quadratures=quadratures,
            quadrature_rhs=(lambda v: f(state(v), v.u)[moved]) if quadratures else None,
            parameters=self.goal_names + self.corridor_names,
            running_cost=lambda v: ca.sumsqr(v.u / scale),
            terminal_cost=terminal_cost,
            path_constraints=tuple(path),
            terminal_constraints=tuple(terminal),
            bounds=bounds,
            check_points=pp.check_points,
        )

    # -- solving ----------------------------------------------------------------------------
    def start_state(self, start: Sequence[float] | np.ndarray | None) -> np.ndarray:
        """The full start state ``(nx,)``: :meth:`VehicleMaps.start_state` within this
        planner's state bounds."""
        return self.maps.start_state(start, self.bounds)

    def initial_guess(
        self, x0: np.ndarray, goal: np.ndarray, corridor: Corridor | None = None
    ) -> Guess:
        """:func:`initial_guess` on this planner's grid and bounds."""
        return initial_guess(self.maps, self.parameters, self.bounds, x0, goal, corridor)

    def corridor_parameters(self, corridor: Corridor, boundaries: np.ndarray) -> np.ndarray:
        """The corridor block of the NLP parameters for ``corridor`` with slot ``boundaries``.

        Raises
        ------
        ProblemDefinitionError
            The planner was built without a corridor, or for fewer bubbles per point than the
            chain needs.
        """
        pp = self.parameters
        slots = bubble_slots(boundaries, self.point_times, pp.spacing)
        need = bubbles_per_point(slots)
        if pp.corridor_bubbles == 0:
            raise ProblemDefinitionError(
                "this planner was built without a corridor: build it with "
                f"VehiclePlanParameters(corridor_bubbles={need}) to plan through bubbles."
            )
        if need > pp.corridor_bubbles:
            raise ProblemDefinitionError(
                f"this corridor puts up to {need} bubbles on one constraint point (bubbles whose "
                f"time slot is shorter than the constraint spacing {pp.spacing:.3g} s); the "
                f"planner was built for {pp.corridor_bubbles}: build it with corridor_bubbles="
                f"{need}, or use fewer, larger bubbles, or a finer grid."
            )
        out = np.zeros((self.point_times.size, pp.corridor_bubbles, 3))
        for j, ks in enumerate(slots):
            first = ks[0]
            out[j, :] = (*corridor.centres[first], (corridor.radii[first] + PAD_GROWTH) ** 2)
            for i, k in enumerate(ks):
                out[j, i] = (*corridor.centres[k], corridor.radii[k] ** 2)
        return out.ravel()

    def plan(
        self,
        start: Sequence[float] | np.ndarray | None = None,
        goal: Sequence[float] = (1.0, 0.0, 0.0),
        *,
        corridor: Corridor | tuple[np.ndarray, np.ndarray] | None = None,
        guess: Mapping[str, np.ndarray] | np.ndarray | None = None,
        warm: VehiclePlan | SolveResult | None = None,
        t_start: float = 0.0,
    ) -> VehiclePlan:
        """Plan from ``start`` to the goal pose, at rest at both ends.

        Parameters
        ----------
        start : array_like, optional
            A pose ``(x [m], y [m], heading [rad])`` (other coordinates at rest, ``nu = 0``) or
            a full state ``(nx,)``; default the origin at rest.
        goal : sequence of float
            The goal pose ``(x [m], y [m], heading [rad])`` of the position coordinates; the
            other coordinates end at their rest values.
        corridor : Corridor or (centres, radii), optional
            Bubbles from start to goal (radii for the reference point [m]); needs a planner
            built with ``corridor_bubbles > 0``.
        guess : mapping or array, optional
            Primal initial guess (node samples by name, or ``z``); default
            :meth:`initial_guess`.
        warm : VehiclePlan or SolveResult, optional
            Warm start from a previous solution (primal and dual).
        t_start : float, optional
            Absolute time of the first node [s].

        Returns
        -------
        VehiclePlan
            Check ``plan.success`` / ``plan.status`` and ``plan.holds``: a failed solve is
            reported, not raised.

        Raises
        ------
        ProblemDefinitionError, InfeasibleProblemError
            Malformed start, goal or corridor; a start outside a state bound; a start or goal
            outside the corridor; a corridor the planner was not built for.
        """
        x0 = self.start_state(start)
        pose = goal_pose_of(goal)
        if corridor is not None and not isinstance(corridor, Corridor):
            corridor = Corridor(*corridor)
        if corridor is None and self.parameters.corridor_bubbles:
            raise ProblemDefinitionError(
                "this planner was built for a corridor (corridor_bubbles > 0): give corridor="
                "(centres, radii), or build it with corridor_bubbles=0."
            )
        cold = self.initial_guess(x0, pose, corridor)
        pose = np.array([pose[0], pose[1], cold.goal_heading])
        goal_q = self.maps.goal_coordinates(pose)
        p = goal_q
        if corridor is not None:
            self._check_ends_in(corridor, x0, goal_q)
            p = np.concatenate([goal_q, self.corridor_parameters(corridor, cold.boundaries)])
        names = self.maps.state_names
        P = self.transcription.parameter_vector(
            x0=[x0[names.index(n)] for n in self.slow_names],
            q0=[x0[names.index(n)] for n in self.quadrature_names],
            p=p,
        )
        warm_result = warm.result if isinstance(warm, VehiclePlan) else warm
        if guess is None and warm_result is None:
            guess = cold.samples
        result = self.transcription.solve(P, guess=guess, warm=warm_result)
        return self._plan_from(result, x0, pose, corridor, t_start)

    def _check_ends_in(self, corridor: Corridor, x0: np.ndarray, goal_q: np.ndarray) -> None:
        off = self.parameters.offset
        for label, state, k in (("start", x0, 0), ("goal", goal_q, len(corridor) - 1)):
            p = self.maps.reference_of(state, off)
            d = float(np.linalg.norm(p - corridor.centres[k]))
            if d > corridor.radii[k]:
                raise ProblemDefinitionError(
                    f"the {label}'s reference point ({p[0]:.4g}, {p[1]:.4g}) lies outside the "
                    f"corridor's {'first' if k == 0 else 'last'} bubble (centre "
                    f"({corridor.centres[k, 0]:.4g}, {corridor.centres[k, 1]:.4g}), radius "
                    f"{corridor.radii[k]:.4g} m, distance {d:.4g} m): a corridor runs from the "
                    "start to the goal; plan its chain between these two points."
                )

    def _plan_from(
        self,
        result: SolveResult,
        x0: np.ndarray,
        goal: np.ndarray,
        corridor: Corridor | None,
        t_start: float,
    ) -> VehiclePlan:
        maps, pp = self.maps, self.parameters
        s = result.samples
        X = np.column_stack([s[name] for name in maps.state_names])
        U = np.column_stack([s[name] for name in maps.input_names])
        F = np.array(maps.f.map(self.grid.N + 1)(X.T, U.T)).T
        return VehiclePlan(
            result=result,
            grid=self.grid,
            t_start=t_start,
            model_name=self.compiled.name,
            state_names=maps.state_names,
            input_names=maps.input_names,
            layout=maps.layout,
            start=x0.copy(),
            goal=goal.copy(),
            rest=maps.rest.copy(),
            states=X,
            inputs=U,
            derivatives=F,
            bounds=self.bounds,
            corridor=corridor,
            offset=pp.offset,
            check_points=pp.check_points,
            margin=pp.margin,
            goal_tolerance=pp.goal_tolerance,
            terminal=pp.terminal,
            dynamics=maps.f,
        )


def plan_vehicle(
    compiled: codegen.CompiledModel,
    start: Sequence[float] | np.ndarray | None,
    goal: Sequence[float],
    parameters: VehiclePlanParameters | None = None,
    *,
    corridor: Corridor | tuple[np.ndarray, np.ndarray] | None = None,
    closest_if_unreachable: bool = True,
    position: Sequence[str] | None = None,
    heading: str | None = None,
    rest: Mapping[str, float] | None = None,
    ipopt_options: Mapping[str, object] | None = None,
) -> VehiclePlan:
    """Build a :class:`VehiclePlanner` for one plan and solve it.

    The planner is built for as many bubbles per constraint point as the corridor needs
    (:func:`bubbles_per_point` of the guess's slots). When the terminal equality cannot be met
    (IPOPT fails), the plan is solved again with the weighted terminal cost: that closest plan
    is attached as ``plan.closest``.

    Parameters
    ----------
    compiled : codegen.CompiledModel
        The vehicle.
    start, goal
        As in :meth:`VehiclePlanner.plan`.
    parameters : VehiclePlanParameters, optional
        Plan settings (its ``corridor_bubbles`` is set here).
    corridor : Corridor or (centres, radii), optional
        Bubbles from start to goal.
    closest_if_unreachable : bool, optional
        Re-plan with the weighted terminal cost after a failed equality plan.
    position, heading, rest, ipopt_options
        As in :class:`VehiclePlanner`.

    Returns
    -------
    VehiclePlan
    """
    pp = parameters if parameters is not None else VehiclePlanParameters()
    options = {"position": position, "heading": heading, "rest": rest}
    bubbles = 0
    if corridor is not None:
        if not isinstance(corridor, Corridor):
            corridor = Corridor(*corridor)
        maps = VehicleMaps(compiled, **options)  # type: ignore[arg-type]
        bounds = _bound_spec(pp, maps)
        cold = initial_guess(
            maps, pp, bounds, maps.start_state(start, bounds), goal_pose_of(goal), corridor
        )
        slots = bubble_slots(cold.boundaries, _point_times(pp), pp.spacing)
        bubbles = max(bubbles_per_point(slots), 1)
    pp = dataclasses.replace(pp, corridor_bubbles=bubbles)
    planner = VehiclePlanner(compiled, pp, ipopt_options=ipopt_options, **options)  # type: ignore[arg-type]
    plan = planner.plan(start, goal, corridor=corridor)
    if not plan.success and pp.terminal == "equality" and closest_if_unreachable:
        weighted = VehiclePlanner(
            compiled,
            dataclasses.replace(pp, terminal="weighted"),
            ipopt_options=ipopt_options,
            **options,  # type: ignore[arg-type]
        )
        plan = dataclasses.replace(plan, closest=weighted.plan(start, goal, corridor=corridor))
    return plan


# -- helpers ------------------------------------------------------------------------------


def _point_times(pp: VehiclePlanParameters) -> np.ndarray:
    """Times of the constraint points (nodes and check points) from the grid start [s]."""
    return pp.spacing * np.arange(pp.N * (pp.check_points + 1) + 1)


def _inverse_raised_cosine(fraction: np.ndarray) -> np.ndarray:
    """``tau`` in [0, 1] with ``tau - sin(2 pi tau) / (2 pi) = fraction`` (bisection)."""
    f = np.clip(np.asarray(fraction, dtype=float), 0.0, 1.0)
    lo, hi = np.zeros_like(f), np.ones_like(f)
    for _ in range(60):
        mid = (lo + hi) / 2
        below = mid - np.sin(2 * np.pi * mid) / (2 * np.pi) < f
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return (lo + hi) / 2


def _layout(
    compiled: codegen.CompiledModel, position: Sequence[str] | None, heading: str | None
) -> PlanarLayout:
    functions = getattr(compiled, "functions", {})
    if "S" not in functions:
        raise LayoutError(
            f"{compiled.name} has no S(q): the vehicle planner needs a reduced nonholonomic "
            "model with state x = [q; nu] (coordinates q, reduced speeds nu, qdot = S(q) nu); "
            "derive it with switchpot.models (see docs/ADDING_A_VEHICLE.md)."
        )
    S = functions["S"]
    n, m = S.size1_in(0), S.size2_out(0)
    if compiled.nx != n + m:
        raise LayoutError(
            f"{compiled.name}: its state has {compiled.nx} entries but q has {n} and nu {m}; "
            "the vehicle planner needs x = [q; nu]."
        )
    return planar_layout(
        compiled.state_names, n, position=position, heading=heading, model_name=compiled.name
    )


def _bound_spec(pp: VehiclePlanParameters, maps: VehicleMaps) -> BoundSpec:
    """The bounds of ``pp`` checked against the model; the goal's rest values inside them."""
    name = maps.compiled.name
    box = None
    if pp.u_lower is not None:
        lo = np.asarray(pp.u_lower, dtype=float).reshape(-1)
        hi = np.asarray(pp.u_upper, dtype=float).reshape(-1)
        if lo.size != len(maps.input_names):
            raise ProblemDefinitionError(
                f"the input box has {lo.size} numbers per side but {name} has "
                f"{len(maps.input_names)} inputs ({', '.join(maps.input_names)})."
            )
        box = (tuple(lo.tolist()), tuple(hi.tolist()))
    state: dict[str, tuple[float, float]] = {}
    for state_name, lo, hi in pp.state_bounds:
        if state_name not in maps.state_names:
            raise ProblemDefinitionError(
                f"state_bounds names {shown(state_name)}, not a state of {name} "
                f"({', '.join(maps.state_names)})."
            )
        state[state_name] = (float(lo), float(hi))
    lay = maps.layout
    for i, other in enumerate(lay.other_names):
        lo, hi = state.get(other, (-np.inf, np.inf))
        if not lo <= maps.rest[i] <= hi:
            raise InfeasibleProblemError(
                f"the goal's rest value {other} = {maps.rest[i]:g} lies outside its bound "
                f"[{lo:g}, {hi:g}]: change the rest value or widen the bound."
            )
    for speed in lay.speeds:
        lo, hi = state.get(speed, (-np.inf, np.inf))
        if not lo <= 0.0 <= hi:
            raise InfeasibleProblemError(
                f"the bound [{lo:g}, {hi:g}] of the speed {speed} excludes 0: the plan must be "
                "at rest at its ends; widen it."
            )
    return BoundSpec(u_max=pp.u_max, box=box, state=state, input_names=maps.input_names)


def _backed_off(lo: float, hi: float, keep: float) -> tuple[float, float]:
    """A box shrunk about its centre to the share ``keep`` (a box with an open side shrinks
    its finite side towards 0)."""
    if math.isinf(lo) or math.isinf(hi):
        return (lo * keep if math.isfinite(lo) else lo, hi * keep if math.isfinite(hi) else hi)
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    return mid - keep * half, mid + keep * half
