"""Switched-potential navigation of the default maze: real-time factor of the compiled loop
(one CasADi call per 0.15 s decision) against the same loop stepped in Python (numpy RK4, one
call of the compiled law and dynamics per RK4 stage). Same navigator, same decisions.

Run: ``python -m benchmarks.bench_switchpot``.
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import header
from switchpot.maps import default_maze
from switchpot.scenario import default_scenario
from switchpot.simulate import FastFunction
from switchpot.vehicles.unicycle import UnicycleNavigator


class SteppedLoop:
    """Drop-in for :class:`switchpot.simulate.ClosedLoop`: RK4 stepped in Python."""

    def __init__(self, compiled, controller, dt: float, steps: int):
        self.dt, self.steps, self.period = dt, steps, dt * steps
        self.f = FastFunction(compiled.dynamics)
        self.law = FastFunction(controller.law)
        self.energy = FastFunction(controller.lyapunov)

    def __call__(self, x0, theta):
        dt = self.dt
        X, TAU, MON = [], [], []
        x = np.asarray(x0, dtype=float)
        for _ in range(self.steps):
            u = self.law(x, theta)[0].ravel()
            V, _, K = self.energy(x, theta)
            X.append(x)
            TAU.append(u)
            MON.append([np.linalg.norm(u), K[0, 0], V[0, 0]])

            def rhs(state):
                return self.f(state, self.law(state, theta)[0].ravel())[0].ravel()

            k1 = self.f(x, u)[0].ravel()
            k2 = rhs(x + dt / 2 * k1)
            k3 = rhs(x + dt / 2 * k2)
            k4 = rhs(x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return np.array(X).T, np.array(TAU).T, np.array(MON).T, x


def _run(stepped: bool):
    from switchpot import codegen, models
    scenario = default_scenario()
    nav = UnicycleNavigator(codegen.compile(models.get("unicycle")), default_maze().scene)
    nav.prepare()
    if stepped:
        for kind in ("A", "B"):
            nav._loops[kind] = SteppedLoop(
                nav.model, nav.controllers[kind], nav.settings.dt, nav.settings.steps
            )
    return nav.run(scenario.start, scenario.goal)


def main() -> None:
    header("switchpot: default maze, compiled closed loop vs Python-stepped loop")
    start = time.perf_counter()
    compiled = _run(stepped=False)
    total = time.perf_counter() - start
    stepped = _run(stepped=True)
    np.testing.assert_allclose(stepped.x[-1], compiled.x[-1], rtol=1e-6, atol=1e-9)
    c = compiled.certificate
    print(
        f"simulated {compiled.t[-1]:.1f} s, {c.switches} switches, {len(compiled.segments)} "
        f"decisions, certificate holds: {c.holds}"
    )
    print(
        f"compiled loop : {compiled.wall_time * 1e3:8.1f} ms wall, real-time factor "
        f"{compiled.real_time_factor:7.0f} (target >= 1000); setup (compile, plan, chi_m) "
        f"{(total - compiled.wall_time) * 1e3:.0f} ms"
    )
    print(
        f"Python-stepped: {stepped.wall_time * 1e3:8.1f} ms wall, real-time factor "
        f"{stepped.real_time_factor:7.0f}"
    )
    print(f"ratio: {stepped.wall_time / compiled.wall_time:.1f}x faster compiled")


if __name__ == "__main__":
    main()
