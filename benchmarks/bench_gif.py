"""The navigation GIF: its size and what it adds to a run.

``switchpot run maze --gif`` against ``switchpot run maze``, each a fresh process (imports, the
model from the cache, planning, simulation, figures: what a user waits for), interleaved so that
the load of a shared machine falls on both alike; medians. The issue's targets: under 1 MB, at
most 1.5x the run without it.

Run: ``python -m benchmarks.bench_gif`` (``SWITCHPOT_BENCH_GIF_ROUNDS``, default 5).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.common import header

ROUNDS = int(os.environ.get("SWITCHPOT_BENCH_GIF_ROUNDS", "5"))


def _run(out: Path, gif: bool) -> float:
    command = [sys.executable, "-m", "switchpot", "run", "maze", "--no-progress", "--out", str(out)]
    start = time.perf_counter()
    subprocess.run([*command, *(["--gif"] if gif else [])], check=True, capture_output=True)
    return time.perf_counter() - start


def _animation_time() -> float:
    """Median time of :func:`~switchpot.vehicles.unicycle.plots.animate_navigation` on the
    maze's run, in this process [s]."""
    from switchpot.kinds.navigation import default_scenario, navigate
    from switchpot.vehicles.unicycle import plots

    scenario = default_scenario()
    result = navigate(scenario)
    rounds = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(ROUNDS):
            start = time.perf_counter()
            plots.animate_navigation(scenario.scene, result, Path(tmp) / "navigation.gif")
            rounds.append(time.perf_counter() - start)
    return statistics.median(rounds)


def main() -> None:
    header("navigation GIF: size and cost (switchpot run maze --gif vs without)")
    times: dict[bool, list[float]] = {False: [], True: []}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        _run(out / "warm", False)  # the model cache and the OS file cache warm for both
        for _ in range(ROUNDS):
            for gif in (False, True):
                times[gif].append(_run(out / f"gif{gif}", gif))
        size = (out / "gifTrue" / "navigation.gif").stat().st_size
    plain, animated = (statistics.median(times[g]) for g in (False, True))
    drawing = _animation_time()
    print(f"rounds: {ROUNDS}, interleaved; medians of whole processes")
    print(f"without --gif: {plain:6.2f} s   (all: {', '.join(f'{t:.2f}' for t in times[False])})")
    print(f"with --gif:    {animated:6.2f} s   (all: {', '.join(f'{t:.2f}' for t in times[True])})")
    print(f"ratio: {animated / plain:.2f}x (target <= 1.5x)")
    print(f"navigation.gif: {size / 1e6:.2f} MB (target < 1 MB)")
    # the process times scatter by a second on a shared machine: the animation alone, in
    # process, is the steadier measure of what it adds
    print(
        f"animate_navigation alone: {drawing:.2f} s (median of {ROUNDS}), "
        f"{(plain + drawing) / plain:.2f}x the run without it"
    )


if __name__ == "__main__":
    main()
