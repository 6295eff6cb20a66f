"""The general potential-based law (2.22)/(2.35), its Lyapunov function, the unicycle's controllers
A and B and the kinematic controller (3.26): symbolic checks against the printed formulas, and
certificates (torque, kinetic energy, Lyapunov decrease, containment) along closed loops of the
unicycle (the tricycle's: tests/switchpot/test_navigation_vehicles.py)."""

from __future__ import annotations

import dataclasses
import functools
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from switchpot import control, potentials
from switchpot.errors import InfeasibleGainError, SingularInputMatrixError, SwitchpotError
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from switchpot.vehicles.unicycle import control as unicycle_control
from switchpot.vehicles.unicycle import gains
from switchpot.vehicles.unicycle import potentials as unicycle_potentials
from tests.conftest import compiled_model

TABLE = gains.UNICYCLE_CONTROL_TABLE_3_1
UNI = UNICYCLE_TABLE_3_1
DT, STEPS = 0.01, 400  # 4 s of closed loop


# -- helpers ----------------------------------------------------------------------------------
def _rollout(model, law: ca.Function, dt: float, steps: int) -> ca.Function:
    """RK4 closed loop ``(x0, params) -> X[nx, steps+1]`` in one compiled call."""
    f = control.closed_loop_dynamics(model, law)
    x, th = ca.SX.sym("x", model.nx), ca.SX.sym("th", law.size1_in(1))
    k1 = f(x, th)
    k2 = f(x + dt / 2 * k1, th)
    k3 = f(x + dt / 2 * k2, th)
    k4 = f(x + dt * k3, th)
    step = ca.Function("step", [x, th], [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    x0, p = ca.MX.sym("x0", model.nx), ca.MX.sym("p", law.size1_in(1))
    return ca.Function("rollout", [x0, p], [ca.horzcat(x0, step.mapaccum(steps)(x0, p))])


@functools.cache
def _controller(kind: str) -> unicycle_control.UnicycleController:
    return unicycle_control.unicycle_controller(kind, TABLE, compiled_model("unicycle"))


@functools.cache
def _unicycle_rollout(kind: str) -> ca.Function:
    ctl = _controller(kind)
    return _rollout(ctl.model, ctl.law, DT, STEPS)


def _certify(
    law: ca.Function,
    lyapunov: ca.Function,
    X: np.ndarray,
    params: np.ndarray,
    *,
    tau_max: float,
    U_KE_max: float,
    centre: np.ndarray,
    R: float,
) -> dict[str, float]:
    """Assert the four certificates of Sec. 2.3 along a trajectory; return their margins."""
    n = X.shape[1]
    tau = np.array(law.map(n)(X, params))
    V, U_sigma, U_KE = (np.array(v).ravel() for v in lyapunov.map(n)(X, params))
    rho = np.hypot(X[0] - centre[0], X[1] - centre[1])
    torque = np.linalg.norm(tau, axis=0).max()
    assert np.all(np.isfinite(X)) and np.all(np.isfinite(tau))
    assert torque <= tau_max * (1 + 1e-9), f"|tau| = {torque} > {tau_max}"
    assert U_KE.max() <= U_KE_max, f"U_KE = {U_KE.max()} > {U_KE_max}"
    assert np.diff(V).max() <= 1e-9 * V[0], f"V increased by {np.diff(V).max()}"
    assert rho.max() < R and U_sigma.max() < 1
    return {"torque": torque / tau_max, "U_KE": U_KE.max() / U_KE_max, "eps": rho.max() / R}


def _unicycle_state(
    ctl: unicycle_control.UnicycleController,
    bubble: control.BubbleFrame,
    p: np.ndarray,
    direction: float,
    energy_fraction: float,
) -> np.ndarray:
    """A state at polar ``p`` in ``bubble`` whose kinetic energy is ``energy_fraction`` of what
    (2.34) and (2.46) allow, moving in ``direction`` of the energy-normalised speed plane."""
    q = control.bubble_to_world(p, bubble)
    _, U_sigma, _ = ctl.lyapunov(np.r_[q, 0, 0], ctl.params(0.0, bubble))
    allowed = (1 - float(U_sigma)) * min(
        TABLE.U_KE_max, TABLE.tau_max / (ctl.B_norm * ctl.chi_m(bubble.R))
    )
    s = math.sqrt(2 * energy_fraction * allowed)
    return np.r_[q, s * math.cos(direction) / math.sqrt(UNI.m),
                 s * math.sin(direction) / math.sqrt(UNI.Iz)]


# -- maps and symbolic checks ------------------------------------------------------------------
def test_world_bubble_maps(rng):
    for _ in range(50):
        bubble = control.BubbleFrame(*rng.uniform(-3, 3, 2), rng.uniform(-4, 4), 0.2)
        q = np.r_[rng.uniform(-3, 3, 2), rng.uniform(-10, 10)]
        c = control.world_to_bubble(q, bubble)
        p = control.world_to_bubble_polar(q, bubble)
        assert -np.pi < c[2] <= np.pi and -np.pi < p[1] <= np.pi
        assert p[0] == pytest.approx(math.hypot(q[0] - bubble.x, q[1] - bubble.y))
        assert c[:2] == pytest.approx(p[0] * np.array([math.cos(p[1]), math.sin(p[1])]))
        assert math.cos(c[2]) == pytest.approx(math.cos(q[2] - bubble.angle))
        back = control.bubble_to_world(p, bubble)
        assert back[:2] == pytest.approx(q[:2])
        assert back[2] == pytest.approx(potentials.wrap_angle(q[2]))
    # the heading is measured from the bubble's X axis: a robot facing along it has theta = 0
    assert control.world_to_bubble([1, 1, 0.5], [1, 1, 0.5]) == pytest.approx([0, 0, 0])
    assert control.world_to_bubble_polar([1, 2, 0.5], [1, 1, 0.5])[1] == pytest.approx(
        np.pi / 2 - 0.5)
    with pytest.raises(SwitchpotError):
        control.BubbleFrame(0, 0, 0, 0.0)


@pytest.mark.parametrize("kind", ["A", "B"])
def test_law_matches_printed_polar_form(kind, rng):
    """(3.12): tau = -B (Kp lam/(lam+U)^2 S(p)^T dU/dp + Kd nu), B = rw/2 [[1, 1/bw], [1, -1/bw]],
    with the polar S(p)^T dU/dp; the general law (Cartesian, via compiled B and S) agrees."""
    ctl = _controller(kind)
    polar_grad = unicycle_potentials.polar_reduced_gradient(kind, TABLE.gamma)
    U_polar = unicycle_potentials.unicycle_potential(kind, TABLE.gamma, TABLE.lam)
    B = UNI.rw / 2 * np.array([[1, 1 / UNI.bw], [1, -1 / UNI.bw]])
    for _ in range(30):
        bubble = control.BubbleFrame(*rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), TABLE.R)
        p = np.r_[rng.uniform(0, 0.95) * TABLE.R, rng.uniform(-np.pi, np.pi, 2)]
        x = np.r_[control.bubble_to_world(p, bubble), rng.normal(0, 0.05), rng.normal(0, 0.2)]
        Kp = rng.uniform(0.01, 0.08)
        U = float(U_polar(p, bubble.R)[0])
        g = np.array(polar_grad(p, bubble.R)).ravel()
        alpha = float(ctl.damping(x[:3], bubble.vector()))
        expected = -B @ (Kp / (1 + U) ** 2 * g + alpha * math.sqrt(Kp) * x[3:])
        got = np.array(ctl.law(x, ctl.params(Kp, bubble))).ravel()
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("name", ["unicycle", "tricycle"])
def test_lyapunov_derivative_is_minus_kd_nu_squared(name, rng):
    """Vdot = dV/dx f(x, tau(x)) = -Kd |nu|^2 (2.28): checks the law, S, B and S^T M S together."""
    model = compiled_model(name)
    n = model.S.size1_in(0)
    if name == "unicycle":
        potential, alpha = unicycle_control.unicycle_bubble_potential("A"), 0.7
        theta_p = np.array([0.3, -0.2, 0.4, TABLE.R])
    else:
        potential, alpha = potentials.radial_bubble_potential(n), 0.05
        theta_p = np.array([0.3, -0.2, 0.5])
    law = control.potential_law(model, potential, alpha_hat=alpha)
    lyap = control.lyapunov_function(model, potential)
    x, p = ca.SX.sym("x", model.nx), ca.SX.sym("p", law.size1_in(1))
    Vdot = ca.Function("Vdot", [x, p], [ca.jtimes(lyap(x, p)[0], x,
                                                  model.dynamics(x, law(x, p)))])
    for _ in range(20):
        q = np.r_[theta_p[:2] + rng.uniform(-0.1, 0.1, 2), rng.uniform(-np.pi, np.pi),
                  rng.uniform(-0.5, 0.5, n - 3)]
        nu = rng.normal(0, 0.1, model.nx - n)
        Kp = rng.uniform(0.01, 0.1)
        got = float(Vdot(np.r_[q, nu], np.r_[Kp, theta_p]))
        assert got == pytest.approx(-alpha * math.sqrt(Kp) * nu @ nu, rel=1e-7, abs=1e-12)


def test_law_is_finite_at_the_bubble_centre_and_composable():
    for kind in ("A", "B"):
        ctl = _controller(kind)
        bubble = control.BubbleFrame(0.4, -0.3, 1.0, TABLE.R)
        x = np.r_[bubble.x, bubble.y, 2.0, 0.0, 0.0]
        tau = np.array(ctl.law(x, ctl.params(0.05, bubble))).ravel()
        assert np.all(np.isfinite(tau))
        if kind == "A":
            assert tau == pytest.approx(0, abs=1e-15)  # the centre is A's invariant set
        else:
            assert np.linalg.norm(tau) > 0  # B still turns the robot towards heading 0
        xs, ps = ca.SX.sym("x", 5), ca.SX.sym("p", 5)
        jac = ca.Function("J", [xs, ps], [ca.jacobian(ctl.law(xs, ps), xs)])
        assert isinstance(ctl.law(xs, ps), ca.SX)  # symbolic composition, no callbacks
        assert np.all(np.isfinite(np.array(jac(x, ctl.params(0.05, bubble)))))


def test_potential_law_errors():
    model = compiled_model("unicycle")
    no_B = dataclasses.replace(
        model, functions={k: v for k, v in model.functions.items() if k != "B"}
    )
    potential = unicycle_control.unicycle_bubble_potential("A")
    with pytest.raises(SingularInputMatrixError, match="underactuated"):
        control.potential_law(no_B, potential)
    q = ca.SX.sym("q", 2)
    with pytest.raises(SwitchpotError, match="q\\[3\\]"):
        control.potential_law(model, ca.Function("U", [q], [ca.sumsqr(q)]))
    with pytest.raises(SwitchpotError, match="'A' or 'B'"):
        unicycle_control.unicycle_bubble_potential("Z")


# -- closed loops: unicycle --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kind", "last", "p", "direction", "fraction"),
    [
        ("A", False, (0.15, 2.0, -2.5), 0.3, 0.8),
        ("A", False, (0.0, 0.0, 1.0), 1.2, 0.5),  # starts at the centre, moving
        ("B", False, (0.18, -1.0, 3.0), -2.0, 0.9),
        ("B", True, (0.02, 0.5, -0.7), 2.5, 0.9),  # the last bubble, R = delta Ri
    ],
)
def test_unicycle_closed_loop_certificates(kind, last, p, direction, fraction):
    ctl = _controller(kind)
    R = TABLE.R_last if last else TABLE.R
    bubble = control.BubbleFrame(1.0, -0.5, 0.7, R)
    x0 = _unicycle_state(ctl, bubble, np.array(p) * [R / TABLE.R, 1, 1], direction, fraction)
    interval = ctl.gain_interval(x0, bubble)
    assert interval.feasible
    params = ctl.params(interval.pick(0.9), bubble)
    X = np.array(_unicycle_rollout(kind)(x0, params))
    _certify(ctl.law, ctl.lyapunov, X, params, tau_max=TABLE.tau_max, U_KE_max=TABLE.U_KE_max,
             centre=np.array([bubble.x, bubble.y]), R=R)


def test_kp_interval_at_rest_at_the_centre_of_a_bubble():
    for kind in ("A", "B"):
        ctl = _controller(kind)
        bubble = control.BubbleFrame(2.0, 1.0, -0.3, TABLE.R)
        interval = ctl.gain_interval([2.0, 1.0, 0.4, 0.0, 0.0], bubble)
        assert interval.feasible and interval.lower == 0 < interval.upper
        assert interval.upper == pytest.approx(
            TABLE.tau_max / (ctl.B_norm * ctl.chi_m(TABLE.R)))


@seed(20051)
@settings(max_examples=30, deadline=None, database=None)
@given(
    kind=st.sampled_from(["A", "B"]),
    last=st.booleans(),
    eps=st.floats(0.0, 0.95),
    phi=st.floats(-math.pi, math.pi),
    theta=st.floats(-math.pi, math.pi),
    frame=st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi)),
    direction=st.floats(-math.pi, math.pi),
    energy_fraction=st.floats(0.0, 0.95),
    kp_fraction=st.floats(0.05, 0.95),
)
def test_unicycle_closed_loop_certificates_random(
    kind, last, eps, phi, theta, frame, direction, energy_fraction, kp_fraction
):
    """Random states satisfying (2.24) (and (2.34), (2.46)), Kp anywhere in the interval."""
    ctl = _controller(kind)
    R = TABLE.R_last if last else TABLE.R
    bubble = control.BubbleFrame(*frame, R)
    x0 = _unicycle_state(ctl, bubble, np.array([eps * R, phi, theta]), direction,
                         energy_fraction)
    interval = ctl.gain_interval(x0, bubble)
    assert interval.feasible
    Kp = interval.pick(kp_fraction)
    _, U_sigma0, U_KE0 = (float(v) for v in ctl.lyapunov(x0, ctl.params(Kp, bubble)))
    assert Kp * (1 - U_sigma0) > U_KE0  # (2.24)
    params = ctl.params(Kp, bubble)
    X = np.array(_unicycle_rollout(kind)(x0, params))
    _certify(ctl.law, ctl.lyapunov, X, params, tau_max=TABLE.tau_max, U_KE_max=TABLE.U_KE_max,
             centre=np.array(frame[:2]), R=R)


def test_infeasible_request_names_the_binding_constraint():
    ctl = _controller("B")
    bubble = control.BubbleFrame(0.0, 0.0, 0.0, TABLE.R)
    fast = np.array([0.05, 0.0, 0.0, 0.2, 0.0])  # U_KE = 0.364 J > U_KE_max = 0.136 J
    interval = ctl.gain_interval(fast, bubble)
    assert not interval.feasible and interval.binding == "(2.34) kinetic energy"
    with pytest.raises(InfeasibleGainError, match=r"\(2\.34\) kinetic energy fails"):
        interval.require()
    # slow enough for (2.34) but not for the torque bound (2.46)
    medium = np.array([0.15, 0.0, 0.0, 0.08, 0.0])  # U_KE = 0.058 J, U_Sigma = 0.36
    with pytest.raises(InfeasibleGainError, match=r"\(2\.46\) torque fails"):
        ctl.gain_interval(medium, bubble).pick()
    outside = np.array([0.25, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InfeasibleGainError, match=r"\(2\.24\) containment"):
        ctl.gain_interval(outside, bubble).require()


# -- kinematic controller (3.26)-(3.29) --------------------------------------------------------
@pytest.mark.parametrize("kind", ["A", "B"])
def test_kinematic_controller_speed_limits(kind, rng):
    model = compiled_model("unicycle")
    law = unicycle_control.unicycle_kinematic_law(kind, TABLE, model)
    sup = gains.unicycle_speed_suprema(kind)
    v_m, w_m = 0.1, 0.5
    kv, kw = gains.kinematic_gains(v_m, w_m, sup.v_s, sup.w_s)
    q, p = ca.SX.sym("q", 3), ca.SX.sym("p", 6)
    U_sigma = ca.Function("Us", [q, p], [potentials.analytical_switch(
        unicycle_control.unicycle_bubble_potential(kind)(q, p[2:]), TABLE.lam)])
    qdot = ca.Function("f", [q, p], [model.S(q) @ law(q, p)])
    dt = 0.02
    k1 = qdot(q, p)
    k2 = qdot(q + dt / 2 * k1, p)
    k3 = qdot(q + dt / 2 * k2, p)
    k4 = qdot(q + dt * k3, p)
    step = ca.Function("s", [q, p], [q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)]).mapaccum(500)
    for _ in range(5):
        bubble = control.BubbleFrame(*rng.uniform(-1, 1, 2), rng.uniform(-3, 3), TABLE.R)
        q0 = control.bubble_to_world(
            np.r_[rng.uniform(0, 0.97) * TABLE.R, rng.uniform(-np.pi, np.pi, 2)], bubble)
        params = np.r_[kv, kw, bubble.vector()]
        Q = np.c_[q0, np.array(step(q0, params))]
        nu = np.array(law.map(Q.shape[1])(Q, params))
        assert np.abs(nu[0]).max() <= v_m * (1 + 1e-9)
        assert np.abs(nu[1]).max() <= w_m * (1 + 1e-9)
        V = np.array(U_sigma.map(Q.shape[1])(Q, params)).ravel()
        assert np.diff(V).max() <= 1e-9 and V.max() < 1


# -- the general law on the tricycle -----------------------------------------------------------
# Its certified closed loops, with the steering barrier that keeps beta in the range mu and |B|_m
# are computed over, are in tests/switchpot/test_navigation_vehicles.py (a radial potential alone
# does not bound beta: with the steering servo of the current tricycle it drifted to 2.55 rad).
