"""Receding-horizon NMPC with computation delay (Sec. 6.4, Fig. 6.8) and the safe stop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from switchpot.errors import NmpcScenarioError as ScenarioError
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.receding import (
    SCENARIOS,
    RecedingOptions,
    run_receding,
    waypoint_goal,
)
from tests.conftest import compiled_model


@pytest.fixture(scope="module")
def planner():
    return WheeledPendulumPlanner(compiled=compiled_model("wheeled_pendulum"))


def _run(planner, name, **changes):
    spec = SCENARIOS[name]
    options = dataclasses.replace(spec["options"], **changes)
    return run_receding(spec["waypoints"], planner, options)


@pytest.fixture(scope="module")
def fig6_8(planner):
    return _run(planner, "fig6_8")


def test_fig_6_8_reaches_the_last_waypoint_with_the_perturbed_model(fig6_8):
    s = fig6_8.summary()
    assert fig6_8.options.perturbation == pytest.approx(0.015)
    assert fig6_8.options.Tc == 7.5 and fig6_8.horizon == 15.0
    assert s["reached_last_waypoint"]
    assert s["final_distance_m"] < fig6_8.options.goal_tolerance
    assert s["max_abs_alpha_rad"] <= fig6_8.alpha_max
    assert s["pitch_bound_respected"]
    assert s["failed_plans"] == []
    assert len(fig6_8.plans) >= 4


def test_at_the_last_waypoint_the_vehicle_holds_instead_of_drifting(fig6_8):
    """Once there, at rest, it holds (no plan is followed): the 1.5 % perturbed plant drifted at
    1.7 mm/s, 2.1 cm in 15 s, while it finished a last 3 mm plan; holding, it creeps at
    7.9e-5 m/s (measured: 0.8 mm from the way-point at the end)."""
    tr = fig6_8.trajectory
    holding = tr.t >= fig6_8.events[-1].t_compute + fig6_8.options.Tc
    assert holding.sum() > 100
    assert np.abs(tr.state("v")[holding]).max() < 2e-4
    last = fig6_8.waypoints[-1]
    assert np.hypot(tr.x[-1, 0] - last[0], tr.x[-1, 1] - last[1]) < 5e-3


def test_plans_follow_the_delay_scheme(fig6_8):
    """Plan i is computed at i Tc for [(i+1) Tc, (i+1) Tc + Tp]; until the first plan is ready
    the vehicle stands still; every plan ends at rest; switching needs no stop."""
    tc = fig6_8.options.Tc
    for i, e in enumerate(fig6_8.events):
        assert e.t_compute == pytest.approx(i * tc)
        assert e.t_start == pytest.approx((i + 1) * tc)
    tr = fig6_8.trajectory
    before = tr.t <= tc
    assert np.abs(tr.x[before] - tr.x[0]).max() < 1e-12
    for p in fig6_8.plans:
        assert abs(p.nodes["v"][-1]) < 1e-6 and abs(p.nodes["alpha"][-1]) < 1e-6
    # at the first switch the vehicle is moving: the new plan takes over without stopping
    k = np.argmin(np.abs(tr.t - fig6_8.plans[1].t_start))
    assert abs(tr.state("v")[k]) > 0.05
    # the sliding end point: goals follow the way-point trajectory at t_i + Tc + Tp
    for e in fig6_8.events:
        assert e.goal == pytest.approx(waypoint_goal(fig6_8.waypoints, 15.0, e.t_start + 15.0))


def test_estimation_step_adds_the_measured_offset(fig6_8):
    """Slow states: prediction at t_i+1 plus the offset at t_i; fast states: the prediction."""
    e = fig6_8.events[2]
    running = fig6_8.plans[1]
    tr = fig6_8.trajectory
    x_now = tr.x[np.argmin(np.abs(tr.t - e.t_compute))]
    predicted = running.state_at(e.t_start)
    offset = x_now - running.state_at(e.t_compute)
    est = np.array(e.estimate)
    for i in (0, 1, 5):  # xo, yo, v
        assert est[i] == pytest.approx(predicted[i] + offset[i], abs=1e-9)
    for i in (2, 3, 4, 6):  # theta, alpha, alphadot, thetadot
        assert est[i] == pytest.approx(predicted[i], abs=1e-9)
    assert np.abs(offset[:2]).max() > 1e-4  # the perturbed plant did drift


def test_failed_plans_lead_to_a_safe_stop(planner):
    """Plan 1 hits an iteration cap, plan 2 gets an unreachable goal: no crash, the vehicle
    finishes plan 0 and stands still until plan 3 takes over, then reaches the way-point."""
    r = _run(planner, "safe_stop")
    e = r.events
    assert not e[1].accepted and e[1].status == "Maximum_Iterations_Exceeded"
    assert e[1].reason.startswith("solver failed")
    assert not e[2].accepted and e[2].status != "Solve_Succeeded"
    assert e[3].accepted
    p0, p3 = r.plans[0], r.plans[1]
    assert p3.t_start == pytest.approx(e[3].t_start)
    tr = r.trajectory
    stopped = (tr.t >= p0.t_end) & (tr.t < p3.t_start)
    assert stopped.sum() > 100
    # standing still: measured 1.0e-5 m/s and 1.2e-8 rad (the end of plan 0 is at rest)
    assert np.abs(tr.state("v")[stopped]).max() < 5e-5
    assert np.abs(tr.state("alpha")[stopped]).max() < 6e-8
    assert r.summary()["failed_plans"] == [1, 2]
    assert r.reached
    assert np.abs(tr.state("alpha")).max() <= r.alpha_max


def test_realtime_mode_uses_the_measured_solve_time(planner):
    r = _run(planner, "realtime", t_max=12.0)
    s = r.summary()
    assert s["mode"] == "realtime"
    assert np.abs(r.trajectory.state("alpha")).max() <= r.alpha_max
    for e in r.events:
        assert e.delay >= r.options.dt
        if e.accepted:
            assert e.solve_time <= e.delay  # a plan is never used before it is ready
        elif e.status == "Solve_Succeeded":
            assert e.reason == "late"
    accepted = [e for e in r.events if e.accepted]
    assert len(accepted) >= 10
    # Tc tracks the measured solve time: far below the fixed mode's 7.5 s
    assert s["Tc_max_s"] < 1.0
    # replanning every T: later plans start from a moving vehicle
    assert max(abs(e.estimate[5]) for e in accepted) > 0.05


def test_waypoint_goal_interpolates_and_clamps():
    wps = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 2.0]])
    assert waypoint_goal(wps, 10.0, 5.0) == pytest.approx((0.5, 1.0))
    assert waypoint_goal(wps, 10.0, 100.0) == pytest.approx((3.0, 2.0))
    assert waypoint_goal(wps, 10.0, -1.0) == pytest.approx((0.0, 0.0))


def test_bad_options_are_clear_errors(planner):
    with pytest.raises(ScenarioError):
        RecedingOptions(mode="sometimes")
    with pytest.raises(ScenarioError):
        RecedingOptions(Tc=0.0)
    with pytest.raises(ScenarioError):
        RecedingOptions(delay_margin=0.5)
    with pytest.raises(ScenarioError):
        run_receding([[0.0, 0.0]], planner)
