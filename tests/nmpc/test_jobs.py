"""The CLI-facing jobs: JSON-able summaries and PNG figures; plots return Figures."""

from __future__ import annotations

import json

import pytest
from matplotlib.figure import Figure

from switchpot.errors import GridError, ProblemDefinitionError
from switchpot.errors import NmpcScenarioError as ScenarioError
from switchpot.nmpc import nmpc_iwp, plots, run_nmpc_scenario

PNG = b"\x89PNG\r\n\x1a\n"


def test_nmpc_iwp_summary_and_figures(tmp_path):
    s = nmpc_iwp((0.5, 1.3), tmp_path)
    json.dumps(s)  # JSON-able
    p = s["plan"]
    assert p["success"] and p["end_point_error_m"] < 1e-9  # a terminal equality
    assert p["path_deviation_m"] < 0.02
    assert abs(p["final_theta_rad"] - 1.204) < 5e-3
    assert p["max_abs_alpha_rad"] <= p["alpha_max_rad"] and p["at_rest_at_end"]
    assert p["normalised_torque_max_nodes"] <= 1 + 1e-6
    assert s["early_stop"]["iterations"] == 10
    assert s["tracking"]["max_abs_alpha_error_rad"] < 1e-4
    assert "terminal equality" in s["cost_choice"]
    for name in ("fig6_2", "fig6_3", "fig6_4", "fig6_5", "fig6_6"):
        with open(s["figures"][name], "rb") as fh:
            assert fh.read(8) == PNG


def test_nmpc_iwp_unreachable_goal_reports_status_and_closest_plan(tmp_path):
    s = nmpc_iwp((30.0, 0.0), tmp_path, figures=False, early_iterations=2)
    assert not s["plan"]["success"]
    closest = s["closest_plan"]
    assert closest["success"]
    # as close as 15 s of torque-limited driving allows, and well short of the goal
    assert 3.0 < closest["end_point_m"][0] < 4.5  # bang-bang bound: a_max (Tp/2)^2 = 4.3 m
    assert abs(closest["end_point_m"][1]) < 1e-3


def test_nmpc_iwp_bad_input(tmp_path):
    with pytest.raises(ProblemDefinitionError):
        nmpc_iwp((1.0,), tmp_path)
    with pytest.raises(ProblemDefinitionError, match="unknown option"):
        nmpc_iwp((0.5, 1.3), tmp_path, horizon=3)
    with pytest.raises(GridError):
        nmpc_iwp((0.5, 1.3), tmp_path, N=1)
    with pytest.raises(GridError):
        nmpc_iwp((0.5, 1.3), tmp_path, T=0.0)


def test_run_nmpc_scenario(tmp_path):
    s = run_nmpc_scenario("realtime", tmp_path, t_max=6.0)
    json.dumps(s)
    assert s["scenario"] == "realtime" and s["pitch_bound_respected"]
    assert all("status" in e for e in s["events"])
    for name in ("fig6_7", "fig6_8"):
        with open(s["figures"][name], "rb") as fh:
            assert fh.read(8) == PNG
    with pytest.raises(ScenarioError):
        run_nmpc_scenario("nope", tmp_path)
    with pytest.raises(ScenarioError, match="unknown option"):
        run_nmpc_scenario("fig6_8", tmp_path, delay=3)


def test_fig_6_2_returns_a_figure():
    fig = plots.fig6_2()
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 2
