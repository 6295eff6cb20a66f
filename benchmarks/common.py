"""Shared helpers for the benchmarks: machine description and a robust timer."""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable


def machine() -> str:
    """One line naming the machine the numbers were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import casadi

    return (
        f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores ({cpu}), "
        f"Python {platform.python_version()}, CasADi {casadi.__version__}"
    )


def best_time(fn: Callable[[], object], *, repeat: int = 5, min_time: float = 0.2) -> float:
    """Median over ``repeat`` rounds of the mean time per call [s]; each round loops until
    ``min_time`` has passed so sub-microsecond calls are measured too."""
    rounds = []
    for _ in range(repeat):
        count, start = 0, time.perf_counter()
        while True:
            fn()
            count += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time:
                break
        rounds.append(elapsed / count)
    return statistics.median(rounds)


def header(title: str) -> None:
    print(f"\n== {title} ==")
    print(f"machine: {machine()}")
