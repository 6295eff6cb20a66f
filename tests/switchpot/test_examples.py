"""The example scenario files shipped as package data: found by name, run by name, copied for
editing without ever overwriting a user's edits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import switchpot
from switchpot import examples
from switchpot.cli import main
from switchpot.kinds import builtins
from switchpot.scenario import (
    BUILTIN,
    Scenario,
    ScenarioError,
    load_scenario_file,
    resolve_any_scenario,
)
from switchpot.sweep import parse_spec

REPOSITORY_EXAMPLES = Path(__file__).resolve().parents[2] / "scenarios"


def test_the_installed_examples_are_the_repositorys():
    assert examples.names() == tuple(sorted(p.stem for p in REPOSITORY_EXAMPLES.glob("*.toml")))
    for name in examples.names():
        shipped = examples.path(name).read_bytes()
        assert shipped == (REPOSITORY_EXAMPLES / f"{name}.toml").read_bytes()


def test_every_example_loads_as_the_kind_it_is_listed_with():
    kinds = set()
    for example in examples.catalogue():
        scenario = load_scenario_file(example.path)
        assert scenario.kind == example.kind
        assert example.description, f"{example.name} has no comment saying what it shows"
        kinds.add(example.kind)
    # one example per kind of scenario file
    assert kinds == {"navigation", "kinematic", "experiment", "wheeled_pendulum", "helicopter",
                     "nmpc"}  # fmt: skip


def test_example_names_never_hide_a_built_in():
    assert not set(examples.names()) & (set(BUILTIN) | set(builtins()))


def test_an_example_runs_by_name_and_a_path_still_works(tmp_path, monkeypatch):
    by_name = resolve_any_scenario("two_rooms")
    assert isinstance(by_name, Scenario) and by_name.name == "two_rooms"
    by_path = resolve_any_scenario(str(REPOSITORY_EXAMPLES / "two_rooms.toml"))
    assert np.array_equal(by_path.start, by_name.start)
    assert np.array_equal(by_path.goal, by_name.goal)
    # a folder of the user's that happens to carry an example's name is not a scenario file
    (tmp_path / "two_rooms").mkdir()
    monkeypatch.chdir(tmp_path)
    assert resolve_any_scenario("two_rooms").source == str(examples.path("two_rooms"))


def test_a_misspelt_example_is_named_with_the_closest_one():
    with pytest.raises(ScenarioError, match="did you mean 'two_rooms'") as error:
        resolve_any_scenario("two_room")
    assert "switchpot examples" in str(error.value)
    with pytest.raises(examples.ExampleError, match="did you mean 'nmpc_plan'"):
        examples.path("nmpc_plans")


def test_the_sweep_takes_an_example_navigation_file_by_name():
    (job,) = parse_spec(["two_rooms"])
    assert job.name == "two_rooms"


def test_copy_never_overwrites_edits_without_force(tmp_path):
    target = tmp_path / "mine"
    written = examples.copy_to(target)
    assert sorted(p.name for p in written) == sorted(f"{n}.toml" for n in examples.names())
    assert examples.copy_to(target) == []  # identical files are left alone
    edited = target / "two_rooms.toml"
    edited.write_text("# my edits\n")
    (target / "nmpc_plan.toml").unlink()
    with pytest.raises(examples.ExampleError, match="--force") as error:
        examples.copy_to(target)
    assert "two_rooms.toml" in str(error.value)
    assert edited.read_text() == "# my edits\n"
    assert not (target / "nmpc_plan.toml").exists()  # nothing copied when one conflicts
    assert sorted(p.name for p in examples.copy_to(target, overwrite=True)) == [
        "nmpc_plan.toml",
        "two_rooms.toml",
    ]
    assert edited.read_bytes() == examples.path("two_rooms").read_bytes()


def test_copy_into_a_file_is_refused(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(examples.ExampleError, match="not a folder"):
        examples.copy_to(tmp_path / "file")


def test_cli_examples_lists_and_copies(tmp_path, capsys):
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    for example in examples.catalogue():
        assert f"{example.name} " in out and example.kind in out
    assert main(["examples", "--copy", str(tmp_path / "mine")]) == 0
    assert f"copied {len(examples.names())} of {len(examples.names())}" in capsys.readouterr().out
    (tmp_path / "mine" / "two_rooms.toml").write_text("# edited\n")
    assert main(["examples", "--copy", str(tmp_path / "mine")]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["examples", "--copy", str(tmp_path / "mine"), "--force"]) == 0


def test_cli_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"switchpot {switchpot.__version__}"
