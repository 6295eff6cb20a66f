"""An optimal-control problem (6.2)-(6.7) as data: signals, dynamics, cost, constraints, bounds.

The problem is posed on a :class:`~switchpot.nmpc.sinc.SincGrid` in terms of four kinds of
signals, all sampled at the ``N + 1`` nodes:

``u`` (pseudo-inputs)
    Decision samples, e.g. the fast subsystem's accelerations ``[thetaddot, alphaddot]``. Each
    has an integration *order* ``r >= 0``; an input of order ``r`` carries ``r`` **chain states**
    ``y = [s, s', ..., s^(r-1)]`` with ``s^(r) = u``, given by the exact repeated sinc integrals
    of the samples (linear maps of the decisions, no constraint needed).
``x`` (slow states)
    Decision samples at nodes ``1..N`` (node 0 is the start value, a parameter). Their dynamics
    ``xdot = f(x, y, u, a, p)`` are imposed at every node in integral form,
    ``x_j = x_0 + sum_k W[j, k] f_k``: the dynamic-consistency equalities of (6.7), with the
    exact weights of (6.5). A slow state listed in ``split_states`` is decided as two
    non-negative parts ``x = x_plus - x_minus`` (so ``|x| = x_plus + x_minus`` is smooth and
    exact in a cost with positive weights).
``q`` (quadratures)
    Explicit integrals ``q_j = q_0 + sum_k W[j, k] g_k`` of node functions nothing feeds back on
    (positions of a vehicle whose heading is planned); available to the terminal callables.
``a`` (auxiliary samples)
    Free decision samples with bounds.

The cost is ``J = sum_k w_k L_k + Phi`` with the exact quadrature weights ``w_k`` (6.7). Path
constraints ``lb <= h(...) <= ub`` hold at every node, terminal constraints at the last one.

This module only describes and checks a problem (names, orders, bounds, check points);
:mod:`switchpot.nmpc.collocation` turns it into an NLP by sinc collocation and
:mod:`switchpot.nmpc.transcription` solves that with IPOPT. Nothing here is vehicle-specific:
:mod:`switchpot.nmpc.planners` poses the wheeled-pendulum plan of Sec. 6.3 and a kinematic
unicycle plan with it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from switchpot.errors import ProblemDefinitionError, shown
from switchpot.nmpc.sinc import SincGrid

#: Most check points per node interval: beyond this the NLP grows for no measurable gain (the
#: between-point overshoot falls roughly as ``1 / (c + 1)^2``).
MAX_CHECK_POINTS = 16


def check_check_points(check_points: object) -> int:
    """Validate a number of check points per node interval.

    Parameters
    ----------
    check_points : object
        Candidate value.

    Returns
    -------
    int
        The value, ``0..MAX_CHECK_POINTS``.

    Raises
    ------
    ProblemDefinitionError
        Not an integer in ``0..MAX_CHECK_POINTS``.
    """
    if (
        isinstance(check_points, bool)
        or not isinstance(check_points, (int, np.integer))
        or not 0 <= check_points <= MAX_CHECK_POINTS
    ):
        raise ProblemDefinitionError(
            f"check_points = {shown(check_points)} must be an integer in 0..{MAX_CHECK_POINTS} "
            "(extra points per node interval where the path constraints are imposed)."
        )
    return int(check_points)


def check_times(grid: SincGrid, check_points: int) -> np.ndarray:
    """Check-point times ``t_k + j T / (c + 1)``, ``k = 0..N-1``, ``j = 1..c``, relative to the
    grid start [s], shape ``(N c,)``, interval by interval (empty for ``c = 0``)."""
    c = check_check_points(check_points)
    frac = np.arange(1, c + 1) / (c + 1)
    return (grid.T * (np.arange(grid.N)[:, None] + frac[None, :])).ravel()


class NodeVariables:
    """Symbolic values at one node (or at the terminal node), passed to the user's callables.

    Attributes
    ----------
    x, y, u, a, q, p : casadi.SX
        Column vectors of the slow states, chain states, pseudo-inputs, auxiliary samples,
        quadratures (terminal node only, else empty) and user parameters.
    t : float
        Time of the node (or check point) relative to the grid start [s].

    Every signal can also be read by name, ``v["theta"]``, including ``v["<s>_plus"]`` and
    ``v["<s>_minus"]`` of a split slow state ``s``.
    """

    def __init__(
        self, values: Mapping[str, ca.SX], *, hint: str = "", **vectors: ca.SX | float
    ) -> None:
        self._values = values
        self._hint = hint
        self.x = vectors["x"]
        self.y = vectors["y"]
        self.u = vectors["u"]
        self.a = vectors["a"]
        self.q = vectors["q"]
        self.p = vectors["p"]
        self.t = vectors["t"]

    def __getitem__(self, name: str) -> ca.SX:
        try:
            return self._values[name]
        except KeyError:
            raise ProblemDefinitionError(
                f"unknown signal {shown(name)} here; known: {sorted(self._values)} (quadratures "
                f"are only available to terminal costs and constraints{self._hint})."
            ) from None


NodeFunction = Callable[[NodeVariables], ca.SX]


@dataclasses.dataclass(frozen=True)
class Constraint:
    """``lb <= expr(v) <= ub`` elementwise, at every node (path) or at the end (terminal).

    Attributes
    ----------
    name : str
        Label used in reports.
    expr : callable
        ``NodeVariables -> casadi.SX`` of shape ``(m,)``.
    lb, ub : float or sequence of float
        Bounds, scalars or shape ``(m,)``; ``lb == ub`` makes an equality.
    """

    name: str
    expr: NodeFunction
    lb: float | Sequence[float] = 0.0
    ub: float | Sequence[float] = 0.0


@dataclasses.dataclass(frozen=True)
class OptimalControlProblem:
    """Everything the transcription needs; see the module docstring for the signal kinds.

    Attributes
    ----------
    grid : SincGrid
        Collocation grid (``N``, ``T``).
    inputs : tuple of str
        Pseudo-input names, shape ``(nu,)``.
    input_orders : tuple of int
        Integration order of each input, ``0..4`` (number of chain states it carries).
    chain_names : tuple of str
        Names of the chain states in order, ``sum(input_orders)`` of them: for each input the
        ``r``-fold integral first (``"theta"``, then ``"thetadot"`` for ``thetaddot`` of order 2).
    states : tuple of str
        Slow-state names, shape ``(nx,)``.
    ode : callable or None
        ``NodeVariables -> xdot`` of shape ``(nx,)``; required when ``states`` is not empty.
    split_states : tuple of str
        Slow states decided as ``x_plus - x_minus`` with both parts ``>= 0``.
    quadratures : tuple of str
        Quadrature names, shape ``(nq,)``.
    quadrature_rhs : callable or None
        ``NodeVariables -> qdot`` of shape ``(nq,)``.
    aux : tuple of str
        Auxiliary sample names.
    parameters : tuple of str
        User parameter names (goal, weights ...), values given per solve.
    running_cost : callable or None
        ``NodeVariables -> L`` (scalar), integrated with the exact sinc quadrature.
    terminal_cost : callable or None
        Terminal ``NodeVariables -> Phi`` (scalar); the quadratures are available here.
    path_constraints, terminal_constraints : tuple of Constraint
        Constraints at every node (and check point) / at the last node.
    bounds : mapping of str to (lb, ub)
        Default simple bounds on inputs, slow states, chain states and aux samples; each side a
        scalar or an array of shape ``(N + 1,)``. Node 0 of a slow or chain state is its start
        value (a parameter), so its bound is not applied there.
    check_points : int
        Extra points per node interval where the path constraints and the bounds are also
        imposed (:mod:`switchpot.nmpc.collocation`); 0 = at the nodes only. At a check point
        between nodes ``k`` and ``k + 1`` a bound takes the looser of the two nodes' values, so
        a bound that pins one node (an end condition such as ``v_N = 0``) does not spread over
        the interval.
        The split parts ``x_plus, x_minus`` of a split state are not defined at check points.
    start_tails : bool
        Integrate the slow states' ``ode`` and the quadratures with a smooth continuation of
        their integrands before node 0 instead of zero samples there
        (:func:`~switchpot.nmpc.sinc.start_tail_matrix`): with zero samples a plan that starts
        in motion (a nonzero integrand at node 0) is integrated wrongly by about
        ``0.035 T f_0`` (on the IWP's warm re-plans: centimetres at the end). The continuation
        has the value of the integrand at node 0 with the inputs and aux samples set to zero
        (their sinc series *are* zero at the earlier nodes) and its time derivatives along the
        plan there (value, slope and curvature; :mod:`switchpot.nmpc.collocation`), functions
        of node 0 only. Default False (the dissertation's transcription); a plan whose
        integrands and their rates vanish at node 0 (from rest) is the same either way.
    """

    grid: SincGrid
    inputs: tuple[str, ...]
    input_orders: tuple[int, ...]
    chain_names: tuple[str, ...] = ()
    states: tuple[str, ...] = ()
    ode: NodeFunction | None = None
    split_states: tuple[str, ...] = ()
    quadratures: tuple[str, ...] = ()
    quadrature_rhs: NodeFunction | None = None
    aux: tuple[str, ...] = ()
    parameters: tuple[str, ...] = ()
    running_cost: NodeFunction | None = None
    terminal_cost: NodeFunction | None = None
    path_constraints: tuple[Constraint, ...] = ()
    terminal_constraints: tuple[Constraint, ...] = ()
    bounds: Mapping[str, tuple[object, object]] = dataclasses.field(default_factory=dict)
    check_points: int = 0
    start_tails: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.grid, SincGrid):
            raise ProblemDefinitionError("grid must be a nmpc.sinc.SincGrid.")
        check_check_points(self.check_points)
        if len(self.input_orders) != len(self.inputs):
            raise ProblemDefinitionError(
                f"{len(self.inputs)} inputs but {len(self.input_orders)} input orders; give "
                "one integration order per pseudo-input."
            )
        if any((not isinstance(r, int)) or r < 0 or r > 4 for r in self.input_orders):
            raise ProblemDefinitionError(f"input orders {self.input_orders} must be in 0..4.")
        if len(self.chain_names) != sum(self.input_orders):
            raise ProblemDefinitionError(
                f"{sum(self.input_orders)} chain states (sum of the input orders) but "
                f"{len(self.chain_names)} chain names."
            )
        if self.states and self.ode is None:
            raise ProblemDefinitionError("slow states are declared but no `ode` is given.")
        if self.quadratures and self.quadrature_rhs is None:
            raise ProblemDefinitionError("quadratures are declared but no `quadrature_rhs`.")
        bad_split = [s for s in self.split_states if s not in self.states]
        if bad_split:
            raise ProblemDefinitionError(f"split_states {bad_split} are not slow states.")
        seen = [
            *self.inputs,
            *self.chain_names,
            *self.states,
            *self.quadratures,
            *self.aux,
            *self.parameters,
            *(f"{s}_{part}" for s in self.split_states for part in ("plus", "minus")),
        ]
        if len(set(seen)) != len(seen):
            raise ProblemDefinitionError(f"signal names must be unique, got {seen}.")
        boundable = {*self.inputs, *self.states, *self.chain_names, *self.aux}
        unknown = [k for k in self.bounds if k not in boundable]
        if unknown:
            raise ProblemDefinitionError(
                f"bounds given for {unknown}; only inputs, slow states, chain states and aux "
                f"samples can be bounded ({sorted(boundable)})."
            )
