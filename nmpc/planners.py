"""The planners: the problems of :mod:`switchpot.nmpc.problems` posed on the sinc transcription.

:class:`WheeledPendulumPlanner` builds the Sec. 6.3.1
:class:`~switchpot.nmpc.ocp.OptimalControlProblem` of the IWP from its
:class:`~switchpot.nmpc.problems.IWPPlanParameters` and model maps (the formulation and its cost
choices: :mod:`switchpot.nmpc.problems`), its transcription once, its initial and continuation
guesses, and plans per start state and goal (:class:`~switchpot.nmpc.plan.IWPPlan`).
:class:`UnicyclePlanner` does the same for a kinematic unicycle (rest to rest at a goal pose).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from switchpot import codegen, models
from switchpot.errors import InfeasibleProblemError, ProblemDefinitionError, shown
from switchpot.nmpc.ocp import Constraint, NodeVariables, OptimalControlProblem
from switchpot.nmpc.plan import IWPPlan
from switchpot.nmpc.problems import (
    IWP_PLAN_TABLE_6_1,
    IWP_STATE,
    IWPPlanParameters,
    UnicyclePlanParameters,
    WheeledPendulumMaps,
    default_wheeled_pendulum,
)
from switchpot.nmpc.sinc import SincGrid
from switchpot.nmpc.transcription import SolveResult, Transcription


class WheeledPendulumPlanner:
    """The Sec. 6.3.1 planning NLP for the IWP, built once, solved per start state and goal.

    Parameters
    ----------
    parameters : IWPPlanParameters, optional
        Grid, bounds and cost choices; default :data:`IWP_PLAN_TABLE_6_1`.
    compiled : codegen.CompiledModel, optional
        The planner's model; default the Table 4.1 IWP.
    ipopt_options : mapping, optional
        Extra ``nlpsol`` options (e.g. ``{"ipopt.max_iter": 5}``).

    Notes
    -----
    NLP parameters (no rebuild for a new plan): the start state ``x0`` (all 7 states; ``xo, yo``
    enter only through the quadratures) and the goal. Per-solve bounds fix the first input
    samples when a plan must continue the previous one's accelerations.
    """

    def __init__(
        self,
        parameters: IWPPlanParameters = IWP_PLAN_TABLE_6_1,
        compiled: codegen.CompiledModel | None = None,
        ipopt_options: Mapping[str, object] | None = None,
    ) -> None:
        self.parameters = parameters
        self.compiled = compiled if compiled is not None else default_wheeled_pendulum()
        self.maps = WheeledPendulumMaps(self.compiled)
        self.grid = SincGrid(parameters.N, parameters.T)
        options = {"ipopt.max_iter": parameters.max_iter, **(ipopt_options or {})}
        self.transcription = Transcription(
            self.problem(), options, formulation=parameters.formulation, solver=parameters.solver
        )

    # -- the problem ------------------------------------------------------------------------
    def _state(self, v: NodeVariables) -> ca.SX:
        """Full 7-state vector at a node (``xo, yo`` are irrelevant to the dynamics: zero)."""
        return ca.vertcat(0, 0, v["theta"], v["alpha"], v["alphadot"], v["v"], v["thetadot"])

    def _w(self, v: NodeVariables) -> ca.SX:
        return ca.vertcat(v["thetaddot"], v["alphaddot"])

    def problem(self) -> OptimalControlProblem:
        """The :class:`OptimalControlProblem` of Sec. 6.3.1 (see :mod:`switchpot.nmpc.problems`)."""
        pp, grid = self.parameters, self.grid
        maps = self.maps
        N = grid.N
        path: list[Constraint] = []
        keep = 1.0 - pp.margin  # the enforced share of each bound
        if pp.tau_max is not None:
            # |tau|^2 = tau_r^2 + tau_l^2 <= tau_max^2: smooth, and the quantity of Fig. 6.5
            def torque_norm2(v: NodeVariables) -> ca.SX:
                tau = maps.torque(self._state(v), self._w(v))
                return ca.sumsqr(tau)

            path.append(Constraint("torque", torque_norm2, -np.inf, (keep * pp.tau_max) ** 2))
        terminal = [
            # at rest with zero pitch, else the vehicle cannot stay at rest (Sec. 6.3.1)
            Constraint(
                "rest",
                lambda v: ca.vertcat(v["alpha"], v["alphadot"], v["thetadot"]),
                0.0,
                0.0,
            ),
        ]
        terminal_cost = None
        if pp.terminal == "equality":
            terminal.append(
                Constraint(
                    "goal",
                    lambda v: ca.vertcat(v["xo"] - v["xg"], v["yo"] - v["yg"]),
                    0.0,
                    0.0,
                )
            )
        else:
            eps = pp.terminal_smoothing

            def terminal_cost(v: NodeVariables) -> ca.SX:
                ex, ey = v["xo"] - v["xg"], v["yo"] - v["yg"]
                return pp.terminal_weight * (ca.sqrt(ex**2 + ey**2 + eps**2) - eps)

        def running_cost(v: NodeVariables) -> ca.SX:
            # |v| = v+ + v- exactly (v is a split state, the weights are positive)
            return (
                v["v_plus"]
                + v["v_minus"]
                + pp.effort_weight * (v["thetaddot"] ** 2 + v["alphaddot"] ** 2)
                + pp.yaw_rate_weight * v["thetadot"] ** 2
            )

        end_only = np.r_[np.full(N, np.inf), 0.0]
        bounds: dict[str, tuple[object, object]] = {
            "v": (-end_only, end_only),  # v_N = 0
            # |alpha| <= alpha_m at every node (and check point)
            "alpha": (-keep * pp.alpha_max, keep * pp.alpha_max),
        }
        if pp.thetadot_max is not None:
            bounds["thetadot"] = (-keep * pp.thetadot_max, keep * pp.thetadot_max)
        if pp.rest_inputs_at_end:
            bounds["thetaddot"] = (-end_only, end_only)
            bounds["alphaddot"] = (-end_only, end_only)
        return OptimalControlProblem(
            grid=grid,
            inputs=("thetaddot", "alphaddot"),
            input_orders=(2, 2),
            chain_names=("theta", "thetadot", "alpha", "alphadot"),
            states=("v",),
            ode=lambda v: maps.vdot(self._state(v), self._w(v)),
            split_states=("v",),
            quadratures=("xo", "yo"),
            quadrature_rhs=lambda v: ca.vertcat(
                v["v"] * ca.cos(v["theta"]), v["v"] * ca.sin(v["theta"])
            ),
            parameters=("xg", "yg"),
            running_cost=running_cost,
            terminal_cost=terminal_cost,
            path_constraints=tuple(path),
            terminal_constraints=tuple(terminal),
            bounds=bounds,
            check_points=pp.check_points,
            start_tails=pp.start_tails,
        )

    # -- solving ----------------------------------------------------------------------------
    def check_start(self, x0: np.ndarray, alpha_max: float | None = None) -> np.ndarray:
        """Validate a start state (7,); raises on states that violate the bounds by construction.

        Parameters
        ----------
        x0 : numpy.ndarray
            Start state (7,).
        alpha_max : float, optional
            The pitch bound of the solve [rad]; default ``parameters.alpha_max``.

        Raises
        ------
        InfeasibleProblemError
            Wrong shape, non-finite, or ``|alpha_0| > alpha_max``.
        """
        x = np.asarray(x0, dtype=float).reshape(-1)
        if x.size != 7 or not np.all(np.isfinite(x)):
            raise InfeasibleProblemError(
                f"start state must be 7 finite numbers {IWP_STATE}, got {shown(x0)}."
            )
        bound = self.parameters.alpha_max if alpha_max is None else alpha_max
        if abs(x[3]) > bound:
            raise InfeasibleProblemError(
                f"start pitch |alpha| = {abs(x[3]):.4f} rad exceeds alpha_max = "
                f"{bound:.4f} rad: no plan can satisfy the pitch bound."
            )
        return x

    @functools.cached_property
    def _linear_vdot(self) -> tuple[float, float]:
        """``(d vdot / d alpha, d vdot / d alphaddot)`` at rest, from the compiled model: the
        linearised forward dynamics ``vdot = k_alpha alpha + k_acc alphaddot`` used to make
        initial guesses nearly dynamically consistent."""
        x, w = ca.SX.sym("x", 7), ca.SX.sym("w", 2)
        vdot = self.maps.vdot(x, w)
        grad = ca.Function("g", [x, w], [ca.jacobian(vdot, x)[3], ca.jacobian(vdot, w)[1]])
        k_alpha, k_acc = grad(np.zeros(7), np.zeros(2))
        return float(k_alpha), float(k_acc)

    def initial_guess(self, x0: np.ndarray, goal: Sequence[float]) -> dict[str, np.ndarray]:
        """A cold-start guess: turn on the spot towards the goal, then drive straight, stop.

        The NLP is non-convex in the heading (turning costs little, so plans with extra turns
        are local minima): starting in the right basin matters more than any solver option.
        The drive is a raised-cosine speed bump; the pitch samples that produce it are the
        least-squares solution of the *linearised* forward dynamics on the sinc grid (ending at
        rest, upright), so the guess is nearly dynamically consistent.

        Parameters
        ----------
        x0 : numpy.ndarray
            Start state (7,).
        goal : sequence of float
            Absolute goal ``(xg, yg)`` [m].

        Returns
        -------
        dict of str to numpy.ndarray
            Node samples of ``thetaddot, alphaddot, v, theta, alpha``.
        """
        t = self.grid.times - self.grid.t0
        theta, thetaddot, v_wanted = self._manoeuvre(
            t, 0.0, float(x0[2]), (float(x0[0]), float(x0[1])), goal
        )
        return self._with_pitch(x0, theta, thetaddot, v_wanted)

    def continuation_guess(
        self, plan: IWPPlan, x0: np.ndarray, t_start: float, goal: Sequence[float]
    ) -> dict[str, np.ndarray]:
        """Guess for a plan that replaces ``plan`` at ``t_start``: ``plan`` shifted in time,
        then, if enough horizon is left after its end, the turn-then-drive manoeuvre from its
        end (at rest) to the new goal.

        Shifting alone is an excellent guess when the shift is a fraction of the horizon (the
        real-time mode); after a long shift it would leave the vehicle at rest facing the *old*
        goal, a guess from which IPOPT tends to find plans with extra turns.

        Parameters
        ----------
        plan : IWPPlan
            The running plan.
        x0 : numpy.ndarray
            Estimated start state (7,) of the new plan.
        t_start : float
            Absolute start time of the new plan [s].
        goal : sequence of float
            Absolute goal [m].

        Returns
        -------
        dict of str to numpy.ndarray
            Node samples of ``thetaddot, alphaddot, v, theta, alpha``.
        """
        t = self.grid.times - self.grid.t0
        d = plan.dense(t_start + t)
        t_end = plan.t_end - t_start  # old plan's end on the new grid
        end = plan.state_at(plan.t_end)
        if self.grid.horizon - t_end < self.grid.horizon / 4:
            return {name: d[name] for name in ("thetaddot", "alphaddot", "v", "theta", "alpha")}
        theta, thetaddot, v_tail = self._manoeuvre(
            t, max(t_end, 0.0), float(end[2]), (float(end[0]), float(end[1])), goal
        )
        before = t <= t_end
        theta = np.where(before, d["theta"], theta)
        thetaddot = np.where(before, d["thetaddot"], thetaddot)
        v_wanted = np.where(before, d["v"], v_tail)
        return self._with_pitch(x0, theta, thetaddot, v_wanted)

    def _manoeuvre(
        self,
        t: np.ndarray,
        t0: float,
        heading: float,
        position: tuple[float, float],
        goal: Sequence[float],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Turn on the spot (first third of the time left) then drive with a raised-cosine
        speed to ``goal``, starting at rest at ``t0``: ``(theta, thetaddot, v)`` at ``t``."""
        left = self.grid.horizon - t0
        dx, dy = goal[0] - position[0], goal[1] - position[1]
        distance = math.hypot(dx, dy)
        turn = math.remainder(math.atan2(dy, dx) - heading, 2 * math.pi) if distance > 1e-9 else 0
        t1 = left / 3 if abs(turn) > 1e-6 else 0.0
        tau = t - t0
        s1 = np.clip(tau / t1, 0.0, 1.0) if t1 > 0 else np.ones_like(t)
        theta = heading + turn * (1 - np.cos(np.pi * s1)) / 2
        turning = (tau >= 0) & (tau < t1)
        thetaddot = np.where(
            turning, turn / 2 * (np.pi / max(t1, 1e-9)) ** 2 * np.cos(np.pi * s1), 0.0
        )
        td = max(left - t1 - 2 * self.grid.T, self.grid.T)  # at rest for the last nodes
        s2 = np.clip((tau - t1) / td, 0.0, 1.0)
        driving = (tau >= t1) & (tau <= t1 + td)
        v = np.where(driving, 2 * distance / td * (1 - np.cos(2 * np.pi * s2)) / 2, 0.0)
        return theta, thetaddot, v

    def _with_pitch(
        self, x0: np.ndarray, theta: np.ndarray, thetaddot: np.ndarray, v_wanted: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Complete a heading/speed guess with the pitch that produces the speed."""
        grid = self.grid
        t = grid.times - grid.t0
        alphaddot = self._pitch_for_speed(x0, v_wanted)
        W1, W2 = grid.weights(1), grid.weights(2)
        alpha = x0[3] + x0[4] * t + W2 @ alphaddot
        k_alpha, k_acc = self._linear_vdot
        v = x0[5] + W1 @ (k_alpha * alpha + k_acc * alphaddot)
        return {"thetaddot": thetaddot, "alphaddot": alphaddot, "v": v, "theta": theta,
                "alpha": alpha}

    def _pitch_for_speed(self, x0: np.ndarray, v_wanted: np.ndarray) -> np.ndarray:
        """``alphaddot`` samples whose linearised forward speed follows ``v_wanted`` and that
        end at rest upright (least squares with a small effort term)."""
        grid = self.grid
        t, tf = grid.times - grid.t0, grid.horizon
        W1, W2 = grid.weights(1), grid.weights(2)
        k_alpha, k_acc = self._linear_vdot
        # v = v0 + W1 (k_alpha (alpha0 + alphadot0 t + W2 a) + k_acc a)
        A_v = W1 @ (k_alpha * W2 + k_acc * np.eye(grid.N + 1))
        b_v = v_wanted - x0[5] - W1 @ (k_alpha * (x0[3] + x0[4] * t))
        # at the end: alpha_N = 0 and alphadot_N = 0 (weighted heavily), a_N = 0
        A_end = np.vstack([W2[-1], W1[-1], np.eye(grid.N + 1)[-1]])
        b_end = -np.array([x0[3] + x0[4] * tf, x0[4], 0.0])
        A = np.vstack([A_v[1:], 100.0 * A_end, 1e-2 * np.eye(grid.N + 1)])
        b = np.concatenate([b_v[1:], 100.0 * b_end, np.zeros(grid.N + 1)])
        return np.linalg.lstsq(A, b, rcond=None)[0]

    def parameter_vector(
        self, x0: np.ndarray, goal: Sequence[float], alpha_max: float | None = None
    ) -> np.ndarray:
        """NLP parameter vector for start state ``x0`` (7,) and absolute goal (2,) [m]
        (``alpha_max``: the solve's pitch bound, for :meth:`check_start`)."""
        x = self.check_start(x0, alpha_max)
        goal = np.asarray(goal, dtype=float).reshape(-1)
        if goal.size != 2 or not np.all(np.isfinite(goal)):
            raise ProblemDefinitionError(f"goal must be two finite numbers [m], got {goal}.")
        return self.transcription.parameter_vector(
            x0=[x[5]],  # slow state v
            y0=[x[2], x[6], x[3], x[4]],  # theta, thetadot, alpha, alphadot
            q0=[x[0], x[1]],
            p=goal,
        )

    def plan(
        self,
        x0: Sequence[float] | np.ndarray | None = None,
        goal: Sequence[float] | None = None,
        *,
        t_start: float = 0.0,
        warm: IWPPlan | SolveResult | None = None,
        guess: Mapping[str, np.ndarray] | np.ndarray | None = None,
        first_inputs: Sequence[float] | None = None,
        alpha_max: float | None = None,
    ) -> IWPPlan:
        """Plan from ``x0`` to ``goal``.

        Parameters
        ----------
        x0 : array_like, optional
            Start state (7,) in :data:`IWP_STATE` order; default at rest at the origin.
        goal : sequence of float, optional
            Absolute goal ``(xg, yg)`` [m]; default ``parameters.goal`` relative to ``x0``.
        t_start : float, optional
            Absolute time of the first node [s] (bookkeeping for dense output).
        warm : IWPPlan or SolveResult, optional
            Warm start from a previous solution (primal and dual).
        guess : mapping or array, optional
            Primal initial guess (e.g. a time-shifted previous plan); overrides ``warm.z``.
        first_inputs : sequence of float, optional
            Fix ``[thetaddot_0, alphaddot_0]`` (continuity with the plan being replaced).
        alpha_max : float, optional
            The pitch bound of this solve [rad], in ``(0, pi/2)`` like
            ``IWPPlanParameters.alpha_max`` (its default): a per-solve bound, so the NLP is not
            rebuilt and ``warm`` may come from a plan under another bound. Backed off by the
            parameters' ``margin`` where it is enforced, as the default is.

        Returns
        -------
        IWPPlan
            Check ``plan.success`` / ``plan.result.status``: a failed solve is reported, not
            raised.

        Raises
        ------
        InfeasibleProblemError
            ``alpha_max`` outside ``(0, pi/2)``, or the start pitch beyond it.
        """
        bounds: dict[str, tuple[object, object]] = {}
        if alpha_max is not None:
            # the field's own check (and error) for the bound
            pp = dataclasses.replace(self.parameters, alpha_max=float(alpha_max))
            keep = (1.0 - pp.margin) * pp.alpha_max
            bounds["alpha"] = (-keep, keep)
        x = np.zeros(7) if x0 is None else self.check_start(x0, alpha_max)
        if goal is None:
            goal = (x[0] + self.parameters.goal[0], x[1] + self.parameters.goal[1])
        P = self.parameter_vector(x, goal, alpha_max)
        if first_inputs is not None:
            w0 = np.asarray(first_inputs, dtype=float).reshape(2)
            for name, value in zip(("thetaddot", "alphaddot"), w0, strict=True):
                lo, hi = self.transcription.problem.bounds.get(name, (-np.inf, np.inf))
                lo = np.broadcast_to(np.asarray(lo, dtype=float), (self.grid.N + 1,)).copy()
                hi = np.broadcast_to(np.asarray(hi, dtype=float), (self.grid.N + 1,)).copy()
                lo[0] = hi[0] = value
                bounds[name] = (lo, hi)
        warm_result = warm.result if isinstance(warm, IWPPlan) else warm
        if guess is None and warm_result is None:
            guess = self.initial_guess(x, goal)
        result = self.transcription.solve(
            P,
            guess=guess,
            warm=warm_result,
            bounds=bounds or None,
            free_start=first_inputs is not None,
        )
        return self._plan_from(result, x, (float(goal[0]), float(goal[1])), t_start)

    def _plan_from(
        self, result: SolveResult, x0: np.ndarray, goal: tuple[float, float], t_start: float
    ) -> IWPPlan:
        s = result.samples
        K = self.grid.N + 1
        X = np.vstack([s[name] if name in s else np.zeros(K) for name in IWP_STATE])
        W = np.vstack([s["thetaddot"], s["alphaddot"]])
        tau = np.array(self.maps.torque.map(K)(X, W))
        vdot = np.array(self.maps.vdot.map(K)(X, W)).ravel()
        nodes = {name: X[i].copy() for i, name in enumerate(IWP_STATE)}
        nodes.update(
            thetaddot=W[0].copy(), alphaddot=W[1].copy(), vdot=vdot, tau_r=tau[0], tau_l=tau[1]
        )
        return IWPPlan(
            result=result,
            grid=self.grid,
            t_start=t_start,
            start=x0.copy(),
            goal=goal,
            nodes=nodes,
            maps=self.maps,
            start_tails=dict(result.start_tails),
        )


# -- kinematic unicycle ---------------------------------------------------------------------


class UnicyclePlanner:
    """Minimum-effort kinematic unicycle plan from rest to rest at a goal pose.

    The slow states are the pose ``(xc, yc, theta)`` with the kinematics taken from the
    compiled unicycle's first three rows (``qdot = S(q) nu``), the pseudo-inputs are the
    reduced speeds ``nu = (v, thetadot)`` (order 0: sampled directly). The terminal pose is an
    equality. Exercises the generic transcription with every state dynamic-consistency
    constrained.

    Parameters
    ----------
    parameters : UnicyclePlanParameters, optional
        Grid and bounds.
    compiled : codegen.CompiledModel, optional
        Default ``switchpot.codegen.compile(models.get("unicycle"))``.
    """

    def __init__(
        self,
        parameters: UnicyclePlanParameters | None = None,
        compiled: codegen.CompiledModel | None = None,
    ) -> None:
        self.parameters = parameters or UnicyclePlanParameters()
        self.compiled = compiled or codegen.compile(models.get("unicycle"))
        names = tuple(self.compiled.state_names)
        if names[:3] != ("xc", "yc", "theta") or names[3:] != ("v", "thetadot"):
            raise ProblemDefinitionError(f"unexpected unicycle state {names}.")
        x = ca.SX.sym("x", 5)
        u = ca.SX.sym("u", self.compiled.nu)
        kin = self.compiled.dynamics(x, u)[:3]
        if ca.depends_on(kin, u):
            raise ProblemDefinitionError("the unicycle kinematics depend on the torques.")
        self.kinematics = ca.Function("unicycle_kinematics", [x], [kin])
        self.grid = SincGrid(self.parameters.N, self.parameters.T)
        self.transcription = Transcription(self.problem())

    def problem(self) -> OptimalControlProblem:
        """The unicycle :class:`OptimalControlProblem`."""
        pp, N = self.parameters, self.parameters.N
        ends = np.r_[0.0, np.ones(N - 1), 0.0]  # start and end at rest

        def ode(v: NodeVariables) -> ca.SX:
            return self.kinematics(ca.vertcat(v.x, v.u))

        return OptimalControlProblem(
            grid=self.grid,
            inputs=("v", "thetadot"),
            input_orders=(0, 0),
            states=("xc", "yc", "theta"),
            ode=ode,
            parameters=("xg", "yg", "thetag"),
            running_cost=lambda v: v["v"] ** 2 + pp.turn_weight * v["thetadot"] ** 2,
            terminal_constraints=(
                Constraint(
                    "goal_pose",
                    lambda v: ca.vertcat(
                        v["xc"] - v["xg"], v["yc"] - v["yg"], v["theta"] - v["thetag"]
                    ),
                    0.0,
                    0.0,
                ),
            ),
            bounds={
                "v": (-pp.v_max * ends, pp.v_max * ends),
                "thetadot": (-pp.omega_max * ends, pp.omega_max * ends),
            },
        )

    def plan(
        self, start: Sequence[float] = (0.0, 0.0, 0.0), goal: Sequence[float] = (1.0, 1.0, 0.0)
    ) -> SolveResult:
        """Plan from pose ``start`` to pose ``goal``, at rest at both ends.

        Parameters
        ----------
        start, goal : sequence of float
            Poses ``(x [m], y [m], theta [rad])``.

        Returns
        -------
        SolveResult
            Node samples of ``xc, yc, theta, v, thetadot``; check ``success``.
        """
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if start.shape != (3,) or goal.shape != (3,):
            raise ProblemDefinitionError("start and goal are poses (x, y, theta).")
        P = self.transcription.parameter_vector(x0=start, p=goal)
        # a straight-line guess keeps IPOPT away from the singular all-zero point
        s = np.linspace(0.0, 1.0, self.grid.N + 1)
        guess = {
            "xc": start[0] + s * (goal[0] - start[0]),
            "yc": start[1] + s * (goal[1] - start[1]),
            "theta": start[2] + s * (goal[2] - start[2]),
        }
        return self.transcription.solve(P, guess=guess)
