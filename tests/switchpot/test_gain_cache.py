"""The gain bounds' maximisations kept on disk (issue 17): a loaded chi_m is the computed one bit
for bit, another radius, parameter set or model misses, and a corrupt record or an unwritable
cache costs a warning and a recomputation, never a wrong number or a failed run."""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from switchpot import bounds
from switchpot.codegen import records
from switchpot.errors import CacheWarning
from switchpot.navigation.controller import bubble_chi_m
from switchpot.navigation.vehicle import planar_vehicle
from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1 as TABLE
from tests.conftest import compiled_model


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of its own, and a count of the searches :func:`maximise` runs."""
    monkeypatch.setenv("SWITCHPOT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv(records.DISABLE_VARIABLE, raising=False)
    searches = []
    search = bounds._search

    def counted(*args, **kwargs):
        searches.append(args[0].name())
        return search(*args, **kwargs)

    monkeypatch.setattr(bounds, "_search", counted)
    bubble_chi_m.cache_clear()  # the in-process memo would hide the disk
    yield tmp_path / "cache", searches
    bubble_chi_m.cache_clear()


def _unicycle():
    return planar_vehicle(compiled_model("unicycle"), radius=TABLE.Ri)


def _records(folder):
    return sorted((folder / "maxima").glob("*.json"))


def _parabola() -> ca.Function:
    z = ca.SX.sym("z", 2)
    return ca.Function("parabola", [z], [-((z[0] - 0.3) ** 2) - (z[1] + 0.2) ** 2 + 1.5])


def test_a_loaded_chi_m_is_the_computed_one_bit_for_bit(cache):
    folder, searches = cache
    cold = bubble_chi_m("A", _unicycle(), TABLE, TABLE.R)
    assert searches == ["chi_of_z"] and len(_records(folder)) == 1
    assert cold.value == 30.747722589419467  # the number of Fig. 3.2 (DEVELOPMENT.md)
    bubble_chi_m.cache_clear()
    warm = bubble_chi_m("A", _unicycle(), TABLE, TABLE.R)  # another vehicle object, same model
    assert searches == ["chi_of_z"]  # loaded, not searched
    assert warm.value == cold.value and warm.grid_value == cold.grid_value
    assert warm.argmax.tobytes() == cold.argmax.tobytes()
    assert warm.grid_points == cold.grid_points and not warm.argmax.flags.writeable
    label = json.loads(_records(folder)[0].read_text())["label"]
    assert label["model_key"] == compiled_model("unicycle").key
    assert (label["kind"], label["R"], label["grid"]) == ("A", TABLE.R, [45, 49, 49])


def test_another_radius_parameter_set_model_or_kind_misses(cache):
    folder, searches = cache
    vehicle = _unicycle()
    first = bubble_chi_m("B", vehicle, TABLE, TABLE.R).value
    bubble_chi_m("B", vehicle, TABLE, TABLE.R * (1 + 1e-12))
    bubble_chi_m("B", vehicle, dataclasses.replace(TABLE, gamma=11.0), TABLE.R)
    bubble_chi_m("B", vehicle, dataclasses.replace(TABLE, alpha_hat_m_B=11.0), TABLE.R)
    bubble_chi_m("A", vehicle, TABLE, TABLE.R)
    from switchpot import codegen, models

    heavier = codegen.compile(models.get("unicycle", m=20.0))
    bubble_chi_m("B", planar_vehicle(heavier, radius=TABLE.Ri), TABLE, TABLE.R)
    assert len(searches) == 6 and len(_records(folder)) == 6  # each one searched and kept
    bubble_chi_m.cache_clear()
    assert bubble_chi_m("B", vehicle, TABLE, TABLE.R).value == first
    assert len(searches) == 6


def test_settings_that_do_not_change_chi_m_share_its_record(cache):
    """tau_max and U_KE_max bound Kp, not chi_m: scenarios that differ in them share records."""
    folder, searches = cache
    vehicle = _unicycle()
    bubble_chi_m("A", vehicle, TABLE, TABLE.R)
    bubble_chi_m("A", vehicle, dataclasses.replace(TABLE, tau_max=0.5, U_KE_max=0.2), TABLE.R)
    assert len(searches) == 1 and len(_records(folder)) == 1


@pytest.mark.parametrize(
    "damage",
    [
        lambda text: text[: len(text) // 2],  # truncated
        lambda text: "[1, 2, 3]",  # not an object
        lambda text: text.replace('"value"', '"valeur"'),  # a field missing
        lambda text: json.dumps({**json.loads(text), "argmax": [0.3]}),  # of another shape
        lambda text: json.dumps({**json.loads(text), "argmax": [9.0, 0.0]}),  # off the box
        lambda text: json.dumps({**json.loads(text), "value": "1.5"}),  # not a number
        lambda text: json.dumps({**json.loads(text), "grid_points": 7}),  # another grid
        lambda text: json.dumps({**json.loads(text), "key": "0" * 32}),  # another key's
    ],
    ids=["truncated", "list", "missing", "shape", "box", "string", "grid", "key"],
)
def test_a_damaged_record_is_ignored_with_a_warning_and_rewritten(cache, damage):
    folder, searches = cache
    computed = bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11)
    (record,) = _records(folder)
    record.write_text(damage(record.read_text()))
    with pytest.warns(CacheWarning, match="ignoring the cache record"):
        again = bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11)
    assert len(searches) == 2
    assert again.value == computed.value and np.array_equal(again.argmax, computed.argmax)
    assert bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11).value == computed.value
    assert len(searches) == 2  # the rewritten record serves again


def test_an_unwritable_cache_computes_and_goes_on(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    monkeypatch.setenv("SWITCHPOT_CACHE_DIR", str(blocker / "cache"))  # cannot be created
    records._warned.clear()
    with pytest.warns(CacheWarning, match="cannot write the cache") as shown:
        first = bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11)
        second = bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=13)
    assert len(shown) == 1  # once per folder, not once per maximum
    assert first.value == pytest.approx(1.5) and second.value == pytest.approx(1.5)
    assert blocker.read_text() == "not a folder\n"
    assert not list(tmp_path.glob("**/*.tmp"))  # no temporary file left anywhere


def test_the_switch_turns_the_records_off(cache, monkeypatch):
    folder, searches = cache
    monkeypatch.setenv(records.DISABLE_VARIABLE, "1")
    bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11)
    bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11)
    assert len(searches) == 2 and not (folder / "maxima").exists()
    assert bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11, cache=False)
    assert len(searches) == 3


def test_a_search_setting_or_the_box_changes_the_key(cache):
    folder, searches = cache
    bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11)
    bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=13)
    bounds.maximise(_parabola(), [-1, -1], [1, 1], grid=11, starts=2)
    bounds.maximise(_parabola(), [-1, -1], [1, np.nextafter(1.0, 2.0)], grid=11)
    assert len(searches) == 4 and len(_records(folder)) == 4


def test_the_mazes_adaptive_bubbles_load_every_chi_m_they_computed(cache):
    """The default maze's navigator needs chi_m for 13 (controller, radius) pairs: a second
    navigator loads each of them, the same floats, and searches none."""
    from switchpot.maps import default_maze
    from switchpot.vehicles.unicycle import UnicycleNavigator

    folder, searches = cache

    def prepared():
        navigator = UnicycleNavigator(compiled_model("unicycle"), default_maze().scene)
        navigator.prepare()
        return dict(navigator._chi_m)

    cold = prepared()
    assert len(cold) == 13 and len(searches) == 13 and len(_records(folder)) == 13
    bubble_chi_m.cache_clear()
    warm = prepared()
    assert len(searches) == 13
    assert {k: v.hex() for k, v in warm.items()} == {k: v.hex() for k, v in cold.items()}
