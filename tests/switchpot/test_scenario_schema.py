"""The JSON Schemas of the scenario files (switchpot.scenario_schema, `switchpot schema KIND`)
and every problem of a file reported at once.

The schema is written from the same declarations the reader checks, so the tests hold it to the
reader: it accepts every shipped file, it is never stricter than the reader, and each declared
bound sits exactly where the field's constraint puts it (probed on both sides of the edge)."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib

import jsonschema
import pytest

from switchpot import examples, kinds
from switchpot.cli import main
from switchpot.errors import ScenarioError
from switchpot.fields import constraint_of
from switchpot.scenario import load_scenario_file
from switchpot.scenario_schema import problems, schema


def _example_data() -> dict[str, dict]:
    """One shipped example file's TOML table per kind."""
    found: dict[str, dict] = {}
    for example in examples.catalogue():
        if example.kind not in found:
            found[example.kind] = tomllib.loads(examples.path(example.name).read_text())
    return found


EXAMPLES = _example_data()


@pytest.mark.parametrize("kind", list(kinds.KINDS))
def test_each_schema_is_a_valid_draft_2020_12_schema(kind):
    jsonschema.Draft202012Validator.check_schema(schema(kind))
    assert schema(kind)["properties"]["kind"]["const"] == kind


def test_every_shipped_file_and_every_reference_example_passes_its_schema():
    for example in examples.catalogue():
        data = tomllib.loads(examples.path(example.name).read_text())
        assert problems(example.kind, data, example.name) == [], example.name
    for kind in kinds.KINDS.values():
        data = {"kind": kind.name, **tomllib.loads(kind.example)}
        assert problems(kind.name, data, "example") == [], kind.name


def _bounded_fields():
    """(kind, table, field name, constraint) of every bounded number a file's table sets."""
    for kind in kinds.KINDS.values():
        if kind.name not in EXAMPLES:
            continue
        for table in kind.tables:
            cls = table.dataclass()
            key = table.key.split(" ")[0]
            if cls is None or not key.startswith("[") or key.startswith("[[") or "." in key:
                continue
            for f in dataclasses.fields(cls):
                c = constraint_of(f)
                if f.name in table.exclude or c is None or not c.checked:
                    continue
                if c.kind is not None or c.flag or c.choices is not None or c.integer:
                    continue
                for bound, inclusive in ((c.gt, False), (c.ge, True), (c.lt, False), (c.le, True)):
                    if bound is not None and math.isfinite(bound):
                        yield kind.name, key.strip("[]"), f.name, bound, inclusive, (
                            bound in (c.gt, c.ge)
                        )


BOUNDED = list(_bounded_fields())


def test_the_bounded_fields_cover_every_kind_with_dataclass_tables():
    assert len(BOUNDED) > 40
    assert {kind for kind, *_ in BOUNDED} >= {"navigation", "wheeled_pendulum", "helicopter"}


@pytest.mark.parametrize(
    ("kind", "table", "name", "bound", "inclusive", "lower"),
    BOUNDED,
    ids=[f"{k}-{t}.{n}-{'lo' if lo else 'hi'}" for k, t, n, _, _, lo in BOUNDED],
)
def test_each_bound_of_the_schema_sits_exactly_at_the_fields_constraint(
    kind, table, name, bound, inclusive, lower
):
    """Just inside the bound: no problem for that key; just past it (at the bound itself for a
    strict one): a problem naming it. A schema problem always means the reader refuses too."""
    step = 1e-9 * max(1.0, abs(bound))
    inside = bound + step if lower else bound - step
    past = bound if not inclusive else (bound - step if lower else bound + step)
    key = f"{table}.{name}"
    for value, refused in ((inside, False), (past, True)):
        data = copy.deepcopy(EXAMPLES[kind])
        data.setdefault(table, {})[name] = value
        keys = [k for k, _ in problems(kind, data, "probe.toml")]
        assert (key in keys) == refused, (key, value, keys)
        if refused:
            with pytest.raises(ScenarioError, match=name):
                kinds.KINDS[kind].read("probe.toml", data, "probe")


def test_a_file_with_five_mistakes_names_all_five_at_once(tmp_path):
    path = tmp_path / "mistakes.toml"
    path.write_text(
        "start = [0.6, 0.6]\n"
        "goal = [3.4, 0.6, 0.0]\n"
        'colour = "red"\n'
        "[map]\n"
        "bounds = [[0.0, 0.0], [4.0, 2.4]]\n"
        "walls = []\n"
        "[control]\n"
        "tau_max = -0.7\n"
        "[simulation]\n"
        't_max = "long"\n'
    )
    with pytest.raises(ScenarioError) as caught:
        load_scenario_file(path)
    text = str(caught.value)
    for key in ("colour", "map.walls", "control.tau_max", "simulation.t_max", "start"):
        assert f"`{key}`" in text, (key, text)
    assert "4 more problems" in text
    # every line names the file
    assert all(
        line.startswith(str(path)) or line.startswith("  - ") for line in text.splitlines()
    )


def test_a_file_with_one_mistake_gets_the_readers_message_alone(tmp_path):
    path = tmp_path / "one.toml"
    text = examples.path("two_rooms").read_text().replace("tau_max = 0.7", "tau_max = -0.7")
    path.write_text(text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario_file(path)
    assert "more problem" not in str(caught.value)
    assert "control.tau_max" in str(caught.value)


def test_a_rule_across_fields_of_another_table_is_named_at_once(tmp_path):
    # [control] breaks a field's bound (the reader stops there); [simulation] breaks a rule
    # across its fields, which no schema states: both are in the one message
    path = tmp_path / "two.toml"
    text = examples.path("two_rooms").read_text().replace("tau_max = 0.7", "tau_max = -0.7")
    rule = "[simulation]\ndt = 0.01\ndecision_period = 0.155"
    path.write_text(text.replace("[simulation]", rule))
    with pytest.raises(ScenarioError) as caught:
        load_scenario_file(path)
    text = str(caught.value)
    assert "control.tau_max" in text and "1 more problem in this file" in text
    assert "[simulation] decision_period 0.155 s must be a whole number of steps" in text
    # mended, the simulation's rule is the reader's own first message
    path.write_text(path.read_text().replace("tau_max = -0.7", "tau_max = 0.7"))
    with pytest.raises(ScenarioError, match="decision_period 0.155 s") as caught:
        load_scenario_file(path)
    assert "more problem" not in str(caught.value)


def test_schema_command_prints_and_writes_the_schema(tmp_path, capsys):
    # building a schema leaves the kinds' tables as they were: a second build is the first
    # (a shallow copy once let [map.terrain] rewrite [map]'s own schema)
    first = schema("helicopter")
    assert schema("helicopter") == first
    assert first["properties"]["map"]["properties"]["terrain"]["title"] == "Terrain"
    assert main(["schema", "helicopter"]) == 0
    assert json.loads(capsys.readouterr().out) == schema("helicopter")
    target = tmp_path / "heli.schema.json"
    assert main(["schema", "helicopter", "--out", str(target)]) == 0
    assert json.loads(target.read_text()) == schema("helicopter")
    assert "wrote the JSON Schema" in capsys.readouterr().out
    assert main(["--json", "schema", "nmpc"]) == 0
    assert json.loads(capsys.readouterr().out) == schema("nmpc")  # once, as the summary
    with pytest.raises(SystemExit) as refused:  # argparse: not a kind
        main(["schema", "boat"])
    assert refused.value.code == 2


def test_json_puts_one_document_on_standard_output_and_errors_too(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("start = [0, 0, 0]\n")
    assert main(["run", str(bad), "--json"]) == 2
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert document["exit_code"] == 2 and "`goal` is missing" in document["error"]
    assert "error" in captured.err
    assert main(["--json", "examples"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out) == {"command": "examples", "exit_code": 0, "error": None}
    assert "two_rooms" in out.err  # the listing goes to standard error


def test_quiet_prints_nothing_but_errors_and_verbose_shows_the_library_log(tmp_path, capsys):
    assert main(["-q", "examples"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert main(["examples", "--quiet", "--copy", str(tmp_path / "ex")]) == 0
    assert capsys.readouterr().out == ""
    assert main(["-q", "run", str(tmp_path / "missing.toml")]) == 2
    assert "cannot read" in capsys.readouterr().err
    cache = tmp_path / "cache"
    assert main(["--cache-dir", str(cache), "regen", "unicycle"]) == 0
    assert "model unicycle: derived and compiled" in capsys.readouterr().err  # INFO: shown
    assert main(["--cache-dir", str(cache), "regen", "--if-changed", "unicycle"]) == 0
    assert "loaded from the cache" not in capsys.readouterr().err  # DEBUG: only with -v
    assert main(["-v", "--cache-dir", str(cache), "regen", "--if-changed", "unicycle"]) == 0
    assert "model unicycle: loaded from the cache" in capsys.readouterr().err
    assert main(["-q", "--cache-dir", str(cache), "regen", "unicycle"]) == 0
    assert capsys.readouterr().err == ""
