"""summary.json's keys carry their units (issue 15, item 5): the renaming, the dataclass dumps,
the check that finds an unlabelled number, and the strict writer the test suite runs with."""

from __future__ import annotations

import dataclasses
import importlib
import json

import pytest

from switchpot import summary
from switchpot.fields import constraint_of, field
from switchpot.summary import (
    UnlabelledQuantityError,
    fields_of,
    key_for,
    labelled,
    overrides_of,
    suffixed,
    unlabelled,
    write_summary,
)


def test_known_keys_take_their_unit_and_suffixed_or_dimensionless_keys_stay():
    out = suffixed(
        {
            "certificate": {
                "min_clearance": 0.12,
                "final_heading_error": 0.01,
                "time": 237.0,
                "switches": 195,
                "max_torque_ratio": 0.15,
                "holds": True,
                "checks": [{"name": "clearance", "value": 0.12, "limit": 0.0, "unit": "m"}],
            },
            "wall_time_s": 0.4,
            "mode_start_times_s": {"run": 0.0, "goal": 161.5},
            "scenario": "maze",
        }
    )
    c = out["certificate"]
    assert c["min_clearance_m"] == 0.12 and "min_clearance" not in c
    assert c["final_heading_error_rad"] == 0.01
    assert c["time_s"] == 237.0
    assert c["switches"] == 195 and c["max_torque_ratio"] == 0.15 and c["holds"] is True
    assert c["checks"][0] == {"name": "clearance", "value": 0.12, "limit": 0.0, "unit": "m"}
    assert out["wall_time_s"] == 0.4 and out["mode_start_times_s"] == {"run": 0.0, "goal": 161.5}
    assert unlabelled(out) == []


def test_a_parent_qualified_entry_wins_and_a_mixed_vector_gets_its_units_beside_it():
    out = suffixed({"plan": {"start": [0.0, 0.0, 0.1], "end_pose": [1.0, 0.5, 0.0]},
                    "violations": {"clearance": 0.01, "torque": 0.2}})
    assert out["plan"]["start"] == [0.0, 0.0, 0.1]
    assert out["plan"]["start_units"] == ["m", "m", "rad"]
    assert out["plan"]["end_pose_units"] == ["m", "m", "rad"]
    # a penetration is a length; the other violations are relative excesses
    assert out["violations"] == {"clearance_m": 0.01, "torque": 0.2}
    assert unlabelled(out) == []
    # units written by the kind itself are kept, the key is not renamed
    kept = suffixed({"goal": [1.0, 0.5, 0.0], "goal_units": ["m", "m", "rad"]})
    assert kept == {"goal": [1.0, 0.5, 0.0], "goal_units": ["m", "m", "rad"]}


def test_unlabelled_names_every_number_whose_unit_cannot_be_told():
    found = unlabelled(
        {
            "mystery": 1.0,
            "runs": {"a": {"max_abs_tau_Nm": 3.0, "other": [1.0, 2.0]}},
            "items": [{"width": 2.0, "count_ratio": 0.5}],
            "check": {"name": "x", "value": 1.0, "limit": 2.0, "unit": "m", "extra": 3.0},
            "label": "text",
            "flag": False,
        }
    )
    assert found == ["mystery", "runs.a.other", "items[0].width", "check.extra"]


def test_a_dumped_dataclass_takes_its_fields_declared_units():
    @dataclasses.dataclass(frozen=True)
    class Settings:
        dt: float = field(0.01, gt=0, unit="s")
        speed: float = field(0.5, unit="m/s")
        inertia: float = field(2.0, unit="kg m^2")
        mixed: tuple[float, float] = field((0.1, 0.2), unit="m/s, rad/s")
        eps_s: float = field(0.17, doc="a weight named like seconds")
        rays: int = field(16, integer=True)

    out = fields_of(Settings())
    assert out == {
        "dt_s": 0.01,
        "speed_m_per_s": 0.5,
        "inertia_kg_m2": 2.0,
        "mixed": [0.1, 0.2],
        "mixed_units": "m/s, rad/s",
        "eps_s": 0.17,
        "eps_s_units": "1",
        "rays": 16,
    }
    assert unlabelled(out) == []
    assert overrides_of(Settings, {"inertia": 3.0}) == {"inertia_kg_m2": 3.0}


def _declared_units() -> set[str]:
    """Every unit declared on a field of a dataclass of the package."""
    from tests.test_architecture import _modules

    units: set[str] = set()
    for name in sorted(_modules()):
        if ".explore" in name or name.endswith("__main__"):
            continue
        module = importlib.import_module(name)
        for value in vars(module).values():
            if isinstance(value, type) and dataclasses.is_dataclass(value):
                for f in dataclasses.fields(value):
                    c = constraint_of(f)
                    if c is not None and c.unit:
                        units.add(c.unit)
    return units


#: Units that are lists of units or not units of a number: written beside the key, not as a
#: suffix.
_NO_SUFFIX = {"input units", "m/s, rad/s", "m (rad)", "run"}


def test_every_unit_a_field_declares_has_a_suffix_or_is_known_to_have_none():
    units = _declared_units()
    assert {"m", "s", "rad", "N m", "kg m^2"} <= units  # the walk saw the package
    assert units - set(summary.SUFFIXES) - _NO_SUFFIX == set()


def test_the_sweep_columns_are_the_summary_keys():
    assert key_for("min_clearance") == "min_clearance_m"
    assert key_for("max_torque_ratio") == "max_torque_ratio"
    assert key_for("time_s") == "time_s"
    from switchpot.sweep import CERTIFICATE_COLUMNS

    assert {"min_clearance_m", "final_position_error_m", "time_s"} <= set(CERTIFICATE_COLUMNS)


def test_the_strict_writer_refuses_an_unlabelled_number_and_names_it(tmp_path, monkeypatch):
    monkeypatch.setenv("SWITCHPOT_STRICT_UNITS", "1")
    with pytest.raises(UnlabelledQuantityError, match=r"certificate\.mystery") as caught:
        write_summary(tmp_path, {"certificate": {"mystery": 1.0, "min_clearance": 0.1}})
    assert isinstance(caught.value, ValueError) and "KEY_UNITS" in str(caught.value)
    assert not (tmp_path / "summary.json").exists()
    monkeypatch.setenv("SWITCHPOT_STRICT_UNITS", "0")
    written = write_summary(tmp_path, {"certificate": {"mystery": 1.0, "min_clearance": 0.1}})
    assert json.loads((tmp_path / "summary.json").read_text()) == written
    assert written == {"certificate": {"mystery": 1.0, "min_clearance_m": 0.1}}
    assert labelled({"time": 2.0}) == {"time_s": 2.0}
