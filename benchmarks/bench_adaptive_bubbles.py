"""Adaptive bubble sizes against the fixed bubble, both measured in this run.

``switchpot sweep`` over the sweep's own seeded random rooms (``random:N``, master seed 2005,
local pool of 2 workers) once with ``--bubble-size fixed`` (the baseline) and once with
``--bubble-size adaptive``; then the default maze (``switchpot.scenario.default_scenario``)
with both. Prints the outcome counts (``ok``: the certificate holds; ``stalled``: stopped
safely for lack of progress; ``timeout``: every bound held but ``t_max`` ran out; ``no_path``;
``unsafe``: a bound failed; anything else by its status), run times, and the ratios
adaptive / fixed.

Run: ``python -m benchmarks.bench_adaptive_bubbles`` (about 4 minutes on 2 cores);
``SWITCHPOT_BENCH_ADAPTIVE_SCENES=200`` for a shorter run.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

from benchmarks.common import header

WORKERS = 2
SEED = 2005
OUTCOMES = ("ok", "stalled", "timeout", "no_path", "unsafe")


def outcome(row: dict[str, Any]) -> str:
    """The row's outcome (see the module docstring)."""
    if row["status"] != "certificate_failed":
        return row["status"]
    violated = (
        row["max_torque_ratio"] > 1.0
        or row["max_kinetic_ratio"] > 1.0
        or row["min_clearance_m"] <= 0.0
        or row["left_bubble"]
        or not row["lyapunov_monotone"]
    )
    if violated:
        return "unsafe"
    return "stalled" if row["stalled"] else "timeout"


def _sweep(scenes: int, bubble_size: str, out: Path) -> tuple[list[dict[str, Any]], float]:
    from switchpot.sweep import parse_spec, run_sweep

    jobs = parse_spec([f"random:{scenes}"], seed=SEED, bubble_size=bubble_size)
    report = run_sweep(jobs, out, workers=WORKERS, resume=False, progress=False)
    return report.rows, report.wall_time


def _maze(bubble_size: str) -> dict[str, Any]:
    from switchpot.scenario import default_scenario
    from switchpot.sweep import navigate_prepared

    scenario = default_scenario()
    settings = dataclasses.replace(scenario.settings, bubble_size=bubble_size)
    scenario = dataclasses.replace(scenario, settings=settings)
    navigate_prepared(scenario)  # prepare (compile, chi_m) outside the timing
    walls, result = [], None
    for _ in range(3):
        result = navigate_prepared(scenario)
        walls.append(result.wall_time)
    c = result.certificate
    sizes = Counter(round(s.bubble.R, 4) for s in result.segments if s.switched and s.mode == "run")
    return {
        "time": c.time,
        "switches": c.switches,
        "holds": c.holds,
        "min_clearance": c.min_clearance,
        "wall": statistics.median(walls),
        "sizes": dict(sorted(sizes.items(), reverse=True)),
    }


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.2f}" if b else "n/a"


def _row(label: str, fixed: Any, adaptive: Any, fmt: str = "d", ratio: bool = True) -> None:
    """One table line: the baseline (fixed), adaptive, and adaptive / fixed."""
    text = _ratio(adaptive, fixed) if ratio else ""
    print(f"  {label:46s} {fixed:>10{fmt}} {adaptive:>10{fmt}} {text:>7s}")


def main(scenes: int | None = None) -> None:
    scenes = scenes or int(os.environ.get("SWITCHPOT_BENCH_ADAPTIVE_SCENES", "1000"))
    from switchpot.vehicles.unicycle import NavigationSettings

    s = NavigationSettings(bubble_size="adaptive")
    header(
        f"adaptive bubbles: random:{scenes} (seed {SEED}) and the default maze, fixed Ro vs "
        f"adaptive ({s.bubble_levels} radii from {s.bubble_min_fraction:g} R to R, preference "
        f"{s.bubble_preference:g}), pool of {WORKERS} workers"
    )
    rows: dict[str, list[dict[str, Any]]] = {}
    walls: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for size in ("fixed", "adaptive"):
            rows[size], walls[size] = _sweep(scenes, size, Path(tmp) / size)
    counts = {size: Counter(outcome(r) for r in rows[size]) for size in rows}
    extra = sorted((set(counts["fixed"]) | set(counts["adaptive"])) - set(OUTCOMES))
    print(f"  {'random rooms':46s} {'fixed':>10s} {'adaptive':>10s} {'ratio':>7s}")
    for name in (*OUTCOMES, *extra):
        _row(name, counts["fixed"][name], counts["adaptive"][name])
    navigated = {k: [r for r in v if r["wall_time_s"] is not None] for k, v in rows.items()}
    _row("sweep wall time [s]", walls["fixed"], walls["adaptive"], ".1f")
    mean_job = {k: statistics.mean(r["job_time_s"] for r in rows[k]) for k in rows}
    _row("mean job time [s]", mean_job["fixed"], mean_job["adaptive"], ".3f")
    mean_run = {k: statistics.mean(r["wall_time_s"] for r in navigated[k]) for k in rows}
    _row("mean run wall time (navigated rooms) [s]", mean_run["fixed"], mean_run["adaptive"], ".3f")
    # time to goal on the rooms both reach (the others are not comparable)
    ok = {k: {r["job_id"]: r for r in v if r["status"] == "ok"} for k, v in rows.items()}
    both = sorted(set(ok["fixed"]) & set(ok["adaptive"]))
    if both:
        to_goal = {k: statistics.mean(ok[k][j]["time"] for j in both) for k in rows}
        _row(
            f"mean time to goal, {len(both)} rooms both reach [s]",
            to_goal["fixed"],
            to_goal["adaptive"],
            ".1f",
        )
        switches = {k: statistics.mean(ok[k][j]["switches"] for j in both) for k in rows}
        _row("mean switches, same rooms", switches["fixed"], switches["adaptive"], ".1f")
        same_wall = {k: statistics.mean(ok[k][j]["wall_time_s"] for j in both) for k in rows}
        _row("mean run wall time, same rooms [s]", same_wall["fixed"], same_wall["adaptive"], ".3f")
    gained = sorted(set(ok["adaptive"]) - set(ok["fixed"]))
    lost = sorted(set(ok["fixed"]) - set(ok["adaptive"]))
    print(f"  reached only with adaptive: {len(gained)}; only with fixed: {len(lost)} {lost[:5]}")
    for size in rows:
        missed = [
            f"{r['job_id'].rsplit(':', 1)[-1]} {outcome(r)} (position error "
            f"{r['final_position_error_m']:.3f} m, heading error "
            f"{r['final_heading_error_rad']:.3f} rad)"
            for r in rows[size]
            if r["status"] == "certificate_failed"
        ]
        print(f"  navigated but not reached ({size}): {'; '.join(missed) or 'none'}")

    started = time.perf_counter()
    maze = {size: _maze(size) for size in ("fixed", "adaptive")}
    print(f"  default maze (3 runs each, {time.perf_counter() - started:.1f} s with preparation)")
    f, a = maze["fixed"], maze["adaptive"]
    _row("time to goal [s]", f["time"], a["time"], ".1f")
    _row("switches", f["switches"], a["switches"])
    _row("min clearance of the robot's disc [m]", f["min_clearance"], a["min_clearance"], ".4f")
    _row("run wall time (median of 3) [s]", f["wall"], a["wall"], ".3f")
    _row("certificate holds", str(f["holds"]), str(a["holds"]), "s", ratio=False)
    print(f"  adaptive maze: free radii of its travelling bubbles [m] -> switches: {a['sizes']}")


if __name__ == "__main__":
    main()
