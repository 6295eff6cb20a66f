"""Start-up and setup of the main job (issue 17): ``switchpot --help``, ``--version`` and the
stages of ``switchpot run maze`` on a warm cache.

Everything runs in fresh interpreters from the checkout (``python -m switchpot``), against a
cache folder of its own (filled once first: models compiled, gain bounds kept), and is the
median of a few rounds in which the compared commands take turns (the machine is shared: its
load is printed at the start and the end):

- ``--help`` and ``--version`` against ``python -c pass`` (the interpreter's own start-up) and,
  when git can extract it, against the same commands of the revision before issue 17's
  start-up work (``--before``, default ``ddac9ae``: its CLI imported CasADi and sympy);
- ``switchpot run maze`` end to end, and its stages measured inside one process: *import*
  (what the run command imports, up to its parser), *setup* (the navigator: the model from the
  cache, both closed loops, ``|B|_m``, ``chi_m`` of the 13 (controller, radius) pairs of the
  adaptive bubbles), *run* (the navigation itself) and *output* (figures and summary.json);
  the baseline is the same with the new records off (``SWITCHPOT_NO_GAIN_CACHE=1``: the gain
  bounds searched again; ``SWITCHPOT_NO_RECIPE_CACHE=1``: the model's symbols built, sympy
  imported, to find its cache entry; as every run did before), measured in the same run, and
  the whole run at ``--before``;
- that the maze's 13 ``chi_m`` loaded from the cache are the searched ones bit for bit.

Run: ``python -m benchmarks.bench_startup [--rounds 5] [--before REV]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.common import header

REPO = Path(__file__).resolve().parent.parent

#: Times the stages of `switchpot run maze` in one fresh process; prints them as JSON.
STAGES = r"""
import json, sys, time
start = time.perf_counter()
import matplotlib
matplotlib.use("Agg")
from switchpot.cli import build_parser
build_parser(commands={"run"})  # what `switchpot run` builds: every kind module imported
from switchpot.kinds import navigation as kind
from switchpot.vehicles.unicycle import plots
imported = time.perf_counter()
scenario = kind.default_scenario()
navigator = kind.navigator_for(scenario)
navigator.prepare()
prepared = time.perf_counter()
result = navigator.run(scenario.start, scenario.goal)
ran = time.perf_counter()
kind.navigate = lambda scenario, progress=False: result  # the figures and summary alone
kind.run_unicycle_scenario(scenario, sys.argv[1])
written = time.perf_counter()
print(json.dumps({
    "import": imported - start, "setup": prepared - imported, "run": ran - prepared,
    "output": written - ran, "simulated": float(result.t[-1]),
    "switches": result.certificate.switches, "run_wall": result.wall_time,
    "chi_m": {f"{k} {R!r}": v.hex() for (k, R), v in sorted(navigator._chi_m.items())},
    "sympy": "sympy" in sys.modules, "scipy.optimize": "scipy.optimize" in sys.modules,
}))
"""


#: The switches of the records issue 17 added (the gain bounds, the model recipes).
SWITCHES = ("SWITCHPOT_NO_GAIN_CACHE", "SWITCHPOT_NO_RECIPE_CACHE")


def _environment(cache: Path, *, records: bool) -> dict[str, str]:
    """This environment with the cache folder ``cache`` and the records on or off."""
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment["SWITCHPOT_CACHE_DIR"] = str(cache)
    environment["MPLBACKEND"] = "Agg"
    for name in SWITCHES:
        if records:
            environment.pop(name, None)
        else:
            environment[name] = "1"
    return environment


def _walls(
    commands: dict[str, tuple[list[str], Path, dict[str, str]]], rounds: int
) -> dict[str, float]:
    """Median wall time [s] of each ``label: (command, cwd, environment)`` over ``rounds``
    (after one unmeasured run each), the commands taking turns within every round so that a
    change of load on the (shared) machine reaches all of them alike."""
    for command, cwd, environment in commands.values():
        subprocess.run(command, cwd=cwd, env=environment, check=True, capture_output=True)
    times: dict[str, list[float]] = {label: [] for label in commands}
    for _ in range(rounds):
        for label, (command, cwd, environment) in commands.items():
            start = time.perf_counter()
            subprocess.run(command, cwd=cwd, env=environment, check=True, capture_output=True)
            times[label].append(time.perf_counter() - start)
    return {label: statistics.median(values) for label, values in times.items()}


def _stages(cache: Path, out: Path, rounds: int) -> dict[bool, list[dict]]:
    """The stages of ``rounds`` runs with the records on (True) and off (False), in turns."""
    runs: dict[bool, list[dict]] = {True: [], False: []}
    for _ in range(rounds):
        for records in (True, False):
            done = subprocess.run(
                [sys.executable, "-c", STAGES, str(out)],
                cwd=REPO,
                env=_environment(cache, records=records),
                check=True,
                capture_output=True,
                text=True,
            )
            runs[records].append(json.loads(done.stdout.strip().splitlines()[-1]))
    return runs


def _before(revision: str, folder: Path) -> Path | None:
    """The sources of ``revision`` extracted into ``folder`` (None when git cannot)."""
    folder.mkdir(parents=True, exist_ok=True)
    try:
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", revision], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return folder


def _row(label: str, seconds: float, baseline: float, against: str) -> str:
    return f"{label:44s} {1e3 * seconds:8.0f} ms  x{seconds / baseline:6.2f} {against}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5, help="rounds per figure (median)")
    parser.add_argument(
        "--before",
        default="ddac9ae",
        help="revision to compare with (default ddac9ae, before issue 17's start-up work; '' "
        "for none)",
    )
    args = parser.parse_args([] if argv is None else argv)
    header("start-up: switchpot --help / --version, the stages of `switchpot run maze`")
    # the figures move with what else the machine runs: say how busy it was
    print(
        "load average (1, 5, 15 min) at the start: "
        + ", ".join(f"{v:.2f}" for v in os.getloadavg())
    )
    with tempfile.TemporaryDirectory(prefix="switchpot-bench-startup-") as tmp:
        tmp = Path(tmp)
        cache, out = tmp / "cache", tmp / "out"
        warm = _environment(cache, records=True)
        # fill the cache: the unicycle compiled, the maze's gain bounds kept
        subprocess.run(
            [sys.executable, "-m", "switchpot", "run", "maze", "--no-progress", "--out", str(out)],
            cwd=REPO,
            env=warm,
            check=True,
            capture_output=True,
        )
        python = [sys.executable]
        old = _before(args.before, tmp / "before") if args.before else None
        commands = {"pass": ([*python, "-c", "pass"], REPO, warm)}
        for flag in ("--help", "--version"):
            commands[flag] = ([*python, "-m", "switchpot", flag], REPO, warm)
            if old is not None:  # that revision had no switchpot/__main__.py
                commands[f"{flag} before"] = ([*python, "-m", "switchpot.cli", flag], old, warm)
        times = _walls(commands, args.rounds)
        baseline = times["pass"]
        print(_row("python -c pass (the interpreter)", baseline, baseline, "the interpreter"))
        for flag in ("--help", "--version"):
            now = times[flag]
            print(_row(f"switchpot {flag}", now, baseline, "the interpreter"))
            if old is not None:
                then = times[f"{flag} before"]
                print(_row(f"switchpot {flag} at {args.before}", then, baseline, "the interpreter"))
                print(f"{'':44s} {'':11s}  x{then / now:6.2f} faster than at {args.before}")

        run = ["run", "maze", "--no-progress", "--out", str(out)]
        commands = {
            "warm": ([*python, "-m", "switchpot", *run], REPO, warm),
            "off": ([*python, "-m", "switchpot", *run], REPO, _environment(cache, records=False)),
        }
        if old is not None:
            commands["before"] = ([*python, "-m", "switchpot.cli", *run], old, warm)
        whole = _walls(commands, args.rounds)
        off = "the records off"
        print(_row("switchpot run maze, warm caches", whole["warm"], whole["off"], off))
        print(_row("switchpot run maze, records off", whole["off"], whole["off"], off))
        if old is not None:
            then = whole["before"]
            print(_row(f"switchpot run maze at {args.before}", then, whole["off"], off))
            print(f"{'':44s} {'':11s}  x{then / whole['warm']:6.2f} faster than at {args.before}")

        stages = _stages(cache, out, args.rounds)
        print(f"\nstages of `switchpot run maze` in one process (median of {args.rounds}):")
        print(f"{'stage':10s} {'warm caches':>14s} {'records off':>16s}   ratio")
        for name in ("import", "setup", "run", "output"):
            w = statistics.median(r[name] for r in stages[True])
            c = statistics.median(r[name] for r in stages[False])
            print(f"{name:10s} {1e3 * w:11.0f} ms {1e3 * c:13.0f} ms   x{c / w:5.2f}")
        w_total = statistics.median(
            sum(r[s] for s in ("import", "setup", "run", "output")) for r in stages[True]
        )
        c_total = statistics.median(
            sum(r[s] for s in ("import", "setup", "run", "output")) for r in stages[False]
        )
        print(
            f"{'total':10s} {1e3 * w_total:11.0f} ms {1e3 * c_total:13.0f} ms   "
            f"x{c_total / w_total:5.2f}"
        )
        first = stages[True][0]
        factor = first["simulated"] / statistics.median(r["run_wall"] for r in stages[True])
        print(
            f"maze: {first['simulated']:.1f} s simulated, {first['switches']} switches, real-time "
            f"factor {factor:.0f}"
            f"; imports sympy / scipy.optimize: warm {first['sympy']} / "
            f"{first['scipy.optimize']}, records off {stages[False][0]['sympy']} / "
            f"{stages[False][0]['scipy.optimize']}"
        )
        same = all(r["chi_m"] == stages[False][0]["chi_m"] for r in stages[True] + stages[False])
        print(
            f"chi_m of the {len(first['chi_m'])} (controller, radius) pairs loaded from the cache "
            f"= searched, bit for bit: {same}"
        )
    print("load average at the end: " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))


if __name__ == "__main__":
    main(sys.argv[1:])
