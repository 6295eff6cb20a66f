"""``switchpot sweep``: reproducible random scenes, a local-pool sweep with its tables and tally,
resume after an interrupted sweep (only the missing jobs run again), a local Dask cluster that
gives the pool's rows bit for bit, bad input as exit code 2, failing and crashing jobs recorded
as rows."""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import json
import math
import os
import shutil
import signal
import socket
from pathlib import Path

import numpy as np
import pytest

from switchpot.codegen import CacheError
from switchpot.errors import NoPathError
from switchpot.kinds.navigation import navigate
from switchpot.scenario import load_scenario
from switchpot.summary import key_for
from switchpot.sweep import (
    CERTIFICATE_COLUMNS,
    COLUMNS,
    ENVIRONMENT_STATUS,
    TIMING_COLUMNS,
    SweepError,
    deterministic_rows,
    main,
    navigate_prepared,
    parse_spec,
    random_scenario,
    read_results,
    run_job,
    run_sweep,
    scene_seed,
)
from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1, NavigationError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "scenarios" / "two_rooms.toml"
#: 12 random scenes (seed 0: ok and no_path among them; since the navigator plans for its bubble
#: and steps its X axis, none of them stalls into certificate_failed any more) and the maze.
SPEC = ["random:12", "maze"]
CALLS_ENV = "SWITCHPOT_TEST_SWEEP_CALLS"


# -- job functions run in the worker processes (module level, so they unpickle there) ------------
def counting_navigate(scenario):
    """navigate_prepared, appending the scenario's name to the file named by $CALLS_ENV."""
    with open(os.environ[CALLS_ENV], "a") as fh:
        fh.write(scenario.name + "\n")
    return navigate_prepared(scenario)


def failing_navigate(scenario):
    """A bug in one job (not one of our errors), a worker crash in another."""
    if scenario.name.endswith("00001"):
        raise ZeroDivisionError("a bug in job 1")
    if scenario.name.endswith("00002"):
        os._exit(7)  # the worker process dies under the pool
    return navigate_prepared(scenario)


def _raising(exc, scenario):
    raise exc


# -- helpers -------------------------------------------------------------------------------------
def _sweep_cli(args: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(args)
    return code, out.getvalue()


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory):
    """The reference sweep: SPEC on a local pool of 2 workers, through the command line."""
    out = tmp_path_factory.mktemp("pool")
    code, text = _sweep_cli([*SPEC, "--out", str(out), "--workers", "2", "--no-progress"])
    return out, code, text


# -- random scenes -------------------------------------------------------------------------------
def test_random_scenes_are_reproducible_by_seed():
    assert scene_seed(7, 3) == scene_seed(7, 3)
    assert len({scene_seed(7, k) for k in range(50)} | {scene_seed(8, 0)}) == 51
    a, b = random_scenario(scene_seed(7, 3)), random_scenario(scene_seed(7, 3))
    for x, y in [
        (a.scene.ball_centres, b.scene.ball_centres),
        (a.scene.ball_radii, b.scene.ball_radii),
        (a.start, b.start),
        (a.goal, b.goal),
    ]:
        assert np.array_equal(x, y)
    assert not np.array_equal(a.start, random_scenario(scene_seed(7, 4)).start)
    # scene k does not depend on how many scenes the sweep has
    few, many = parse_spec(["random:3"], seed=7), parse_spec(["random:40"], seed=7)
    assert [j.seed for j in few] == [j.seed for j in many[:3]]
    assert few[2].seed == scene_seed(7, 2) and few[2].job_id == "random:7:00002"
    Ro = UNICYCLE_CONTROL_TABLE_3_1.Ro
    for job in many:
        s = job.build()
        clearance = s.scene.clearance(np.stack([s.start[:2], s.goal[:2]]))
        assert (clearance >= Ro).all(), (job.job_id, clearance)
        assert all(-math.pi <= h < math.pi for h in (s.start[2], s.goal[2]))


def test_prepared_navigator_is_bit_identical_to_runner_navigate():
    for scenario in (random_scenario(scene_seed(0, 1)), load_scenario(EXAMPLE)):
        fresh, reused = navigate(scenario), navigate_prepared(scenario)
        assert fresh.certificate == reused.certificate
        assert np.array_equal(fresh.x, reused.x) and np.array_equal(fresh.tau, reused.tau)


def test_parse_spec_items_and_ids(tmp_path):
    copy = tmp_path / "copy.toml"
    shutil.copy(EXAMPLE, copy)
    jobs = parse_spec(["maze", str(EXAMPLE), str(tmp_path / "*.toml"), "random:2", "maze"])
    assert [j.kind for j in jobs] == ["builtin", "file", "file", "random", "random"]
    assert jobs[0].job_id == "builtin:maze" and jobs[1].job_id.startswith("file:")
    assert jobs[1].fingerprint == jobs[2].fingerprint  # same bytes, another path
    assert parse_spec([str(tmp_path)])[0].job_id == jobs[2].job_id  # a folder of .toml files


# -- the local pool ------------------------------------------------------------------------------
def test_pool_sweep_writes_tables_and_prints_the_tally(pool_sweep):
    out, code, text = pool_sweep
    assert code == 0, text
    table = json.loads((out / "results.json").read_text())
    rows = table["rows"]
    assert [r["job_id"] for r in rows] == ["builtin:maze"] + [
        f"random:0:{k:05d}" for k in range(12)
    ]
    assert table["columns"] == list(COLUMNS) and table["jobs"] == 13
    statuses = {r["status"] for r in rows}
    assert {"ok", "no_path"} <= statuses <= {"ok", "certificate_failed", "no_path"}, statuses
    assert table["tally"] == {s: sum(r["status"] == s for r in rows) for s in table["tally"]}
    assert "tally: ok " in text and "certificate holds: " in text
    for name, count in table["tally"].items():
        assert f"{name} {count}" in text
    for r in rows:
        if r["status"] in ("ok", "certificate_failed"):
            assert all(r[c] is not None for c in CERTIFICATE_COLUMNS)
            assert r["holds"] is (r["status"] == "ok")
            assert r["plan_bubbles"] > 0 and r["simulated_time_s"] > 0
            assert r["real_time_factor"] > 1 and r["wall_time_s"] > 0
        else:
            assert r["holds"] is None and r["message"]
    maze = rows[0]
    assert maze["status"] == "ok" and maze["max_torque_ratio"] <= 1.0
    # the CSV holds the same rows, floats written exactly
    csv_rows = _csv_rows(out / "results.csv")
    assert [c["job_id"] for c in csv_rows] == [r["job_id"] for r in rows]
    for c, r in zip(csv_rows, rows, strict=True):
        for key in ("max_torque_ratio", "min_clearance_m", "final_position_error_m"):
            assert (c[key] == "") if r[key] is None else float(c[key]) == r[key]
    assert not list(out.glob("results.*.*"))  # no temporary files left behind
    # the pool ran in 2 worker processes, not in this one
    assert len({r["worker"] for r in rows}) == 2
    assert all(not r["worker"].endswith(f":{os.getpid()}") for r in rows)


def test_resume_runs_only_the_missing_jobs(pool_sweep, tmp_path, monkeypatch):
    reference, _, _ = pool_sweep
    out = tmp_path / "resumed"
    shutil.copytree(reference, out)
    log = out / "results.jsonl"
    lines = log.read_text().splitlines(keepends=True)
    assert len(lines) == 13
    removed = [json.loads(lines[i])["job_id"] for i in (2, 7)]
    cut = json.loads(lines[-1])["job_id"]
    kept = [line for i, line in enumerate(lines) if i not in (2, 7)]
    kept[-1] = kept[-1][: len(kept[-1]) // 2]  # killed while writing the last line
    log.write_text("".join(kept))
    (out / "results.csv").unlink()

    calls = tmp_path / "calls.txt"
    monkeypatch.setenv(CALLS_ENV, str(calls))
    report = run_sweep(
        parse_spec(SPEC), out, workers=2, progress=False, navigate_fn=counting_navigate
    )
    assert (report.ran, report.skipped) == (3, 10)
    names = {job.job_id: job.name for job in parse_spec(SPEC)}
    assert sorted(calls.read_text().split()) == sorted(names[i] for i in [*removed, cut])
    # the log is whole again: the 10 kept lines unchanged, then one line per job that ran
    new_lines = log.read_text().splitlines(keepends=True)
    assert new_lines[:10] == kept[:-1]
    assert sorted(json.loads(x)["job_id"] for x in new_lines[10:]) == sorted([*removed, cut])
    # the tables equal the uninterrupted sweep's (timing columns aside)
    expected = json.loads((reference / "results.json").read_text())
    resumed = json.loads((out / "results.json").read_text())
    assert deterministic_rows(resumed["rows"]) == deterministic_rows(expected["rows"])
    assert resumed["tally"] == expected["tally"]
    strip = [c for c in COLUMNS if c not in TIMING_COLUMNS]
    assert [[r[c] for c in strip] for r in _csv_rows(out / "results.csv")] == [
        [r[c] for c in strip] for r in _csv_rows(reference / "results.csv")
    ]
    # a second resume has nothing left to do; --fresh starts over
    again = run_sweep(parse_spec(SPEC), out, workers=2, progress=False)
    assert (again.ran, again.skipped) == (0, 13)
    assert len(read_results(out)) == 13


def test_a_failing_or_crashing_job_is_a_row_not_the_end(tmp_path):
    report = run_sweep(
        parse_spec(["random:4"]),
        tmp_path,
        workers=2,
        progress=False,
        navigate_fn=failing_navigate,
    )
    rows = {r["job_id"]: r for r in report.rows}
    assert len(rows) == 4 and report.ran == 4
    bug = rows["random:0:00001"]
    assert bug["status"] == "error: ZeroDivisionError"
    assert bug["error_type"] == "builtins.ZeroDivisionError"
    assert "a bug in job 1" in bug["message"] and "ZeroDivisionError" in bug["traceback"]
    assert rows["random:0:00002"]["status"] == "error: WorkerCrashed"
    for k in (0, 3):  # the others ran normally, before and after the crash
        assert not rows[f"random:0:{k:05d}"]["status"].startswith("error")
    assert len(read_results(tmp_path)) == 4


def test_rows_have_every_certificate_field():
    import dataclasses

    from switchpot.vehicles.unicycle import Certificate

    # braking (Remark 2.2) is a record, not a scalar, and None for a start that did not brake
    dummy = Certificate(
        **{f.name: 0 for f in dataclasses.fields(Certificate) if f.name != "braking"}
    )
    # every scalar entry is a column, named as in summary.json (min_clearance_m); the named
    # checks are the summary's (a list, no column)
    assert tuple(key_for(name) for name in dummy.as_dict()) == (*CERTIFICATE_COLUMNS, "checks")


def test_our_errors_are_statuses():
    job = parse_spec(["random:1"])[0]
    for exc, status in [
        (NoPathError("no chain"), "no_path"),
        (NavigationError("goal too close"), "infeasible"),
        (KeyError("x"), "error: KeyError"),
        (CacheError("cannot write the model cache"), ENVIRONMENT_STATUS),
        (PermissionError("read-only file system"), ENVIRONMENT_STATUS),
    ]:
        row = run_job(job, functools.partial(_raising, exc))
        assert row["status"] == status and row["holds"] is None
        assert set(row) == set(COLUMNS)


# -- Dask ----------------------------------------------------------------------------------------
def test_local_dask_cluster_gives_the_pools_rows_exactly(pool_sweep, tmp_path):
    import distributed  # a dev dependency: missing, this fails instead of skipping
    reference, _, _ = pool_sweep
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        code, text = _sweep_cli(
            [*SPEC, "--out", str(tmp_path), "--dask", cluster.scheduler_address, "--no-progress"]
        )
    assert code == 0, text
    pool = json.loads((reference / "results.json").read_text())["rows"]
    dask = json.loads((tmp_path / "results.json").read_text())["rows"]
    assert deterministic_rows(dask) == deterministic_rows(pool)
    for a, b in zip(dask, pool, strict=True):  # certificate fields bit for bit
        for key in CERTIFICATE_COLUMNS:
            assert type(a[key]) is type(b[key]) and a[key] == b[key], (a["job_id"], key)
    assert len({r["worker"] for r in dask}) == 2


# -- bad input -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "spec, message",
    [
        (["no-such-scenario"], "unknown sweep spec item 'no-such-scenario'"),
        (["random:0"], "random:N with N a positive integer"),
        (["random:many"], "random:N with N a positive integer"),
        (["random:100000000000"], "at most random:100000 in one sweep"),
        (["random:100001"], "at most random:100000 in one sweep"),
        (["missing/*.toml"], "matches no file"),
        (["missing.toml"], "cannot read the scenario file"),
        ([], "the sweep spec is empty"),
    ],
)
def test_bad_spec_is_a_sweep_error(spec, message):
    with pytest.raises(SweepError, match=message.replace("*", r"\*")):
        parse_spec(spec)


def test_bad_input_is_exit_code_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("start = [0, 0]\n")
    assert main([str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "bad.toml" in capsys.readouterr().err
    assert main(["random:2", "--workers", "0", "--out", str(tmp_path / "o")]) == 2
    assert "--workers" in capsys.readouterr().err
    assert main(["random:2", "--dask", "not an address", "--out", str(tmp_path / "o")]) == 2
    assert "not a scheduler address" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_unreachable_dask_scheduler_is_exit_code_2(tmp_path, capsys):
    import distributed  # noqa: F401 (a dev dependency: missing, this fails)
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    with pytest.raises(SweepError, match="cannot reach the Dask scheduler"):
        run_sweep(parse_spec(["random:2"]), tmp_path / "a", dask=address, dask_timeout=1.0)
    code = main(["random:2", "--dask", address, "--dask-timeout", "1", "--out", str(tmp_path)])
    assert code == 2 and "cannot reach the Dask scheduler" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()


def test_one_sweep_per_output_folder(tmp_path):
    from switchpot.sweep.run import _Lock

    with _Lock(tmp_path), pytest.raises(SweepError, match="another sweep is writing"):
        run_sweep(parse_spec(["random:1"]), tmp_path, workers=1, progress=False)


def test_cli_help_has_examples():
    import argparse

    from switchpot.sweep import add_sweep_subcommand

    parser = argparse.ArgumentParser(prog="switchpot")
    p = add_sweep_subcommand(parser.add_subparsers())
    text = p.format_help()
    for piece in ("random:200 --seed 7", "--dask tcp://127.0.0.1:8786", "--fresh", "--resume"):
        assert piece in text
    args = parser.parse_args(["sweep", "random:3"])
    assert args.fresh is False and args.workers is None and args.out == "out/sweep"


def test_switchpot_cli_runs_sweep_when_wired(tmp_path):
    from switchpot import cli

    choices = next(a.choices for a in cli.build_parser()._actions if isinstance(a.choices, dict))
    assert "sweep" in choices, "switchpot.cli must call add_sweep_subcommand"
    code = cli.main(
        ["sweep", "random:1", "--out", str(tmp_path), "--workers", "1", "--no-progress"]
    )
    assert code == 0 and (tmp_path / "results.csv").exists()


def test_bubble_size_column_and_resuming_a_log_without_it(tmp_path):
    """Every row records the bubble size its job ran with (after ``--bubble-size``), and a log
    written before the column existed still resumes, the column filled in from the job."""
    no_path = functools.partial(_raising, NoPathError("no chain"))
    for override in (None, "fixed", "adaptive"):
        jobs = parse_spec(["random:2", "maze"], bubble_size=override)
        for job in jobs:
            row = run_job(job, no_path)
            assert row["bubble_size"] == job.build().settings.bubble_size
            assert override is None or row["bubble_size"] == override
    # the column is not part of a job's identity: ids and fingerprints as without it
    jobs = parse_spec(["random:2", "maze"], bubble_size="fixed")
    assert [j.job_id for j in parse_spec(["random:2", "maze"])] == [j.job_id for j in jobs]
    old = [{k: v for k, v in run_job(j, no_path).items() if k != "bubble_size"} for j in jobs]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in old))
    # every job is in the log, so nothing runs (a navigate_fn that would raise is never called)
    report = run_sweep(jobs, tmp_path, workers=1, progress=False, navigate_fn=failing_navigate)
    assert (report.ran, report.skipped) == (0, 3)
    assert [r["bubble_size"] for r in report.rows] == ["fixed"] * 3
    assert {r["job_id"]: r["fingerprint"] for r in report.rows} == {
        j.job_id: j.fingerprint for j in jobs
    }
    assert [c["bubble_size"] for c in _csv_rows(tmp_path / "results.csv")] == ["fixed"] * 3
    table = json.loads((tmp_path / "results.json").read_text())
    assert all(r["bubble_size"] == "fixed" for r in table["rows"])



def environment_failing_navigate(scenario):
    """The model cache fails in the worker (as an unwritable one does), in every job."""
    raise CacheError("cannot write the model cache at /nowhere (read-only file system)")


def test_environment_failures_are_rows_apart_and_retried_on_resume(tmp_path, monkeypatch):
    spec = ["random:2"]
    failed = run_sweep(
        parse_spec(spec), tmp_path, workers=2, progress=False,
        navigate_fn=environment_failing_navigate,
    )  # fmt: skip
    assert [r["status"] for r in failed.rows] == [ENVIRONMENT_STATUS] * 2
    assert "read-only" in failed.rows[0]["message"]
    # the environment is fixed: a rerun of the same command retries both rows (not "resumed")
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv(CALLS_ENV, str(calls))
    again = run_sweep(
        parse_spec(spec), tmp_path, workers=2, progress=False, navigate_fn=counting_navigate
    )
    assert (again.ran, again.skipped) == (2, 0)
    assert len(calls.read_text().split()) == 2
    assert ENVIRONMENT_STATUS not in {r["status"] for r in again.rows}
    assert len(read_results(tmp_path)) == 2  # the newer row of each job wins


def test_an_unusable_model_cache_is_refused_before_the_pool_starts(tmp_path, monkeypatch, capsys):
    from switchpot.cli import main as switchpot

    (tmp_path / "a_file").write_text("")
    out = tmp_path / "out"
    code = switchpot(
        ["--cache-dir", str(tmp_path / "a_file" / "cache"), "sweep", "random:2", "--out", str(out)]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "model cache" in err and "SWITCHPOT_CACHE_DIR" in err
    assert not (out / "results.jsonl").exists()


def test_a_ctrl_c_while_a_row_is_being_logged_leaves_it_in_log_and_tables(tmp_path, monkeypatch):
    """The row's fsync takes a while; a Ctrl-C during it used to leave the logged row out of
    results.json (seen in CI: 1 row in the log, 0 in the table)."""
    from switchpot.sweep import run as sweep_run

    logged = sweep_run._append

    def append_then_ctrl_c(handle, row):
        logged(handle, row)
        signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(sweep_run, "_append", append_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(parse_spec(["random:3"]), tmp_path, workers=1, progress=False)
    rows = read_results(tmp_path)
    assert len(rows) == 1
    table = json.loads((tmp_path / "results.json").read_text())
    assert [r["job_id"] for r in table["rows"]] == list(rows)
    assert len(_csv_rows(tmp_path / "results.csv")) == 1
