"""One interrupt policy, tried with real processes and signals: Ctrl-C and SIGTERM end a command
promptly with 130 / 143, write nothing that claims completion, leave no child process, keep
finished sweep rows; IPOPT never turns an interrupt into a failed plan."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

SWITCHPOT = Path(sys.executable).with_name("switchpot")


def _start(arguments: list[str], cwd: Path) -> subprocess.Popen:
    """The console script in a session of its own, as a terminal would run it (its process
    group is what a terminal's Ctrl-C reaches)."""
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment["MPLBACKEND"] = "Agg"
    environment["PYTHONUNBUFFERED"] = "1"
    return subprocess.Popen(
        [str(SWITCHPOT), *arguments],
        cwd=cwd,
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _group_members(group: int) -> list[int]:
    """Live (not zombie) processes of a process group, from /proc."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def _finish(process: subprocess.Popen, timeout: float) -> tuple[int, str, str]:
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise AssertionError(f"the command did not end within {timeout} s of the signal") from None
    return process.returncode, out, err


def _first_line(process: subprocess.Popen) -> str:
    line = process.stdout.readline()
    assert line, process.stderr.read()
    return line


# -- IPOPT --------------------------------------------------------------------------------------
def test_ctrl_c_during_ipopt_is_an_interrupt_not_a_failed_plan():
    from switchpot.nmpc.planners import WheeledPendulumPlanner

    planner = WheeledPendulumPlanner()
    planner.plan()
    statuses: list[str] = []
    # most of each plan is the IPOPT solve, so the signal lands inside one; the timer starts
    # once a plan has finished (started before the loop, a plan slower than 0.3 s on a loaded
    # machine took the signal first and left no status to check)
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    with pytest.raises(KeyboardInterrupt):
        for i in range(100):
            statuses.append(planner.plan().result.status)
            if i == 0:
                timer.start()
    timer.cancel()
    assert statuses and set(statuses) == {"Solve_Succeeded"}, statuses
    # the handler of the caller is back: a later solve runs as before
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert planner.plan().result.status == "Solve_Succeeded"


def test_an_interrupt_whose_exception_was_lost_still_ends_the_run_and_claims_nothing(tmp_path):
    """CasADi's SWIG wrappers clear the error of each overload they try, so the exception a
    SIGTERM raises inside ``2.0 * casadi.SX`` vanishes (seen: `nmpc receding` ran on and exited 0).
    The signal is still on record: no output is committed, the next solve does not start, and
    the command line ends with 143."""
    from switchpot import interrupts
    from switchpot.nmpc.solver_interrupts import signals_after_solve
    from switchpot.outputs import write_atomically

    with interrupts.signals_as_exceptions() as received:
        interrupts.raise_if_pending()  # nothing pending yet: no exception
        try:
            signal.raise_signal(signal.SIGTERM)
        except KeyboardInterrupt:
            pass  # lost, as in the overload resolution
        assert received == [signal.SIGTERM]
        with pytest.raises(interrupts.Terminated):
            write_atomically(tmp_path / "summary.json", b"{}")
        assert not list(tmp_path.iterdir())  # neither the file nor its temporary
        solved = []
        with pytest.raises(interrupts.Terminated), signals_after_solve():
            solved.append(True)
        assert not solved
        with interrupts.deferred():  # a cleanup that must finish still writes
            write_atomically(tmp_path / "results.json", b"{}")
        assert (tmp_path / "results.json").exists()
    interrupts.raise_if_pending()  # the block is over: its signals are no one's business now


def test_the_command_line_exits_143_after_a_lost_sigterm(monkeypatch, capsys):
    from switchpot import cli

    def lost_sigterm(args):
        try:
            signal.raise_signal(signal.SIGTERM)
        except KeyboardInterrupt:
            pass
        return 0

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda commands=None: parser)
    args = parser.parse_args(["examples"])
    monkeypatch.setattr(parser, "parse_args", lambda argv: args)
    monkeypatch.setattr(args, "run", lost_sigterm)
    assert cli.main(["examples"]) == 143
    assert "terminated (SIGTERM)" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored for this process


# -- one command ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "sent, code, word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_receding_horizon_run_ends_with_the_signal_and_writes_no_summary(
    tmp_path, sent, code, word
):
    out = tmp_path / "out"
    process = _start(["nmpc", "receding", "fig6_8", "--out", str(out)], tmp_path)
    assert "nmpc receding fig6_8" in _first_line(process)
    time.sleep(0.8)  # planning by now
    os.killpg(process.pid, sent)
    returncode, _, err = _finish(process, timeout=20)
    assert returncode == code, err
    assert word in err and "Traceback" not in err
    assert not (out / "summary.json").exists()
    assert not _group_members(process.pid)


def test_ctrl_c_on_run_prints_no_traceback_and_leaves_no_staging_folder(tmp_path):
    out = tmp_path / "out"
    process = _start(["run", "maze", "--out", str(out)], tmp_path)
    _first_line(process)
    # a warm run takes ~0.3 s to navigate and ~0.6 s to draw and write on a quiet machine (1.7 s
    # with its imports): 0.5 s after the first line lands in the run or among the outputs
    time.sleep(0.5)
    os.killpg(process.pid, signal.SIGINT)
    returncode, _, err = _finish(process, timeout=20)
    assert returncode == 130, err
    assert "interrupted (Ctrl-C)" in err and "Traceback" not in err
    assert not out.exists() or not list(out.iterdir())


# -- a sweep and its worker processes ------------------------------------------------------------
def _sweep(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    out = tmp_path / "sweep"
    process = _start(
        ["sweep", "random:40", "--workers", "2", "--out", str(out), "--no-progress"], tmp_path
    )
    log = out / "results.jsonl"
    _wait_for(lambda: log.exists() and log.read_text().count("\n") >= 1, 120, "a first row")
    return process, out


def _rows(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]


def test_two_ctrl_c_end_a_sweep_at_once_with_its_workers_and_keep_its_rows(tmp_path):
    process, out = _sweep(tmp_path)
    os.killpg(process.pid, signal.SIGINT)
    time.sleep(0.3)
    os.killpg(process.pid, signal.SIGINT)
    returncode, _, err = _finish(process, timeout=20)
    assert returncode == 130, err
    assert "interrupted (Ctrl-C)" in err and "resume" in err
    assert "Traceback" not in err and "Exception ignored" not in err
    _wait_for(lambda: not _group_members(process.pid), 5, "the workers to end")
    rows = _rows(out)
    assert 1 <= len(rows) < 40
    table = json.loads((out / "results.json").read_text())
    assert len(table["rows"]) == len({r["job_id"] for r in rows})


def test_sigterm_ends_a_sweep_with_143_its_tables_and_no_worker_left(tmp_path):
    process, out = _sweep(tmp_path)
    os.kill(process.pid, signal.SIGTERM)  # the main process alone, as a service manager does
    returncode, _, err = _finish(process, timeout=20)
    assert returncode == 143, err
    assert "terminated (SIGTERM)" in err
    assert (out / "results.csv").exists() and (out / "results.json").exists()
    _wait_for(lambda: not _group_members(process.pid), 5, "the workers to end")


def test_sigkill_of_a_sweep_leaves_no_orphan(tmp_path):
    process, _ = _sweep(tmp_path)
    assert len(_group_members(process.pid)) >= 3  # the main process, 2 workers (+ tracker)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=10)
    _wait_for(lambda: not _group_members(process.pid), 10, "the orphans to end")
