"""Inverted wheeled pendulum (Ch. 4): real-time factor of the compiled position-control loop
(one CasADi call per 0.1 s decision, 20 RK4 steps of 5 ms inside) against the same loop stepped
in Python, and the time of the accessibility report (Sec. 4.3).

Baselines, measured in the same run with the same decisions:

* *Python RK4*: the same RK4 steps, one call of the compiled law and dynamics per RK4 stage
  from Python (zero-copy buffers), so the trajectories agree to rounding;
* *scipy solve_ivp*: each decision period integrated by ``solve_ivp`` (RK45, ``rtol=1e-8``,
  ``atol=1e-10``) on the compiled closed-loop vector field, sampled at the same instants.

Run: ``python -m benchmarks.bench_wheeled_pendulum``.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from benchmarks.common import best_time, header
from switchpot import models
from switchpot.models.analysis import accessibility_report
from switchpot.simulate import FastFunction
from switchpot.vehicles import wheeled_pendulum as iwp
from switchpot.vehicles.wheeled_pendulum import simulation as iwp_simulation

START = [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
ALPHA_M = math.radians(20)


class _SteppedLoop:
    """Drop-in for :class:`switchpot.simulate.ClosedLoop`: RK4 stepped in Python."""

    def __init__(self, dynamics: ca.Function, law: ca.Function, monitor: ca.Function,
                 dt: float, steps: int):
        self.dt, self.steps, self.period = dt, steps, dt * steps
        self.f, self.law, self.mon = FastFunction(dynamics), FastFunction(law), FastFunction(
            monitor
        )

    def __call__(self, x0, theta):
        dt, x = self.dt, np.asarray(x0, dtype=float)
        X, U, M = [], [], []
        for _ in range(self.steps):
            u = self.law(x, theta)[0].ravel()
            X.append(x)
            U.append(u)
            M.append(self.mon(x, u, theta)[0].ravel())

            def rhs(state):
                return self.f(state, self.law(state, theta)[0].ravel())[0].ravel()

            k1 = self.f(x, u)[0].ravel()
            k2 = rhs(x + dt / 2 * k1)
            k3 = rhs(x + dt / 2 * k2)
            k4 = rhs(x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return np.array(X).T, np.array(U).T, np.array(M).T, x


class _ScipyLoop(_SteppedLoop):
    """Drop-in loop integrating each period with ``scipy.integrate.solve_ivp`` (RK45)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.evaluations = 0

    def __call__(self, x0, theta):
        def rhs(_t, state):
            self.evaluations += 1
            return self.f(state, self.law(state, theta)[0].ravel())[0].ravel()

        times = self.dt * np.arange(self.steps + 1)
        sol = solve_ivp(rhs, (0.0, self.period), np.asarray(x0, dtype=float), method="RK45",
                        t_eval=times, rtol=1e-8, atol=1e-10)
        X = sol.y[:, :-1]
        U = np.column_stack([self.law(x, theta)[0].ravel() for x in X.T])
        M = np.column_stack([self.mon(x, u, theta)[0].ravel() for x, u in zip(X.T, U.T,
                                                                              strict=True)])
        return X, U, M, sol.y[:, -1]


def _run_with(loop_factory=None) -> iwp.PendulumRun:
    """The position run, with the compiled loop replaced by ``loop_factory`` if given."""
    if loop_factory is None:
        return iwp.simulate_position(START, (0.0, 0.0), 0.0, alpha_m=ALPHA_M)
    original = iwp_simulation._position_loop
    iwp_simulation._position_loop = loop_factory
    try:
        return iwp.simulate_position(START, (0.0, 0.0), 0.0, alpha_m=ALPHA_M)
    finally:
        iwp_simulation._position_loop = original


def _factory(cls, store: list):
    def make(compiled, plant_key, alpha_m, gains, dt, steps):
        plant = iwp.plant_dynamics(compiled, **dict(plant_key))
        law, monitor = iwp.position_law(compiled, alpha_m, gains)
        loop = cls(iwp.augmented_dynamics(plant), law, monitor, dt, steps)
        store.append(loop)
        return loop

    return make


def main() -> None:
    header("wheeled pendulum: position control, compiled loop vs Python-stepped loops")
    iwp.compiled_pendulum()  # compile (or load) once, outside the timings
    warm = _run_with()
    print(
        f"run: start {START[:3]}, target (0, 0), heading 0, alpha_m = 20 deg: "
        f"{warm.duration:.1f} s simulated in {round(warm.duration / 0.1)} decision periods "
        f"({len(warm.events)} events), "
        f"final error {math.hypot(*warm.x[-1, :2]) * 1e3:.2f} mm, "
        f"max |alpha| {math.degrees(warm.max_abs_alpha):.2f} deg"
    )
    compiled_s = best_time(lambda: _run_with(), repeat=5, min_time=0.5)
    stepped_store: list = []
    t0 = time.perf_counter()
    stepped = _run_with(_factory(_SteppedLoop, stepped_store))
    stepped_s = time.perf_counter() - t0
    scipy_store: list = []
    t0 = time.perf_counter()
    scipy_run = _run_with(_factory(_ScipyLoop, scipy_store))
    scipy_s = time.perf_counter() - t0
    n = min(len(stepped.t), len(warm.t))
    agree = float(np.abs(stepped.x[:n] - warm.x[:n]).max())
    scipy_err = math.hypot(*scipy_run.x[-1, :2])
    rtf = warm.duration / compiled_s
    print(f"{'loop':32s} {'wall':>10s} {'real-time factor':>17s} {'ratio':>8s}")
    print(f"{'compiled (CasADi, this package)':32s} {compiled_s * 1e3:8.1f} ms {rtf:17.0f} "
          f"{1.0:7.1f}x   (target >= 200)")
    print(f"{'Python RK4, CasADi per stage':32s} {stepped_s * 1e3:8.1f} ms "
          f"{stepped.duration / stepped_s:17.0f} {stepped_s / compiled_s:7.1f}x slower "
          f"(same trajectory to {agree:.1e})")
    evaluations = scipy_store[0].evaluations if scipy_store else 0
    print(f"{'scipy solve_ivp RK45, rtol 1e-8':32s} {scipy_s * 1e3:8.1f} ms "
          f"{scipy_run.duration / scipy_s:17.0f} {scipy_s / compiled_s:7.1f}x slower "
          f"({evaluations} rhs calls, final error {scipy_err * 1e3:.2f} mm)")
    # velocity and maze runs for scale
    vel = iwp.simulate_velocity([0, 0, 0, math.radians(10), 0, 1.0, 0], 0.0, math.pi / 6,
                                alpha_m=ALPHA_M)
    vel_s = best_time(lambda: iwp.simulate_velocity(
        [0, 0, 0, math.radians(10), 0, 1.0, 0], 0.0, math.pi / 6, alpha_m=ALPHA_M),
        repeat=5, min_time=0.3)
    print(f"velocity stop run (Fig. 4.3): {vel.duration:.0f} s simulated in {vel_s * 1e3:.1f} ms,"
          f" real-time factor {vel.duration / vel_s:.0f}")
    # accessibility report: derivation of the drift included (a fresh model each time)
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        report = accessibility_report(models.get("wheeled_pendulum"))
        times.append(time.perf_counter() - t0)
    print(f"accessibility report (Sec. 4.3): {min(times):.2f} s (best of 2, drift derivation "
          f"included): r = {report.r}, K = {report.K}, closure(G1) = "
          f"{report.dim_G_closure[-1]}, largest linearisable {report.largest_linearisable}")


if __name__ == "__main__":
    main()
