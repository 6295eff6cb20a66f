"""The sinc NMPC planner for any planar vehicle (nmpc.vehicle, nmpc.vehicle_plan): goal and rest,
input bounds between the nodes (check points, and the overshoot without them), the tricycle's
steering bound, a corridor of bubbles around an obstacle, the plan against an RK4 replay of its
inputs through the model, and the errors a user can make."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from switchpot import codegen, models
from switchpot.errors import (
    InfeasibleProblemError,
    LayoutError,
    ProblemDefinitionError,
    SwitchpotError,
)
from switchpot.nmpc.ocp import check_times
from switchpot.nmpc.vehicle import (
    Corridor,
    VehicleMaps,
    VehiclePlanner,
    VehiclePlanParameters,
    bubble_slots,
    plan_vehicle,
    vehicle_bound_margin,
)
from tests.conftest import compiled_model

TAU_MAX = 0.7  # Table 3.1's |tau|max [N m]
#: A goal that needs the full torque in the short horizon below (T = 0.13 s, Tp = 3.9 s).
GOAL = (1.5, 1.0, math.pi / 2)
TIGHT = VehiclePlanParameters(u_max=TAU_MAX, T=0.13)
#: whole-plan tolerance: the bound must hold, not merely nearly
TOL = 1e-6


@pytest.fixture(scope="module")
def unicycle():
    return compiled_model("unicycle")


@pytest.fixture(scope="module")
def checked(unicycle):
    """One check point per interval (the default) and the vehicle back-off."""
    return VehiclePlanner(unicycle, TIGHT).plan(goal=GOAL)


@pytest.fixture(scope="module")
def node_only(unicycle):
    planner = VehiclePlanner(unicycle, VehiclePlanParameters(u_max=TAU_MAX, T=0.13, check_points=0))
    return planner.plan(goal=GOAL)


@pytest.fixture(scope="module")
def tricycle():
    # the default tricycle, with its steering servo (Js): without a steering inertia S^T M S is
    # nearly singular and the steering rings between the nodes
    return codegen.compile(models.get("tricycle"))


def test_the_unicycle_plan_reaches_the_goal_pose_at_rest(checked):
    plan = checked
    assert plan.success, plan.status
    assert plan.state_names == ("xc", "yc", "theta", "v", "thetadot")
    assert plan.input_names == ("tau_r", "tau_l")
    assert plan.states.shape == (31, 5) and plan.inputs.shape == (31, 2)
    # the end pose is a terminal equality: on the heading's decision sample (exact) and on the
    # positions' quadratures (to IPOPT's residual: measured 9e-10 m)
    end = plan.states[-1]
    assert end[2] == pytest.approx(GOAL[2], abs=1e-12)
    assert plan.check("goal").holds and plan.end_errors["position"] < 1e-8
    # at rest at both ends, and it stays so: nudot = f(x_N, u_N)[n:] = 0
    assert np.all(plan.states[0] == 0.0)
    assert np.abs(end[3:]).max() < 1e-9
    assert np.abs(plan.derivatives[-1, 3:]).max() < 1e-9
    after = plan.dense_states(np.array([plan.t_end, plan.t_end + 1.0]))
    assert np.allclose(after, end)
    assert plan.holds and plan.violations == []
    summary = plan.summary()
    assert summary["holds"] is True and summary["status"] == "Solve_Succeeded"
    assert summary["end_pose"] == pytest.approx(list(GOAL), abs=1e-8)


def test_the_torque_bound_holds_between_the_nodes_with_check_points(checked):
    plan = checked
    check = plan.check("input_norm")
    assert check.holds and check.value <= TAU_MAX * (1 + TOL)
    # the bound is active: the plan uses (nearly) all the torque the back-off leaves
    enforced = (1 - vehicle_bound_margin(1)) * TAU_MAX
    assert check.at_nodes == pytest.approx(enforced, rel=1e-3)
    tc = plan.t_start + check_times(plan.grid, 1)
    assert np.linalg.norm(plan.dense_inputs(tc), axis=1).max() <= enforced * (1 + TOL)
    # the reported peak is the refined maximum of the band-limited plan, not a grid sample
    t = np.linspace(plan.t_start, plan.t_end, 20001)
    brute = np.linalg.norm(plan.dense_inputs(t), axis=1).max()
    assert check.value >= brute - 1e-9 and check.value == pytest.approx(brute, abs=1e-6)
    assert brute > check.at_nodes * 1.03  # the plan does overshoot its node values


def test_without_check_points_the_overshoot_is_detected(node_only):
    plan = node_only
    assert plan.success and plan.margin == 0.0
    check = plan.check("input_norm")
    assert check.at_nodes <= TAU_MAX * (1 + TOL)  # held where it was enforced ...
    assert check.value > 1.1 * TAU_MAX  # ... not between the nodes (measured 1.139)
    assert not check.holds and not plan.holds
    assert plan.violations == ["input_norm"]
    assert plan.summary()["violations"] == ["input_norm"]
    assert plan.certificate()["holds"] is False


def test_the_plan_follows_the_model_dynamics(checked):
    """The planned inputs, replayed through model.dynamics with a fine RK4, give the planned
    states to the accuracy of the collocation (measured: 0.5 mm, 1.3 mm, 1.3 mrad)."""
    t, X = checked.simulate(steps_per_interval=20)
    planned = checked.dense_states(t)
    error = np.abs(X - planned).max(axis=0)
    assert error[0] < 1e-3 and error[1] < 2e-3 and error[2] < 2e-3
    assert error[3:].max() < 1e-6  # the speeds are linear in the torques: exact integrals


def test_the_tricycle_keeps_its_steering_bound_and_input_box(tricycle):
    parameters = VehiclePlanParameters(
        T=0.2,
        u_lower=(-0.2, -0.5),
        u_upper=(0.2, 0.5),
        state_bounds=(("beta", -0.4, 0.4),),
    )
    planner = VehiclePlanner(tricycle, parameters)
    assert planner.layout.other_names == ("beta",)
    plan = planner.plan(goal=(1.0, 1.0, 0.0))  # unbounded, it would steer 0.415 rad
    assert plan.success, plan.status
    assert plan.end_errors["position"] < 1e-8 and plan.end_errors["others"] < 1e-9
    beta = plan.check("state[beta]")
    # active where it is enforced (0.4 less the back-off), held on the whole plan
    assert np.abs(plan.states[:, 3]).max() == pytest.approx(0.4 * (1 - plan.margin), rel=1e-4)
    assert beta.holds and beta.value <= 0.0
    t = np.linspace(plan.t_start, plan.t_end, 6001)
    assert np.abs(plan.dense_states(t)[:, 3]).max() <= 0.4 + TOL
    for name in ("input[tau_s]", "input[tau_m]"):
        assert plan.check(name).holds
    assert plan.holds
    t_sim, X = plan.simulate(20)
    assert np.abs(X - plan.dense_states(t_sim))[:, :3].max() < 2e-2  # measured 1.1 cm


def test_a_corridor_takes_the_plan_around_an_obstacle(unicycle):
    from switchpot.geometry import Scene
    from switchpot.planner import densify_chain, plan_bubbles

    Ri = 0.203
    scene = Scene(
        2,
        ball_centres=np.array([[1.0, 0.05]]),
        ball_radii=np.array([0.35]),
        bounds=(np.array([-0.6, -1.2]), np.array([2.6, 1.2])),
    )
    start, goal = np.zeros(2), np.array([2.0, 0.0])
    # the straight line runs through the obstacle
    line = np.linspace(start, goal, 101)
    assert scene.clearance(line).min() < 0
    chain = plan_bubbles(scene, start, goal, Ri, delta_offset=0.25, radius_cap=Ri + 1.0)
    chain = densify_chain(chain, scene, shrink=Ri, enclose=0.5)
    corridor = Corridor(chain.centres(), chain.radii())
    plan = plan_vehicle(
        unicycle,
        (0.0, 0.0, 0.0),
        (2.0, 0.0, 0.0),
        VehiclePlanParameters(u_max=TAU_MAX, T=0.25),
        corridor=corridor,
    )
    assert plan.success, plan.status
    assert plan.holds, plan.violations
    assert plan.check("corridor").value <= 0.0
    t = np.linspace(plan.t_start, plan.t_end, 4001)
    points = plan.reference_points(plan.dense_states(t))
    assert corridor.excess(points).max() <= 0.0  # in the bubbles on the whole plan
    assert scene.clearance(points).min() > Ri  # so the robot's disc never touches it
    assert np.abs(points[:, 1]).max() > 0.4  # around the obstacle, not through it
    assert plan.end_errors["position"] < 1e-9


def test_every_bubble_gets_a_slot_and_each_boundary_both_neighbours():
    boundaries = np.array([1.0, 1.05, 2.0])  # bubble 1 owns only 0.05 s
    times = 0.1 * np.arange(31)
    slots = bubble_slots(boundaries, times, 0.1)
    owners = {k for s in slots for k in s}
    assert owners == {0, 1, 2, 3}
    for b, (left, right) in zip(boundaries, ((0, 1), (1, 2), (2, 3)), strict=True):
        nearest = int(np.argmin(np.abs(times - b)))
        assert {left, right} <= set(slots[nearest])
    assert slots[0] == (0,) and slots[-1] == (3,)


def test_a_weighted_end_gives_the_closest_plan_to_an_unreachable_goal(unicycle):
    # 6 m in 3 s from rest to rest is beyond 0.7 N m (the unicycle covers about 1.5 m)
    plan = plan_vehicle(
        unicycle, None, (6.0, 0.0, 0.0), VehiclePlanParameters(u_max=TAU_MAX, T=0.1)
    )
    assert not plan.success and not plan.holds and "ipopt" in plan.violations
    closest = plan.closest
    assert closest is not None and closest.success and closest.terminal == "weighted"
    assert 1.2 < closest.states[-1, 0] < 1.6 and closest.check("input_norm").holds
    assert closest.end_errors["speed"] < 1e-9  # still at rest at the end
    assert not closest.check("goal").holds
    assert plan.summary()["closest_plan"]["status"] == "Solve_Succeeded"


def test_figures(checked):
    for which in ("path", "inputs", "states"):
        assert isinstance(checked.plot(which), Figure)
    with pytest.raises(ProblemDefinitionError, match="unknown figure"):
        checked.plot("map")


# -- errors ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, message",
    [("helicopter", "has no S"), ("wheeled_pendulum", "x = \\[q; nu\\]")],
)
def test_a_model_that_is_not_a_planar_vehicle_is_refused(name, message):
    with pytest.raises(LayoutError, match=message):
        VehicleMaps(compiled_model(name))


@pytest.mark.parametrize(
    "options, error, message",
    [
        ({"u_lower": (-1.0, -1.0)}, ProblemDefinitionError, "needs both sides"),
        ({"u_lower": (0.1, -1.0), "u_upper": (1.0, 1.0)}, InfeasibleProblemError, "contain 0"),
        ({"u_lower": (1.0, -1.0), "u_upper": (-1.0, 1.0)}, InfeasibleProblemError, "lower < upper"),
        ({"u_max": -0.7}, InfeasibleProblemError, "u_max"),
        ({"state_bounds": (("beta", 1.0, -1.0),)}, InfeasibleProblemError, "lower < upper"),
        ({"check_points": 99}, ProblemDefinitionError, "check_points"),
    ],
)
def test_bounds_that_cannot_hold_are_refused(options, error, message):
    with pytest.raises(error, match=message):
        VehiclePlanParameters(**options)


def test_bounds_that_do_not_fit_the_model_are_refused(unicycle, tricycle):
    with pytest.raises(ProblemDefinitionError, match="3 numbers per side but unicycle has 2"):
        VehiclePlanner(unicycle, VehiclePlanParameters(u_lower=(-1,) * 3, u_upper=(1,) * 3))
    with pytest.raises(ProblemDefinitionError, match="not a state of unicycle"):
        VehiclePlanner(unicycle, VehiclePlanParameters(state_bounds=(("beta", -1, 1),)))
    with pytest.raises(InfeasibleProblemError, match="excludes 0"):
        VehiclePlanner(unicycle, VehiclePlanParameters(state_bounds=(("v", 0.1, 1.0),)))
    with pytest.raises(InfeasibleProblemError, match="rest value beta = 0.8"):
        VehiclePlanner(
            tricycle,
            VehiclePlanParameters(state_bounds=(("beta", -0.5, 0.5),)),
            rest={"beta": 0.8},
        )
    with pytest.raises(LayoutError, match="not among the coordinates"):
        VehicleMaps(unicycle, rest={"beta": 0.0})


def test_bad_starts_goals_and_corridors_are_refused(unicycle):
    planner = VehiclePlanner(unicycle, VehiclePlanParameters(u_max=TAU_MAX, corridor_bubbles=2))
    corridor = Corridor([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]], [0.6, 0.6, 0.6])
    with pytest.raises(ProblemDefinitionError, match="pose of three finite numbers"):
        planner.plan(goal=(1.0, 0.0), corridor=corridor)
    with pytest.raises(InfeasibleProblemError, match="start must be a pose"):
        planner.plan(start=(0.0, 0.0), goal=(1.0, 0.0, 0.0), corridor=corridor)
    with pytest.raises(ProblemDefinitionError, match="goal's reference point .* outside"):
        planner.plan(goal=(2.0, 0.0, 0.0), corridor=corridor)
    with pytest.raises(ProblemDefinitionError, match="start's reference point .* outside"):
        planner.plan(start=(-1.0, 0.0, 0.0), goal=(1.0, 0.0, 0.0), corridor=corridor)
    with pytest.raises(ProblemDefinitionError, match="built for a corridor"):
        planner.plan(goal=(1.0, 0.0, 0.0))
    # a chain straight from the planner: each centre on the next bubble's boundary
    with pytest.raises(ProblemDefinitionError, match="densify_chain"):
        Corridor([[0.0, 0.0], [0.5, 0.0]], [0.5, 0.5])
    with pytest.raises(ProblemDefinitionError, match="radius .* <= 0"):
        Corridor([[0.0, 0.0], [0.1, 0.0]], [0.5, -0.1])
    bounded = VehiclePlanner(
        unicycle, VehiclePlanParameters(u_max=TAU_MAX, state_bounds=(("theta", -1.0, 1.0),))
    )
    with pytest.raises(InfeasibleProblemError, match="start has theta = 2"):
        bounded.plan(start=(0.0, 0.0, 2.0), goal=(1.0, 0.0, 0.0))
    free = VehiclePlanner(unicycle, VehiclePlanParameters(u_max=TAU_MAX))
    with pytest.raises(ProblemDefinitionError, match="built without a corridor"):
        free.corridor_parameters(corridor, np.array([1.0, 2.0]))
    # every one of them is bad input: the command line's exit 2
    assert issubclass(LayoutError, SwitchpotError)
    assert issubclass(InfeasibleProblemError, SwitchpotError)
