"""A whole sweep: :func:`run_sweep` with its progress bar and its output-folder lock.

:func:`run_sweep` checks the options, connects to Dask when asked, locks the output folder
(:class:`_Lock`), skips the jobs already in the log, runs the others on an executor
(:mod:`switchpot.sweep.executors`), logs each row as it finishes and writes the tables at the end,
also on Ctrl-C (:mod:`switchpot.sweep.results`). It is the one place that ties jobs, executors
and results together, apart from the command line that calls it (:mod:`switchpot.sweep.cli`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import time
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from switchpot import interrupts
from switchpot.errors import SweepError, shown
from switchpot.sweep.executors import _connect_dask, _normalise_address, _run_dask, _run_pool
from switchpot.sweep.jobs import Job
from switchpot.sweep.results import (
    CSV_NAME,
    JSON_NAME,
    LOCK_NAME,
    LOG_NAME,
    SweepReport,
    _append,
    _natural_key,
    _write_tables,
    read_results,
)
from switchpot.sweep.worker import ENVIRONMENT_STATUS, run_job

if TYPE_CHECKING:
    from switchpot.scenario import Scenario
    from switchpot.vehicles.unicycle import NavigationResult


@dataclasses.dataclass
class _Progress:
    """tqdm bar over jobs with the running tally (absent when disabled or tqdm is missing)."""

    total: int
    initial: int
    enabled: bool
    counts: Counter = dataclasses.field(default_factory=Counter)

    def __post_init__(self) -> None:
        self.bar = None
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.total, initial=self.initial, unit="run", desc="sweep", mininterval=0.5
            )

    def update(self, row: dict[str, Any]) -> None:
        self.counts[row["status"]] += 1
        if self.bar is not None:
            self.bar.set_postfix(dict(self.counts), refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class _Lock:
    """An exclusive advisory lock on ``out/.sweep.lock``: two sweeps appending to one log would
    interleave their lines."""

    def __init__(self, out: Path) -> None:
        self.path = out / LOCK_NAME

    def __enter__(self) -> _Lock:
        self.handle = open(self.path, "a")  # noqa: SIM115 (held for the whole sweep)
        try:
            import fcntl

            fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # not POSIX: no lock, the user keeps one sweep per folder
            pass
        except OSError as exc:
            self.handle.close()
            raise SweepError(
                f"another sweep is writing to {self.path.parent}; wait for it or choose another "
                "--out."
            ) from exc
        return self

    def __exit__(self, *exc: object) -> None:
        self.handle.close()


def run_sweep(
    jobs: Sequence[Job],
    out: str | Path,
    *,
    workers: int | None = None,
    dask: str | None = None,
    dask_timeout: float = 10.0,
    resume: bool = True,
    progress: bool = True,
    navigate_fn: Callable[[Scenario], NavigationResult] | None = None,
) -> SweepReport:
    """Run a sweep, appending rows to ``out/results.jsonl`` and writing the tables.

    Parameters
    ----------
    jobs : sequence of Job
        From :func:`parse_spec`.
    out : path
        Output folder (created).
    workers : int, optional
        Local pool size; default ``os.cpu_count()``. Ignored with ``dask``.
    dask : str, optional
        Scheduler address (``tcp://host:port``): run on that Dask cluster instead of a local pool.
    dask_timeout : float, optional
        Seconds to wait for the scheduler and for its first worker.
    resume : bool, optional
        Skip the jobs already in ``results.jsonl`` (default). ``False`` starts over: the log and
        tables of ``out`` are deleted first.
    progress : bool, optional
        tqdm progress bar on stderr.
    navigate_fn : callable, optional
        ``Scenario -> NavigationResult`` run by each job (default :func:`navigate_prepared`); a
        module-level function, so worker processes can unpickle it.
    Returns
    -------
    SweepReport

    Raises
    ------
    SweepError
        Bad options, an unreachable scheduler, an output folder in use.
    """
    started = time.perf_counter()
    jobs = list(jobs)
    if len({job.job_id for job in jobs}) != len(jobs):
        raise SweepError("two jobs share one id; build the job list with parse_spec.")
    if dask is None:
        workers = (os.cpu_count() or 1) if workers is None else workers
        if not (isinstance(workers, int) and workers >= 1):
            raise SweepError(f"--workers must be an integer >= 1, got {shown(workers)}.")
        executor = f"pool ({workers} worker{'s' if workers > 1 else ''})"
    else:
        dask = _normalise_address(dask)
        if not (math.isfinite(dask_timeout) and dask_timeout > 0):
            raise SweepError(f"--dask-timeout must be > 0 s, got {shown(dask_timeout)}.")
        executor = f"dask {dask}"
    out = Path(out)
    with contextlib.ExitStack() as stack:
        # connect first: an unreachable scheduler is bad input, and must leave no files behind
        client = stack.enter_context(_connect_dask(dask, dask_timeout)) if dask else None
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SweepError(f"cannot create the output folder {out} ({exc}).") from exc
        stack.enter_context(_Lock(out))
        rows, ran, skipped = _sweep_locked(
            jobs, out, client, workers, resume, progress, navigate_fn
        )
    return SweepReport(
        out=out,
        rows=rows,
        ran=ran,
        skipped=skipped,
        executor=executor,
        wall_time=time.perf_counter() - started,
        files=(out / LOG_NAME, out / CSV_NAME, out / JSON_NAME),
    )


def _sweep_locked(
    jobs: list[Job],
    out: Path,
    client: Any,
    workers: int | None,
    resume: bool,
    progress: bool,
    navigate_fn: Callable[[Scenario], NavigationResult] | None,
) -> tuple[list[dict[str, Any]], int, int]:
    """The body of :func:`run_sweep`, with the output folder locked: returns the table rows and
    the numbers of jobs run and skipped."""
    log_path = out / LOG_NAME
    if not resume:
        for name in (LOG_NAME, CSV_NAME, JSON_NAME):
            (out / name).unlink(missing_ok=True)
    logged = read_results(out, repair=True)
    done = {
        job.job_id: logged[job.job_id]
        for job in jobs
        if job.job_id in logged
        and logged[job.job_id].get("fingerprint") == job.fingerprint
        and logged[job.job_id].get("status") != ENVIRONMENT_STATUS  # retried: fixed since?
    }
    for job in jobs:
        if job.job_id in done and "bubble_size" not in done[job.job_id]:
            # a log written before the column existed: the fingerprint matched, so the row ran
            # with exactly this job's settings, and its bubble size is the job's
            done[job.job_id]["bubble_size"] = job.effective_bubble_size
        if job.job_id in done and "vehicle" not in done[job.job_id]:
            done[job.job_id]["vehicle"] = job.effective_vehicle  # the same, for that column
    todo = [job for job in jobs if job.job_id not in done]
    fn = run_job if navigate_fn is None else functools.partial(run_job, navigate_fn=navigate_fn)
    bar = _Progress(len(jobs), len(done), progress)
    try:
        with open(log_path, "ab") as handle:

            def sink(row: dict[str, Any]) -> None:
                # a row is in the log and in the tables, or in neither: a Ctrl-C between the two
                # (the fsync takes a while) would leave a logged row out of the tables
                with interrupts.deferred():
                    _append(handle, row)
                    done[row["job_id"]] = row
                bar.update(row)

            if todo and client is None:
                _run_pool(todo, workers, fn, sink)
            elif todo:
                _run_dask(client, todo, fn, sink)
    finally:
        # also on Ctrl-C: the tables show what finished, and the log lets a rerun resume; a
        # second Ctrl-C waits for the tables (a fraction of a second)
        with interrupts.deferred():
            bar.close()
            rows = [done[job.job_id] for job in jobs if job.job_id in done]
            rows.sort(key=lambda r: _natural_key(r["job_id"]))
            _write_tables(out, rows)
    return rows, len(todo), len(jobs) - len(todo)
