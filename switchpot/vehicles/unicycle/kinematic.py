"""Switching navigation of the *kinematic* unicycle (end of Sec. 3.5.1, SPEC section 3).

The kinematic unicycle ``qdot = S(q) nu``, ``q = [xc, yc, theta]``, ``nu = [v, thetadot]``, is
driven by the kinematic controller (3.26) ``nu = -diag(kv, kw) S^T dU_Sigma/dq`` with potential A
or B (:func:`switchpot.vehicles.unicycle.control.unicycle_kinematic_law`). Its Lyapunov function
is ``V = U_Sigma`` itself, non-increasing, so the robot never leaves the sublevel set of
``U_Sigma`` it started in; there is no kinetic energy to shed before a switch. Switching is
therefore "far simpler than the dynamic case, as it needs to consider only the geometric
feasibility of a new bubble": the same Alg. 3.5.1 decision
(:meth:`switchpot.navigation.navigator.UnicycleNavigator.decide`), with the dynamic check
replaced by :meth:`KinematicNavigator.check_geometric_feasibility`.

Speed limits (3.29). ``kv = v_m / v_s`` and ``kw = w_m / w_s``, with ``v_s, w_s`` the suprema of
``|v|, |thetadot|`` at unit gains
(:func:`switchpot.vehicles.unicycle.gains.unicycle_speed_suprema`, Table 3.2), taken over ``eps =
rho / R <= eps_max = 0.99`` as in the dissertation. A bubble is geometrically feasible when the
whole sublevel set ``{U_Sigma <= U_Sigma(q0)}`` lies in ``eps <= eps_max``: both potentials
satisfy ``U_inf >= eps^2 / (1 - eps^2)``, so ``U_inf(q0) <= eps_max^2 / (1 - eps_max^2)`` is
enough. Then ``|v| <= v_m`` and ``|thetadot| <= w_m`` for the whole stay in the
bubble, and the robot never reaches its boundary.

Between decisions the loop "kinematic law -> kinematics -> RK4" runs inside one compiled CasADi
function (:func:`switchpot.simulate.closed_loop`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from switchpot.certificates import Check
from switchpot.codegen.compiled import CompiledModel
from switchpot.control import BubbleFrame, bounded_potential_function
from switchpot.errors import InvalidParameterError
from switchpot.fields import check_fields, field
from switchpot.geometry import Scene
from switchpot.navigation.planning import NavigationError
from switchpot.navigation.results import Segment
from switchpot.navigation.settings import NavigationSettings
from switchpot.planner import BubbleChain
from switchpot.potentials import wrap_angle
from switchpot.results import SimulationResult
from switchpot.simulate import ClosedLoop, FastFunction, closed_loop
from switchpot.vehicles.unicycle.control import unicycle_bubble_potential, unicycle_kinematic_law
from switchpot.vehicles.unicycle.gains import (
    UNICYCLE_CONTROL_TABLE_3_1,
    UnicycleControlParameters,
    kinematic_gains,
    unicycle_speed_suprema,
)
from switchpot.vehicles.unicycle.navigation import UnicycleNavigator

__all__ = [
    "KinematicCertificate",
    "KinematicNavigator",
    "KinematicResult",
    "KinematicSettings",
    "kinematic_problem",
]

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class KinematicSettings:
    """Speed limits of the kinematic unicycle (3.29); each field's unit, bound and meaning are
    declared with it."""

    v_max: float = field(
        0.12,
        gt=0,
        unit="m/s",
        doc="``v_m``. Default 0.12 m/s, about the dynamic robot's kinetic-energy limit (0.122 m/s "
        "for Table 3.1, Sec. 3.5.2).",
    )
    w_max: float = field(
        0.8,
        gt=0,
        unit="rad/s",
        doc="``w_m``. Default 0.8 rad/s (46 deg/s; the energy limit is 48 deg/s).",
    )
    eps_max: float = field(
        0.99,
        gt=0,
        lt=1,
        doc="Largest ``rho / R`` over which the suprema ``v_s, w_s`` are taken (0.99, Table "
        "3.2); feasibility keeps the robot inside it.",
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)

    @property
    def U_cap(self) -> float:
        """Largest ``U_inf(q0)`` of a feasible bubble, ``eps_max^2 / (1 - eps_max^2)``."""
        return self.eps_max**2 / (1 - self.eps_max**2)


@dataclasses.dataclass(frozen=True)
class KinematicCertificate:
    """The bounds of a kinematic run, measured on the simulated trajectory.

    Attributes
    ----------
    max_speed_ratio : float
        ``max |v| / v_m`` (<= 1).
    max_turn_ratio : float
        ``max |thetadot| / w_m`` (<= 1).
    max_rho_ratio : float
        ``max rho / R`` in the active bubble (< 1).
    left_bubble : bool
        ``rho >= R`` ever held.
    max_potential_increase : float
        Largest increase of ``V = U_Sigma`` between consecutive steps in one bubble.
    min_clearance : float
        Smallest distance between the robot's disc and an obstacle [m] (> 0).
    goal_reached : bool
        Centre within ``delta Ri`` of the goal, heading within ``settle_heading``.
    final_position_error, final_heading_error : float
        [m], [rad].
    switches : int
    time : float
        Simulated time [s].
    potential_tolerance : float
        Tolerance of the monotonicity test (integration error).
    """

    max_speed_ratio: float
    max_turn_ratio: float
    max_rho_ratio: float
    left_bubble: bool
    max_potential_increase: float
    min_clearance: float
    goal_reached: bool
    final_position_error: float
    final_heading_error: float
    switches: int
    time: float
    potential_tolerance: float = 1e-9

    @property
    def holds(self) -> bool:
        """Speed limits, containment, monotone ``U_Sigma``, no collision, goal reached: every
        one of :attr:`checks`."""
        return all(check.holds for check in self.checks)

    def as_dict(self) -> dict[str, float | bool | int]:
        """The fields and ``holds``.

        Returns
        -------
        dict
            JSON-able.
        """
        out: dict[str, Any] = dataclasses.asdict(self)
        out["holds"] = self.holds
        out["violations"] = [check.name for check in self.checks if not check.holds]
        out["checks"] = [check.as_dict() for check in self.checks]
        return out

    @property
    def checks(self) -> tuple[Check, ...]:
        """The parts of :attr:`holds` as named checks (:mod:`switchpot.certificates`)."""
        return (
            Check("speed", self.max_speed_ratio, 1.0, self.max_speed_ratio <= 1.0, "",
                  "max |v| / v_m <= 1 (3.29)"),
            Check("turn_rate", self.max_turn_ratio, 1.0, self.max_turn_ratio <= 1.0, "",
                  "max |thetadot| / w_m <= 1 (3.29)"),
            Check("left_bubble", self.max_rho_ratio, 1.0, not self.left_bubble, "",
                  "max rho / R < 1: it never left its bubble"),
            Check("potential_increase", self.max_potential_increase, self.potential_tolerance,
                  self.max_potential_increase <= self.potential_tolerance, "",
                  "U_Sigma never rose within a bubble"),
            Check("clearance", self.min_clearance, 0.0, self.min_clearance > 0.0, "m",
                  "the robot's disc never touched an obstacle (> 0)"),
            Check("goal", self.final_position_error, None, self.goal_reached, "m",
                  "the robot settled at the goal (position error shown)"),
        )  # fmt: skip


@dataclasses.dataclass(frozen=True, eq=False)
class KinematicResult(SimulationResult):
    """A kinematic navigation run.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        [s].
    q : numpy.ndarray, shape (N, 3)
        ``[xc, yc, theta]`` [m, m, rad].
    nu : numpy.ndarray, shape (N, 2)
        Commanded ``[v, thetadot]`` [m/s, rad/s].
    potential : numpy.ndarray, shape (N,)
        ``U_Sigma`` in the active bubble.
    rho_ratio : numpy.ndarray, shape (N,)
        ``rho / R`` in the active bubble.
    segment_index : numpy.ndarray, shape (N,)
    segments : list of Segment
        ``Segment.Kp`` holds ``kv`` (the gains depend only on the controller and ``R``).
    plan : BubbleChain
    gains : dict
        ``{(kind, R): (kv, kw)}``.
    limits : KinematicSettings
    certificate : KinematicCertificate
    wall_time : float
        [s], planning and compilation excluded.
    parameters : UnicycleControlParameters
    """

    # the common result face (switchpot.results): the kinematic unicycle's pose and speeds
    STATE_NAMES: ClassVar[tuple[str, ...]] = ("xc", "yc", "theta")
    INPUT_NAMES: ClassVar[tuple[str, ...]] = ("v", "thetadot")
    STATE_FIELD: ClassVar[str] = "q"
    INPUT_FIELD: ClassVar[str] = "nu"
    #: ``potential`` is ``U_Sigma``, dimensionless in ``[0, 1)``.
    UNITS: ClassVar[dict[str, str]] = {"potential": "1"}

    @property
    def monitors(self) -> dict[str, FloatArray]:
        """``potential`` (``U_Sigma``) and ``rho_ratio`` in the active bubble."""
        return {"potential": self.potential, "rho_ratio": self.rho_ratio}

    t: FloatArray
    q: FloatArray
    nu: FloatArray
    potential: FloatArray
    rho_ratio: FloatArray
    segment_index: NDArray[np.intp]
    segments: list[Segment]
    plan: BubbleChain
    gains: dict[tuple[str, float], tuple[float, float]]
    limits: KinematicSettings
    certificate: KinematicCertificate
    wall_time: float
    parameters: UnicycleControlParameters

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    def summary(self) -> dict[str, Any]:
        """Certificate, gains, timings.

        Returns
        -------
        dict
            JSON-able.
        """
        return {
            "certificate": self.certificate.as_dict(),
            # (3.29): kv = v_m / v_s, v_s a supremum of the dimensionless U_Sigma's gradient
            # [1/m]; kw = w_m / w_s, w_s's [1/rad]
            "gains": {
                f"{k}, R={R:.4g}": {"kv_m2_per_s": kv, "kw_rad2_per_s": kw}
                for (k, R), (kv, kw) in self.gains.items()
            },
            "v_max": self.limits.v_max,
            "w_max": self.limits.w_max,
            "plan_bubbles": len(self.plan),
            "simulated_time_s": float(self.t[-1]),
            "wall_time_s": self.wall_time,
            "real_time_factor": self.real_time_factor,
            "final_state": self.q[-1].tolist(),
            "final_state_units": ["m", "m", "rad"],  # (xc, yc, theta)
        }


class KinematicNavigator:
    """Alg. 3.5.1 for the kinematic unicycle: bubbles switched on geometric feasibility only.

    Parameters
    ----------
    model : CompiledModel
        The compiled unicycle (only its ``S(q)`` is used).
    scene : Scene
        2-D obstacles.
    parameters : UnicycleControlParameters, optional
        Table 3.1 (``gamma``, ``lam``, ``Ri``, ``sigma_o``, ``sigma_s``, ``delta``).
    settings : NavigationSettings, optional
        Time step, decision period, search and settling settings (``kp_fraction`` unused).
    limits : KinematicSettings, optional
        ``v_m``, ``w_m``.

    Notes
    -----
    It composes a :class:`~switchpot.navigation.navigator.UnicycleNavigator` for the
    plan and for the decision logic of Alg. 3.5.1 (``FindFreeBubble``, the target of Fig. 3.5,
    the goal and final bubbles), passing its own feasibility test; the dynamic controllers of
    that navigator are never run.
    """

    def __init__(
        self,
        model: CompiledModel,
        scene: Scene,
        parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
        settings: NavigationSettings | None = None,
        limits: KinematicSettings | None = None,
    ) -> None:
        self.model = model
        self.parameters = parameters
        # fixed bubbles: the speed suprema (3.29) are computed per bubble radius, and the
        # adaptive sizes were not measured with the kinematic law
        self.settings = settings or NavigationSettings(bubble_size="fixed")
        self.limits = limits or KinematicSettings()
        self.switching = UnicycleNavigator(model, scene, parameters, self.settings)
        self.laws = {k: unicycle_kinematic_law(k, parameters, model) for k in ("A", "B")}
        self._potentials = {k: unicycle_bubble_potential(k, parameters.gamma) for k in ("A", "B")}
        self._fast_potentials = {k: FastFunction(f) for k, f in self._potentials.items()}
        self._fast_laws = {k: FastFunction(f) for k, f in self.laws.items()}
        self._gains: dict[tuple[str, float], tuple[float, float]] = {}
        self._loops: dict[str, ClosedLoop] = {}

    @property
    def scene(self) -> Scene:
        return self.switching.scene

    # -- gains (3.29) ----------------------------------------------------------------------------
    def gains(self, kind: str, R: float) -> tuple[float, float]:
        """``(kv, kw)`` of controller ``kind`` in a bubble of free radius ``R`` [m] (3.29).

        Returns
        -------
        tuple of float
            ``kv = v_m / v_s``, ``kw = w_m / w_s`` (cached per ``(kind, R)``).
        """
        key = (kind, float(R))
        if key not in self._gains:
            sup = unicycle_speed_suprema(
                kind, self.parameters, R=float(R), eps_max=self.limits.eps_max, model=self.model
            )
            self._gains[key] = kinematic_gains(
                self.limits.v_max, self.limits.w_max, sup.v_s, sup.w_s
            )
        return self._gains[key]

    def prepare(self) -> None:
        """Compile both loops and compute the gains of the run, goal and last bubbles."""
        p = self.parameters
        for kind, R in (("B", p.R), ("A", p.R), ("B", p.R_last)):
            self.gains(kind, R)
            self.loop(kind)

    def params(self, kind: str, bubble: BubbleFrame) -> np.ndarray:
        """The law's parameters in ``bubble``.

        Parameters
        ----------
        kind : {"A", "B"}
        bubble : BubbleFrame

        Returns
        -------
        numpy.ndarray
            ``[kv, kw, x0, y0, angle, R]``, shape ``(6,)``.
        """
        return np.concatenate([self.gains(kind, bubble.R), bubble.vector()])

    def loop(self, kind: str) -> ClosedLoop:
        """Compiled ``kinematic law -> qdot = S(q) nu -> RK4`` over one decision period.

        Parameters
        ----------
        kind : {"A", "B"}

        Returns
        -------
        ClosedLoop
            ``(q[3], params[6]) -> (Q, NU, U_Sigma, q_end)``: its monitor records
            ``U_Sigma``, its ``TAU`` output is the commanded ``nu`` [m/s, rad/s].
        """
        if kind not in self._loops:
            q, nu = ca.SX.sym("q", 3), ca.SX.sym("nu", 2)
            kinematics = ca.Function("kinematics", [q, nu], [self.model.S(q) @ nu])
            theta = ca.SX.sym("theta", 6)
            U_sigma = bounded_potential_function(self._potentials[kind], self.parameters.lam)
            monitor = ca.Function("monitor", [q, nu, theta], [U_sigma(q, theta[2:])])
            s = self.settings
            self._loops[kind] = closed_loop(
                kinematics, self.laws[kind], s.dt, s.steps, monitor, ("U_Sigma",)
            )
        return self._loops[kind]

    # -- Alg. 3.5.1, kinematic ---------------------------------------------------------------------
    def check_geometric_feasibility(
        self, x: np.ndarray, bubble: BubbleFrame, kind: str
    ) -> float | None:
        """The kinematic ``CheckDynamicFeasibility``: is the robot deep enough inside ``bubble``?

        Feasible when ``U_inf(q0) <= eps_max^2 / (1 - eps_max^2)`` (then the robot stays where
        the speed suprema of (3.29) were taken, inside ``eps <= eps_max``). Speeds play no part.

        Parameters
        ----------
        x : numpy.ndarray
            ``[xc, yc, theta, ...]``.
        bubble : BubbleFrame
        kind : {"A", "B"}

        Returns
        -------
        float or None
            ``kv`` (stored as the segment's gain), or ``None`` if infeasible.
        """
        U = float(self._fast_potentials[kind](x[:3], bubble.vector())[0][0, 0])
        if not (math.isfinite(U) and 0.0 <= U <= self.limits.U_cap):
            return None
        return self.gains(kind, bubble.R)[0]

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> BubbleChain:
        """Alg. 1.2.1 from ``start`` to ``goal`` (as :meth:`UnicycleNavigator.plan`).

        Parameters
        ----------
        start, goal : sequence of float
            ``[x, y, ...]`` [m].

        Returns
        -------
        BubbleChain
        """
        return self.switching.plan(start, goal)

    def run(
        self, start: Sequence[float], goal: Sequence[float], *, plan: BubbleChain | None = None
    ) -> KinematicResult:
        """Navigate from ``start = [x, y, theta]`` to ``goal = [x, y, theta]``.

        Parameters
        ----------
        start, goal : sequence of float
            Poses [m, m, rad].
        plan : BubbleChain, optional
            From :meth:`plan`; computed when omitted.

        Returns
        -------
        KinematicResult

        Raises
        ------
        NavigationError
            Start or goal too close to an obstacle for the robot's bubble.
        """
        s, p = self.settings, self.parameters
        q = np.asarray(start, dtype=float).ravel()[:3].copy()
        goal = np.asarray(goal, dtype=float).ravel()
        if q.shape != (3,) or goal.shape != (3,) or not np.isfinite([*q, *goal]).all():
            raise NavigationError("start and goal must be finite [x, y, theta].")
        plan = plan if plan is not None else self.plan(q, goal)
        self.prepare()
        feasibility = self.check_geometric_feasibility
        nav = self.switching
        started = time.perf_counter()
        # decide() reads the speeds from x[3:5]: for the kinematic robot they are the commanded
        # nu, evaluated in the active bubble (zero at the start)
        x = np.concatenate([q, [0.0, 0.0]])
        segments = [nav.first_segment(x, plan, feasibility=feasibility)]
        chunks_q, chunks_nu, chunks_U, chunks_seg = [], [], [], []
        t = 0.0
        while t < s.t_max:
            seg = segments[-1]
            loop = self.loop(seg.kind)
            params = self.params(seg.kind, seg.bubble)
            Q, NU, MON, q_end = loop(x[:3], params)
            chunks_q.append(Q.T)
            chunks_nu.append(NU.T)
            chunks_U.append(MON[0])
            chunks_seg.append(np.full(Q.shape[1], len(segments) - 1))
            nu_end = self._fast_laws[seg.kind](q_end, params)[0].ravel()
            x, t = np.concatenate([q_end, nu_end]), t + loop.period
            if not np.isfinite(x).all():
                break
            following = nav.decide(
                seg, x, t, plan, goal, feasibility=feasibility, bubble_axis="step"
            )
            if following is None:
                break
            segments.append(following)
        wall = time.perf_counter() - started
        last = int(chunks_seg[-1][-1])
        active = segments[last]
        U_end = float(
            bounded_potential_function(self._potentials[active.kind], p.lam)(
                x[:3], active.bubble.vector()
            )
        )
        Q = np.vstack(chunks_q + [x[None, :3]])
        NU = np.vstack(chunks_nu + [x[None, 3:5]])
        U = np.concatenate(chunks_U + [np.array([U_end])])
        seg_index = np.concatenate(chunks_seg + [np.array([last])])
        times = np.arange(len(Q)) * s.dt
        return self._result(times, Q, NU, U, seg_index, segments, plan, goal, wall)

    def _result(self, times, Q, NU, U, seg_index, segments, plan, goal, wall) -> KinematicResult:
        p, lim = self.parameters, self.limits
        centres = np.array([[segments[i].bubble.x, segments[i].bubble.y] for i in seg_index])
        radii = np.array([segments[i].bubble.R for i in seg_index])
        rho_ratio = np.linalg.norm(Q[:, :2] - centres, axis=1) / radii
        bubble_id = np.cumsum([sg.switched for sg in segments])[seg_index]
        same = bubble_id[1:] == bubble_id[:-1]
        rise = np.diff(U)[same]
        position_error = float(np.hypot(*(Q[-1, :2] - goal[:2])))
        heading_error = abs(float(wrap_angle(Q[-1, 2] - goal[2])))
        certificate = KinematicCertificate(
            max_speed_ratio=float(np.abs(NU[:, 0]).max() / lim.v_max),
            max_turn_ratio=float(np.abs(NU[:, 1]).max() / lim.w_max),
            max_rho_ratio=float(rho_ratio.max()),
            left_bubble=bool((rho_ratio >= 1.0).any()),
            max_potential_increase=float(max(rise.max(), 0.0)) if rise.size else 0.0,
            min_clearance=float((self.scene.clearance(Q[:, :2]) - p.Ri).min()),
            goal_reached=bool(
                position_error <= p.delta * p.Ri and heading_error <= self.settings.settle_heading
            ),
            final_position_error=position_error,
            final_heading_error=heading_error,
            switches=int(sum(sg.switched for sg in segments)) - 1,
            time=float(times[-1]),
        )
        return KinematicResult(
            t=times,
            q=Q,
            nu=NU,
            potential=U,
            rho_ratio=rho_ratio,
            segment_index=seg_index,
            segments=segments,
            plan=plan,
            gains=dict(self._gains),
            limits=lim,
            certificate=certificate,
            wall_time=wall,
            parameters=p,
        )


def kinematic_problem() -> tuple[Scene, np.ndarray, np.ndarray]:
    """The ``kinematic`` scenario: the default maze, start ``(0.8, 0.8, 0)``, goal
    ``(5.2, 3.2, pi/2)`` (as :func:`switchpot.scenario.default_scenario`).

    Returns
    -------
    scene : Scene
    start, goal : numpy.ndarray, shape (3,)
    """
    from switchpot.maps import default_maze

    maze = default_maze()
    return maze.scene, np.array([*maze.start, 0.0]), np.array([*maze.goal, math.pi / 2])
