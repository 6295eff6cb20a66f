"""The reproduction report: regenerate every figure of the dissertation that the toolkit
reproduces (``make figures`` / ``switchpot figures``) into one folder, with ``report.json`` and,
for a full run, ``REPORT.md``: the README's reproduction table of what was measured next to the
dissertation's values (:mod:`switchpot.reproduction`).

Each entry runs one scenario or plot through the same functions the CLI uses, so the figures are
the product's own output, not special-cased code; the entries are the figure sets the scenario
kinds declare (:mod:`switchpot.kinds`).
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from switchpot.kinds import KINDS
from switchpot.outputs import write_atomically
from switchpot.summary import labelled

_log = logging.getLogger(__name__)

#: name -> producer, from every kind's figure sets (:attr:`switchpot.kinds.Kind.figure_sets`,
#: in the order of the kinds); each writes into the output folder and returns a JSON-able
#: summary.
PRODUCERS: dict[str, Callable[[Path], dict[str, Any]]] = {
    name: producer for kind in KINDS.values() for name, producer in kind.figure_sets.items()
}


def make_figures(out_dir: str | Path, only: list[str] | None = None) -> dict[str, Any]:
    """Run every producer (or those in ``only``) into ``out_dir`` and write ``report.json``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    only : list of str, optional
        Names from :data:`PRODUCERS`.

    Returns
    -------
    dict
        ``name -> {"summary": ..., "seconds": ...}`` (``{"error": message}`` for a producer that
        failed: the others still run).
    """
    from switchpot.errors import SwitchpotError

    out = Path(out_dir)
    names = list(PRODUCERS) if not only else only
    unknown = [n for n in names if n not in PRODUCERS]
    if unknown:
        raise SwitchpotError(f"unknown figure set(s) {unknown}; known: {list(PRODUCERS)}.")
    out.mkdir(parents=True, exist_ok=True)  # only once the request is known to be valid
    report: dict[str, Any] = {}
    for name in names:
        start = time.perf_counter()
        try:
            # every quantity's key carries its unit, as in the runs' summary.json
            summary = labelled(PRODUCERS[name](out))
            report[name] = {"summary": summary, "seconds": time.perf_counter() - start}
        except Exception as exc:  # noqa: BLE001 - a report lists failures, it does not stop
            report[name] = {"error": f"{type(exc).__name__}: {exc}"}
        status = "error" if "error" in report[name] else f"{report[name]['seconds']:.1f} s"
        _log.info("  %-24s %s", name, status)
    write_atomically(out / "report.json", json.dumps(report, indent=1, default=str).encode())
    if all("summary" in report.get(name, {}) for name in PRODUCERS):
        # the table reads every figure set: a partial run (--only) or a failed set writes none,
        # and a row that cannot read its set is a bug that must show, not a skipped file
        from switchpot.reproduction import render_table

        write_atomically(out / "REPORT.md", render_table(report).encode())
    return report
