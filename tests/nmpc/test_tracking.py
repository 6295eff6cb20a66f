"""Tracking a plan with the lower-level controller (Remark 6.1, Fig. 6.6)."""

from __future__ import annotations

import numpy as np
import pytest

from switchpot.errors import ProblemDefinitionError
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.tracking import TrackingGains, TrackingSimulator, hold_reference, track_plan
from tests.conftest import compiled_model


@pytest.fixture(scope="module")
def plan():
    return WheeledPendulumPlanner(compiled=compiled_model("wheeled_pendulum")).plan()


@pytest.fixture(scope="module")
def cm():
    return compiled_model("wheeled_pendulum")


#: Ceilings are 3x the values measured (session 6): alpha, theta, x/y, v errors with the
#: feed-forward 2.6e-10 rad, 9.9e-10 rad, 5.2e-5 m, 1.4e-5 m/s; without it 4.9e-5 rad,
#: 1.7e-4 rad, 1.1e-4 m, 1.7e-4 m/s; the 1.5 % perturbed plant 7.5e-6 rad, 1.2e-2 m.


def test_feedforward_tracking_is_nearly_exact(plan, cm):
    r = track_plan(plan, TrackingSimulator(cm))
    s = r.summary()
    assert s["max_abs_alpha_error"] < 8e-10
    assert s["max_abs_theta_error"] < 3e-9
    assert max(s["max_abs_xo_error"], s["max_abs_yo_error"]) < 1.6e-4
    assert s["max_abs_v_error"] < 4.2e-5


def test_regulator_only_errors_are_of_fig_6_6_size(plan, cm):
    """The PD loop of (4.49) on a moving reference, no feed-forward: Fig. 6.6 shows alpha
    errors ~1e-4 rad, theta ~1e-3 rad, x/y a few cm at most (ours are smaller in x/y)."""
    with_ff = track_plan(plan, TrackingSimulator(cm)).summary()
    r = track_plan(plan, TrackingSimulator(cm, TrackingGains(feedforward=False))).summary()
    assert r["max_abs_alpha_error"] < 1.5e-4
    assert r["max_abs_theta_error"] < 5.2e-4
    assert max(r["max_abs_xo_error"], r["max_abs_yo_error"]) < 3.3e-4
    for name in ("alpha", "theta", "v"):
        assert r[f"max_abs_{name}_error"] > 10 * with_ff[f"max_abs_{name}_error"]


def test_perturbed_plant_stays_within_centimetres(plan, cm):
    names = cm.parameter_names
    p = cm.parameter_vector(
        **{n: cm.parameter_values[names.index(n)] * 1.015 for n in ("Iyy", "Izz", "cz")}
    )
    s = track_plan(plan, TrackingSimulator(cm, plant_parameters=p)).summary()
    assert max(s["max_abs_xo_error"], s["max_abs_yo_error"]) < 0.036
    assert s["max_abs_alpha_error"] < 2.3e-5
    # the pitch exceeds the plan's by 9.1e-5 rad
    assert s["max_abs_alpha_rad"] < np.abs(plan.nodes["alpha"]).max() + 2.7e-4


def test_rk4_converges_with_the_step(plan, cm):
    coarse = TrackingSimulator(cm, dt=0.01).simulate(plan.start, plan.dense, 0.0, 15.0)
    fine = TrackingSimulator(cm, dt=0.0025).simulate(plan.start, plan.dense, 0.0, 15.0)
    assert coarse.t[-1] == pytest.approx(fine.t[-1])
    assert np.abs(coarse.x[-1] - fine.x[-1]).max() < 3e-9  # 9.4e-10 measured: RK4's h^4


def test_hold_keeps_an_upright_vehicle_at_rest(cm):
    x0 = np.zeros(7)
    x0[2] = 0.4
    traj = TrackingSimulator(cm).simulate(x0, hold_reference(0.4), 0.0, 3.0)
    assert np.abs(traj.x[-1] - x0).max() < 1e-12
    assert traj.tau.shape == (600, 2)


def test_bad_simulator_input(cm):
    with pytest.raises(ProblemDefinitionError):
        TrackingSimulator(cm, dt=0.0)
    with pytest.raises(ProblemDefinitionError):
        TrackingSimulator(cm, plant_parameters=np.ones(3))
    with pytest.raises(ProblemDefinitionError):
        TrackingGains(kp=-1.0)
