"""App. B as code (:mod:`switchpot.vehicles.helicopter.sampling`): the lemmas' bounds for Table
5.1, recomputed here by other routes (closed forms, the true vector fields at random states, the
exact matrix exponential), the edge of the covered sample times, and the certificate entry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from switchpot.errors import InvalidParameterError
from switchpot.vehicles.helicopter import HeliControlParameters, certificate, fly_bubble
from switchpot.vehicles.helicopter.control import HelicopterController
from switchpot.vehicles.helicopter.sampling import (
    appendix_b,
    attitude_eps_bound,
    attitude_rate,
    emulation_factor,
    kv_of_eps,
    kv_upper_bound,
    sampled_rate,
    translation_eps_bound,
    translation_rate,
)
from tests.conftest import compiled_model

M = 4.9
INERTIA = np.array([0.142413, 0.271256, 0.271492])
P0 = HeliControlParameters()
READINGS = ("inertia", "isotropic")


def smallest_positive_root(coeffs: list[float]) -> float:
    roots = np.roots(coeffs)
    real = [r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0]
    return min(real)


# -- the lemmas at Table 5.1 ----------------------------------------------------------------------
def test_closed_form_bounds_of_table_5_1():
    # Lemma B.2: eps_f^2 < kr mu_min / 2; (B.31): eps_s^2 < 2 kt / m.
    assert attitude_eps_bound(25.0, 0.142413) ** 2 == pytest.approx(25.0 * 0.142413 / 2)
    assert translation_eps_bound(0.131, M) ** 2 == pytest.approx(2 * 0.131 / M)
    # (B.38) is the bound (5.41) uses: at kv = kv_max, kv |v|max = 2 kt (1 + lambda_u) / Rb
    # with |v|max = sqrt(2 kt / m) (5.40).
    kv_max = kv_upper_bound(0.131, M, 2.0, 0.8)
    assert kv_max * math.sqrt(2 * 0.131 / M) == pytest.approx(2 * 0.131 * 1.8 / 2.0, rel=1e-12)
    assert kv_max == pytest.approx(1.0197440855, rel=1e-9)
    assert kv_of_eps(0.1757, M, 2.0, 0.8) == pytest.approx(1.8 * 0.1757 * M / 2.0)
    b = appendix_b(P0, M, INERTIA)
    # The printed cross-term weights lie inside their positive-definiteness bounds, and kv
    # inside (B.38); (B.35) with (B.37) would tie eps_s to kv at 0.2020, not the printed 0.1757.
    assert b.eps_f < b.eps_f_max and b.eps_s < b.eps_s_max and b.kv_ok
    assert b.eps_s_from_kv == pytest.approx(0.2020408, rel=1e-6)
    assert b.region_Wf == pytest.approx(50.0) and b.Omega_max == pytest.approx(26.4987, rel=1e-5)


@pytest.mark.parametrize("reading", READINGS)
def test_lemma_b3_rate_against_its_closed_form_and_the_printed_lambda_f(reading):
    """The bisection's rate against the smallest root of ``a b = c^2``, a quadratic in ``lam``
    when every axis' ``Kw_i / I_i`` is the same (``"inertia"``), and against the printed
    ``lambda_f``."""
    P = HeliControlParameters(damping=reading)
    Kw = np.diag(P.damping_matrix(INERTIA))
    eps, kr, d2 = 0.1913, 25.0, 0.5
    lam = attitude_rate(eps, kr, Kw, INERTIA, d2)
    if reading == "inertia":
        mn, mx, kw = INERTIA.min(), INERTIA.max(), 28.087
        g = (mx - mn) / (2 * mn) * math.sqrt(2 * 4 * kr * (1 - d2) / mn)
        a0, b0 = 4 * d2 * eps * kr / mx, mn * kw - 2 * eps
        # (a0 - kr l)(b0 - mn l / 2) - eps^2 (kw + g - l)^2 = 0
        coeffs = [kr * mn / 2 - eps**2, -(a0 * mn / 2 + kr * b0) + 2 * eps**2 * (kw + g),
                  a0 * b0 - eps**2 * (kw + g) ** 2]  # fmt: skip
        assert lam == pytest.approx(smallest_positive_root(coeffs), rel=1e-9)
        assert lam == pytest.approx(0.77387, abs=5e-5)
    else:
        assert lam == pytest.approx(0.76476, abs=5e-5)
    # The printed rate is within what the reconstruction certifies at the printed eps_f.
    assert 0.704 <= lam
    assert attitude_rate(1.01 * attitude_eps_bound(kr, INERTIA.min()), kr, Kw, INERTIA, d2) == 0


def test_lemma_b5_rate_against_its_closed_form_and_the_printed_lambda_s():
    eps, kt, kv, Rb, lu = 0.1757, 0.131, 0.891, 2.0, 0.8
    lam = translation_rate(eps, kt, kv, M, Rb, lu)
    # kt (2 lu eps / Rb - l) (kv - eps m / Rb - m l / 2) - eps^2 (kv - m l)^2 / 4 = 0
    a0, b0 = 2 * lu * eps / Rb, kv - eps * M / Rb
    coeffs = [kt * M / 2 - eps**2 * M**2 / 4, -kt * (a0 * M / 2 + b0) + eps**2 * kv * M / 2,
              kt * a0 * b0 - eps**2 * kv**2 / 4]  # fmt: skip
    assert lam == pytest.approx(smallest_positive_root(coeffs), rel=1e-9)
    assert lam == pytest.approx(0.092022, abs=5e-6)
    assert 0.0808 <= lam
    # eps beyond (B.31) certifies nothing; so does the printed eps_s in a 0.26 m bubble, where
    # kv - eps m / Rb < 0 (the proof needs a smaller eps there).
    assert translation_rate(0.24, kt, kv, M, Rb, lu) == 0.0
    assert translation_rate(eps, kt, kv, M, 0.26, lu) == 0.0
    assert translation_rate(0.02, kt, kv, M, 0.26, lu) > 0.0808


def _vee(S):
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


@pytest.mark.parametrize("reading", READINGS)
def test_lemma_b3_inequality_holds_on_the_true_vector_field(reading, rng):
    """At random states of the region ``Wf < 4 kr (1 - delta^2)``: ``-Wf_x' >= lam Wf_x`` with
    ``Wf_x'`` from the rigid-body dynamics and the law (5.12), ``s_delta'`` by a central
    difference along the flow (not by (B.2))."""
    P = HeliControlParameters(damping=reading)
    Kw = P.damping_matrix(INERTIA)
    Im = np.diag(INERTIA)
    b = appendix_b(P, M, INERTIA)
    lam, eps = b.lambda_f_certified, P.eps_f
    Rr = Rotation.random(random_state=1).as_matrix()
    worst = math.inf
    for _ in range(2000):
        angle = rng.uniform(0, math.radians(89.0))
        axis = rng.normal(size=3)
        R = Rr @ Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()
        Om = rng.normal(size=3) * rng.uniform(0, 25.0) / math.sqrt(3)
        s = _vee(Rr.T @ R - R.T @ Rr)
        Vr = 3.0 - np.trace(Rr.T @ R)
        Wf = P.kr * Vr + 0.5 * Om @ Im @ Om
        if Wf >= b.region_Wf:
            continue
        tau = -P.kr * s - Kw @ Om
        Omdot = np.linalg.solve(Im, -np.cross(Om, Im @ Om) + tau)
        h = 1e-6  # R(t +- h) = R exp(+-h S(Omega))
        Rp, Rm = (R @ Rotation.from_rotvec(sign * h * Om).as_matrix() for sign in (1, -1))
        sdot = (_vee(Rr.T @ Rp - Rp.T @ Rr) - _vee(Rr.T @ Rm - Rm.T @ Rr)) / (2 * h)
        # Vr' = s_delta^T Omega (so that Wf' = -Omega^T Kw Omega), checked on the way
        dVr = (np.trace(Rr.T @ Rm) - np.trace(Rr.T @ Rp)) / (2 * h)
        assert dVr == pytest.approx(s @ Om, abs=1e-6)
        assert np.linalg.norm(sdot) <= 2.0 * np.linalg.norm(Om) * (1 + 1e-6) + 1e-9
        W = Wf + eps * s @ Om
        dW = -Om @ Kw @ Om + eps * (sdot @ Om + s @ Omdot)
        worst = min(worst, (-dW - lam * W) / W)
    assert worst >= -1e-9


def test_lemma_b5_inequality_holds_on_the_true_vector_field(rng):
    P = P0
    lam, eps, Rb, lu = appendix_b(P, M, INERTIA).lambda_s_certified, P.eps_s, P.Rb, P.lambda_u
    worst = math.inf
    for _ in range(20000):
        rho = rng.normal(size=3)
        rho *= rng.uniform(0, 1) ** (1 / 3) / np.linalg.norm(rho)
        v = rng.normal(size=3) * rng.uniform(0, 0.3)
        n2 = rho @ rho
        den = n2 + lu * (1 - n2)
        Un, dUn = n2 / den, 2 * lu * rho / den**2
        vdot = -(P.kt / Rb * dUn + P.kv * v) / M  # (5.24) with the attitude ideal
        W = P.kt * Un + 0.5 * M * v @ v + eps * M * rho @ v
        dW = P.kt / Rb * dUn @ v + M * v @ vdot + eps * M * (v @ v / Rb + rho @ vdot)
        worst = min(worst, (-dW - lam * W) / W)
    assert worst >= -1e-9


# -- sampling -------------------------------------------------------------------------------------
@pytest.mark.parametrize("T", [0.003, 0.03, 0.07, 0.3, 3.0])
def test_sampled_rate_against_the_matrix_exponential(T):
    for mass, k, c in [(0.142413, 50.0, 4.0), (0.271256, 50.0, 7.6187), (M, 0.0819, 0.891)]:
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0 / mass], [0.0, 0.0, 0.0]])
        E = expm(A * T)  # exact zero-order hold of [q, q', u]
        phi = E[0:2, 0:2] + E[0:2, 2:3] @ np.array([[-k, -c]])
        rate = -math.log(max(abs(np.linalg.eigvals(phi)))) / T
        assert sampled_rate(T, mass, k, c) == pytest.approx(rate, rel=1e-9, abs=1e-12)


def test_table_5_1_sample_times_are_covered_in_its_bubble_and_the_edges():
    b = appendix_b(P0, M, INERTIA)
    # The used rates are the printed ones (the lemmas certify more).
    assert (b.lambda_f, b.lambda_s) == (0.704, 0.0808)
    # LLC: the roll axis' sampled rate falls to lambda_f / 2 at 0.0705 s; HLC (Rb = 2 m): 10.1 s.
    assert b.dTl_max == pytest.approx(0.070537, rel=1e-4)
    assert b.dTh_max == pytest.approx(10.0994, rel=1e-4)
    assert b.fast_rate(b.dTl_max) == pytest.approx(0.704 / 2, rel=1e-8)
    assert b.slow_rate(b.dTh_max) == pytest.approx(0.0808 / 2, rel=1e-8)
    assert b.covers(0.03, 0.3)
    assert b.coverage(0.03, 0.3) == pytest.approx(0.03 / 0.070537, rel=1e-4)
    lo, hi = 1 - 1e-9, 1 + 1e-9
    assert b.covers(0.03, b.dTh_max * lo) and not b.covers(0.03, b.dTh_max * hi)
    # Without the separation, dTl_max is the edge; with it (10x), the LLC must keep
    # 10 * 0.0922 1/s, which it loses a little earlier, at 0.06951 s for dTh = 0.3 s.
    free = appendix_b(P0, M, INERTIA, separation=0.0)
    assert free.covers(b.dTl_max * lo, 0.3) and not free.covers(b.dTl_max * hi, 0.3)
    edge = b.dTl_limit(0.3)
    assert edge == pytest.approx(0.069505, rel=1e-4) and edge < b.dTl_max
    assert b.covers(edge * lo, 0.3) and not b.covers(edge * hi, 0.3)
    # The separation (Remark 5.9): LLC at 0.03 s decays at 9.27 1/s, HLC at 0.3 s at 0.0922.
    ratio = b.fast_rate(0.03) / b.slow_rate(0.3)
    assert ratio == pytest.approx(100.58, rel=1e-3)
    tight = appendix_b(P0, M, INERTIA, separation=ratio * (1 - 1e-9))
    loose = appendix_b(P0, M, INERTIA, separation=ratio * (1 + 1e-9))
    assert tight.covers(0.03, 0.3) and not loose.covers(0.03, 0.3)
    assert not b.covers(0.3, 0.03) and not b.covers(0.0, 0.3)


def test_the_smallest_bubble_of_the_path_needs_a_shorter_hlc_period():
    b = appendix_b(P0, M, INERTIA, Rb=0.26)
    assert b.dTh_max == pytest.approx(0.20573, rel=1e-4)
    assert not b.covers(0.03, 0.3) and b.covers(0.03, 0.2)


def test_both_readings_of_kw_have_the_same_lemma_constants():
    a, b = (appendix_b(HeliControlParameters(damping=r), M, INERTIA) for r in READINGS)
    np.testing.assert_allclose(a.Kw, [4.0, 7.6188, 7.6254], atol=1e-4)
    np.testing.assert_allclose(b.Kw, [4.0, 4.0, 4.0], atol=1e-4)
    assert min(a.Kw) == min(b.Kw)  # same smallest eigenvalue, same |Im^-1 Kw| = k_w
    assert a.lambda_f_certified - b.lambda_f_certified == pytest.approx(0.0091, abs=2e-4)
    # The roll axis (identical in both) bounds dTl; pitch and yaw slow down by 1.25x.
    assert a.dTl_max == pytest.approx(b.dTl_max, rel=5e-3)
    assert a.fast_rate(0.03) / b.fast_rate(0.03) == pytest.approx(1.2502, rel=1e-3)
    with pytest.raises(InvalidParameterError):
        HeliControlParameters(damping="identity")


@pytest.mark.parametrize("reading", READINGS)
def test_attitude_law_of_each_reading(reading, rng):
    ctrl = HelicopterController(
        compiled_model("helicopter"), HeliControlParameters(damping=reading)
    )
    Kw = ctrl.params.damping_matrix(np.diag(ctrl.Im))
    for _ in range(5):
        R = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        Rr = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        Om = rng.normal(size=3)
        tau, s, *_ = ctrl.attitude_law(R.ravel(order="F"), Om, Rr)
        np.testing.assert_allclose(
            tau.full().ravel(), -25.0 * s.full().ravel() - Kw @ Om, atol=1e-12
        )


# -- the certificate entry ------------------------------------------------------------------------
def test_sampled_runs_report_the_sample_time_entry():
    ctrl = HelicopterController(compiled_model("helicopter"))
    cert = certificate(fly_bubble(ctrl, sampled=True, duration=3.0))
    entry = cert["sample_times"]
    assert entry["name"] == "sample_times" and entry["holds"] and entry["covered"]
    assert entry["limit"] == 1.0 and entry["value"] == pytest.approx(0.03 / 0.070537, rel=1e-4)
    assert (entry["dTl_s"], entry["dTh_s"], entry["Rb_m"]) == (0.03, 0.3, 2.0)
    assert "sample_times" not in [c["name"] for c in cert["checks"]]  # not counted in holds
    assert "sample_times" not in certificate(fly_bubble(ctrl, sampled=False, duration=0.3))


def test_the_command_line_shows_the_entry_without_counting_it(tmp_path, capsys):
    from switchpot.cli import main

    assert main(["run", "heli-bubble", "--sampled", "--out", str(tmp_path)]) == 0
    assert "sample_times: 0.4253 (limit 1) ok (reported, not counted)" in capsys.readouterr().out


# -- the region-wide (emulation) bounds ----------------------------------------------------------
def test_region_wide_hold_bounds_of_table_5_1():
    b = appendix_b(P0, M, INERTIA)
    # LLC: a held torque is provably harmless only for 0.15 ms; HLC: 0.297 s in the 2 m bubble,
    # 1 % short of Table 5.1's 0.3 s (0.122 s in the path's 0.26 m bubbles).
    assert b.dTl_region == pytest.approx(1.5120e-4, rel=1e-3)
    assert b.dTh_region == pytest.approx(0.29719, rel=1e-4)
    assert appendix_b(P0, M, INERTIA, Rb=0.26).dTh_region == pytest.approx(0.12232, rel=1e-4)
    assert not b.covers_region(0.03, 0.3) and b.covers_region(1e-4, 0.29)
    iso = appendix_b(HeliControlParameters(damping="isotropic"), M, INERTIA)
    assert iso.dTl_region == pytest.approx(3.627e-4, rel=1e-3)  # |Kw| 1.9x smaller
    # the factor is 1 at the edge, below it inside
    assert emulation_factor(b.dTh_region, b.lambda_s_certified, b.beta_s) == pytest.approx(1.0)
    assert emulation_factor(0.5 * b.dTh_region, b.lambda_s_certified, b.beta_s) < 1.0


def test_translation_hold_bound_against_the_exact_held_flight(rng):
    """With the force held, ``v`` and ``xi`` are polynomials in time: ``Ws_x`` after the hold
    never exceeds the bound of :func:`emulation_factor`."""
    P, Rb = P0, 2.0
    b = appendix_b(P, M, INERTIA)
    lam, beta, eps, lu = b.lambda_s_certified, b.beta_s, P.eps_s, P.lambda_u

    def W(rho, v):
        n2 = rho @ rho
        return P.kt * n2 / (n2 + lu * (1 - n2)) + 0.5 * M * v @ v + eps * M * rho @ v

    checked = 0
    for T in (0.5 * b.dTh_region, b.dTh_region):
        bound = emulation_factor(T, lam, beta)
        for _ in range(4000):
            rho = rng.normal(size=3)
            rho *= rng.uniform(0, 1) ** (1 / 3) / np.linalg.norm(rho)
            v = rng.normal(size=3) * rng.uniform(0, 0.3)
            n2 = rho @ rho
            den = n2 + lu * (1 - n2)
            a = -(P.kt / Rb * 2 * lu * rho / den**2 + P.kv * v) / M
            s = np.linspace(0.0, T, 21)[:, None]
            path = rho + (v * s + a * s**2 / 2) / Rb
            if np.max(np.linalg.norm(path, axis=1)) >= 1.0:
                continue  # the bound is for the bubble
            assert W(path[-1], v + a * T) <= bound * W(rho, v) * (1 + 1e-12)
            checked += 1
    assert checked > 4000


def held(x, tau, Im):
    R, Om = x[:9].reshape(3, 3), x[9:]
    hat = np.array([[0.0, -Om[2], Om[1]], [Om[2], 0.0, -Om[0]], [-Om[1], Om[0], 0.0]])
    return np.concatenate([(R @ hat).ravel(), np.linalg.solve(Im, -np.cross(Om, Im @ Om) + tau)])


def test_attitude_hold_bound_against_a_held_torque(rng):
    """Rigid body from random states of the region, the LLC torque held for ``dTl_region``:
    ``Wf_x`` does not grow (the factor there is 1)."""
    P = P0
    b = appendix_b(P, M, INERTIA)
    Kw, Im = P.damping_matrix(INERTIA), np.diag(INERTIA)
    lam, beta, eps = b.lambda_f_certified, b.beta_f, P.eps_f
    T = b.dTl_region
    bound = emulation_factor(T, lam, beta)
    Rr = np.eye(3)

    def W(R, Om):
        s = _vee(Rr.T @ R - R.T @ Rr)
        return P.kr * (3 - np.trace(Rr.T @ R)) + 0.5 * Om @ Im @ Om + eps * s @ Om

    for _ in range(300):
        axis = rng.normal(size=3)
        R = Rotation.from_rotvec(rng.uniform(0, 1.2) * axis / np.linalg.norm(axis)).as_matrix()
        Om = rng.normal(size=3) * rng.uniform(0, 10.0)
        if P.kr * (3 - np.trace(R)) + 0.5 * Om @ Im @ Om >= 0.5 * b.region_Wf:
            continue
        tau = -P.kr * _vee(R - R.T) - Kw @ Om  # held for T
        x, h = np.concatenate([R.ravel(), Om]), T / 20
        for _ in range(20):  # RK4 on (R, Omega): R' = R S(Omega), Im Omega' = -Om x Im Om + tau
            k1 = held(x, tau, Im)
            k2 = held(x + h / 2 * k1, tau, Im)
            k3 = held(x + h / 2 * k2, tau, Im)
            k4 = held(x + h * k3, tau, Im)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        W0, Rk, Ok = W(R, Om), x[:9].reshape(3, 3), x[9:]
        assert W(Rk, Ok) <= bound * W0 + 1e-9
