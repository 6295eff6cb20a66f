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
    assert chi["chi_m_A_per_m"] == pytest.approx(30.74, abs=0.05)
    assert chi["chi_m_B_per_m"] == pytest.approx(24.80, abs=0.05)
    assert chi["chi_m_B_last_per_m"] == pytest.approx(82.04, abs=0.05)
    for kind, (v_s, w_s) in {"A": (10.65178, 0.306647), "B": (9.75369, 0.504752)}.items():
        assert chi["table_3_2"][kind]["v_s_per_m"] == pytest.approx(v_s, rel=1e-3)
        assert chi["table_3_2"][kind]["w_s_per_rad"] == pytest.approx(w_s, rel=1e-3)
    trim = report["table5_1_trim"]["summary"]
    assert trim["Tm_N"] == pytest.approx(48.04, abs=0.01)
    assert trim["Tt_N"] == pytest.approx(2.41, abs=0.01)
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
    says every bubble is free and each overlaps the next; checked here independently, with
    everything Alg. 1.2.1 guarantees (``test_planner.assert_valid_chain``: free centres, the
    overlaps, a free centre polyline, walls and plates included) and by random points inside
    every bubble, none of which lies inside a circle or sphere (negative clearance)."""
    from switchpot.kinds.navigation import plan_figure_problems
    from switchpot.planner import plan_bubbles
    from tests.switchpot.test_planner import assert_valid_chain

    report = make_figures(tmp_path, ["fig1_2-1_3"])["fig1_2-1_3"]["summary"]
    assert set(report) == {"planar", "spatial", "terrain"}
    for entry in report.values():
        assert entry["all_free"] and entry["connected"] and entry["ends_inside"], entry
        assert entry["bubbles"] >= 5
    for _, stem, (scene, start, goal), radius in plan_figure_problems():
        assert (tmp_path / "ch1_plans" / f"{stem}.png").stat().st_size > 20_000
        if stem == "fig1_3_terrain":
            assert scene.triangles is not None and len(scene.triangles) > 100  # a real terrain
        plan = plan_bubbles(scene, start, goal, radius)
        assert_valid_chain(plan, scene, start, goal, radius)
        for b in plan.bubbles:
            d = scene.dim
            direction = rng.normal(size=(200, d))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            points = b.centre + direction * (b.radius * rng.uniform(0, 1, (200, 1)) ** (1 / d))
            assert (scene.clearance(points) > -1e-9).all()


#: The first bytes of each figure format (``--format``).
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-", "svg": b"<?xml"}


@pytest.mark.parametrize("fmt", sorted(MAGIC))
def test_save_figure_writes_the_current_format(fmt, tmp_path):
    import matplotlib.pyplot as plt

    from switchpot.outputs import figure_format, save_figure

    with figure_format(fmt):
        path = save_figure(plt.figure(), tmp_path / "f.png")
    assert path == tmp_path / f"f.{fmt}"
    assert path.read_bytes().startswith(MAGIC[fmt])
    if fmt == "svg":
        assert b"<svg" in path.read_bytes()[:1000]
    assert save_figure(plt.figure(), tmp_path / "g.png").read_bytes().startswith(MAGIC["png"])


def test_run_and_figures_take_a_format(tmp_path):
    """`switchpot run --format pdf`: every figure is a PDF (no PNG, not even an earlier run's),
    listed in the summary;
    `switchpot figures --format svg` likewise."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "map.png").write_bytes(MAGIC["png"])  # an earlier run's, in another format
    assert main(["run", "two_rooms", "--no-progress", "--format", "pdf", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.glob("*.p*")) == ["limits.pdf", "map.pdf"]
    for name in ("map.pdf", "limits.pdf"):
        assert (out / name).read_bytes().startswith(MAGIC["pdf"])
        assert str(out / name) in json.loads((out / "summary.json").read_text())["files"]
    figures = tmp_path / "figures"
    arguments = ["figures", "--format", "svg", "--only", "fig3_2_table3_2"]
    assert main([*arguments, "--out", str(figures)]) == 0
    drawn = sorted(figures.rglob("fig3_*"))
    assert drawn and all(p.suffix == ".svg" for p in drawn)
    assert all(p.read_bytes().startswith(MAGIC["svg"]) for p in drawn)
    with pytest.raises(SystemExit):
        main(["run", "maze", "--format", "jpg"])


def test_u_sigma_surfaces_have_axis_labels():
    from switchpot.vehicles.unicycle.plots import plot_potential_surfaces

    fig = plot_potential_surfaces(rings=8, spokes=12)
    for ax in fig.axes:
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "y [m]")
        assert "U_" in ax.get_zlabel()


def test_polar_chi_map_keeps_radial_ticks_off_the_edge_labels():
    """The sector's radial tick labels run along its -90 deg edge: neither that edge's angle
    label nor the radii 0 and 1 are labelled there any more."""
    from switchpot.vehicles.unicycle.plots import plot_chi

    ax = plot_chi("A", resolution=21).axes[0]
    angles = [t.get_text() for t in ax.xaxis.get_ticklabels() if t.get_text()]
    assert "-90°" not in angles and "90°" not in angles and "0°" in angles
    assert list(ax.get_yticks()) == [0.25, 0.5, 0.75]


def test_receding_figures_spread_their_plans_over_the_run():
    from switchpot.nmpc.plots import shown_plans

    assert shown_plans(119, 4) == [0, 39, 79, 118]
    assert shown_plans(3, 4) == [0, 1, 2]
