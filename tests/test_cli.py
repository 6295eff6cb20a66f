"""The command line: listing, regeneration, C export, and clear errors with exit code 2."""

from __future__ import annotations

import argparse
import os
import tomllib
from pathlib import Path

import pytest

from switchpot.cli import build_parser, main


def test_models_lists_every_model(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name in ("unicycle", "tricycle", "wheeled_pendulum", "helicopter"):
        assert name in out


def test_regen_rebuilds_then_reuses_the_cache(tmp_path, capsys):
    assert main(["--cache-dir", str(tmp_path), "regen", "unicycle"]) == 0
    assert "derived+compiled" in capsys.readouterr().out
    assert main(["--cache-dir", str(tmp_path), "regen", "--if-changed", "unicycle"]) == 0
    assert "cache" in capsys.readouterr().out


def test_unknown_model_is_exit_code_2_with_the_known_names(tmp_path, capsys):
    assert main(["--cache-dir", str(tmp_path), "regen", "hovercraft"]) == 2
    err = capsys.readouterr().err
    assert "hovercraft" in err and "unicycle" in err


def test_codegen_writes_a_working_library(tmp_path, capsys):
    assert (
        main(
            [
                "--cache-dir",
                str(tmp_path / "cache"),
                "codegen",
                "unicycle",
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    assert (tmp_path / "c" / "libswitchpot_unicycle.so").exists()
    assert "|C - CasADi| = 0.0e+00" in capsys.readouterr().out


def test_run_helicopter_bubble_through_the_cli(tmp_path, capsys):
    assert main(["run", "heli-bubble", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "every bound held" in out
    assert (tmp_path / "summary.json").exists() and (tmp_path / "states.png").exists()


def test_sampled_flag_is_refused_for_the_unicycle(capsys):
    assert main(["run", "maze", "--sampled"]) == 2
    assert "helicopter" in capsys.readouterr().err


def test_run_pendulum_maze_through_the_cli(tmp_path, capsys):
    assert main(["run", "iwp-maze", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "reached_goal=True" in out and "every bound held" in out
    assert (tmp_path / "summary.json").exists() and (tmp_path / "iwp_maze.png").exists()


def test_run_multi_robot_verdict_covers_every_robot(tmp_path, capsys):
    assert main(["run", "multi-robot", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.count("holds=True") == 3 and "every bound held" in out


def test_nmpc_plan_through_the_cli(tmp_path, capsys):
    assert main(["nmpc", "iwp", "--goal", "0.5", "1.3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Solve_Succeeded" in out
    assert (tmp_path / "summary.json").exists() and (tmp_path / "fig6_3.png").exists()


def test_every_subcommand_help_has_examples_and_exit_codes():
    """`switchpot COMMAND --help` is complete: a description, examples that name the command
    itself, and the exit codes."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert set(commands) >= {"models", "regen", "codegen", "run", "nmpc", "figures", "demo"}
    for name, sub in commands.items():
        text = sub.format_help()
        assert sub.description, name
        assert "examples:" in text, name
        assert f"switchpot {name}" in text.split("examples:")[1], name
        assert "exit codes" in text.lower(), name
        # every argument is explained
        for action in sub._actions:
            if action.dest != "help":
                assert action.help, (name, action.dest)


def test_unknown_built_in_lists_every_built_in_and_suggests_one(capsys):
    assert main(["run", "multirobot"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'multi-robot'" in err
    for name in ("maze", "experiment", "heli-path", "iwp-maze", "kinematic"):
        assert name in err


def test_global_cache_dir_reaches_run_and_is_restored(tmp_path, monkeypatch):
    from switchpot.codegen import native

    monkeypatch.setenv("SWITCHPOT_CACHE_DIR", str(tmp_path / "users_cache"))
    monkeypatch.setattr(native, "_loaded", {})  # the closed loops are looked up in this cache
    cache = tmp_path / "cache"
    arguments = ["--cache-dir", str(cache), "run", "two_rooms", "--no-progress"]
    assert main([*arguments, "--out", str(tmp_path / "out")]) == 0
    entries = [p.name.split("-")[0] for p in cache.iterdir() if (p / "meta.json").exists()]
    assert entries == ["unicycle"]
    # the gain bounds, the model's recipe and the closed loops' native code are kept beside it,
    # not in the user's cache
    assert {p.name for p in cache.iterdir() if not (p / "meta.json").exists()} == {
        "maxima",
        "native",
        "recipes",
    }
    assert not (tmp_path / "users_cache").exists()
    assert os.environ["SWITCHPOT_CACHE_DIR"] == str(tmp_path / "users_cache")


def _bad_output_folders(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("mine\n")
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    return {
        "an existing file": (a_file, "is a file"),
        "a folder under a file": (a_file / "sub", "lies under the file"),
        "a dangling link": (dangling, "dangling link"),
        "a path under /proc": (Path("/proc/switchpot-out"), "cannot write"),
    }


@pytest.mark.parametrize(
    "command",
    [
        ["run", "two_rooms"],
        ["run", "heli-bubble"],
        ["run", "nmpc_plan"],
        ["nmpc", "iwp"],
        ["nmpc", "receding", "fig6_8"],
        ["codegen", "unicycle"],
        ["figures", "--only", "table5_1_trim"],
        ["sweep", "maze"],
        ["examples", "--copy"],
    ],
    ids=lambda c: "-".join(c[:2]),
)
def test_a_bad_output_folder_is_refused_before_any_work(command, tmp_path, capsys, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("the run started although its output folder is unusable")

    # every command's work goes through compiling a model; none may start
    monkeypatch.setattr("switchpot.codegen.compile", no_work)
    monkeypatch.setattr("switchpot.codegen.compile_named", no_work)
    for label, (folder, message) in _bad_output_folders(tmp_path).items():
        option = [str(folder)] if command[-1] == "--copy" else ["--out", str(folder)]
        assert main([*command, *option]) == 2, label
        err = capsys.readouterr().err
        flag = "--copy" if command[-1] == "--copy" else "--out"
        assert message in err and str(folder) in err and flag in err, (label, err)
    assert (tmp_path / "a_file").read_text() == "mine\n"
    assert not Path("/proc/switchpot-out").exists()


def test_one_verdict_per_nmpc_plan_whichever_command_made_it(tmp_path, capsys):
    """`nmpc iwp` and a kind = "nmpc" file judge a plan alike: by its whole band-limited plan."""
    import json

    from switchpot import examples

    # Sec. 6.3's node-only plan overshoots |tau| between the nodes (Fig. 6.5: 1.029): exit 3
    out = tmp_path / "node_only"
    assert main(["nmpc", "iwp", "--check-points", "0", "--out", str(out)]) == 3
    certificate = json.loads((out / "summary.json").read_text())["certificate"]
    assert certificate["holds"] is False and certificate["torque_bound_whole_plan"] is False
    assert certificate["violations"] == ["torque"]
    assert 1.01 < certificate["normalised_torque_max_whole_plan"] < 1.05
    # the example file's plan through both commands: the same certificate
    assert main(["run", "nmpc_plan", "--out", str(tmp_path / "file")]) == 0
    by_file = json.loads((tmp_path / "file" / "summary.json").read_text())["certificate"]
    goal = tomllib.loads(examples.path("nmpc_plan").read_text())["goal"]
    arguments = ["nmpc", "iwp", "--goal", *map(str, goal), "--check-points", "1"]
    assert main([*arguments, "--out", str(tmp_path / "cli")]) == 0
    by_cli = json.loads((tmp_path / "cli" / "summary.json").read_text())["certificate"]
    # the file writes alpha_max as 0.3491 rad, the command line uses radians(20): same plan
    # to 1e-4, the same checks and verdicts
    assert set(by_cli) == set(by_file)
    for key, value in by_file.items():
        if isinstance(value, bool | str):
            assert by_cli[key] == value, key
        elif key == "checks":  # the named checks: the same names and verdicts
            assert [(c["name"], c["holds"]) for c in by_cli[key]] == [
                (c["name"], c["holds"]) for c in value
            ]
        elif key not in ("solve_time_ms", "iterations"):
            # iterations are the solver's, not the plan's: alpha_max 1e-4 apart takes the dense
            # solver 37 or 39 of them to the same plan
            assert by_cli[key] == pytest.approx(value, rel=1e-3, abs=1e-8), key
    assert by_cli["holds"] is True and by_cli["normalised_torque_max_whole_plan"] <= 1.0 + 1e-6


@pytest.mark.parametrize(
    "arguments, named",
    [
        (["nmpc", "iwp", "fig6_8"], "SCENARIO"),
        (["nmpc", "receding", "--goal", "1", "1"], "--goal"),
        (["nmpc", "receding", "safe_stop", "--check-points", "1"], "--check-points"),
    ],
)
def test_nmpc_arguments_of_the_other_action_are_refused(arguments, named, tmp_path, capsys):
    assert main([*arguments, "--out", str(tmp_path / "out")]) == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_an_error_found_while_running_a_file_names_the_file(tmp_path, capsys):
    from switchpot import examples

    text = examples.path("two_rooms").read_text()
    text = text.replace("start = [0.6, 0.6,", "start = [1.0, 1.7,")
    path = tmp_path / "mine.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"error: {path}: the start (1, 1.7) lies inside an obstacle" in err
    assert not (tmp_path / "out").exists()


def test_a_failed_navigation_summary_lists_its_violations(tmp_path, capsys):
    import json

    from switchpot import examples

    path = tmp_path / "short.toml"
    path.write_text(examples.path("two_rooms").read_text().replace("t_max = 400.0", "t_max = 10.0"))
    assert main(["run", str(path), "--no-progress", "--out", str(tmp_path / "out")]) == 3
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["certificate"]["holds"] is False
    assert list(summary["violations"]) == ["goal_m"]  # every bound held; only time ran out
    assert summary["violations"]["goal_m"] == summary["certificate"]["final_position_error_m"] > 0
    assert "violations: goal" in capsys.readouterr().out


@pytest.mark.parametrize("scenario", ["nmpc_plan", "kinematic_two_rooms", "iwp-velocity"])
def test_gif_where_nothing_animates_is_refused(scenario, tmp_path, capsys):
    assert main(["run", scenario, "--gif", "--out", str(tmp_path / "out")]) == 2
    assert "draws no animation" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_rerun_leaves_no_stale_animation_nor_a_killed_runs_staging_folder(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    leftover = out / f".switchpot-staging-{dead}-x1y2"  # as a SIGKILLed run leaves it
    leftover.mkdir(parents=True)
    (out / "navigation.gif").write_bytes(b"GIF89a from an earlier run")
    assert main(["run", "two_rooms", "--no-progress", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "limits.png", "map.png", "summary.json", "trajectory.csv", "trajectory.npz"
    ]  # fmt: skip


def _read_trajectory(out: Path) -> tuple[dict, list[str], dict]:
    """``trajectory.npz`` as a dict, the CSV header, and the CSV columns by bare name."""
    import csv

    import numpy as np

    with np.load(out / "trajectory.npz") as npz:
        arrays = {name: npz[name] for name in npz.files}
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    names = [column.split(" [", 1)[0] for column in header]
    values = np.array(rows[1:], dtype=float)
    return arrays, header, {name: values[:, i] for i, name in enumerate(names)}


@pytest.mark.parametrize(
    "scenario, edit, exit_code, first",
    [
        # navigation (the unicycle), the pendulum crossing (shortened: it exits 3, yet writes
        # its data), the NMPC plan: each kind's own result object
        ("two_rooms", None, 0, ["t [s]", "xc [m]", "yc [m]", "theta [rad]", "v [m/s]"]),
        ("pendulum_corridor", ("duration = 200.0", "duration = 4.0"), 3,
         ["t [s]", "xo [m]", "yo [m]", "theta [rad]", "alpha [rad]"]),
        ("nmpc_plan", None, 0, ["t [s]", "xo [m]", "yo [m]", "theta [rad]", "alpha [rad]"]),
    ],
)  # fmt: skip
def test_run_writes_the_trajectory_beside_the_summary(
    scenario, edit, exit_code, first, tmp_path, monkeypatch
):
    """trajectory.npz and trajectory.csv hold the result's own arrays under its state and
    input names, the CSV header with units; summary.json lists both files."""
    import json

    import numpy as np

    from switchpot import examples
    from switchpot.kinds import nmpc as nmpc_kind
    from switchpot.results import SimulationResult

    seen: dict = {}
    files_of = SimulationResult.trajectory_files
    columns_of = nmpc_kind.tracking_columns

    def spy_result(self):
        seen["columns"] = self.trajectory_columns()
        seen["names"] = ("t", *self.state_names, *self.input_names)
        return files_of(self)

    def spy_nmpc(tracked):
        columns, units = columns_of(tracked)
        seen["columns"] = columns
        seen["tracked"] = tracked
        return columns, units

    monkeypatch.setattr(SimulationResult, "trajectory_files", spy_result)
    monkeypatch.setattr(nmpc_kind, "tracking_columns", spy_nmpc)
    source = str(examples.path(scenario))
    if edit is not None:
        text = examples.path(scenario).read_text()
        assert edit[0] in text
        source = str(tmp_path / f"{scenario}.toml")
        Path(source).write_text(text.replace(*edit))
    out = tmp_path / "out"
    assert main(["run", source, "--no-progress", "--out", str(out)]) == exit_code
    arrays, header, csv_columns = _read_trajectory(out)
    expected = seen["columns"]
    assert header[: len(first)] == first
    assert "unit unknown" not in " ".join(header[: len(first)])
    assert list(arrays) == list(expected) == list(csv_columns)
    for name, values in expected.items():
        np.testing.assert_array_equal(arrays[name], values, err_msg=name)
        # the CSV's decimal floats round-trip (repr): the same numbers, NaN where undefined
        np.testing.assert_array_equal(csv_columns[name], values, err_msg=name)
    if "tracked" in seen:  # NMPC: the tracked closed loop, states and torques
        trajectory = seen["tracked"].trajectory
        np.testing.assert_array_equal(arrays["t"], trajectory.t)
        np.testing.assert_array_equal(arrays["alpha"], trajectory.state("alpha"))
        np.testing.assert_array_equal(arrays["tau_r"][:-1], trajectory.tau[:, 0])
    else:  # the result's state and input names are the columns after t
        assert tuple(arrays)[: len(seen["names"])] == seen["names"]
    files = json.loads((out / "summary.json").read_text())["files"]
    assert str(out / "trajectory.npz") in files and str(out / "trajectory.csv") in files


def test_codegen_without_a_c_compiler_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    def no_work(*args, **kwargs):
        raise AssertionError("compiled the model although no C compiler is there")

    monkeypatch.setattr("switchpot.codegen.compile", no_work)
    monkeypatch.setenv("PATH", str(tmp_path))  # cc, gcc, clang: none on it
    monkeypatch.delenv("CC", raising=False)
    assert main(["codegen", "unicycle", "--out", str(tmp_path / "c")]) == 2
    assert "no C compiler found" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize(
    "example, old, new",
    [
        ("kinematic_two_rooms", "t_max = 400.0", "t_max = 5.0"),
        ("pendulum_corridor", "duration = 200.0", "duration = 5.0"),
        ("helicopter_room", "goal_yaw = 0.1745", "goal_yaw = 0.1745\nt_max = 5.0"),
    ],
)
def test_every_failed_summary_lists_its_violations(example, old, new, tmp_path):
    """Out of time before the goal: the run exits 3 and its summary names the goal (only)."""
    import json

    from switchpot import examples

    text = examples.path(example).read_text()
    assert old in text
    path = tmp_path / f"{example}.toml"
    path.write_text(text.replace(old, new))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 3
    certificate = json.loads((tmp_path / "out" / "summary.json").read_text())["certificate"]
    assert certificate["holds"] is False
    assert certificate["violations"] == ["goal"]


# -- start-up (issue 17): `switchpot --help` answers without the heavy libraries -----------------
#: Modules that take 0.1-0.6 s each to import; none is needed to print help or the version.
HEAVY_MODULES = ("sympy", "casadi", "scipy", "matplotlib")


def _modules_after(code: str, cwd: Path) -> list[str]:
    """The heavy modules a fresh interpreter holds after running ``code`` (with the switchpot
    this test imports: the checkout's or the installed wheel's)."""
    import subprocess
    import sys

    import switchpot

    probe = (
        code
        + f"\nimport sys\nprint(sorted(m for m in {HEAVY_MODULES!r} if m in sys.modules))"
    )
    environment = {**os.environ, "PYTHONPATH": str(Path(switchpot.__file__).resolve().parents[1])}
    done = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=cwd,
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return eval(done.stdout.strip().splitlines()[-1])  # a list literal printed by the probe


@pytest.mark.parametrize("argv", [["--help"], ["--version"], [], ["-h", "run"]])
def test_help_and_version_import_neither_sympy_nor_casadi(argv, tmp_path):
    code = (
        "from switchpot.cli import main\n"
        f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass"  # argparse exits after help
    )
    assert _modules_after(code, tmp_path) == []


def test_importing_the_command_line_and_the_faces_imports_no_heavy_module(tmp_path):
    code = (
        "import switchpot.cli\n"
        "from switchpot import codegen, models\n"
        "assert 'unicycle' in models.available()\n"
        "codegen.default_cache_dir()"
    )
    assert _modules_after(code, tmp_path) == ["casadi"]  # codegen's functions are CasADi's
    assert _modules_after("import switchpot.cli\nfrom switchpot import models", tmp_path) == []


def test_the_light_parser_prints_the_same_help_as_the_full_one():
    """`switchpot --help` is printed by a parser with the other commands' details left out: the
    same text (the sweep's one-line help included, which lives in switchpot.sweep)."""
    assert build_parser(commands=()).format_help() == build_parser().format_help()


@pytest.mark.parametrize(
    "argv, command",
    [
        (["run", "maze"], "run"),
        (["--cache-dir", "run", "models"], "models"),  # a cache folder named "run"
        (["--cache", "/tmp/c", "regen", "unicycle"], "regen"),
        (["--cache-dir=/tmp/c", "sweep", "maze"], "sweep"),
        (["-h"], None),
        (["--vers", "run"], None),  # argparse prints the version and stops
        (["--", "run"], None),
    ],
)
def test_the_command_is_found_before_the_parser_is_built(argv, command):
    from switchpot.cli import _command_in

    assert _command_in(argv) == command


def test_a_command_parsed_with_the_light_parser_runs(tmp_path, capsys):
    # the global option's value looks like a command: the full parser is built for `examples`
    assert main(["--cache-dir", str(tmp_path / "run"), "examples"]) == 0
    assert "two_rooms" in capsys.readouterr().out


def test_run_gif_is_a_small_labelled_animation(tmp_path):
    """--gif: an animated GIF under 1 MB (the issue's bound) whose frames differ (the robot
    moves, the clock counts); its cost is measured by benchmarks/bench_gif.py."""
    from PIL import Image

    out = tmp_path / "out"
    assert main(["run", "two_rooms", "--gif", "--no-progress", "--out", str(out)]) == 0
    gif = out / "navigation.gif"
    assert gif.read_bytes().startswith(b"GIF89a")
    assert gif.stat().st_size < 1_000_000
    with Image.open(gif) as image:
        assert image.n_frames == 64 and image.size == (576, 320)
        first = image.convert("RGB").tobytes()
        image.seek(image.n_frames - 1)
        assert image.convert("RGB").tobytes() != first
