"""One job run into one row: the row's columns and statuses, and what runs in a worker.

:func:`run_job` navigates a job's scenario with :func:`navigate_prepared` (the worker's prepared
navigator, reused across jobs) and returns its row, one value per :data:`COLUMNS`; an exception
becomes the row's status (:data:`STATUSES`, :data:`ENVIRONMENT_STATUS`, ``error: <type>``), never
the end of the sweep. :func:`warm_up` prepares a worker before its first job. These functions are
sent to worker processes (local pool or Dask), so they live at module level here, apart from the
executors that send them and from the log and tables that keep their rows.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import os
import socket
import threading
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal

from switchpot.errors import SwitchpotError
from switchpot.navigation.certificate import CERTIFICATE_COLUMNS as _CERTIFICATE_COLUMNS
from switchpot.summary import key_for
from switchpot.sweep.jobs import Job

if TYPE_CHECKING:  # the heavy modules are imported where they are needed (CLI start-up time)
    from switchpot.scenario import Scenario
    from switchpot.vehicles.unicycle import NavigationResult, UnicycleNavigator

#: The navigation certificate's scalar entries (``as_dict`` order), one column each: derived
#: from the class (:data:`switchpot.navigation.certificate.CERTIFICATE_COLUMNS`), named as in
#: a run's ``summary.json`` (``min_clearance_m``: :func:`switchpot.summary.key_for`).
CERTIFICATE_COLUMNS = tuple(key_for(name) for name in _CERTIFICATE_COLUMNS)

#: Columns that measure the machine, not the run: they differ between two sweeps of one spec.
TIMING_COLUMNS = ("wall_time_s", "job_time_s", "real_time_factor", "worker", "finished_at")

#: Every column of ``results.csv``, in order.
COLUMNS = (
    "job_id",
    "kind",
    "scenario",
    "source",
    "seed",
    "index",
    "bubble_size",
    "vehicle",
    "status",
    "error_type",
    "message",
    *CERTIFICATE_COLUMNS,
    "plan_bubbles",
    "simulated_time_s",
    *TIMING_COLUMNS,
    "fingerprint",
    "traceback",
)

#: Statuses in the order a tally lists them (then the ``error: ...`` ones, sorted).
STATUSES = ("ok", "certificate_failed", "no_path", "infeasible")

#: The status of a row that met a failure of its environment (an unwritable model cache, a full
#: disk), not of its scenario: a rerun retries these rows.
ENVIRONMENT_STATUS = "error: environment"


# -- running one job -----------------------------------------------------------------------------
# Per-thread cache of prepared navigators: a Dask worker may run several jobs at once in threads,
# and a navigator's FastFunction buffers must not be shared between threads.
_LOCAL = threading.local()
_NAVIGATOR_CACHE_SIZE = 8


@functools.lru_cache(maxsize=_NAVIGATOR_CACHE_SIZE)
def _compiled_unicycle(vehicle: Any) -> Any:
    from switchpot import codegen
    return codegen.compile_named("unicycle", **vehicle.as_dict())


def _prepared_navigator(scenario: Scenario) -> UnicycleNavigator:
    from switchpot.vehicles.unicycle import NavigationError, UnicycleNavigator

    if scenario.scene.dim != 2:
        raise NavigationError(
            f"the unicycle navigates in 2-D; the scene is {scenario.scene.dim}-D."
        )
    cache: dict = _LOCAL.__dict__.setdefault("navigators", {})
    own = scenario.model == "unicycle"
    vehicle = scenario.vehicle if own or hasattr(scenario.vehicle, "as_dict") else tuple(
        sorted(dict(scenario.vehicle).items())
    )
    # the layout's rest / spread are dicts (unhashable): its repr keys it
    key = (scenario.model, vehicle, repr(scenario.layout), scenario.control, scenario.settings)
    navigator = cache.get(key)
    if navigator is None:
        if own and scenario.layout == type(scenario.layout)():
            navigator = UnicycleNavigator(
                _compiled_unicycle(scenario.vehicle),
                scenario.scene,
                scenario.control,
                scenario.settings,
            )
        else:
            from switchpot.kinds.navigation import navigator_for

            navigator = navigator_for(scenario)
        navigator.prepare()
        if len(cache) >= _NAVIGATOR_CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = navigator
    # The navigator keeps no per-run state: its compiled loops and chi_m depend on the vehicle,
    # the limits and the settings only, so a shallow copy with another scene runs that scene
    # exactly as a fresh one would (checked bit for bit against kinds.navigation.navigate in the
    # tests).
    run = copy.copy(navigator)
    run.scene = scenario.scene
    return run


def navigate_prepared(scenario: Scenario) -> NavigationResult:
    """:func:`switchpot.kinds.navigation.navigate`, reusing this thread's prepared navigator.

    Preparing a navigator (compiling both closed loops, ``chi_m``) takes about 0.4 s, more than
    most random scenes take to navigate; a worker does it once per (vehicle, limits, settings).
    The result is bit-identical to ``kinds.navigation.navigate(scenario)``.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    NavigationResult
    """
    return _prepared_navigator(scenario).run(scenario.start, scenario.goal)


def warm_up(*bubble_sizes: Literal["fixed", "adaptive"] | None) -> None:
    """Compile the unicycle and prepare the Table 3.1 navigator in this process (and thread).

    The local pool runs it as each worker process's initializer and the Dask path on every worker,
    so the first job of each worker is not slower than the others (the model comes from the disk
    cache, so this takes about a second; an adaptive navigator's extra ``chi_m`` about 2 s more).

    Parameters
    ----------
    *bubble_sizes : {"fixed", "adaptive"} or None
        Prepare the navigator of each (``None``: the scenario's own); default the fixed one.
    """
    from switchpot.scenario import default_scenario

    job = Job("warm-up", "builtin", "maze", "built-in", "", scenario=default_scenario())
    for bubble_size in bubble_sizes or (None,):
        _prepared_navigator(dataclasses.replace(job, bubble_size=bubble_size).build())


def _status_of(exc: BaseException) -> str:
    from switchpot.codegen import CacheError
    from switchpot.errors import NoPathError

    if isinstance(exc, NoPathError):
        return "no_path"
    if isinstance(exc, (CacheError, OSError)):
        return ENVIRONMENT_STATUS
    if isinstance(exc, SwitchpotError):
        # NavigationError (start/goal clearance, a start infeasible in every bubble),
        # InfeasibleGainError, Start/GoalInsideObstacleError, a generator that could not place
        # its circles: the problem as posed has no certified run
        return "infeasible"
    return f"error: {type(exc).__name__}"


def _missed(c: dict[str, Any]) -> str:
    """Which parts of a certificate failed, in words (the message of a certificate_failed row)."""
    missed = [
        text
        for failed, text in (
            (c["max_torque_ratio"] > 1.0, f"torque ratio {c['max_torque_ratio']:.3g} > 1"),
            (
                c["max_kinetic_ratio"] > 1.0,
                f"kinetic-energy ratio {c['max_kinetic_ratio']:.3g} > 1",
            ),
            (c["min_clearance"] <= 0.0, f"collision (clearance {c['min_clearance']:.3g} m)"),
            (c["left_bubble"], "left its bubble"),
            (not c["lyapunov_monotone"], "Lyapunov function rose"),
            (
                not c["goal_reached"],
                f"goal not reached in {c['time']:.0f} s (position error "
                f"{c['final_position_error']:.3g} m, heading error "
                f"{c['final_heading_error']:.3g} rad)",
            ),
        )
        if failed
    ]
    return "; ".join(missed)


def run_job(
    job: Job, navigate_fn: Callable[[Scenario], NavigationResult] | None = None
) -> dict[str, Any]:
    """Run one job and return its row; never raises (an exception becomes the row's status).

    Parameters
    ----------
    job : Job
    navigate_fn : callable, optional
        ``Scenario -> NavigationResult``; default :func:`navigate_prepared`. Tests pass others.

    Returns
    -------
    dict
        One value for every name in :data:`COLUMNS` (``None`` where it does not apply).
    """
    started = time.perf_counter()
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(
        job_id=job.job_id,
        kind=job.kind,
        scenario=job.name,
        source=job.source,
        seed=job.seed,
        index=job.index,
        bubble_size=job.effective_bubble_size,
        vehicle=job.effective_vehicle,
        fingerprint=job.fingerprint,
    )
    try:
        result = (navigate_fn or navigate_prepared)(job.build())
    except Exception as exc:  # recorded, never fatal: one bad job must not stop a sweep
        row["status"] = _status_of(exc)
        row["error_type"] = f"{type(exc).__module__}.{type(exc).__qualname__}"
        row["message"] = str(exc)[:2000]
        if row["status"].startswith("error"):
            row["traceback"] = "".join(traceback.format_exception(exc))[-4000:]
    else:
        certificate = result.certificate.as_dict()
        row.update({key_for(k): certificate[k] for k in _CERTIFICATE_COLUMNS})
        row["status"] = "ok" if certificate["holds"] else "certificate_failed"
        if not certificate["holds"]:
            row["message"] = _missed(certificate)
        row["plan_bubbles"] = len(result.plan)
        row["simulated_time_s"] = float(result.t[-1])
        row["wall_time_s"] = float(result.wall_time)
        row["real_time_factor"] = float(result.real_time_factor)
    row["job_time_s"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["finished_at"] = time.time()
    return row
