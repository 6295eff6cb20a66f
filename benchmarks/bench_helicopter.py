"""Hover-mode helicopter (Ch. 5): real-time factor of the compiled full-path runs against the
same loops stepped from Python, and the cost of one LLC / HLC solve.

Run: ``python -m benchmarks.bench_helicopter``. Every ratio is against a baseline measured in the
same run on the same machine:

* continuous: the compiled loop (one CasADi call per HLC period, ``mapaccum`` over the RK4
  steps) against (a) the same RK4 loop stepped in Python, one call of the compiled controller
  and of the dynamics per RK4 stage, and (b) ``scipy.integrate.solve_ivp`` (RK45, ``rtol 1e-8``)
  on the same closed-loop right-hand side, restarted at every HLC period;
* sampled: the compiled loop (HLC once, LLC 10 times, 30 RK4 steps per call, all unrolled in
  SX) against the same schedule stepped in Python;
* LLC / HLC: one solve from Python, and per solve inside a compiled graph (``Function.map`` over
  1000 states), against ``scipy.optimize.least_squares`` (method ``lm``, CasADi Jacobian) on the
  same torque-inversion least squares.

Baselines cover the first ``BASELINE_SECONDS`` of the path (their cost per simulated second is
constant); the trajectories are compared to show they are the same computation.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from benchmarks.common import best_time, header
from switchpot import codegen, models
from switchpot.vehicles.helicopter import (
    controller_for,
    default_path_problem,
    fly_path,
    plan_heli_path,
)
from switchpot.vehicles.helicopter.control import NX_AUG

BASELINE_SECONDS = 15.0
TARGET_RTF = 20.0


def _start(ctrl, path) -> tuple[np.ndarray, np.ndarray]:
    trim = ctrl.trim
    yaw = float(path.headings[0])
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ trim.R
    x0 = np.concatenate([path.start_ned, np.zeros(3), R.ravel(order="F"), np.zeros(3), [yaw]])
    theta = np.array([*path.centres_ned[0], path.radii[0], path.headings[0]])
    return x0, theta


def python_continuous(ctrl, x0, theta, seconds: float) -> np.ndarray:
    """Baseline (a): the continuous RK4 loop with one Python-side call per RK4 stage."""
    P = ctrl.params
    f, k = ctrl._dynamics_aug, ctrl.continuous_controller
    dt = P.dt

    def rhs(x):
        return np.asarray(f(x, k(x, theta))).ravel()

    x = x0.copy()
    for _ in range(int(round(seconds / dt))):
        k1 = rhs(x)
        k2 = rhs(x + dt / 2 * k1)
        k3 = rhs(x + dt / 2 * k2)
        k4 = rhs(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def scipy_continuous(ctrl, x0, theta, seconds: float) -> tuple[np.ndarray, int]:
    """Baseline (b): solve_ivp (RK45) on the same closed loop, restarted every HLC period."""
    f, k = ctrl._dynamics_aug, ctrl.continuous_controller
    x, evaluations = x0.copy(), 0
    period = ctrl.params.dTh
    for _ in range(int(round(seconds / period))):
        sol = solve_ivp(
            lambda _t, y: np.asarray(f(y, k(y, theta))).ravel(),
            (0.0, period),
            x,
            rtol=1e-8,
            atol=1e-10,
        )
        x, evaluations = sol.y[:, -1], evaluations + sol.nfev
    return x, evaluations


def python_sampled(ctrl, x0, theta, seconds: float) -> np.ndarray:
    """Baseline: the sampled schedule (HLC every dTh, LLC every dTl, RK4 every dt) in Python."""
    P = ctrl.params
    dyn, hlc, llc = ctrl.compiled.dynamics, ctrl.hlc, ctrl.llc
    dt = P.dt
    x = x0.copy()
    for _ in range(int(round(seconds / P.dTh))):
        R_r0, u_ss, phi_dot, f_d = (np.asarray(o) for o in hlc(x[0:3], x[3:6], x[18], theta)[:4])
        n = -f_d.ravel() / np.linalg.norm(f_d)
        N = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
        phi0, phi_dot = x[18], phi_dot.item()
        for _ in range(P.llc_per_hlc):
            turn = x[18] - phi0
            R_r = (np.eye(3) + math.sin(turn) * N + (1 - math.cos(turn)) * N @ N) @ R_r0
            u = np.asarray(llc(x[0:18], R_r, u_ss)[0]).ravel()
            for _ in range(P.steps_per_llc):

                def rhs(y, u=u, phi_dot=phi_dot):
                    return np.append(np.asarray(dyn(y[0:18], u)).ravel(), phi_dot)

                k1 = rhs(x)
                k2 = rhs(x + dt / 2 * k1)
                k3 = rhs(x + dt / 2 * k2)
                k4 = rhs(x + dt * k3)
                x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def compiled_first(ctrl, x0, theta, seconds: float, sampled: bool) -> np.ndarray:
    loop = ctrl.sampled_loop if sampled else ctrl.continuous_loop.function
    x = x0.copy()
    for _ in range(int(round(seconds / ctrl.params.dTh))):
        x = np.asarray(loop(x, theta)[-1]).ravel()
    return x


def real_time_factors(ctrl, path) -> None:
    print(
        f"\nfull path: {len(path)} bubbles, {path.chain.length():.1f} m; RK4 dt = "
        f"{ctrl.params.dt} s, LLC every {ctrl.params.dTl} s, HLC every {ctrl.params.dTh} s"
    )
    print(f"{'mode':12s} {'compiled':>24s} {'baseline':>34s} {'speed-up':>9s}")
    x0, theta = _start(ctrl, path)
    for sampled in (False, True):
        mode = "sampled" if sampled else "continuous"
        fly_path(ctrl, path, sampled=sampled)  # build and warm the compiled loop
        walls, run = [], None
        for _ in range(3):
            run = fly_path(ctrl, path, sampled=sampled)
            walls.append(run.wall_time)
        wall = min(walls)
        rtf = run.t[-1] / wall
        ok = "meets" if rtf >= TARGET_RTF else "MISSES"
        reference = compiled_first(ctrl, x0, theta, BASELINE_SECONDS, sampled)
        start = time.perf_counter()
        if sampled:
            x_py = python_sampled(ctrl, x0, theta, BASELINE_SECONDS)
        else:
            x_py = python_continuous(ctrl, x0, theta, BASELINE_SECONDS)
        t_py = time.perf_counter() - start
        rtf_py = BASELINE_SECONDS / t_py
        print(
            f"{mode:12s} {run.t[-1]:6.1f} s in {wall:5.2f} s: RTF {rtf:6.0f}   "
            f"Python-stepped RTF {rtf_py:6.1f} (|dx| {np.abs(x_py - reference).max():.1e})"
            f" {rtf / rtf_py:8.1f}x   target RTF >= {TARGET_RTF:.0f}: {ok}"
        )
        if not sampled:
            # The same compiled loop with a coarser RK4 step (dTl): solve_ivp's adaptive steps
            # show how smooth the continuous closed loop is.
            coarse = controller_for(ctrl.compiled, dataclasses.replace(ctrl.params, dt=0.03))
            fly_path(coarse, path)
            run_c = min((fly_path(coarse, path) for _ in range(3)), key=lambda r: r.wall_time)
            j = int(round(BASELINE_SECONDS / ctrl.params.dt))
            jc = int(round(BASELINE_SECONDS / 0.03))
            print(
                f"{'  dt = 0.03':12s} {run_c.t[-1]:6.1f} s in {run_c.wall_time:5.2f} s: RTF "
                f"{run_c.real_time_factor:6.0f}   (|dx| vs dt = 0.01 at {BASELINE_SECONDS:.0f} s: "
                f"{np.abs(run_c.X[jc] - run.X[j]).max():.1e})"
            )
            start = time.perf_counter()
            x_ivp, nfev = scipy_continuous(ctrl, x0, theta, BASELINE_SECONDS)
            t_ivp = time.perf_counter() - start
            rtf_ivp = BASELINE_SECONDS / t_ivp
            print(
                f"{'':12s} {'':24s} solve_ivp RK45 RTF {rtf_ivp:6.1f} ({nfev} evaluations, "
                f"|dx| {np.abs(x_ivp - reference).max():.1e}) {rtf / rtf_ivp:5.1f}x "
                f"(dt = 0.03: {run_c.real_time_factor / rtf_ivp:.1f}x)"
            )


def solve_times(ctrl) -> None:
    trim = ctrl.trim
    rng = np.random.default_rng(5)
    states, refs = [], []
    for _ in range(1000):
        axis = rng.normal(size=3)
        R = (
            trim.R
            @ Rotation.from_rotvec(math.radians(2.0) * axis / np.linalg.norm(axis)).as_matrix()
        )
        states.append(
            np.concatenate(
                [
                    rng.normal(size=3),
                    rng.normal(scale=0.05, size=3),
                    R.ravel(order="F"),
                    rng.normal(scale=0.05, size=3),
                ]
            )
        )
        refs.append(trim.R.ravel(order="F"))
    X = np.array(states).T
    x, R_r, u_ss = X[:, 0], trim.R, trim.inputs
    llc, hlc = ctrl.llc, ctrl.hlc
    t_llc_py = best_time(lambda: llc(x, R_r, u_ss))
    batch = llc.map(X.shape[1])
    Rr_batch = np.tile(trim.R, (1, X.shape[1]))
    U_batch = np.tile(u_ss[:, None], (1, X.shape[1]))
    t_llc_graph = best_time(lambda: batch(X, Rr_batch, U_batch), repeat=3) / X.shape[1]
    theta = np.array([0.0, 0.0, 0.0, 2.0, 0.1])
    t_hlc_py = best_time(lambda: hlc(x[0:3], x[3:6], 0.0, theta))
    hbatch = hlc.map(X.shape[1])
    t_hlc_graph = (
        best_time(
            lambda: hbatch(
                X[0:3], X[3:6], np.zeros((1, X.shape[1])), np.tile(theta[:, None], (1, X.shape[1]))
            ),
            repeat=3,
        )
        / X.shape[1]
    )
    # Baseline solver: scipy's Levenberg-Marquardt on the same least squares (CasADi Jacobian).
    tau = np.asarray(ctrl.attitude_law(x[6:15], x[15:18], R_r)[0]).ravel()
    w = ctrl.params.llc_thrust_weight
    u = ca.SX.sym("u", 4)
    r = ca.vertcat(ctrl.compiled.body_torque(u) - tau, w * (u[0] - u_ss[0]))
    rj = ca.Function("rj", [u], [r, ca.jacobian(r, u)])

    def fun(z):
        return np.asarray(rj(z)[0]).ravel()

    def jac(z):
        return np.asarray(rj(z)[1])

    sol = least_squares(fun, u_ss, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    t_scipy = best_time(
        lambda: least_squares(fun, u_ss, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15),
        repeat=3,
    )
    u_ours, res = llc(x, R_r, u_ss)[0], llc(x, R_r, u_ss)[3]
    print(
        f"\nLLC (attitude law + unrolled LM, {ctrl.params.llc_iterations} iterations) and HLC "
        f"(2-unknown Newton, {ctrl.params.hlc_iterations} iterations, Rodrigues, yaw)"
    )
    print(f"  LLC one call from Python      {t_llc_py * 1e6:8.1f} us")
    print(f"  LLC per solve in a graph      {t_llc_graph * 1e6:8.2f} us   (map over 1000 states)")
    print(
        f"  scipy least_squares (lm)      {t_scipy * 1e6:8.1f} us   ({sol.nfev} evaluations)"
        f"  -> {t_scipy / t_llc_graph:5.0f}x the in-graph LLC"
    )
    print(
        f"  |u_ours - u_scipy| = {np.abs(np.asarray(u_ours).ravel() - sol.x).max():.1e}, "
        f"our torque residual {float(res):.1e} N m"
    )
    print(f"  HLC one call from Python      {t_hlc_py * 1e6:8.1f} us")
    print(f"  HLC per solve in a graph      {t_hlc_graph * 1e6:8.2f} us")


def main() -> None:
    header("helicopter: compiled two-time-scale control vs Python-stepped loops")
    ctrl = controller_for(codegen.compile(models.get("helicopter")))
    scene, start, goal = default_path_problem()
    path = plan_heli_path(scene, start, goal, goal_yaw=math.radians(10.0))
    assert NX_AUG == 19
    real_time_factors(ctrl, path)
    solve_times(ctrl)


if __name__ == "__main__":
    main()
