"""Bubble planner (Alg. 1.2.1) against OMPL's RRTConnect on random-circle mazes.

Run: ``python -m benchmarks.bench_planner``. Both planners see the same map and robot radius:
OMPL's state validity checker is our ``scene.clearance(q) > robot_radius``, in a
``RealVectorStateSpace`` bounded by the map, with the motion-checking resolution set to a tenth
of the robot radius (so a validated motion keeps clearance ``> 0.95 R``). If OMPL is not
installed (it is a benchmark-only extra: ``pip install ompl``), a plain-numpy RRT-Connect of ours
with the same checker and resolution stands in, and the output says so.

Reported per map: planning time, the minimum clearance along the returned path (sampled every
``R / 50``; the polyline through the bubble centres for ours, the raw unsimplified RRTConnect
path for OMPL) and path length; then the ratio of times. OMPL calls the Python checker once per
state, so its time includes Python callbacks; the column ``chk`` is the share of its time spent
inside the checker, so what a native checker would give can be estimated.
"""

from __future__ import annotations

import importlib.metadata
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from benchmarks.common import header
from switchpot.errors import NoPathError
from switchpot.geometry import Scene
from switchpot.maps import MAZE_ROBOT_RADIUS, random_circles
from switchpot.planner import plan_bubbles

SIZES = (25, 200, 1000)
SEEDS_PER_SIZE = 3
RUNS = 3  # repetitions per map (best of for ours, deterministic; median for the sampler)
TIMEOUT_S = 20.0
ROBOT = MAZE_ROBOT_RADIUS


def map_side(n: int) -> float:
    """Side (m) of the square room for ``n`` circles: grows as sqrt(n) so that circle size
    (mean radius ~0.5 m at the default 20 % coverage) and density stay the same."""
    return 2.0 * math.sqrt(n)


@dataclass
class Result:
    time_s: float
    length: float
    min_clearance: float
    extra: str = ""
    checker_share: float = float("nan")


    points: int = 0  # clearance evaluations (ours) or validity checks (baseline)


def _summary(
    times: list[float],
    lengths: list[float],
    clears: list[float],
    shares: list[float],
    counts: list[int],
    extra: str,
) -> Result:
    return Result(
        time_s=statistics.median(times),
        length=statistics.median(lengths),
        min_clearance=min(clears),
        extra=extra,
        checker_share=statistics.median(shares),
        points=int(statistics.median(counts)),
    )


# -- ours -------------------------------------------------------------------------------------


def run_ours(scene: Scene, start: np.ndarray, goal: np.ndarray) -> Result:
    """Best of ``RUNS`` runs (the planner is deterministic for a seed; only noise differs)."""
    best = None
    for _ in range(RUNS):
        chain = plan_bubbles(scene, start, goal, ROBOT)
        if best is None or chain.time_total_s < best.time_total_s:
            best = chain
    return Result(
        time_s=best.time_total_s,
        length=best.length(),
        min_clearance=scene.path_clearance(best.centres(), ROBOT / 50),
        extra=f"{len(best)}/{best.tree_size}+{best.queue_size}",
        checker_share=best.time_clearance_s / best.time_total_s,
        points=best.clearance_evals,
    )


# -- OMPL (lazy import) -----------------------------------------------------------------------


def _ompl_modules():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        return None
    return ob, og, ou


def run_ompl(modules, scene: Scene, start: np.ndarray, goal: np.ndarray) -> Result:
    """Median of ``RUNS`` RRTConnect solves; the raw (unsimplified) path is measured."""
    ob, og, ou = modules
    lo, hi = scene.bounds
    extent = float(np.linalg.norm(hi - lo))
    times, lengths, clears, shares, counts = [], [], [], [], []
    for _run in range(RUNS):
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        for k in range(2):
            bounds.setLow(k, float(lo[k]))
            bounds.setHigh(k, float(hi[k]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        spent = [0.0]
        calls = [0]
        buf = np.empty((1, 2))

        def valid(state, spent=spent, calls=calls, buf=buf) -> bool:
            t = time.perf_counter()
            buf[0, 0], buf[0, 1] = state[0], state[1]
            ok = bool(scene.clearance(buf)[0] > ROBOT)
            spent[0] += time.perf_counter() - t
            calls[0] += 1
            return ok

        ss.setStateValidityChecker(valid)
        s, g = space.allocState(), space.allocState()
        s[0], s[1] = float(start[0]), float(start[1])
        g[0], g[1] = float(goal[0]), float(goal[1])
        ss.setStartAndGoalStates(s, g)
        si = ss.getSpaceInformation()
        # The resolution is a fraction of the space's extent; this makes the step R / 10.
        si.setStateValidityCheckingResolution(0.1 * ROBOT / extent)
        ss.setPlanner(og.RRTConnect(si))
        t0 = time.perf_counter()
        status = ss.solve(TIMEOUT_S)
        elapsed = time.perf_counter() - t0
        if not ss.haveExactSolutionPath():
            return Result(elapsed, float("nan"), float("nan"), f"no exact solution: {status}")
        p = ss.getSolutionPath()
        path = np.array([[p.getState(i)[0], p.getState(i)[1]] for i in range(p.getStateCount())])
        times.append(elapsed)
        lengths.append(float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()))
        clears.append(scene.path_clearance(path, ROBOT / 50))
        shares.append(spent[0] / elapsed)
        counts.append(calls[0])
    return _summary(times, lengths, clears, shares, counts, f"{len(path)} states")


# -- plain-numpy stand-in when OMPL is missing ------------------------------------------------


def rrt_connect_numpy(
    valid: Callable[[np.ndarray], np.ndarray],
    start: np.ndarray,
    goal: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    step: float,
    resolution: float,
    rng: np.random.Generator,
    timeout: float,
) -> np.ndarray | None:
    """A textbook RRT-Connect (Kuffner & LaValle 2000) in the plane: two trees, EXTEND one
    towards a random sample, CONNECT the other to the new node, swap.

    ``valid`` maps (N, 2) points to (N,) booleans; a motion is valid when its samples every
    ``resolution`` metres are. Returns the path (M, 2) from start to goal, or None on timeout.
    """

    def motion_ok(a: np.ndarray, b: np.ndarray) -> bool:
        k = max(1, math.ceil(np.linalg.norm(b - a) / resolution))
        t = np.arange(1, k + 1)[:, None] / k
        return bool(valid(a + t * (b - a)).all())

    nodes = [[start.copy()], [goal.copy()]]
    parents: list[list[int]] = [[-1], [-1]]
    arrays = [np.array([start]), np.array([goal])]
    t0 = time.perf_counter()

    def extend(ti: int, target: np.ndarray) -> tuple[str, int]:
        arr = arrays[ti]
        j = int(np.argmin(np.sum((arr - target) ** 2, axis=1)))
        near = arr[j]
        d = target - near
        dist = float(np.linalg.norm(d))
        new = target if dist <= step else near + d * (step / dist)
        if not motion_ok(near, new):
            return "trapped", -1
        nodes[ti].append(new)
        parents[ti].append(j)
        arrays[ti] = np.vstack([arr, new])
        return ("reached" if dist <= step else "advanced"), len(nodes[ti]) - 1

    def branch(ti: int, i: int) -> list[np.ndarray]:
        out = []
        while i >= 0:
            out.append(nodes[ti][i])
            i = parents[ti][i]
        return out

    a = 0
    while time.perf_counter() - t0 < timeout:
        q = rng.uniform(lo, hi)
        if not valid(q[None])[0]:
            continue
        status, ia = extend(a, q)
        if status != "trapped":
            qa = nodes[a][ia]
            status = "advanced"
            while status == "advanced":
                status, ib = extend(1 - a, qa)
            if status == "reached":
                pa, pb = branch(a, ia), branch(1 - a, ib)
                path = pa[::-1] + pb[1:] if a == 0 else pb[::-1] + pa[1:]
                return np.array(path)
        a = 1 - a
    return None


def run_numpy_baseline(scene: Scene, start: np.ndarray, goal: np.ndarray, seed: int) -> Result:
    """Median of ``RUNS`` runs of :func:`rrt_connect_numpy` with OMPL's default range."""
    lo, hi = scene.bounds
    times, lengths, clears, shares, counts = [], [], [], [], []
    for run in range(RUNS):
        spent = [0.0]
        calls = [0]

        def valid(p: np.ndarray, spent=spent, calls=calls) -> np.ndarray:
            t = time.perf_counter()
            ok = scene.clearance(p) > ROBOT
            spent[0] += time.perf_counter() - t
            calls[0] += p.shape[0]
            return ok

        rng = np.random.default_rng([seed, run])
        step = 0.2 * float(np.linalg.norm(hi - lo))  # OMPL's default RRTConnect range
        t0 = time.perf_counter()
        path = rrt_connect_numpy(valid, start, goal, lo, hi, step, 0.1 * ROBOT, rng, TIMEOUT_S)
        elapsed = time.perf_counter() - t0
        if path is None:
            return Result(elapsed, float("nan"), float("nan"), "timeout")
        times.append(elapsed)
        lengths.append(float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()))
        clears.append(scene.path_clearance(path, ROBOT / 50))
        shares.append(spent[0] / elapsed)
        counts.append(calls[0])
    return _summary(times, lengths, clears, shares, counts, f"{len(path)} states")


# -- driver -----------------------------------------------------------------------------------


def _geomean(xs: list[float]) -> float:
    return math.exp(statistics.fmean(math.log(x) for x in xs))


def main() -> None:
    """Print the machine, then one row per map and a summary of the ratios."""
    header("bubble planner (Alg. 1.2.1) vs RRTConnect on random-circle mazes")
    modules = _ompl_modules()
    if modules is not None:
        ou = modules[2]
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        ou.RNG.setSeed(20051)  # once, before any planner exists: reproducible sample streams
        baseline = f"OMPL {importlib.metadata.version('ompl')} RRTConnect (Python checker)"
    else:
        baseline = "plain-numpy RRT-Connect of ours (OMPL did not import)"
    print(f"platform: {platform.platform()}, os.cpu_count() = {os.cpu_count()}")
    print(
        f"baseline: {baseline}; robot radius {ROBOT} m; validity = clearance > R, motions "
        f"checked every R/10\nours: samples 32, delta_offset 0.1; {RUNS} runs per map (best "
        "for ours, median for the baseline); min clearance sampled every R/50;\nmap side = "
        f"2 sqrt(circles) m ({', '.join(f'{map_side(n):.1f}' for n in SIZES)}), coverage 20 %"
    )
    print(
        "columns: ms = planning time, chk = its share spent in clearance / validity calls, "
        "pts = points checked,\n  len = path length (m), minclr = min clearance along the path "
        "(m), bubbles = chain / tree + queue;\n  ratios baseline / ours: time, time outside the "
        "checker (no-chk), points checked"
    )
    print(
        f"\n{'circ':>4s} {'seed':>4s} | {'ms':>6s} {'chk':>4s} {'pts':>6s} {'len':>5s} "
        f"{'minclr':>6s} {'bubbles':>11s} | {'ms':>7s} {'chk':>4s} {'pts':>7s} {'len':>5s} "
        f"{'minclr':>6s} | {'time':>6s} {'no-chk':>6s} {'pts':>5s}"
    )
    ratios: dict[int, list[tuple[float, float, float]]] = {n: [] for n in SIZES}
    for n in SIZES:
        side = map_side(n)
        seed = done = 0
        while done < SEEDS_PER_SIZE and seed < 50:
            scene, start, goal = random_circles(n, side, seed)
            seed += 1
            try:
                ours = run_ours(scene, start, goal)
            except NoPathError:
                continue  # a disconnected map: neither planner can succeed; try the next seed
            if modules is not None:
                base = run_ompl(modules, scene, start, goal)
            else:
                base = run_numpy_baseline(scene, start, goal, seed)
            r_time = base.time_s / ours.time_s
            r_rest = (base.time_s * (1 - base.checker_share)) / (
                ours.time_s * (1 - ours.checker_share)
            )
            r_pts = base.points / ours.points
            solved = math.isfinite(base.length)
            if solved:
                ratios[n].append((r_time, r_rest, r_pts))
            print(
                f"{n:4d} {seed - 1:4d} | {1e3 * ours.time_s:6.2f} {100 * ours.checker_share:3.0f}% "
                f"{ours.points:6d} {ours.length:5.1f} {ours.min_clearance:6.3f} "
                f"{ours.extra:>11s} | {1e3 * base.time_s:7.1f} {100 * base.checker_share:3.0f}% "
                f"{base.points:7d} {base.length:5.1f} {base.min_clearance:6.3f} | "
                f"{r_time:6.1f} {r_rest:6.1f} {r_pts:5.1f}" + ("" if solved else f"  {base.extra}")
            )
            done += 1
    print()
    for n in SIZES:
        if ratios[n]:
            t, rest, pts = (_geomean([r[i] for r in ratios[n]]) for i in range(3))
            print(
                f"{n:5d} circles, geometric mean of baseline / ours over {len(ratios[n])} maps: "
                f"time {t:.1f}x, outside the checker {rest:.1f}x, points checked {pts:.1f}x"
            )
    sys.stdout.flush()
    if modules is not None:
        # OMPL's nanobind bindings report leaked instances on stderr at interpreter exit (the
        # Python validity callbacks keep C++ objects alive); that report is not about this code.
        sys.stderr.flush()
        os.dup2(os.open(os.devnull, os.O_WRONLY), 2)


if __name__ == "__main__":
    main()
