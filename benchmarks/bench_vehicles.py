"""Bring your own vehicle: the generic navigator (switchpot.navigation) on the unicycle against the
unicycle's own navigator, and on the tricycle, in the default maze.

Both unicycle navigators run the same decisions (the generic one built from
``planar_vehicle(unicycle)``, the other :class:`UnicycleNavigator`); the tricycle is navigated
with its wing's profile. Runs are interleaved (A, B, A, B, ...) after a warm-up; the medians of
the switching loop's wall time (plan and ``chi_m`` excluded: they are timed apart as setup).
Targets (issue 13): the generic navigator on the unicycle no slower than the unicycle's own;
the tricycle's real-time factor >= 500.

Run: ``python -m benchmarks.bench_vehicles``; writes ``benchmarks/results/bench_vehicles.txt``.
"""

from __future__ import annotations

import math
import os
import statistics
import time
from pathlib import Path

import numpy as np

from benchmarks.common import header, machine


def _navigators():
    from switchpot import codegen, models
    from switchpot.maps import default_maze
    from switchpot.navigation import Navigator, planar_vehicle
    from switchpot.vehicles.tricycle import TRICYCLE_CONTROL, TRICYCLE_SETTINGS, tricycle_vehicle
    from switchpot.vehicles.unicycle import UnicycleNavigator

    maze = default_maze()
    unicycle = codegen.compile(models.get("unicycle"))
    out = {}
    for name, build in (
        ("unicycle (UnicycleNavigator)", lambda: UnicycleNavigator(unicycle, maze.scene)),
        ("unicycle (generic Navigator)", lambda: Navigator(planar_vehicle(unicycle), maze.scene)),
        (
            "tricycle (generic Navigator)",
            lambda: Navigator(tricycle_vehicle(), maze.scene, TRICYCLE_CONTROL, TRICYCLE_SETTINGS),
        ),
    ):
        started = time.perf_counter()
        navigator = build()
        navigator.prepare()
        out[name] = (navigator, time.perf_counter() - started)
    start, goal = [*maze.start, 0.0], [*maze.goal, math.pi / 2]
    return out, start, goal


def main(rounds: int = 7) -> None:
    lines: list[str] = []

    def say(text: str) -> None:
        print(text)
        lines.append(text)

    header("bring your own vehicle: generic navigator, default maze")
    lines.append(f"machine: {machine()}")
    navigators, start, goal = _navigators()
    plans = {name: nav.plan(start[:2], goal[:2]) for name, (nav, _) in navigators.items()}
    walls: dict[str, list[float]] = {name: [] for name in navigators}
    results = {}
    for name, (nav, _) in navigators.items():  # warm-up (first calls allocate buffers)
        results[name] = nav.run(start, goal, plan=plans[name])
    for _ in range(rounds):
        for name, (nav, _) in navigators.items():
            result = nav.run(start, goal, plan=plans[name])
            walls[name].append(result.wall_time)
    a, b = results["unicycle (UnicycleNavigator)"], results["unicycle (generic Navigator)"]
    same = np.array_equal(a.x, b.x)
    for name, (_, setup) in navigators.items():
        r, wall = results[name], statistics.median(walls[name])
        c = r.certificate
        say(
            f"{name:30s} simulated {r.t[-1]:6.1f} s, {c.switches:3d} switches, holds {c.holds}; "
            f"loop {1e3 * wall:6.1f} ms median of {rounds} (min {1e3 * min(walls[name]):.1f}), "
            f"real-time factor {r.t[-1] / wall:5.0f}; setup (compile, chi_m) {setup:.2f} s"
        )
    uni_own = statistics.median(walls["unicycle (UnicycleNavigator)"])
    uni_generic = statistics.median(walls["unicycle (generic Navigator)"])
    tri = statistics.median(walls["tricycle (generic Navigator)"])
    say(f"unicycle runs identical bit for bit: {same}")
    say(
        f"ratio generic / own on the unicycle: {uni_generic / uni_own:.3f} (target <= 1; the "
        "same code, so this is the noise of the machine)"
    )
    tri_rtf = results["tricycle (generic Navigator)"].t[-1] / tri
    say(
        f"tricycle real-time factor {tri_rtf:.0f} (target >= 500); per decision "
        f"{1e6 * tri / len(results['tricycle (generic Navigator)'].segments):.0f} us against the "
        f"unicycle's {1e6 * uni_own / len(a.segments):.0f} us"
    )
    say("load average at the end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    folder = Path(__file__).resolve().parent / "results"
    folder.mkdir(exist_ok=True)
    (folder / "bench_vehicles.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
