"""Scenario files: a valid file runs end to end through the CLI; every malformed key is reported
with the file and the key."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from switchpot.cli import main
from switchpot.scenario import ScenarioError, load_scenario, resolve_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "scenarios" / "two_rooms.toml"


def test_example_scenario_loads_with_overrides():
    s = load_scenario(EXAMPLE)
    assert s.name == "two_rooms" and s.settings.t_max == 400.0
    assert s.scene.n_obstacles >= 2
    assert resolve_scenario(str(EXAMPLE)).name == "two_rooms"
    assert resolve_scenario(None).name == "maze"


def test_cli_run_writes_figures_and_a_certificate(tmp_path, capsys):
    code = main(["run", str(EXAMPLE), "--out", str(tmp_path), "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0, out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["certificate"]["holds"] is True
    assert summary["certificate"]["max_torque_ratio"] <= 1.0
    for name in ("map.png", "limits.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    assert not list(tmp_path.glob("*.tmp*")) and not list(tmp_path.glob("summary.json.*"))


BAD = [
    (
        "start = [0, 0]\ngoal = [1, 1, 0]\n[map]\ncircles = [[1, 1, 0.2]]\n",
        "`start` must be a list of 3",
    ),
    ("start = [0, 0, 0]\ngoal = [1, 1, 0]\n", "`map` is missing"),
    ("start = [0, 0, 0]\ngoal = [1, 1, 0]\nspeed = 3\n[map]\ncircles = []\n", "`speed` is unknown"),
    ("start = [0, 0, 0]\ngoal = [1, 1, 0]\n[map]\ncircles = [[1, 1]]\n", "`map.circles[0]`"),
    ("start = [0, 0, 0]\ngoal = [1, 1, 0]\n[map]\nholes = []\n", "`map.holes` is unknown"),
    ("start = [0, 0, 0]\ngoal = [1, 1, 0]\n[map]\n", "has no obstacles"),
    (
        "start = [0, 0, 0]\ngoal = [1, 1, 0]\n[map]\ncircles = [[1, 1, 0.2]]\n[vehicle]\nm = -3\n",
        "must be > 0",
    ),
    (
        "start = [0, 0, 0]\ngoal = [1, 1, 0]\n[map]\ncircles = [[1, 1, 0.2]]\n"
        "[vehicle]\nmass = 3\n",
        "`vehicle.mass` is unknown",
    ),
    (
        "start = [0, 0, 0]\ngoal = [1, 1, 0]\n[map]\ncircles = [[1, 1, 0.2]]\n"
        "[simulation]\ndt = 'x'\n",
        "`simulation.dt` must be a number",
    ),
    ("start = [0, 0, 0]\ngoal = [1, 1, nan]\n[map]\ncircles = [[1, 1, 0.2]]\n", "must be finite"),
    ("start = [0, 0, 0\n", "not valid TOML"),
    (  # found by tests/properties/test_bad_inputs.py: was an AttributeError
        "start = [0, 0, 0]\ngoal = [1, 1, 0]\nvehicle = 0\n[map]\ncircles = [[1, 1, 0.2]]\n",
        "`vehicle` must be a table",
    ),
]


@pytest.mark.parametrize("text, message", BAD, ids=[m for _, m in BAD])
def test_malformed_scenarios_name_the_file_and_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)


def test_unknown_builtin_is_exit_code_2(capsys):
    assert main(["run", "no-such-scenario"]) == 2
    assert "no-such-scenario" in capsys.readouterr().err
