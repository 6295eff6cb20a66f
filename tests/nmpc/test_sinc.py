"""Sinc interpolation, exact integration and derivative weights (Sec. 6.2.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import erf

from switchpot.errors import GridError, NmpcError
from switchpot.nmpc.sinc import (
    SincGrid,
    derivative_matrix,
    differentiation_weights,
    integration_matrix,
    interpolate,
    interpolation_matrix,
    lagrange_interpolation_matrix,
    local_lagrange_matrix,
    quadrature_weights,
    sinc_weights,
    start_tail_matrix,
)

N, T = 30, 0.5


def test_interpolant_reproduces_samples_at_nodes(rng):
    z = rng.normal(size=N + 1)
    nodes = T * np.arange(N + 1)
    assert np.allclose(interpolate(z, nodes, T), z, atol=1e-14)
    assert np.allclose(interpolation_matrix(nodes, N, T), np.eye(N + 1), atol=1e-14)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_integration_weights_match_quadrature_of_the_interpolant(rng, order):
    """The weights integrate the interpolant exactly (up to quad's accuracy)."""
    z = rng.normal(size=N + 1)
    t_end = 11.3  # off the grid
    w = integration_matrix(np.array([t_end]), N, T, order)[0]

    def f(s: float) -> float:
        return float(np.sinc((s - T * np.arange(N + 1)) / T) @ z) * (t_end - s) ** (
            order - 1
        ) / math.factorial(order - 1)

    expected = quad(f, 0.0, t_end, limit=400, epsabs=1e-12, epsrel=1e-12)[0]
    assert w @ z == pytest.approx(expected, abs=1e-9)


def test_node_weights_equal_their_closed_form():
    """``W[j, k] = int_0^{t_j} S_T(t - t_k) dt = T (Si(pi (j - k)) + Si(pi k)) / pi`` (sine
    integral, scipy's ``sici``), every row: the quadrature weights are the last one. The trapezoid
    rule (``T``, ``T / 2`` at the ends), which the sign, symmetry and 5 % checks below accept,
    is 9 % of T off at the nodes next to the ends."""
    from scipy.special import sici

    j, k = np.meshgrid(np.arange(N + 1), np.arange(N + 1), indexing="ij")
    exact = T * (sici(np.pi * (j - k))[0] + sici(np.pi * k)[0]) / np.pi
    np.testing.assert_allclose(sinc_weights(N, T, 1), exact, rtol=0, atol=1e-13 * T)
    np.testing.assert_allclose(quadrature_weights(N, T), exact[-1], rtol=0, atol=1e-13 * T)
    trapezoid = np.r_[T / 2, np.full(N - 1, T), T / 2]
    assert np.abs(quadrature_weights(N, T) - trapezoid).max() > 0.05 * T


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_repeated_integral_weights_equal_quadrature_of_each_cardinal_function(order):
    """Every entry of the node weights ``sinc_weights(N, T, r)`` (the matrices the NLPs use)
    against adaptive quadrature of its own cardinal function, ``int_0^{t_j} (t_j - s)^(r-1) /
    (r-1)! S_T(s - t_k) ds``, on a grid with ``T != 1`` (so a wrong power of ``T`` shows).
    The weights are ``O(t^r)``; the tolerance is 1e-10 of the largest. A Cauchy formula without
    its ``1/(r-1)!`` is off by 100 % or more (asserted); the trapezoid rule for order 1 by 9 % of
    T (``test_node_weights_equal_their_closed_form``)."""
    n, t = 12, 0.7
    weights = sinc_weights(n, t, order)
    nodes = t * np.arange(n + 1)
    expected = np.zeros_like(weights)
    for j in range(1, n + 1):
        for k in range(n + 1):

            def f(s: float, j: int = j, k: int = k) -> float:
                return float(np.sinc((s - nodes[k]) / t)) * (nodes[j] - s) ** (
                    order - 1
                ) / math.factorial(order - 1)

            expected[j, k] = quad(f, 0.0, nodes[j], limit=200, epsabs=1e-12, epsrel=1e-11)[0]
    scale = np.abs(expected).max()
    np.testing.assert_allclose(weights, expected, rtol=0, atol=1e-10 * scale)
    assert np.all(weights[0] == 0.0)
    if order > 2:
        # the scale of the test: a missing 1/(r-1)! would be (r-1)! - 1 >= 100 % off
        assert np.abs(weights * math.factorial(order - 1) - expected).max() > 0.5 * scale


def test_integral_of_a_constant_converges_to_its_analytic_value():
    """A constant has infinitely many non-zero samples: on a grid padded by M nodes on both
    sides the integral over [0, t] tends to c t (the alternating tails make the error fall
    about like 1/M^2)."""
    c, t = 2.5, 7.0
    errors = []
    for M in (20, 80, 320):
        n = N + 2 * M
        w = integration_matrix(np.array([t]), n, T, 1, t0=-M * T)[0]
        w0 = integration_matrix(np.array([0.0]), n, T, 1, t0=-M * T)[0]
        errors.append(abs((w - w0) @ np.full(n + 1, c) - c * t))
    assert errors[-1] < 1e-4
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[2] > 50  # 16x more padding, >50x smaller error
    # on the plain grid the weights are positive, symmetric, about T inside and T/2 at the ends
    q = quadrature_weights(N, T)
    assert np.all(q > 0)
    assert np.allclose(q, q[::-1], atol=1e-14)
    assert q[N // 2] == pytest.approx(T, rel=0.05)
    assert q[0] == pytest.approx(T / 2, rel=0.05)


def _gaussian(s: float):
    """A Gaussian of width 2T: its spectrum at the Nyquist frequency is exp(-2 pi^2) ~ 3e-9,
    so it is band-limited to working precision, with analytic integrals."""
    c = N * T / 2

    def f(t):
        return np.exp(-((t - c) ** 2) / (2 * s**2))

    def integral(t):
        a = s * math.sqrt(2)
        return s * math.sqrt(math.pi / 2) * (erf((t - c) / a) - erf(-c / a))

    def double_integral(t):
        # int_0^t integral(u) du, with int erf = x erf(x) + exp(-x^2)/sqrt(pi)
        a = s * math.sqrt(2)

        def anti(u):
            x = (u - c) / a
            return a * (x * erf(x) + np.exp(-(x**2)) / math.sqrt(math.pi))

        base = s * math.sqrt(math.pi / 2)
        return base * (anti(t) - anti(0.0) - t * erf(-c / a))

    def derivative(t):
        return -(t - c) / s**2 * f(t)

    def second_derivative(t):
        return ((t - c) ** 2 / s**4 - 1 / s**2) * f(t)

    return f, integral, double_integral, derivative, second_derivative


def test_band_limited_signal_integrals_and_derivatives_match_analytic_values():
    f, i1, i2, d1, d2 = _gaussian(2 * T)
    samples = f(T * np.arange(N + 1))
    t = np.linspace(0.0, N * T, 97)
    assert np.abs(integration_matrix(t, N, T, 1) @ samples - i1(t)).max() < 1e-8
    assert np.abs(integration_matrix(t, N, T, 2) @ samples - i2(t)).max() < 1e-7
    assert np.abs(derivative_matrix(t, N, T, 1) @ samples - d1(t)).max() < 1e-7
    assert np.abs(derivative_matrix(t, N, T, 2) @ samples - d2(t)).max() < 1e-6
    # node matrices agree with the general ones
    nodes = T * np.arange(N + 1)
    assert np.allclose(sinc_weights(N, T, 2), integration_matrix(nodes, N, T, 2))
    D = differentiation_weights(N, T)
    assert D[3, 5] == pytest.approx(-1.0 / (2 * T))  # (-1)^(j-k) / ((j - k) T)
    assert np.allclose(np.diag(D), 0.0)


def test_fig_6_2_sinc_beats_lagrange_on_15_points():
    """Runge's function on 15 equispaced points: the polynomial oscillates at the ends, the sinc
    interpolant stays close."""
    nodes = np.linspace(-1, 1, 15)
    x = np.linspace(-1, 1, 1001)

    def f(u):
        return 1 / (1 + 25 * u**2)

    poly = lagrange_interpolation_matrix(x, nodes) @ f(nodes)
    sinc_fit = interpolate(f(nodes), x, nodes[1] - nodes[0], t0=-1.0)
    assert np.abs(poly - f(x)).max() > 1.0
    assert np.abs(sinc_fit - f(x)).max() < 0.05
    # the polynomial is exact at its nodes
    assert np.allclose(lagrange_interpolation_matrix(nodes, nodes) @ f(nodes), f(nodes))


@pytest.mark.parametrize(
    ("n", "t"),
    [(1, 0.5), (0, 0.5), (30, 0.0), (30, -1.0), (30, float("nan")), (30.5, 0.5), (True, 0.5)],
)
def test_bad_grid_is_a_clear_error(n, t):
    with pytest.raises(GridError) as info:
        SincGrid(n, t)
    assert isinstance(info.value, NmpcError) and isinstance(info.value, ValueError)


def test_unsupported_orders_are_errors():
    with pytest.raises(GridError):
        integration_matrix(np.array([1.0]), N, T, order=5)
    with pytest.raises(GridError):
        derivative_matrix(np.array([1.0]), N, T, order=3)


def test_local_lagrange_is_exact_for_cubics_and_sparse():
    """The check-point interpolation of slow states: exact on cubics, ``points`` nonzeros per
    row, the samples themselves at the nodes, windows shifted inwards at the ends."""
    t = np.linspace(0.0, N * T, 257)
    cubic = lambda s: 0.3 - 1.2 * s + 0.5 * s**2 - 0.07 * s**3  # noqa: E731
    L = local_lagrange_matrix(t, N, T, 4)
    assert np.allclose(L @ cubic(T * np.arange(N + 1)), cubic(t), atol=1e-10)
    assert np.all(np.count_nonzero(np.abs(L) > 0, axis=1) <= 4)
    assert np.allclose(L.sum(axis=1), 1.0)
    nodes = T * np.arange(N + 1)
    assert np.allclose(local_lagrange_matrix(nodes, N, T, 4), np.eye(N + 1), atol=1e-12)
    assert np.flatnonzero(local_lagrange_matrix([0.1], N, T, 4)[0]).tolist() == [0, 1, 2, 3]
    last = np.flatnonzero(local_lagrange_matrix([N * T - 0.1], N, T, 4)[0])
    assert last.tolist() == [N - 3, N - 2, N - 1, N]
    for bad in ({"points": 1}, {"points": N + 2}, {"points": 2.5}):
        with pytest.raises(GridError):
            local_lagrange_matrix(t, N, T, **bad)
    with pytest.raises(GridError, match="inside"):
        local_lagrange_matrix([N * T + 1.0], N, T)


def test_start_tail_is_the_sum_of_the_samples_before_the_start():
    """Columns of :func:`start_tail_matrix`: the constant tail against its (alternating, slowly
    converging) series averaged over two partial sums, the polynomial ones against their finite
    sums; the integrals against quadrature of the values."""
    t = np.array([0.0, 0.1, 0.25, 0.5, 1.3, 7.7, 15.0])
    x, m = t / T, np.arange(1, 200_001)
    series = np.array([np.sinc(xi + m).sum() + 0.5 * np.sinc(xi + m[-1] + 1) for xi in x])
    values = start_tail_matrix(t, T, 0)
    assert values.shape == (t.size, 3)
    assert np.allclose(values[:, 0], series, atol=1e-9)
    k = np.arange(1, 27)
    psi = np.exp(-((k / 4.0) ** 2))
    for col, ghost in ((1, -k * T * psi), (2, (k * T) ** 2 / 2 * psi)):
        assert np.allclose(values[:, col], np.sinc(x[:, None] + k) @ ghost, atol=1e-15)
    integrals = start_tail_matrix(t, T, 1)
    for j, tj in enumerate(t):
        for col in range(3):
            expected = quad(lambda s, c=col: start_tail_matrix([s], T, 0)[0, c], 0, tj,
                            limit=200)[0]
            assert integrals[j, col] == pytest.approx(expected, abs=1e-10)
    assert np.all(integrals[0] == 0.0)


def test_start_tail_integrates_a_signal_that_does_not_start_at_zero():
    """A smooth signal with value, slope and curvature at t0: zero samples before the start
    miss its integral by about 0.035 T z(t0); a tail of its value, slope and curvature each
    cut that by about 10x (measured with N = 200, T = 0.5 s: 3.1e-2, 3.8e-3, 3.1e-4, 4.1e-5)."""
    grid = SincGrid(200, T)
    a, b, c, L = 1.0, 0.3, -0.2, 5.0

    def f(t):
        return (a + b * t + c * t**2 / 2) * np.exp(-((t / L) ** 2))

    samples = f(grid.times)
    derivs = [a, b, c - 2 * a / L**2]  # of f at 0: the window's own curvature too
    t = np.linspace(0.0, 20.0, 9)
    exact = np.array([quad(f, 0.0, ti)[0] for ti in t])
    zero = grid.integration(t, 1) @ samples
    tailed = zero + grid.start_tail(t, 1) @ derivs
    assert np.abs(zero - exact).max() > 0.02
    assert np.abs(tailed - exact).max() < 1.2e-4
    assert np.allclose(grid.start_tail_weights, start_tail_matrix(grid.times, T, 1))


def test_start_tail_refuses_bad_arguments():
    with pytest.raises(GridError, match="order"):
        start_tail_matrix([1.0], T, 2)
    with pytest.raises(GridError, match="taper"):
        start_tail_matrix([1.0], T, 0, taper=0.0)
    with pytest.raises(GridError, match=">= t0"):
        start_tail_matrix([-0.1], T, 0)
