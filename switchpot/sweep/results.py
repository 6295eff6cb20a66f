"""The results of a sweep on disk: the ``results.jsonl`` log and the csv/json tables.

Rows are appended to the log as they finish (:func:`_append`, flushed and fsync'd) and read back
by :func:`read_results` (which drops a line cut by a killed sweep), so a sweep resumes; the tables
(``results.csv``, ``results.json``) are rewritten atomically from the rows sorted by job id.
:func:`tally`, :func:`deterministic_rows` and :class:`SweepReport` summarise rows. Apart from the
executors and from :func:`~switchpot.sweep.run.run_sweep`: reading a finished sweep's results
needs none of them.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import re
from collections import Counter
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from switchpot.sweep.worker import COLUMNS, STATUSES, TIMING_COLUMNS

#: File names inside the output folder.
LOG_NAME, CSV_NAME, JSON_NAME, LOCK_NAME = (
    "results.jsonl",
    "results.csv",
    "results.json",
    ".sweep.lock",
)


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
