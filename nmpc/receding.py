"""Receding-horizon NMPC with computation delay (Sec. 6.4, Figs. 6.7-6.8).

Plan ``P_i`` is computed during ``[t_i, t_i + Tc]`` for ``[t_i + Tc, t_i + Tc + Tp]`` while the
vehicle runs on the last accepted plan. Steps (numbers of Sec. 6.4):

1. Until the first plan is ready the vehicle is kept at rest (the lower-level controller
   regulates to its current pose).
2. At ``t_i`` a plan is started for ``t_i + Tc``.
3. *Estimation*: the fast states (``theta, thetadot, alpha, alphadot``) are assumed to follow
   the running plan, so their start values are its prediction at ``t_i + Tc``; the slow states
   (``xo, yo, v``) get the prediction plus the offset measured now,
   ``x_hat(t_i + Tc) = x_hat(t_i + Tc | P) + (x(t_i) - x_hat(t_i | P))``.
4. *Sliding end*: the goal is the way-point trajectory (way-points ``Tp`` apart, linear in
   time) evaluated at ``t_i + Tc + Tp``, clamped to the last way-point.
5. Every plan ends at rest, so if the next plan is not there in time (late, or IPOPT failed:
   infeasible, iteration cap) the vehicle simply finishes the running plan and stops: a safe
   stop. A plan that arrives in time is switched to without stopping; its first pseudo-inputs
   are fixed to the running plan's at the switch, so the torques do not jump.

Two timing modes: ``"fixed"`` (the dissertation's ``Tc = 7.5 s``, ``Tp = 15 s``: plans every
``Tc``) and ``"realtime"``, where ``Tc`` is the *measured* solve time (the median wall time of
the last few solves times a margin, rounded up to the simulation step), replanning every
``period`` seconds; a solve that takes longer than its ``Tc`` is late and discarded.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from switchpot.errors import NmpcScenarioError, shown
from switchpot.nmpc.plan import IWPPlan
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, IWP_STATE, IWPPlanParameters
from switchpot.nmpc.tracking import TrackingGains, TrackingSimulator, Trajectory, hold_reference
from switchpot.results import unit_of

_FAST = [IWP_STATE.index(n) for n in ("theta", "alpha", "alphadot", "thetadot")]

#: A vehicle that has arrived at the last way-point holds there (instead of finishing the
#: running plan) when within this fraction of ``goal_tolerance`` of it [-] ...
HOLD_FRACTION = 0.1
#: ... and turning slower than this [rad/s]: the hold's PD then brakes at most
#: ``kv * 0.01 = 0.46 rad/s^2``.
HOLD_YAW_RATE = 0.01
_SLOW = [IWP_STATE.index(n) for n in ("xo", "yo", "v")]


@dataclasses.dataclass(frozen=True)
class RecedingOptions:
    """Options of a receding-horizon run.

    Attributes
    ----------
    mode : {"fixed", "realtime"}
        Timing mode (module docstring).
    Tc : float
        Computation delay of the fixed mode [s] (Fig. 6.8: 7.5 s).
    period : float or None
        Replanning period [s]; default ``Tc`` in fixed mode, ``T`` (0.5 s) in real-time mode.
    delay_margin : float
        Real-time mode: ``Tc = delay_margin * median(last delay_window solve times)``.
    delay_window : int
        Real-time mode: number of recent successful solves whose median sets ``Tc``.
    perturbation : float
        Relative perturbation of the plant's ``Iyy, Izz, cz`` (Fig. 6.8: 0.015).
    dt : float
        Plant simulation step [s].
    t_max : float or None
        Stop the run here [s]; default: the last way-point's time plus ``2 Tp``.
    goal_tolerance : float
        The run succeeds when the vehicle ends within this distance of the last way-point [m]
        and at rest (``|v| < 1e-3 m/s``). Once it is there after the way-point trajectory is
        over, planning stops; the vehicle finishes the running plan, or holds where it is when
        within :data:`HOLD_FRACTION` of this distance (turning slower than
        :data:`HOLD_YAW_RATE`).
    fail_plans : tuple of int
        Indices of plans whose solve is forced to fail through an iteration cap of 1.
    unreachable_plans : tuple of int
        Indices of plans whose goal is moved 1 km away (an infeasible NLP).
    continuous_inputs : bool
        Fix each new plan's first pseudo-inputs to the running plan's at the switch.
    guess : {"continuation", "heuristic"}
        Initial guess of each plan: the running plan continued (shifted in time, then the
        turn-then-drive manoeuvre to the new goal; see
        :meth:`~switchpot.nmpc.planners.WheeledPendulumPlanner.continuation_guess`), or the
        planner's
        turn-then-drive guess from the estimated start.
    warm_multipliers : bool
        Also pass the running plan's IPOPT multipliers (warm IPOPT instance) when the shift is
        short (``Tc <= 2 T``).
    gains : TrackingGains
        Lower-level controller.
    """

    mode: str = "fixed"
    Tc: float = 7.5
    period: float | None = None
    delay_margin: float = 1.5
    delay_window: int = 5
    perturbation: float = 0.015
    dt: float = 0.005
    t_max: float | None = None
    goal_tolerance: float = 0.05
    fail_plans: tuple[int, ...] = ()
    unreachable_plans: tuple[int, ...] = ()
    continuous_inputs: bool = True
    guess: str = "continuation"
    warm_multipliers: bool = True
    gains: TrackingGains = dataclasses.field(default_factory=TrackingGains)

    def __post_init__(self) -> None:
        if self.mode not in ("fixed", "realtime"):
            raise NmpcScenarioError(f"mode {shown(self.mode)}: use 'fixed' or 'realtime'.")
        if not self.Tc > 0:
            raise NmpcScenarioError(f"Tc = {self.Tc} s must be positive.")
        if self.period is not None and not self.period > 0:
            raise NmpcScenarioError(f"period = {self.period} s must be positive.")
        if not self.delay_margin >= 1.0:
            raise NmpcScenarioError(
                "delay_margin must be >= 1 (Tc cannot undercut the solve time)."
            )
        if self.delay_window < 1:
            raise NmpcScenarioError("delay_window must be >= 1.")
        if not self.dt > 0:
            raise NmpcScenarioError("dt must be positive.")
        if self.guess not in ("heuristic", "continuation"):
            raise NmpcScenarioError(
                f"guess {shown(self.guess)}: use 'heuristic' or 'continuation'."
            )


@dataclasses.dataclass(frozen=True)
class PlanEvent:
    """What happened to one plan.

    Attributes
    ----------
    index : int
        Plan number ``i``.
    t_compute : float
        Simulated time the computation started, ``t_i`` [s].
    t_start : float
        Time the plan would take over, ``t_i + Tc`` [s].
    delay : float
        ``Tc`` used for this plan [s].
    goal : tuple of float
        Sliding end point [m].
    estimate : tuple of float
        Estimated start state (7,).
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    solve_time : float
        Measured wall time of the solve [s].
    accepted : bool
        Whether the plan took over (succeeded and, in real-time mode, was in time).
    reason : str
        ``"ok"``, ``"solver failed: <status>"`` or ``"late"``.
    """

    index: int
    t_compute: float
    t_start: float
    delay: float
    goal: tuple[float, float]
    estimate: tuple[float, ...]
    status: str
    iterations: int
    solve_time: float
    accepted: bool
    reason: str

    def summary(self) -> dict[str, object]:
        """JSON-able view."""
        out = dataclasses.asdict(self)
        out["solve_time_ms"] = 1e3 * out.pop("solve_time")
        out["goal"] = list(self.goal)
        out["estimate"] = list(self.estimate)
        out["estimate_units"] = [unit_of(name) for name in IWP_STATE]
        return out


@dataclasses.dataclass(frozen=True)
class RecedingResult:
    """A receding-horizon run.

    Attributes
    ----------
    trajectory : Trajectory
        Simulated plant over the whole run.
    events : list of PlanEvent
        One per planning instant.
    plans : list of IWPPlan
        The plans that took over, in order.
    waypoints : numpy.ndarray
        ``(m, 2)`` way-points [m], ``Tp`` apart in time.
    options : RecedingOptions
        The run's options.
    horizon : float
        ``Tp`` [s].
    alpha_max : float
        Pitch bound [rad].
    reached : bool
        Within ``goal_tolerance`` of the last way-point and at rest at the end.
    t_reached : float or None
        Time from which the vehicle stayed within ``goal_tolerance`` of it [s].
    """

    trajectory: Trajectory
    events: list[PlanEvent]
    plans: list[IWPPlan]
    waypoints: np.ndarray
    options: RecedingOptions
    horizon: float
    alpha_max: float
    reached: bool
    t_reached: float | None

    def summary(self) -> dict[str, object]:
        """JSON-able summary: success, bounds, timing ratio ``Tc / Tp`` and every plan event."""
        x = self.trajectory.x
        last = self.waypoints[-1]
        delays = np.array([e.delay for e in self.events]) if self.events else np.zeros(1)
        solves = np.array([e.solve_time for e in self.events]) if self.events else np.zeros(1)
        return {
            "mode": self.options.mode,
            "reached_last_waypoint": self.reached,
            "t_reached_s": self.t_reached,
            "final_distance_m": float(np.hypot(x[-1, 0] - last[0], x[-1, 1] - last[1])),
            "max_abs_alpha_rad": float(np.abs(self.trajectory.state("alpha")).max()),
            "alpha_max_rad": self.alpha_max,
            "pitch_bound_respected": bool(
                np.abs(self.trajectory.state("alpha")).max() <= self.alpha_max
            ),
            "max_torque_norm_Nm": float(np.hypot(*self.trajectory.tau.T).max()),
            "plans": len(self.events),
            "accepted_plans": sum(e.accepted for e in self.events),
            "failed_plans": [e.index for e in self.events if not e.accepted],
            "Tp_s": self.horizon,
            "Tc_max_s": float(delays.max()),
            "Tc_over_Tp_max": float(delays.max() / self.horizon),
            "solve_time_max_ms": float(1e3 * solves.max()),
            "solve_time_median_ms": float(1e3 * np.median(solves)),
            "perturbation": self.options.perturbation,
            "events": [e.summary() for e in self.events],
        }


def waypoint_goal(waypoints: np.ndarray, spacing: float, t: float) -> tuple[float, float]:
    """The way-point trajectory at time ``t``: linear between way-points ``spacing`` apart.

    Parameters
    ----------
    waypoints : numpy.ndarray
        ``(m, 2)`` [m]; way-point ``j`` is due at ``j * spacing``.
    spacing : float
        Time between way-points [s] (``Tp``).
    t : float
        Time [s]; clamped to ``[0, (m - 1) spacing]``.

    Returns
    -------
    tuple of float
        ``(x, y)`` [m].
    """
    times = spacing * np.arange(len(waypoints))
    return (
        float(np.interp(t, times, waypoints[:, 0])),
        float(np.interp(t, times, waypoints[:, 1])),
    )


def _estimate(plan: IWPPlan | None, x_now: np.ndarray, t_now: float, t_next: float) -> np.ndarray:
    """Step 3 of Sec. 6.4: the start state of the next plan."""
    if plan is None:
        return x_now.copy()  # nothing running: the vehicle is held where it is
    predicted_next = plan.state_at(t_next)
    offset = x_now - plan.state_at(t_now)
    estimate = predicted_next.copy()
    estimate[_SLOW] += offset[_SLOW]
    return estimate


def run_receding(
    waypoints: Sequence[Sequence[float]],
    planner: WheeledPendulumPlanner | None = None,
    options: RecedingOptions | None = None,
) -> RecedingResult:
    """Drive the (perturbed) IWP along way-points with delay-aware NMPC.

    Parameters
    ----------
    waypoints : sequence of (x, y)
        Way-points [m], ``Tp`` apart in time; the vehicle starts at rest on the first one with
        heading 0.
    planner : WheeledPendulumPlanner, optional
        Default: Table 6.1 (``Tp = 15 s``).
    options : RecedingOptions, optional
        Timing mode, delay, perturbation ...

    Returns
    -------
    RecedingResult
        Never raises on a failed or late plan: those are events, and the vehicle stops safely.
    """
    opts = options or RecedingOptions()
    planner = planner or WheeledPendulumPlanner()
    wps = np.asarray(waypoints, dtype=float)
    if wps.ndim != 2 or wps.shape[1] != 2 or len(wps) < 2 or not np.all(np.isfinite(wps)):
        raise NmpcScenarioError("waypoints must be at least two finite (x, y) pairs.")
    Tp, T = planner.grid.horizon, planner.grid.T
    compiled = planner.compiled
    names = compiled.parameter_names
    base = compiled.parameter_values
    overrides = {
        n: base[names.index(n)] * (1.0 + opts.perturbation) for n in ("Iyy", "Izz", "cz")
    }
    sim = TrackingSimulator(
        compiled, opts.gains, opts.dt, compiled.parameter_vector(**overrides)
    )
    period = opts.period if opts.period is not None else (opts.Tc if opts.mode == "fixed" else T)
    t_max = opts.t_max if opts.t_max is not None else (len(wps) - 1) * Tp + 2 * Tp
    # a planner with an iteration cap of 1, for the forced failures
    failing = None

    x = np.zeros(7)
    x[0], x[1] = wps[0]
    t = 0.0
    trajectory = Trajectory(t=np.array([0.0]), x=x.reshape(1, 7), tau=np.zeros((0, 2)))
    running: IWPPlan | None = None
    pending: tuple[IWPPlan, float] | None = None  # (plan, time it takes over)
    accepted: list[IWPPlan] = []
    events: list[PlanEvent] = []
    recent: list[float] = []  # wall times of the last successful solves [s]
    reached_at: float | None = None
    i = 0
    eps = 1e-9
    t_last = (len(wps) - 1) * Tp
    while t < t_max - eps:
        if pending is not None and pending[1] <= t + eps:
            running, pending = pending[0], None
            accepted.append(running)
        # -- planning instant t_i: a plan for t_i + Tc
        if opts.mode == "fixed":
            delay = opts.Tc
        elif not recent:
            delay = None  # first plan: the vehicle waits at rest, the delay is what it takes
        else:
            # Tc is the measured solve time (median of the last few, times a margin, on the dt
            # grid): the median ignores the odd slow solve, which is then late and discarded
            delay = _on_grid(opts.delay_margin * float(np.median(recent)), opts.dt)
        t_next = t + (delay or 0.0)
        estimate = _estimate(running, trajectory.x[-1], t, t_next)
        goal = waypoint_goal(wps, Tp, t_next + Tp)
        here = trajectory.x[-1]
        if t + Tp >= t_last and _arrived(here, wps[-1], opts.goal_tolerance):
            # the way-point trajectory is over and the vehicle is there, at rest: no more plans
            # (a plan for a 1 cm move would only turn it on the spot towards the point)
            near = math.hypot(here[0] - wps[-1][0], here[1] - wps[-1][1])
            hold = (
                near <= HOLD_FRACTION * opts.goal_tolerance
                and abs(here[IWP_STATE.index("thetadot")]) < HOLD_YAW_RATE
            )
            if hold:
                # right at it: hold there (upright, its heading) rather than follow what is left
                # of the running plan. v is not fed back, so a plant with model error drifts
                # while it follows a plan: Fig. 6.8's plant, 2 mm from the way-point, left it at
                # 1.7 mm/s through a last 3 mm plan (2.1 cm, not at rest at the end)
                t_hold = min(max(running.t_end if running is not None else t, t + period), t_max)
                ref = hold_reference(float(here[2]))
            else:  # let the running plan finish: it still brings the vehicle closer
                t_hold = running.t_end if running is not None else t
                ref = running.dense if running is not None else None
            if ref is not None and t_hold > t + eps:
                segment = sim.simulate(here, ref, t, t_hold - t)
                trajectory = trajectory.concatenate(segment)
                t = float(segment.t[-1])
            break
        first_inputs = None
        if opts.continuous_inputs and running is not None:
            first_inputs = running.inputs_at(t_next)
        use = planner
        if i in opts.fail_plans:
            if failing is None:
                failing = WheeledPendulumPlanner(
                    dataclasses.replace(planner.parameters, max_iter=1), compiled
                )
            use = failing
        if i in opts.unreachable_plans:
            goal = (goal[0] + 1e3, goal[1])  # far beyond what Tp allows: infeasible NLP
        guess = None  # the planner's turn-then-drive guess from the estimate
        if running is not None and opts.guess == "continuation":
            guess = planner.continuation_guess(running, estimate, t_next, goal)
        # a plan that started a node or two earlier is close to the new one: also reuse its
        # IPOPT multipliers (after a long shift they would mislead more than help)
        shifted = running is not None and delay is not None and delay <= 2 * T
        warm = running if (shifted and opts.warm_multipliers) else None
        plan = use.plan(
            estimate, goal, t_start=t_next, guess=guess, warm=warm, first_inputs=first_inputs
        )
        solve_time = plan.result.solve_time
        if use is planner and plan.success:
            recent = [*recent, solve_time][-opts.delay_window :]
        if delay is None:  # first real-time plan: it starts once it is ready
            delay = _on_grid(solve_time, opts.dt)
            t_next = t + delay
            plan = dataclasses.replace(plan, t_start=t_next)
        late = opts.mode == "realtime" and solve_time > delay
        ok = plan.success and not late
        if ok:
            reason = "ok"
        else:
            reason = "late" if plan.success else f"solver failed: {plan.result.status}"
        events.append(
            PlanEvent(
                index=i,
                t_compute=t,
                t_start=t_next,
                delay=delay,
                goal=goal,
                estimate=tuple(float(v) for v in estimate),
                status=plan.result.status,
                iterations=plan.result.iterations,
                solve_time=solve_time,
                accepted=ok,
                reason=reason,
            )
        )
        if ok:
            pending = (plan, t_next)
        # -- run the plant until the next planning instant, switching plans on the way
        t_end_segment = min(t + max(period, delay), t_max)
        while t < t_end_segment - eps:
            if pending is not None and pending[1] <= t + eps:
                running, pending = pending[0], None
                accepted.append(running)
            t_stop = t_end_segment if pending is None else min(pending[1], t_end_segment)
            if running is not None:
                ref = running.dense
            else:
                ref = hold_reference(float(trajectory.x[0, 2]))
            segment = sim.simulate(trajectory.x[-1], ref, t, t_stop - t)
            trajectory = trajectory.concatenate(segment)
            t = float(segment.t[-1])
        i += 1
    reached_at = _reached(trajectory, wps[-1], opts.goal_tolerance)
    return RecedingResult(
        trajectory=trajectory,
        events=events,
        plans=accepted,
        waypoints=wps,
        options=opts,
        horizon=Tp,
        alpha_max=planner.parameters.alpha_max,
        reached=reached_at is not None,
        t_reached=reached_at,
    )


def _on_grid(seconds: float, dt: float) -> float:
    """``seconds`` rounded up to a whole number of simulation steps (at least one)."""
    return max(1, math.ceil(seconds / dt - 1e-9)) * dt


def _arrived(x: np.ndarray, last: np.ndarray, tolerance: float) -> bool:
    """Within ``tolerance`` of ``last`` and (nearly) at rest."""
    return bool(math.hypot(x[0] - last[0], x[1] - last[1]) <= tolerance and abs(x[5]) < 1e-3)


def _reached(trajectory: Trajectory, last: np.ndarray, tolerance: float) -> float | None:
    """Time from which the vehicle stays within ``tolerance`` of ``last``, at rest at the end."""
    if not _arrived(trajectory.x[-1], last, tolerance):
        return None
    d = np.hypot(trajectory.x[:, 0] - last[0], trajectory.x[:, 1] - last[1])
    outside = np.flatnonzero(d > tolerance)
    k = outside[-1] + 1 if outside.size else 0
    return float(trajectory.t[min(k, len(trajectory.t) - 1)])


#: Named scenarios: way-points (``Tp`` apart) and options.
SCENARIOS: dict[str, dict[str, object]] = {
    # Fig. 6.8: Tc = 7.5 s, Tp = 15 s, Iyy, Izz, cz perturbed by 1.5 %
    "fig6_8": {
        "waypoints": ((0.0, 0.0), (0.5, 1.3), (1.5, 1.8), (2.5, 1.2)),
        "options": RecedingOptions(mode="fixed", Tc=7.5),
    },
    # same way-points, Tc = measured solve time, replanning every T = 0.5 s
    "realtime": {
        "waypoints": ((0.0, 0.0), (0.5, 1.3), (1.5, 1.8), (2.5, 1.2)),
        "options": RecedingOptions(mode="realtime"),
    },
    # plan 1 hits an iteration cap, plan 2 gets an unreachable goal: the vehicle finishes
    # plan 0 and stops safely, then plan 3 moves it on
    "safe_stop": {
        "waypoints": ((0.0, 0.0), (0.5, 1.3), (1.5, 1.8)),
        "options": RecedingOptions(mode="fixed", Tc=7.5, fail_plans=(1,), unreachable_plans=(2,)),
    },
}


def scenario(
    name: str, parameters: IWPPlanParameters = IWP_PLAN_TABLE_6_1, **overrides: object
) -> RecedingResult:
    """Run a named scenario of :data:`SCENARIOS`.

    Parameters
    ----------
    name : str
        Scenario name.
    parameters : IWPPlanParameters, optional
        Planning parameters.
    **overrides
        Fields of :class:`RecedingOptions` to change, or ``waypoints``.

    Returns
    -------
    RecedingResult

    Raises
    ------
    NmpcScenarioError
        Unknown scenario or option.
    """
    if name not in SCENARIOS:
        raise NmpcScenarioError(f"unknown scenario {shown(name)}; known: {sorted(SCENARIOS)}.")
    spec = SCENARIOS[name]
    waypoints = overrides.pop("waypoints", spec["waypoints"])
    options: RecedingOptions = spec["options"]  # type: ignore[assignment]
    fields = {f.name for f in dataclasses.fields(RecedingOptions)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise NmpcScenarioError(f"unknown option(s) {unknown}; known: {sorted(fields)}.")
    options = dataclasses.replace(options, **overrides)
    return run_receding(waypoints, WheeledPendulumPlanner(parameters), options)
