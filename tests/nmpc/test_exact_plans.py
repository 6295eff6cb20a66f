"""Plans exact between the nodes (issue 17, item 2): a plan's own band-limited inputs, integrated
by a fine RK4 through the model, end at its goal and at rest, cold and across the benchmark's
20 warm sliding-goal re-plans.

The replay is :class:`~switchpot.nmpc.tracking.TrackingSimulator` with the feed-forward, the
nominal plant and ``dt = 1 ms``: it applies the plan's own ``thetaddot, alphaddot`` through the
inverse feedback (the PD terms stay at rounding level, the plan's ``theta, alpha`` being exact
integrals of them), so ``v, xo, yo`` follow the true dynamics, not the NLP's integral form.

Measured (this branch): end points within 0.032 mm (cold) and 0.19 mm (worst warm re-plan, the
14th) of the goal, ``|v|`` at the end at most 2.0e-5 m/s. Without start tails (the code before
this branch) the late re-plans start in motion and end up to 22.7 mm away, moving at
1.3 mm/s: the sinc series of ``vdot`` and ``v cos(theta), v sin(theta)`` had zero samples before
the start (``nmpc.sinc``, "Start tails").
"""

from __future__ import annotations

import numpy as np
import pytest

from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, IWP_STATE
from switchpot.nmpc.tracking import TrackingSimulator
from tests.conftest import compiled_model

#: The issue's bound on the end point [m], and on the speeds at the end: 5x the largest
#: measured ``|v|`` (2.0e-5 m/s; 1.3e-3 m/s without start tails) [m/s, rad/s].
END_POINT_TOLERANCE = 1e-3
REST_TOLERANCE = 1e-4


def sliding_goal_plans(planner: WheeledPendulumPlanner, n: int = 20) -> list:
    """The cold plan and the ``n`` warm re-plans of ``benchmarks/bench_nmpc.py``: 0.5 s apart,
    the goal sliding by (3, 1.5) cm per re-plan, each from the previous plan's state with its
    first inputs, its time-shifted samples and IPOPT multipliers."""
    goal0 = IWP_PLAN_TABLE_6_1.goal
    plans = [planner.plan()]
    for k in range(1, n + 1):
        p0, t1 = plans[-1], 0.5 * k
        x1 = p0.state_at(t1)
        goal = (goal0[0] + 0.03 * k, goal0[1] + 0.015 * k)
        guess = planner.continuation_guess(p0, x1, t1, goal)
        p1 = planner.plan(
            x1, goal, t_start=t1, guess=guess, warm=p0, first_inputs=p0.inputs_at(t1)
        )
        assert p1.success, (k, p1.result.status)
        plans.append(p1)
    return plans


def replay(plan, simulator: TrackingSimulator) -> np.ndarray:
    """End state (7,) of the plan's own inputs integrated by RK4 from its start."""
    return simulator.simulate(plan.start, plan.dense, plan.t_start, plan.grid.horizon).x[-1]


@pytest.fixture(scope="module")
def planner():
    return WheeledPendulumPlanner(compiled=compiled_model("wheeled_pendulum"))


@pytest.fixture(scope="module")
def ends(planner):
    sim = TrackingSimulator(planner.compiled, dt=1e-3)
    return [(p, replay(p, sim)) for p in sliding_goal_plans(planner)]


def test_cold_and_warm_plans_end_at_their_goals_at_rest_when_integrated(ends):
    rest = [IWP_STATE.index(n) for n in ("v", "thetadot", "alpha", "alphadot")]
    misses, speeds = [], []
    for plan, x in ends:
        misses.append(np.hypot(x[0] - plan.goal[0], x[1] - plan.goal[1]))
        speeds.append(np.abs(x[rest]).max())
        # the NLP's own end point is exact at the nodes (an equality)
        assert np.hypot(*(np.array(plan.summary()["end_point"]) - plan.goal)) < 1e-6
    assert max(misses) < END_POINT_TOLERANCE, [f"{1e3 * m:.3f} mm" for m in misses]
    assert max(speeds) < REST_TOLERANCE, speeds
    assert misses[0] < 1e-4  # cold: 0.032 mm measured (0.036 mm before this branch)


def test_late_re_plans_start_in_motion(ends):
    """The re-plans this is about: the last ones start moving and pitched (the vehicle has
    set off), where the zero samples before the start were wrong."""
    late = [plan.start for plan, _ in ends[15:]]
    assert min(abs(x[IWP_STATE.index("v")]) for x in late) > 1e-3
    assert min(abs(x[IWP_STATE.index("alpha")]) for x in late) > 1e-3


def test_zero_samples_before_the_start_make_moving_plans_drift(planner):
    """The cause, isolated: one plan from a moving, pitched state (the Fig. 6.3 plan at 10 s)
    misses the issue's bound with ``start_tails=False`` and meets it with them (measured:
    1.72 mm and 0.17 mm)."""
    import dataclasses

    sim = TrackingSimulator(planner.compiled, dt=1e-3)
    cold = planner.plan()
    x1 = cold.state_at(10.0)  # mid-drive: v 0.30 m/s, alpha 0.019 rad (Fig. 6.3)
    assert abs(x1[IWP_STATE.index("v")]) > 0.1
    goal = (0.6, 1.5)
    misses = {}
    for tails in (False, True):
        pp = dataclasses.replace(planner.parameters, start_tails=tails)
        pl = planner if tails else WheeledPendulumPlanner(pp, planner.compiled)
        p = pl.plan(x1, goal, t_start=10.0)
        assert p.success, p.result.status
        x = replay(p, sim)
        misses[tails] = np.hypot(x[0] - goal[0], x[1] - goal[1])
    assert misses[False] > END_POINT_TOLERANCE
    assert misses[True] < END_POINT_TOLERANCE / 3
