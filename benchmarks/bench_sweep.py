"""``switchpot sweep`` over 1000 random scenes: the local process pool (2 workers) against a
local Dask cluster (2 worker processes, one thread each, on 127.0.0.1), with identical
certificates required.

Prints, for each executor, the wall time, the runs per second, the parallel efficiency (summed
job time over wall time times workers), the status tally and the fraction of runs whose
certificate holds; then whether the two tables agree exactly (every column but the timings).

Run: ``python -m benchmarks.bench_sweep`` (about 10 minutes on 2 cores);
``SWITCHPOT_BENCH_SWEEP_SCENES=100`` for a shorter run.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.common import header
from switchpot.sweep import (
    CERTIFICATE_COLUMNS,
    SweepReport,
    deterministic_rows,
    parse_spec,
    run_sweep,
)

WORKERS = 2
SEED = 2005


def _describe(label: str, report: SweepReport, setup: float = 0.0) -> None:
    rows = report.rows
    job_times = sorted(r["job_time_s"] for r in rows)
    busy = sum(job_times)
    print(
        f"{label:11s}: {len(rows)} runs in {report.wall_time:7.1f} s wall"
        + (f" (+{setup:.1f} s cluster start)" if setup else "")
        + f", {len(rows) / report.wall_time:5.2f} runs/s, parallel efficiency "
        f"{busy / (report.wall_time * WORKERS):.0%}; job time median "
        f"{statistics.median(job_times):.2f} s, p95 {job_times[int(0.95 * (len(rows) - 1))]:.2f} s"
    )
    tally = ", ".join(f"{status} {count}" for status, count in report.tally.items())
    print(f"{'':11s}  tally: {tally}; certificate holds in {report.holds_fraction:.1%}")


def main(scenes: int | None = None) -> None:
    scenes = scenes or int(os.environ.get("SWITCHPOT_BENCH_SWEEP_SCENES", "1000"))
    header(
        f"switchpot sweep: random:{scenes} (seed {SEED}), local pool vs local Dask cluster, "
        f"{WORKERS} workers each"
    )
    from dask.distributed import LocalCluster

    jobs = parse_spec([f"random:{scenes}"], seed=SEED)
    with tempfile.TemporaryDirectory() as tmp:
        pool = run_sweep(jobs, Path(tmp) / "pool", workers=WORKERS, resume=False, progress=False)
        _describe("local pool", pool)
        started = time.perf_counter()
        with LocalCluster(
            n_workers=WORKERS,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster:
            setup = time.perf_counter() - started
            dask = run_sweep(
                jobs,
                Path(tmp) / "dask",
                dask=cluster.scheduler_address,
                resume=False,
                progress=False,
            )
        _describe("dask", dask, setup)
        a, b = deterministic_rows(pool.rows), deterministic_rows(dask.rows)
        differing = [x["job_id"] for x, y in zip(a, b, strict=True) if x != y]
        certificates_equal = all(
            x[c] == y[c] and type(x[c]) is type(y[c])
            for x, y in zip(a, b, strict=True)
            for c in CERTIFICATE_COLUMNS
        )
        csv_equal = _strip_timing_csv(Path(tmp) / "pool") == _strip_timing_csv(Path(tmp) / "dask")
    print(
        f"tables identical (all {len(a[0])} non-timing columns, {len(a)} rows): "
        f"{not differing and len(a) == len(b)}; certificate fields bit-identical: "
        f"{certificates_equal}; results.csv identical but for timings: {csv_equal}"
        + (f"; differing rows: {differing[:10]}" if differing else "")
    )
    print(
        f"dask / pool wall time: {dask.wall_time / pool.wall_time:.2f} "
        f"(runs/s {len(pool.rows) / pool.wall_time:.2f} vs {len(dask.rows) / dask.wall_time:.2f})"
    )


def _strip_timing_csv(out: Path) -> list[list[str]]:
    import csv

    from switchpot.sweep import TIMING_COLUMNS

    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    keep = [i for i, name in enumerate(rows[0]) if name not in TIMING_COLUMNS]
    return [[row[i] for i in keep] for row in rows]


if __name__ == "__main__":
    main()
