"""Bounds between the sinc nodes: check points and the back-off (nmpc.transcription,
nmpc.problems). Without check points the band-limited plan overshoots |tau| <= tau_m between
the nodes (Fig. 6.5); with them the whole plan stays within the bounds."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from switchpot.errors import NmpcError, ProblemDefinitionError
from switchpot.nmpc.jobs import plan_summary
from switchpot.nmpc.ocp import MAX_CHECK_POINTS, Constraint, OptimalControlProblem, check_times
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, auto_bound_margin
from switchpot.nmpc.sinc import SincGrid
from switchpot.nmpc.transcription import Transcription
from tests.conftest import compiled_model

TAU_M = IWP_PLAN_TABLE_6_1.tau_max
#: whole-plan tolerance: the bound must hold, not merely nearly
TOL = 1e-6


@pytest.fixture(scope="module")
def node_only():
    """The default planner (no check points), as in Sec. 6.3."""
    return WheeledPendulumPlanner(compiled=compiled_model("wheeled_pendulum"))


@pytest.fixture(scope="module")
def checked():
    parameters = dataclasses.replace(IWP_PLAN_TABLE_6_1, check_points=1)
    return WheeledPendulumPlanner(parameters, compiled_model("wheeled_pendulum"))


def test_no_check_points_reproduces_the_node_only_plan(node_only):
    """Default: the NLP of Sec. 6.3 unchanged (no check rows, no back-off), the same optimum,
    and the overshoot between the nodes is reported, not hidden."""
    pp = node_only.parameters
    assert pp.check_points == 0 and pp.margin == 0.0
    labels = node_only.transcription.constraint_labels()
    assert not [name for name in labels if "check" in name]
    plan = node_only.plan()
    assert plan.success
    assert plan.result.cost == pytest.approx(1.3979757, rel=1e-6)  # before check points existed
    s = plan_summary(plan, pp)
    assert s["check_points"] == 0 and s["bound_margin"] == 0.0
    assert s["normalised_torque_max_nodes"] <= 1 + TOL
    assert s["normalised_torque_max_dense"] > 1.02  # Fig. 6.5: 1.029
    # the reported peak is the refined maximum, not a grid sample
    value, when = plan.peak()
    t = np.linspace(when - 0.01, when + 0.01, 2001)
    brute = np.hypot(*plan.dense_torque(t).T).max()
    assert value >= brute - 1e-12 and value == pytest.approx(brute, abs=1e-8)


@pytest.mark.parametrize("goal", [(0.5, 1.3), (1.2, 0.9), (-0.4, -1.2), (0.7, -1.3)])
def test_check_points_keep_torque_and_pitch_bounds_on_the_whole_plan(checked, goal):
    """With one check point per interval (and the automatic back-off) ``|tau| <= tau_m`` and
    ``|alpha| <= alpha_m`` hold on the whole plan; the back-off holds where it is enforced.
    Without check points every one of these goals overshoots ``tau_m``."""
    plan = checked.plan(goal=goal)
    assert plan.success, plan.result.status
    assert np.hypot(plan.nodes["xo"][-1] - goal[0], plan.nodes["yo"][-1] - goal[1]) < 1e-6
    assert plan.peak("torque_norm")[0] <= TAU_M * (1 + TOL)
    assert plan.peak("alpha")[0] <= IWP_PLAN_TABLE_6_1.alpha_max
    enforced = (1 - checked.parameters.margin) * TAU_M
    tc = plan.t_start + check_times(checked.grid, 1)
    assert np.hypot(*plan.dense_torque(tc).T).max() <= enforced * (1 + TOL)
    assert np.hypot(plan.nodes["tau_r"], plan.nodes["tau_l"]).max() <= enforced * (1 + TOL)


def test_active_pitch_bound_holds_between_the_nodes_with_check_points():
    """A pitch bound tight enough to shape the plan overshoots between the nodes (about 5 %)
    unless it is checked there too."""
    cm = compiled_model("wheeled_pendulum")
    alpha_m = 0.012
    peaks = {}
    for c in (0, 1):
        pp = dataclasses.replace(IWP_PLAN_TABLE_6_1, alpha_max=alpha_m, check_points=c)
        plan = WheeledPendulumPlanner(pp, cm).plan()
        assert plan.success
        assert np.abs(plan.nodes["alpha"]).max() <= alpha_m * (1 - pp.margin) * (1 + TOL)
        peaks[c] = plan.peak("alpha")[0]
    assert peaks[0] > 1.02 * alpha_m
    assert peaks[1] <= alpha_m


def test_lifted_and_condensed_agree_with_check_points(checked):
    lifted = WheeledPendulumPlanner(
        dataclasses.replace(checked.parameters, formulation="lifted"), checked.compiled
    )
    a, b = checked.plan(), lifted.plan()
    assert a.success and b.success
    assert b.result.cost == pytest.approx(a.result.cost, rel=1e-6)
    assert b.peak()[0] <= TAU_M * (1 + TOL)


def test_automatic_margin_and_bad_settings():
    assert auto_bound_margin(0) == 0.0
    assert auto_bound_margin(1) == pytest.approx(0.07 / 4)
    assert auto_bound_margin(3) < auto_bound_margin(1)
    pp = dataclasses.replace(IWP_PLAN_TABLE_6_1, check_points=2, bound_margin=0.0)
    assert pp.margin == 0.0  # an explicit margin wins
    for change in (
        {"check_points": -1},
        {"check_points": 1.5},
        {"check_points": True},
        {"check_points": MAX_CHECK_POINTS + 1},
        {"bound_margin": 0.5},
        {"bound_margin": -0.01},
    ):
        with pytest.raises(ProblemDefinitionError) as info:
            dataclasses.replace(IWP_PLAN_TABLE_6_1, **change)
        assert isinstance(info.value, NmpcError)


def _point_mass(grid: SincGrid, **kw) -> OptimalControlProblem:
    """From rest at 0 to rest at 1 in ``Tp``: ``u = s''``, minimum ``int u^2``."""
    end = np.r_[np.full(grid.N, np.inf), 0.0]
    return OptimalControlProblem(
        grid=grid,
        inputs=("u",),
        input_orders=(2,),
        chain_names=("s", "sdot"),
        running_cost=lambda v: v["u"] ** 2,
        terminal_constraints=(
            Constraint("end", lambda v: ca.vertcat(v["s"] - 1, v["sdot"]), 0.0, 0.0),
        ),
        bounds={"u": (-end, end), **kw.pop("bounds", {})},
        **kw,
    )


def test_chain_state_bound_between_the_nodes():
    """A speed bound active over an arc: between the nodes the node-only plan overshoots it,
    the checked one holds it at the check points and overshoots far less between them."""
    grid = SincGrid(20, 0.25)
    v_max = 0.25
    t = np.linspace(0.0, grid.horizon, 4001)
    overshoot = {}
    for c in (0, 3):
        tr = Transcription(_point_mass(grid, bounds={"sdot": (-v_max, v_max)}, check_points=c))
        r = tr.solve(tr.parameter_vector())
        assert r.success and r.samples["s"][-1] == pytest.approx(1.0, abs=1e-7)
        if c:
            sdot_c = grid.integration(check_times(grid, c), 1) @ r.samples["u"]
            assert sdot_c.max() <= v_max + 1e-6
        overshoot[c] = (grid.integration(t, 1) @ r.samples["u"]).max() - v_max
    assert overshoot[0] > 5e-4
    assert overshoot[3] < overshoot[0] / 4


def test_looser_neighbour_rule_at_check_points():
    """An end condition (``u_N = 0``) gets no check rows; a bound loosened at one node gives
    the check points of both its intervals the looser value; per-solve bounds reach them."""
    grid = SincGrid(20, 0.25)
    pinned = np.full(grid.N + 1, 0.25)
    pinned[10] = 0.3
    tr = Transcription(_point_mass(grid, bounds={"sdot": (-pinned, pinned)}, check_points=3))
    labels = tr.constraint_labels()
    assert "check_bound:sdot" in labels and "check_bound:u" not in labels
    rows = tr._check_bound_rows["sdot"]
    ub = tr._ubg_default[rows].reshape(grid.N, 3)
    assert np.all(ub[[9, 10]] == 0.3) and np.all(np.delete(ub, [9, 10], axis=0) == 0.25)
    r = tr.solve(tr.parameter_vector())
    assert r.success
    sdot_c = grid.integration(check_times(grid, 3), 1) @ r.samples["u"]
    assert np.all(sdot_c <= ub.ravel() + 1e-6)
    assert sdot_c.max() > 0.25 + 1e-3  # it does use the looser bound near node 10
    tight = tr.solve(tr.parameter_vector(), bounds={"sdot": (-0.27, 0.27)})
    assert tight.success
    sdot_c = grid.integration(check_times(grid, 3), 1) @ tight.samples["u"]
    assert sdot_c.max() <= 0.27 + 1e-6


def test_split_parts_are_not_defined_at_check_points():
    grid = SincGrid(10, 0.2)

    def uses_part(v):
        return v["x_plus"]

    problem = OptimalControlProblem(
        grid=grid,
        inputs=("u",),
        input_orders=(0,),
        states=("x",),
        ode=lambda v: v["u"],
        split_states=("x",),
        path_constraints=(Constraint("part", uses_part, -np.inf, 1.0),),
        check_points=1,
    )
    with pytest.raises(ProblemDefinitionError, match="check points"):
        Transcription(problem)
