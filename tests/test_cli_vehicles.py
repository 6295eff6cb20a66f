"""Navigation of vehicles other than the unicycle from the command line and scenario files:
``run --vehicle``, ``[vehicle] model = ...`` with its layout keys, ``--no-import``, and
``sweep --vehicle`` (issue 13)."""

from __future__ import annotations

import json
import textwrap

import pytest

from switchpot.cli import main
from switchpot.errors import ScenarioError

TWO_ROOMS = """\
start = [0.6, 0.6, 0.0]
goal = [3.4, 0.6, 0.0]

[map]
bounds = [[0.0, 0.0], [4.0, 2.4]]
circles = [[1.0, 1.7, 0.25]]
segments = [[2.0, 0.0, 2.0, 1.1]]
"""


def _file(tmp_path, vehicle: str, extra: str = "") -> str:
    path = tmp_path / "scene.toml"
    path.write_text(TWO_ROOMS + textwrap.dedent(vehicle) + extra)
    return str(path)


def test_run_maze_with_the_tricycle_reaches_the_goal_with_every_bound_held(tmp_path, capsys):
    assert main(["run", "maze", "--vehicle", "tricycle", "--out", str(tmp_path),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "vehicle: tricycle" in out and "every bound held" in out
    assert "reported, not required" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["vehicle"]["model"] == "tricycle"
    assert summary["vehicle"]["goal_heading"] == "reported"
    c = summary["certificate"]
    assert c["holds"] and c["goal_reached"] and not c["stalled"]
    assert c["final_position_error_m"] <= 0.125 * 0.23  # delta Ri of the steered wheel
    assert c["max_torque_ratio"] <= 1 and c["max_kinetic_ratio"] <= 1 and c["min_clearance_m"] > 0
    assert all(check["holds"] for check in c["checks"])
    # the state is the tricycle's: [x, y, theta, beta, v, betadot]
    assert summary["vehicle"]["state"] == ["x", "y", "theta", "beta", "v", "betadot"]
    assert abs(summary["final_state"][3]) < 1.3
    assert 150 < summary["simulated_time_s"] < 400  # 231 s when written


def test_a_scenario_file_names_its_model_and_layout(tmp_path):
    from switchpot.scenario import load_scenario

    path = _file(tmp_path, """
        [vehicle]
        model = "tricycle"
        l = 0.18
        spread = {beta = 1.2}
        free = 0.5
    """)
    scenario = load_scenario(path)
    assert scenario.model == "tricycle" and scenario.vehicle.l == 0.18
    assert scenario.layout.spread == {"beta": 1.2} and scenario.layout.free == 0.5
    # the tricycle's profile: its damping, its reported goal heading, Ri its own
    assert scenario.control.alpha_hat_m_A == 2.0 and scenario.settings.goal_heading == "reported"
    assert scenario.control.Ri == scenario.vehicle.Ri


@pytest.mark.parametrize(
    "vehicle, message",
    [
        ('[vehicle]\nmodel = "tricycle"\nm = 3.0\n', "vehicle.m"),
        ('[vehicle]\nmodel = "tricycle"\nl = -1.0\n', "l"),
        ('[vehicle]\nmodel = "tricycle"\nfree = 1.5\n', "free"),
        ('[vehicle]\nmodel = "tricycle"\n[control]\nRi = 0.3\n', r"set \[vehicle\] radius"),
        ('[vehicle]\nmodel = 3\n', "vehicle.model"),
    ],
)
def test_bad_vehicle_tables_are_refused_naming_the_key(tmp_path, vehicle, message):
    from switchpot.scenario import load_scenario

    with pytest.raises(ScenarioError, match=message):
        load_scenario(_file(tmp_path, vehicle))


def _external_module(tmp_path, monkeypatch) -> str:
    """A module of the user's: the unicycle of Table 3.1, under another name for the model."""
    folder = tmp_path / "site"
    folder.mkdir()
    (folder / "my_robots.py").write_text(textwrap.dedent("""
        from switchpot.models import unicycle

        def rover(**overrides):
            return unicycle.build(unicycle.UNICYCLE_TABLE_3_1.replace(**overrides))
    """))
    monkeypatch.syspath_prepend(str(folder))
    return "my_robots:rover"


def test_a_model_from_a_users_module_is_imported_when_run_and_refused_with_no_import(
    tmp_path, monkeypatch, capsys
):
    spec = _external_module(tmp_path, monkeypatch)
    path = _file(tmp_path, f'[vehicle]\nmodel = "{spec}"\nm = 19.0\n')
    out = tmp_path / "out"
    assert main(["run", path, "--no-import", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "my_robots" in err and "--no-import" in err
    assert not out.exists(), "nothing is written for a refused file"
    import sys

    assert "my_robots" not in sys.modules, "--no-import must refuse before importing"
    assert main(["run", path, "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "imported module my_robots" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["vehicle"]["model"] == spec and summary["certificate"]["holds"]


def test_vehicle_applies_to_navigation_only(tmp_path, capsys):
    assert main(["run", "multi-robot", "--vehicle", "tricycle", "--out", str(tmp_path)]) == 2
    assert "--vehicle applies to navigation" in capsys.readouterr().err


def test_vehicle_does_not_replace_a_files_own_vehicle(tmp_path, capsys):
    path = _file(tmp_path, "[vehicle]\nm = 19.0\n")
    assert main(["run", path, "--vehicle", "tricycle", "--out", str(tmp_path / "o")]) == 2
    assert 'set [vehicle] model = "tricycle"' in capsys.readouterr().err


def test_sweep_vehicle_runs_the_same_rooms_with_their_own_fingerprints():
    from switchpot.sweep.jobs import parse_spec
    from switchpot.sweep.worker import run_job

    unicycle, tricycle = parse_spec(["random:2"]), parse_spec(["random:2"], vehicle="tricycle")
    assert [j.seed for j in unicycle] == [j.seed for j in tricycle]
    assert not {j.fingerprint for j in unicycle} & {j.fingerprint for j in tricycle}
    scenario = tricycle[0].build()
    assert scenario.model == "tricycle"
    assert scenario.scene.ball_centres.tolist() == unicycle[0].build().scene.ball_centres.tolist()
    row = run_job(tricycle[0])
    assert row["vehicle"] == "tricycle" and row["status"] in ("ok", "certificate_failed", "no_path")
    with pytest.raises(Exception, match="nosuch"):
        parse_spec(["random:2"], vehicle="nosuch")
    # a file naming its own vehicle and layout (dicts in [vehicle]) runs in the sweep as well
    (job,) = parse_spec(["tricycle_two_rooms"])
    row = run_job(job)
    assert (row["vehicle"], row["status"]) == ("tricycle", "ok"), row["message"]
