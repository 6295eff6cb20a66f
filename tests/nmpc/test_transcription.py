"""The generic sinc transcription: a kinematic unicycle plan, derivative correctness, errors."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from switchpot.errors import InfeasibleProblemError, ProblemDefinitionError
from switchpot.nmpc.ocp import Constraint, OptimalControlProblem
from switchpot.nmpc.planners import UnicyclePlanner
from switchpot.nmpc.problems import UnicyclePlanParameters
from switchpot.nmpc.sinc import SincGrid, interpolate
from switchpot.nmpc.transcription import Transcription
from tests.conftest import compiled_model


@pytest.fixture(scope="module")
def unicycle():
    return UnicyclePlanner(compiled=compiled_model("unicycle"))


def test_unicycle_plan_reaches_a_sideways_pose_within_bounds(unicycle):
    """A parallel-parking-like goal: the nonholonomic constraint forces a manoeuvre."""
    goal = (1.0, 0.6, 0.0)
    r = unicycle.plan((0.0, 0.0, 0.0), goal)
    assert r.success, r.status
    s = r.samples
    assert np.allclose([s["xc"][-1], s["yc"][-1], s["theta"][-1]], goal, atol=1e-6)
    pp = unicycle.parameters
    assert np.abs(s["v"]).max() <= pp.v_max + 1e-6
    assert np.abs(s["thetadot"]).max() <= pp.omega_max + 1e-6
    assert s["v"][0] == pytest.approx(0, abs=1e-9) and s["v"][-1] == pytest.approx(0, abs=1e-9)
    assert np.ptp(s["theta"]) > 0.1  # it had to turn to move sideways
    # dynamic consistency: integrating the kinematics with the band-limited inputs lands on
    # the planned pose (the collocation error only)
    T = unicycle.grid.T

    def rhs(t, q):
        v = interpolate(s["v"], np.array([t]), T)[0]
        w = interpolate(s["thetadot"], np.array([t]), T)[0]
        return [v * np.cos(q[2]), v * np.sin(q[2]), w]

    sol = solve_ivp(rhs, (0, unicycle.grid.horizon), [0, 0, 0], rtol=1e-9, atol=1e-11)
    assert np.abs(sol.y[:, -1] - np.array(goal)).max() < 5e-3


def test_unicycle_kinematics_come_from_the_compiled_model(unicycle):
    q = np.array([0.3, -0.2, 0.7, 0.4, -0.1])
    expected = [0.4 * np.cos(0.7), 0.4 * np.sin(0.7), -0.1]
    assert np.allclose(np.array(unicycle.kinematics(q)).ravel(), expected)


def _double_integrator(grid: SincGrid, **kw) -> OptimalControlProblem:
    """Move a point mass from 0 to 1 and stop: u = s'' (order 2), min int u^2."""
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


@pytest.mark.parametrize(
    ("formulation", "check_points"),
    [("condensed", 0), ("lifted", 0), ("condensed", 2), ("lifted", 1)],
)
def test_derivatives_handed_to_ipopt_are_exact(formulation, check_points):
    """The structured gradient/Jacobian/Hessian equal CasADi's AD of the same NLP (a sparse
    gradient once reached IPOPT scrambled: this would catch it), also with the lifted
    check-point values and the start tails of a moving start."""
    import dataclasses

    from switchpot.nmpc.planners import WheeledPendulumPlanner
    from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1

    pp = dataclasses.replace(IWP_PLAN_TABLE_6_1, formulation=formulation, check_points=check_points)
    tr = WheeledPendulumPlanner(pp, compiled_model("wheeled_pendulum")).transcription
    rng = np.random.default_rng(3)
    z = 0.1 * rng.standard_normal(tr.nz)
    # a moving, pitched start, so the start tails (IWPPlanParameters.start_tails) depend on
    # the decisions too
    P = tr.parameter_vector(x0=[0.2], y0=[0.3, 0.05, 0.02, -0.01], p=[0.5, 1.3])
    nlp = tr._nlp
    lam = ca.MX.sym("lam", nlp["g"].numel())
    sigma = ca.MX.sym("sigma")
    ref = ca.Function(
        "ref",
        [nlp["x"], nlp["p"], sigma, lam],
        [
            ca.gradient(nlp["f"], nlp["x"]),
            ca.jacobian(nlp["g"], nlp["x"]),
            ca.triu(ca.hessian(sigma * nlp["f"] + ca.dot(lam, nlp["g"]), nlp["x"])[0]),
        ],
    )
    lam_n = rng.standard_normal(nlp["g"].numel())
    grad, jac, hess = (np.array(a) for a in ref(z, P, 0.7, lam_n))
    o = tr._nlp_options
    g_out = o["grad_f"](z, P)[1]
    assert g_out.is_dense()  # IPOPT copies the nonzeros as a dense vector
    assert np.allclose(np.array(g_out), grad, atol=1e-10)
    assert np.allclose(np.array(o["jac_g"](z, P)[1]), jac, atol=1e-9)
    assert np.allclose(np.array(o["hess_lag"](z, P, 0.7, lam_n)), hess, rtol=1e-10, atol=1e-7)


def test_double_integrator_optimum_is_the_same_in_both_formulations():
    grid = SincGrid(20, 0.25)
    costs = []
    for formulation in ("condensed", "lifted"):
        tr = Transcription(_double_integrator(grid), formulation=formulation)
        r = tr.solve(tr.parameter_vector())
        assert r.success, r.status
        assert r.samples["s"][-1] == pytest.approx(1.0, abs=1e-7)
        costs.append(r.cost)
    assert costs[0] == pytest.approx(costs[1], rel=1e-6)
    # the continuous minimum-energy cost over Tp is 12 / Tp^3; the band-limited one is close
    assert costs[0] == pytest.approx(12 / grid.horizon**3, rel=0.1)


def test_bounds_on_chain_states_hold_and_can_change_per_solve():
    grid = SincGrid(20, 0.25)
    tr = Transcription(_double_integrator(grid, bounds={"sdot": (-0.25, 0.25)}))
    r = tr.solve(tr.parameter_vector())
    assert r.success
    assert np.abs(r.samples["sdot"]).max() <= 0.25 + 1e-6
    free = tr.solve(tr.parameter_vector(), bounds={"sdot": (-np.inf, np.inf)})
    assert np.abs(free.samples["sdot"]).max() > 0.25 + 1e-3
    assert free.cost < r.cost


def test_problem_definition_errors_are_clear():
    grid = SincGrid(10, 0.1)
    with pytest.raises(ProblemDefinitionError, match="input orders"):
        OptimalControlProblem(grid=grid, inputs=("u",), input_orders=(1, 2))
    with pytest.raises(ProblemDefinitionError, match="chain names"):
        OptimalControlProblem(grid=grid, inputs=("u",), input_orders=(2,), chain_names=("s",))
    with pytest.raises(ProblemDefinitionError, match="bounds given"):
        OptimalControlProblem(grid=grid, inputs=("u",), input_orders=(0,), bounds={"x": (0, 1)})
    with pytest.raises(ProblemDefinitionError, match="ode"):
        OptimalControlProblem(grid=grid, inputs=("u",), input_orders=(0,), states=("x",))
    with pytest.raises(ProblemDefinitionError, match="formulation"):
        Transcription(_double_integrator(grid), formulation="dense")
    tr = Transcription(_double_integrator(grid))
    with pytest.raises(InfeasibleProblemError, match="empty"):
        tr.solve(tr.parameter_vector(), bounds={"u": (1.0, -1.0)})
    with pytest.raises(ProblemDefinitionError, match="parameter vector"):
        tr.solve(np.zeros(5))
    with pytest.raises(ProblemDefinitionError, match="NaN"):
        tr.solve(np.full(tr.parameter_vector().size, np.nan))


def test_infeasible_problem_is_reported_not_raised():
    grid = SincGrid(20, 0.25)
    # reach s = 1 with |sdot| <= 0.05 in 5 s: impossible
    tr = Transcription(_double_integrator(grid, bounds={"sdot": (-0.05, 0.05)}))
    r = tr.solve(tr.parameter_vector())
    assert not r.success
    assert r.status in ("Infeasible_Problem_Detected", "Maximum_Iterations_Exceeded",
                        "Restoration_Failed", "Search_Direction_Becomes_Too_Small")
    assert r.summary()["status"] == r.status


def test_unicycle_bad_parameters():
    with pytest.raises(InfeasibleProblemError):
        UnicyclePlanParameters(v_max=0.0)
