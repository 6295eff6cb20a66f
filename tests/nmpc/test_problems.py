"""The IWP planning problem of Sec. 6.3.1: Fig. 6.3 reproduced, bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from switchpot.errors import (
    GridError,
    InfeasibleProblemError,
    NmpcError,
    ProblemDefinitionError,
)
from switchpot.nmpc.jobs import path_deviation
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import (
    IWP_PLAN_TABLE_6_1,
    IWP_STATE,
    IWPPlanParameters,
    WheeledPendulumMaps,
)
from tests.conftest import compiled_model


@pytest.fixture(scope="module")
def planner():
    return WheeledPendulumPlanner(compiled=compiled_model("wheeled_pendulum"))


@pytest.fixture(scope="module")
def plan(planner):
    return planner.plan()


def test_fig_6_3_plan(plan):
    """End point, straight path, final heading, pitch bound, at rest, torque bound."""
    assert plan.success, plan.result.status
    n = plan.nodes
    end = np.array([n["xo"][-1], n["yo"][-1]])
    assert np.hypot(*(end - [0.5, 1.3])) < 1e-9  # a terminal equality: 8.5e-12 measured
    assert path_deviation(plan) < 0.02  # 1.27 cm measured
    assert n["theta"][-1] == pytest.approx(math.atan2(1.3, 0.5), abs=5e-3)  # 1.4e-3 off
    assert math.atan2(1.3, 0.5) == pytest.approx(1.204, abs=5e-4)
    t = np.linspace(plan.t_start, plan.t_end, 1501)
    alpha_dense = plan.dense(t)["alpha"]
    assert np.abs(alpha_dense).max() <= IWP_PLAN_TABLE_6_1.alpha_max
    assert np.abs(alpha_dense).max() < 0.03  # Fig. 6.3: |alpha| stays about 0.02 rad
    for name in ("v", "alpha", "alphadot", "thetadot", "thetaddot", "alphaddot"):
        assert abs(n[name][-1]) < 1e-6, name
    tau = np.hypot(n["tau_r"], n["tau_l"])
    assert tau.max() <= IWP_PLAN_TABLE_6_1.tau_max * (1 + 1e-6)
    assert tau.max() > 0.9 * IWP_PLAN_TABLE_6_1.tau_max  # the torque bound shapes the plan
    assert 0.2 < n["v"].max() < 0.4  # Fig. 6.3: v peaks near 0.25 m/s
    assert plan.result.iterations > 0 and plan.result.solve_time > 0


def test_plan_is_dynamically_consistent(plan, planner):
    """Node samples satisfy the IWP dynamics: v integrates vdot(x, w) computed through the
    inverse feedback, and the torques reproduce the pseudo-inputs in the compiled model."""
    n = plan.nodes
    W1 = planner.grid.weights(1)
    assert np.allclose(n["v"], n["v"][0] + W1 @ n["vdot"], atol=1e-6)
    X = np.vstack([n[name] for name in IWP_STATE])
    tau = np.vstack([n["tau_r"], n["tau_l"]])
    xdot = np.array(planner.compiled.dynamics.map(X.shape[1])(X, tau))
    assert np.allclose(xdot[IWP_STATE.index("thetadot")], n["thetaddot"], atol=1e-9)
    assert np.allclose(xdot[IWP_STATE.index("alphadot")], n["alphaddot"], atol=1e-9)
    assert np.allclose(xdot[IWP_STATE.index("v")], n["vdot"], atol=1e-9)


def test_inverse_feedback_is_exact_against_the_compiled_model():
    cm = compiled_model("wheeled_pendulum")
    maps = WheeledPendulumMaps(cm)
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = rng.uniform(-0.5, 0.5, 7)
        w = rng.uniform(-1, 1, 2)
        tau = np.array(maps.torque(x, w)).ravel()
        xdot = np.array(cm.dynamics(x, tau)).ravel()
        assert xdot[6] == pytest.approx(w[0], abs=1e-10)  # thetaddot
        assert xdot[4] == pytest.approx(w[1], abs=1e-10)  # alphaddot
        assert xdot[5] == pytest.approx(float(maps.vdot(x, w)), abs=1e-10)


def test_warm_start_from_own_solution_is_immediate(planner, plan):
    again = planner.plan(warm=plan)
    assert again.success
    assert again.result.iterations <= 3
    assert again.result.cost == pytest.approx(plan.result.cost, rel=1e-6)


def test_new_goal_reuses_the_nlp(planner, plan):
    """A different goal is a parameter: no rebuild, and the warm start is cheap."""
    nlp_before = planner.transcription._nlp
    other = planner.plan(goal=(0.6, 1.2), warm=plan)
    assert planner.transcription._nlp is nlp_before
    assert other.success
    # a terminal equality, met to IPOPT's tolerance: 8.9e-10 m measured
    assert np.hypot(other.nodes["xo"][-1] - 0.6, other.nodes["yo"][-1] - 1.2) < 1e-8
    assert other.result.iterations < plan.result.iterations


def test_iteration_cap_is_reported(planner):
    capped = WheeledPendulumPlanner(
        dataclasses.replace(IWP_PLAN_TABLE_6_1, max_iter=3), planner.compiled
    ).plan()
    assert not capped.success
    assert capped.result.status == "Maximum_Iterations_Exceeded"
    assert capped.result.iterations == 3


def test_unreachable_goal_is_reported_not_raised(planner):
    far = planner.plan(goal=(50.0, 0.0))
    assert not far.success
    assert far.result.status != "Solve_Succeeded"


@pytest.mark.parametrize(
    ("change", "error"),
    [
        ({"N": 1}, GridError),
        ({"T": 0.0}, GridError),
        ({"T": -0.5}, GridError),
        ({"alpha_max": 0.0}, InfeasibleProblemError),
        ({"alpha_max": 2.0}, InfeasibleProblemError),
        ({"tau_max": -1.0}, InfeasibleProblemError),
        ({"terminal": "soft"}, ProblemDefinitionError),
        ({"goal": (float("nan"), 1.0)}, ProblemDefinitionError),
    ],
)
def test_bad_parameters_are_clear_errors(change, error):
    with pytest.raises(error) as info:
        dataclasses.replace(IWP_PLAN_TABLE_6_1, **change)
    assert isinstance(info.value, NmpcError)


def test_start_violating_the_pitch_bound_is_rejected(planner):
    x0 = np.zeros(7)
    x0[3] = 0.5  # |alpha| > pi/9
    with pytest.raises(InfeasibleProblemError, match="alpha_max"):
        planner.plan(x0)
    with pytest.raises(InfeasibleProblemError):
        planner.plan(np.zeros(5))


def test_a_pitch_bound_per_solve(planner, plan):
    """``plan(alpha_max=...)`` bounds one solve without rebuilding the NLP: the default's value
    gives the default plan, a tighter one binds at the nodes, and the start is checked against
    the solve's bound (its field's own check for one outside (0, pi/2))."""
    same = planner.plan(alpha_max=IWP_PLAN_TABLE_6_1.alpha_max)
    assert same.result.iterations == plan.result.iterations
    np.testing.assert_allclose(same.result.z, plan.result.z, rtol=0, atol=1e-12)
    tight = planner.plan(alpha_max=0.01, warm=plan)
    assert tight.success, tight.result.status
    alpha = np.abs(tight.nodes["alpha"]).max()
    # binds (0.0196 without it), to the tolerance the torque bound is checked with above
    assert 0.01 * (1 - 1e-4) <= alpha <= 0.01 * (1 + 1e-6)
    x0 = np.zeros(7)
    x0[3] = 0.02  # within pi/9, beyond 0.01
    with pytest.raises(InfeasibleProblemError, match="alpha_max = 0.0100"):
        planner.plan(x0, alpha_max=0.01)
    for bad in (0.0, math.pi / 2, float("nan")):
        with pytest.raises(InfeasibleProblemError, match="alpha_max"):
            planner.plan(alpha_max=bad)


def test_table_6_1_defaults():
    pp = IWPPlanParameters()
    assert (pp.N, pp.T, pp.goal, pp.kp, pp.kv) == (30, 0.5, (0.5, 1.3), 828.42, 46.052)
    assert pp.alpha_max == pytest.approx(math.pi / 9)
    assert pp.horizon == 15.0


def test_sinc_plan_stays_band_limited(plan):
    """Between nodes the pseudo-inputs are the sinc interpolant: no frequency above 1/(2T)."""
    t = np.linspace(0, plan.grid.horizon, 4096, endpoint=False)
    w = plan.dense(t)["thetaddot"]
    spectrum = np.abs(np.fft.rfft(w))
    freqs = np.fft.rfftfreq(t.size, t[1] - t[0])
    above = spectrum[freqs > 1.2 / (2 * plan.grid.T)].max()
    assert above < 0.05 * spectrum.max()
