"""The generic vehicle NMPC (``switchpot.nmpc.vehicle``) on the dynamic unicycle: cold and warm
IPOPT solves (N = 30), against do-mpc (orthogonal collocation) on the same problem: the same
compiled dynamics (wheel torques in, ``x = [xc, yc, theta, v, thetadot]``), horizon,
``|tau|_2 <= 0.7 N m``, rest to rest at the goal pose, effort cost ``int |tau|^2 / 0.7^2 dt``.

Run: ``python -m benchmarks.bench_vehicle_nmpc`` (also writes
``benchmarks/results/bench_vehicle_nmpc.txt``). do-mpc is imported lazily (``pip install
do-mpc``); without it that section says so and the rest still runs. Every ratio is measured in
the same run on the same machine, the two planners interleaved round by round.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

from benchmarks.common import header
from switchpot import codegen, models
from switchpot.nmpc.vehicle import VehiclePlanner, VehiclePlanParameters

TAU_MAX = 0.7
GOAL = (1.5, 1.0, math.pi / 2)
#: (label, sample spacing T [s]): a horizon where the torque bound is inactive, and one where
#: the plan needs all of it
PROBLEMS = (("Tp = 6 s (bound inactive)", 0.2), ("Tp = 3.9 s (bound active)", 0.13))
ROUNDS = 7


def _fine_cost(t: np.ndarray, tau: np.ndarray) -> float:
    """The common yardstick: ``int |tau|^2 / tau_max^2 dt`` (trapezoid on a fine grid)."""
    return float(np.trapezoid((tau**2).sum(axis=1) / TAU_MAX**2, t))


def sinc_planner(compiled, T: float, check_points: int = 1) -> VehiclePlanner:
    return VehiclePlanner(
        compiled, VehiclePlanParameters(u_max=TAU_MAX, T=T, check_points=check_points)
    )


def warm_sequence(planner: VehiclePlanner, first, n: int = 20) -> tuple[list[float], list[int]]:
    """Re-plans from the previous solution (primal and dual), the goal sliding 2 cm a time."""
    times, iterations = [], []
    previous = first
    for k in range(1, n + 1):
        goal = (GOAL[0] + 0.02 * k, GOAL[1] - 0.01 * k, GOAL[2])
        plan = planner.plan(goal=goal, warm=previous)
        assert plan.success, plan.status
        times.append(plan.solve_time)
        iterations.append(plan.iterations)
        previous = plan
    return times, iterations


def do_mpc_problem(compiled, T: float, do_mpc):
    """The same problem in do-mpc: Radau collocation of degree 3, 30 elements of ``T``."""
    model = do_mpc.model.Model("continuous", "SX")
    for name in compiled.state_names:
        model.set_variable("_x", name)
    for name in compiled.input_names:
        model.set_variable("_u", name)
    x = ca.vertcat(*[model.x[n] for n in compiled.state_names])
    u = ca.vertcat(*[model.u[n] for n in compiled.input_names])
    xdot = compiled.dynamics(x, u)  # the same compiled model
    for i, name in enumerate(compiled.state_names):
        model.set_rhs(name, xdot[i])
    model.setup()
    u = ca.vertcat(*[model.u[n] for n in compiled.input_names])
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = 30
    mpc.settings.t_step = T
    mpc.settings.state_discretization = "collocation"
    mpc.settings.collocation_type = "radau"
    mpc.settings.collocation_deg = 3
    mpc.settings.collocation_ni = 1
    mpc.settings.store_full_solution = True
    mpc.settings.use_terminal_bounds = True
    mpc.settings.nlpsol_opts = {
        "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0, "ipopt.max_iter": 1000,
    }  # fmt: skip
    # the same cost as a sum of stage costs (a rectangle rule: times t_step), no input-rate term
    mpc.set_objective(lterm=T * ca.sumsqr(u) / TAU_MAX**2, mterm=ca.DM(0))
    mpc.set_rterm(**{name: 0.0 for name in compiled.input_names})
    mpc.set_nl_cons("torque", ca.sumsqr(u), ub=TAU_MAX**2)
    ends = dict(zip(("xc", "yc", "theta"), GOAL, strict=True)) | {"v": 0.0, "thetadot": 0.0}
    for name, value in ends.items():
        mpc.terminal_bounds["lower", name] = value
        mpc.terminal_bounds["upper", name] = value
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        mpc.setup()
    return mpc, time.perf_counter() - start


def do_mpc_solve(mpc, T: float) -> dict[str, object]:
    """One cold solve (do-mpc's own initial guess) and one warm re-solve of the same problem."""
    x0 = np.zeros((5, 1))
    mpc.reset_history()
    mpc.x0 = x0
    mpc.set_initial_guess()  # forget the last solution: every collocation point at x0, u = 0
    start = time.perf_counter()
    mpc.make_step(x0)
    cold = time.perf_counter() - start
    stats = dict(mpc.solver_stats)
    opt = mpc.opt_x_num_unscaled
    tau = np.array([[float(opt["_u", k, 0][i]) for i in range(2)] for k in range(30)])
    end = [float(opt["_x", 30, 0, -1, n]) for n in ("xc", "yc", "theta")]
    start = time.perf_counter()
    mpc.make_step(x0)
    warm = time.perf_counter() - start
    t = np.linspace(0.0, 30 * T, 3001)
    idx = np.minimum((t // T).astype(int), 29)
    return {
        "cold": cold, "warm": warm, "status": stats["return_status"],
        "iterations": stats["iter_count"], "warm_iterations": mpc.solver_stats["iter_count"],
        "warm_status": mpc.solver_stats["return_status"], "end": end,
        "cost": _fine_cost(t, tau[idx]), "peak": float(np.linalg.norm(tau, axis=1).max()),
        "size": int(mpc.opt_x.size),
    }  # fmt: skip


def main() -> None:
    lines: list[str] = []

    def say(text: str = "") -> None:
        print(text)
        lines.append(text)

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        header("vehicle nmpc: the generic sinc NMPC on the dynamic unicycle vs do-mpc")
    for line in buffer.getvalue().splitlines():
        say(line)
    say("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    say(
        f"problem: unicycle (Table 3.1) from rest at the origin to rest at {GOAL[0]}, {GOAL[1]}, "
        f"pi/2; |tau|_2 <= {TAU_MAX} N m; cost int |tau|^2 / tau_max^2 dt; N = 30"
    )
    compiled = codegen.compile(models.get("unicycle"))
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc  # optional, benchmark only
        with contextlib.suppress(AttributeError):
            ca.GlobalOptions.setNumpyMode(-1)  # do-mpc's numpy calls on casadi objects
    except ImportError as exc:
        do_mpc = None
        say(f"do-mpc not available ({exc}); `pip install do-mpc` to compare.")
    for label, T in PROBLEMS:
        say(f"\n-- {label}: T = {T} s --")
        start = time.perf_counter()
        planner = sinc_planner(compiled, T)
        build = time.perf_counter() - start
        node_only = sinc_planner(compiled, T, check_points=0)
        mpc = setup = None
        if do_mpc is not None:
            mpc, setup = do_mpc_problem(compiled, T, do_mpc)
        sinc_cold, sinc_wall, node_cold, dm_cold, dm_warm, ratios = [], [], [], [], [], []
        dm = None
        for _ in range(ROUNDS):  # interleaved: a busy machine biases the ratios less
            t0 = time.perf_counter()
            plan = planner.plan(goal=GOAL)
            sinc_wall.append(time.perf_counter() - t0)
            sinc_cold.append(plan.solve_time)
            node_cold.append(node_only.plan(goal=GOAL).solve_time)
            if mpc is not None:
                dm = do_mpc_solve(mpc, T)
                dm_cold.append(dm["cold"])
                dm_warm.append(dm["warm"])
                ratios.append(dm["cold"] / plan.solve_time)
        warm_times, warm_its = warm_sequence(planner, plan)
        t = np.linspace(plan.t_start, plan.t_end, 3001)
        norm = plan.check("input_norm")
        say(f"sinc: NLP built once in {1e3 * build:.0f} ms ({planner.transcription.nz} variables)")
        say(
            f"sinc cold solve (1 check point):  {1e3 * statistics.median(sinc_cold):7.1f} ms "
            f"median of {ROUNDS} ({plan.iterations} iterations, {plan.status}; plan() "
            f"{1e3 * statistics.median(sinc_wall):.1f} ms with its guess; target <= 100 ms)"
        )
        say(
            f"sinc cold solve (nodes only):     {1e3 * statistics.median(node_cold):7.1f} ms median"
        )
        say(
            f"sinc warm re-plan (goal slides 2 cm): {1e3 * statistics.median(warm_times):7.1f} ms "
            f"median, {1e3 * max(warm_times):.1f} ms max over 20 "
            f"({statistics.median(warm_its):.0f} iterations median)"
        )
        say(
            f"sinc plan: cost {_fine_cost(t - plan.t_start, plan.dense_inputs(t)):.4f}, "
            f"|tau|_2 {norm.at_nodes:.4f} at the nodes, {norm.value:.4f} on the whole plan, "
            f"holds {plan.holds}"
        )
        if mpc is not None:
            say(
                f"do-mpc {do_mpc.__version__} (Radau 3, 30 elements): setup {1e3 * setup:.0f} ms; "
                f"cold {1e3 * statistics.median(dm_cold):.1f} ms median ({dm['iterations']} it, "
                f"{dm['status']}); warm re-solve {1e3 * statistics.median(dm_warm):.1f} ms "
                f"({dm['warm_iterations']} it, {dm['warm_status']}); {dm['size']} NLP variables"
            )
            say(
                f"do-mpc plan: cost {dm['cost']:.4f}, |tau|_2 max {dm['peak']:.4f} (held inputs), "
                f"end ({dm['end'][0]:.4f}, {dm['end'][1]:.4f}, {dm['end'][2]:.4f})"
            )
            say(
                f"ratio do-mpc / sinc, cold (median of per-round ratios): "
                f"{statistics.median(ratios):.1f}x (target >= 5x); warm: "
                f"{statistics.median(dm_warm) / statistics.median(warm_times):.1f}x"
            )
    say("load average at the end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    folder = Path(__file__).resolve().parent / "results"
    folder.mkdir(exist_ok=True)
    (folder / "bench_vehicle_nmpc.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
