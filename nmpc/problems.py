"""Planning problems on the generic sinc transcription: the wheeled pendulum of Sec. 6.3.1 and a
kinematic unicycle.

Wheeled pendulum (IWP). The fast subsystem ``(theta, alpha)`` is feedback-linearised (Sec. 4.4):
its accelerations ``w = [thetaddot, alphaddot]`` are pseudo-inputs, and the planner decides their
samples together with samples of the forward speed ``v`` (6.11). ``theta, thetadot, alpha,
alphadot`` are exact double/single sinc integrals of the pseudo-inputs; ``v`` must satisfy its
own dynamics (4.47) at every node (integral form, see :mod:`switchpot.nmpc.transcription`); ``xo,
yo``
are quadratures of ``v cos(theta), v sin(theta)`` (6.12)-(6.13).

The inverse feedback ``w -> tau`` and ``vdot(x, w)`` are derived in CasADi from the compiled
model: ``[alphaddot, thetaddot]`` is affine in ``tau`` (``= f_w(x) + G_w(x) tau``), so
``tau = G_w^{-1} (w - f_w)`` and ``vdot = f_v + G_v tau`` (:class:`WheeledPendulumMaps`).

Cost (6.15) and why it is changed. As printed, ``J = int |v| + |p(t_f) - p_g|`` is degenerate:
by the triangle inequality standing still costs exactly as much as driving straight to the goal
(SPEC section 7). Default (``terminal="equality"``): the end point is a terminal *equality*
``p(t_f) = p_g`` and the cost is the path length alone, so the end point is exact; a goal that
cannot be reached in ``Tp`` makes IPOPT report an infeasible NLP (the receding-horizon loop then
keeps its running plan, which ends at rest). ``terminal="weighted"`` keeps the norm, weighted 10x
(one metre of miss costs as much as ten of driving) and smoothed as ``sqrt(e^2 + eps^2) - eps``
(``eps = 1 mm``: IPOPT needs a twice-differentiable objective and the kink sits exactly at the
optimum; the optimum then lies within ``eps / 10`` of a reachable goal): it gives the closest
feasible plan to an unreachable goal, but converges far more slowly (measured: 60-200 IPOPT
iterations against 15-25), hence the fallback role in :func:`switchpot.nmpc.jobs.nmpc_iwp`.

``|v|`` is exact and smooth: ``v`` is a split state ``v = v+ - v-`` with ``v+, v- >= 0`` and
cost ``v+ + v-`` (the quadrature weights are positive, so at the optimum one part is zero). The
path length is blind to re-timing the same path, so the Hessian is singular along those
directions; ``effort_weight * (thetaddot^2 + alphaddot^2)`` (0.1, changing the Fig. 6.3 cost by
0.3 %) picks the smoothest of the equally short plans. Turning is free too, which creates local
optima that spin on the spot: a yaw-rate bound (0.5 rad/s, inactive in Fig. 6.3) and a
turn-then-drive initial guess keep IPOPT away from them. With the torque bound ``|tau| <= 0.7 N
m`` (``tau_m`` of Fig. 6.5) the pitch stays near 0.02 rad, as in Fig. 6.3.

Bounds between the nodes. The bounds hold at the nodes; between them the band-limited plan
overshoots them (Fig. 6.5: ``|tau|`` peaks 2.9 % above ``tau_m``; up to 6.7 % for other goals,
13 % in receding-horizon plans; an active pitch bound 4.8 %). ``check_points = c`` imposes them
at ``c`` more points per interval, and the automatic ``bound_margin`` backs them off by
``0.07 / (c + 1)^2`` there. Measured on a fine grid with refined maxima, the whole plan then
stays within the bounds for 16 goals and the benchmark's warm re-plans; receding-horizon plans
(moving start, first inputs fixed) have sharper peaks and can still exceed ``tau_m`` by about
1.5 % (against 13 %). The default is ``c = 0`` (the dissertation's transcription): with
``c = 1`` a cold solve costs about 1.3x and a warm re-plan 1.8x (33 ms against 19 ms,
``benchmarks/results/bench_nmpc.txt``), which misses the 30 ms warm re-plan target. A back-off
without check points is no substitute: the optimum just moves its peaks between the nodes.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from switchpot import codegen, models
from switchpot.models.errors import shown
from switchpot.nmpc.errors import InfeasibleProblemError, ProblemDefinitionError
from switchpot.nmpc.sinc import SincGrid
from switchpot.nmpc.transcription import (
    FORMULATIONS,
    Constraint,
    NodeVariables,
    OptimalControlProblem,
    SolveResult,
    Transcription,
    check_check_points,
)

#: IWP state order (the compiled model's), ``x = [xo, yo, theta, alpha, alphadot, v, thetadot]``.
IWP_STATE = ("xo", "yo", "theta", "alpha", "alphadot", "v", "thetadot")


@dataclasses.dataclass(frozen=True)
class IWPPlanParameters:
    """Planning parameters of Sec. 6.3 (Table 6.1) and the cost choices of this toolkit.

    Attributes
    ----------
    N : int
        Number of sinc intervals (``N + 1`` nodes).
    T : float
        Sample spacing [s]; horizon ``Tp = N T``.
    goal : tuple of float
        ``(xg, yg)`` [m], relative to the start position (the start is the origin in Sec. 6.3).
    alpha_max : float
        Pitch bound ``alpha_m`` [rad] (Table 6.1: ``pi/9`` or ``pi/4``).
    tau_max : float or None
        Torque bound ``|tau| = sqrt(tau_r^2 + tau_l^2) <= tau_max`` [N m] enforced at the
        nodes and check points (default ``tau_m = 0.7 N m``, the normalisation of Fig. 6.5);
        None disables it.
    tau_norm : float
        ``tau_m`` used to normalise ``|tau|`` in Fig. 6.5 [N m] (0.7 N m).
    thetadot_max : float or None
        Yaw-rate bound ``|thetadot| <= thetadot_max`` [rad/s] at the nodes. Not in Table 6.1:
        the path-length cost does not see the heading, so without it IPOPT can end in local
        optima that spin the vehicle on the spot (seen in receding-horizon runs); 0.5 rad/s is
        twice the yaw rate of the Fig. 6.3 plan. None disables it.
    kp, kv : float
        Lower-level tracking gains of Remark 6.1 [1/s^2], [1/s] (Table 6.1).
    terminal_weight : float
        Weight of the terminal distance in the cost [-] (see the module docstring).
    terminal_smoothing : float
        ``eps`` of the smoothed terminal norm [m].
    effort_weight : float
        Weight of ``thetaddot^2 + alphaddot^2`` [m s^3 / rad^2] (regularisation; 0.1).
    yaw_rate_weight : float
        Weight of ``thetadot^2`` [m s / rad^2] (default 0, as in (6.15)); a positive value
        discourages turning, but also bends the Fig. 6.3 path (it then turns while driving).
    rest_inputs_at_end : bool
        Also require ``thetaddot = alphaddot = 0`` at the last node (not only zero speeds and
        pitch), so the plan arrives at rest with zero torque and its sinc tail is small.
    terminal : {"equality", "weighted"}
        End point as an equality (default) or as the weighted, smoothed terminal norm (see the
        module docstring).
    formulation : {"condensed", "lifted"}
        NLP formulation of :class:`~switchpot.nmpc.transcription.Transcription`.
    max_iter : int
        IPOPT iteration cap.
    check_points : int
        Extra points per node interval where the torque, pitch and yaw-rate bounds are also
        imposed, on the band-limited plan (sinc interpolation / exact sinc integrals of the
        decisions, see :mod:`switchpot.nmpc.transcription`); 0 = at the nodes only, as in Sec. 6.3.
        ``check_points = 1`` keeps ``|tau| <= tau_max`` on the whole of single plans (module
        docstring) at about 1.3x the cold and 1.8x the warm solve time.
    bound_margin : float or None
        Relative back-off of the torque, pitch and yaw-rate bounds where they are enforced:
        ``|tau| <= (1 - m) tau_max`` (likewise ``alpha_max``, ``thetadot_max``) at the nodes
        and check points, so that between them the plan stays within the full bounds. None
        (default) = :func:`auto_bound_margin` of ``check_points``: 0 without check points.
    """

    N: int = 30
    T: float = 0.5
    goal: tuple[float, float] = (0.5, 1.3)
    alpha_max: float = math.pi / 9
    tau_max: float | None = 0.7
    thetadot_max: float | None = 0.5
    tau_norm: float = 0.7
    kp: float = 828.42
    kv: float = 46.052
    terminal_weight: float = 10.0
    terminal_smoothing: float = 1e-3
    effort_weight: float = 0.1
    yaw_rate_weight: float = 0.0
    rest_inputs_at_end: bool = True
    terminal: str = "equality"
    formulation: str = "condensed"
    max_iter: int = 200
    check_points: int = 0
    bound_margin: float | None = None

    def __post_init__(self) -> None:
        SincGrid(self.N, self.T)  # raises GridError with a clear message
        check_check_points(self.check_points)
        if self.bound_margin is not None and not 0.0 <= self.bound_margin < 0.5:
            raise ProblemDefinitionError(
                f"bound_margin = {self.bound_margin} must lie in [0, 0.5) (a relative back-off "
                "of the enforced bounds), or None for the automatic one."
            )
        if not (0.0 < self.alpha_max < math.pi / 2):
            raise InfeasibleProblemError(
                f"alpha_max = {self.alpha_max} rad must lie in (0, pi/2): the pendulum cannot "
                "be planned through or beyond horizontal."
            )
        if self.thetadot_max is not None and not self.thetadot_max > 0.0:
            raise InfeasibleProblemError(
                f"thetadot_max = {self.thetadot_max} rad/s must be positive (or None)."
            )
        if self.tau_max is not None and not self.tau_max > 0.0:
            raise InfeasibleProblemError(
                f"tau_max = {self.tau_max} N m must be positive (or None for no torque bound)."
            )
        if self.terminal not in ("weighted", "equality"):
            raise ProblemDefinitionError(
                f"terminal = {shown(self.terminal)}; use 'weighted' or 'equality'."
            )
        if self.formulation not in FORMULATIONS:
            # caught here, with the other settings, not when the NLP is built
            raise ProblemDefinitionError(
                f"formulation = {shown(self.formulation)}; use one of {', '.join(FORMULATIONS)}."
            )
        for name in ("terminal_weight", "terminal_smoothing", "tau_norm"):
            if not getattr(self, name) > 0.0:
                raise ProblemDefinitionError(f"{name} = {getattr(self, name)} must be > 0.")
        if self.effort_weight < 0.0 or self.yaw_rate_weight < 0.0:
            raise ProblemDefinitionError("effort_weight and yaw_rate_weight must be >= 0.")
        if len(self.goal) != 2 or not all(math.isfinite(g) for g in self.goal):
            raise ProblemDefinitionError(f"goal = {self.goal} must be two finite numbers [m].")

    @property
    def horizon(self) -> float:
        """``Tp = N T`` [s]."""
        return self.N * self.T

    @property
    def margin(self) -> float:
        """The relative back-off in use: ``bound_margin``, or the automatic one [-]."""
        if self.bound_margin is not None:
            return self.bound_margin
        return auto_bound_margin(self.check_points)


#: Worst ``|tau|`` overshoot between the nodes without check points, over the 12 goals of
#: ``benchmarks/bench_nmpc.py`` (6.7 %), rounded up: the constant of :func:`auto_bound_margin`.
OVERSHOOT_BETWEEN_NODES = 0.07


def auto_bound_margin(check_points: int) -> float:
    """Back-off that keeps the bounds between check points: ``0.07 / (c + 1)^2``, 0 for
    ``c = 0``.

    Near a peak the plan overshoots a bound between two enforcement points ``h`` apart by
    about ``curvature * h^2 / 8``, so the overshoot measured between the nodes (``h = T``),
    :data:`OVERSHOOT_BETWEEN_NODES`, shrinks by ``(c + 1)^2`` between check points. This is an
    empirical rule, not a proof (the curvature depends on the plan): it holds on the
    benchmark's goals and warm re-plans, not always on receding-horizon plans (module
    docstring); every plan summary reports the measured peak (``normalised_torque_max_dense``).
    Without check points no back-off is applied: there it does not work (the optimum moves its
    peaks between the nodes: with a 7 % back-off 2 of 12 goals still exceed ``tau_m`` by up to
    4 %).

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
    return 0.0 if c == 0 else OVERSHOOT_BETWEEN_NODES / (c + 1) ** 2


#: Table 6.1 (IWP of Table 4.1 with ``cz = R``, ``T = 0.5 s``, ``N = 30``, goal (0.5, 1.3) m,
#: ``alpha_m = pi/9``, ``kp = 828.42``, ``kv = 46.052``) with this toolkit's cost choices.
IWP_PLAN_TABLE_6_1 = IWPPlanParameters()


class WheeledPendulumMaps:
    """CasADi maps of the IWP derived from its compiled dynamics.

    Parameters
    ----------
    compiled : codegen.CompiledModel
        ``switchpot.codegen.compile(models.get("wheeled_pendulum"))`` (any parameters).

    Attributes
    ----------
    torque : casadi.Function
        ``(x[7], w[2]) -> tau[2]`` [N m], the inverse feedback ``w -> tau`` with ``w = [thetaddot,
        alphaddot]``.
    vdot : casadi.Function
        ``(x[7], w[2]) -> vdot`` [m/s^2], (4.47) evaluated through ``tau``.
    drift_w, gain_w : casadi.Function
        ``x -> f_w[2]``, ``x -> G_w[2x2]`` with ``[thetaddot, alphaddot] = f_w + G_w tau``.
    """

    def __init__(self, compiled: codegen.CompiledModel) -> None:
        names = tuple(compiled.state_names)
        if names != IWP_STATE:
            raise ProblemDefinitionError(
                f"expected the wheeled pendulum's state {IWP_STATE}, got {names}."
            )
        self.compiled = compiled
        x = ca.SX.sym("x", 7)
        u = ca.SX.sym("tau", 2)
        w = ca.SX.sym("w", 2)
        xdot = compiled.dynamics(x, u)
        drift = ca.substitute(xdot, u, ca.DM.zeros(2))
        gain = ca.jacobian(xdot, u)
        if ca.depends_on(gain, u):
            raise ProblemDefinitionError("the IWP dynamics are not affine in the torques.")
        i_th, i_al, i_v = names.index("thetadot"), names.index("alphadot"), names.index("v")
        # rows of xdot that hold thetaddot, alphaddot (derivatives of thetadot, alphadot)
        rows_w = [i_th, i_al]
        f_w, G_w = drift[rows_w], gain[rows_w, :]
        tau = ca.solve(G_w, w - f_w)
        vdot = drift[i_v] + gain[i_v, :] @ tau
        # The plan does not know xo, yo at path nodes: the dynamics must not depend on them
        # (translation invariance), else the planner would silently use wrong values.
        for expr in (tau, vdot):
            if ca.depends_on(expr, x[0]) or ca.depends_on(expr, x[1]):
                raise ProblemDefinitionError("IWP accelerations depend on xo, yo.")
        self.torque = ca.Function("iwp_torque", [x, w], [tau], ["x", "w"], ["tau"])
        self.vdot = ca.Function("iwp_vdot", [x, w], [vdot], ["x", "w"], ["vdot"])
        self.drift_w = ca.Function("iwp_drift_w", [x], [f_w], ["x"], ["f_w"])
        self.gain_w = ca.Function("iwp_gain_w", [x], [G_w], ["x"], ["G_w"])


@functools.cache
def default_wheeled_pendulum() -> codegen.CompiledModel:
    """The compiled IWP of Table 4.1 / 6.1 (``cz = R``), from the disk cache when warm."""
    return codegen.compile(models.get("wheeled_pendulum"))


@dataclasses.dataclass(frozen=True)
class IWPPlan:
    """A solved IWP plan: node samples, the solver report and dense evaluation.

    Attributes
    ----------
    result : SolveResult
        IPOPT's report and the node samples.
    grid : SincGrid
        The plan's grid; ``t_start`` shifts it to absolute time.
    t_start : float
        Absolute time of node 0 [s].
    start : numpy.ndarray
        Start state ``x0`` (7,) in :data:`IWP_STATE` order.
    goal : tuple of float
        Absolute goal ``(xg, yg)`` [m].
    nodes : dict of str to numpy.ndarray
        Node samples of every IWP signal (the 7 states, ``thetaddot``, ``alphaddot``, ``vdot``,
        ``tau_r``, ``tau_l``), each ``(N + 1,)``.
    """

    result: SolveResult
    grid: SincGrid
    t_start: float
    start: np.ndarray
    goal: tuple[float, float]
    nodes: dict[str, np.ndarray]
    maps: WheeledPendulumMaps | None = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        """Whether IPOPT reported a usable solution
        (:data:`switchpot.nmpc.transcription.SUCCESS_STATUSES`)."""
        return self.result.success

    @property
    def t_end(self) -> float:
        """Absolute time of the last node [s]."""
        return self.t_start + self.grid.horizon

    def dense(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """The planned trajectory at absolute ``times`` (band-limited between the nodes).

        Chain states are the exact sinc integrals of the pseudo-inputs; ``v`` integrates the
        interpolated ``vdot`` samples; ``xo, yo`` integrate the interpolated ``v cos(theta),
        v sin(theta)`` samples. Outside ``[t_start, t_end]`` the plan holds its end (at rest)
        or start values, which is what the lower-level controller is given.

        Parameters
        ----------
        times : array_like
            ``(m,)`` absolute times [s].

        Returns
        -------
        dict of str to numpy.ndarray
            The 7 states and ``thetaddot``, ``alphaddot`` [rad/s^2], each ``(m,)``.
        """
        t = np.atleast_1d(np.asarray(times, dtype=float)) - self.t_start
        tau = np.clip(t, 0.0, self.grid.horizon)
        g = SincGrid(self.grid.N, self.grid.T)
        S, I1, I2 = g.interpolation(tau), g.integration(tau, 1), g.integration(tau, 2)
        n, x0 = self.nodes, self.start
        out = {
            "theta": x0[2] + x0[6] * tau + I2 @ n["thetaddot"],
            "thetadot": x0[6] + I1 @ n["thetaddot"],
            "thetaddot": S @ n["thetaddot"],
            "alpha": x0[3] + x0[4] * tau + I2 @ n["alphaddot"],
            "alphadot": x0[4] + I1 @ n["alphaddot"],
            "alphaddot": S @ n["alphaddot"],
            "v": x0[5] + I1 @ n["vdot"],
            "xo": x0[0] + I1 @ (n["v"] * np.cos(n["theta"])),
            "yo": x0[1] + I1 @ (n["v"] * np.sin(n["theta"])),
        }
        # outside the horizon: accelerations zero (held at rest / not started); the positions
        # were already frozen by clipping the time
        outside = (t < 0.0) | (t > self.grid.horizon)
        for name in ("thetaddot", "alphaddot"):
            out[name] = np.where(outside, 0.0, out[name])
        return out

    def dense_torque(self, times: np.ndarray) -> np.ndarray:
        """Planned motor torques ``(m, 2)`` [N m] at absolute ``times``, through the inverse
        feedback of the planner's model (between the nodes they may exceed the bound, which is
        enforced at the nodes and check points only: the "short wiggle" of Fig. 6.5)."""
        if self.maps is None:
            raise ProblemDefinitionError("this plan carries no model maps to compute torques.")
        d = self.dense(times)
        X = np.vstack([d[name] for name in IWP_STATE])
        W = np.vstack([d["thetaddot"], d["alphaddot"]])
        return np.array(self.maps.torque.map(X.shape[1])(X, W)).T

    def peak(
        self, signal: str = "torque_norm", points_per_interval: int = 40, refine: int = 8
    ) -> tuple[float, float]:
        """Largest ``|signal|`` on the whole plan and when it occurs.

        Evaluated on a uniform grid of ``points_per_interval`` points per node interval, then
        refined by a bounded scalar search around the ``refine`` largest grid maxima, so the
        result does not depend on the grid hitting the peak (or on it containing the nodes
        and check points, where the bounds are enforced).

        Parameters
        ----------
        signal : str, optional
            ``"torque_norm"`` (``sqrt(tau_r^2 + tau_l^2)`` [N m]) or a key of :meth:`dense`
            (e.g. ``"alpha"`` [rad]).
        points_per_interval : int, optional
            Grid density, ``>= 2``.
        refine : int, optional
            Number of grid maxima refined (0: grid only).

        Returns
        -------
        tuple of float
            ``(max |signal|, absolute time [s])``.

        Raises
        ------
        ProblemDefinitionError
            Unknown signal or bad grid density.
        """
        from scipy.optimize import minimize_scalar  # only here: scipy is slow to import

        if not (isinstance(points_per_interval, int) and points_per_interval >= 2):
            raise ProblemDefinitionError(
                f"points_per_interval = {shown(points_per_interval)} must be an integer >= 2."
            )

        def value(times: np.ndarray) -> np.ndarray:
            if signal == "torque_norm":
                return np.hypot(*self.dense_torque(times).T)
            d = self.dense(times)
            if signal not in d:
                raise ProblemDefinitionError(
                    f"unknown signal {shown(signal)}; use 'torque_norm' or one of {sorted(d)}."
                )
            return np.abs(d[signal])

        n = self.grid.N * points_per_interval + 1
        t = self.t_start + np.linspace(0.0, self.grid.horizon, n)
        y = value(t)
        best = int(np.argmax(y))
        peak_value, peak_time = float(y[best]), float(t[best])
        inner = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] >= y[2:])) + 1
        h = t[1] - t[0]
        for i in inner[np.argsort(y[inner])[::-1][:refine]]:
            r = minimize_scalar(
                lambda s: -value(np.array([s]))[0],
                bounds=(t[i] - h, t[i] + h),
                method="bounded",
                options={"xatol": 1e-9 * max(1.0, self.grid.horizon)},
            )
            if -r.fun > peak_value:
                peak_value, peak_time = float(-r.fun), float(r.x)
        return peak_value, peak_time

    def state_at(self, t: float) -> np.ndarray:
        """Planned state (7,) at absolute time ``t`` in :data:`IWP_STATE` order."""
        d = self.dense(np.array([t]))
        return np.array([d[name][0] for name in IWP_STATE])

    def inputs_at(self, t: float) -> np.ndarray:
        """Planned pseudo-inputs ``[thetaddot, alphaddot]`` at absolute time ``t`` [rad/s^2]."""
        d = self.dense(np.array([t]))
        return np.array([d["thetaddot"][0], d["alphaddot"][0]])

    def summary(self) -> dict[str, object]:
        """JSON-able summary: solver report, end point, final heading, pitch and torque."""
        n = self.nodes
        tau = np.hypot(n["tau_r"], n["tau_l"])
        return {
            **self.result.summary(),
            "t_start": self.t_start,
            "horizon_s": self.grid.horizon,
            "goal": list(self.goal),
            "end_point": [float(n["xo"][-1]), float(n["yo"][-1])],
            "final_theta": float(n["theta"][-1]),
            "max_abs_alpha": float(np.abs(n["alpha"]).max()),
            "max_abs_v": float(np.abs(n["v"]).max()),
            "max_torque_Nm": float(np.abs(np.r_[n["tau_r"], n["tau_l"]]).max()),
            "max_torque_norm_Nm": float(tau.max()),
        }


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
            self.problem(), options, formulation=parameters.formulation
        )

    # -- the problem ------------------------------------------------------------------------
    def _state(self, v: NodeVariables) -> ca.SX:
        """Full 7-state vector at a node (``xo, yo`` are irrelevant to the dynamics: zero)."""
        return ca.vertcat(0, 0, v["theta"], v["alpha"], v["alphadot"], v["v"], v["thetadot"])

    def _w(self, v: NodeVariables) -> ca.SX:
        return ca.vertcat(v["thetaddot"], v["alphaddot"])

    def problem(self) -> OptimalControlProblem:
        """The :class:`OptimalControlProblem` of Sec. 6.3.1 (see the module docstring)."""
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
        )

    # -- solving ----------------------------------------------------------------------------
    def check_start(self, x0: np.ndarray) -> np.ndarray:
        """Validate a start state (7,); raises on states that violate the bounds by construction.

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
        if abs(x[3]) > self.parameters.alpha_max:
            raise InfeasibleProblemError(
                f"start pitch |alpha| = {abs(x[3]):.4f} rad exceeds alpha_max = "
                f"{self.parameters.alpha_max:.4f} rad: no plan can satisfy the pitch bound."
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

    def parameter_vector(self, x0: np.ndarray, goal: Sequence[float]) -> np.ndarray:
        """NLP parameter vector for start state ``x0`` (7,) and absolute goal (2,) [m]."""
        x = self.check_start(x0)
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

        Returns
        -------
        IWPPlan
            Check ``plan.success`` / ``plan.result.status``: a failed solve is reported, not
            raised.
        """
        x = np.zeros(7) if x0 is None else self.check_start(np.asarray(x0, dtype=float))
        if goal is None:
            goal = (x[0] + self.parameters.goal[0], x[1] + self.parameters.goal[1])
        P = self.parameter_vector(x, goal)
        bounds = None
        if first_inputs is not None:
            w0 = np.asarray(first_inputs, dtype=float).reshape(2)
            bounds = {}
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
            P, guess=guess, warm=warm_result, bounds=bounds, free_start=first_inputs is not None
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
        )


# -- kinematic unicycle ---------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class UnicyclePlanParameters:
    """A kinematic unicycle plan: pseudo-inputs ``v, thetadot`` sampled directly.

    Attributes
    ----------
    N : int
        Number of sinc intervals.
    T : float
        Sample spacing [s].
    v_max : float
        ``|v| <= v_max`` [m/s].
    omega_max : float
        ``|thetadot| <= omega_max`` [rad/s].
    turn_weight : float
        Weight of ``thetadot^2`` against ``v^2`` in the running cost [m^2/rad^2].
    """

    N: int = 30
    T: float = 0.4
    v_max: float = 0.5
    omega_max: float = 1.0
    turn_weight: float = 0.1

    def __post_init__(self) -> None:
        SincGrid(self.N, self.T)
        if not (self.v_max > 0 and self.omega_max > 0):
            raise InfeasibleProblemError("v_max and omega_max must be positive.")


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
