"""The reproduction report: the figure sets run through the product's own functions and the
reported numbers are the dissertation's within the README's stated tolerances."""

from __future__ import annotations

import json

import numpy as np
import pytest

from switchpot.cli import main
from switchpot.errors import SwitchpotError
from switchpot.figures import PRODUCERS, make_figures


def test_reproduced_numbers_of_fig3_2_table3_2_and_table5_1(tmp_path):
    report = make_figures(tmp_path, ["fig3_2_table3_2", "table5_1_trim"])
    chi = report["fig3_2_table3_2"]["summary"]
    assert chi["chi_m_A"] == pytest.approx(30.74, abs=0.05)
    assert chi["chi_m_B"] == pytest.approx(24.80, abs=0.05)
    assert chi["chi_m_B_last"] == pytest.approx(82.04, abs=0.05)
    assert chi["table_3_2"]["A"] == pytest.approx([10.65178, 0.306647], rel=1e-3)
    assert chi["table_3_2"]["B"] == pytest.approx([9.75369, 0.504752], rel=1e-3)
    trim = report["table5_1_trim"]["summary"]
    assert trim["Tm"] == pytest.approx(48.04, abs=0.01)
    assert trim["Tt"] == pytest.approx(2.41, abs=0.01)
    assert trim["a_deg"] == pytest.approx(-2.91, abs=0.01)
    assert trim["b_deg"] == pytest.approx(-0.69, abs=0.01)
    for name in (
        "fig3_2a_chi_A.png",
        "fig3_2b_chi_B.png",
        "fig3_2c_chi_B_last.png",
        "fig3_3a_kinematic_speeds_A.png",
        "fig3_3b_kinematic_speeds_B.png",
    ):
        assert (tmp_path / name).stat().st_size > 10_000
    assert json.loads((tmp_path / "report.json").read_text()).keys() == report.keys()


@pytest.mark.parametrize("kind", ["A", "B"])
def test_fig3_3_grid_peaks_at_the_table_3_2_suprema(kind):
    """The plotted speeds never exceed the suprema and come within 3 % of them."""
    from switchpot.vehicles.unicycle import unicycle_speed_suprema
    from switchpot.vehicles.unicycle.plots import kinematic_speed_grid

    _, _, speeds = kinematic_speed_grid(kind)
    sup = unicycle_speed_suprema(kind)
    for peak, bound in zip(speeds.reshape(2, -1).max(axis=1), (sup.v_s, sup.w_s), strict=True):
        assert 0.97 * bound <= peak <= bound * (1 + 1e-9)


def test_every_producer_is_registered_once_and_unknown_ones_are_refused(tmp_path, capsys):
    assert len(PRODUCERS) >= 12
    with pytest.raises(SwitchpotError, match="unknown figure set"):
        make_figures(tmp_path / "a", ["fig9_9"])
    assert main(["figures", "--out", str(tmp_path / "b"), "--only", "fig9_9"]) == 2
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()  # nothing made


def test_figs_1_2_and_1_3_plans_are_free_connected_and_drawn(tmp_path, rng):
    """The three plans of Figs. 1.2 / 1.3 (maze, spheres, spheres over a terrain): the summary
    says every bubble is free and each overlaps the next; checked here independently by random
    points inside every bubble, none of which lies inside a circle or sphere (negative
    clearance; walls and plates have no inside, so for them the summary's own check counts)."""
    from switchpot.maps import default_maze, random_spheres
    from switchpot.planner import plan_bubbles

    report = make_figures(tmp_path, ["fig1_2-1_3"])["fig1_2-1_3"]["summary"]
    assert set(report) == {"planar", "spatial", "terrain"}
    for entry in report.values():
        assert entry["all_free"] and entry["connected"] and entry["ends_inside"], entry
        assert entry["bubbles"] >= 5
    for stem in ("fig1_2a_planar", "fig1_2b_spatial", "fig1_3_terrain"):
        assert (tmp_path / "ch1_plans" / f"{stem}.png").stat().st_size > 20_000
    scene, start, goal = random_spheres(6, seed=5, terrain_cells=14, terrain_amplitude=3.0)
    assert scene.triangles is not None and len(scene.triangles) > 100  # a real terrain
    for (scene, start, goal), radius in (
        (default_maze(), 0.203), (random_spheres(60, seed=3, coverage=0.12), 0.5),
        (random_spheres(6, seed=5, terrain_cells=14, terrain_amplitude=3.0), 0.5),
    ):  # fmt: skip
        plan = plan_bubbles(scene, start, goal, radius)
        for b in plan.bubbles:
            d = scene.dim
            direction = rng.normal(size=(200, d))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            points = b.centre + direction * (b.radius * rng.uniform(0, 1, (200, 1)) ** (1 / d))
            assert (scene.clearance(points) > -1e-9).all()
