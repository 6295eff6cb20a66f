"""Bad inputs everywhere (issue 7, "Reliability"): NaN/inf states, parameters, settings and
obstacles, empty maps, zero or negative robot radii, degenerate segments, malformed scenario
files fuzzed with hypothesis. Each one is refused with an error of our own type
(:class:`switchpot.errors.SwitchpotError`) whose message names the problem, never with a bare
``TypeError`` / ``KeyError`` / ``IndexError`` / ``ZeroDivisionError`` / ``OverflowError`` or a
CasADi ``RuntimeError``; ``switchpot run BAD.toml --out DIR`` exits with 2 and writes nothing.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import subprocess
import sys
import tomllib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from switchpot import models
from switchpot.cli import main
from switchpot.errors import GeometryError, NoPathError, PlannerError, SwitchpotError
from switchpot.geometry import Scene
from switchpot.maps import default_maze
from switchpot.models.unicycle import UnicycleParameters
from switchpot.planner import plan_bubbles
from switchpot.scenario import Scenario, ScenarioError, load_scenario
from switchpot.vehicles.unicycle import (
    NavigationError,
    NavigationSettings,
    UnicycleControlParameters,
    UnicycleNavigator,
)
from switchpot.vehicles.unicycle.experiment import (
    Experiment,
    ExperimentSettings,
    Faults,
    InjectedObstacle,
    RobotTask,
    SensorRing,
    experiment_problem,
)
from tests.conftest import compiled_model
from tests.properties.conftest import record

EXAMPLE = Path(__file__).resolve().parents[2] / "scenarios" / "two_rooms.toml"
FUZZ = settings(
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

#: Values that are never a valid number for a float parameter.
NOT_A_NUMBER = [math.nan, math.inf, -math.inf, "1.0", None, [1.0], True]

_scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**30), 10**30),
    st.text(max_size=4),
    st.booleans(),
)


def _nested(leaves):
    return st.recursive(
        leaves,
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner),
        max_leaves=6,
    )


#: Anything at all.
junk = _nested(_scalars | st.none())
#: Anything a TOML document can hold (TOML has no null).
toml_junk = _nested(_scalars)


FUZZ_TALLY: Counter[str] = Counter()


def count(outcome: str) -> None:
    """Count one fuzzed input's outcome for the terminal summary."""
    FUZZ_TALLY[outcome] += 1
    record("fuzzed bad inputs", dict(sorted(FUZZ_TALLY.items())))


def ours(call, *args, **kwargs) -> SwitchpotError | None:
    """Run ``call``; return our error if it raised one, ``None`` if it succeeded. Any other
    exception propagates and fails the test."""
    try:
        call(*args, **kwargs)
    except SwitchpotError as exc:
        assert str(exc), "an error of ours must say what is wrong"
        return exc
    return None


@pytest.fixture(scope="module")
def navigator() -> UnicycleNavigator:
    """The maze navigator with a 0.3 s horizon: valid inputs finish at once."""
    nav = UnicycleNavigator(
        compiled_model("unicycle"), default_maze().scene, settings=NavigationSettings(t_max=0.3)
    )
    nav.prepare()
    return nav


# -- states: start and goal ------------------------------------------------------------------------
GOOD_START, GOOD_GOAL = [0.8, 0.8, 0.0], [5.2, 3.2, 1.5]
BAD_POINTS = [
    [math.nan, 0.8, 0.0],
    [0.8, math.inf, 0.0],
    [0.8, 0.8, -math.inf],
    [0.8, 0.8, 0.0, math.nan, 0.0],
    [0.8, 0.8],
    [0.8, 0.8, 0.0, 0.0, 0.0, 0.0],
    [],
    [[0.8, 0.8, 0.0]],
    "abc",
    None,
    ["x", 0.8, 0.0],
]


@pytest.mark.parametrize("point", BAD_POINTS, ids=repr)
@pytest.mark.parametrize("which", ["start", "goal"])
def test_navigator_refuses_bad_start_and_goal(navigator, which, point):
    args = {"start": GOOD_START, "goal": GOOD_GOAL, which: point}
    with pytest.raises(NavigationError, match="start must be .* and goal"):
        navigator.run(args["start"], args["goal"])


@settings(FUZZ, max_examples=300)
@given(start=junk, goal=junk)
def test_navigator_never_crashes_on_junk_states(navigator, start, goal):
    count("navigator states: " + ("refused" if ours(navigator.run, start, goal) else "ran"))


@pytest.mark.parametrize(
    "start, goal",
    [
        ((math.nan, 0.8, 0.0), (5.2, 3.2, 0.0)),
        ((0.8, 0.8, math.inf), (5.2, 3.2, 0.0)),
        ((0.8, 0.8, 0.0), (5.2, 3.2, math.nan)),
        ((0.8, 0.8), (5.2, 3.2, 0.0)),
        ((0.8, 0.8, 0.0), (5.2, 3.2)),
        ("start", (5.2, 3.2, 0.0)),
    ],
)
def test_robot_task_refuses_bad_states(start, goal):
    with pytest.raises(SwitchpotError, match="RobotTask 'r'.*three finite numbers"):
        RobotTask("r", start, goal)


def test_experiment_refuses_bad_task_lists():
    known, unknown, task = experiment_problem()
    experiment = Experiment(compiled_model("unicycle"), known, unknown)
    with pytest.raises(NavigationError, match="at least one"):
        experiment.run([])
    with pytest.raises(NavigationError, match="plans for 1 tasks"):
        experiment.run([task], plans=[])
    with pytest.raises(NavigationError, match="RobotTask"):
        experiment.run([("robot", task.start, task.goal)])


def test_an_infeasible_start_names_the_problem(navigator):
    with pytest.raises(NavigationError, match=r"the start \(2, 1\) lies inside an obstacle"):
        navigator.run([2.0, 1.0, 0.0], GOOD_GOAL)  # on wall A
    with pytest.raises(NavigationError, match="infeasible"):
        navigator.run([0.8, 0.8, 0.0, 0.5, 0.0], GOOD_GOAL)  # too fast for any bubble


def test_a_diverging_simulation_is_our_error_not_a_nan_certificate():
    """A robot of 1 mg is stiff for the 0.01 s RK4 step: the state blows up. That used to come
    back as a certificate full of NaN; it is an error saying what to change."""
    light = models.get("unicycle", m=1e-6)
    from switchpot import codegen
    nav = UnicycleNavigator(
        codegen.compile(light), default_maze().scene, settings=NavigationSettings(t_max=5.0)
    )
    with pytest.raises(SwitchpotError, match="diverged .* lower dt"):
        nav.run(GOOD_START, GOOD_GOAL)


# -- parameters and settings ---------------------------------------------------------------------
def _float_fields(cls) -> list[str]:
    defaults = cls()
    return [f.name for f in dataclasses.fields(cls) if type(getattr(defaults, f.name)) is float]


@pytest.mark.parametrize(
    "cls",
    [UnicycleParameters, UnicycleControlParameters, NavigationSettings, ExperimentSettings],
    ids=lambda c: c.__name__,
)
def test_every_float_parameter_refuses_nan_inf_and_non_numbers(cls):
    """NaN, +-inf, text, None, lists and booleans are refused by every float field (the few
    fields where infinity means something, e.g. an unlimited memory, accept +inf only)."""
    allows_inf = {"memory", "join_distance"}  # inf: remember every hit / join every pair
    for name in _float_fields(cls):
        for value in NOT_A_NUMBER:
            if value == math.inf and name in allows_inf:
                continue
            err = ours(cls, **{name: value})
            assert err is not None, (cls.__name__, name, value)
            assert name in str(err), (name, str(err))


@pytest.mark.parametrize(
    "cls, fields",
    [
        (NavigationSettings, ["directions", "radial_steps"]),
        (ExperimentSettings, ["plant_steps", "directions"]),
        (SensorRing, ["rays"]),
    ],
    ids=lambda v: getattr(v, "__name__", ""),
)
def test_integer_settings_refuse_fractions_nan_inf_and_negatives(cls, fields):
    for name in fields:
        for value in (2.5, math.nan, math.inf, -3, 0, "8", None, 10**9):
            err = ours(cls, **{name: value})
            assert err is not None and name in str(err), (name, value, err)


@settings(FUZZ, max_examples=300)
@given(data=st.data())
def test_settings_and_parameters_fuzzed_raise_only_our_errors(data):
    cls = data.draw(
        st.sampled_from(
            [
                UnicycleParameters,
                UnicycleControlParameters,
                NavigationSettings,
                ExperimentSettings,
                SensorRing,
                Faults,
            ]
        )
    )
    names = [f.name for f in dataclasses.fields(cls)]
    chosen = data.draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    err = ours(cls, **{name: data.draw(junk) for name in chosen})
    count("settings/parameters: " + ("refused" if err else "accepted"))


@pytest.mark.parametrize("value", [math.nan, math.inf, "x", None])
def test_compiled_parameter_vector_refuses_non_finite_values(value):
    err = ours(compiled_model("unicycle").parameter_vector, m=value)
    assert err is not None and "m" in str(err)


@pytest.mark.parametrize("Ri", [0.0, -0.2, math.nan, math.inf])
def test_zero_or_negative_robot_radius_is_refused_everywhere(Ri):
    maze = default_maze()
    for call, kwargs in (
        (plan_bubbles, {"scene": maze.scene, "start": maze.start, "goal": maze.goal}),
        (UnicycleControlParameters, {}),
        (models.get, {"name": "unicycle"}),
    ):
        key = "robot_radius" if call is plan_bubbles else "Ri"
        err = ours(call, **kwargs, **{key: Ri})
        assert err is not None and key in str(err), (call, Ri)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"robot_radius": "0.2"},
        {"samples": math.nan},
        {"samples": 2.5},
        {"max_bubbles": math.inf},
        {"max_bubbles": -1},
        {"seed": -1},
        {"seed": "x"},
        {"delta_offset": math.nan},
        {"radius_cap": "big"},
    ],
    ids=repr,
)
def test_planner_arguments(kwargs):
    maze = default_maze()
    args = {"robot_radius": 0.2, **kwargs}
    err = ours(plan_bubbles, maze.scene, maze.start, maze.goal, **args)
    assert err is not None and next(iter(kwargs)) in str(err)


# -- maps ----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs",
    [
        {"ball_centres": [[math.nan, 1.0]], "ball_radii": [0.2]},
        {"ball_centres": [[1.0, math.inf]], "ball_radii": [0.2]},
        {"ball_centres": [[1.0, 1.0]], "ball_radii": [math.nan]},
        {"ball_centres": [[1.0, 1.0]], "ball_radii": [0.0]},
        {"ball_centres": [[1.0, 1.0]], "ball_radii": [-0.1]},
        {"ball_centres": [[1.0, 1.0], [2.0]], "ball_radii": [0.2, 0.2]},
        {"ball_centres": [["a", 1.0]], "ball_radii": [0.2]},
        {"ball_centres": [[1.0, 1.0]], "ball_radii": ["r"]},
        {"ball_centres": [[1.0, 1.0]], "ball_radii": [0.2, 0.3]},
        {"segments": [[[0.0, 0.0], [1.0, math.nan]]]},
        {"segments": [[0.0, 0.0, 1.0, 1.0]]},
        {"bounds": ([0.0, 0.0],)},
        {"bounds": ([0.0, 0.0], [1.0, math.inf])},
        {"bounds": ([1.0, 0.0], [0.0, 1.0])},
        {"bounds": 5.0},
        {"kdtree_threshold": math.nan},
    ],
    ids=repr,
)
def test_scene_refuses_malformed_obstacles(kwargs):
    with pytest.raises(GeometryError):
        Scene(2, **kwargs)


@settings(FUZZ, max_examples=300)
@given(centres=junk, radii=junk, segments=junk, bounds=junk)
def test_scene_fuzzed_raises_only_geometry_errors(centres, radii, segments, bounds):
    err = ours(Scene, 2, ball_centres=centres, ball_radii=radii, segments=segments, bounds=bounds)
    assert err is None or isinstance(err, GeometryError)
    count("scenes: " + ("refused" if err else "accepted"))


def test_empty_maps():
    """No obstacles and no walls: bubbles would be infinite, a clear error says so; walls only
    is a valid map."""
    nav = UnicycleNavigator(compiled_model("unicycle"), Scene(2))
    with pytest.raises(PlannerError, match="infinite .* radius_cap"):
        nav.run([0.0, 0.0, 0.0], [3.0, 0.0, 0.0])
    room = Scene(2, bounds=([0.0, 0.0], [3.0, 2.0]))
    chain = plan_bubbles(room, [0.6, 0.6], [2.4, 1.4], 0.2)
    assert len(chain) >= 2
    # a corridor 0.44 m high: the robot (0.2 m) fits at both ends, but no bubble of clearance
    # > 1.1 x 0.2 m fits anywhere in between
    corridor = Scene(2, bounds=([0.0, 0.0], [3.0, 0.44]))
    with pytest.raises(NoPathError, match="no path"):
        plan_bubbles(corridor, [0.24, 0.22], [2.76, 0.22], 0.2)


def test_degenerate_segments_are_points_for_the_planner_and_typos_in_a_file(tmp_path):
    """A zero-length wall is a point obstacle for the geometry (its clearance is the distance
    to the point, and plans go around it); in a scenario file it is refused as a typo."""
    post = Scene(2, segments=[[[2.0, 1.0], [2.0, 1.0]]], bounds=([0.0, 0.0], [4.0, 2.0]))
    points = np.array([[2.0, 1.5], [3.0, 1.0], [2.3, 1.4], [0.1, 1.0]])
    walls = np.minimum(np.minimum(points[:, 0], 4.0 - points[:, 0]), 2.0 - np.abs(points[:, 1]))
    walls = np.minimum(walls, points[:, 1])
    expected = np.minimum(np.hypot(*(points - [2.0, 1.0]).T), walls)
    np.testing.assert_allclose(post.clearance(points), expected, rtol=1e-12)
    chain = plan_bubbles(post, [0.6, 1.0], [3.4, 1.0], 0.2)
    assert (post.clearance(chain.centres()) >= chain.radii()).all()
    text = EXAMPLE.read_text().replace("[[2.0, 0.0, 2.0, 1.1]]", "[[2.0, 1.1, 2.0, 1.1]]")
    path = tmp_path / "post.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"map.segments\[0\]` has zero length"):
        load_scenario(path)


# -- scenario files ------------------------------------------------------------------------------
def toml_string(text: str) -> str:
    """A TOML basic string: JSON's escapes are TOML's, except that non-BMP characters must stay
    literal (JSON would write them as surrogate pairs), and DEL, which JSON leaves literal, is a
    control character TOML refuses."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_value(v) -> str:
    """A TOML literal for ``v`` (bool, int, float incl. nan/inf, str, list, dict)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_string(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_dumps(data: dict) -> str:
    """A TOML document for ``data`` (top-level tables become ``[sections]``)."""
    lines = [
        f"{toml_string(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)
    ]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{toml_string(k)}]")
            lines += [f"{toml_string(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


BASE = tomllib.loads(EXAMPLE.read_text())
#: Keys a scenario may have (the loader's own tables), to mutate valid keys too.
KNOWN_KEYS = {
    "vehicle": [f.name for f in dataclasses.fields(UnicycleParameters)],
    "control": [f.name for f in dataclasses.fields(UnicycleControlParameters)],
    "simulation": [f.name for f in dataclasses.fields(NavigationSettings)],
    "map": ["circles", "segments", "bounds"],
}
#: Values near the edges of the valid ranges, likelier to reach the deeper checks than junk.
edgy = st.one_of(
    st.sampled_from([0, -1, 1, 0.0, -0.0, 1e-300, 1e300, 0.5, 2, 10**400, math.nan, math.inf]),
    st.lists(st.sampled_from([0.0, 1.0, -1.0, math.nan, 1e300, "a"]), max_size=5),
    toml_junk,
)


def mutate(doc: dict, data) -> tuple[dict, list[str]]:
    """1-3 random mutations of a scenario document; returns it and the names it touched."""
    doc = copy.deepcopy(doc)
    touched = []
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["delete", "replace", "add", "element", "table"]))
        tables = [k for k, v in doc.items() if isinstance(v, dict)]
        if kind == "delete" and doc:
            key = data.draw(st.sampled_from(sorted(doc)))
            del doc[key]
            touched.append(key)
        elif kind == "replace" and doc:
            key = data.draw(st.sampled_from(sorted(doc)))
            doc[key] = data.draw(edgy)
            touched.append(key)
        elif kind == "add":
            table = data.draw(st.sampled_from(sorted(KNOWN_KEYS)))
            name = data.draw(st.sampled_from(KNOWN_KEYS[table]) | st.text(min_size=1, max_size=4))
            target = doc.setdefault(table, {})
            if isinstance(target, dict):
                target[name] = data.draw(edgy)
                touched.append(name)
        elif kind == "element" and tables:
            table = data.draw(st.sampled_from(tables))
            if doc[table]:
                key = data.draw(st.sampled_from(sorted(doc[table])))
                value = doc[table][key]
                if isinstance(value, list) and value:
                    i = data.draw(st.integers(0, len(value) - 1))
                    value[i] = data.draw(edgy)
                else:
                    doc[table][key] = data.draw(edgy)
                touched.append(key)
        elif kind == "table" and tables:
            table = data.draw(st.sampled_from(tables))
            doc[table] = data.draw(edgy)
            touched.append(table)
    return doc, touched


@settings(FUZZ, max_examples=400)
@given(data=st.data())
def test_fuzzed_scenario_files_load_or_name_the_file_and_key(tmp_path_factory, data):
    doc, touched = mutate(BASE, data)
    path = tmp_path_factory.mktemp("fuzz") / "scenario.toml"
    path.write_text(toml_dumps(doc))
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        message = str(exc)
        assert message.startswith(f"{path}: "), message
        assert any(name.split("[")[0] in message for name in touched), (touched, message)
        count("scenario files: refused")
        return
    count("scenario files: loaded")
    # valid: everything the navigator needs is finite and of the right shape
    assert isinstance(scenario, Scenario)
    assert np.isfinite(scenario.start).all() and scenario.start.shape == (3,)
    assert np.isfinite(scenario.goal).all() and scenario.goal.shape == (3,)
    # usable as cache keys (the sweep keys its navigators on them)
    assert isinstance(hash((scenario.vehicle, scenario.control, scenario.settings)), int)


@settings(FUZZ, max_examples=150)
@given(data=st.data())
def test_byte_level_garbage_is_a_scenario_error(tmp_path_factory, data):
    text = EXAMPLE.read_bytes()
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        cut = data.draw(st.integers(0, 8))
        text = text[:i] + data.draw(st.binary(max_size=4)) + text[i + cut :]
    path = tmp_path_factory.mktemp("bytes") / "scenario.toml"
    path.write_bytes(text)
    err = ours(load_scenario, path)
    assert err is None or (isinstance(err, ScenarioError) and str(err).startswith(str(path)))
    count("garbled files: " + ("refused" if err else "loaded"))


BAD_FILES = {
    "inf directions": BASE | {"simulation": {"directions": math.inf}},
    "nan directions": BASE | {"simulation": {"directions": math.nan}},
    "fractional directions": BASE | {"simulation": {"directions": 2.5}},
    "huge period": BASE | {"simulation": {"decision_period": 1e300}},
    "infinite bubble": BASE | {"control": {"sigma_o": math.inf}},
    "zero robot": BASE | {"vehicle": {"Ri": 0.0}},
    "negative robot": BASE | {"control": {"Ri": -0.2}},
    "nan goal": BASE | {"goal": [3.4, math.nan, 0.0]},
    "empty map": {k: v for k, v in BASE.items() if k != "map"} | {"map": {}},
    "huge integer": BASE | {"simulation": {"t_max": 10**400}},
}


@pytest.mark.parametrize("name", list(BAD_FILES))
def test_cli_exits_2_and_writes_nothing_for_a_bad_file(tmp_path, capsys, name):
    path = tmp_path / "bad.toml"
    path.write_text(toml_dumps(BAD_FILES[name]))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and str(path) in err
    assert not out.exists()


@pytest.mark.parametrize(
    "change, message",
    [
        ({"start": [2.0, 0.5, 0.0]}, "clearance"),  # on the wall below the door
        ({"goal": [1.0, 1.7, 0.0]}, "clearance"),  # inside the round obstacle
        ({"vehicle": {"m": 1e-6}}, "diverged"),  # stiff: RK4 blows up
    ],
    ids=["start on a wall", "goal in an obstacle", "diverging"],
)
def test_cli_exits_2_and_writes_nothing_when_the_run_fails(tmp_path, capsys, change, message):
    doc = BASE | change
    doc["simulation"] = {"t_max": 20.0}
    path = tmp_path / "fails.toml"
    path.write_text(toml_dumps(doc))
    out = tmp_path / "out"
    out.mkdir()  # an existing output folder stays empty
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    assert message in capsys.readouterr().err
    assert list(out.iterdir()) == []


def test_a_failure_while_writing_outputs_leaves_nothing_behind(tmp_path, monkeypatch):
    """Outputs are rendered before anything is written: a plotting failure after the map was
    drawn used to leave map.png without limits.png and summary.json."""
    from switchpot.kinds.navigation import run_unicycle_scenario
    from switchpot.scenario import default_scenario
    from switchpot.vehicles.unicycle import plots

    scenario = dataclasses.replace(default_scenario(), settings=NavigationSettings(t_max=1.5))

    def broken(*args, **kwargs):
        raise SwitchpotError("the limits figure cannot be drawn")

    monkeypatch.setattr(plots, "plot_limits", broken)
    out = tmp_path / "out"
    with pytest.raises(SwitchpotError, match="limits figure"):
        run_unicycle_scenario(scenario, out)
    assert not out.exists() or list(out.iterdir()) == []
    monkeypatch.undo()
    info = run_unicycle_scenario(scenario, out)
    names = sorted(p.name for p in out.iterdir())
    # no staging leftovers
    assert names == ["limits.png", "map.png", "summary.json", "trajectory.csv", "trajectory.npz"]
    assert [Path(f).name for f in info["files"]] == [
        "map.png", "limits.png", "trajectory.npz", "trajectory.csv", "summary.json"
    ]
    assert json.loads((out / "summary.json").read_text())["scenario"] == "maze"
    mode = (out / "summary.json").stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask


def test_console_script_exit_code_and_message(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(toml_dumps(BASE | {"control": {"sigma_o": math.inf}}))
    out = tmp_path / "out"
    script = Path(sys.executable).with_name("switchpot")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "switchpot.cli"]
    done = subprocess.run(
        [*command, "run", str(path), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert "sigma_o" in done.stderr and "Traceback" not in done.stderr
    assert not out.exists()


def test_faulty_experiment_settings_are_our_errors():
    for bad in (
        {"faults": "noisy"},
        {"sensor": 16},
        {"faults": Faults(obstacle=InjectedObstacle(1.0)), "speed_time_constant": math.nan},
    ):
        assert ours(ExperimentSettings, **bad) is not None


def test_numpy_values_read_as_plain_numbers_in_messages():
    from switchpot.errors import InvalidParameterError, shown
    from switchpot.vehicles.unicycle import NavigationSettings

    with pytest.raises(InvalidParameterError) as error:
        NavigationSettings(kp_fraction=np.float64(-0.25))
    assert "kp_fraction = -0.25 must be in (0, 1)" in str(error.value)
    assert "np." not in str(error.value)
    assert shown(np.array([1.0, 2.0])) == "[1.0, 2.0]" and shown("A") == "'A'"
