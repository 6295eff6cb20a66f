"""The README's reproduction table is generated from a run, not typed: a fresh ``switchpot
figures`` run renders exactly the table the README holds (so every number in it is measured),
and ``figures/REPORT.md`` is that table."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from switchpot import reproduction
from switchpot.figures import make_figures

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> tuple[dict, Path]:
    """Every figure set, run once for this module (about 40 s)."""
    out = tmp_path_factory.mktemp("figures")
    return make_figures(out), out


def test_the_readme_table_is_the_one_a_fresh_run_renders(report):
    data, out = report
    assert all("summary" in entry for entry in data.values()), {
        name: entry.get("error") for name, entry in data.items() if "summary" not in entry
    }
    rendered = reproduction.render_table(data)
    in_readme = reproduction.readme_table(README.read_text())
    assert in_readme == rendered, (
        "README.md's reproduction table is stale: run `switchpot figures --out figures` and "
        "`python -m switchpot.reproduction figures/report.json README.md`"
    )
    assert (out / "REPORT.md").read_text() == rendered
    assert json.loads((out / "report.json").read_text()).keys() == data.keys()


def test_every_row_has_an_honest_status_and_reads_the_report(report):
    data, _ = report
    statuses = {"reproduced", "qualitative", "changed", "ours", "n/a"}
    for row in reproduction.ROWS:
        assert row.status.split(" ")[0] in statuses | {"reproduced /"}, row.item
    # a measured cell follows its number: change one value, the table changes with it
    changed = copy.deepcopy(data)
    changed["fig3_6"]["summary"]["certificate"]["time_s"] = 999.0
    assert "999.0 s" in reproduction.render_table(changed)
    assert "999.0 s" not in reproduction.render_table(data)


def test_a_missing_or_failed_figure_set_is_named():
    with pytest.raises(KeyError, match="fig1_2-1_3.*missing"):
        reproduction.render_table({})
    with pytest.raises(KeyError, match="failed"):
        reproduction.render_table({"fig1_2-1_3": {"error": "RuntimeError: boom"}})


def test_update_readme_rewrites_only_the_table(tmp_path, report):
    data, _ = report
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\n{reproduction.BEGIN}\n| old |\n{reproduction.END}\ntail\n")
    assert reproduction.update_readme(readme, data) is True
    text = readme.read_text()
    assert text.startswith("# title\n\n") and text.endswith(f"{reproduction.END}\ntail\n")
    assert reproduction.readme_table(text) == reproduction.render_table(data)
    assert reproduction.update_readme(readme, data) is False


def test_the_report_has_fig3_8_with_its_own_limits_and_every_separation(report):
    data, _ = report
    own = data["fig3_8_own"]["summary"]
    robot = own["robots"][0]
    c = robot["certificate"]
    # docs/DEPARTURES.md 5: 1321.2 s, 1592 switches, 7.6 cm (within delta Ri), KE ratio 0.866
    assert robot["reached"] and c["holds"] and not c["stalled"]
    assert (c["time_s"], c["switches"]) == (1321.2, 1592)
    assert c["final_position_error_m"] == pytest.approx(0.0755, abs=5e-4)
    assert c["final_position_error_m"] < 0.5 * c["robot_radius_m"]  # delta Ri
    assert c["max_kinetic_ratio"] == pytest.approx(0.8658, abs=5e-4)
    assert own["settings"]["t_max_s"] == own["settings"]["stall_time_s"] == 3000.0
    assert [Path(f).name for f in own["files"]][:2] == ["map.png", "speeds.png"]
    # Sec. 2.4's separation beside each underactuated set's certificate (not counted in holds)
    eps = {
        "fig4_2-4_4": data["fig4_2-4_4"]["summary"]["time_scales"],
        "fig4_5-4_6": data["fig4_5-4_6"]["summary"]["time_scales"],
        "ch4_maze": data["ch4_maze"]["summary"]["time_scales"],
        **{name: data[name]["summary"]["certificate"]["time_scales"]
           for name in ("fig5_4", "fig5_5-5_6", "fig5_5b-5_7")},
    }  # fmt: skip
    assert all(entry["holds"] and entry["value"] == entry["eps"] for entry in eps.values())
    assert eps["fig4_2-4_4"]["eps"] == pytest.approx(0.05)
    assert eps["fig4_5-4_6"]["eps"] == pytest.approx((2.0 / 3.0) ** 0.5 / 8.0)
    assert eps["ch4_maze"]["eps"] == pytest.approx((4.0 / 7.0) ** 0.5 / 8.0)
    for name in ("fig5_4", "fig5_5-5_6", "fig5_5b-5_7"):
        assert eps[name]["eps"] == pytest.approx(0.0087164, rel=1e-4)
