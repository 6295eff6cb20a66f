"""Generic sinc-collocation transcription of an optimal-control problem (6.2)-(6.7), IPOPT.

The problem is posed on a :class:`~switchpot.nmpc.sinc.SincGrid` in terms of four kinds of signals,
all
sampled at the ``N + 1`` nodes:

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
Start values ``(x_0, y_0, q_0)`` and user parameters ``p`` are NLP *parameters*, so a new plan
(new start, new goal) reuses the NLP built once; simple bounds on the decision samples can be
changed per solve (e.g. to fix ``u_0``).

Check points (``check_points = c > 0``). The band-limited trajectory overshoots a bound between
the nodes where it is enforced (Fig. 6.5: ``|tau|`` 2.9 % above ``tau_m``). With ``c`` check
points per node interval, at ``t_k + j T / (c + 1)``, ``j = 1..c``, the path constraints and the
simple bounds are imposed there too, on the signals the plan follows between the nodes: inputs
and auxiliary samples by sinc interpolation, chain states by their exact sinc integrals, slow
states by local cubic interpolation of their node samples (:data:`CHECK_STATE_POINTS`). All
are *constant* linear maps of the decisions and start values, so the NLP keeps its decisions and
gains ``c N`` rows per constraint; the check values a nonlinear function uses are lifted like
the chain states, so its derivatives stay node-local. Between check points the overshoot is
smaller (about ``1 / (c + 1)^2`` of the one between nodes) but not zero: a problem that needs
the bound everywhere must also back it off (see ``bound_margin`` in :mod:`switchpot.nmpc.problems`).

Two formulations of the same NLP (``formulation=``):

``"condensed"`` (default)
    The decisions are the input, slow-state and auxiliary samples only (plus the end values of
    the quadratures). The sinc basis is global, so every chain state depends on every input
    sample and the NLP is dense; but it is small, and IPOPT's KKT system stays small. Its
    derivatives are *not* taken through the dense graph: they are computed in the lifted
    variables ``w = (z, y)`` where every nonlinear function is node-local (a block-diagonal
    Hessian, cheap scalar ``SX`` code) and condensed with the constant chain map
    ``dw/dz = M``: ``grad = M^T grad_w``, ``J = J_w M``, ``H = M^T H_w M``.
``"lifted"``
    The chain states are decision variables too, tied to the inputs by linear equalities. Fewer
    nonlinear couplings (Newton sometimes needs fewer iterations), but the KKT system is about
    twice as large and, the sinc weights being dense, MUMPS pays for it.

Nothing here is vehicle-specific: :mod:`switchpot.nmpc.problems` builds the wheeled-pendulum plan of
Sec. 6.3 and a kinematic unicycle plan on it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from switchpot.models.errors import shown
from switchpot.nmpc.errors import InfeasibleProblemError, ProblemDefinitionError
from switchpot.nmpc.sinc import SincGrid, local_lagrange_matrix
from switchpot.nmpc.solver_interrupts import signals_after_solve

#: IPOPT return statuses that count as a usable plan.
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
FORMULATIONS = ("condensed", "lifted")


#: Most check points per node interval: beyond this the NLP grows for no measurable gain (the
#: between-point overshoot falls roughly as ``1 / (c + 1)^2``).
MAX_CHECK_POINTS = 16
#: Nodes of the local Lagrange interpolation of the slow states at check points (4 = cubic).
#: The global sinc interpolant would couple every check row to every slow-state sample: on the
#: IWP that made the Hessian and KKT system dense and doubled the cost of an iteration
#: (measured, ``check_points = 1``: 113 ms instead of 68 ms per cold solve). Slow states are
#: integrals and enter the constraints weakly: on the Fig. 6.3 plan the cubic differs from the
#: plan's ``v`` (the integral of the interpolated ``vdot``) by 1.3 mm/s, which moves ``|tau|``
#: by 4e-6 N m (``d|tau|/dv`` <= 3.2e-3 N m s/m); the sinc interpolant differs by 0.1 mm/s.
CHECK_STATE_POINTS = 4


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
        imposed (module docstring); 0 = at the nodes only. At a check point between nodes ``k``
        and ``k + 1`` a bound takes the looser of the two nodes' values, so a bound that pins
        one node (an end condition such as ``v_N = 0``) does not spread over the interval.
        The split parts ``x_plus, x_minus`` of a split state are not defined at check points.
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


@dataclasses.dataclass(frozen=True)
class SolveResult:
    """Outcome of one IPOPT solve.

    Attributes
    ----------
    status : str
        IPOPT's return status (``"Solve_Succeeded"``, ``"Infeasible_Problem_Detected"``,
        ``"Maximum_Iterations_Exceeded"`` ...).
    success : bool
        ``status`` in :data:`SUCCESS_STATUSES`.
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the ``nlpsol`` call [s].
    ipopt_time : float
        IPOPT's own ``t_wall_total`` [s].
    cost : float
        Objective value ``J``.
    samples : dict of str to numpy.ndarray
        Every signal at the ``N + 1`` nodes, shape ``(N + 1,)`` each (inputs, chain states,
        slow states with the start value at node 0, split parts, aux samples, quadratures).
    start : numpy.ndarray
        The NLP parameter vector used, ``[x_0, y_0, q_0, p]``.
    z, lam_x, lam_g : numpy.ndarray
        Primal solution and multipliers, for warm starts.
    max_violation : float
        Largest violation of the bounds and constraints at the returned point.
    """

    status: str
    success: bool
    iterations: int
    solve_time: float
    ipopt_time: float
    cost: float
    samples: dict[str, np.ndarray]
    start: np.ndarray
    z: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    max_violation: float

    def summary(self) -> dict[str, object]:
        """JSON-able summary (status, iterations, times in ms, cost)."""
        return {
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "solve_time_ms": 1e3 * self.solve_time,
            "ipopt_time_ms": 1e3 * self.ipopt_time,
            "cost": self.cost,
            "max_violation": self.max_violation,
        }


def _vector(value: object, n: int, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise ProblemDefinitionError(f"{what}: expected {n} values, got {arr.size}.")
    return arr


#: IPOPT options for a solve from scratch. The exact Hessian (CasADi's default) is kept: the NLP
#: is small, and exact second derivatives keep the iteration count low. The adaptive barrier
#: update roughly halves the iterations on these problems (measured: 12-22 instead of 26-38 for
#: cold IWP plans); ``tol = 1e-6`` with ``constr_viol_tol = 1e-6`` keeps end points and
#: dynamic consistency exact to micrometres.
COLD_OPTIONS: dict[str, object] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.mu_strategy": "adaptive",
    "ipopt.tol": 1e-6,
    "ipopt.constr_viol_tol": 1e-6,
    "ipopt.acceptable_tol": 1e-5,
    "ipopt.max_iter": 200,
}
#: Extra IPOPT options for a warm start: start from the given primal-dual point with a small
#: barrier parameter instead of re-centring (which would throw the warm start away).
WARM_OPTIONS: dict[str, object] = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-8,
    "ipopt.warm_start_bound_frac": 1e-8,
    "ipopt.warm_start_slack_bound_push": 1e-8,
    "ipopt.warm_start_slack_bound_frac": 1e-8,
    "ipopt.warm_start_mult_bound_push": 1e-8,
    "ipopt.mu_init": 1e-6,
}


class Transcription:
    """The NLP of (6.7) for an :class:`OptimalControlProblem`, built once and solved many times.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem definition.
    ipopt_options : mapping, optional
        Overrides of :data:`COLD_OPTIONS` (CasADi ``nlpsol`` option names, e.g.
        ``{"ipopt.max_iter": 5}``).
    formulation : {"condensed", "lifted"}, optional
        See the module docstring.

    Attributes
    ----------
    build_time : float
        Seconds spent building the NLP and the first IPOPT instance.
    nz : int
        Number of decision variables.

    Notes
    -----
    Two IPOPT instances share the NLP: one with :data:`COLD_OPTIONS`, one with
    :data:`WARM_OPTIONS` added (IPOPT options cannot change per call); both are created with
    the transcription.
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        ipopt_options: Mapping[str, object] | None = None,
        *,
        formulation: str = "condensed",
    ) -> None:
        if formulation not in FORMULATIONS:
            raise ProblemDefinitionError(
                f"formulation {shown(formulation)} unknown; use one of {FORMULATIONS}."
            )
        self.problem = problem
        self.grid = problem.grid
        self.formulation = formulation
        start = time.perf_counter()
        self._options = {**COLD_OPTIONS, **(ipopt_options or {})}
        self._solvers: dict[str, ca.Function] = {}
        self._build()
        self._solver("cold")
        self._solver("warm")  # built now, so a real-time loop never pays for it mid-run
        self.build_time = time.perf_counter() - start

    # -- construction ---------------------------------------------------------------------
    def _build(self) -> None:  # noqa: C901 - one linear story, split would obscure it
        pb, grid = self.problem, self.grid
        N, K = grid.N, grid.N + 1
        nu, nx, na, nq = len(pb.inputs), len(pb.states), len(pb.aux), len(pb.quadratures)
        ny, npar = len(pb.chain_names), len(pb.parameters)
        self.sizes = {"u": nu, "x": nx, "a": na, "q": nq, "y": ny, "p": npar}
        lifted = self.formulation == "lifted"
        times = grid.times - grid.t0

        # -- decision blocks (nodes 1..N for slow and chain states: node 0 is a parameter)
        split = [s in pb.split_states for s in pb.states]
        xd_rows: list[str] = []
        for s, is_split in zip(pb.states, split, strict=True):
            xd_rows.extend([f"{s}_plus", f"{s}_minus"] if is_split else [s])
        nxd = len(xd_rows)
        U = ca.SX.sym("u", nu, K)
        Xd = ca.SX.sym("xd", nxd, N)
        A = ca.SX.sym("a", na, K)
        QN = ca.SX.sym("qN", nq)  # lifted end values of the quadratures
        Y = ca.SX.sym("y", ny, N)
        x0, y0 = ca.SX.sym("x0", nx), ca.SX.sym("y0", ny)
        q0, p = ca.SX.sym("q0", nq), ca.SX.sym("p", npar)
        P = ca.vertcat(x0, y0, q0, p)
        z = ca.vertcat(ca.vec(U), ca.vec(Xd), ca.vec(A), QN)
        w = ca.vertcat(z, ca.vec(Y))
        # _nzc: size of the condensed decision vector (the lifted one appends the chain states)
        self._nU, self._nzc = nu * K, int(z.numel())
        if lifted:
            z = w

        # -- values of every signal at every node, in the lifted variables
        X = ca.SX(nx, N)
        parts: dict[str, ca.SX] = {}
        row = 0
        for i, (s, is_split) in enumerate(zip(pb.states, split, strict=True)):
            if is_split:
                parts[f"{s}_plus"], parts[f"{s}_minus"] = Xd[row, :], Xd[row + 1, :]
                X[i, :] = Xd[row, :] - Xd[row + 1, :]
                row += 2
            else:
                X[i, :] = Xd[row, :]
                row += 1
        Xfull = ca.horzcat(x0, X)
        Yfull = ca.horzcat(y0, Y)

        def chain_at(at: np.ndarray, weights: Callable[[int], np.ndarray]) -> ca.SX:
            """Chain states ``(ny, len(at))`` at times ``at`` (from the grid start) [s], with
            ``weights(m)`` the ``m``-fold integration matrix there: exact sinc integrals."""
            out = ca.SX(ny, at.size)
            row = 0
            for i, r in enumerate(pb.input_orders):
                for level in range(r):  # level 0 is s (r-fold integral), level r-1 is s^(r-1)
                    m = r - level  # integrations from u to this chain state
                    polynomial = ca.SX.zeros(1, at.size)
                    for ell in range(m):  # Taylor terms of the chain's start values
                        coeff = ca.DM((at**ell / math.factorial(ell)).reshape(1, -1))
                        polynomial += y0[row + ell] * coeff
                    out[row, :] = polynomial + (ca.DM(weights(m)) @ U[i, :].T).T
                    row += 1
            return out

        # chain map y = Cy vec(U) + Cp y0 (nodes 1..N): exact repeated sinc integrals
        chain = chain_at(times, grid.weights)
        chain_tail = ca.vec(chain[:, 1:])
        self._Cy = ca.evalf(ca.jacobian(chain_tail, ca.vec(U)))
        self._Cp = ca.evalf(ca.jacobian(chain_tail, y0))

        def values_at(k: int, q: ca.SX | None) -> NodeVariables:
            vals: dict[str, ca.SX] = {}
            for i, n in enumerate(pb.states):
                vals[n] = Xfull[i, k]
            for s in pb.split_states:
                i = pb.states.index(s)
                if k == 0:  # the start value's parts (constant for the solver)
                    vals[f"{s}_plus"] = ca.fmax(x0[i], 0)
                    vals[f"{s}_minus"] = ca.fmax(-x0[i], 0)
                else:
                    vals[f"{s}_plus"] = parts[f"{s}_plus"][k - 1]
                    vals[f"{s}_minus"] = parts[f"{s}_minus"][k - 1]
            for group, names, mat in (
                ("y", pb.chain_names, Yfull),
                ("u", pb.inputs, U),
                ("a", pb.aux, A),
            ):
                del group
                for i, n in enumerate(names):
                    vals[n] = mat[i, k]
            for i, n in enumerate(pb.parameters):
                vals[n] = p[i]
            if q is not None:
                for i, n in enumerate(pb.quadratures):
                    vals[n] = q[i]
            return NodeVariables(
                vals,
                x=Xfull[:, k],
                y=Yfull[:, k],
                u=U[:, k],
                a=A[:, k],
                q=q if q is not None else ca.SX(0, 1),
                p=p,
                t=float(times[k]),
            )

        nodes = [values_at(k, None) for k in range(K)]
        terminal = values_at(N, QN)

        # -- check points between the nodes. Their signal values are constant linear maps of
        # (w, P), ``c = Lw w + Lp P``; lifting them as symbols ``C`` keeps every function of
        # them node-local (a 6x6 Hessian block per point for the IWP torque, instead of a dense
        # one through the sinc coupling), exactly as the chain states are lifted in `w`.
        tc = check_times(grid, pb.check_points)
        n_check = tc.size
        nv = nu + nx + ny + na  # values per check point: [u; x; y; a]
        C_sym = ca.SX.sym("c", nv * n_check)
        C_mat = ca.reshape(C_sym, nv, n_check)
        check_nodes: list[NodeVariables] = []
        check_lin = ca.SX(0, 1)
        if n_check:
            S = ca.DM(grid.interpolation(grid.t0 + tc))  # (n_check, K)
            # slow states: local Lagrange through the nearest nodes, not the global sinc
            # interpolant (see CHECK_STATE_POINTS)
            L = ca.DM(
                local_lagrange_matrix(grid.t0 + tc, N, grid.T, min(CHECK_STATE_POINTS, K), grid.t0)
            )
            check_lin = ca.vec(
                ca.vertcat(
                    (S @ U.T).T,
                    (L @ Xfull.T).T,
                    chain_at(tc, lambda m: grid.integration(grid.t0 + tc, m)),
                    (S @ A.T).T,
                )
            )
            hint = "; the split parts are not defined at check points"
            for j in range(n_check):
                col = C_mat[:, j]
                u_c, x_c = col[:nu], col[nu : nu + nx]
                y_c, a_c = col[nu + nx : nu + nx + ny], col[nu + nx + ny :]
                vals = {
                    **{n: x_c[i] for i, n in enumerate(pb.states)},
                    **{n: y_c[i] for i, n in enumerate(pb.chain_names)},
                    **{n: u_c[i] for i, n in enumerate(pb.inputs)},
                    **{n: a_c[i] for i, n in enumerate(pb.aux)},
                    **{n: p[i] for i, n in enumerate(pb.parameters)},
                }
                no_q = ca.SX(0, 1)
                node = NodeVariables(
                    vals, hint=hint, x=x_c, y=y_c, u=u_c, a=a_c, q=no_q, p=p, t=float(tc[j])
                )
                check_nodes.append(node)
        # row of every boundable signal in C_mat
        check_row = {
            **{n: i for i, n in enumerate(pb.inputs)},
            **{n: nu + i for i, n in enumerate(pb.states)},
            **{n: nu + nx + i for i, n in enumerate(pb.chain_names)},
            **{n: nu + nx + ny + i for i, n in enumerate(pb.aux)},
        }

        # Every nonlinear function is evaluated at one node only; the NLP couples the nodes
        # through *constant* linear maps (sinc weights). Keep that split explicit: `phi` stacks
        # the node-local values, and g = C phi + D w + E P, f = c_f^T phi. Derivatives are then
        # node-local (block-diagonal, cheap) and assembled with sparse constant products,
        # instead of generic AD through the dense sinc coupling (many more instructions).
        local_exprs: list[ca.SX] = []
        local_syms: list[ca.SX] = []

        def local(expr: ca.SX, what: str, rows: int | None = None) -> ca.SX:
            expr = ca.vec(ca.SX(expr))
            if rows is not None:
                expr = self._checked(expr, rows, what)
            sym = ca.SX.sym(f"phi_{len(local_syms)}", expr.numel())
            local_exprs.append(expr)
            local_syms.append(sym)
            return sym

        W1 = ca.DM(grid.weights(1))
        g: list[ca.SX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        self._g_labels: list[str] = []
        self._g_rows: dict[str, np.ndarray] = {}

        def add(label: str, expr: ca.SX, lb: object, ub: object) -> None:
            expr = ca.vec(ca.SX(expr))
            m = expr.numel()
            start = sum(e.numel() for e in g)
            g.append(expr)
            lbg.append(_vector(lb, m, f"lower bound of {label}"))
            ubg.append(_vector(ub, m, f"upper bound of {label}"))
            self._g_labels.extend([label] * m)
            self._g_rows[label] = np.arange(start, start + m)

        if nx:
            F = ca.horzcat(*[local(pb.ode(v), "ode", nx) for v in nodes])
            # integral form of (6.7): x_j - x_0 - sum_k W[j,k] f_k = 0, j = 1..N
            add("dynamics", X - ca.repmat(x0, 1, N) - (W1[1:, :] @ F.T).T, 0.0, 0.0)
        if nq:
            G = ca.horzcat(*[local(pb.quadrature_rhs(v), "quadrature", nq) for v in nodes])
            Q = ca.repmat(q0, 1, K) + (W1 @ G.T).T
            # lifting q_N keeps the terminal functions local (2 variables, not all nodes)
            add("quadrature_end", QN - Q[:, N], 0.0, 0.0)
        else:
            Q = ca.SX(0, K)
        self._path_labels = {c.name for c in pb.path_constraints}
        for c in pb.path_constraints:
            cols = [local(c.expr(v), c.name) for v in nodes]
            m = cols[0].numel()
            add(
                c.name,
                ca.horzcat(*cols),
                np.tile(_vector(c.lb, m, c.name), K),
                np.tile(_vector(c.ub, m, c.name), K),
            )
        for c in pb.path_constraints:
            if not check_nodes:
                break
            cols = [local(c.expr(v), c.name) for v in check_nodes]
            m = cols[0].numel()
            add(
                f"{c.name}@check",
                ca.horzcat(*cols),
                np.tile(_vector(c.lb, m, c.name), n_check),
                np.tile(_vector(c.ub, m, c.name), n_check),
            )
        # simple bounds at the check points: linear rows in C (their values are set, with the
        # looser-neighbour rule, by _apply_bound like the bounds at the nodes). A bound that is
        # infinite on every interval (an end condition only) gets no rows: each would be a
        # dense, never active row of the KKT system.
        self._check_bound_rows: dict[str, np.ndarray] = {}
        for name, (lb, ub) in pb.bounds.items() if check_nodes else ():
            lo = _vector(lb, K, f"lower bound of {name}")
            hi = _vector(ub, K, f"upper bound of {name}")
            lo_c, hi_c = np.minimum(lo[:-1], lo[1:]), np.maximum(hi[:-1], hi[1:])
            if np.all(np.isinf(lo_c) & np.isinf(hi_c)):
                continue
            add(f"check_bound:{name}", C_mat[check_row[name], :], -np.inf, np.inf)
            self._check_bound_rows[name] = self._g_rows[f"check_bound:{name}"]
        for c in pb.terminal_constraints:
            add(c.name, local(c.expr(terminal), c.name), c.lb, c.ub)
        self._chain_bound_rows: dict[str, np.ndarray] = {}
        if not lifted:
            # chain-state bounds become (linear) general constraints on nodes 1..N
            for name in pb.chain_names:
                if name in pb.bounds:
                    i = pb.chain_names.index(name)
                    add(f"bound:{name}", Y[i, :], -np.inf, np.inf)
                    self._chain_bound_rows[name] = self._g_rows[f"bound:{name}"]
        if lifted:
            add("chain", ca.vec(Y) - chain_tail, 0.0, 0.0)

        cost = ca.SX(0)
        if pb.running_cost is not None:
            L = ca.vertcat(*[local(pb.running_cost(v), "running cost", 1) for v in nodes])
            cost += ca.dot(ca.DM(grid.quadrature), L)
        if pb.terminal_cost is not None:
            cost += local(pb.terminal_cost(terminal), "terminal cost", 1)

        self._lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self._ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        phi = ca.vertcat(*local_exprs) if local_exprs else ca.SX(0, 1)
        phi_sym = ca.vertcat(*local_syms) if local_syms else ca.SX(0, 1)
        g_lin = ca.vertcat(*g) if g else ca.SX(0, 1)

        def constant(expr: ca.SX, wrt: ca.SX) -> ca.DM:
            jac = ca.jacobian(expr, wrt)
            for sym in (w, P, phi_sym):
                if ca.depends_on(jac, sym):
                    raise ProblemDefinitionError(
                        "internal: the coupling between nodes is not linear."
                    )
            return ca.sparsify(ca.evalf(jac))

        # the lifted variables seen by the node-local functions: w, then the check values that
        # a nonlinear function uses; the others (bounds only) are replaced by their linear
        # expressions, so they cost a sparse row of D and E and no Hessian work
        w_base = w
        kept: list[int] = []
        if n_check:
            used = np.array(ca.which_depends(phi, C_sym, 1, False), dtype=bool)
            kept, dropped = np.flatnonzero(used).tolist(), np.flatnonzero(~used).tolist()
            g_lin = ca.substitute(g_lin, C_sym[dropped], check_lin[dropped])
            w = ca.vertcat(w_base, C_sym[kept])
        self._maps = {
            "C": constant(g_lin, phi_sym),
            "D": constant(g_lin, w),
            "E": constant(g_lin, P),
            "c_f": constant(cost, phi_sym).T,
        }
        if n_check and kept:
            self._maps["Lw"] = constant(check_lin[kept], w_base)
            self._maps["Lp"] = constant(check_lin[kept], P)
        g_w = ca.substitute(g_lin, phi_sym, phi)
        cost_w = ca.substitute(cost, phi_sym, phi)
        Q_w = ca.substitute(Q, phi_sym, phi)
        node_w = ca.Function(
            "node_values_w", [w, P], [U, Xfull, A, Yfull, Q_w, cost_w, g_w, chain_tail]
        )
        self._derivatives(w, P, phi, node_w, lifted, int(w_base.numel()))
        self.nz = int(z.numel())
        self._layout(xd_rows)

    def _derivatives(
        self, w: ca.SX, P: ca.SX, phi: ca.SX, node_w: ca.Function, lifted: bool, nw: int
    ) -> None:
        """The NLP and its exact derivatives from the node-local functions ``phi``.

        With ``w = M z + Np P`` (``M = I`` when lifted, then the check-point rows
        ``Lw M``, ``Lw Np + Lp``): ``g = C phi + D w + E P``, ``J = (C dphi/dw + D) M``,
        ``grad f = M^T dphi/dw^T c_f``, ``H = M^T (sum_r mu_r d2phi_r/dw2) M`` with
        ``mu = sigma c_f + C^T lambda``. ``nw`` is the size of ``w`` without the check values.
        """
        C, D, E, c_f = (self._maps[k] for k in ("C", "D", "E", "c_f"))
        nP = int(P.numel())
        if lifted:
            M = ca.sparsify(ca.DM.eye(nw))
            Np = ca.DM(nw, nP)
        else:
            nzc, nU = self._nzc, self._nU
            M = ca.DM(ca.Sparsity(nw, nzc))
            M[:nzc, :] = ca.DM.eye(nzc)
            Np = ca.DM(ca.Sparsity(nw, nP))
            if nw > nzc:
                M[nzc:, :nU] = self._Cy
                nx, ny = self.sizes["x"], self.sizes["y"]
                Np[nzc:, nx : nx + ny] = self._Cp
            M, Np = ca.sparsify(M), ca.sparsify(Np)
        if "Lw" in self._maps:
            Lw, Lp = self._maps["Lw"], self._maps["Lp"]
            M = ca.sparsify(ca.vertcat(M, ca.mtimes(Lw, M)))
            Np = ca.sparsify(ca.vertcat(Np, ca.mtimes(Lw, Np) + Lp))
        mu = ca.SX.sym("mu", phi.numel())
        phi_fn = ca.Function("phi", [w, P], [phi])
        dphi_fn = ca.Function("dphi", [w, P], [ca.jacobian(phi, w)])
        d2phi_fn = ca.Function("d2phi", [w, P, mu], [ca.hessian(ca.dot(mu, phi), w)[0]])
        zm, Pm = ca.MX.sym("z", M.shape[1]), ca.MX.sym("p", nP)
        sm, lm = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", C.shape[0])
        wm = ca.mtimes(M, zm) + ca.mtimes(Np, Pm)
        phim = phi_fn(wm, Pm)
        fm = ca.mtimes(c_f.T, phim)
        gm = ca.mtimes(C, phim) + ca.mtimes(D, wm) + ca.mtimes(E, Pm)
        dphim = dphi_fn(wm, Pm)
        mum = sm * c_f + ca.mtimes(C.T, lm)
        self._nlp = {"x": zm, "p": Pm, "f": fm, "g": gm}
        self._nlp_options = {
            "expand": False,  # keep the condensation as sparse constant products
            # IPOPT copies the gradient's nonzeros as a dense vector: it must be dense
            "grad_f": ca.Function(
                "grad_f", [zm, Pm], [fm, ca.densify(ca.mtimes(M.T, ca.mtimes(dphim.T, c_f)))]
            ),
            "jac_g": ca.Function(
                "jac_g",
                [zm, Pm],
                [gm, ca.mtimes(C, ca.mtimes(dphim, M)) + ca.sparsify(ca.mtimes(D, M))],
            ),
            "hess_lag": ca.Function(
                "hess_lag",
                [zm, Pm, sm, lm],
                [ca.triu(ca.mtimes(M.T, ca.mtimes(d2phi_fn(wm, Pm, mum), M)))],
            ),
        }
        self._node_values = ca.Function("node_values", [zm, Pm], list(node_w(wm, Pm)))

    @staticmethod
    def _checked(expr: ca.SX, n: int, what: str) -> ca.SX:
        expr = ca.vec(ca.SX(expr))
        if expr.numel() != n:
            raise ProblemDefinitionError(f"{what} returned {expr.numel()} values, expected {n}.")
        return expr

    def _layout(self, xd_rows: list[str]) -> None:
        """Index of every decision sample in ``z`` (-1 where a node has none) and the bounds."""
        pb, N, K = self.problem, self.grid.N, self.grid.N + 1
        nu, na, ny = self.sizes["u"], self.sizes["a"], self.sizes["y"]
        nxd = len(xd_rows)
        self._index: dict[str, np.ndarray] = {}
        for i, n in enumerate(pb.inputs):
            self._index[n] = i + nu * np.arange(K)
        offset = nu * K
        for i, n in enumerate(xd_rows):
            self._index[n] = np.concatenate([[-1], offset + i + nxd * np.arange(N)])
        offset += nxd * N
        for i, n in enumerate(pb.aux):
            self._index[n] = offset + i + na * np.arange(K)
        offset += na * K + self.sizes["q"]
        if self.formulation == "lifted":
            for i, n in enumerate(pb.chain_names):
                self._index[n] = np.concatenate([[-1], offset + i + ny * np.arange(N)])
        self._lbx_default = np.full(self.nz, -np.inf)
        self._ubx_default = np.full(self.nz, np.inf)
        self._lbg_default, self._ubg_default = self._lbg.copy(), self._ubg.copy()
        for s in pb.split_states:
            for part in ("plus", "minus"):
                self._lbx_default[self._index[f"{s}_{part}"][1:]] = 0.0
        for name, (lb, ub) in pb.bounds.items():
            self._apply_bound(
                self._lbx_default, self._ubx_default, self._lbg_default, self._ubg_default,
                name, lb, ub,
            )

    def _apply_bound(
        self,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        ubg: np.ndarray,
        name: str,
        lb: object,
        ub: object,
    ) -> None:
        K = self.grid.N + 1
        lo = _vector(lb, K, f"lower bound of {name}")
        hi = _vector(ub, K, f"upper bound of {name}")
        if np.any(lo > hi):
            raise InfeasibleProblemError(
                f"bounds of {name} are empty at node(s) {np.flatnonzero(lo > hi).tolist()} "
                "(lower > upper)."
            )
        if name in self._check_bound_rows:
            # between nodes k and k+1 the looser of their bounds: a bound pinning one node
            # (an end condition) must not spread over the interval
            rows = self._check_bound_rows[name]
            c = rows.size // self.grid.N
            lbg[rows] = np.repeat(np.minimum(lo[:-1], lo[1:]), c)
            ubg[rows] = np.repeat(np.maximum(hi[:-1], hi[1:]), c)
        if name in self.problem.split_states:
            # x = x+ - x-: lb <= x <= ub  <=>  x+ in [max(lb,0), max(ub,0)], x- likewise
            self._apply_bound(lbx, ubx, lbg, ubg, f"{name}_plus",
                              np.maximum(lo, 0.0), np.maximum(hi, 0.0))
            self._apply_bound(lbx, ubx, lbg, ubg, f"{name}_minus",
                              np.maximum(-hi, 0.0), np.maximum(-lo, 0.0))
            return
        if name in self._chain_bound_rows:
            rows = self._chain_bound_rows[name]
            lbg[rows], ubg[rows] = lo[1:], hi[1:]
            return
        if name not in self._index:
            raise ProblemDefinitionError(
                f"{shown(name)} is not a decision sample; known: {sorted(self._index)}."
            )
        idx = self._index[name]
        keep = idx >= 0
        lbx[idx[keep]] = lo[keep]
        ubx[idx[keep]] = hi[keep]

    def _solver(self, kind: str) -> ca.Function:
        if kind not in self._solvers:
            options = {**self._options, **self._nlp_options}
            if kind == "warm":
                options.update(WARM_OPTIONS)
            self._solvers[kind] = ca.nlpsol(f"sinc_{kind}", "ipopt", self._nlp, options)
        return self._solvers[kind]

    # -- solving --------------------------------------------------------------------------
    def parameter_vector(
        self,
        x0: Sequence[float] | np.ndarray = (),
        y0: Sequence[float] | np.ndarray = (),
        q0: Sequence[float] | np.ndarray = (),
        p: Sequence[float] | np.ndarray = (),
    ) -> np.ndarray:
        """Stack start values and user parameters into the NLP parameter ``[x0, y0, q0, p]``.

        Parameters
        ----------
        x0, y0, q0 : array_like
            Start values of the slow states ``(nx,)``, chain states ``(ny,)``, quadratures
            ``(nq,)``; an empty argument means zeros.
        p : array_like
            User parameters ``(np,)``.

        Returns
        -------
        numpy.ndarray
            Shape ``(nx + ny + nq + np,)``.
        """
        out = []
        for value, key in ((x0, "x"), (y0, "y"), (q0, "q"), (p, "p")):
            n = self.sizes[key]
            arr = np.asarray(value, dtype=float).reshape(-1)
            out.append(np.zeros(n) if arr.size == 0 else _vector(arr, n, f"block {key}"))
        return np.concatenate(out)

    def guess(
        self, samples: Mapping[str, np.ndarray] | None = None, parameters: np.ndarray | None = None
    ) -> np.ndarray:
        """A decision vector ``z`` from per-signal node samples (missing ones are zero).

        Parameters
        ----------
        samples : mapping of str to array_like, optional
            Signal name -> ``(N + 1,)`` samples. A split state's samples fill its two parts;
            chain states are used by the lifted formulation only.
        parameters : numpy.ndarray, optional
            NLP parameters; when given, the quadrature end values are set consistently.

        Returns
        -------
        numpy.ndarray
            Shape ``(nz,)``.
        """
        K = self.grid.N + 1
        z = np.zeros(self.nz)
        samples = dict(samples or {})
        for s in self.problem.split_states:
            if s in samples and f"{s}_plus" not in samples:
                vals = _vector(samples[s], K, f"guess of {s}")
                samples[f"{s}_plus"], samples[f"{s}_minus"] = np.maximum(vals, 0), np.maximum(
                    -vals, 0
                )
        for name, values in samples.items():
            idx = self._index.get(name)
            if idx is None:
                continue  # derived signals (quadratures, chain states when condensed)
            vals = _vector(values, K, f"guess of {name}")
            z[idx[idx >= 0]] = vals[idx >= 0]
        if parameters is not None:
            z = self._consistent(z, np.asarray(parameters, dtype=float))
        return z

    def _consistent(self, z: np.ndarray, P: np.ndarray) -> np.ndarray:
        """Set the dependent parts of ``z`` (lifted chain states, quadrature ends) from the
        independent ones, so an initial point satisfies the linear equalities exactly."""
        z = z.copy()
        nq = self.sizes["q"]
        if self.formulation == "lifted" and self.sizes["y"]:
            chain = np.array(self._node_values(z, P)[7]).ravel()
            z[self._nzc :] = chain
        if nq:
            Q = np.array(self._node_values(z, P)[4])
            z[self._nzc - nq : self._nzc] = Q[:, -1]
        return z

    def solve(
        self,
        parameters: np.ndarray,
        *,
        guess: np.ndarray | Mapping[str, np.ndarray] | None = None,
        warm: SolveResult | None = None,
        bounds: Mapping[str, tuple[object, object]] | None = None,
        free_start: bool = False,
    ) -> SolveResult:
        """Solve the NLP once.

        Parameters
        ----------
        parameters : numpy.ndarray
            From :meth:`parameter_vector`.
        guess : array or mapping, optional
            Initial primal point (``(nz,)`` or per-signal samples); default zeros.
        warm : SolveResult, optional
            Warm start from this result (primal and dual) with the warm IPOPT instance.
            ``guess``, when also given, replaces its primal point (e.g. a time-shifted plan).
        bounds : mapping, optional
            Per-solve overrides of the simple bounds, ``name -> (lb, ub)`` with scalars or
            ``(N + 1,)`` arrays. At check points they apply to the signals that have check
            rows (a default bound finite on some interval), with the looser-neighbour rule.
        free_start : bool, optional
            Do not enforce the path constraints at node 0 (use when the first inputs are fixed
            to continue a running plan: node 0 is then fully determined). Check points stay
            enforced: the plan is followed from node 0 on, and they are not fixed by it.

        Returns
        -------
        SolveResult
            Never raises on a solver failure: check ``success`` and ``status``.
        """
        P = np.asarray(parameters, dtype=float).reshape(-1)
        if P.size != self._nlp["p"].numel():
            raise ProblemDefinitionError(
                f"parameter vector has {P.size} entries, expected {self._nlp['p'].numel()}."
            )
        if not np.all(np.isfinite(P)):
            raise ProblemDefinitionError("the start state / parameters contain NaN or inf.")
        lbx, ubx = self._lbx_default.copy(), self._ubx_default.copy()
        lbg, ubg = self._lbg_default.copy(), self._ubg_default.copy()
        for name, (lb, ub) in (bounds or {}).items():
            self._apply_bound(lbx, ubx, lbg, ubg, name, lb, ub)
        if free_start:
            # node 0 is "now": with its inputs fixed, a path constraint there is fixed by the
            # parameters and could only make the NLP infeasible
            for c in self.problem.path_constraints:
                rows = self._g_rows[c.name]
                m = rows.size // (self.grid.N + 1)
                lbg[rows[:m]], ubg[rows[:m]] = -np.inf, np.inf
        if isinstance(guess, Mapping):
            z0 = self.guess(guess)
        elif guess is not None:
            z0 = np.asarray(guess, dtype=float).reshape(-1).copy()
        elif warm is not None:
            z0 = warm.z.copy()
        else:
            z0 = np.zeros(self.nz)
        if z0.size != self.nz:
            raise ProblemDefinitionError(f"guess has {z0.size} entries, expected {self.nz}.")
        z0 = self._consistent(np.clip(z0, lbx, ubx), P)
        args = {"x0": z0, "p": P, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if warm is not None:
            solver = self._solver("warm")
            args["lam_x0"] = warm.lam_x
            args["lam_g0"] = warm.lam_g
        else:
            solver = self._solver("cold")
        start = time.perf_counter()
        with signals_after_solve():  # Ctrl-C is an interrupt, not a failed plan
            sol = solver(**args)
        elapsed = time.perf_counter() - start
        stats = solver.stats()
        z = np.array(sol["x"]).ravel()
        status = str(stats.get("return_status", "unknown"))
        return SolveResult(
            status=status,
            success=status in SUCCESS_STATUSES,
            iterations=int(stats.get("iter_count", -1)),
            solve_time=elapsed,
            ipopt_time=float(stats.get("t_wall_total", elapsed)),
            cost=float(sol["f"]),
            samples=self.samples(z, P),
            start=P,
            z=z,
            lam_x=np.array(sol["lam_x"]).ravel(),
            lam_g=np.array(sol["lam_g"]).ravel(),
            max_violation=self._violation(z, P, lbx, ubx, lbg, ubg),
        )

    def samples(self, z: np.ndarray, parameters: np.ndarray) -> dict[str, np.ndarray]:
        """Every signal at the nodes for a decision vector ``z``.

        Parameters
        ----------
        z : numpy.ndarray
            ``(nz,)`` decision vector.
        parameters : numpy.ndarray
            NLP parameter vector.

        Returns
        -------
        dict of str to numpy.ndarray
            Name -> ``(N + 1,)``.
        """
        pb = self.problem
        U, X, A, Y, Q, *_ = (np.array(v) for v in self._node_values(z, parameters))
        out: dict[str, np.ndarray] = {}
        for names, values in (
            (pb.inputs, U),
            (pb.states, X),
            (pb.aux, A),
            (pb.chain_names, Y),
            (pb.quadratures, Q),
        ):
            for i, n in enumerate(names):
                out[n] = values[i].copy()
        for s in pb.split_states:
            v = out[s]
            out[f"{s}_plus"], out[f"{s}_minus"] = np.maximum(v, 0.0), np.maximum(-v, 0.0)
            idx = self._index[f"{s}_plus"]
            out[f"{s}_plus"][1:] = z[idx[1:]]
            out[f"{s}_minus"][1:] = z[self._index[f"{s}_minus"][1:]]
        return out

    def _violation(
        self,
        z: np.ndarray,
        P: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        ubg: np.ndarray,
    ) -> float:
        g = np.array(self._node_values(z, P)[6]).ravel()
        parts = [lbx - z, z - ubx, lbg - g, g - ubg]
        return float(max(max(np.max(part, initial=0.0), 0.0) for part in parts))

    def constraint_labels(self) -> list[str]:
        """Label of every row of ``g``."""
        return list(self._g_labels)
