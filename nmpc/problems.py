"""The planning problems as data: the wheeled pendulum of Sec. 6.3.1 and a kinematic unicycle.

What a plan is asked to do, before any NLP: the IWP's state order, its plan parameters (Table
6.1: grid, bounds, cost choices, :class:`IWPPlanParameters`), the back-off of its bounds
(:func:`auto_bound_margin`) and the maps derived from its compiled dynamics
(:class:`WheeledPendulumMaps`); the unicycle's plan parameters. The planners that pose these
problems (each as an :class:`~switchpot.nmpc.ocp.OptimalControlProblem`) and solve them are in
:mod:`switchpot.nmpc.planners`, a solved IWP plan in :mod:`switchpot.nmpc.plan`: parameters
are read and checked here (by scenario files, jobs) without building a transcription.

Wheeled pendulum (IWP). The fast subsystem ``(theta, alpha)`` is feedback-linearised (Sec. 4.4):
its accelerations ``w = [thetaddot, alphaddot]`` are pseudo-inputs, and the planner decides their
samples together with samples of the forward speed ``v`` (6.11). ``theta, thetadot, alpha,
alphadot`` are exact double/single sinc integrals of the pseudo-inputs; ``v`` must satisfy its
own dynamics (4.47) at every node (integral form, see :mod:`switchpot.nmpc.ocp`); ``xo, yo``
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

import casadi as ca

from switchpot import codegen, models
from switchpot.errors import InfeasibleProblemError, ProblemDefinitionError
from switchpot.fields import check_fields, field
from switchpot.nmpc.collocation import FORMULATIONS
from switchpot.nmpc.ocp import check_check_points
from switchpot.nmpc.sinc import SincGrid

#: IWP state order (the compiled model's), ``x = [xo, yo, theta, alpha, alphadot, v, thetadot]``.
IWP_STATE = ("xo", "yo", "theta", "alpha", "alphadot", "v", "thetadot")


@dataclasses.dataclass(frozen=True)
class IWPPlanParameters:
    """Planning parameters of Sec. 6.3 (Table 6.1) and the cost choices of this toolkit. Each
    field's unit, bound and meaning are declared with it."""

    N: int = field(
        30,
        integer=True,
        doc="Number of sinc intervals (``N + 1`` nodes), ``>= 2`` (the grid's own check, "
        ":class:`~switchpot.nmpc.sinc.SincGrid`).",
    )
    T: float = field(
        0.5,
        unit="s",
        doc="Sample spacing, ``> 0`` (the grid's own check); horizon ``Tp = N T``.",
    )
    goal: tuple[float, float] = field(
        (0.5, 1.3),
        checked=False,
        unit="m",
        doc="``(xg, yg)``, two finite numbers, relative to the start position (the start is the "
        "origin in Sec. 6.3).",
    )
    alpha_max: float = field(
        math.pi / 9,
        gt=0,
        lt=math.pi / 2,
        unit="rad",
        error=InfeasibleProblemError,
        doc="Pitch bound ``alpha_m`` (Table 6.1: ``pi/9`` or ``pi/4``).",
        why="the pendulum cannot be planned through or beyond horizontal",
    )
    tau_max: float | None = field(
        0.7,
        gt=0,
        finite=False,
        optional=True,
        unit="N m",
        error=InfeasibleProblemError,
        doc="Torque bound ``|tau| = sqrt(tau_r^2 + tau_l^2) <= tau_max`` enforced at the nodes "
        "and check points (default ``tau_m = 0.7 N m``, the normalisation of Fig. 6.5); None "
        "disables it.",
    )
    thetadot_max: float | None = field(
        0.5,
        gt=0,
        finite=False,
        optional=True,
        unit="rad/s",
        error=InfeasibleProblemError,
        doc="Yaw-rate bound ``|thetadot| <= thetadot_max`` at the nodes. Not in Table 6.1: the "
        "path-length cost does not see the heading, so without it IPOPT can end in local "
        "optima that spin the vehicle on the spot (seen in receding-horizon runs); 0.5 rad/s is "
        "twice the yaw rate of the Fig. 6.3 plan. None disables it.",
    )
    tau_norm: float = field(
        0.7,
        gt=0,
        finite=False,
        unit="N m",
        doc="``tau_m`` used to normalise ``|tau|`` in Fig. 6.5 (0.7 N m).",
    )
    kp: float = field(
        828.42, unit="1/s^2", doc="Lower-level tracking gain of Remark 6.1 (Table 6.1)."
    )
    kv: float = field(
        46.052, unit="1/s", doc="Lower-level tracking damping of Remark 6.1 (Table 6.1)."
    )
    terminal_weight: float = field(
        10.0,
        gt=0,
        finite=False,
        doc="Weight of the terminal distance in the cost [-] (see the module docstring).",
    )
    terminal_smoothing: float = field(
        1e-3, gt=0, finite=False, unit="m", doc="``eps`` of the smoothed terminal norm."
    )
    effort_weight: float = field(
        0.1,
        ge=0,
        finite=False,
        unit="m s^3 / rad^2",
        doc="Weight of ``thetaddot^2 + alphaddot^2`` (regularisation; 0.1).",
    )
    yaw_rate_weight: float = field(
        0.0,
        ge=0,
        finite=False,
        unit="m s / rad^2",
        doc="Weight of ``thetadot^2`` (default 0, as in (6.15)); a positive value discourages "
        "turning, but also bends the Fig. 6.3 path (it then turns while driving).",
    )
    rest_inputs_at_end: bool = field(
        True,
        flag=True,
        doc="Also require ``thetaddot = alphaddot = 0`` at the last node (not only zero speeds "
        "and pitch), so the plan arrives at rest with zero torque and its sinc tail is small.",
    )
    start_tails: bool = field(
        True,
        flag=True,
        doc="Integrate ``v`` and ``xo, yo`` with a smooth continuation of their integrands "
        "before the start (``OptimalControlProblem.start_tails``) instead of zero samples there. "
        "Without it a plan that starts in motion (a warm re-plan) is integrated wrongly near its "
        "start: integrated by RK4 from their own inputs, the benchmark's late sliding-goal "
        "re-plans end up to 22.7 mm from their goals, moving at 1.3 mm/s, against at most "
        "0.19 mm and 2e-5 m/s with it (``tests/nmpc/test_exact_plans.py``). A plan from rest "
        "barely changes: the Fig. 6.3 plan's cost by 5e-8 (relative), same 19 iterations.",
    )
    terminal: str = field(
        "equality",
        choices=("weighted", "equality"),
        doc="End point as an equality (default) or as the weighted, smoothed terminal norm (see "
        "the module docstring).",
    )
    formulation: str = field(
        "condensed",
        choices=FORMULATIONS,
        doc="NLP formulation of :class:`~switchpot.nmpc.transcription.Transcription`.",
    )
    max_iter: int = field(200, integer=True, doc="Iteration cap of the NLP solver.")
    solver: str = field(
        "dense",
        choices=("dense", "ipopt"),
        doc="NLP solver: ``dense`` (default), IPOPT's interior-point algorithm on dense linear "
        "algebra with compiled derivatives (:mod:`switchpot.nmpc.interior`; about 3x faster on "
        "the Table 6.1 plan, the same plans to solver tolerance), re-solving with IPOPT when it "
        "does not converge; ``ipopt``: IPOPT with MUMPS through CasADi, as before.",
    )
    check_points: int = field(
        0,
        integer=True,
        doc="Extra points per node interval where the torque, pitch and yaw-rate bounds are also "
        "imposed, on the band-limited plan (sinc interpolation / exact sinc integrals of the "
        "decisions, see :mod:`switchpot.nmpc.collocation`); 0 = at the nodes only, as in Sec. "
        "6.3. ``check_points = 1`` keeps ``|tau| <= tau_max`` on the whole of single plans "
        "(module docstring) at about 1.3x the cold and 1.8x the warm solve time. In "
        "``0..MAX_CHECK_POINTS`` (the problem's own check).",
    )
    bound_margin: float | None = field(
        None,
        ge=0,
        lt=0.5,
        doc="Relative back-off of the torque, pitch and yaw-rate bounds where they are enforced: "
        "``|tau| <= (1 - m) tau_max`` (likewise ``alpha_max``, ``thetadot_max``) at the nodes "
        "and check points, so that between them the plan stays within the full bounds. None "
        "(default) = :func:`auto_bound_margin` of ``check_points``: 0 without check points.",
        why="a relative back-off of the enforced bounds (None: the automatic one)",
    )

    def __post_init__(self) -> None:
        # N, T and check_points: the rules the grid and the problem apply everywhere, first
        SincGrid(self.N, self.T)  # raises GridError with a clear message
        check_check_points(self.check_points)
        check_fields(self, ProblemDefinitionError)
        # a pair of coordinates, not a bound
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
