"""Batch runs of the unicycle navigation: ``switchpot sweep``.

A *sweep spec* is a list of items, each one of

* a built-in scenario name (``maze``),
* the path of a scenario TOML file (a glob such as ``scenarios/*.toml`` or a folder of ``.toml``
  files is expanded here too, for shells that do not),
* the name of an example navigation file shipped with switchpot (``two_rooms``),
* ``random:N``: ``N`` random 2-D scenes (:func:`random_scenario`), scene ``k`` seeded by
  :func:`scene_seed` ``(master_seed, k)``, so any one of them can be rebuilt alone.

Each job plans and navigates its scenario (no figures: :func:`navigate_prepared`, which is
:func:`switchpot.kinds.navigation.navigate` bit for bit but reuses the worker's prepared
navigator) and yields one *row*: the job id, the seed, the bubble size it ran with
(``NavigationSettings.bubble_size``), a status (``ok``, ``certificate_failed``, ``no_path``,
``infeasible`` or ``error: <type>``), every :class:`~switchpot.vehicles.unicycle.Certificate`
field, the simulated time, the wall times, the real-time factor and the plan's size. A run that
raises one of our :class:`~switchpot.errors.SwitchpotError` is a row with that status;
anything else is a row with status ``error: <type>``, its message and traceback: one bad job
never stops a sweep.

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

from switchpot.errors import SweepError, WorkerCrashed
from switchpot.sweep.cli import SWEEP_DESCRIPTION, add_sweep_subcommand, main
from switchpot.sweep.jobs import (
    BUBBLE_SIZES,
    MAX_RANDOM_SCENES,
    RANDOM_GENERATOR_VERSION,
    Job,
    RandomSceneSettings,
    parse_spec,
    random_scenario,
    scene_seed,
)
from switchpot.sweep.results import (
    CSV_NAME,
    JSON_NAME,
    LOCK_NAME,
    LOG_NAME,
    SweepReport,
    deterministic_rows,
    read_results,
    tally,
)
from switchpot.sweep.run import run_sweep
from switchpot.sweep.worker import (
    CERTIFICATE_COLUMNS,
    COLUMNS,
    ENVIRONMENT_STATUS,
    STATUSES,
    TIMING_COLUMNS,
    navigate_prepared,
    run_job,
    warm_up,
)

__all__ = [
    "BUBBLE_SIZES",
    "CERTIFICATE_COLUMNS",
    "COLUMNS",
    "CSV_NAME",
    "ENVIRONMENT_STATUS",
    "JSON_NAME",
    "LOCK_NAME",
    "LOG_NAME",
    "MAX_RANDOM_SCENES",
    "RANDOM_GENERATOR_VERSION",
    "STATUSES",
    "SWEEP_DESCRIPTION",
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
    "warm_up",
]
