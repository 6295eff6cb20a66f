"""Sec. 2.4's two-time-scale form (:mod:`switchpot.two_time_scale`): the rates against
eigenvalues, the separation of the pendulum's and the helicopter's default gains against
values computed by hand from those gains, and a toy system whose composed controller converges
exactly when its levels are far enough apart."""

from __future__ import annotations

import math

import numpy as np
import pytest

from switchpot.errors import InvalidParameterError
from switchpot.two_time_scale import (
    SEPARATION_LIMIT,
    FastSubsystem,
    FirstOrderLoop,
    SecondOrderLoop,
    SlowSubsystem,
    TwoLevelController,
    TwoTimeScale,
)
from switchpot.vehicles.helicopter import (
    HeliControlParameters,
    HelicopterController,
    appendix_b,
    certificate,
    fly_bubble,
)
from switchpot.vehicles.wheeled_pendulum import (
    BUBBLE_GAINS,
    PositionGains,
    VelocityGains,
    position_time_scales,
    velocity_time_scales,
)
from tests.conftest import compiled_model

#: Table 5.1's mass [kg] and principal inertias [kg m^2] (SPEC 8).
HELI_MASS, HELI_INERTIA = 4.9, (0.142413, 0.271256, 0.271492)


def _companion(loop: SecondOrderLoop) -> np.ndarray:
    return np.array([[0.0, 1.0], [-loop.stiffness / loop.inertia, -loop.damping / loop.inertia]])


# -- the loops ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("stiffness", "damping", "inertia"),
    [(1000.0, 70.0, 1.0), (100.0, 20.0, 1.0), (1.0, 2.0, 1.0), (50.0, 4.0, 0.142413),
     (50.0, 7.6187, 0.271256), (0.081875, 0.891, 4.9), (2.0, 0.3, 1.0)],
)  # fmt: skip
def test_a_second_order_loop_has_the_eigenvalues_of_its_companion_matrix(
    stiffness, damping, inertia
):
    loop = SecondOrderLoop(stiffness, damping, inertia)
    eig = np.linalg.eigvals(_companion(loop))
    assert sorted(loop.poles, key=lambda p: (p.real, p.imag)) == pytest.approx(
        sorted(eig, key=lambda p: (p.real, p.imag)), rel=1e-7, abs=1e-9
    )
    assert loop.rate == pytest.approx(-eig.real.max(), rel=1e-7)
    assert loop.fastest == pytest.approx(-eig.real.min(), rel=1e-7)
    assert loop.natural_frequency == pytest.approx(math.sqrt(stiffness / inertia))


def test_critical_damping_is_a_double_pole_and_the_law_is_the_loop():
    loop = SecondOrderLoop(1000.0, 2.0 * math.sqrt(1000.0))  # critical
    assert loop.rate == loop.fastest == pytest.approx(math.sqrt(1000.0), rel=1e-15)
    assert loop.damping_ratio == pytest.approx(1.0)
    assert loop.law(0.1, -2.0) == pytest.approx(-loop.damping * -2.0 - 1000.0 * 0.1)
    lag = FirstOrderLoop(8.0)
    assert lag.poles == (-8.0 + 0j,) and lag.rate == lag.fastest == 8.0 and lag.law(0.5) == -4.0


@pytest.mark.parametrize(
    "build",
    [lambda: SecondOrderLoop(0.0, 1.0), lambda: SecondOrderLoop(1.0, -1.0),
     lambda: SecondOrderLoop(1.0, 1.0, inertia=math.nan), lambda: FirstOrderLoop(0.0),
     lambda: FastSubsystem(("y",), "feedback-linearised", ()),
     lambda: FastSubsystem(("y",), "open-loop", (FirstOrderLoop(1.0),)),
     lambda: SlowSubsystem(("y",), "U", ())],
)  # fmt: skip
def test_invalid_loops_and_subsystems_are_refused(build):
    with pytest.raises(InvalidParameterError):
        build()


def test_the_fast_rate_is_the_slowest_channel_and_the_slow_rate_the_fastest():
    fast = FastSubsystem(
        ("a",), "feedback-linearised", (FirstOrderLoop(8.0), SecondOrderLoop(1000.0, 70.0))
    )
    slow = SlowSubsystem(("x",), "U", (SecondOrderLoop(1.0, 2.5), SecondOrderLoop(1.0, 2.0)))
    assert fast.rate == 8.0
    assert slow.rate == pytest.approx(2.0)  # s^2 + 2.5 s + 1: poles -0.5, -2
    scales = TwoTimeScale(fast, slow)
    assert scales.eps == pytest.approx(0.25) and not scales.holds
    report = scales.report()
    assert report["name"] == "time_scales" and report["value"] == report["eps"] == scales.eps
    assert report["limit"] == SEPARATION_LIMIT and report["holds"] is False
    assert [c["rate"] for c in report["fast_loops"]] == [8.0, pytest.approx(20.0)]


def test_the_limit_is_the_separation_of_table_5_1():
    P = HeliControlParameters()
    assert SEPARATION_LIMIT == P.lambda_s / P.lambda_f == pytest.approx(0.11477, abs=1e-5)


# -- the pendulum's and the helicopter's defaults, by hand -----------------------------------------
def test_the_pendulum_velocity_controller_separation_by_hand():
    # pitch loop s^2 + 70 s + 1000 = (s + 20)(s + 50); speed loop omega = 1, zeta = 1: s = -1 twice
    scales = velocity_time_scales(VelocityGains(), slope=4.0393, alpha_m=math.radians(20))
    assert scales.fast.rate == pytest.approx(20.0, rel=1e-12)
    assert scales.slow.rate == pytest.approx(1.0, rel=1e-12)
    assert scales.eps == pytest.approx(0.05, rel=1e-12) and scales.holds
    assert scales.fast.method == "feedback-linearised" and scales.fast.states == ("alpha",)
    # explicit (kr, kv): the loop s^2 + kr c s + kv alpha_m^4 c^2
    c, am = 4.0393, math.radians(20)
    explicit = velocity_time_scales(VelocityGains(kr=0.5, kv=40.0), c, am)
    disc = (0.5 * c) ** 2 - 4 * 40.0 * am**4 * c**2
    expected = 0.5 * c / 2 if disc < 0 else (0.5 * c + math.sqrt(disc)) / 2
    assert explicit.slow.rate == pytest.approx(expected, rel=1e-12)


def test_the_pendulum_position_controller_separation_by_hand():
    # fast: the alpha_r lag (8 1/s) in series with the pitch loop (20, 50): lambda_f = 8;
    # slow at kSigma = 1, sigma = 2: stiffness 2/3 forward (critical with kv = 2 sqrt(2/3)) and 2
    # backing (underdamped: real part kv / 2 = sqrt(2/3))
    scales = position_time_scales(PositionGains())
    assert scales.fast.rate == 8.0
    assert scales.slow.rate == pytest.approx(math.sqrt(2.0 / 3.0), rel=1e-12)
    assert scales.eps == pytest.approx(math.sqrt(2.0 / 3.0) / 8.0, rel=1e-12)  # 0.1021
    # the bubbles' gains: sigma = 6, kSigma up to 2: sqrt(4/7) = 0.756 1/s
    bubbles = position_time_scales(BUBBLE_GAINS)
    assert bubbles.eps == pytest.approx(math.sqrt(4.0 / 7.0) / 8.0, rel=1e-12)  # 0.0945
    assert scales.holds and bubbles.holds
    # a faster reference lag leaves the pitch loop as the fast level's slowest channel
    assert position_time_scales(PositionGains(tracking_rate=30.0)).fast.rate == pytest.approx(20.0)


def test_the_helicopter_separation_by_hand():
    P = HeliControlParameters()
    scales = appendix_b(P, HELI_MASS, HELI_INERTIA).time_scales()
    # LLC per axis: I s^2 + k_w I s + 2 kr (Kw = k_w Im): s^2 + k_w s + 2 kr / I
    k_w, kr = P.k_w, P.kr
    rates = []
    for inertia in HELI_INERTIA:
        disc = k_w**2 - 8.0 * kr / inertia
        rates.append(k_w / 2 if disc < 0 else (k_w - math.sqrt(disc)) / 2)
    assert rates[0] == pytest.approx(14.0435)  # roll: underdamped
    lam_f = min(rates)  # yaw, the largest inertia
    assert scales.fast.rate == pytest.approx(lam_f, rel=1e-12) == pytest.approx(10.4307, rel=1e-5)
    # HLC: m s^2 + kv s + 2 kt / (lambda_u Rb^2), underdamped in a 2 m bubble: kv / (2 m)
    stiffness = 2.0 * P.kt / (P.lambda_u * P.Rb**2)
    assert 4.0 * HELI_MASS * stiffness > P.kv**2
    assert scales.slow.rate == pytest.approx(P.kv / (2.0 * HELI_MASS), rel=1e-12)
    assert scales.eps == pytest.approx(P.kv / (2.0 * HELI_MASS) / lam_f, rel=1e-12)  # 0.0087
    assert scales.holds and scales.fast.method == "attitude-controlled"
    # the smallest bubble of the path (0.26 m) is stiffer, still underdamped: the same rate
    small = appendix_b(P, HELI_MASS, HELI_INERTIA, 0.26).time_scales()
    assert small.slow.rate == pytest.approx(scales.slow.rate, rel=1e-12)


# -- a toy two-time-scale system ------------------------------------------------------------------
def _toy(omega: float, lam_f: float) -> tuple[TwoLevelController, TwoTimeScale]:
    """A double integrator ``x'' = a`` whose acceleration is the fast state, a first-order lag
    ``a' = lam_f (a_hat - a)`` (fully actuated); the slow level's reference comes from the
    potential ``U = omega^2 x^2 / 2`` with critical damping: ``a_hat = -omega^2 x - 2 omega v``.
    """
    lag = FirstOrderLoop(lam_f, "a follows a_hat")
    controller = TwoLevelController(
        lambda s: -(omega**2) * s[0] - 2.0 * omega * s[1],
        lambda s, a_hat: lag.law(s[2] - a_hat),
    )
    scales = TwoTimeScale(
        FastSubsystem(("a",), "feedback-linearised", (lag,)),
        SlowSubsystem(("x", "v"), "omega^2 x^2 / 2", (SecondOrderLoop(omega**2, 2.0 * omega),)),
    )
    return controller, scales


def _simulate(controller: TwoLevelController, duration: float, dt: float = 1e-2) -> np.ndarray:
    def f(s: np.ndarray) -> np.ndarray:
        _, adot = controller(s)  # one step of the two-level controller
        return np.array([s[1], s[2], adot])

    s = np.array([1.0, 0.0, 0.0])
    for _ in range(round(duration / dt)):
        k1 = f(s)
        k2 = f(s + dt / 2 * k1)
        k3 = f(s + dt / 2 * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def _closed_loop(omega: float, lam_f: float) -> np.ndarray:
    return np.array(
        [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-lam_f * omega**2, -2.0 * lam_f * omega, -lam_f]]
    )


@pytest.mark.parametrize(("eps", "converges"), [(0.05, True), (1.5, True), (2.5, False)])
def test_the_toy_converges_exactly_when_its_levels_are_apart(eps, converges):
    # s^3 + lam_f s^2 + 2 omega lam_f s + omega^2 lam_f: Hurwitz iff 2 omega lam_f > omega^2,
    # i.e. eps = omega / lam_f < 2
    omega = 1.0
    controller, scales = _toy(omega, omega / eps)
    assert scales.eps == pytest.approx(eps, rel=1e-12)
    end = np.linalg.norm(_simulate(controller, 150.0))
    rate = -np.linalg.eigvals(_closed_loop(omega, omega / eps)).real.max()
    assert bool(rate > 0) is converges
    if converges:
        assert end < 1e-3
    else:
        assert end > 10.0
    assert scales.holds is (eps <= SEPARATION_LIMIT)


def test_the_toy_boundary_lies_at_eps_2_and_the_limit_well_inside_it():
    def rate(eps: float) -> float:
        return -np.linalg.eigvals(_closed_loop(1.0, 1.0 / eps)).real.max()

    assert rate(1.99) > 0 > rate(2.01) and abs(rate(2.0)) < 1e-12
    # every eps the check accepts converges, with the slow level's rate nearly intact
    for eps in np.linspace(1e-3, SEPARATION_LIMIT, 40):
        assert rate(eps) > 0.75


def test_the_toy_rates_are_its_eigenvalues_as_the_levels_separate():
    # Theorem 1.5: as eps -> 0 the composed eigenvalues tend to the fast level's -lam_f and the
    # slow level's double -omega (split by O(sqrt(eps)) around it)
    omega = 1.0
    for eps in (1e-2, 1e-3, 1e-4):
        _, scales = _toy(omega, omega / eps)
        eig = sorted(np.linalg.eigvals(_closed_loop(omega, omega / eps)), key=lambda z: z.real)
        assert -eig[0].real == pytest.approx(scales.fast.rate, rel=3 * eps)
        assert [-z.real for z in eig[1:]] == pytest.approx(
            [scales.slow.rate] * 2, rel=1.5 * math.sqrt(eps)
        )
        composed = -max(z.real for z in eig)
        assert composed == pytest.approx(scales.slow.rate, rel=1.5 * math.sqrt(eps))


# -- the wings report it --------------------------------------------------------------------------
def test_every_helicopter_flight_reports_its_time_scales_beside_the_checks():
    ctrl = HelicopterController(compiled_model("helicopter"))
    for sampled in (False, True):
        cert = certificate(fly_bubble(ctrl, sampled=sampled, duration=0.3))
        entry = cert["time_scales"]
        assert entry["name"] == "time_scales" and entry["holds"]
        assert entry["limit"] == SEPARATION_LIMIT and entry["Rb_m"] == 2.0
        hand = appendix_b(ctrl.params, ctrl.m, np.diag(ctrl.Im)).time_scales()
        assert entry["value"] == entry["eps"] == hand.eps == pytest.approx(0.0087164, rel=1e-4)
        assert entry["eps_appendix_b"] == pytest.approx(0.0808 / 0.704)
        assert "time_scales" not in [c["name"] for c in cert["checks"]]  # not counted in holds
        assert ("sample_times" in cert) is sampled


def test_the_helicopter_levels_are_the_continuous_controller():
    # the composition hands the HLC's (R_r, u_ss) to the LLC: the compiled controller's inputs
    ctrl = HelicopterController(compiled_model("helicopter"))
    trim = ctrl.trim
    x = np.concatenate([[0.3, -0.2, 0.1], [0.05, 0.0, -0.02], trim.R.flatten("F"),
                        [0.01, -0.02, 0.0], [0.0]])  # fmt: skip
    theta = np.array([0.0, 0.0, 0.0, 2.0, 0.1])
    hlc_out, llc_out = ctrl.levels(theta)(x)
    by_hand = ctrl.llc(x[0:18], *ctrl.hlc(x[0:3], x[3:6], x[18], theta)[0:2])
    assert np.asarray(llc_out[0]).ravel() == pytest.approx(np.asarray(by_hand[0]).ravel())
    w = np.asarray(ctrl.continuous_controller(x, theta)).ravel()
    assert w[0:4] == pytest.approx(np.asarray(llc_out[0]).ravel(), rel=1e-12, abs=1e-12)

