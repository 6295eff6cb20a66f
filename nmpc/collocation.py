"""Sinc collocation of an :class:`~switchpot.nmpc.ocp.OptimalControlProblem` into an NLP (6.7).

The signals of the problem become decision samples at the nodes of its grid (the slow and chain
states' node 0 being start values, NLP parameters), its dynamics and quadratures the
integral-form equalities with the exact sinc weights, its cost the exact quadrature (see
:mod:`switchpot.nmpc.ocp` for the signal kinds).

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

Start tails (``start_tails=True``). The integral form ``x_j = x_0 + sum_k W[j, k] f_k`` takes
the samples of ``f`` before node 0 as zero, which is right for a plan from rest but not for one
that starts in motion: the sinc series then rings near node 0 and misintegrates by about
``0.035 T f_0`` (the IWP's warm re-plans ended centimetres off their goals). With start tails
the dynamics and quadratures add the integral of a smooth continuation of each integrand
before node 0 (:func:`~switchpot.nmpc.sinc.start_tail_matrix`): its value, slope and curvature
at node 0 with the inputs at zero (as their sinc series are at the earlier nodes), node-local
functions of node 0, so the NLP keeps its size and structure.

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

:class:`SincCollocation` builds this NLP once, with its exact derivatives and the layout of the
decision vector and bounds; it is the construction half of
:class:`~switchpot.nmpc.transcription.Transcription` (its base class), apart from the IPOPT
solvers, the solves and warm starts that use what it built.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import casadi as ca
import numpy as np

from switchpot.errors import InfeasibleProblemError, ProblemDefinitionError, shown
from switchpot.nmpc.ocp import NodeVariables, check_times
from switchpot.nmpc.sinc import local_lagrange_matrix

#: The two formulations of the NLP (module docstring).
FORMULATIONS = ("condensed", "lifted")

#: Nodes of the local Lagrange interpolation of the slow states at check points (4 = cubic).
#: The global sinc interpolant would couple every check row to every slow-state sample: on the
#: IWP that made the Hessian and KKT system dense and doubled the cost of an iteration
#: (measured, ``check_points = 1``: 113 ms instead of 68 ms per cold solve). Slow states are
#: integrals and enter the constraints weakly: on the Fig. 6.3 plan the cubic differs from the
#: plan's ``v`` (the integral of the interpolated ``vdot``) by 1.3 mm/s, which moves ``|tau|``
#: by 4e-6 N m (``d|tau|/dv`` <= 3.2e-3 N m s/m); the sinc interpolant differs by 0.1 mm/s.
CHECK_STATE_POINTS = 4


def _vector(value: object, n: int, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise ProblemDefinitionError(f"{what}: expected {n} values, got {arr.size}.")
    return arr


class SincCollocation:
    """The NLP of (6.7) for an :class:`~switchpot.nmpc.ocp.OptimalControlProblem`, as built by
    sinc collocation: the base of :class:`~switchpot.nmpc.transcription.Transcription`.

    Not used alone: ``Transcription.__init__`` sets ``problem``, ``grid`` and ``formulation``
    (one of :data:`FORMULATIONS`) and calls :meth:`_build`, which sets ``sizes``, ``nz``, the NLP
    with its derivative functions, the constraint labels and rows, and the default bounds of
    the decision samples and constraints (:meth:`_apply_bound` changes them per solve).
    """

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

        # -- start tails (OptimalControlProblem.start_tails): the integrands' continuation
        # before node 0, as value, slope and curvature there. Before the grid the inputs and
        # aux samples are zero at the nodes (their sinc series are), so the continuation's
        # samples are the integrand with zero inputs, differentiated along the plan at node 0:
        # the slow states move by their ode, the chain states by the next level (the input at
        # the top). The inputs' own time derivative at node 0 is left out of the curvature:
        # there the input series goes from u_0 to the zero samples before it within one
        # sample, so its derivative describes that step, not the plan over the earlier nodes
        # (measured on the benchmark's warm re-plans: no better end points with it, and the
        # Fig. 6.3 plan would change, 21 IPOPT iterations instead of 19). So the tails are
        # functions of node 0 alone: node-local like everything else.
        z0 = ca.vertcat(x0, y0)
        has_tails = pb.start_tails and (nx + nq) > 0
        xdot0 = self._checked(pb.ode(nodes[0]), nx, "ode") if nx and has_tails else ca.SX(nx, 1)
        ydot0_rows: list[ca.SX] = []
        yddot0_rows: list[ca.SX] = []
        row = 0
        for i, r in enumerate(pb.input_orders):
            for level in range(r):  # chain row `row` is the (r - level)-fold integral of u_i
                ydot0_rows.append(y0[row + 1] if level + 1 < r else U[i, 0])
                if level + 2 < r:
                    yddot0_rows.append(y0[row + 2])
                else:  # the input, or (top level) its derivative, left out (see above)
                    yddot0_rows.append(U[i, 0] if level + 1 < r else ca.SX(0))
                row += 1
        zdot0 = ca.vertcat(xdot0, *ydot0_rows)
        xddot0 = ca.jtimes(xdot0, z0, zdot0) if nx and has_tails else ca.SX(nx, 1)
        zddot0 = ca.vertcat(xddot0, *yddot0_rows)
        free0 = ca.vertcat(U[:, 0], A[:, 0])

        def start_tail(actual: ca.SX) -> ca.SX:
            """``(n, 3)``: value, slope [1/s] and curvature [1/s^2] of the continuation of
            ``actual`` (the integrands at node 0, ``(n,)``)."""
            value = ca.substitute(actual, free0, ca.DM.zeros(free0.numel()))
            rate_sym = ca.SX.sym("rate", z0.numel())  # z0's rate, independent for d/dz0
            rate = ca.jtimes(value, z0, rate_sym)
            curvature = ca.jtimes(rate, ca.vertcat(z0, rate_sym), ca.vertcat(zdot0, zddot0))
            slope = ca.substitute(rate, rate_sym, zdot0)
            return ca.horzcat(value, slope, ca.substitute(curvature, rate_sym, zdot0))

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
        # (K, 3): the tails' integrals to every node
        G1 = ca.DM(grid.start_tail_weights) if has_tails else ca.DM(K, 3)
        tails = ca.SX(nx + nq, 3)  # value, slope, curvature of each integrand's start tail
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
            integral = (W1[1:, :] @ F.T).T
            if pb.start_tails:
                tx = ca.reshape(local(start_tail(xdot0), "ode start tail", 3 * nx), nx, 3)
                integral += (G1[1:, :] @ tx.T).T
                tails[:nx, :] = tx
            add("dynamics", X - ca.repmat(x0, 1, N) - integral, 0.0, 0.0)
        if nq:
            G = ca.horzcat(*[local(pb.quadrature_rhs(v), "quadrature", nq) for v in nodes])
            Q = ca.repmat(q0, 1, K) + (W1 @ G.T).T
            if pb.start_tails:
                rhs0 = self._checked(pb.quadrature_rhs(nodes[0]), nq, "quadrature")
                tq = ca.reshape(local(start_tail(rhs0), "quadrature start tail", 3 * nq), nq, 3)
                Q += (G1 @ tq.T).T
                tails[nx:, :] = tq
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
        tails_w = ca.substitute(tails, phi_sym, phi)
        node_w = ca.Function(
            "node_values_w",
            [w, P],
            [U, Xfull, A, Yfull, Q_w, cost_w, g_w, chain_tail, tails_w],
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
        # what the dense interior-point solver evaluates (nmpc.condensed, nmpc.interior)
        self._dense_parts = {"w": w, "P": P, "phi": phi, "M": M, "Np": Np, "C": C, "D": D,
                             "E": E, "c_f": c_f}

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
