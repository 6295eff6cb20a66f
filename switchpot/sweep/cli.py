"""The ``switchpot sweep`` command line: its parser, what it prints, its exit codes.

:func:`add_sweep_subcommand` adds ``sweep`` to the ``switchpot`` parser (:mod:`switchpot.cli`);
:func:`main` is the subcommand alone (``python -m switchpot.sweep``). Apart from
:func:`~switchpot.sweep.run.run_sweep`, which it calls: the library API neither prints nor
parses arguments.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from switchpot import interrupts
from switchpot.errors import SwitchpotError
from switchpot.sweep.jobs import BUBBLE_SIZES, parse_spec
from switchpot.sweep.results import LOG_NAME, read_results
from switchpot.sweep.run import run_sweep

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

    jobs = parse_spec(
        args.spec, seed=args.seed, bubble_size=args.bubble_size, vehicle=args.vehicle
    )
    check_output_folder(args.out)
    if args.dask is None:
        # an unusable model cache fails here with exit 2, not in every worker as a crash row
        from switchpot import codegen

        codegen.compile_named(args.vehicle or "unicycle")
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
    # what `switchpot --json sweep` prints (the rows themselves are in the tables)
    args.summary = {
        "jobs": len(jobs),
        "finished": len(report.rows),
        "ran_now": report.ran,
        "resumed": report.skipped,
        "tally": dict(counts),
        "certificate_holds": holds,
        "wall_time_s": report.wall_time,
        "executor": str(report.executor),
        "files": [str(f) for f in report.files],
    }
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
    p.add_argument(
        "--vehicle",
        default=None,
        metavar="MODEL",
        help="navigate every scenario with this vehicle (e.g. tricycle) and its navigation "
        "defaults; random:N rooms are the same for every vehicle, so two sweeps compare them",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=_cmd_sweep)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m switchpot.sweep ...``: the ``sweep`` subcommand alone; returns the exit code
    (2 on a :class:`~switchpot.errors.SwitchpotError`, like ``switchpot``)."""
    parser = argparse.ArgumentParser(prog="switchpot")
    add_sweep_subcommand(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.run(args)
    except SwitchpotError as exc:
        print(f"switchpot sweep: error: {exc}", file=sys.stderr)
        return 2
