"""The navigator of any planar vehicle (switchpot.navigation) on the tricycle: its layout read from
the model, its potentials against an independent formula, chi_m against a brute-force search up to
the steering barrier, certified closed loops at the edge of the gain interval, and the maze end to
end (tests/test_cli_vehicles.py); the unicycle as one instance of the same code."""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np
import pytest

from switchpot import bounds, control
from switchpot.errors import LayoutError, SingularInputMatrixError
from switchpot.models.layout import planar_layout
from switchpot.navigation import Navigator, planar_vehicle
from switchpot.navigation.controller import (
    EXTRA_EDGE,
    _parametrisation,
    bubble_chi_m,
    bubble_controller,
)
from switchpot.navigation.potentials import bubble_potential, centred_potential
from switchpot.navigation.vehicle import VehicleLayout
from switchpot.vehicles.tricycle import TRICYCLE_CONTROL, TRICYCLE_LAYOUT
from tests.conftest import compiled_model

P = TRICYCLE_CONTROL
R = P.R  # free radius of the travelling bubble [m]


@functools.cache
def _tricycle():
    return planar_vehicle(compiled_model("tricycle"), **TRICYCLE_LAYOUT)


# -- the layout ---------------------------------------------------------------------------------
def test_layout_is_read_from_the_coordinates_names():
    uni = planar_layout(("xc", "yc", "theta", "v", "thetadot"), 3)
    assert (uni.position, uni.heading, uni.others, uni.is_pose) == ((0, 1), 2, (), True)
    tri = planar_layout(("x", "y", "theta", "beta", "v", "betadot"), 4)
    assert (tri.position, tri.heading, tri.other_names) == ((0, 1), 2, ("beta",))
    given = planar_layout(("a", "px", "py", "psi", "u1", "u2"), 4, position=("px", "py"),
                          heading="psi")
    assert (given.position, given.heading, given.other_names) == ((1, 2), 3, ("a",))


@pytest.mark.parametrize(
    "names, kwargs, message",
    [
        (("p", "q", "theta", "v", "w"), {}, "no position coordinates found"),
        (("x", "y", "psi", "v", "w"), {}, "no heading coordinate found"),
        (("x", "y", "theta", "v", "w"), {"heading": "phi"}, "is not a coordinate"),
        (("x", "y", "theta", "v", "w"), {"position": ("x", "x")}, "three different"),
    ],
)
def test_a_layout_that_cannot_be_found_is_refused_with_the_remedy(names, kwargs, message):
    with pytest.raises(LayoutError, match=message):
        planar_layout(names, 3, **kwargs)


def test_the_tricycle_is_seen_at_its_steered_wheel():
    tri = _tricycle()
    model = tri.model
    l, Ri = (float(model.parameter_values[model.parameter_names.index(k)]) for k in ("l", "Ri"))
    assert tri.steering == (3,), "beta is read from S(q) as the coordinate the heading rate uses"
    assert (tri.offset, tri.radius, tri.spread, tri.free) == (l, Ri, (1.3,), 0.6)
    x = np.array([0.3, -0.2, 0.7, 0.25, 0.4, -0.3])
    np.testing.assert_allclose(tri.position(x), [0.3 + l * math.cos(0.7), -0.2 + l * math.sin(0.7)])
    assert tri.heading(x) == pytest.approx(0.95)
    # the steered heading's rate: v tan(beta) / l + betadot
    assert tri.heading_rate(x) == pytest.approx(0.4 * math.tan(0.25) / l - 0.3, rel=1e-12)
    # a pose is the reference point's: the state puts the rear axle l behind it
    state = tri.state([1.0, 2.0, 0.5])
    np.testing.assert_allclose(tri.position(state), [1.0, 2.0], atol=1e-15)
    assert state[3] == 0.0 and not state[4:].any()


def test_models_that_cannot_be_navigated_are_refused():
    with pytest.raises(SingularInputMatrixError, match="two-time-scale design"):
        planar_vehicle(compiled_model("wheeled_pendulum"))
    with pytest.raises(LayoutError, match="not among the coordinates"):
        planar_vehicle(compiled_model("tricycle"), rest={"phi": 0.0})
    with pytest.raises(LayoutError, match="not a parameter"):
        planar_vehicle(compiled_model("tricycle"), offset="wheelbase")
    with pytest.raises(LayoutError, match="rest_weight"):
        VehicleLayout(rest_weight=-1.0)


# -- the potentials -----------------------------------------------------------------------------
def _reference_potential(kind: str, q: np.ndarray, bubble: np.ndarray, tri) -> float:
    """(3.15) facing the centre / (3.19) with a smooth heading term, at the steered wheel, plus
    the steering barrier, from their formulas (numpy, polar form: independent of the CasADi
    code)."""
    x0, y0, angle, Rb = bubble
    l = tri.offset
    px, py = q[0] + l * math.cos(q[2]), q[1] + l * math.sin(q[2])
    dx, dy = px - x0, py - y0
    X = math.cos(angle) * dx + math.sin(angle) * dy
    Y = -math.sin(angle) * dx + math.cos(angle) * dy
    th = math.remainder(q[2] + q[3] - angle, 2 * math.pi)
    rho, phi = math.hypot(X, Y), math.atan2(Y, X)
    eps2 = (rho / Rb) ** 2
    U = eps2 / (1 - eps2)
    if kind == "A":  # gamma eps^2 cos^2((th - phi)/2): lowest facing the centre
        U += P.gamma * eps2 * math.cos((th - phi) / 2) ** 2
    else:  # smooth: gamma sin^2(th / 2), not (3.19)'s kinked sin^2(th / 4)
        U += P.gamma * math.sin(th / 2) ** 2
    e2 = (q[3] / tri.spread[0]) ** 2
    s = max(e2 - tri.free**2, 0.0) / (1 - tri.free**2)
    return U + tri.rest_weight * s**3 / (1 - e2)


@pytest.mark.parametrize("kind", ["A", "B"])
def test_tricycle_potentials_equal_their_formulas(kind, rng):
    tri = _tricycle()
    U = bubble_potential(kind, tri, P.gamma)
    for _ in range(40):
        bubble = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi), R]
        # the reference point anywhere in the bubble, the steering anywhere in its barrier
        eps, phi, theta = rng.uniform(0, 0.97), rng.uniform(-math.pi, math.pi), rng.normal()
        beta = rng.uniform(-0.97, 0.97) * 1.3
        point = bubble[:2] + R * eps * np.array([math.cos(phi), math.sin(phi)])
        q = np.r_[point - tri.offset * np.array([math.cos(theta), math.sin(theta)]), theta, beta]
        assert float(U(q, bubble)) == pytest.approx(
            _reference_potential(kind, q, bubble, tri), rel=1e-10, abs=1e-12
        )


# -- chi_m, up to the steering barrier ----------------------------------------------------------
@pytest.mark.parametrize("kind", ["A", "B"])
def test_tricycle_chi_m_bounds_chi_everywhere_up_to_the_barriers(kind, rng):
    tri = _tricycle()
    best = bubble_chi_m(kind, tri, P, R)
    mu = bounds.mu(tri.model, _samples(tri))
    chi = bounds.chi_function(
        tri.model, centred_potential(kind, tri, P.gamma), lam=P.lam,
        alpha_hat_m=P.alpha_hat_m(kind), mu=mu,
    )
    polar = _parametrisation(tri, R)
    z = np.column_stack([
        np.r_[rng.uniform(0, 0.99, 3000), np.full(200, 0.99), rng.uniform(0, 0.99, 200)],
        rng.uniform(-np.pi, np.pi, 3400),
        rng.uniform(-np.pi, np.pi, 3400),
        np.r_[rng.uniform(-1, 1, 3000), rng.uniform(-1, 1, 200), np.full(200, EXTRA_EDGE)],
    ])
    Q = np.array(polar.map(z.shape[0])(z.T))
    values = np.array(chi.map(z.shape[0])(Q, np.full((1, z.shape[0]), R))[0]).ravel()
    assert np.isfinite(values).all()
    assert values.max() <= best.value * (1 + 1e-9)
    # and it is attained: the bound is the maximum, not a loose one
    at = np.array(polar(best.argmax))
    assert float(chi(at, R)[0]) == pytest.approx(best.value, rel=1e-9)
    assert values.max() > 0.9 * best.value


def _samples(tri) -> np.ndarray:
    from switchpot.navigation.controller import configuration_samples

    return configuration_samples(tri, np.linspace(-np.pi, np.pi, 9))


# -- closed loops at the edges of the certified interval ----------------------------------------
@functools.cache
def _loop(kind: str):
    tri = _tricycle()
    ctl = bubble_controller(kind, tri, P)
    f = control.closed_loop_dynamics(tri.model, ctl.law)
    x, th = ca.SX.sym("x", 6), ca.SX.sym("th", 5)
    dt = 0.01
    k1 = f(x, th)
    k2 = f(x + dt / 2 * k1, th)
    k3 = f(x + dt / 2 * k2, th)
    k4 = f(x + dt * k3, th)
    step = ca.Function("step", [x, th], [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    x0, p = ca.MX.sym("x0", 6), ca.MX.sym("p", 5)
    rollout = ca.Function("rollout", [x0, p], [ca.horzcat(x0, step.mapaccum(1500)(x0, p))])
    return ctl, rollout


@pytest.mark.parametrize("kind", ["A", "B"])
def test_tricycle_closed_loop_holds_every_bound_at_the_edges_of_the_gain_interval(kind, rng):
    """Random states in a bubble, moving, with Kp at either end of the certified interval: torque,
    kinetic energy, containment of the steered wheel, the steering barrier and V's decrease hold
    for 15 s."""
    ctl, rollout = _loop(kind)
    tri = ctl.vehicle
    worst = {"torque": 0.0, "eps": 0.0}
    feasible = 0
    for trial in range(10):
        bubble = control.BubbleFrame(*rng.uniform(-1, 1, 2), rng.uniform(-3, 3), R)
        eps, phi, theta = rng.uniform(0, 0.8), rng.uniform(-np.pi, np.pi), rng.normal()
        point = np.array([bubble.x, bubble.y]) + R * eps * np.array([math.cos(phi), math.sin(phi)])
        beta = rng.uniform(-0.9, 0.9)
        q = np.r_[point - tri.offset * np.array([math.cos(theta), math.sin(theta)]), theta, beta]
        M = np.array(tri.model.STMS(q))
        d = rng.normal(size=2)
        # up to what containment (2.24) allows at the largest torque-certified gain (2.46)
        U_sigma0 = float(ctl.lyapunov(np.r_[q, 0, 0], ctl.params(0.0, bubble))[1])
        energy = rng.uniform(0.05, 0.95) * (1 - U_sigma0) * P.tau_max / (ctl.B_norm * ctl.chi_m(R))
        nu = np.linalg.solve(np.linalg.cholesky(M).T, d / np.linalg.norm(d) * math.sqrt(2 * energy))
        x0 = np.r_[q, nu]
        found = ctl.gain_interval(x0, bubble)
        if not found.feasible:
            continue
        feasible += 1
        Kp = found.lower + (found.upper - found.lower) * (0.999 if trial % 2 else 0.001)
        params = ctl.params(Kp, bubble)
        X = np.array(rollout(x0, params))
        n = X.shape[1]
        tau = np.array(ctl.law.map(n)(X, params))
        V, U_sigma, U_KE = (np.array(v).ravel() for v in ctl.lyapunov.map(n)(X, params))
        points = tri.position(X.T)
        rho = np.hypot(points[:, 0] - bubble.x, points[:, 1] - bubble.y)
        assert np.isfinite(X).all()
        assert np.linalg.norm(tau, axis=0).max() <= P.tau_max
        assert U_KE.max() <= P.U_KE_max
        assert rho.max() < R and U_sigma.max() < 1
        assert np.abs(X[3]).max() < tri.spread[0], "the steering barrier held"
        assert np.diff(V).max() <= 1e-9 * V[0]
        worst["torque"] = max(worst["torque"], np.linalg.norm(tau, axis=0).max() / P.tau_max)
        worst["eps"] = max(worst["eps"], rho.max() / R)
    assert feasible >= 8
    assert worst["eps"] > 0.9, "the runs must come near the bubble's edge"


# -- end to end ---------------------------------------------------------------------------------
def test_the_unicycle_is_one_instance_of_the_generic_navigator():
    """Bit for bit on the two-rooms example (the maze's 237.0 s / 195 switches are pinned in
    tests/switchpot/test_switching.py)."""
    from switchpot import examples
    from switchpot.scenario import load_scenario
    from switchpot.vehicles.unicycle import UnicycleNavigator

    scenario = load_scenario(examples.path("two_rooms"))
    model = compiled_model("unicycle")
    generic = Navigator(planar_vehicle(model), scenario.scene, scenario.control, scenario.settings)
    own = UnicycleNavigator(model, scenario.scene, scenario.control, scenario.settings)
    a, b = generic.run(scenario.start, scenario.goal), own.run(scenario.start, scenario.goal)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.certificate.as_dict() == b.certificate.as_dict() and a.certificate.holds
