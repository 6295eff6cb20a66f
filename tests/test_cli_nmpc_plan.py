"""`switchpot nmpc plan`: a sinc NMPC plan for any vehicle from the command line, in-process
(like tests/test_cli.py): exit 0 when every bound holds on the whole plan, 3 when one does not,
2 for bad input (and then nothing is written); the actions iwp and receding refuse its
arguments as before."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from switchpot.cli import build_parser, main

#: A map with one round obstacle between the start (0, 0) and the goal (2, 0).
MAP = """\
# read as the navigation scenario files read their [map]
[map]
bounds = [[-0.6, -1.2], [2.6, 1.2]]
circles = [[1.0, 0.05, 0.35]]
"""


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def test_a_plan_in_open_space_holds_and_writes_its_files(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["nmpc", "plan", "--vehicle", "unicycle", "--goal", "1.5", "1", "1.57",
                 "--out", str(out)])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0, text
    assert "Solve_Succeeded" in text and "every bound held on the whole plan" in text
    assert "input_norm" in text
    for name in ("path.png", "inputs.png", "states.png", "summary.json"):
        assert (out / name).stat().st_size > 0, name
    summary = _summary(out)
    assert summary["certificate"]["holds"] is True
    # the end position to IPOPT's constraint tolerance (measured 2e-8 m), the heading exactly
    assert summary["plan"]["end_pose"] == pytest.approx([1.5, 1.0, 1.57], abs=1e-6)
    assert summary["plan"]["check_points"] == 1
    bound = next(c for c in summary["certificate"]["checks"] if c["name"] == "input_norm")
    assert bound["limit"] == 0.7 and bound["value"] <= 0.7  # Table 3.1's tau_max
    assert not list(out.glob(".*"))  # atomic writes leave no temporary files


def test_a_plan_through_a_map_goes_around_the_obstacle(tmp_path, capsys):
    map_file = tmp_path / "map.toml"
    map_file.write_text(MAP)
    out = tmp_path / "out"
    arguments = ["nmpc", "plan", "--vehicle", "unicycle", "--goal", "2", "0", "0",
                 "--map", str(map_file), "--out", str(out)]  # fmt: skip
    assert main(arguments) == 0, capsys.readouterr()
    summary = _summary(out)
    assert summary["corridor_bubbles"] > 3 and summary["map"] == str(map_file)
    checks = {c["name"]: c for c in summary["certificate"]["checks"]}
    assert checks["corridor"]["holds"] and checks["corridor"]["value"] <= 0.0
    assert "corridor" in capsys.readouterr().out


def test_an_unreachable_goal_exits_3_with_ipopt_status_and_the_closest_plan(tmp_path, capsys):
    out = tmp_path / "out"
    arguments = ["nmpc", "plan", "--vehicle", "unicycle", "--goal", "6", "0", "0",
                 "--horizon", "3", "--out", str(out)]  # fmt: skip
    assert main(arguments) == 3
    text = capsys.readouterr().out
    assert "IPOPT: Infeasible_Problem_Detected" in text and "lengthen --horizon" in text
    assert "closest plan (weighted end): Solve_Succeeded" in text
    certificate = _summary(out)["certificate"]
    assert certificate["ipopt_status"] == "Infeasible_Problem_Detected"
    assert "ipopt" in certificate["violations"] and "lengthen --horizon" in certificate["advice"]
    assert _summary(out)["plan"]["closest_plan"]["status"] == "Solve_Succeeded"


def test_a_node_only_plan_that_overshoots_its_bound_exits_3(tmp_path, capsys):
    out = tmp_path / "out"
    arguments = ["nmpc", "plan", "--vehicle", "unicycle", "--goal", "2", "0", "0",
                 "--horizon", "3.9", "--check-points", "0", "--out", str(out)]  # fmt: skip
    assert main(arguments) == 3
    text = capsys.readouterr().out
    assert "input_norm" in text and "FAILED" in text and "NOT MET" in text
    summary = _summary(out)  # the files are written all the same
    assert summary["certificate"]["holds"] is False
    assert summary["certificate"]["violations"] == ["input_norm"]
    assert (out / "inputs.png").exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--vehicle", "unicycle", "--goal", "1", "1"], "takes 3 numbers"),
        (["--goal", "1", "1", "0"], "needs --vehicle"),
        (["--vehicle", "bicycle", "--goal", "1", "1", "0"], "bicycle"),
        (["--vehicle", "wheeled_pendulum", "--goal", "1", "1", "0", "--u-max", "1"], "[q; nu]"),
        (["--vehicle", "helicopter", "--goal", "1", "1", "0"], "no default input bound"),
        (["--vehicle", "unicycle", "--goal", "1", "1", "0", "--map", "missing.toml"], "no such"),
        (["--vehicle", "unicycle", "--goal", "1", "1", "0", "--state-bound", "beta", "-1", "1"],
         "not a state of unicycle"),
        (["--vehicle", "unicycle", "--goal", "1", "1", "0", "--state-bound", "v", "a", "1"],
         "must be numbers"),
    ],  # fmt: skip
)
def test_bad_input_exits_2_and_writes_nothing(extra, message, tmp_path, capsys):
    arguments = [str(tmp_path / a) if a.endswith(".toml") else a for a in extra]
    out = tmp_path / "out"
    assert main(["nmpc", "plan", *arguments, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "switchpot nmpc: error:" in err and message in err, err
    assert not out.exists()


def test_a_goal_inside_an_obstacle_names_the_goal_and_the_fix(tmp_path, capsys):
    map_file = tmp_path / "map.toml"
    map_file.write_text(MAP)
    arguments = ["nmpc", "plan", "--vehicle", "unicycle", "--goal", "1", "0.05", "0",
                 "--map", str(map_file), "--out", str(tmp_path / "out")]  # fmt: skip
    assert main(arguments) == 2
    err = capsys.readouterr().err
    assert "goal (1, 0.05) has clearance" in err and "move the goal" in err


def test_a_bad_output_folder_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("the plan started although its output folder is unusable")

    monkeypatch.setattr("switchpot.codegen.compile", no_work)
    a_file = tmp_path / "a_file"
    a_file.write_text("mine\n")
    arguments = ["nmpc", "plan", "--vehicle", "unicycle", "--goal", "1", "1", "0"]
    assert main([*arguments, "--out", str(a_file)]) == 2
    assert "is a file" in capsys.readouterr().err and a_file.read_text() == "mine\n"


@pytest.mark.parametrize(
    "arguments, named",
    [
        (["nmpc", "iwp", "fig6_8"], "SCENARIO"),
        (["nmpc", "receding", "--goal", "1", "1"], "--goal"),
        (["nmpc", "receding", "safe_stop", "--check-points", "1"], "--check-points"),
        (["nmpc", "iwp", "--vehicle", "unicycle"], "--vehicle"),
        (["nmpc", "receding", "--map", "m.toml"], "--map"),
        (["nmpc", "plan", "safe_stop", "--vehicle", "unicycle", "--goal", "1", "1", "0"],
         "SCENARIO"),
        (["nmpc", "iwp", "--goal", "1", "1", "0"], "takes 2 numbers"),
    ],  # fmt: skip
)
def test_arguments_of_another_action_are_refused(arguments, named, tmp_path, capsys):
    assert main([*arguments, "--out", str(tmp_path / "out")]) == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_nmpc_help_shows_plan_with_examples_and_every_argument_explained():
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    nmpc = commands.choices["nmpc"]
    text = nmpc.format_help()
    assert "switchpot nmpc plan --vehicle unicycle" in text.split("examples:")[1]
    assert "exit codes" in text.lower()
    for action in nmpc._actions:
        if action.dest != "help":
            assert action.help, action.dest
