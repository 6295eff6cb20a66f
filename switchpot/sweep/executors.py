"""Where a sweep's jobs run: a local process pool or a Dask cluster.

:func:`_run_pool` runs jobs in a ``spawn`` :class:`concurrent.futures.ProcessPoolExecutor` (its
workers set up by :func:`_worker_initializer`, stopped at once by :func:`_stop_workers`, a
crashed worker's job found and recorded as ``error: WorkerCrashed``); :func:`_run_dask` runs them
on the cluster of a client from :func:`_connect_dask`. Both hand every row to a sink as it
finishes and know nothing of the log or the tables; the functions they send to the workers are
module-level names of :mod:`switchpot.sweep.worker` (and this module's initializer), so a worker
process imports them by their module path.
"""

from __future__ import annotations

import functools
import logging
import os
import re
import signal
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Literal

from switchpot.errors import SweepError, WorkerCrashed, shown
from switchpot.sweep.jobs import Job
from switchpot.sweep.worker import run_job, warm_up

_log = logging.getLogger(__name__)

if TYPE_CHECKING:
    from switchpot.scenario import Scenario
    from switchpot.vehicles.unicycle import NavigationResult

RowSink = Callable[[dict[str, Any]], None]


def _worker_initializer(parent: int, *bubble_sizes: Literal["fixed", "adaptive"] | None) -> None:
    """Initializer of a local pool's worker processes.

    A terminal's Ctrl-C reaches every process of the group: the workers ignore it and the main
    process stops them (:func:`_stop_workers`). A worker also dies with the main process, even
    when that is killed outright (SIGKILL), so none is left orphaned. A warm-up that fails (say,
    an unwritable model cache) is not fatal here: it would break the whole pool, and every job
    would look like a crash; each job then meets the failure itself and reports it in its row.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        ctypes.CDLL(None).prctl(pr_set_pdeathsig, signal.SIGKILL)
    if os.getppid() != parent:  # the main process died before the line above
        os._exit(1)
    try:
        warm_up(*bubble_sizes)
    except Exception:  # noqa: BLE001 - reported by the jobs themselves
        pass


def _stop_workers(pool: Any) -> None:
    """End a local pool's worker processes now (on Ctrl-C, SIGTERM or an error), so that no job
    runs on and nothing waits for one; a second Ctrl-C meanwhile only skips the grace time."""
    # ProcessPoolExecutor has no public way to stop running jobs before Python 3.14
    processes = list((getattr(pool, "_processes", None) or {}).values())
    try:
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(timeout=2.0)
    except KeyboardInterrupt:
        pass
    finally:
        for process in processes:
            if process.is_alive():
                process.kill()
                process.join(timeout=2.0)
        pool.shutdown(wait=False, cancel_futures=True)


def _bubble_sizes(jobs: Sequence[Job]) -> tuple[Literal["fixed", "adaptive"] | None, ...]:
    """The bubble sizes ``jobs`` ask for, for :func:`warm_up`."""
    return tuple(dict.fromkeys(job.bubble_size for job in jobs))


def _crashed_row(job: Job) -> dict[str, Any]:
    """The row of a job whose worker process died while running it (alone, so it is the cause:
    a segfault, ``os._exit``, the out-of-memory killer)."""
    return run_job(job, functools.partial(_reraise, WorkerCrashed(_CRASH_MESSAGE)))


_CRASH_MESSAGE = (
    "the worker process died while running this job alone (a crash in compiled code, "
    "os._exit, or the out-of-memory killer); run the scenario with `switchpot run` to see why"
)


def _run_pool(jobs: list[Job], workers: int, fn: Callable[[Job], dict], sink: RowSink) -> None:
    """Run ``jobs`` in a local process pool, giving every row to ``sink`` as it finishes.

    A worker process that dies breaks the whole pool, and every unfinished job's future fails,
    whoever caused it. The jobs that may have been in flight (the first ``2 workers + 1``
    unfinished ones in submission order: the pool hands jobs out in that order and holds at most
    that many) are then rerun one at a time in a one-worker pool, so a job that crashes again is
    the culprit and gets an ``error: WorkerCrashed`` row; the others resume in a new pool.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # spawn, not fork: no inherited locks or CasADi state, and the same on Linux and macOS
    context = multiprocessing.get_context("spawn")

    sizes = _bubble_sizes(jobs)

    def new_pool(size: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=size,
            mp_context=context,
            initializer=_worker_initializer,
            initargs=(os.getpid(), *sizes),
        )

    queue: list[Job] = list(jobs)
    suspects: list[Job] = []
    while queue or suspects:
        if suspects:
            pool = new_pool(1)
            try:
                while suspects:
                    job = suspects.pop(0)
                    try:
                        sink(pool.submit(fn, job).result())
                    except BrokenProcessPool:
                        sink(_crashed_row(job))
                        break  # this pool is broken: the next suspect gets a new one
            except BaseException:
                _stop_workers(pool)
                raise
            pool.shutdown(wait=True)
            continue
        finished: set[str] = set()
        pool = new_pool(max(1, min(workers, len(queue))))
        try:
            futures = {pool.submit(fn, job): job for job in queue}
            for future in as_completed(futures):
                try:
                    row = future.result()
                except BrokenProcessPool:
                    continue
                sink(row)
                finished.add(futures[future].job_id)
        except BaseException:
            _stop_workers(pool)
            raise
        pool.shutdown(wait=True)
        queue = [job for job in queue if job.job_id not in finished]
        if queue:
            in_flight = 2 * workers + 1
            suspects, queue = queue[:in_flight], queue[in_flight:]
            _log.warning(
                "switchpot sweep: a worker process died; rerunning %d jobs one at a time to "
                "find the one that crashed",
                len(suspects),
            )


def _normalise_address(address: str) -> str:
    address = address.strip()
    full = address if "://" in address else f"tcp://{address}"
    if not re.fullmatch(r"(tcp|tls|ws|wss|ucx)://(\[[0-9a-fA-F:]+\]|[^\s:/\[\]]+):\d{1,5}", full):
        raise SweepError(
            f"--dask {shown(address)} is not a scheduler address: give PROTOCOL://HOST:PORT, e.g. "
            "tcp://127.0.0.1:8786 (what `dask scheduler` prints)."
        )
    return full


def _connect_dask(address: str, timeout: float) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address`` that has a worker."""
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise SweepError(
            "--dask needs Dask: pip install 'dask[distributed]' (or switchpot[cluster])."
        ) from exc
    try:
        # not the process's default client: a library call must not rewire the user's dask
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SweepError(
            f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({exc}); check "
            "the address (`dask scheduler` prints it) or start a cluster."
        ) from exc
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise SweepError(
            f"the Dask scheduler at {address} has no worker after {timeout:g} s; start some "
            f"with `dask worker {address} --nthreads 1`."
        ) from exc
    return client


def _run_dask(client: Any, jobs: list[Job], fn: Callable[[Job], dict], sink: RowSink) -> None:
    """Run ``jobs`` on the cluster of ``client``, giving every row to ``sink`` as it finishes (a
    job the cluster gives up on, e.g. ``KilledWorker`` after its workers died, is an
    ``error: <type>`` row)."""
    from dask.distributed import as_completed

    # warm up every worker in a task, i.e. in the executor thread that runs the jobs (the
    # navigator cache is per thread); workers that join later warm up on their first job
    warm = [
        client.submit(
            warm_up, *_bubble_sizes(jobs), workers=[address], allow_other_workers=False, pure=False
        )
        for address in client.scheduler_info()["workers"]
    ]
    client.gather(warm)
    # pure=False: the job function is deterministic, but a resumed or repeated sweep must run
    # its jobs again rather than be handed results the scheduler still holds from another client
    futures = client.map(fn, jobs, pure=False)
    job_of = {future.key: job for future, job in zip(futures, jobs, strict=True)}
    # the client is not the process's default, so as_completed is given its loop
    for future in as_completed(futures, loop=client.loop):
        job = job_of[future.key]
        try:
            row = future.result()
        except Exception as exc:  # e.g. KilledWorker: the cluster gave the job up
            row = run_job(job, functools.partial(_reraise, exc))
        sink(row)
        future.release()


def _reraise(exc: BaseException, scenario: Scenario) -> NavigationResult:
    raise exc
