"""The navigation decisions in C (``switchpot/navigation/bubbles.c``: the run decision, the bubble
searches, the plan look-up, the certificate's clearance) against the Python decisions, in one
run: the cost of a decision, the maze's real-time factor and a sweep of random rooms, each as a
ratio, with the results required to be the same.

The Python path is ``SWITCHPOT_NO_NATIVE_SEARCH=1`` (the decisions in Python and NumPy; the
closed loops stay compiled), so the ratios show what the C buys on top of the rest of the
decision's trimming; ``benchmarks/results/bench_decisions.txt`` also records the figures of the
commit before this work (e399935), measured interleaved from the command line.

Run: ``python -m benchmarks.bench_decisions`` (about a minute on 2 cores);
``SWITCHPOT_BENCH_DECISIONS_SCENES=1000`` for the full sweep (default 200).
"""

from __future__ import annotations

import contextlib
import os
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from benchmarks.common import header

SEED = 2005
WORKERS = 2
ROUNDS = 7


@contextlib.contextmanager
def _python_search(on: bool) -> Iterator[None]:
    """The Python search while ``on`` (for new scenes and plans: the choice is cached)."""
    from switchpot.navigation import native

    old = os.environ.get("SWITCHPOT_NO_NATIVE_SEARCH")
    native.reset()
    if on:
        os.environ["SWITCHPOT_NO_NATIVE_SEARCH"] = "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SWITCHPOT_NO_NATIVE_SEARCH", None)
        else:
            os.environ["SWITCHPOT_NO_NATIVE_SEARCH"] = old
        native.reset()


def _maze():
    import dataclasses

    from switchpot.kinds.navigation import navigator_for
    from switchpot.scenario import default_scenario

    scenario = default_scenario()
    navigator = navigator_for(scenario)
    navigator.prepare()
    plan = navigator.plan(scenario.start[:2], scenario.goal[:2])
    return scenario, navigator, plan, dataclasses


def _fresh(navigator, plan):
    """A shallow copy of the navigator with a copy of its scene and plan (new objects: their
    compiled search is chosen again)."""
    import copy
    import dataclasses

    run = copy.copy(navigator)
    run.scene = dataclasses.replace(navigator.scene)
    run._last_target = None
    return run, dataclasses.replace(plan)


def _decisions(scenario, navigator, plan) -> tuple[float, float, int]:
    """Median cost of one decision [us] over every decision of the maze, the compiled and the
    Python search interleaved; the decisions must agree."""
    result = navigator.run(scenario.start, scenario.goal, plan=plan)
    steps = navigator.settings.steps
    goal = np.asarray(scenario.goal, dtype=float)
    cases = [
        (segment, result.x[(i + 1) * steps], (i + 1) * navigator.settings.decision_period)
        for i, segment in enumerate(result.segments[:-1])
        if segment.kind != "brake"
    ]
    times: dict[bool, list[float]] = {False: [], True: []}
    decided: dict[bool, list] = {}
    for _ in range(ROUNDS):
        for python in (False, True):
            with _python_search(python):
                run, chain = _fresh(navigator, plan)
                started = time.process_time()
                out = [run.decide(s, x, t, chain, goal) for s, x, t in cases]
                times[python].append((time.process_time() - started) / len(cases) * 1e6)
            decided[python] = out
    assert decided[False] == decided[True], "the compiled and the Python decisions differ"
    return statistics.median(times[False]), statistics.median(times[True]), len(cases)


def _maze_rtf(scenario, navigator, plan) -> dict[bool, tuple[float, float, object, float]]:
    """Median run time [s] and real-time factor of the maze (``NavigationResult.wall_time``,
    what ``switchpot run`` reports; and the CPU time of the whole run, certificate included,
    which another process on the machine disturbs less), the two searches interleaved."""
    walls: dict[bool, list[float]] = {False: [], True: []}
    cpu: dict[bool, list[float]] = {False: [], True: []}
    results = {}
    for _ in range(ROUNDS):
        for python in (False, True):
            with _python_search(python):
                run, chain = _fresh(navigator, plan)
                started = time.process_time()
                result = run.run(scenario.start, scenario.goal, plan=chain)
                cpu[python].append(time.process_time() - started)
            walls[python].append(result.wall_time)
            results[python] = result
    a, b = results[False], results[True]
    same = all(
        np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True)
        for f in ("t", "x", "tau", "kinetic_energy", "lyapunov", "rho_ratio", "segment_index")
    ) and a.certificate == b.certificate and a.segments == b.segments
    assert same, "the compiled and the Python maze runs differ"
    simulated = float(a.t[-1])
    return {
        python: (
            statistics.median(w),
            simulated / statistics.median(w),
            results[python],
            statistics.median(cpu[python]),
        )
        for python, w in walls.items()
    }


def _sweep(scenes: int) -> dict[bool, tuple[float, object]]:
    from switchpot.sweep import deterministic_rows, parse_spec, run_sweep

    jobs = parse_spec([f"random:{scenes}"], seed=SEED)
    reports = {}
    with tempfile.TemporaryDirectory() as tmp:
        for python in (False, True):  # spawned workers inherit the environment
            with _python_search(python):
                reports[python] = run_sweep(
                    jobs, Path(tmp) / str(python), workers=WORKERS, resume=False,
                    progress=False,
                )
    a, b = (deterministic_rows(reports[p].rows) for p in (False, True))
    assert a == b, "the compiled and the Python sweeps differ"
    return {p: (r.wall_time, r) for p, r in reports.items()}


def main(scenes: int | None = None) -> None:
    scenes = scenes or int(os.environ.get("SWITCHPOT_BENCH_DECISIONS_SCENES", "200"))
    header(
        "navigation decisions: in C (bubbles.c) vs in Python "
        f"(SWITCHPOT_NO_NATIVE_SEARCH=1), interleaved, medians of {ROUNDS}"
    )
    print(f"load average at the start: {os.getloadavg()[0]:.2f}")
    scenario, navigator, plan, _ = _maze()
    native_us, python_us, count = _decisions(scenario, navigator, plan)
    print(
        f"maze decision (all {count} of a run, CPU time): compiled {native_us:6.1f} us, "
        f"Python {python_us:6.1f} us: {python_us / native_us:.2f}x"
    )
    rtf = _maze_rtf(scenario, navigator, plan)
    (wn, fn, rn, cn), (wp, fp, _, cp) = rtf[False], rtf[True]
    decisions = len(rn.segments)
    simulated = float(rn.t[-1])
    print(
        f"maze run ({simulated:.0f} s simulated, {decisions} decisions), wall: compiled "
        f"{wn * 1e3:6.1f} ms (real-time factor {fn:6.0f}, {wn / decisions * 1e6:5.1f} us per "
        f"decision period), Python {wp * 1e3:6.1f} ms (real-time factor {fp:6.0f}): "
        f"{wp / wn:.2f}x; the same trajectory, segments and certificate"
    )
    print(
        f"maze run, CPU time with the certificate: compiled {cn * 1e3:6.1f} ms (real-time "
        f"factor {simulated / cn:6.0f}), Python {cp * 1e3:6.1f} ms (real-time factor "
        f"{simulated / cp:6.0f}): {cp / cn:.2f}x"
    )
    print(f"load average after the maze: {os.getloadavg()[0]:.2f}")
    sweep = _sweep(scenes)
    (tn, reportn), (tp, _) = sweep[False], sweep[True]
    tally = ", ".join(f"{status} {n}" for status, n in reportn.tally.items())
    print(
        f"sweep random:{scenes} (seed {SEED}, {WORKERS} workers): compiled {tn:6.1f} s, Python "
        f"{tp:6.1f} s: {tp / tn:.2f}x; identical tables ({tally})"
    )
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
