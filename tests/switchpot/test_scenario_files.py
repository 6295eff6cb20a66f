"""Scenario files of every kind (``experiment``, ``wheeled_pendulum``, ``helicopter``; the
``navigation`` kind has tests/switchpot/test_scenario.py): the examples in scenarios/ load and
run to a certificate through ``switchpot run``, with what the certificate claims checked on the
summary; every class of bad key is a :class:`ScenarioError` naming the file and the dotted key;
fuzzed files of the three kinds raise nothing else and write nothing.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import json
import math
import re
import tomllib
import typing
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from switchpot import scenario_fields
from switchpot.cli import main
from switchpot.errors import SwitchpotError
from switchpot.nmpc.jobs import PlanJobSettings
from switchpot.nmpc.problems import IWPPlanParameters
from switchpot.scenario import (
    ExperimentScenario,
    HelicopterScenario,
    KinematicScenario,
    NmpcScenario,
    PendulumScenario,
    ScenarioError,
    load_scenario,
    load_scenario_file,
    scenario_kind,
)
from switchpot.vehicles import helicopter as hc
from switchpot.vehicles import wheeled_pendulum as iwp
from switchpot.vehicles.unicycle.experiment import (
    ExperimentSettings,
    Faults,
    InjectedObstacle,
    SensorRing,
)
from switchpot.vehicles.unicycle.kinematic import KinematicSettings
from switchpot.vehicles.wheeled_pendulum import CrossingSettings
from tests.properties.test_bad_inputs import FUZZ, toml_dumps, toml_junk

ROOT = Path(__file__).resolve().parents[2] / "scenarios"
NOISE = ROOT / "three_robots_noise.toml"
OBSTACLE = ROOT / "unknown_obstacle.toml"
PENDULUM = ROOT / "pendulum_corridor.toml"
HELICOPTER = ROOT / "helicopter_room.toml"
NMPC = ROOT / "nmpc_plan.toml"
KINEMATIC = ROOT / "kinematic_two_rooms.toml"
RI = 0.203  # Table 3.1 robot radius [m]


def doc(path: Path) -> dict:
    return tomllib.loads(path.read_text())


def write(tmp_path: Path, data: dict, name: str = "scenario.toml") -> Path:
    path = tmp_path / name
    path.write_text(toml_dumps(data))
    return path


def run_cli(path: Path, out: Path, *extra: str) -> tuple[int, dict]:
    code = main(["run", str(path), "--out", str(out), *extra])
    return code, json.loads((out / "summary.json").read_text())


# -- the examples load into the dataclasses they name ---------------------------------------------
def test_every_example_loads_with_its_overrides():
    noise = load_scenario_file(NOISE)
    assert isinstance(noise, ExperimentScenario) and noise.kind == "experiment"
    assert [t.name for t in noise.tasks] == ["robot 1", "robot 2", "robot 3"]
    assert noise.settings.reserve_bubbles is True and noise.settings.t_max == 300.0
    assert noise.settings.faults.position_noise == 0.01 and noise.settings.faults.seed == 1
    assert noise.unknown is None and noise.known.bounds is not None
    obstacle = load_scenario_file(OBSTACLE)
    assert obstacle.settings.faults.obstacle == InjectedObstacle(6.0, 0.1, 0)
    assert obstacle.unknown.n_obstacles == 1 and obstacle.unknown.bounds is None
    pendulum = load_scenario_file(PENDULUM)
    assert isinstance(pendulum, PendulumScenario)
    assert pendulum.plant == (("Iyy", 1.914),) and pendulum.vehicle.Iyy == 1.8229
    assert pendulum.gains == iwp.BUBBLE_GAINS and pendulum.settings.duration == 200.0
    heli = load_scenario_file(HELICOPTER)
    assert isinstance(heli, HelicopterScenario) and heli.scene.dim == 3 and not heli.sampled
    assert heli.scene.triangles.shape == (2 * 6**2, 3, 3)  # the terrain mesh
    assert heli.settings.goal_yaw == pytest.approx(math.radians(10.0), abs=1e-4)
    plan = load_scenario_file(NMPC)
    assert isinstance(plan, NmpcScenario) and plan.plan.goal == (1.0, -0.6)
    assert plan.plan.check_points == 1 and plan.job == PlanJobSettings(perturbation=0.02)


def test_navigation_reader_refuses_other_kinds_and_the_sweep_says_why():
    from switchpot.sweep import SweepError, parse_spec

    with pytest.raises(ScenarioError, match="`kind` is 'experiment'"):
        load_scenario(NOISE)
    kinds = {p.stem: scenario_kind(p) for p in ROOT.glob("*.toml")}
    assert kinds["two_rooms"] == "navigation" and kinds["helicopter_room"] == "helicopter"
    with pytest.raises(SweepError, match="kind"):
        parse_spec([str(PENDULUM)])


def test_a_sweep_glob_keeps_the_navigation_files_and_names_the_others(caplog):
    from switchpot.sweep import SweepError, parse_spec

    with caplog.at_level("WARNING", logger="switchpot"):
        jobs = parse_spec([str(ROOT / "*.toml")])
    assert {j.name for j in jobs} == {
        p.stem for p in ROOT.glob("*.toml") if scenario_kind(p) == "navigation"
    }
    err = caplog.text  # a warning of the library's log (the command line shows it)
    assert "three_robots_noise.toml (experiment)" in err and "helicopter" in err
    with pytest.raises(SweepError, match="no navigation scenario"):
        parse_spec([str(ROOT / "helicopter*.toml")])


# -- each kind runs to a certificate ---------------------------------------------------------------
def test_injected_obstacle_file_reaches_the_goal_without_touching_anything(tmp_path, capsys):
    code, info = run_cli(OBSTACLE, tmp_path)
    assert code == 0, capsys.readouterr().out
    assert "every bound held" in capsys.readouterr().out
    (robot,) = info["robots"]
    c = robot["certificate"]
    assert robot["reached"] and c["holds"] and c["violations"] == {}
    # the obstacle appeared (not before its time) and was seen, avoided, and counted
    appeared = info["injected_obstacle"]
    assert appeared["time_s"] >= 6.0 and appeared["radius_m"] == 0.1
    unknown = c["min_unknown_clearance_m"]
    assert 0 < unknown and 0 < c["min_clearance_m"] <= unknown
    assert c["max_torque_ratio"] <= 1 and c["max_plant_kinetic_ratio"] <= 1
    assert c["max_lyapunov_level"] < 1 and not c["left_bubble"]
    assert robot["sensed_points"] > 0 and info["source"] == str(OBSTACLE)
    assert info["faults"] == ["obstacle of radius 0.1 m in robot 0's next bubble at t >= 6 s"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "map.png", "speeds.png", "summary.json", "trajectory.csv", "trajectory.npz"
    ]


def test_noisy_robots_never_touch_and_the_certificate_names_what_noise_broke(tmp_path, capsys):
    data = doc(NOISE)
    data["experiment"]["t_max"] = 100.0  # the crossing is over by then; CI runs it short
    code, info = run_cli(write(tmp_path, data), tmp_path / "out")
    out = capsys.readouterr().out
    assert code == 3 and "NOT MET" in out  # noise breaks the noise-free proof, and it says so
    assert len(info["robots"]) == 3 and info["min_robot_distance_m"] > 2 * RI
    for robot in info["robots"]:
        c = robot["certificate"]
        assert c["min_clearance_m"] > 0 and c["collision_free"]
        assert c["min_robot_distance_m"] > 2 * RI and "robot_distance" not in c["violations"]
        assert c["max_torque_ratio"] <= 1 and c["max_plant_kinetic_ratio"] <= 1
        assert 0 < c["max_localisation_error_m"] < 0.06  # 1 cm noise in x and y, many samples
        assert set(c["violations"]) <= {"lyapunov_level", "containment"}
        assert c["faults"] == ["localisation noise 0.01 m, 0.01745 rad (seed 1)"]
    assert info["settings"]["reserve_bubbles"] is True
    assert (tmp_path / "out" / "separation.png").stat().st_size > 10_000


def test_pendulum_file_crosses_the_corridor_within_its_pitch_limit(tmp_path, capsys):
    code, info = run_cli(PENDULUM, tmp_path)
    assert code == 0, capsys.readouterr().out
    run = info["runs"]["crossing"]
    checks = info["certificate"].pop("checks")  # the named checks (switchpot.certificates)
    assert info["certificate"] == {
        "goal_reached": True,
        "alpha_within_limit": True,
        "collision_free": True,
        "contained": True,
        "violations": [],
        "holds": True,
    }
    assert [c["name"] for c in checks if c["holds"]] == [
        "goal", "pitch", "collision", "left_bubble"
    ]  # fmt: skip
    assert run["max_abs_alpha_deg"] <= run["alpha_m_deg"] == pytest.approx(20.0, abs=0.01)
    assert run["min_clearance_m"] > run["robot_radius_m"] == 0.3
    assert run["min_containment_margin_m"] >= 0 and run["final_goal_error_m"] <= 0.011
    assert info["plant"] == {"Iyy_kg_m2": 1.914}  # the model mismatch was applied
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [
        "crossing.png", "crossing_signals.png", "summary.json", "trajectory.csv", "trajectory.npz"
    ]


def test_helicopter_file_flies_the_room_without_collision(tmp_path, capsys):
    code, info = run_cli(HELICOPTER, tmp_path, "--sampled")  # the flag overrides the file
    assert code == 0, capsys.readouterr().out
    c = info["certificate"]
    assert c["holds"] and c["reached"] and not c["left_bubble"] and not c["collision"]
    assert c["min_clearance_margin_m"] > 0 and c["max_rho"] < 1
    assert c["inputs_within_limits"] and c["tilt_within_bound"] and c["W_path_drops_at_switches"]
    assert c["final_position_error_m"] <= 0.05 and info["mode"] == "sampled" and c["sampled"]
    assert info["plan"]["bubbles"] > 2 and info["path_settings"]["goal_yaw_rad"] == 0.1745
    assert (tmp_path / "path3d.png").stat().st_size > 10_000


def test_kinematic_file_reaches_the_goal_within_its_speed_limits(tmp_path, capsys):
    scenario = load_scenario_file(KINEMATIC)
    assert isinstance(scenario, KinematicScenario) and scenario.settings.bubble_size == "fixed"
    assert scenario.limits.v_max == 0.12 and scenario.settings.t_max == 400.0
    code, info = run_cli(KINEMATIC, tmp_path)
    assert code == 0, capsys.readouterr().out
    c = info["certificate"]
    assert c["holds"] and c["goal_reached"] and not c["left_bubble"]
    assert c["max_speed_ratio"] <= 1 and c["max_turn_ratio"] <= 1 and c["min_clearance_m"] > 0
    assert info["v_max_m_per_s"] == 0.12 and info["source"] == str(KINEMATIC)
    slower = _set(doc(KINEMATIC), "kinematic.v_max", 0.06)
    code, info = run_cli(write(tmp_path, slower), tmp_path / "slower")
    assert code == 0 and info["v_max_m_per_s"] == 0.06
    assert info["certificate"]["time_s"] > c["time_s"]  # the cap is what sets the pace


def test_nmpc_file_plans_within_its_bounds_on_the_whole_plan(tmp_path, capsys):
    """With a check point per interval the plan holds its torque and pitch bounds on the whole
    band-limited trajectory; the same file without check points overshoots the torque bound
    between the nodes, and the run says so (exit 3)."""
    code, info = run_cli(NMPC, tmp_path / "checked")
    assert code == 0, capsys.readouterr().out
    c = info["certificate"]
    assert c["holds"] and c["ipopt_status"] == "Solve_Succeeded"
    assert c["normalised_torque_max_whole_plan"] * 0.7 <= 0.7 * (1 + 1e-6)
    assert c["max_abs_alpha_rad"] <= c["alpha_max_rad"] and c["end_point_error_m"] < 1e-6
    tracking = info["tracking"]  # on a plant 2 % off the model
    assert max(tracking["max_abs_xo_error_m"], tracking["max_abs_yo_error_m"]) < 0.05
    assert {Path(f).name for f in info["files"]} >= {"fig6_3.png", "fig6_5.png", "summary.json"}
    node_only = _set(doc(NMPC), "plan.check_points", 0)
    code, info = run_cli(write(tmp_path, node_only), tmp_path / "nodes")
    c = info["certificate"]
    assert code == 3 and not c["holds"] and not c["torque_bound_whole_plan"]
    assert c["normalised_torque_max_nodes"] <= 1 + 1e-6 < c["normalised_torque_max_whole_plan"]


def test_sampled_flag_is_for_helicopter_files_only(tmp_path, capsys):
    assert main(["run", str(PENDULUM), "--sampled", "--out", str(tmp_path / "x")]) == 2
    assert "helicopter" in capsys.readouterr().err and not (tmp_path / "x").exists()
    assert main(["run", "multi-robot", "--sampled", "--out", str(tmp_path / "y")]) == 2
    assert not (tmp_path / "y").exists()


# -- every class of bad key ------------------------------------------------------------------------
def _set(data: dict, dotted: str, value) -> dict:
    """``data`` with ``dotted`` (``a.b.c``, ``robots[1].start``) set to ``value`` (``...``:
    deleted)."""
    data = copy.deepcopy(data)
    *parents, last = dotted.replace("[", ".").replace("]", "").split(".")
    node = data
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    index = int(last) if isinstance(node, list) else last
    if value is ...:
        del node[index]
    else:
        node[index] = value
    return data


#: (example, dotted key, value (... deletes it), the key the message names, what it says)
BAD_KEYS = [
    # unknown keys, with the known ones listed
    (NOISE, "speed", 1.0, "`speed`", "known keys: ['control', 'experiment'"),
    (NOISE, "experiment.speed", 1.0, "`experiment.speed`", "'reserve_bubbles'"),
    (OBSTACLE, "faults.obstacle.size", 0.1, "`faults.obstacle.size`", "['radius', 'robot'"),
    (NOISE, "robots[1].speed", 1.0, "`robots[1].speed`", "['goal', 'name', 'start']"),
    (NOISE, "faults.plant_parameters.mass", 19.0, "faults.plant_parameters.mass", "'Iz'"),
    (NOISE, "unknown.bounds", [[0, 0], [1, 1]], "`unknown.bounds`", "circles, segments"),
    (PENDULUM, "pendulum.alpha", 0.3, "`pendulum.alpha`", "'alpha_m'"),
    (PENDULUM, "gains.lower.kx", 1.0, "`gains.lower.kx`", "'kav'"),
    (PENDULUM, "plant.mass", 1.0, "`plant.mass`", "'Iyy'"),
    (HELICOPTER, "helicopter.speed", 1.0, "`helicopter.speed`", "'half_length'"),
    (HELICOPTER, "map.terrain.height", 1.0, "`map.terrain.height`", "'amplitude'"),
    (HELICOPTER, "map.circles", [], "`map.circles`", "spheres"),
    (HELICOPTER, "control.gain", 1.0, "`control.gain`", "'kt'"),
    # types: a bool for a number, a number for a bool, a string, a list, a whole number
    (NOISE, "faults.position_noise", True, "`faults.position_noise`", "must be a number"),
    (NOISE, "experiment.reserve_bubbles", 1, "`experiment.reserve_bubbles`", "true or false"),
    (NOISE, "experiment.reservation_margin", True, "reservation_margin", "must be a number"),
    (NOISE, "experiment.bubble_axis", "up", "`experiment.bubble_axis`", "'target', 'step'"),
    (NOISE, "faults.setpoint_limits", [0.3], "`faults.setpoint_limits`", "list of 2 numbers"),
    (NOISE, "faults.setpoint_limits", [0.3, "x"], "`faults.setpoint_limits[1]`", "a number"),
    (NOISE, "faults.seed", 1.5, "`faults.seed`", "whole number"),
    (NOISE, "faults.torque_limit", "high", "`faults.torque_limit`", "must be a number"),
    (NOISE, "experiment.t_max", math.nan, "`experiment.t_max`", "finite"),
    (NOISE, "experiment.t_max", 10**400, "`experiment.t_max`", "too large"),
    (NOISE, "sensor", 16, "`sensor`", "SensorRing fields"),
    (HELICOPTER, "sampled", 1, "`sampled`", "true or false"),
    (HELICOPTER, "map.terrain.cells", 0, "`map.terrain.cells`", "in [1, 64]"),
    (PENDULUM, "pendulum.centre_path", "yes", "`pendulum.centre_path`", "true or false"),
    (PENDULUM, "pendulum.plan_samples", 2.5, "`pendulum.plan_samples`", "whole number"),
    # shapes and values of points and maps
    (NOISE, "robots[1].start", [3.4, 0.6], "`robots[1].start`", "list of 3 numbers"),
    (NOISE, "robots[2].name", "robot 1", "`robots[2].name`", "repeats 'robot 1'"),
    (NOISE, "robots", [], "`robots`", "at least one"),
    (NOISE, "name", "../elsewhere", "`name`", "without slashes"),
    (PENDULUM, "start", [0.6, 1.2, 0.0], "`start`", "list of 2 numbers"),
    (PENDULUM, "map.circles[1]", [4.6, 1.7, -0.3], "`map.circles[1]`", "radius must be > 0"),
    (HELICOPTER, "goal", [10.0, 8.0], "`goal`", "list of 3 numbers"),
    (HELICOPTER, "map.spheres[0]", [5.0, 4.0, 3.0, 0.0], "`map.spheres[0]`", "radius"),
    (HELICOPTER, "map.triangles", [[0, 0, 0, 1, 1, 1, 2, 2, 2]], "`map.triangles[0]`", "zero area"),
    (HELICOPTER, "map.segments[0]", [1, 1, 1, 1, 1, 1], "`map.segments[0]`", "zero length"),
    (HELICOPTER, "map.bounds", [[0, 0, 0], [0, 1, 1]], "`map.bounds`", "xmin, ymin, zmin"),
    # missing keys, unknown kinds, wrong robot index
    (OBSTACLE, "faults.obstacle.time", ..., "`faults.obstacle.time`", "is missing"),
    (NOISE, "robots[0].goal", ..., "`robots[0].goal`", "is missing"),
    (HELICOPTER, "map", ..., "`map`", "is missing"),
    (NOISE, "kind", "boat", "`kind`", "'wheeled_pendulum'"),
    (OBSTACLE, "faults.obstacle.robot", 1, "`faults.obstacle.robot`", "< 1 (the number"),
    (NOISE, "experiment.faults", {}, "`experiment.faults`", "top-level table [faults]"),
    # the dataclasses' own checks, prefixed with the file and the table
    (NOISE, "experiment.containment_margin", 1.5, "[experiment]", "containment_margin"),
    (NOISE, "sensor.rays", 2, "[sensor]", "SensorRing.rays"),
    (OBSTACLE, "faults.obstacle.radius", -0.1, "[faults.obstacle]", "InjectedObstacle.radius"),
    (NOISE, "faults.position_noise", -0.01, "[faults]", "Faults.position_noise"),
    (NOISE, "control.tau_max", -1.0, "[control]", "tau_max"),
    (PENDULUM, "pendulum.alpha_m", 2.0, "[pendulum]", "alpha_m"),
    (PENDULUM, "pendulum.radius_cap", 0.2, "[pendulum]", "radius_cap"),
    (PENDULUM, "gains.sigma", 0.5, "[gains]", "PositionGains.sigma"),
    (PENDULUM, "gains.lower.kav", 10.0, "[gains.lower]", "LowerLevelGains.kav"),
    (PENDULUM, "plant.Iyy", -1.0, "[plant]", "Iyy"),
    (PENDULUM, "vehicle.R", 0.0, "[vehicle]", "WheeledPendulumParameters.R"),
    (HELICOPTER, "helicopter.radius_cap", 0.5, "[helicopter]", "HeliPathSettings.radius_cap"),
    (HELICOPTER, "control.beta_h", 1.5, "[control]", "beta_h"),
    (HELICOPTER, "vehicle.m", -4.9, "[vehicle]", "HelicopterParameters.m"),
    (KINEMATIC, "simulation.bubble_size", "adaptive", "`simulation.bubble_size`", "fixed"),
    (KINEMATIC, "kinematic.v_max", -0.1, "[kinematic]", "v_max"),
    (KINEMATIC, "kinematic.vmax", 0.1, "`kinematic.vmax`", "'v_max'"),
    (KINEMATIC, "start", [0.6, 0.6], "`start`", "list of 3 numbers"),
    (NMPC, "plan.goal", [1.0, 1.0], "`plan.goal`", "top-level goal"),
    (NMPC, "plan.speed", 1.0, "`plan.speed`", "'alpha_max'"),
    (NMPC, "plan.check_points", 1.5, "`plan.check_points`", "whole number"),
    (NMPC, "plan.rest_inputs_at_end", 1, "`plan.rest_inputs_at_end`", "true or false"),
    (NMPC, "goal", [1.0], "`goal`", "list of 2 numbers"),
    (NMPC, "goal", ..., "`goal`", "is missing"),
    (NMPC, "job.budget", 5, "`job.budget`", "'early_iterations'"),
    (NMPC, "plan.N", 1, "[plan]", "too few"),
    (NMPC, "plan.formulation", "dense", "[plan]", "formulation"),
    (NMPC, "plan.terminal", "soft", "[plan]", "terminal"),
    (NMPC, "job.early_iterations", 0, "[job]", "early_iterations"),
    (NMPC, "job.perturbation", 1.5, "[job]", "perturbation"),
]


@pytest.mark.parametrize(
    "example, key, value, names, says",
    BAD_KEYS,
    ids=[f"{e.stem}:{k}={v!r}" for e, k, v, *_ in BAD_KEYS],
)
def test_bad_keys_name_the_file_the_key_and_what_was_expected(
    tmp_path, example, key, value, names, says
):
    path = write(tmp_path, _set(doc(example), key, value))
    with pytest.raises(ScenarioError) as err:
        load_scenario_file(path)
    message = str(err.value)
    assert message.startswith(f"{path}: "), message
    assert names in message and says in message, message


@pytest.mark.parametrize("example", [NOISE, PENDULUM, HELICOPTER], ids=lambda p: p.stem)
def test_cli_exits_2_and_writes_nothing_for_a_bad_file(tmp_path, capsys, example):
    data = _set(doc(example), "vehicle.unknown_parameter", 1.0)
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, data)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "vehicle.unknown_parameter" in err and "Traceback" not in err
    assert not out.exists()


def test_a_refused_run_writes_nothing(tmp_path, capsys):
    """Valid keys, but the planner refuses the start (inside a known circle): exit code 2, and
    the output folder stays empty."""
    data = _set(doc(OBSTACLE), "robots[0].start", [2.5, 2.3, 0.0])
    out = tmp_path / "out"
    out.mkdir()
    assert main(["run", str(write(tmp_path, data)), "--out", str(out)]) == 2
    assert "clearance" in capsys.readouterr().err
    assert list(out.iterdir()) == []


# -- the reader follows the dataclasses ------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Later:
    """Stands in for a dataclass that gains fields after this reader was written."""

    flag: bool = False
    margin: float = 0.05
    count: int = 3
    axis: typing.Literal["a", "b"] = "a"
    limits: tuple[float, float] | None = None
    ring: SensorRing = SensorRing()

    def __post_init__(self) -> None:
        if self.count > 10:
            raise SwitchpotError("_Later.count must be <= 10.")


def test_new_fields_of_any_supported_type_are_read_without_changes():
    value = {
        "flag": True,
        "margin": 1,
        "count": 4.0,
        "axis": "b",
        "limits": [1, 2],
        "ring": {"rays": 8},
    }
    got = scenario_fields.table("f.toml", "t", value, _Later, _Later())
    assert got == _Later(True, 1.0, 4, "b", (1.0, 2.0), SensorRing(rays=8))
    assert isinstance(got.margin, float) and isinstance(got.count, int)
    for key, bad, says in [
        ("flag", 1, "f.toml: `t.flag` must be true or false"),
        ("margin", False, "f.toml: `t.margin` must be a number"),
        ("count", 2.5, "f.toml: `t.count` must be a whole number"),
        ("axis", "c", "f.toml: `t.axis` must be one of 'a', 'b'"),
        ("limits", 3.0, "f.toml: `t.limits` must be a list of 2 numbers"),
        ("ring", {"range": -1.0}, "f.toml: [t.ring] SensorRing.range"),
        ("count", 11, "f.toml: [t] _Later.count must be <= 10."),
    ]:
        with pytest.raises(ScenarioError, match=r"^" + re.escape(says)):
            scenario_fields.table("f.toml", "t", {key: bad}, _Later, _Later())


def test_every_settings_field_has_a_type_the_reader_knows():
    """Each field of the dataclasses a file can set reads its own default back: a field of a
    type the reader does not know would fail here, not in a user's file."""
    for cls in (
        ExperimentSettings,
        Faults,
        SensorRing,
        CrossingSettings,
        hc.HeliPathSettings,
        hc.HeliControlParameters,
        iwp.PositionGains,
        iwp.LowerLevelGains,
        IWPPlanParameters,
        PlanJobSettings,
        KinematicSettings,
    ):
        hints = typing.get_type_hints(cls)
        for field in dataclasses.fields(cls):
            default = getattr(cls(), field.name)
            if default is None or dataclasses.is_dataclass(default):
                continue
            raw = list(default) if isinstance(default, tuple) else default
            back = scenario_fields.convert("f.toml", field.name, raw, hints[field.name])
            assert back == default, (cls.__name__, field.name)


def test_runner_settings_defaults_are_those_of_the_functions_they_feed():
    """CrossingSettings and HeliPathSettings repeat keyword defaults: keep them in step (the
    crossing's duration is iwp-maze's 300 s; the functions' own default is 200 s)."""
    simulate = inspect.signature(iwp.simulate_bubble_chain).parameters
    for k, v in CrossingSettings().simulation().items():
        if k not in ("alpha_m", "robot_radius", "duration"):
            assert simulate[k].default == v, k
    plan = inspect.signature(hc.plan_heli_path).parameters
    fly = inspect.signature(hc.fly_path).parameters
    s = hc.HeliPathSettings()
    assert all(plan[k].default == v for k, v in s.plan().items())
    assert all(fly[k].default == v for k, v in s.flight().items())


def test_the_reference_lists_every_key():
    """docs/SCENARIO_FILES.md documents the format key by key (generated from the kinds and the
    fields' declarations; tests/switchpot/test_scenario_reference.py keeps it up to date); a field
    added to one of these dataclasses is read at once, and this test asks for its line there."""
    from switchpot.models.helicopter import HelicopterParameters
    from switchpot.models.unicycle import UnicycleParameters
    from switchpot.models.wheeled_pendulum import WheeledPendulumParameters
    from switchpot.vehicles.unicycle import NavigationSettings, UnicycleControlParameters

    text = (ROOT.parent / "docs" / "SCENARIO_FILES.md").read_text()
    classes = (
        UnicycleParameters,
        UnicycleControlParameters,
        NavigationSettings,
        ExperimentSettings,
        SensorRing,
        Faults,
        InjectedObstacle,
        CrossingSettings,
        iwp.PositionGains,
        iwp.LowerLevelGains,
        WheeledPendulumParameters,
        hc.HeliPathSettings,
        hc.HeliControlParameters,
        IWPPlanParameters,
        PlanJobSettings,
        KinematicSettings,
    )
    missing = [
        f"{cls.__name__}.{f.name}"
        for cls in classes
        for f in dataclasses.fields(cls)
        if not re.search(rf"\b{f.name}\b", text)
    ]
    assert not missing
    # the helicopter's many similar names are listed in ranges (lm1..lm3)
    names = [f.name for f in dataclasses.fields(HelicopterParameters)]
    assert all(n in text or f"{n[:2]}1..{n[:2]}3" in text for n in names)


# -- fuzzed files of the three new kinds -----------------------------------------------------------
def _field_names(*classes) -> list[str]:
    return sorted({f.name for cls in classes for f in dataclasses.fields(cls)})


#: Names a mutation may add (valid keys reach deeper checks than random text).
NAMES = _field_names(
    ExperimentSettings,
    Faults,
    InjectedObstacle,
    SensorRing,
    CrossingSettings,
    hc.HeliPathSettings,
    hc.HeliControlParameters,
    iwp.PositionGains,
    iwp.LowerLevelGains,
) + [
    "circles",
    "segments",
    "bounds",
    "spheres",
    "triangles",
    "terrain",
    "start",
    "goal",
    "name",
    "kind",
    "robots",
    "sampled",
    "plant_parameters",
    "obstacle",
    "cells",
    "Iyy",
    "m",
]

edgy = st.one_of(
    st.sampled_from(
        [
            0,
            -1,
            1,
            0.0,
            -0.0,
            1e-300,
            1e300,
            0.5,
            2,
            10**400,
            math.nan,
            math.inf,
            True,
            "step",
            "",
            [],
            {},
        ]
    ),
    st.lists(st.sampled_from([0.0, 1.0, -1.0, 3.0, math.nan, 1e300, "a", True]), max_size=10),
    toml_junk,
)


def _paths(node, prefix=()):
    """Every (path, container) inside a document, the document itself first."""
    yield prefix, node
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        if isinstance(v, dict | list):
            yield from _paths(v, (*prefix, k))


def mutate(data: dict, draw) -> dict:
    """1-3 random deletions, replacements and additions anywhere in a nested document."""
    data = copy.deepcopy(data)

    def junk():
        # a copy: sampled_from hands out the same [] / {} object again, and one inserted into
        # itself would make a cycle
        return copy.deepcopy(draw(edgy))

    for _ in range(draw(st.integers(1, 3))):
        containers = [c for _, c in _paths(data)]
        tables = [c for c in containers if isinstance(c, dict)]
        # mostly tables: their keys reach the typed and range checks, list elements only the
        # shape checks
        pool = tables if draw(st.integers(0, 3)) else containers
        node = draw(st.sampled_from(pool))
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        kind = draw(st.sampled_from(["delete", "replace", "add"]))
        if isinstance(node, dict) and (kind == "add" or not keys):
            node[draw(st.sampled_from(NAMES) | st.text(min_size=1, max_size=4))] = junk()
        elif not keys:
            node.append(junk())
        elif kind == "delete":
            del node[draw(st.sampled_from(keys))]
        else:
            node[draw(st.sampled_from(keys))] = junk()
    return data


@pytest.mark.parametrize(
    "example", [NOISE, OBSTACLE, PENDULUM, HELICOPTER, NMPC, KINEMATIC], ids=lambda p: p.stem
)
@settings(FUZZ, max_examples=150)
@given(data=st.data())
def test_fuzzed_files_raise_only_scenario_errors_and_write_nothing(tmp_path_factory, example, data):
    folder = tmp_path_factory.mktemp("fuzz")
    path = write(folder, mutate(doc(example), data.draw))
    try:
        scenario = load_scenario_file(path)
    except ScenarioError as exc:
        assert str(exc).startswith(f"{path}: "), str(exc)
        out = folder / "out"
        assert main(["run", str(path), "--out", str(out)]) == 2
        assert not out.exists()
        return
    # loaded: what the runners need is there, finite and of the right shape
    if isinstance(scenario, ExperimentScenario):
        assert scenario.tasks and all(np.isfinite(t.start).all() for t in scenario.tasks)
        assert isinstance(scenario.settings.faults, Faults)
    elif isinstance(scenario, NmpcScenario):
        assert np.isfinite(scenario.plan.goal).all() and len(scenario.plan.goal) == 2
        assert isinstance(scenario.plan, IWPPlanParameters)
    else:
        assert np.isfinite(scenario.start).all() and np.isfinite(scenario.goal).all()
        three = isinstance(scenario, HelicopterScenario | KinematicScenario)
        assert scenario.start.shape == ((3,) if three else (2,))
