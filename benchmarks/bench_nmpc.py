"""Sinc-collocation NMPC (Ch. 6): cold and warm IPOPT solves of the Sec. 6.3 problem, the
real-time ``Tc / Tp``, the bounds between the nodes (check points and back-off against the
node-only transcription), and do-mpc (orthogonal collocation, same model, horizon, bounds and
cost) on the same problem; the accuracy of the plans between the nodes (each plan's own
inputs integrated by RK4 through the model, with and without start tails).

The solver section (issue 17) measures, interleaved in rounds, our planner with its two NLP
solvers (``solver="dense"``, the default, and ``solver="ipopt"``), CasADi's multiple-shooting
transcription of the same problem solved by IPOPT, as SX and with CasADi's JIT (same dynamics,
bounds, terminal rest at the goal, cost), and acados on that multiple-shooting problem (SQP,
exact Hessian with projection, HPIPM; a merit line search, a looser stationarity tolerance and
SQP_RTI as labelled extras), and prints medians, iterations, the ratios, acados' convergence
counts and the accuracy of its plans against the multiple-shooting peer's RK4.

acados runs in a venv of its own (``comma-deps-acados`` vendors an older CasADi):
``make bench-acados-venv`` (or ``python3 -m venv V && V/bin/pip install comma-deps-acados
numpy``), then ``SWITCHPOT_ACADOS_PYTHON=V/bin/python``. The peer is
``benchmarks/acados_peer.py`` in a subprocess of that Python; it gets the peers' dynamics as a
version-neutral instruction list (checked at random points against this side's) and caches its
generated solvers in ``~/.cache/switchpot-acados`` (``SWITCHPOT_ACADOS_CACHE``). Without the
variable the section says acados was not measured and goes on.

Run: ``python -m benchmarks.bench_nmpc`` (``BENCH_NMPC_QUICK=1``: only the solver section, 3
rounds). do-mpc is imported lazily (``pip install do-mpc``); without it that section says so and
the rest still runs. Every ratio is measured in the same run on the same machine.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
import statistics
import tempfile
import time

import casadi as ca
import numpy as np

from benchmarks.common import best_time, header
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1
from switchpot.nmpc.receding import SCENARIOS, run_receding
from switchpot.nmpc.tracking import TrackingSimulator

GOAL = IWP_PLAN_TABLE_6_1.goal


def _plan_cost(t: np.ndarray, v: np.ndarray, thetaddot: np.ndarray, alphaddot: np.ndarray,
               effort: float) -> float:
    """The common yardstick: ``int |v| dt + effort int (thetaddot^2 + alphaddot^2) dt`` on a
    fine grid (trapezoid), whatever the transcription."""
    return float(
        np.trapezoid(np.abs(v), t) + effort * np.trapezoid(thetaddot**2 + alphaddot**2, t)
    )


def sinc_solves(planner: WheeledPendulumPlanner) -> dict[str, float]:
    print("\n-- sinc collocation (N = 30, T = 0.5 s), IPOPT via CasADi --")
    t0 = time.perf_counter()
    WheeledPendulumPlanner(planner.parameters, planner.compiled)
    print(f"NLP build (once per planner):            {1e3 * (time.perf_counter() - t0):8.1f} ms")
    plan = planner.plan()
    cold = best_time(planner.plan, repeat=7)
    print(
        f"cold solve (heuristic guess, no duals):  {1e3 * cold:8.1f} ms median "
        f"({plan.result.iterations} iterations, {plan.result.status}; target <= 100 ms)"
    )
    # warm: the receding-horizon re-plan, 0.5 s later with the goal slid along, from the
    # previous plan (time-shifted primal, its IPOPT multipliers)
    times, iters = [], []
    p0 = plan
    sequence = [plan]
    for k in range(1, 21):
        t1 = 0.5 * k
        x1 = p0.state_at(t1)
        goal = (GOAL[0] + 0.03 * k, GOAL[1] + 0.015 * k)
        guess = planner.continuation_guess(p0, x1, t1, goal)
        p1 = planner.plan(x1, goal, t_start=t1, guess=guess, warm=p0,
                          first_inputs=p0.inputs_at(t1))
        assert p1.success, p1.result.status
        times.append(p1.result.solve_time)
        iters.append(p1.result.iterations)
        p0 = p1
        sequence.append(p1)
    warm_med = statistics.median(times)
    print(
        f"warm re-plan (0.5 s shift, goal slides): {1e3 * warm_med:8.1f} ms median, "
        f"{1e3 * max(times):.1f} ms max over 20 ({statistics.median(iters):.0f} iterations "
        f"median, {max(iters)} max; target <= 30 ms)"
    )
    miss, speed = replay_errors(planner, sequence)
    print(
        f"plans integrated by RK4 (1 ms) from their own inputs: end point {1e3 * miss[0]:.3f} "
        f"mm from the goal cold, warm median {1e3 * statistics.median(miss[1:]):.3f} mm, max "
        f"{1e3 * max(miss[1:]):.3f} mm (re-plan {int(np.argmax(miss[1:])) + 1}); largest of |v|, "
        f"|thetadot|, |alpha|, |alphadot| at the end {max(speed):.1e} (target <= 1 mm, at rest)"
    )
    if planner.parameters.start_tails:
        off = WheeledPendulumPlanner(
            dataclasses.replace(planner.parameters, start_tails=False), planner.compiled
        )
        miss_off, speed_off = replay_errors(off, _warm_sequence(off, off.plan(), keep=True)[3])
        print(
            f"  same without start tails (zero samples before each plan's start): cold "
            f"{1e3 * miss_off[0]:.3f} mm, warm max {1e3 * max(miss_off[1:]):.3f} mm, largest rest "
            f"residual {max(speed_off):.1e}"
        )
    x1 = plan.state_at(0.5)
    g = planner.continuation_guess(plan, x1, 0.5, (0.53, 1.315))
    w = plan.inputs_at(0.5)

    def one_warm():
        planner.plan(x1, (0.53, 1.315), t_start=0.5, guess=g, warm=plan, first_inputs=w)

    warm_one = best_time(one_warm, repeat=7)
    print(f"one warm re-plan, repeated:              {1e3 * warm_one:8.1f} ms median")
    lifted = WheeledPendulumPlanner(
        dataclasses.replace(planner.parameters, formulation="lifted"), planner.compiled
    )
    lp = lifted.plan()
    t_lifted = best_time(lifted.plan, repeat=3)
    print(
        f"same cold solve, lifted formulation:     {1e3 * t_lifted:8.1f} ms median "
        f"({lp.result.iterations} iterations; {lifted.transcription.nz} variables vs "
        f"{planner.transcription.nz} condensed)"
    )
    t = np.linspace(0.0, plan.grid.horizon, 3001)
    d = plan.dense(t)
    cost = _plan_cost(t, d["v"], d["thetaddot"], d["alphaddot"], planner.parameters.effort_weight)
    end = (plan.nodes["xo"][-1], plan.nodes["yo"][-1])
    tau = plan.summary()["max_torque_norm_Nm"]
    print(
        f"plan: cost {cost:.4f} (path {np.trapezoid(np.abs(d['v']), t):.4f} m), end point "
        f"({end[0]:.4f}, {end[1]:.4f}), |tau| max at nodes {tau:.3f} N m"
    )
    return {"cold": cold, "warm": warm_med, "cost": cost}


#: Goals of the check-point comparison [m] (the first is Table 6.1's); OVERSHOOT_BETWEEN_NODES
#: in nmpc.problems is the worst node-only overshoot over these.
GOALS = (
    (0.5, 1.3),
    (1.0, -0.5),
    (0.3, 0.8),
    (-0.6, 1.0),
    (1.5, 1.5),
    (2.0, 0.0),
    (0.0, -1.0),
    (-1.0, -1.0),
    (0.8, 0.2),
    (2.0, 2.0),
    (-1.5, 0.5),
    (0.2, 2.5),
)
#: (label, check_points, bound_margin or None for the automatic one)
CHECK_CONFIGS = (
    ("nodes only (today)", 0, 0.0),
    ("back-off 3 %", 0, 0.03),
    ("back-off 7 %", 0, 0.07),
    ("1 check point", 1, 0.0),
    ("2 check points", 2, 0.0),
    ("4 check points", 4, 0.0),
    ("1 check + auto back-off", 1, None),
    ("2 checks + auto back-off", 2, None),
)


def replay_errors(planner: WheeledPendulumPlanner, plans) -> tuple[list, list]:
    """Each plan's own inputs integrated by RK4 (1 ms) through the planner's model from its
    start (the feed-forward replay of :class:`TrackingSimulator`): distance of the end point to
    the goal [m] and largest of ``|v|, |thetadot|, |alpha|, |alphadot|`` at the end."""
    sim = TrackingSimulator(planner.compiled, dt=1e-3)
    miss, speed = [], []
    for p in plans:
        x = sim.simulate(p.start, p.dense, p.t_start, p.grid.horizon).x[-1]
        miss.append(float(np.hypot(x[0] - p.goal[0], x[1] - p.goal[1])))
        speed.append(float(np.abs(x[3:]).max()))
    return miss, speed


def _warm_sequence(
    planner: WheeledPendulumPlanner,
    plan,
    n: int = 20,
    *,
    keep: bool = False,
    peaks: bool = True,
) -> tuple[list, list, list] | tuple[list, list, list, list]:
    """The receding-horizon re-plans of :func:`sinc_solves`: (solve times [s], iterations,
    whole-plan peaks |tau|/tau_m, empty without ``peaks``), and with ``keep`` the plans (the
    first one included)."""
    times, iters, ratios = [], [], []
    plans = [plan]
    p0 = plan
    for k in range(1, n + 1):
        t1 = 0.5 * k
        x1 = p0.state_at(t1)
        goal = (GOAL[0] + 0.03 * k, GOAL[1] + 0.015 * k)
        guess = planner.continuation_guess(p0, x1, t1, goal)
        p1 = planner.plan(x1, goal, t_start=t1, guess=guess, warm=p0, first_inputs=p0.inputs_at(t1))
        assert p1.success, p1.result.status
        times.append(p1.result.solve_time)
        iters.append(p1.result.iterations)
        if peaks:
            ratios.append(p1.peak()[0] / planner.parameters.tau_norm)
        p0 = p1
        plans.append(p1)
    return (times, iters, ratios, plans) if keep else (times, iters, ratios)


def check_point_comparison(planner: WheeledPendulumPlanner, rounds: int = 5) -> None:
    """|tau| <= tau_m on the whole plan: check points, back-off, both, against the node-only
    transcription. Peaks are whole-plan maxima (40 points per interval, then refined), so
    they do not depend on the grid hitting the nodes or check points. Cold and warm times are
    measured in interleaved rounds (every configuration once per round) and the ratios are
    medians of per-round ratios to the node-only planner, so a busy machine biases them less
    than the absolute times."""
    print("\n-- bounds between the nodes: check points and back-off (same run, interleaved) --")
    tau_m = planner.parameters.tau_norm
    planners = [
        WheeledPendulumPlanner(
            dataclasses.replace(planner.parameters, check_points=c, bound_margin=m),
            planner.compiled,
        )
        for _, c, m in CHECK_CONFIGS
    ]
    cold = [[] for _ in planners]
    warm = [[] for _ in planners]
    first, warm_its, warm_peaks = {}, {}, {}
    for _ in range(rounds):
        for i, pl in enumerate(planners):
            plan = pl.plan()
            cold[i].append(plan.result.solve_time)
            first[i] = plan
            times, its, peaks = _warm_sequence(pl, plan, n=10)
            warm[i].append(statistics.median(times))
            warm_its[i], warm_peaks[i] = its, peaks
    print(
        f"{'configuration':26s} {'margin':>6s} {'Fig6.3 peak':>11s} {'worst/12':>8s} "
        f"{'>1':>3s} {'cold ms':>8s} {'x':>5s} {'it':>3s} {'warm ms':>8s} {'x':>5s} "
        f"{'it':>4s} {'warm peak':>9s} {'cost':>8s} {'dev cm':>6s} {'theta':>7s}"
    )
    from switchpot.nmpc.jobs import path_deviation

    for i, ((label, _, _), pl) in enumerate(zip(CHECK_CONFIGS, planners, strict=True)):
        plan = first[i]
        goal_peaks = np.array([pl.plan(goal=g).peak()[0] / tau_m for g in GOALS])
        rc = statistics.median(a / b for a, b in zip(cold[i], cold[0], strict=True))
        rw = statistics.median(a / b for a, b in zip(warm[i], warm[0], strict=True))
        print(
            f"{label:26s} {100 * pl.parameters.margin:5.2f}% {plan.peak()[0] / tau_m:11.5f} "
            f"{goal_peaks.max():8.5f} {int((goal_peaks > 1 + 1e-6).sum()):3d} "
            f"{1e3 * statistics.median(cold[i]):8.1f} {rc:5.2f} {plan.result.iterations:3d} "
            f"{1e3 * statistics.median(warm[i]):8.1f} {rw:5.2f} "
            f"{statistics.median(warm_its[i]):4.1f} {max(warm_peaks[i]):9.5f} "
            f"{plan.result.cost:8.5f} {100 * path_deviation(plan):6.3f} "
            f"{plan.nodes['theta'][-1]:7.4f}"
        )
    print(
        "peak: max |tau|/tau_m on the whole plan; worst/12 and >1: over the 12 goals of GOALS "
        "(how many exceed 1 + 1e-6); warm: 10 re-plans 0.5 s apart, goal sliding (median "
        "time, median iterations, worst peak)"
    )
    print(
        "receding horizon, worst whole-plan peak of the accepted plans and the plant's "
        "largest |tau|/tau_m (1.5 % model error):"
    )
    for label, c in (("nodes only", 0), ("1 check + auto back-off", 1)):
        pp = dataclasses.replace(planner.parameters, check_points=c)
        pl = WheeledPendulumPlanner(pp, planner.compiled)
        parts = []
        for name in ("fig6_8", "realtime"):
            spec = SCENARIOS[name]
            r = run_receding(spec["waypoints"], pl, spec["options"])
            s = r.summary()
            worst = max(p.peak()[0] for p in r.plans) / tau_m
            parts.append(
                f"{name} plans {worst:.4f}, plant {s['max_torque_norm_Nm'] / tau_m:.4f}, "
                f"reached {s['reached_last_waypoint']}, solve median "
                f"{s['solve_time_median_ms']:.1f} ms"
            )
        print(f"  {label:24s} " + "; ".join(parts))


def realtime_ratio(planner: WheeledPendulumPlanner) -> None:
    print("\n-- receding horizon, real-time mode (Tc = 1.5 x median of the last 5 solve times, "
          "replanning every T = 0.5 s) --")
    spec = SCENARIOS["realtime"]
    start = time.perf_counter()
    r = run_receding(spec["waypoints"], planner, spec["options"])
    s = r.summary()
    delays = np.array([e.delay for e in r.events])
    late = sum(e.reason == "late" for e in r.events)
    print(
        f"{s['plans']} plans in {time.perf_counter() - start:.1f} s wall, {late} late, "
        f"reached: {s['reached_last_waypoint']} ({s['final_distance_m'] * 100:.1f} cm), "
        f"max |alpha| {s['max_abs_alpha_rad']:.4f} rad"
    )
    print(
        f"Tc / Tp: max {100 * s['Tc_over_Tp_max']:.2f} %, median "
        f"{100 * np.median(delays) / s['Tp_s']:.2f} % (target <= 1 %); solve time median "
        f"{s['solve_time_median_ms']:.1f} ms, max {s['solve_time_max_ms']:.1f} ms"
    )


def _do_mpc_plan(planner: WheeledPendulumPlanner, do_mpc, abs_v: str) -> dict[str, object]:
    """The Sec. 6.3 problem in do-mpc. ``abs_v``: ``"epigraph"`` (an extra input s >= |v| as
    two inequalities, cost s: exact at the optimum, like our split) or ``"smooth"``
    (sqrt(v^2 + eps^2) - eps, eps = 1 mm/s)."""
    pp = planner.parameters
    maps = planner.maps
    model = do_mpc.model.Model("continuous", "SX")
    names = ("theta", "thetadot", "alpha", "alphadot", "v", "xo", "yo")
    for n in names:
        model.set_variable("_x", n)
    for n in ("thetaddot", "alphaddot"):
        model.set_variable("_u", n)
    if abs_v == "epigraph":
        model.set_variable("_u", "s")

    def symbols():
        x = {n: model.x[n] for n in names}
        u = {n: model.u[n] for n in ("thetaddot", "alphaddot")}
        state = ca.vertcat(x["xo"], x["yo"], x["theta"], x["alpha"], x["alphadot"], x["v"],
                           x["thetadot"])
        return x, u, state, ca.vertcat(u["thetaddot"], u["alphaddot"])

    x, u, state, w = symbols()
    model.set_rhs("theta", x["thetadot"])
    model.set_rhs("thetadot", u["thetaddot"])
    model.set_rhs("alpha", x["alphadot"])
    model.set_rhs("alphadot", u["alphaddot"])
    model.set_rhs("v", maps.vdot(state, w))  # the same inverse-feedback model
    model.set_rhs("xo", x["v"] * ca.cos(x["theta"]))
    model.set_rhs("yo", x["v"] * ca.sin(x["theta"]))
    model.setup()
    x, u, state, w = symbols()  # after setup, expressions must use the model's own symbols
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = pp.N
    mpc.settings.t_step = pp.T
    mpc.settings.state_discretization = "collocation"
    mpc.settings.collocation_type = "radau"
    mpc.settings.collocation_deg = 3
    mpc.settings.collocation_ni = 1
    mpc.settings.store_full_solution = True
    mpc.settings.use_terminal_bounds = True
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0,
                                "ipopt.max_iter": 1000}
    # same cost, as do-mpc's sum of stage costs (a rectangle rule: times t_step)
    effort = pp.effort_weight * (u["thetaddot"] ** 2 + u["alphaddot"] ** 2)
    if abs_v == "epigraph":
        speed = model.u["s"]
        mpc.bounds["lower", "_u", "s"] = 0.0
        mpc.set_nl_cons("abs_v_upper", x["v"] - model.u["s"], ub=0.0)
        mpc.set_nl_cons("abs_v_lower", -x["v"] - model.u["s"], ub=0.0)
    else:
        speed = ca.sqrt(x["v"] ** 2 + 1e-6) - 1e-3
    mpc.set_objective(lterm=pp.T * (speed + effort), mterm=ca.DM(0))
    # same bounds: pitch, yaw rate, torque norm; at rest at the goal at the end
    mpc.bounds["lower", "_x", "alpha"] = -pp.alpha_max
    mpc.bounds["upper", "_x", "alpha"] = pp.alpha_max
    mpc.bounds["lower", "_x", "thetadot"] = -pp.thetadot_max
    mpc.bounds["upper", "_x", "thetadot"] = pp.thetadot_max
    mpc.set_nl_cons("torque", ca.sumsqr(maps.torque(state, w)), ub=pp.tau_max**2)
    for name, value in (("xo", GOAL[0]), ("yo", GOAL[1]), ("v", 0.0), ("alpha", 0.0),
                        ("alphadot", 0.0), ("thetadot", 0.0)):
        mpc.terminal_bounds["lower", name] = value
        mpc.terminal_bounds["upper", name] = value
    start = time.perf_counter()
    mpc.setup()
    setup = time.perf_counter() - start
    x0 = np.zeros((7, 1))
    mpc.x0 = x0
    mpc.set_initial_guess()
    start = time.perf_counter()
    mpc.make_step(x0)
    cold = time.perf_counter() - start
    stats = dict(mpc.solver_stats)
    opt = mpc.opt_x_num_unscaled
    # states at every collocation point of every element (Radau: tau = 0, roots..., 1)
    taus = [0.0, *ca.collocation_points(3, "radau")]
    tv = [(pp.T * (k + tau), float(opt["_x", k, 0, j, "v"]))
          for k in range(pp.N) for j, tau in enumerate(taus)]
    t_v, v_pts = np.array(tv).T
    end = (float(opt["_x", pp.N, 0, -1, "xo"]), float(opt["_x", pp.N, 0, -1, "yo"]))
    uk = np.array([[float(opt["_u", k, 0][i]) for i in range(2)] for k in range(pp.N)])
    # warm: the same problem again, from do-mpc's own solution and multipliers
    start = time.perf_counter()
    mpc.make_step(x0)
    warm = time.perf_counter() - start
    t_fine = np.linspace(0.0, pp.N * pp.T, 3001)
    idx = np.minimum((t_fine // pp.T).astype(int), pp.N - 1)
    cost = _plan_cost(t_fine, np.interp(t_fine, t_v, v_pts), uk[idx, 0], uk[idx, 1],
                      pp.effort_weight)
    return {"setup": setup, "cold": cold, "warm": warm, "status": stats["return_status"],
            "iterations": stats["iter_count"], "warm_status": mpc.solver_stats["return_status"],
            "warm_iterations": mpc.solver_stats["iter_count"], "cost": cost, "end": end,
            "size": mpc.opt_x.size}


def do_mpc_comparison(planner: WheeledPendulumPlanner, sinc: dict[str, float]) -> None:
    print("\n-- do-mpc (orthogonal collocation, Radau degree 3, 30 elements of 0.5 s) --")
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # optional-feature notices at import
            import do_mpc  # optional, benchmark only
        try:  # do-mpc's numpy calls on casadi objects print a long notice otherwise
            ca.GlobalOptions.setNumpyMode(-1)
        except AttributeError:
            pass
    except ImportError as exc:
        print(f"do-mpc not available ({exc}); `pip install do-mpc` to compare.")
        return
    print(f"do-mpc {do_mpc.__version__}; same model (vdot through the inverse feedback), "
          "horizon, bounds (pitch, yaw rate, |tau| <= 0.7 N m, terminal rest at the goal), cost")
    for abs_v in ("epigraph", "smooth"):
        r = _do_mpc_plan(planner, do_mpc, abs_v)
        print(
            f"|v| {abs_v:8s}: setup {1e3 * r['setup']:.0f} ms; cold {1e3 * r['cold']:.0f} ms "
            f"({r['iterations']} it, {r['status']}), ratio to sinc cold "
            f"{r['cold'] / sinc['cold']:.0f}x; warm re-solve {1e3 * r['warm']:.0f} ms "
            f"({r['warm_iterations']} it, {r['warm_status']}), ratio to sinc warm "
            f"{r['warm'] / sinc['warm']:.0f}x"
        )
        print(
            f"             plan cost {r['cost']:.4f} (sinc {sinc['cost']:.4f}), end point "
            f"({r['end'][0]:.4f}, {r['end'][1]:.4f}), {r['size']} NLP variables (sinc "
            f"{planner.transcription.nz})"
        )


class MultipleShooting:
    """The Sec. 6.3 problem by CasADi multiple shooting + IPOPT: the peer of issue 17.

    States ``x_k`` (the model's 7, :data:`~switchpot.nmpc.problems.IWP_STATE`) at the 31
    nodes, inputs ``w_k = (thetaddot, alphaddot)`` held over each of the 30 intervals (RK4, 4
    steps an interval, through the same inverse-feedback ``vdot``), speed slacks ``s_k >= |v_k|``
    at nodes 1..30; bounds at the nodes as ours (``|tau|^2 <= tau_m^2``, pitch, yaw rate),
    terminal rest at the goal (``v, alpha, alphadot, thetadot = 0``, position), cost
    ``T sum(s_k) + effort T sum(|w_k|^2)``: 307 variables. ``jit``: the NLP's functions
    compiled by CasADi's JIT (its default flags) before timing."""

    def __init__(self, planner: WheeledPendulumPlanner, *, jit: bool) -> None:
        pp = planner.parameters
        N, T = pp.N, pp.T
        self.N, self.T, self.pp = N, T, pp
        x, w = ca.SX.sym("x", 7), ca.SX.sym("w", 2)
        vdot = planner.maps.vdot(x, w)
        f = ca.Function("f", [x, w], [ca.vertcat(
            x[5] * ca.cos(x[2]), x[5] * ca.sin(x[2]), x[6], x[4], w[1], vdot, w[0])])
        h = T / 4
        xs = x
        for _ in range(4):
            k1 = f(xs, w)
            k2 = f(xs + h / 2 * k1, w)
            k3 = f(xs + h / 2 * k2, w)
            k4 = f(xs + h * k3, w)
            xs = xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        step = ca.Function("step", [x, w], [xs])
        #: the continuous dynamics and the inverse feedback, ``(x, w) -> (xdot, tau)``, and the
        #: RK4 step of one interval (what the acados peer is given and checked against)
        self.dynamics = ca.Function("iwp", [x, w], [f(x, w), planner.maps.torque(x, w)])
        self.step = step
        X = ca.SX.sym("X", 7, N + 1)
        W = ca.SX.sym("W", 2, N)
        S = ca.SX.sym("S", N)
        P = ca.SX.sym("P", 9)  # x0, goal
        g, lbg, ubg = [X[:, 0] - P[:7]], [0.0] * 7, [0.0] * 7
        for k in range(N):
            g.append(X[:, k + 1] - step(X[:, k], W[:, k]))
            lbg += [0.0] * 7
            ubg += [0.0] * 7
            tau = planner.maps.torque(X[:, k], W[:, k])
            g.append(ca.sumsqr(tau))
            lbg.append(-np.inf)
            ubg.append(pp.tau_max**2)
            g.append(ca.vertcat(X[5, k + 1] - S[k], -X[5, k + 1] - S[k]))
            lbg += [-np.inf, -np.inf]
            ubg += [0.0, 0.0]
        g.append(ca.vertcat(X[0, N] - P[7], X[1, N] - P[8], X[3:, N][[0, 1, 2, 3]]))
        lbg += [0.0] * 6
        ubg += [0.0] * 6
        cost = T * ca.sum1(S) + pp.effort_weight * T * ca.sumsqr(W)
        z = ca.vertcat(ca.vec(X), ca.vec(W), S)
        self.nz = int(z.numel())
        lbx = np.full((7, N + 1), -np.inf)
        ubx = np.full((7, N + 1), np.inf)
        lbx[3], ubx[3] = -pp.alpha_max, pp.alpha_max
        lbx[6], ubx[6] = -pp.thetadot_max, pp.thetadot_max
        self.lbx = np.concatenate([lbx.ravel(order="F"), np.full(2 * N, -np.inf), np.zeros(N)])
        self.ubx = np.concatenate([ubx.ravel(order="F"), np.full(2 * N, np.inf),
                                   np.full(N, np.inf)])
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        from switchpot.nmpc.transcription import COLD_OPTIONS, WARM_OPTIONS

        # CasADi's JIT as it comes (its shell compiler's default flags), its C files written in
        # a temporary folder
        extra = {"jit": True, "compiler": "shell"} if jit else {}
        nlp = {"x": z, "p": P, "f": cost, "g": ca.vertcat(*g)}
        with tempfile.TemporaryDirectory() as work, contextlib.chdir(work):
            self.cold = ca.nlpsol("ms_cold", "ipopt", nlp, {**COLD_OPTIONS, **extra})
            self.warm = ca.nlpsol("ms_warm", "ipopt", nlp,
                                  {**COLD_OPTIONS, **WARM_OPTIONS, **extra})
        self.planner = planner

    def guess(self, x0: np.ndarray, goal) -> np.ndarray:
        """Our cold guess (turn, then drive) at the nodes; positions from its speed."""
        gs = self.planner.initial_guess(x0, goal)
        N, T = self.N, self.T
        X = np.zeros((7, N + 1))
        X[2], X[3], X[5] = gs["theta"], gs["alpha"], gs["v"]
        X[6] = np.gradient(gs["theta"], T)
        X[4] = np.gradient(gs["alpha"], T)
        X[0] = x0[0] + np.concatenate([[0], np.cumsum(T * X[5, :-1] * np.cos(X[2, :-1]))])
        X[1] = x0[1] + np.concatenate([[0], np.cumsum(T * X[5, :-1] * np.sin(X[2, :-1]))])
        W = np.vstack([gs["thetaddot"][:-1], gs["alphaddot"][:-1]])
        return np.concatenate([X.ravel(order="F"), W.ravel(order="F"), np.abs(X[5, 1:])])

    def solve(self, x0, goal, guess, warm=None):
        args = {"x0": np.clip(guess, self.lbx, self.ubx), "p": np.r_[x0, goal], "lbx": self.lbx,
                "ubx": self.ubx, "lbg": self.lbg, "ubg": self.ubg}
        solver = self.cold
        if warm is not None:
            solver = self.warm
            args["lam_x0"], args["lam_g0"] = warm
        start = time.perf_counter()
        sol = solver(**args)
        elapsed = time.perf_counter() - start
        st = solver.stats()
        functions = sum(v for k, v in st.items() if k.startswith("t_wall_nlp_"))
        return {"z": np.array(sol["x"]).ravel(), "lam_x": np.array(sol["lam_x"]).ravel(),
                "lam_g": np.array(sol["lam_g"]).ravel(), "f": float(sol["f"]),
                "time": elapsed, "it": st["iter_count"], "status": st["return_status"],
                "functions": functions}

    def shifted(self, r: dict) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The solution moved one interval earlier (the 0.5 s re-plan), last node repeated."""
        N = self.N

        def shift(v: np.ndarray, width: int, count: int) -> np.ndarray:
            m = v.reshape(width, count, order="F")
            return np.hstack([m[:, 1:], m[:, -1:]]).ravel(order="F")

        z, lx = r["z"], r["lam_x"]
        nX = 7 * (N + 1)
        zs = np.concatenate([shift(z[:nX], 7, N + 1), shift(z[nX:nX + 2 * N], 2, N),
                             shift(z[nX + 2 * N:], 1, N)])
        lxs = np.concatenate([shift(lx[:nX], 7, N + 1), shift(lx[nX:nX + 2 * N], 2, N),
                              shift(lx[nX + 2 * N:], 1, N)])
        lg = r["lam_g"]
        body = lg[7:7 + 10 * N].reshape(10, N, order="F")
        lgs = np.concatenate([lg[:7], np.hstack([body[:, 1:], body[:, -1:]]).ravel(order="F"),
                              lg[7 + 10 * N:]])
        return zs, (lxs, lgs)

    def node_state(self, z: np.ndarray, k: int) -> np.ndarray:
        return z[7 * k:7 * (k + 1)].copy()


def _ours_sequence(
    planner: WheeledPendulumPlanner, n: int
) -> tuple[float, int, list, list, object]:
    plan = planner.plan()
    times, its, _ = _warm_sequence(planner, plan, n, peaks=False)
    return plan.result.solve_time, plan.result.iterations, times, its, plan


def _ms_sequence(ms: MultipleShooting, n: int) -> tuple[float, int, list, list, dict]:
    x0 = np.zeros(7)
    r = ms.solve(x0, GOAL, ms.guess(x0, GOAL))
    cold = r
    times, its = [], []
    for k in range(1, n + 1):
        x1 = ms.node_state(r["z"], 1)
        goal = (GOAL[0] + 0.03 * k, GOAL[1] + 0.015 * k)
        z, duals = ms.shifted(r)
        z[:7] = x1
        r = ms.solve(x1, goal, z, duals)
        times.append(r["time"])
        its.append(r["it"])
    return cold["time"], cold["it"], times, its, cold


#: where bench_nmpc finds the acados venv's Python (the peer runs there, see acados_peer.py)
ACADOS_PYTHON = "SWITCHPOT_ACADOS_PYTHON"
#: acados variants measured, name: (label, options over acados_peer.DEFAULTS); the first is the
#: main line (SQP, exact Hessian with projection, HPIPM, acados' default full steps), the rest
#: labelled extras
ACADOS_VARIANTS = {
    "sqp": ("acados SQP, exact Hess. + proj.", {}),
    "sqp_merit": ("  same, merit line search", {"globalization": "MERIT_BACKTRACKING"}),
    "sqp_tol4": ("  same, stationarity tol 1e-4", {"nlp_solver_tol_stat": 1e-4}),
    "rti": ("  SQP_RTI from the SQP plan", {"nlp_solver_type": "SQP_RTI"}),
}
#: variants whose cold solve starts from another's cold plan and multipliers (that solve
#: untimed): real-time iterations begin at a converged plan, then one SQP step a re-plan
ACADOS_INIT = {"rti": "sqp"}


def instruction_tape(fn: ca.Function) -> dict[str, object]:
    """An SX function as a version-neutral instruction list: operation names (``OP_SIN``, ...),
    work-vector indices, constants; ``benchmarks/acados_peer.py`` rebuilds it in another
    CasADi."""
    names = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}
    ops = []
    for k in range(fn.n_instructions()):
        name = names[fn.instruction_id(k)]
        const = float(fn.instruction_constant(k)) if name == "OP_CONST" else 0.0
        ops.append([name, list(fn.instruction_output(k)), list(fn.instruction_input(k)), const])
    return {"inputs": [fn.nnz_in(i) for i in range(fn.n_in())],
            "outputs": [fn.nnz_out(i) for i in range(fn.n_out())], "ops": ops}


class AcadosPeer:
    """The acados peer in its own venv: ``benchmarks/acados_peer.py`` in a subprocess of
    ``$SWITCHPOT_ACADOS_PYTHON``, given the multiple-shooting peer's dynamics as an instruction
    list and its cold guess; it builds (or loads) each variant's solver once, before timing.
    ``check`` is the largest difference between the rebuilt dynamics and ``ms.dynamics`` at 8
    random states and inputs."""

    def __init__(self, ms: MultipleShooting, python: str, variants) -> None:
        import json
        import pathlib
        import subprocess

        self.ms, self.json = ms, json
        pp = ms.pp
        rng = np.random.default_rng(17)
        points = np.hstack([rng.uniform(-1, 1, (8, 7)) * [1, 1, np.pi, 0.3, 2, 1, 2],
                            rng.uniform(-5, 5, (8, 2))])
        problem = {
            "tape": instruction_tape(ms.dynamics), "N": ms.N, "T": ms.T,
            "alpha_max": pp.alpha_max, "thetadot_max": pp.thetadot_max,
            "tau_max": pp.tau_max, "effort_weight": pp.effort_weight,
            "max_iter": 200, "tol": 1e-6, "variants": dict(variants), "points": points.tolist(),
        }
        self.log = tempfile.TemporaryFile("w+")
        script = pathlib.Path(__file__).with_name("acados_peer.py")
        start = time.perf_counter()
        self.proc = subprocess.Popen([python, str(script)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.log, text=True)
        ready = self._ask(problem)
        self.setup_s = time.perf_counter() - start
        self.builds, self.casadi = ready["builds"], ready["casadi"]
        self.wheel = ready["acados_wheel"]
        mine = np.array([np.concatenate([v.full().ravel() for v in ms.dynamics(p[:7], p[7:])])
                         for p in points])
        self.check = float(np.abs(np.array(ready["points"]) - mine).max())

    def _ask(self, request: dict) -> dict:
        self.proc.stdin.write(self.json.dumps(request) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            self.log.seek(0)
            raise RuntimeError("the acados peer stopped:\n" + self.log.read()[-3000:])
        return self.json.loads(line)

    def sequence(self, variant: str, n: int, *, shift_duals: bool = True,
                 diagnose: bool = False, init_with: str | None = None) -> dict:
        """The cold Table 6.1 plan from the multiple-shooting guess, then ``n`` warm re-plans
        as :func:`_ms_sequence` (goal sliding (3, 1.5) cm each)."""
        ms = self.ms
        x0 = np.zeros(7)
        z = np.clip(ms.guess(x0, GOAL), ms.lbx, ms.ubx)
        X = z[:7 * (ms.N + 1)].reshape(7, ms.N + 1, order="F")
        W = z[7 * (ms.N + 1):7 * (ms.N + 1) + 2 * ms.N].reshape(2, ms.N, order="F")
        U = np.vstack([W, np.abs(X[5, :-1])])
        return self._ask({"cmd": "sequence", "variant": variant, "n": n, "x0": x0.tolist(),
                          "goal": list(GOAL), "goal_step": [0.03, 0.015], "X": X.T.tolist(),
                          "U": U.T.tolist(), "shift_duals": shift_duals,
                          "diagnose": diagnose, "init_with": init_with})

    def accuracy(self, r: dict, x0, goal) -> dict[str, float]:
        """One acados plan against the multiple-shooting peer's discretisation: the largest
        defect ``|x_{k+1} - step(x_k, w_k)|``, the end point of the plan's inputs replayed by
        that RK4 from the start (distance to the goal [m]), the largest rest residual there,
        the plan's cost recomputed as the peer's (``T sum|v_k| + effort T sum|w_k|^2``) and its
        largest ``|tau|^2 / tau_m^2`` at the nodes."""
        ms = self.ms
        X, U = np.array(r["X"]), np.array(r["U"])
        defect = max(float(np.abs(ms.step(X[k], U[k, :2]).full().ravel() - X[k + 1]).max())
                     for k in range(ms.N))
        x = np.asarray(x0, float)
        for k in range(ms.N):
            x = ms.step(x, U[k, :2]).full().ravel()
        cost = ms.T * np.abs(X[1:, 5]).sum() + ms.pp.effort_weight * ms.T * (U[:, :2] ** 2).sum()
        tau = max(float(ca.sumsqr(ms.dynamics(X[k], U[k, :2])[1])) for k in range(ms.N))
        return {"defect": defect, "miss": float(np.hypot(x[0] - goal[0], x[1] - goal[1])),
                "rest": float(np.abs(x[3:]).max()), "cost": float(cost),
                "tau": tau / ms.pp.tau_max**2}

    def close(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self.proc.stdin.write('{"cmd": "quit"}\n')
            self.proc.stdin.close()
        self.proc.wait(timeout=30)
        self.log.close()


def _acados_sequence(peer: AcadosPeer, variant: str, n: int) -> tuple[float, int, list, list, dict]:
    r = peer.sequence(variant, n, init_with=ACADOS_INIT.get(variant))
    c = r["cold"]
    return c["time"], c["it"], [w["time"] for w in r["warm"]], [w["it"] for w in r["warm"]], r


def _start_acados(ms: MultipleShooting) -> AcadosPeer | None:
    python = os.environ.get(ACADOS_PYTHON)
    if not python:
        print(f"acados: not measured (set {ACADOS_PYTHON} to the Python of a venv with "
              "comma-deps-acados; `make bench-acados-venv` makes one in ../acados-venv)")
        return None
    try:
        peer = AcadosPeer(ms, python, {k: v[1] for k, v in ACADOS_VARIANTS.items()})
    except (OSError, RuntimeError, ValueError) as exc:
        print(f"acados: not measured, its peer did not start ({python}): {exc}")
        return None
    builds = ", ".join(f"{k} {'cached' if b['cached'] else 'built'} {b['build_s']:.1f} s"
                       for k, b in peer.builds.items())
    cache = os.path.dirname(next(iter(peer.builds.values()))["folder"])
    print(f"acados peer: comma-deps-acados {peer.wheel} (CasADi {peer.casadi}) in {python}; "
          f"setup {peer.setup_s:.1f} s ({builds}; cache {cache})")
    print(f"acados dynamics rebuilt from the multiple-shooting peer's instruction list "
          f"({ms.dynamics.n_instructions()} instructions): max |difference| of (xdot, tau) at 8 "
          f"random states and inputs {peer.check:.1e}")
    if peer.check > 1e-12:
        print("acados: not measured, its dynamics differ from the peers'")
        peer.close()
        return None
    return peer


def _acados_report(peer: AcadosPeer, last: dict, statuses: dict, ms_cost: float,
                   parts: dict) -> None:
    """Convergence counts and accuracy of every acados variant, beside multiple shooting."""
    names = {0: "ok", 2: "max iter", 3: "min step", 4: "QP failed"}
    for label, _ in ACADOS_VARIANTS.values():
        r = last[label]
        st = statuses[label]
        count = {}
        for code in st["warm"]:
            count[names.get(code, str(code))] = count.get(names.get(code, str(code)), 0) + 1
        a = peer.accuracy(r["cold"], np.zeros(7), GOAL)
        warm_acc = [peer.accuracy(w, w["X"][0], (GOAL[0] + 0.03 * k, GOAL[1] + 0.015 * k))
                    for k, w in enumerate(r["warm"], 1)]
        cold_ok = sum(c == 0 for c in st["cold"])
        # SQP_RTI's status 0 says only that its one QP was solved
        word = "QP solved" if "SQP_RTI" in label else "converged"
        print(f"{label.strip():32s} cold {cold_ok}/{len(st['cold'])} {word}; warm "
              f"{', '.join(f'{v} {k}' for k, v in sorted(count.items()))} (of {len(st['warm'])}); "
              f"warm iterations {min(w['it'] for w in r['warm'])}-"
              f"{max(w['it'] for w in r['warm'])} (last round)")
        print(f"    cold plan: cost {a['cost']:.7f} (multiple shooting SX {ms_cost:.7f}, relative "
              f"{(a['cost'] - ms_cost) / ms_cost:+.1e}), max |tau|^2/tau_m^2 {a['tau']:.6f}, "
              f"largest defect vs the peers' RK4 step {a['defect']:.1e}, its inputs replayed by "
              f"that RK4 end {1e3 * a['miss']:.2e} mm from the goal (rest residual "
              f"{a['rest']:.1e})")
        print(f"    warm plans: replayed end worst {1e3 * max(w['miss'] for w in warm_acc):.2e} mm "
              f"from their goals, worst defect {max(w['defect'] for w in warm_acc):.1e}, worst "
              f"|tau|^2/tau_m^2 {max(w['tau'] for w in warm_acc):.6f}; time in acados' own "
              f"clock {100 * parts[label]['own']:.0f} % of the wall time, of it linearisation "
              f"(RK4 + sensitivities + exact Hessian) {100 * parts[label]['lin']:.0f} %, QPs "
              f"{100 * parts[label]['qp']:.0f} %, {parts[label]['qp_iter']:.1f} HPIPM "
              "iterations per SQP iteration")


def solver_comparison(rounds: int = 5, warm_plans: int = 10) -> None:
    """Ours (dense, IPOPT), CasADi multiple shooting + IPOPT (SX, JIT) and, with
    ``$SWITCHPOT_ACADOS_PYTHON``, acados on the multiple-shooting problem, interleaved."""
    print("\n-- NLP solvers (issue 17): ours vs CasADi multiple shooting + IPOPT and acados, "
          "interleaved --")
    print(f"{rounds} rounds; each round: every solver once cold (Table 6.1 plan), then "
          f"{warm_plans} warm re-plans 0.5 s apart with the goal sliding (3, 1.5) cm each "
          "(ours: continuation guess, first inputs fixed, multipliers; multiple shooting: its "
          "solution shifted one interval, its multipliers)")
    dense = WheeledPendulumPlanner()
    compiled_note = ("compiled node-local functions, loaded from the disk cache"
                     if dense.transcription._dense.nlp.compiled else
                     "node-local functions in CasADi's VM (no compiler, or SWITCHPOT_NO_NATIVE)")
    ipopt = WheeledPendulumPlanner(dataclasses.replace(dense.parameters, solver="ipopt"),
                                   dense.compiled)
    t0 = time.perf_counter()
    ms_sx = MultipleShooting(dense, jit=False)
    t_sx = time.perf_counter() - t0
    t0 = time.perf_counter()
    ms_jit = MultipleShooting(dense, jit=True)
    t_jit = time.perf_counter() - t0
    print(f"build: multiple shooting SX {1e3 * t_sx:.0f} ms, with JIT {1e3 * t_jit:.0f} ms "
          f"(compiling every time: CasADi's JIT keeps nothing on disk); ours "
          f"{1e3 * dense.transcription.build_time:.0f} ms ({compiled_note})")
    solvers = {
        "ours, dense IP (default)": lambda: _ours_sequence(dense, warm_plans),
        "ours, IPOPT (solver='ipopt')": lambda: _ours_sequence(ipopt, warm_plans),
        "multiple shooting, IPOPT, SX": lambda: _ms_sequence(ms_sx, warm_plans),
        "multiple shooting, IPOPT, JIT": lambda: _ms_sequence(ms_jit, warm_plans),
    }
    acados = _start_acados(ms_sx)
    if acados is not None:
        for variant, (label, _) in ACADOS_VARIANTS.items():
            solvers[label] = functools.partial(_acados_sequence, acados, variant, warm_plans)
    for run in solvers.values():  # warm-up: first calls load libraries
        run()
    cold = {k: [] for k in solvers}
    warm = {k: [] for k in solvers}
    its = {}
    last = {}
    statuses = {label: {"cold": [], "warm": []} for label, _ in ACADOS_VARIANTS.values()}
    parts = {label: {"own": [], "lin": [], "qp": [], "qp_iter": []}
             for label, _ in ACADOS_VARIANTS.values()}
    loads = [os.getloadavg()[0]]
    for _ in range(rounds):
        for name, run in solvers.items():
            c, ci, ws, wi, first = run()
            cold[name].append(c)
            warm[name].append(statistics.median(ws))
            its[name] = (ci, statistics.median(wi))
            last[name] = first
            if name in statuses:
                statuses[name]["cold"].append(first["cold"]["status"])
                statuses[name]["warm"] += [w["status"] for w in first["warm"]]
                plans = [first["cold"], *first["warm"]]
                wall = sum(p["time"] for p in plans)
                own = sum(p["time_tot"] for p in plans)
                parts[name]["own"].append(own / wall)
                parts[name]["lin"].append(sum(p["parts"]["time_lin"] for p in plans) / own)
                parts[name]["qp"].append(sum(p["parts"]["time_qp"] for p in plans) / own)
                parts[name]["qp_iter"].append(sum(p["qp_iter"] for p in plans)
                                              / max(1, sum(p["it"] for p in plans)))
        loads.append(os.getloadavg()[0])
    ref = "multiple shooting, IPOPT, SX"
    ref_jit = "multiple shooting, IPOPT, JIT"
    print(f"{'solver':32s} {'vars':>5s} {'cold ms':>8s} {'it':>3s} {'warm ms':>8s} {'it':>5s} "
          f"{'cold x SX':>9s} {'warm x SX':>9s} {'cold x JIT':>10s} {'warm x JIT':>10s}")
    for name in solvers:
        nz = dense.transcription.nz if name.startswith("ours") else ms_sx.nz
        rc = statistics.median(b / a for a, b in zip(cold[name], cold[ref], strict=True))
        rw = statistics.median(b / a for a, b in zip(warm[name], warm[ref], strict=True))
        rcj = statistics.median(b / a for a, b in zip(cold[name], cold[ref_jit], strict=True))
        rwj = statistics.median(b / a for a, b in zip(warm[name], warm[ref_jit], strict=True))
        print(f"{name:32s} {nz:5d} {1e3 * statistics.median(cold[name]):8.1f} "
              f"{its[name][0]:3d} {1e3 * statistics.median(warm[name]):8.1f} {its[name][1]:5.1f} "
              f"{rc:9.2f} {rw:9.2f} {rcj:10.2f} {rwj:10.2f}")
    print("x SX / x JIT: how many times faster than that peer (median of per-round ratios); "
          "targets: cold <= 30 ms and >= 6x SX, warm <= 8 ms and >= 15x SX")
    print("1-min load average at the start and after each round: "
          + " ".join(f"{v:.2f}" for v in loads))
    if acados is not None:
        main_line = ACADOS_VARIANTS["sqp"][0]
        ours = "ours, dense IP (default)"
        rc = statistics.median(b / a for a, b in zip(cold[ours], cold[main_line], strict=True))
        rw = statistics.median(b / a for a, b in zip(warm[ours], warm[main_line], strict=True))
        print(f"ours (dense) against {main_line}: {rc:.2f}x faster cold, {rw:.2f}x warm "
              "(median of per-round ratios)")
        print("acados rows: solves that converged (status 0; SQP_RTI: its one QP solved), cold "
              "and warm, over the rounds: " + "; ".join(
                  f"{label.strip()} {sum(c == 0 for c in statuses[label]['cold'])}/"
                  f"{len(statuses[label]['cold'])}, {sum(c == 0 for c in statuses[label]['warm'])}/"
                  f"{len(statuses[label]['warm'])}" for label, _ in ACADOS_VARIANTS.values()))
    pd, pi = last["ours, dense IP (default)"], last["ours, IPOPT (solver='ipopt')"]
    end = np.array(pd.summary()["end_point"])
    print(f"same plan: cost dense {pd.result.cost:.7f}, IPOPT {pi.result.cost:.7f} (relative "
          f"{(pd.result.cost - pi.result.cost) / pi.result.cost:.1e}); end point "
          f"({end[0]:.6f}, {end[1]:.6f}); max |tau|/tau_m at the nodes "
          f"{pd.summary()['max_torque_norm_Nm'] / dense.parameters.tau_norm:.6f} vs "
          f"{pi.summary()['max_torque_norm_Nm'] / dense.parameters.tau_norm:.6f}")
    m = last[ref]
    print(f"multiple shooting plan cost {m['f']:.4f} (its own rectangle-rule cost; ours "
          f"{pd.result.cost:.4f}), {m['status']}")
    # where the time goes
    r = dense.plan().result
    t = r.solver_timing
    print(f"ours, dense, one cold solve {1e3 * r.solve_time:.1f} ms: derivatives "
          f"{1e3 * t['derivatives']:.1f} ms, line-search evaluations {1e3 * t['fg']:.1f} ms, "
          f"KKT assembly + LAPACK factorisations {1e3 * t['factorizations']:.1f} ms, the rest "
          f"(NumPy steps, Python) "
          f"{1e3 * (t['total'] - t['derivatives'] - t['fg'] - t['factorizations']):.1f} ms")
    r = ipopt.plan().result
    t = r.solver_timing
    print(f"ours, IPOPT, one cold solve {1e3 * r.solve_time:.1f} ms: IPOPT's own wall time "
          f"{1e3 * t['total']:.1f} ms, of which function evaluations {1e3 * t['functions']:.1f} "
          f"ms (the rest is IPOPT with MUMPS on the dense KKT)")
    m = ms_sx.solve(np.zeros(7), GOAL, ms_sx.guess(np.zeros(7), GOAL))
    mj = ms_jit.solve(np.zeros(7), GOAL, ms_jit.guess(np.zeros(7), GOAL))
    print(f"multiple shooting cold: SX {1e3 * m['time']:.1f} ms of which functions "
          f"{1e3 * m['functions']:.1f} ms; JIT {1e3 * mj['time']:.1f} ms of which functions "
          f"{1e3 * mj['functions']:.1f} ms")
    if acados is not None:
        print("acados (wall time around each solve, as for the others; acados' SQP stops at "
              "stationarity, equality, inequality and complementarity residuals <= 1e-6, "
              "unscaled, IPOPT at tol 1e-6 on its scaled error):")
        _acados_report(acados, last, statuses, float(last[ref]["f"]),
                       {k: {q: statistics.median(v) for q, v in d.items()}
                        for k, d in parts.items()})
        acados.close()


def main() -> None:
    header("nmpc: sinc-collocation NMPC of the IWP (Sec. 6.3, Table 6.1)")
    # other jobs on the machine inflate wall times: say how busy it was
    print("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    if os.environ.get("BENCH_NMPC_QUICK"):
        solver_comparison(rounds=3)
        return
    solver_comparison()
    planner = WheeledPendulumPlanner()
    sinc = sinc_solves(planner)
    realtime_ratio(planner)
    check_point_comparison(planner)
    do_mpc_comparison(planner, sinc)


if __name__ == "__main__":
    main()
