"""Generic sinc-collocation transcription of an optimal-control problem (6.2)-(6.7), IPOPT.

The problem is an :class:`~switchpot.nmpc.ocp.OptimalControlProblem` (its signals, dynamics,
cost, constraints and bounds: :mod:`switchpot.nmpc.ocp`); its NLP is built by sinc collocation
(:mod:`switchpot.nmpc.collocation`: the check points, the condensed and lifted formulations).
This module holds what turns that NLP into plans: :class:`Transcription` with its two IPOPT
instances (:data:`COLD_OPTIONS`, :data:`WARM_OPTIONS`), the parameter vector, initial guesses,
solves and warm starts, and the node samples of a solution (:class:`SolveResult`).

Start values ``(x_0, y_0, q_0)`` and user parameters ``p`` are NLP *parameters*, so a new
plan (new start, new goal) reuses the NLP built once; simple bounds on the decision samples can
be changed per solve (e.g. to fix ``u_0``).

Nothing here is vehicle-specific: :mod:`switchpot.nmpc.planners` builds the wheeled-pendulum plan
of Sec. 6.3 and a kinematic unicycle plan on it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from switchpot.errors import ProblemDefinitionError, shown
from switchpot.nmpc.collocation import FORMULATIONS, SincCollocation, _vector
from switchpot.nmpc.interior import single_blas_thread
from switchpot.nmpc.ocp import OptimalControlProblem
from switchpot.nmpc.solver_interrupts import signals_after_solve

#: The NLP solvers of :class:`Transcription`: ``"ipopt"`` (IPOPT with MUMPS, through CasADi)
#: and ``"dense"`` (:class:`~switchpot.nmpc.interior.DenseInteriorPoint`: IPOPT's algorithm on
#: dense linear algebra with compiled derivatives, IPOPT as its fallback).
SOLVERS = ("ipopt", "dense")

#: IPOPT return statuses that count as a usable plan.
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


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
    start_tails : dict of str to numpy.ndarray
        With ``problem.start_tails``: for each slow state and quadrature, the value and slope
        ``(c0, c1, c2)`` (shape ``(3,)``; units of its integrand, per s, per s^2) of its
        integrand's continuation before node 0
        (:func:`~switchpot.nmpc.sinc.start_tail_matrix`); empty otherwise.
    solver : str
        Who solved it: ``"ipopt"``, ``"dense"``, or ``"dense+ipopt"`` (the dense solver did not
        converge and IPOPT solved again; ``status`` and ``iterations`` are IPOPT's).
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
    start_tails: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    solver: str = "ipopt"
    #: where the solve's time went [s]: the dense solver's ``derivatives``, ``fg``,
    #: ``factorizations``, ``total``; IPOPT's ``total`` (its wall time) and ``functions``
    solver_timing: dict[str, float] = dataclasses.field(default_factory=dict)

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
            "solver": self.solver,
        }


#: IPOPT options for a solve from scratch. The exact Hessian (CasADi's default) is kept: the NLP
#: is small, and exact second derivatives keep the iteration count low. The adaptive barrier
#: update roughly halves the iterations on these problems (measured: 12-22 instead of 26-38 for
#: cold IWP plans); ``tol = 1e-6`` with ``constr_viol_tol = 1e-6`` keeps end points and
#: dynamic consistency exact to micrometres. ``record_time``: CasADi 3.6+ puts ``t_wall_total``
#: (IPOPT's own wall time, :attr:`SolveResult.ipopt_time`) in the solver's stats only with it
#: (the per-function ``t_wall_nlp_*`` are always there); ``print_time`` only prints.
COLD_OPTIONS: dict[str, object] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "record_time": True,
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


class Transcription(SincCollocation):
    """The NLP of (6.7) for an :class:`OptimalControlProblem`, built once and solved many times.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem definition.
    ipopt_options : mapping, optional
        Overrides of :data:`COLD_OPTIONS` (CasADi ``nlpsol`` option names, e.g.
        ``{"ipopt.max_iter": 5}``).
    formulation : {"condensed", "lifted"}, optional
        See :mod:`switchpot.nmpc.collocation`.
    solver : {"ipopt", "dense"}, optional
        :data:`SOLVERS`; default IPOPT. ``"dense"`` solves with
        :class:`~switchpot.nmpc.interior.DenseInteriorPoint` (same tolerances and iteration cap
        as the IPOPT options) and re-solves with IPOPT when it does not converge, so a failure
        is reported with IPOPT's status.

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
        solver: str = "ipopt",
    ) -> None:
        if formulation not in FORMULATIONS:
            raise ProblemDefinitionError(
                f"formulation {shown(formulation)} unknown; use one of {FORMULATIONS}."
            )
        if solver not in SOLVERS:
            raise ProblemDefinitionError(f"solver {shown(solver)} unknown; use one of {SOLVERS}.")
        self.solver = solver
        self.problem = problem
        self.grid = problem.grid
        self.formulation = formulation
        start = time.perf_counter()
        self._options = {**COLD_OPTIONS, **(ipopt_options or {})}
        self._solvers: dict[str, ca.Function] = {}
        self._build()
        self._solver("cold")
        self._solver("warm")  # built now, so a real-time loop never pays for it mid-run
        self._dense = None
        if solver == "dense":
            from switchpot.nmpc.condensed import CondensedNLP
            from switchpot.nmpc.interior import DenseInteriorPoint

            self._dense = DenseInteriorPoint(CondensedNLP(**self._dense_parts))
        self.build_time = time.perf_counter() - start

    def _dense_options(self, warm: bool):
        """The dense solver's options from the IPOPT ones (tolerances, iteration cap); a warm
        start like :data:`WARM_OPTIONS`."""
        from switchpot.nmpc.interior import InteriorPointOptions

        o = self._options
        common = {
            # a tenth of IPOPT's tol: at the same tol the predictor-corrector stops further from
            # the optimum than IPOPT does (Table 6.1 plan, against IPOPT at tol 1e-10: cost
            # 3.4e-6 off, IPOPT 2e-7); at a tenth 1.5e-7, in 13 iterations instead of 11
            "tol": 0.1 * float(o["ipopt.tol"]),
            "constr_viol_tol": float(o["ipopt.constr_viol_tol"]),
            "max_iter": int(o["ipopt.max_iter"]),
        }
        if not warm:
            return InteriorPointOptions(**common)
        push = WARM_OPTIONS["ipopt.warm_start_bound_push"]
        return InteriorPointOptions(
            **common,
            warm_start=True,
            mu_init=float(WARM_OPTIONS["ipopt.mu_init"]),
            bound_push=push,
            bound_frac=WARM_OPTIONS["ipopt.warm_start_bound_frac"],
            slack_bound_push=WARM_OPTIONS["ipopt.warm_start_slack_bound_push"],
            slack_bound_frac=WARM_OPTIONS["ipopt.warm_start_slack_bound_frac"],
            mult_bound_push=WARM_OPTIONS["ipopt.warm_start_mult_bound_push"],
        )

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
        used = "ipopt"
        start = time.perf_counter()
        with signals_after_solve():  # Ctrl-C is an interrupt, not a failed plan
            sol = None
            if self._dense is not None:
                with single_blas_thread():
                    dense = self._dense.solve(
                        z0, P, lbx, ubx, lbg, ubg,
                        lam_x0=args.get("lam_x0"), lam_g0=args.get("lam_g0"),
                        options=self._dense_options(warm is not None),
                    )
                used = "dense"
                if dense.success:
                    sol = {"x": dense.x, "f": dense.f, "lam_x": dense.lam_x,
                           "lam_g": dense.lam_g}
                    stats = {"return_status": dense.status, "iter_count": dense.iterations,
                             "t_wall_total": dense.timing["total"]}
                    timing = dense.timing
                else:
                    used = "dense+ipopt"  # IPOPT solves again and reports its status
            if sol is None:
                sol = solver(**args)
                stats = solver.stats()
                timing = {
                    "total": float(stats.get("t_wall_total", 0.0)),
                    "functions": float(sum(v for k, v in stats.items()
                                           if k.startswith("t_wall_nlp_"))),
                }
        elapsed = time.perf_counter() - start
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
            start_tails=self.start_tails(z, P),
            solver=used,
            solver_timing=timing,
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

    def start_tails(self, z: np.ndarray, parameters: np.ndarray) -> dict[str, np.ndarray]:
        """Start tails of the integrands for a decision vector ``z`` (see
        :class:`SolveResult`).

        Parameters
        ----------
        z : numpy.ndarray
            ``(nz,)`` decision vector.
        parameters : numpy.ndarray
            NLP parameter vector.

        Returns
        -------
        dict of str to numpy.ndarray
            Slow-state or quadrature name -> ``(c0, c1, c2)``; empty without
            ``problem.start_tails``.
        """
        pb = self.problem
        if not pb.start_tails:
            return {}
        values = np.array(self._node_values(z, parameters)[8])
        return {n: values[i].copy() for i, n in enumerate((*pb.states, *pb.quadratures))}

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
