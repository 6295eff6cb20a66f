"""Batch runs of the unicycle navigation: ``switchpot sweep``.

A *sweep spec* is a list of items, each one of

* a built-in scenario name (``maze``),
* the path of a scenario TOML file (a glob such as ``scenarios/*.toml`` or a folder of ``.toml``
  files is expanded here too, for shells that do not),
* the name of an example navigation file shipped with switchpot (``two_rooms``),
* ``random:N``: ``N`` random 2-D scenes (:func:`random_scenario`), scene ``k`` seeded by
  :func:`scene_seed` ``(master_seed, k)``, so any one of them can be rebuilt alone.

Each job plans and navigates its scenario (no figures: :func:`navigate_prepared`, which is
:func:`switchpot.runner.navigate` bit for bit but reuses the worker's prepared navigator) and
yields one *row*: the job id, the seed, the bubble size it ran with
(``NavigationSettings.bubble_size``), a status (``ok``, ``certificate_failed``, ``no_path``,
``infeasible`` or ``error: <type>``), every :class:`~switchpot.switching.Certificate` field, the
simulated time, the wall times, the real-time factor and the plan's size. A run that raises one
of our :class:`~switchpot.models.errors.SwitchpotError` is a row with that status; anything else is
a row
with status ``error: <type>``, its message and traceback: one bad job never stops a sweep.

Rows are appended, as they finish, to ``results.jsonl`` in the output folder (one JSON object a
line, flushed and fsync'd, so a killed sweep loses at most the line being written). At the end
``results.csv`` and ``results.json`` (rows sorted by job id) are written atomically. A sweep
started again on the same folder resumes: jobs whose id (and fingerprint: the scenario file's
bytes or the random generator's settings) is already in ``results.jsonl`` are not run again; a
truncated last line, from a sweep killed while writing it, is dropped and its job redone.

Executors: a local :class:`concurrent.futures.ProcessPoolExecutor` (``workers`` processes,
default ``os.cpu_count()``), or a Dask cluster (``dask.distributed.Client(address)``, imported
only then). Both run the same job function, and rows are sorted by job id before any table is
written, so the tables do not depend on the executor or on the completion order; only the timing
columns (:data:`TIMING_COLUMNS`) differ between two sweeps of the same spec.

Examples
--------
>>> from switchpot.sweep import parse_spec, run_sweep          # doctest: +SKIP
>>> report = run_sweep(parse_spec(["random:200", "maze"], seed=7), "sweeps/r200", workers=2)
>>> report.tally, report.holds_fraction
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import csv
import dataclasses
import functools
import glob
import hashlib
import io
import json
import math
import os
import re
import signal
import socket
import sys
import threading
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from switchpot import interrupts
from switchpot.models.errors import SwitchpotError, shown

if TYPE_CHECKING:  # the heavy modules are imported where they are needed (CLI start-up time)
    from switchpot.scenario import Scenario
    from switchpot.vehicles.unicycle import NavigationResult, UnicycleNavigator

__all__ = [
    "CERTIFICATE_COLUMNS",
    "COLUMNS",
    "TIMING_COLUMNS",
    "Job",
    "RandomSceneSettings",
    "SweepError",
    "SweepReport",
    "WorkerCrashed",
    "add_sweep_subcommand",
    "deterministic_rows",
    "main",
    "navigate_prepared",
    "parse_spec",
    "random_scenario",
    "read_results",
    "run_job",
    "run_sweep",
    "scene_seed",
    "tally",
]

#: File names inside the output folder.
LOG_NAME, CSV_NAME, JSON_NAME, LOCK_NAME = (
    "results.jsonl",
    "results.csv",
    "results.json",
    ".sweep.lock",
)

#: Bumped whenever :func:`random_scenario` would draw a different scene for the same seed: it is
#: part of every random job's fingerprint, so a resumed sweep redoes scenes that changed.
RANDOM_GENERATOR_VERSION = 1

#: The :class:`~switchpot.switching.Certificate` fields (``as_dict`` order), one column each.
CERTIFICATE_COLUMNS = (
    "max_torque_ratio",
    "max_kinetic_ratio",
    "min_clearance",
    "left_bubble",
    "max_lyapunov_increase",
    "lyapunov_tolerance",
    "goal_reached",
    "final_position_error",
    "final_heading_error",
    "switches",
    "time",
    "stalled",
    "lyapunov_monotone",
    "holds",
)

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

#: Values of ``--bubble-size`` (``NavigationSettings.bubble_size``).
BUBBLE_SIZES = ("fixed", "adaptive")


class SweepError(SwitchpotError):
    """A sweep that cannot start: an unknown spec item, a bad option, an unreachable Dask
    scheduler, an output folder in use by another sweep."""


# -- random scenes -------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RandomSceneSettings:
    """How :func:`random_scenario` draws a scene.

    Attributes
    ----------
    size : tuple of float
        Range ``(low, high)`` of the square room's side [m]; the room's walls are obstacles.
    circles : tuple of int
        Range ``(low, high)`` (inclusive) of the number of round obstacles.
    coverage : tuple of float
        Range of the fraction of the room covered by circles (see
        :func:`switchpot.maps.random_circles`).
    clearance_margin : float
        Start and goal keep a clearance of ``clearance_margin * Ro`` from every obstacle and
        wall, ``Ro = sigma_o Ri`` the robot's bubble radius (Table 3.1: 0.406 m). Must be
        ``> 1``: the navigator refuses a clearance below ``Ro``, and exactly ``Ro`` from a wall
        rounds below it.

    Notes
    -----
    With the defaults (3-5 m rooms, 2-8 circles, 5-20 % coverage), over 1000 scenes (master seed
    2005, ``benchmarks/bench_sweep.py``) 63 % of the runs hold their certificate (about 0.2 s of
    wall time each), 4 % have no path, and 33 % hold every bound but miss the goal within
    ``t_max``: the robot stops next to an obstacle where the straight bubble step is blocked and
    switches, every decision, to a sideways bubble that does not move it (more often with more
    circles). Those take the full ``t_max`` (1-3 s of wall time).
    """

    size: tuple[float, float] = (3.0, 5.0)
    circles: tuple[int, int] = (2, 8)
    coverage: tuple[float, float] = (0.05, 0.2)
    clearance_margin: float = 1.05

    def __post_init__(self) -> None:
        lo, hi = self.size
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise SweepError(
                f"RandomSceneSettings.size = {shown(self.size)} needs 0 < low <= high [m]."
            )
        if not (0 <= self.circles[0] <= self.circles[1]):
            raise SweepError(
                f"RandomSceneSettings.circles = {shown(self.circles)} needs 0 <= low <= high."
            )
        if not (0 < self.coverage[0] <= self.coverage[1] < 0.7):
            raise SweepError(
                f"RandomSceneSettings.coverage = {shown(self.coverage)} needs 0 "
                "< low <= high < 0.7."
            )
        if not (math.isfinite(self.clearance_margin) and self.clearance_margin > 1.0):
            raise SweepError(
                f"RandomSceneSettings.clearance_margin = {shown(self.clearance_margin)} must be > "
                "1 (start and goal need a clearance of at least Ro)."
            )


def scene_seed(master_seed: int, index: int) -> int:
    """The seed of scene ``index`` of a ``random:N`` sweep with ``master_seed``.

    It is drawn from ``numpy.random.SeedSequence(master_seed, spawn_key=(index,))`` (the
    ``index``-th child of the master sequence), so scene ``k`` does not depend on ``N`` or on the
    other scenes, and distinct ``(master_seed, index)`` give statistically independent scenes.

    Parameters
    ----------
    master_seed : int
        ``>= 0``.
    index : int
        ``>= 0``.

    Returns
    -------
    int
        In ``[0, 2**63)``, for :func:`random_scenario`.
    """
    if master_seed < 0 or index < 0:
        raise SweepError(
            f"seeds and indices must be >= 0, got {shown(master_seed)}, {shown(index)}."
        )
    sequence = np.random.SeedSequence(int(master_seed), spawn_key=(int(index),))
    return int(sequence.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def random_scenario(
    seed: int,
    *,
    settings: RandomSceneSettings = RandomSceneSettings(),  # noqa: B008 (frozen, immutable)
    name: str | None = None,
) -> Scenario:
    """A random 2-D unicycle scenario, the same for the same ``seed`` and ``settings``.

    A square room of side ``size`` with ``n`` random circles
    (:func:`switchpot.maps.random_circles`); start and goal in opposite corners (which diagonal
    and which way is random) with clearance ``>= clearance_margin * Ro``; random start and goal
    headings in ``[-pi, pi)``. Vehicle, control limits and simulation settings are Table 3.1's.

    Parameters
    ----------
    seed : int
        E.g. from :func:`scene_seed`.
    settings : RandomSceneSettings, optional
    name : str, optional
        Default ``random-<seed>``.

    Returns
    -------
    Scenario
        ``source = "random_scenario(seed=<seed>)"``. A path need not exist (the run is then a
        ``no_path`` row).
    """
    from switchpot.geometry import Scene
    from switchpot.maps import random_circles
    from switchpot.scenario import Scenario
    from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1

    rng = np.random.default_rng(int(seed))
    size = float(rng.uniform(*settings.size))
    n = int(rng.integers(settings.circles[0], settings.circles[1] + 1))
    coverage = float(rng.uniform(*settings.coverage))
    mirror, swap = bool(rng.integers(2)), bool(rng.integers(2))
    heading_start, heading_goal = rng.uniform(-math.pi, math.pi, size=2)
    control = UNICYCLE_CONTROL_TABLE_3_1
    problem = random_circles(
        n,
        size,
        int(rng.integers(2**31)),
        coverage=coverage,
        robot_radius=control.Ri,
        free_radius=settings.clearance_margin * control.Ro,
    )
    centres, start, goal = problem.scene.ball_centres.copy(), problem.start, problem.goal
    if mirror:  # x -> size - x: the other diagonal of the room
        centres[:, 0] = size - centres[:, 0]
        start, goal = np.array([size - start[0], start[1]]), np.array([size - goal[0], goal[1]])
    if swap:
        start, goal = goal, start
    scene = Scene(
        2, ball_centres=centres, ball_radii=problem.scene.ball_radii, bounds=([0, 0], [size, size])
    )
    return Scenario(
        name=name or f"random-{seed}",
        scene=scene,
        start=np.array([*start, heading_start]),
        goal=np.array([*goal, heading_goal]),
        source=f"random_scenario(seed={seed})",
    )


# -- jobs and specs ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Job:
    """One run of a sweep.

    Attributes
    ----------
    job_id : str
        Unique in a sweep, stable across runs: ``random:<master seed>:<k>`` (``k`` zero-padded
        to 5 digits), ``builtin:<name>`` or ``file:<path>``. Tables are sorted by it (digits
        compared as numbers).
    kind : {"random", "builtin", "file"}
    name : str
        Scenario name.
    source : str
        File path, ``built-in`` or the random generator call.
    fingerprint : str
        Hash of what the job runs (file bytes, generator settings and seed); resume skips a job
        only when its id *and* fingerprint are in the log.
    seed : int or None
        Scene seed (random jobs).
    index : int or None
        ``k`` of ``random:N`` (random jobs).
    scenario : Scenario or None
        The loaded scenario (file and built-in jobs); random jobs build theirs in the worker.
    scenes : RandomSceneSettings or None
        Generator settings (random jobs).
    bubble_size : {"fixed", "adaptive"} or None
        Overrides the scenario's ``NavigationSettings.bubble_size`` (``switchpot sweep
        --bubble-size``); ``None`` keeps the scenario's own.
    """

    job_id: str
    kind: Literal["random", "builtin", "file"]
    name: str
    source: str
    fingerprint: str
    seed: int | None = None
    index: int | None = None
    scenario: Scenario | None = None
    scenes: RandomSceneSettings | None = None
    bubble_size: Literal["fixed", "adaptive"] | None = None

    def build(self) -> Scenario:
        """The scenario this job navigates."""
        if self.scenario is not None:
            scenario = self.scenario
        else:
            assert self.seed is not None and self.scenes is not None
            scenario = random_scenario(self.seed, settings=self.scenes, name=self.name)
        if self.bubble_size is None or self.bubble_size == scenario.settings.bubble_size:
            return scenario
        settings = dataclasses.replace(scenario.settings, bubble_size=self.bubble_size)
        return dataclasses.replace(scenario, settings=settings)

    @property
    def effective_bubble_size(self) -> Literal["fixed", "adaptive"]:
        """The ``NavigationSettings.bubble_size`` this job runs with (the ``bubble_size``
        column): the override, else the scenario's own (random scenes have the defaults).

        Read from the job without building it: a random scene is only drawn in the worker.
        """
        if self.bubble_size is not None:
            return self.bubble_size
        from switchpot.vehicles.unicycle import NavigationSettings

        own = self.scenario.settings if self.scenario is not None else NavigationSettings()
        return own.bubble_size


def _digest(*parts: object) -> str:
    return hashlib.sha256("\x1f".join(map(str, parts)).encode()).hexdigest()[:16]


#: The most random scenes one sweep takes (a 1000-scene sweep takes ~3 min on 2 cores, so this is
#: days of work; a larger count is a typo that would only fill the memory with jobs).
MAX_RANDOM_SCENES = 100_000


def _random_jobs(count: int, master_seed: int, scenes: RandomSceneSettings) -> list[Job]:
    jobs = []
    for k in range(count):
        seed = scene_seed(master_seed, k)
        jobs.append(
            Job(
                job_id=f"random:{master_seed}:{k:05d}",
                kind="random",
                name=f"random-{master_seed}-{k:05d}",
                source=f"random_scenario(seed={seed})",
                fingerprint=_digest("random", RANDOM_GENERATOR_VERSION, seed, scenes),
                seed=seed,
                index=k,
                scenes=scenes,
            )
        )
    return jobs


def _navigation_files(item: str, paths: list[str]) -> list[str]:
    """The navigation scenario files among ``paths`` (what a glob or folder matched); the
    others (experiment, wheeled pendulum, helicopter files are run by ``switchpot run``) are
    named on stderr and left out. A malformed file is not left out: it fails in
    :func:`_file_job` with its own message."""
    from switchpot.scenario import ScenarioError, scenario_kind

    kept, skipped = [], []
    for path in paths:
        try:
            kind = scenario_kind(path)
        except ScenarioError:
            kind = "navigation"
        if kind == "navigation":
            kept.append(path)
        else:
            skipped.append(f"{path} ({kind})")
    if skipped:
        print(
            f"switchpot sweep: {shown(item)}: leaving out {len(skipped)} file(s) of another kind "
            f"(the sweep runs navigation scenarios; use switchpot run for these): "
            + ", ".join(skipped),
            file=sys.stderr,
        )
    if not kept:
        raise SweepError(
            f"sweep spec item {shown(item)}: no navigation scenario among its {len(paths)} file(s)."
        )
    return kept


def _file_job(path: str) -> Job:
    from switchpot.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(path)
        data = Path(path).read_bytes()
    except (ScenarioError, OSError) as exc:
        raise SweepError(f"sweep spec item {shown(path)}: {exc}") from exc
    return Job(
        job_id=f"file:{Path(os.path.normpath(path)).as_posix()}",
        kind="file",
        name=scenario.name,
        source=str(path),
        fingerprint=_digest("file", hashlib.sha256(data).hexdigest()),
        scenario=scenario,
    )


def _with_bubble_size(job: Job, bubble_size: Literal["fixed", "adaptive"] | None) -> Job:
    """``job`` run with ``bubble_size`` (``None``: the scenario's own).

    The fingerprint folds in the bubble size the job runs with, unless it is "fixed", the size
    of every log written before adaptive bubbles existed (and the default until then): a fixed
    run resumes such a log, and a row of one size is never taken for a run of the other (a log
    of fixed runs is not resumed by the adaptive default). Job ids stay the same.
    """
    if bubble_size is not None:
        job = dataclasses.replace(job, bubble_size=bubble_size)
    size = job.effective_bubble_size
    if size != "fixed":
        job = dataclasses.replace(job, fingerprint=_digest(job.fingerprint, "bubble_size", size))
    return job


def parse_spec(
    items: Sequence[str],
    *,
    seed: int = 0,
    scenes: RandomSceneSettings = RandomSceneSettings(),  # noqa: B008 (frozen, immutable)
    bubble_size: Literal["fixed", "adaptive"] | None = None,
) -> list[Job]:
    """The jobs of a sweep spec, in spec order (duplicates dropped).

    Parameters
    ----------
    items : sequence of str
        Built-in names, ``.toml`` paths, globs or folders of them, ``random:N``.
    seed : int, optional
        Master seed of the ``random:N`` items (``>= 0``).
    scenes : RandomSceneSettings, optional
    bubble_size : {"fixed", "adaptive"}, optional
        Run every job with this ``NavigationSettings.bubble_size`` (default: each scenario's
        own; "fixed" for the built-in maze and the random scenes).

    Returns
    -------
    list of Job

    Raises
    ------
    SweepError
        An empty spec, an unknown name, an unknown ``bubble_size``, a glob that matches
        nothing, a malformed ``random:N``, a scenario file that does not load (the message says
        which item and why).
    """
    from switchpot import examples
    from switchpot.scenario import BUILTIN

    if not items:
        raise SweepError(
            "the sweep spec is empty: give scenario files, built-in names or random:N."
        )
    if not (isinstance(seed, int) and seed >= 0):
        raise SweepError(f"--seed must be an integer >= 0, got {shown(seed)}.")
    if bubble_size not in (None, *BUBBLE_SIZES):
        raise SweepError(
            f"--bubble-size must be one of {', '.join(BUBBLE_SIZES)}, got {shown(bubble_size)}."
        )
    jobs: list[Job] = []
    for item in items:
        if item.startswith("random:"):
            count = item.removeprefix("random:")
            if not (count.isdigit() and int(count) > 0):
                raise SweepError(
                    f"sweep spec item {shown(item)}: write random:N with N a positive integer "
                    "(e.g. random:200)."
                )
            if int(count) > MAX_RANDOM_SCENES:
                raise SweepError(
                    f"sweep spec item {shown(item)}: at most "
                    f"random:{MAX_RANDOM_SCENES} in one sweep "
                    f"(a typo? {int(count):,} scenes would take years); split a larger study "
                    "into sweeps with different --seed values."
                )
            jobs += _random_jobs(int(count), seed, scenes)
        elif item in BUILTIN:
            jobs.append(
                Job(
                    job_id=f"builtin:{item}",
                    kind="builtin",
                    name=item,
                    source="built-in",
                    fingerprint=_digest("builtin", item),
                    scenario=BUILTIN[item](),
                )
            )
        elif glob.has_magic(item) or Path(item).is_dir():
            if glob.has_magic(item):
                matches = sorted(glob.glob(item))
                if not matches:
                    raise SweepError(f"sweep spec item {shown(item)}: the pattern matches no file.")
            else:
                matches = sorted(str(p) for p in Path(item).glob("*.toml"))
                if not matches:
                    raise SweepError(
                        f"sweep spec item {shown(item)}: the folder has no .toml scenario."
                    )
            navigation = _navigation_files(item, matches)
            jobs += [_file_job(m) for m in navigation]
        elif item.endswith(".toml") or Path(item).exists():
            jobs.append(_file_job(item))
        elif item in examples.names():
            jobs.append(_file_job(str(examples.path(item))))
        else:
            raise SweepError(
                f"unknown sweep spec item {shown(item)}: give a built-in unicycle scenario "
                f"({', '.join(sorted(BUILTIN))}), an example navigation file by name (such as "
                "two_rooms), the path of a .toml scenario file (or a glob or folder of them), "
                "or random:N."
            )
    unique: dict[str, Job] = {}
    for job in jobs:
        unique.setdefault(job.job_id, job)
    return [_with_bubble_size(job, bubble_size) for job in unique.values()]


# -- running one job -----------------------------------------------------------------------------
# Per-thread cache of prepared navigators: a Dask worker may run several jobs at once in threads,
# and a navigator's FastFunction buffers must not be shared between threads.
_LOCAL = threading.local()
_NAVIGATOR_CACHE_SIZE = 8


@functools.lru_cache(maxsize=_NAVIGATOR_CACHE_SIZE)
def _compiled_unicycle(vehicle: Any) -> Any:
    from switchpot import codegen, models
    return codegen.compile(models.get("unicycle", **vehicle.as_dict()))


def _prepared_navigator(scenario: Scenario) -> UnicycleNavigator:
    from switchpot.vehicles.unicycle import NavigationError, UnicycleNavigator

    if scenario.scene.dim != 2:
        raise NavigationError(
            f"the unicycle navigates in 2-D; the scene is {scenario.scene.dim}-D."
        )
    cache: dict = _LOCAL.__dict__.setdefault("navigators", {})
    key = (scenario.vehicle, scenario.control, scenario.settings)
    navigator = cache.get(key)
    if navigator is None:
        navigator = UnicycleNavigator(
            _compiled_unicycle(scenario.vehicle),
            scenario.scene,
            scenario.control,
            scenario.settings,
        )
        navigator.prepare()
        if len(cache) >= _NAVIGATOR_CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = navigator
    # The navigator keeps no per-run state: its compiled loops and chi_m depend on the vehicle,
    # the limits and the settings only, so a shallow copy with another scene runs that scene
    # exactly as a fresh one would (checked bit for bit against runner.navigate in the tests).
    run = copy.copy(navigator)
    run.scene = scenario.scene
    return run


def navigate_prepared(scenario: Scenario) -> NavigationResult:
    """:func:`switchpot.runner.navigate`, reusing this thread's prepared navigator.

    Preparing a navigator (compiling both closed loops, ``chi_m``) takes about 0.4 s, more than
    most random scenes take to navigate; a worker does it once per (vehicle, limits, settings).
    The result is bit-identical to ``runner.navigate(scenario)``.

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


#: The status of a row that met a failure of its environment (an unwritable model cache, a full
#: disk), not of its scenario: a rerun retries these rows.
ENVIRONMENT_STATUS = "error: environment"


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
        row.update({k: certificate[k] for k in CERTIFICATE_COLUMNS})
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


# -- the results log and tables ------------------------------------------------------------------
def _natural_key(job_id: str) -> tuple:
    # re.split with a group alternates text and digits, so the tuples compare position by position
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", job_id))


def read_results(out: str | Path, *, repair: bool = False) -> dict[str, dict[str, Any]]:
    """The rows of ``out/results.jsonl`` by job id (the last line of an id wins).

    Parameters
    ----------
    out : path
        The sweep's output folder.
    repair : bool, optional
        Rewrite the log without its unreadable lines (a truncated last line from a killed sweep),
        so that appending to it is safe again.

    Returns
    -------
    dict
        ``job_id -> row``; empty when there is no log.
    """
    path = Path(out) / LOG_NAME
    if not path.exists():
        return {}
    raw = path.read_bytes()
    rows: dict[str, dict[str, Any]] = {}
    good: list[bytes] = []
    lines = raw.split(b"\n")
    for number, line in enumerate(lines):
        if not line.strip():
            continue
        complete = number < len(lines) - 1  # the last piece has no newline: cut mid-write
        try:
            row = json.loads(line) if complete else None
        except ValueError:
            row = None
        if not isinstance(row, dict) or not isinstance(row.get("job_id"), str):
            continue
        rows[row["job_id"]] = row
        good.append(line + b"\n")
    if repair and b"".join(good) != raw:
        from switchpot.outputs import write_atomically

        write_atomically(path, b"".join(good))
    return rows


def _append(handle: io.BufferedWriter, row: dict[str, Any]) -> None:
    handle.write(json.dumps(row).encode() + b"\n")
    handle.flush()
    os.fsync(handle.fileno())  # a finished job survives a power cut, not just a kill


def tally(rows: Iterable[dict[str, Any]]) -> dict[str, int]:
    """Count rows by status, in the order ``ok, certificate_failed, no_path, infeasible,
    error: ...`` (statuses with no row left out)."""
    counts = Counter(row["status"] for row in rows)
    order = [s for s in STATUSES if s in counts] + sorted(set(counts) - set(STATUSES))
    return {s: counts[s] for s in order}


def deterministic_rows(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` without the :data:`TIMING_COLUMNS`, sorted by job id: what two sweeps of one
    spec must agree on exactly (whatever the executor)."""
    drop = set(TIMING_COLUMNS)
    return [
        {k: v for k, v in row.items() if k not in drop}
        for row in sorted(rows, key=lambda r: _natural_key(r["job_id"]))
    ]


def _csv_bytes(rows: Sequence[dict[str, Any]]) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        # repr of a float round-trips exactly, so the CSV keeps the certificate bit for bit
        writer.writerow(["" if row.get(c) is None else row[c] for c in COLUMNS])
    return buffer.getvalue().encode()


def _write_tables(out: Path, rows: Sequence[dict[str, Any]]) -> tuple[Path, Path]:
    from switchpot.outputs import write_atomically

    counts = tally(rows)
    table = {
        "columns": list(COLUMNS),
        "jobs": len(rows),
        "tally": counts,
        "holds": sum(1 for r in rows if r.get("holds")),
        "rows": list(rows),
    }
    write_atomically(out / CSV_NAME, _csv_bytes(rows))
    write_atomically(out / JSON_NAME, json.dumps(table, indent=1).encode() + b"\n")
    return out / CSV_NAME, out / JSON_NAME


@dataclasses.dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    out : pathlib.Path
        Output folder.
    rows : list of dict
        One row per finished job of the spec, sorted by job id (what the tables hold).
    ran : int
        Jobs run by this call.
    skipped : int
        Jobs found finished in ``results.jsonl`` (resumed).
    executor : str
        ``"pool (N workers)"`` or ``"dask <address>"``.
    wall_time : float
        [s].
    files : tuple of pathlib.Path
        ``results.jsonl``, ``results.csv``, ``results.json``.
    """

    out: Path
    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    executor: str
    wall_time: float
    files: tuple[Path, ...]

    @property
    def tally(self) -> dict[str, int]:
        """Rows by status (see :func:`tally`)."""
        return tally(self.rows)

    @property
    def holds_fraction(self) -> float:
        """Fraction of the finished jobs whose certificate holds (``nan`` with no rows)."""
        if not self.rows:
            return math.nan
        return sum(1 for r in self.rows if r.get("holds")) / len(self.rows)


# -- executors -----------------------------------------------------------------------------------
RowSink = Callable[[dict[str, Any]], None]


def _crashed_row(job: Job) -> dict[str, Any]:
    """The row of a job whose worker process died while running it (alone, so it is the cause:
    a segfault, ``os._exit``, the out-of-memory killer)."""
    return run_job(job, functools.partial(_reraise, WorkerCrashed(_CRASH_MESSAGE)))


class WorkerCrashed(RuntimeError):
    """The worker process running a job died (recorded as status ``error: WorkerCrashed``)."""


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
            print(
                f"switchpot sweep: a worker process died; rerunning {len(suspects)} jobs one at "
                "a time to find the one that crashed",
                file=sys.stderr,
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


# -- command line --------------------------------------------------------------------------------
SWEEP_DESCRIPTION = """\
Run many unicycle navigations and tabulate their certificates.

SPEC items: built-in scenario names (maze), navigation .toml files (globs and folders are expanded;
files of other kinds found there are named and left out: `switchpot run` runs those),
or random:N for N random 2-D scenes (3-5 m rooms with 2-8 circles, start and goal at least
1.05 Ro from every obstacle, random headings), scene k seeded from --seed so it can be rebuilt
alone (switchpot.sweep.random_scenario(switchpot.sweep.scene_seed(SEED, k))).

Each finished run is appended to OUT/results.jsonl at once; at the end OUT/results.csv and
OUT/results.json (one row per run, sorted by job id: bubble size, status, every certificate field,
simulated time, wall time, real-time factor, plan size) are rewritten. Statuses: ok,
certificate_failed (a bound or the goal was missed), no_path, infeasible (start/goal too close
to an obstacle, no certified gain), error: environment (the model cache or the disk
failed: fix it and rerun, such rows are retried), error: <type> (a bug; the row keeps the
traceback).

Running the same command again resumes: finished runs are not redone (--fresh starts over).
Runs go to a local process pool (--workers), or with --dask ADDRESS to a Dask cluster, with the
same results: only the timing columns differ.

examples:
  switchpot sweep random:200 --seed 7 --out sweeps/r200 --workers 2
  switchpot sweep scenarios/*.toml maze --out sweeps/files
  switchpot sweep random:1000 --dask tcp://127.0.0.1:8786 --out sweeps/r1000
  switchpot sweep scenarios/*.toml --dask tcp://127.0.0.1:8786
      (a cluster: `dask scheduler` and `dask worker tcp://127.0.0.1:8786 --nthreads 1`;
       Dask is an optional dependency: pip install 'switchpot[cluster]')

exit codes: 0 every run finished (whatever its status), 2 bad input (unknown spec item,
unreachable scheduler...), 130 interrupted (Ctrl-C; run the same command again to resume).
"""


def _cmd_sweep(args: argparse.Namespace) -> int:
    from switchpot.outputs import check_output_folder

    jobs = parse_spec(args.spec, seed=args.seed, bubble_size=args.bubble_size)
    check_output_folder(args.out)
    if args.dask is None:
        # an unusable model cache fails here with exit 2, not in every worker as a crash row
        from switchpot import codegen, models

        codegen.compile(models.get("unicycle"))
    if args.dask is not None and args.workers is not None:
        print(
            "switchpot sweep: --workers is ignored with --dask (the cluster's workers run the "
            "jobs)",
            file=sys.stderr,
        )
    where = (
        args.dask if args.dask is not None else f"a local pool of {args.workers or os.cpu_count()}"
    )
    print(f"switchpot sweep: {len(jobs)} runs on {where} -> {args.out}")
    try:
        report = run_sweep(
            jobs,
            args.out,
            workers=args.workers,
            dask=args.dask,
            dask_timeout=args.dask_timeout,
            resume=not args.fresh,
            progress=not args.no_progress,
        )
    except KeyboardInterrupt as interrupt:  # Ctrl-C, or SIGTERM through switchpot.interrupts
        finished = len(read_results(args.out)) if Path(args.out).is_dir() else 0
        print(
            f"switchpot sweep: {interrupts.describe(interrupt)} with {finished} runs in "
            f"{args.out}/{LOG_NAME} (tables written, workers stopped); run the same command "
            "again to resume",
            file=sys.stderr,
        )
        return interrupts.exit_code(interrupt)  # 130 or 143, the shell's codes
    counts = report.tally
    print(
        f"  {len(report.rows)} of {len(jobs)} runs finished ({report.ran} now, {report.skipped} "
        f"resumed) in {report.wall_time:.1f} s on {report.executor}"
    )
    print("  tally: " + (", ".join(f"{s} {n}" for s, n in counts.items()) or "nothing run"))
    holds = sum(1 for r in report.rows if r.get("holds"))
    if report.rows:
        print(
            f"  certificate holds: {holds}/{len(report.rows)} ({100 * report.holds_fraction:.1f} %)"
        )
    print("  wrote " + ", ".join(str(f) for f in report.files))
    return 0


def add_sweep_subcommand(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``sweep`` to the ``switchpot`` command line.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``parser.add_subparsers()`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``sweep`` parser; ``args.run(args)`` runs it and returns the exit code (a
        :class:`SweepError` propagates, for the caller to turn into exit code 2).
    """
    p = subparsers.add_parser(
        "sweep",
        help="run many scenarios or random scenes, tabulate their certificates (resumable)",
        description=SWEEP_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "spec", nargs="+", metavar="SPEC", help="scenario files, built-in names, random:N"
    )
    p.add_argument(
        "--seed", type=int, default=0, help="master seed of the random:N scenes (default 0)"
    )
    p.add_argument(
        "--out", default="out/sweep", metavar="DIR", help="output folder (default out/sweep)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the number of CPUs)",
    )
    p.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask cluster whose scheduler is at ADDRESS (e.g. tcp://127.0.0.1:8786)",
    )
    p.add_argument(
        "--dask-timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="wait this long for the scheduler and a worker (default 10)",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--resume",
        action="store_true",
        default=True,
        help="skip the runs already in OUT/results.jsonl (the default)",
    )
    group.add_argument(
        "--fresh", action="store_true", help="start over: delete OUT's results first"
    )
    p.add_argument(
        "--bubble-size",
        choices=BUBBLE_SIZES,
        default=None,
        help="travelling bubbles of the fixed radius Ro (what the scenarios say: the default) or "
        "adaptive ones that shrink to pass narrower gaps (NavigationSettings.bubble_size); "
        "adaptive runs have their own resume fingerprints",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=_cmd_sweep)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m switchpot.sweep ...``: the ``sweep`` subcommand alone; returns the exit code
    (2 on a :class:`~switchpot.models.errors.SwitchpotError`, like ``switchpot``)."""
    parser = argparse.ArgumentParser(prog="switchpot")
    add_sweep_subcommand(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.run(args)
    except SwitchpotError as exc:
        print(f"switchpot sweep: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
