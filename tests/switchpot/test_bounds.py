"""Bounded potentials and gain bounds (SPEC sections 2-3): the switch, finite gradients at the
bubble centre, chi_m of Fig. 3.2, the speed suprema of Table 3.2, mu and |B|_m, the Kp interval
and its feasibility tests, with the errors they raise."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from switchpot import bounds, potentials
from switchpot.errors import InfeasibleGainError, InvalidParameterError, SwitchpotError
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from switchpot.vehicles.unicycle import gains
from switchpot.vehicles.unicycle import potentials as unicycle_potentials
from tests.conftest import compiled_model

TABLE = gains.UNICYCLE_CONTROL_TABLE_3_1
UNI = UNICYCLE_TABLE_3_1


# -- the analytical switch and the potentials --------------------------------------------------
def test_analytical_switch_and_slope():
    x = np.array([0.0, 0.5, 1.0, 10.0, 1e9])
    for lam in (0.3, 1.0, 4.0):
        h = potentials.analytical_switch(x, lam)
        assert h[0] == 0 and np.all(np.diff(h) > 0) and np.all(h < 1) and h[-1] > 1 - 1e-8
        step = 1e-6
        fd = (potentials.analytical_switch(x[:4] + step, lam)
              - potentials.analytical_switch(x[:4] - step, lam)) / (2 * step)
        assert np.allclose(potentials.analytical_switch_slope(x[:4], lam), fd, rtol=1e-6)
    s = ca.SX.sym("s")
    assert float(ca.Function("h", [s], [potentials.analytical_switch(s, 2.0)])(2.0)) == 0.5


def test_wrap_angle_half_open_interval():
    angles = np.array([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.1, 2 * np.pi + 0.1, -0.1])
    expected = np.array([np.pi, np.pi, np.pi, np.pi, 0.1, 0.1, -0.1])
    assert np.allclose(potentials.wrap_angle(angles), expected)
    a = ca.SX.sym("a")
    f = ca.Function("w", [a], [potentials.wrap_angle(a), ca.gradient(potentials.wrap_angle(a), a)])
    for angle, want in zip(angles, expected, strict=True):
        w, dw = f(angle)
        assert float(w) == pytest.approx(want) and float(dw) == 1.0


def _literal_polar(kind: str, p: np.ndarray, R: float, gamma: float) -> float:
    """(3.15), (3.19) as printed, in polar coordinates."""
    eps = p[0] / R
    radial = eps**2 / (1 - eps**2)
    if kind == "A":
        return radial + gamma * eps**2 * math.sin((p[2] - p[1]) / 2) ** 2
    return radial + gamma * math.sin(p[2] / 4) ** 2


@pytest.mark.parametrize("kind", ["A", "B"])
def test_cartesian_potentials_equal_the_printed_polar_ones(kind, rng):
    U = unicycle_potentials.unicycle_potential(kind, gamma=10.0, lam=1.0)
    R = TABLE.R
    for _ in range(50):
        p = np.array([rng.uniform(0, 0.99 * R), rng.uniform(-np.pi, np.pi),
                      rng.uniform(-np.pi, np.pi)])
        U_inf, U_sigma = (float(v) for v in U(p, R))
        assert U_inf == pytest.approx(_literal_polar(kind, p, R, 10.0), rel=1e-12, abs=1e-14)
        assert U_sigma == pytest.approx(U_inf / (1 + U_inf), rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("kind", ["A", "B"])
def test_polar_reduced_gradient_matches_s_of_p(kind, rng):
    """S(p)^T dU/dp with the polar S(p) of (3.3) (rho > 0) equals the Cartesian evaluation."""
    p, R = ca.SX.sym("p", 3), ca.SX.sym("R")
    U = unicycle_potentials.unicycle_potential(kind)(p, R)[0]
    literal = ca.Function(
        "lit", [p, R], [unicycle_potentials.polar_null_space(p).T @ ca.gradient(U, p)]
    )
    safe = unicycle_potentials.polar_reduced_gradient(kind)
    for _ in range(50):
        pk = np.array([rng.uniform(0.01, 0.99) * TABLE.R, rng.uniform(-np.pi, np.pi),
                       rng.uniform(-np.pi, np.pi)])
        assert np.allclose(np.array(literal(pk, TABLE.R)), np.array(safe(pk, TABLE.R)),
                           rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("kind", ["A", "B"])
def test_gradients_finite_at_the_bubble_centre(kind):
    """Controller A is built for rho = 0: its gradient (and B's) must be finite there."""
    c, R = ca.SX.sym("c", 3), ca.SX.sym("R")
    f = unicycle_potentials.unicycle_potential_cartesian(kind)
    grad = ca.Function("g", [c, R], [ca.gradient(f(c, R)[0], c), f(c, R)[2]])
    p = ca.SX.sym("p", 3)
    polar = unicycle_potentials.unicycle_potential(kind)
    pgrad = ca.Function("pg", [p, R], [ca.gradient(polar(p, R)[0], p)])
    rg = unicycle_potentials.polar_reduced_gradient(kind)
    for theta in np.linspace(-np.pi, np.pi, 13):
        g, red = (np.array(v).ravel() for v in grad([0, 0, theta], TABLE.R))
        assert np.all(np.isfinite(g)) and np.all(np.isfinite(red))
        assert np.all(np.isfinite(np.array(pgrad([0, 0.3, theta], TABLE.R))))
        assert np.allclose(np.array(rg([0, 0.3, theta], TABLE.R)).ravel(), red)
        if kind == "A":
            assert np.allclose(g, 0)  # the centre is A's minimum for every heading
        else:
            heading = potentials.wrap_angle(theta)  # B is 4 pi-periodic: theta is wrapped
            assert np.allclose(g[:2], 0)
            assert g[2] == pytest.approx(10 / 4 * math.sin(heading / 2))


def test_radial_bubble_potential():
    U = potentials.radial_bubble_potential(4, (0, 1))
    q, b = ca.SX.sym("q", 4), ca.SX.sym("b", 3)
    g = ca.Function("g", [q, b], [ca.gradient(U(q, b), q)])
    assert float(U([1.0, 2.0, 0.3, 0.1], [1.0, 2.0, 0.5])) == 0
    assert np.allclose(np.array(g([1.0, 2.0, 0.3, 0.1], [1.0, 2.0, 0.5])), 0)
    assert float(U([1.3, 2.4, 0.0, 0.0], [1.0, 2.0, 1.0])) == pytest.approx(0.25 / 0.75)
    with pytest.raises(SwitchpotError, match="position_indices"):
        potentials.radial_bubble_potential(2, (0, 2))


def test_unknown_potential_kind():
    with pytest.raises(SwitchpotError, match="'A'"):
        unicycle_potentials.unicycle_potential("C")


# -- parameters -------------------------------------------------------------------------------
def test_table_3_1_parameters():
    assert TABLE.Ri == UNI.Ri == 0.203
    assert TABLE.Ro == pytest.approx(2 * 0.203) and TABLE.R == pytest.approx(0.203)
    assert TABLE.R_last == pytest.approx(0.125 * 0.203)
    assert TABLE.alpha_hat_m("A") == 10.0 and TABLE.alpha_hat_m("B") == 10.1
    c = ca.SX.sym("c", 3)
    for kind, at_peak in (("A", [0.0, 0.0, 1.0]), ("B", [0.0, 0.1, 0.0])):
        f = ca.Function("a", [c], [TABLE.alpha_hat(kind, c, TABLE.R)])
        assert float(f(at_peak)) == pytest.approx(TABLE.alpha_hat_m(kind))
        values = np.array(f.map(200)(np.random.default_rng(0).uniform(-0.2, 0.2, (3, 200))))
        assert np.all(values > 0) and np.all(values <= TABLE.alpha_hat_m(kind) + 1e-12)
    f = ca.Function("a", [c], [TABLE.alpha_hat("B", c, TABLE.R), ca.gradient(
        TABLE.alpha_hat("B", c, TABLE.R), c)])
    assert np.all(np.isfinite(np.array(f([0.0, 0.0, 0.2])[1])))  # guarded phi at the centre
    with pytest.raises(dataclasses.FrozenInstanceError):
        TABLE.gamma = 3.0  # type: ignore[misc]
    with pytest.raises(InvalidParameterError, match="alpha_hat_m_A"):
        gains.UnicycleControlParameters(alpha_hat_m_A=5.0)
    with pytest.raises(InvalidParameterError, match="sigma_o"):
        gains.UnicycleControlParameters(sigma_o=1.0)


def test_mu_and_B_norm_of_the_unicycle():
    model = compiled_model("unicycle")
    Q = np.random.default_rng(3).uniform(-1, 1, (20, 3))
    assert bounds.mu(model, Q) == pytest.approx(min(UNI.m, UNI.Iz) / 2)
    expected = max(UNI.rw / math.sqrt(2), UNI.rw / (math.sqrt(2) * UNI.bw))
    assert bounds.B_norm_m(model, Q) == pytest.approx(expected)


# -- chi_m (Fig. 3.2) --------------------------------------------------------------------------
CHI_M_CASES = [("A", None, 30.74), ("B", None, 24.80), ("B", "last", 82.04)]


@pytest.mark.parametrize(("kind", "bubble", "expected"), CHI_M_CASES)
def test_chi_m_fig_3_2(kind, bubble, expected):
    R = TABLE.R_last if bubble == "last" else TABLE.R
    result = gains.unicycle_chi_m(kind, R=R)
    assert result.value == pytest.approx(expected, abs=0.05)
    assert result.grid_value <= result.value + 1e-12
    # the maximum is interior: the closed bubble (eps -> 1) gives the same chi_m
    assert gains.unicycle_chi_m(kind, R=R, eps_max=1 - 1e-9).value == pytest.approx(
        result.value, rel=1e-9)


def test_chi_m_by_brute_force_controller_a():
    """Independent check of the maximiser: dense numpy grid of the closed-form (2.41)-(2.45)."""
    gamma, R, mu_ = 10.0, TABLE.R, UNI.Iz / 2
    e = np.linspace(0, 0.99, 600)[:, None]
    psi = np.linspace(-np.pi, np.pi, 721)[None, :]
    s2 = (1 - np.cos(psi)) / 2
    U = e**2 / (1 - e**2) + gamma * e**2 * s2
    a = (np.cos(psi) * (2 * e / (1 - e**2) ** 2 + 2 * gamma * e * s2)
         - gamma * e * np.sin(psi) ** 2 / 2) / R
    b = gamma * e**2 * np.sin(psi) / 2
    chi = np.hypot(a, b) / (1 + U) ** 2 + 10 * np.sqrt(1 - U / (1 + U)) / math.sqrt(mu_)
    assert chi.max() <= gains.unicycle_chi_m("A").value + 1e-9
    assert chi.max() == pytest.approx(gains.unicycle_chi_m("A").value, abs=1e-3)


def test_maximise_rejects_non_finite_objective():
    z = ca.SX.sym("z")
    with pytest.raises(SwitchpotError, match="not finite"):
        bounds.maximise(ca.Function("f", [z], [1 / z]), [0.0], [1.0], grid=5)


# -- kinematic speed suprema (Table 3.2) -------------------------------------------------------
@pytest.mark.parametrize(
    ("kind", "v_s", "w_s"), [("A", 10.65178, 0.306647), ("B", 9.75369, 0.504752)]
)
def test_speed_suprema_table_3_2(kind, v_s, w_s):
    result = gains.unicycle_speed_suprema(kind)
    assert result.v_s == pytest.approx(v_s, rel=1e-3)
    assert result.w_s == pytest.approx(w_s, rel=1e-3)


def test_true_speed_suprema_over_the_open_bubble():
    """B's v_s is 2 eps_max / R, so its supremum over eps < 1 is 2/R (not attained); the other
    three are interior maxima and do not move."""
    R = TABLE.R
    b99 = gains.unicycle_speed_suprema("B")
    assert b99.v_s == pytest.approx(2 * 0.99 / R, rel=1e-9)
    b1 = gains.unicycle_speed_suprema("B", eps_max=1 - 1e-9)
    assert b1.v_s == pytest.approx(2 / R, rel=1e-8) and b1.v_s < 2 / R
    assert b1.w_s == pytest.approx(b99.w_s, rel=1e-9)
    a99, a1 = gains.unicycle_speed_suprema("A"), gains.unicycle_speed_suprema(
        "A", eps_max=1 - 1e-9)
    assert a1.v_s == pytest.approx(a99.v_s, rel=1e-9)
    assert a1.w_s == pytest.approx(a99.w_s, rel=1e-9)
    assert a1.v_s == pytest.approx(10.65814, rel=1e-6)
    assert a1.w_s == pytest.approx(0.306738, rel=1e-5)
    assert b1.w_s == pytest.approx(0.505052, rel=1e-5)


def test_kinematic_gains():
    kv, kw = gains.kinematic_gains(0.2, 0.5, 10.0, 0.25)
    assert (kv, kw) == pytest.approx((0.02, 2.0))
    with pytest.raises(SwitchpotError):
        gains.kinematic_gains(0.2, 0.0, 10.0, 0.25)


def test_kinetic_energy_speed_limits():
    """SPEC section 3: U_KE_max = 0.13644 J allows v <= 0.122 m/s and thetadot <= 48 deg/s."""
    v_max, w_max = bounds.kinetic_energy_speed_limits(TABLE.U_KE_max, np.diag([UNI.m, UNI.Iz]))
    assert v_max == pytest.approx(0.122, abs=5e-4)
    assert math.degrees(w_max) == pytest.approx(48, abs=0.5)


# -- the Kp interval and feasibility -----------------------------------------------------------
def _interval(
    U_sigma0: float, U_KE0: float, kind: str = "B", U_KE_max: float = TABLE.U_KE_max
) -> bounds.GainInterval:
    model = compiled_model("unicycle")
    return bounds.gain_interval(
        U_sigma0, U_KE0, U_KE_max=U_KE_max, tau_max=TABLE.tau_max,
        B_norm=bounds.B_norm_m(model, np.zeros(3)), chi_m=gains.unicycle_chi_m(kind).value,
    )


def test_kp_interval_at_rest_at_the_centre_is_non_empty():
    gi = _interval(0.0, 0.0)
    assert gi.feasible and gi.lower == 0 and gi.upper_kinetic == math.inf
    B = bounds.B_norm_m(compiled_model("unicycle"), np.zeros(3))
    assert gi.upper == pytest.approx(TABLE.tau_max / (B * 24.80), rel=1e-3)
    assert gi.binding == "(2.46) torque"
    assert gi.lower < gi.pick(0.5) < gi.upper
    assert bounds.kinetic_energy_feasible(0.0, 0.0, TABLE.U_KE_max)
    assert bounds.torque_feasible(0.0, 0.0, TABLE.tau_max, B, 24.8)


def test_table_3_1_kinetic_energy_bound_never_binds(rng):
    """With Table 3.1, U_KE_max = 0.136 J exceeds tau_max/(|B|_m chi_m) = 0.079 J (B), so
    whenever (2.46) holds, (2.33)'s upper end lies above the torque one: torque always binds."""
    for _ in range(200):
        U_sigma0 = rng.uniform(0, 0.99)
        gi = _interval(U_sigma0, rng.uniform(0, 1) * 0.0786 * (1 - U_sigma0))
        assert gi.feasible and gi.binding == "(2.46) torque"


def test_kp_interval_kinetic_energy_binding():
    # with a lower energy bound, near the wall (2.33) is the tighter upper end
    gi = _interval(0.9, 0.002, U_KE_max=0.05)
    assert gi.feasible and gi.binding == "(2.34) kinetic energy"
    assert gi.upper == pytest.approx((0.05 - 0.002) / 0.9)
    gi = _interval(0.9, 0.006, U_KE_max=0.05)  # 0.006 / 0.1 = 0.06 J > 0.05 J, torque fine
    assert not gi.feasible and gi.binding == "(2.34) kinetic energy"
    assert bounds.torque_feasible(0.9, 0.006, TABLE.tau_max, 0.359, 24.81)


def test_infeasible_kinetic_energy_raises_naming_2_34():
    gi = _interval(0.2, 0.14)  # U_KE0 > U_KE_max: no gain can help
    assert not gi.feasible and gi.binding == "(2.34) kinetic energy"
    assert not bounds.kinetic_energy_feasible(0.2, 0.14, TABLE.U_KE_max)
    with pytest.raises(InfeasibleGainError, match=r"\(2\.34\) kinetic energy fails"):
        gi.require()
    with pytest.raises(InfeasibleGainError, match="brake"):
        gi.pick()


def test_infeasible_torque_raises_naming_2_46():
    gi = _interval(0.5, 0.05)  # 0.05/0.5 = 0.1 J < U_KE_max but > tau_max/(|B| chi_m) = 0.0786
    assert not gi.feasible and gi.binding == "(2.46) torque"
    with pytest.raises(InfeasibleGainError, match=r"\(2\.46\) torque"):
        gi.require()
    assert isinstance(InfeasibleGainError("x"), SwitchpotError)


def test_outside_the_bubble_is_infeasible():
    gi = _interval(1.0, 0.0)
    assert not gi.feasible and gi.binding == "(2.24) containment"
    with pytest.raises(InfeasibleGainError, match="not inside"):
        gi.require()


def test_damping_gain():
    assert bounds.damping_gain(2.0, 0.25) == 1.0
    k = ca.SX.sym("k")
    assert float(ca.Function("kd", [k], [bounds.damping_gain(2.0, k)])(0.25)) == 1.0


@pytest.mark.parametrize("side", [-1, 1])
def test_kp_interval_flips_exactly_at_the_edges_of_2_34_and_2_46(side, rng):
    """A state at ``1 -+ 1e-9`` of each boundary: (2.34) ``U_KE0 / (1 - U_Sigma0) < U_KE_max``
    and (2.46) ``U_KE0 / (1 - U_Sigma0) < tau_max / (|B|_m chi_m)`` decide feasibility there and
    nowhere else (an interval loosened or tightened by 10 % would flip the verdict), and the
    ends are the printed formulas to the last digits."""
    B, chi = 0.359, 24.8
    torque_edge = TABLE.tau_max / (B * chi)
    for _ in range(20):
        U_sigma0 = rng.uniform(0.01, 0.95)
        for edge, U_KE_max, binding in (
            (torque_edge, TABLE.U_KE_max, "(2.46) torque"),  # torque binds (0.079 < 0.136 J)
            (0.05, 0.05, "(2.34) kinetic energy"),  # a low energy bound binds instead
        ):
            U_KE0 = edge * (1 - U_sigma0) * (1 + side * 1e-9)
            gi = bounds.gain_interval(
                U_sigma0, U_KE0, U_KE_max=U_KE_max, tau_max=TABLE.tau_max, B_norm=B, chi_m=chi
            )
            assert gi.feasible == (side < 0), (U_sigma0, binding)
            assert gi.lower == pytest.approx(U_KE0 / (1 - U_sigma0), rel=1e-14)
            assert gi.upper_torque == pytest.approx(torque_edge, rel=1e-14)
            assert gi.upper_kinetic == pytest.approx((U_KE_max - U_KE0) / U_sigma0, rel=1e-14)
            if not gi.feasible:
                assert gi.binding == binding


@pytest.mark.parametrize("side", [-1, 1])
def test_the_gain_at_each_end_of_the_interval_meets_2_24_and_2_33_from_inside_only(side, rng):
    """Gains a hair inside the interval (``pick(1e-9)``, ``pick(1 - 1e-9)``) satisfy (2.24)
    ``Kp (1 - U_Sigma0) > U_KE0`` and (2.33) ``Kp U_Sigma0 + U_KE0 < U_KE_max``; the same gains
    moved ``1e-9`` past the end they sit at break that condition (the ends are the conditions'
    own boundaries, not values near them)."""
    B, chi = 0.359, 24.8
    checked = 0
    for _ in range(50):
        U_sigma0 = rng.uniform(0.05, 0.9)
        U_KE_max = rng.uniform(0.01, 0.06)  # low enough that (2.33) sets the upper end
        U_KE0 = rng.uniform(0, 0.5) * U_KE_max * (1 - U_sigma0)
        gi = bounds.gain_interval(
            U_sigma0, U_KE0, U_KE_max=U_KE_max, tau_max=TABLE.tau_max, B_norm=B, chi_m=chi
        )
        assert gi.feasible
        if side < 0:
            Kp = gi.pick(1e-9)
            assert Kp * (1 - U_sigma0) > U_KE0
            assert gi.lower * (1 - 1e-9) * (1 - U_sigma0) < U_KE0
        else:
            if gi.binding != "(2.34) kinetic energy":
                continue
            Kp = gi.pick(1 - 1e-9)
            assert Kp * U_sigma0 + U_KE0 < U_KE_max
            assert gi.upper * (1 + 1e-9) * U_sigma0 + U_KE0 > U_KE_max
        checked += 1
    assert checked >= 20
