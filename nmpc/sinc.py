"""Band-limited sinc interpolation, exact integration and differentiation weights (Sec. 6.2.1).

A signal sampled on the uniform grid ``t_k = t0 + k T``, ``k = 0..N`` is represented by its
Whittaker-Shannon interpolant (6.9)-(6.10)

    z(t) = sum_k z_k S_T(t - t_k),    S_T(t) = sin(pi t / T) / (pi t / T),

which contains no frequency above ``1 / (2 T)`` Hz. Everything the collocation NLP needs is a
*linear* map of the samples whose matrix depends on the grid only (6.5): values at arbitrary
times, ``r``-fold integrals from ``t0`` (exact, through the sine integral ``Si`` and elementary
moments), and derivatives. The matrices are computed once with numpy/scipy and enter the CasADi
graph as constants, so no special function is ever evaluated inside the solver.

Conventions: ``times`` is any 1-D array of instants [s]; a returned matrix has shape
``(len(times), N + 1)`` and maps the sample vector ``z_k`` (shape ``(N + 1,)``) to the values at
``times``. The samples outside ``0..N`` are taken as zero (the interpolant is *not* periodic).

Start tails. Zero samples before ``t0`` are exact for a signal that *is* the finite sinc series
(a pseudo-input) or that is zero before the start (a plan from rest), but not for a smooth
signal that is not zero at ``t0`` (the speed of a plan that starts in motion): its series then
rings near ``t0`` and its integral is off by about ``(ln 2 / pi^2) T z(t0) = 0.035 T z(t0)``
(Gibbs at the jump the zero tail makes). :func:`start_tail_matrix` gives the contribution of
the samples before ``t0`` of a smooth continuation instead,
``z_{-m} = c0 + (-c1 m T + c2 (m T)^2 / 2) psi_m`` (``m >= 1``; value ``c0``, slope ``c1`` and
curvature ``c2`` at ``t0``; the polynomial terms tapered by ``psi_m = exp(-(m /
START_TAIL_TAPER)^2)`` so the series converges), as three columns that multiply
``(c0, c1, c2)``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from scipy.special import comb, digamma, factorial, sici

from switchpot.errors import GridError, shown

#: Largest repeated-integration order supported (higher orders lose digits to cancellation).
MAX_INTEGRATION_ORDER = 4

#: Width of the taper of the slope and curvature terms of a start tail [sample spacings]
#: (:func:`start_tail_matrix`). The polynomial continuation must decay for its sinc series to
#: converge; measured on the IWP's warm re-plans (slope only) the integrals hardly depend on
#: the width from 2 to 16 spacings (within 10 %), and the tail stays local to a few nodes.
START_TAIL_TAPER = 4.0

# Gauss-Legendre rule for the integral of the constant tail (per unit of t / T): its integrand
# is analytic within distance 1 of [0, inf), so 20 points give machine precision.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(20)


def _check_grid(N: int, T: float) -> None:
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)):
        raise GridError(f"N = {shown(N)} must be an integer number of intervals (N >= 2).")
    if N < 2:
        raise GridError(f"N = {N} intervals is too few for a sinc grid; use N >= 2.")
    if not (isinstance(T, (int, float, np.floating)) and math.isfinite(T) and T > 0.0):
        raise GridError(f"T = {shown(T)} must be a positive, finite sample spacing [s].")


def _offsets(times: np.ndarray | float, N: int, T: float, t0: float) -> np.ndarray:
    """``t - t_k`` for every time (rows) and node (columns), shape ``(len(times), N + 1)``."""
    t = np.atleast_1d(np.asarray(times, dtype=float))
    if t.ndim != 1:
        raise GridError(f"times must be a 1-D array of instants, got shape {t.shape}.")
    nodes = t0 + T * np.arange(N + 1)
    return t[:, None] - nodes[None, :]


def sinc(t: np.ndarray | float, T: float) -> np.ndarray:
    """The cardinal function ``S_T(t) = sin(pi t / T) / (pi t / T)`` (6.9).

    Parameters
    ----------
    t : array_like
        Times [s], any shape.
    T : float
        Sample spacing [s], > 0.

    Returns
    -------
    numpy.ndarray
        Same shape as ``t``; ``S_T(0) = 1`` and ``S_T(k T) = 0`` for integers ``k != 0``.
    """
    return np.sinc(np.asarray(t, dtype=float) / T)  # numpy's sinc is sin(pi x)/(pi x)


def interpolation_matrix(
    times: np.ndarray | float, N: int, T: float, t0: float = 0.0
) -> np.ndarray:
    """Matrix of the sinc interpolant (6.4), (6.10) at ``times``.

    Parameters
    ----------
    times : array_like
        Evaluation instants [s], shape ``(m,)``.
    N : int
        Number of intervals; the grid has ``N + 1`` nodes.
    T : float
        Sample spacing [s].
    t0 : float, optional
        First node [s].

    Returns
    -------
    numpy.ndarray
        ``(m, N + 1)``: ``z(times) = matrix @ z_k``.
    """
    _check_grid(N, T)
    return sinc(_offsets(times, N, T, t0), T)


def _sine_moment_antiderivatives(u: np.ndarray, c: float, n_max: int) -> list[np.ndarray]:
    """Antiderivatives ``Js_n(u) = int u^n sin(c u) du`` for ``n = 0..n_max`` (by parts)."""
    cos_cu, sin_cu = np.cos(c * u), np.sin(c * u)
    js = [-cos_cu / c]
    jc = [sin_cu / c]
    for n in range(1, n_max + 1):
        un = u**n
        js.append(-un * cos_cu / c + (n / c) * jc[n - 1])
        jc.append(un * sin_cu / c - (n / c) * js[n - 1])
    return js


def _moments(a: np.ndarray, b: np.ndarray, T: float, m_max: int) -> list[np.ndarray]:
    """``M_m = int_a^b u^m S_T(u) du`` for ``m = 0..m_max``.

    ``M_0`` is the sine-integral formula of SPEC section 7; for ``m >= 1`` the ``1/u`` of the
    sinc cancels against ``u^m``, leaving elementary integrals of ``u^(m-1) sin(pi u / T)``.
    """
    c = math.pi / T
    si_b, _ = sici(c * b)
    si_a, _ = sici(c * a)
    out = [(si_b - si_a) / c]
    if m_max >= 1:
        jb = _sine_moment_antiderivatives(b, c, m_max - 1)
        ja = _sine_moment_antiderivatives(a, c, m_max - 1)
        out.extend((jb[m - 1] - ja[m - 1]) / c for m in range(1, m_max + 1))
    return out


def integration_matrix(
    times: np.ndarray | float, N: int, T: float, order: int = 1, t0: float = 0.0
) -> np.ndarray:
    """Exact ``order``-fold integral of the sinc interpolant from ``t0`` to ``times`` (6.5).

    For ``order = 1`` this is ``int_{t0}^{t} S_T(s - t_k) ds = (T / pi) [Si(pi (t - t_k) / T) -
    Si(pi (t0 - t_k) / T)]``; for ``order = r`` it is the Cauchy repeated integral
    ``int_{t0}^{t} (t - s)^(r-1) / (r-1)! S_T(s - t_k) ds``, so that
    ``z^(-r)(t) = sum_{i<r} z^(-r+i)(t0) (t - t0)^i / i! + (matrix @ z_k)``.

    Parameters
    ----------
    times : array_like
        Upper limits [s], shape ``(m,)``.
    N : int
        Number of intervals (``N + 1`` nodes).
    T : float
        Sample spacing [s].
    order : int, optional
        Number of integrations, ``1..MAX_INTEGRATION_ORDER``.
    t0 : float, optional
        Lower limit, also the first node [s].

    Returns
    -------
    numpy.ndarray
        ``(m, N + 1)`` weights [s^order].

    Raises
    ------
    GridError
        Bad ``N``, ``T`` or ``order``.
    """
    _check_grid(N, T)
    if not isinstance(order, (int, np.integer)) or not 1 <= order <= MAX_INTEGRATION_ORDER:
        raise GridError(
            f"integration order {shown(order)} is not supported; use 1..{MAX_INTEGRATION_ORDER}."
        )
    b = _offsets(times, N, T, t0)  # t - t_k
    a = np.broadcast_to(t0 - (t0 + T * np.arange(N + 1)), b.shape)  # t0 - t_k
    moments = _moments(a, b, T, order - 1)
    # (b - u)^(r-1) expanded binomially: sum_m C(r-1, m) b^(r-1-m) (-u)^m
    r = order - 1
    total = np.zeros_like(b)
    for m in range(r + 1):
        total += comb(r, m) * b ** (r - m) * (-1.0) ** m * moments[m]
    return total / factorial(r)


def derivative_matrix(
    times: np.ndarray | float, N: int, T: float, order: int = 1, t0: float = 0.0
) -> np.ndarray:
    """Derivative of the sinc interpolant at ``times``.

    Parameters
    ----------
    times : array_like
        Evaluation instants [s], shape ``(m,)``.
    N : int
        Number of intervals.
    T : float
        Sample spacing [s].
    order : int, optional
        1 or 2.
    t0 : float, optional
        First node [s].

    Returns
    -------
    numpy.ndarray
        ``(m, N + 1)`` weights [1/s^order]: ``z^(order)(times) = matrix @ z_k``. At the nodes
        these are the classical sinc differentiation matrices, e.g. ``(-1)^(j-k) / ((j - k) T)``
        off the diagonal and 0 on it for ``order = 1``.
    """
    _check_grid(N, T)
    c = math.pi / T
    x = c * _offsets(times, N, T, t0)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)  # avoid 0/0; the series below takes over there
    s, co = np.sin(xs), np.cos(xs)
    if order == 1:
        exact = co / xs - s / xs**2
        series = -x / 3.0 + x**3 / 30.0
        return c * np.where(small, series, exact)
    if order == 2:
        exact = -s / xs - 2.0 * co / xs**2 + 2.0 * s / xs**3
        series = -1.0 / 3.0 + x**2 / 10.0
        return c**2 * np.where(small, series, exact)
    raise GridError(f"derivative order {shown(order)} is not supported; use 1 or 2.")


def sinc_weights(N: int, T: float, order: int = 1) -> np.ndarray:
    """Integration weights at the nodes: ``W[j, k] = (order-fold) int_{t_0}^{t_j} S_T(t - t_k)``.

    Parameters
    ----------
    N : int
        Number of intervals.
    T : float
        Sample spacing [s].
    order : int, optional
        Repeated-integration order (1 = plain integral).

    Returns
    -------
    numpy.ndarray
        ``(N + 1, N + 1)`` [s^order]; row 0 is zero. Depends on ``j - k`` and ``k`` only
        through ``T``: ``W(N, T) = T^order W(N, 1)``.
    """
    return integration_matrix(T * np.arange(N + 1), N, T, order)


def quadrature_weights(N: int, T: float) -> np.ndarray:
    """``w_k = int_{t_0}^{t_N} S_T(t - t_k) dt`` (the last row of :func:`sinc_weights`).

    Parameters
    ----------
    N : int
        Number of intervals.
    T : float
        Sample spacing [s].

    Returns
    -------
    numpy.ndarray
        ``(N + 1,)`` [s], all positive (``Si(pi n) > 0``); interior weights are close to ``T``
        and the two end weights close to ``T / 2``.
    """
    return sinc_weights(N, T, 1)[-1].copy()


def differentiation_weights(N: int, T: float, order: int = 1) -> np.ndarray:
    """Sinc differentiation matrix at the nodes, ``(N + 1, N + 1)`` [1/s^order].

    Parameters
    ----------
    N : int
        Number of intervals.
    T : float
        Sample spacing [s].
    order : int, optional
        1 or 2.

    Returns
    -------
    numpy.ndarray
        ``D[j, k] = d^order/dt^order S_T(t - t_k)`` at ``t = t_j``.
    """
    return derivative_matrix(T * np.arange(N + 1), N, T, order)


def interpolate(
    samples: np.ndarray, times: np.ndarray | float, T: float, t0: float = 0.0
) -> np.ndarray:
    """Evaluate the sinc interpolant of ``samples`` at ``times``.

    Parameters
    ----------
    samples : array_like
        ``(N + 1,)`` or ``(N + 1, n)`` samples on ``t0 + k T``.
    times : array_like
        ``(m,)`` instants [s].
    T : float
        Sample spacing [s].
    t0 : float, optional
        First node [s].

    Returns
    -------
    numpy.ndarray
        ``(m,)`` or ``(m, n)``.
    """
    z = np.asarray(samples, dtype=float)
    return interpolation_matrix(times, z.shape[0] - 1, T, t0) @ z


def lagrange_interpolation_matrix(times: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Lagrange polynomial interpolation (6.8) through ``nodes``, in barycentric form.

    Parameters
    ----------
    times : array_like
        ``(m,)`` evaluation points.
    nodes : array_like
        ``(n,)`` distinct interpolation nodes.

    Returns
    -------
    numpy.ndarray
        ``(m, n)``: ``p(times) = matrix @ f(nodes)``.
    """
    x = np.asarray(nodes, dtype=float)
    t = np.atleast_1d(np.asarray(times, dtype=float))
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    w = 1.0 / diff.prod(axis=1)  # barycentric weights
    d = t[:, None] - x[None, :]
    exact = np.isclose(d, 0.0, atol=1e-14)
    d = np.where(exact, 1.0, d)
    terms = w[None, :] / d
    out = terms / terms.sum(axis=1, keepdims=True)
    hit = exact.any(axis=1)
    out[hit] = exact[hit].astype(float)  # at a node the interpolant is the sample itself
    return out


def local_lagrange_matrix(
    times: np.ndarray | float, N: int, T: float, points: int = 4, t0: float = 0.0
) -> np.ndarray:
    """Piecewise Lagrange interpolation on the grid: each time uses the ``points`` nodes
    nearest to it (the window is shifted inwards at the ends).

    Unlike the sinc interpolant, each row has only ``points`` nonzeros, so a constraint written
    through it couples few samples.

    Parameters
    ----------
    times : array_like
        Evaluation instants [s], shape ``(m,)``, inside ``[t0, t0 + N T]``.
    N : int
        Number of intervals (``N + 1`` nodes).
    T : float
        Sample spacing [s].
    points : int, optional
        Nodes per window, ``2..N + 1`` (2 = linear, 4 = cubic).
    t0 : float, optional
        First node [s].

    Returns
    -------
    numpy.ndarray
        ``(m, N + 1)``: ``z(times) ~ matrix @ z_k``.

    Raises
    ------
    GridError
        Bad grid, ``points`` out of range, or a time outside the grid.
    """
    _check_grid(N, T)
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)):
        raise GridError(f"points = {shown(points)} must be an integer in 2..{N + 1}.")
    if not 2 <= points <= N + 1:
        raise GridError(f"points = {points} must lie in 2..{N + 1} (nodes of the grid).")
    t = np.atleast_1d(np.asarray(times, dtype=float))
    s = (t - t0) / T  # position in node units
    if t.ndim != 1 or np.any(s < -1e-12) or np.any(s > N + 1e-12):
        raise GridError(f"times must be a 1-D array inside [{t0}, {t0 + N * T}] s.")
    first = np.clip(np.floor(s).astype(int) - (points // 2 - 1), 0, N + 1 - points)
    out = np.zeros((t.size, N + 1))
    for i, (ti, lo) in enumerate(zip(t, first, strict=True)):
        window = np.arange(lo, lo + points)
        out[i, window] = lagrange_interpolation_matrix(np.array([ti]), t0 + T * window)[0]
    return out


def _constant_tail(x: np.ndarray) -> np.ndarray:
    """``sum_{m >= 1} sinc(x + m)`` for ``x >= 0`` (units of ``T``), in closed form:
    ``-sin(pi x) / pi * beta(x + 1)`` with ``beta(z) = sum_n (-1)^n / (z + n)`` through digamma
    (the series itself converges only like ``1 / m``)."""
    beta = 0.5 * (digamma((x + 2.0) / 2.0) - digamma((x + 1.0) / 2.0))
    return -np.sin(np.pi * x) / np.pi * beta


def _constant_tail_integral(x: np.ndarray) -> np.ndarray:
    """``int_0^x`` of :func:`_constant_tail` (units of ``T``), Gauss-Legendre per unit
    interval, for ``x >= 0`` elementwise."""
    whole = np.floor(x).astype(int)
    k = np.arange(int(whole.max(initial=0)) + 1)
    s = (_GL_X + 1.0) / 2.0  # the rule on [0, 1]
    unit = _constant_tail(k[:, None] + s[None, :]) @ _GL_W / 2.0
    before = np.concatenate([[0.0], np.cumsum(unit)])[whole]
    frac = x - whole
    part = _constant_tail(whole[:, None] + frac[:, None] * s[None, :]) @ _GL_W * frac / 2.0
    return before + part


def start_tail_matrix(
    times: np.ndarray | float,
    T: float,
    order: int = 0,
    t0: float = 0.0,
    taper: float = START_TAIL_TAPER,
) -> np.ndarray:
    """Contribution of a smooth continuation before ``t0`` to the sinc interpolant (module
    docstring, "Start tails"), or to its integral from ``t0``.

    The interpolant of samples ``z_0..z_N`` with a start tail of value ``c0``, slope ``c1`` and
    curvature ``c2`` is ``sum_k z_k S_T(t - t_k) + sum_{m>=1} z_{-m} S_T(t - t0 + m T)`` with
    ``z_{-m} = c0 + (-c1 m T + c2 (m T)^2 / 2) psi_m``; this returns the second sum's matrix,
    ``tail(times) = matrix @ [c0, c1, c2]``. The constant is not tapered: for ``c1 = c2 = 0``
    the tail is exact for a constant (``sum_k S_T(t - k T) = 1`` over all ``k``); the slope and
    curvature make the continuation twice differentiable at ``t0``.

    Parameters
    ----------
    times : array_like
        Instants ``>= t0`` [s], shape ``(m,)``.
    T : float
        Sample spacing [s].
    order : {0, 1}, optional
        0: values of the tail; 1: its integral from ``t0``.
    t0 : float, optional
        First node [s].
    taper : float, optional
        Width of the taper ``psi_m = exp(-(m / taper)^2)`` [sample spacings].

    Returns
    -------
    numpy.ndarray
        ``(m, 3)``: columns for ``c0``, ``c1``, ``c2``, in [-], [s], [s^2] (order 0) or [s],
        [s^2], [s^3] (order 1).

    Raises
    ------
    GridError
        Bad ``T``, ``order`` or ``taper``, or a time before ``t0``.
    """
    _check_grid(2, T)
    if order not in (0, 1):
        raise GridError(f"start-tail order {shown(order)} is not supported; use 0 or 1.")
    if not (isinstance(taper, (int, float)) and math.isfinite(taper) and taper > 0):
        raise GridError(f"taper = {shown(taper)} must be a positive number of sample spacings.")
    t = np.atleast_1d(np.asarray(times, dtype=float))
    x = (t - t0) / T
    if t.ndim != 1 or np.any(x < -1e-12):
        raise GridError(f"times must be a 1-D array of instants >= t0 = {t0} s.")
    x = np.maximum(x, 0.0)
    m = np.arange(1, int(math.ceil(6.5 * taper)) + 1)  # (m / taper)^2 > 42 beyond: negligible
    psi = np.exp(-((m / taper) ** 2))
    ghosts = np.column_stack([-m * T * psi, (m * T) ** 2 / 2.0 * psi])  # per unit c1, c2
    if order == 0:
        constant = _constant_tail(x)
        poly = np.sinc(x[:, None] + m[None, :]) @ ghosts
    else:
        constant = T * _constant_tail_integral(x)
        si = sici(math.pi * (x[:, None] + m[None, :]))[0] - sici(math.pi * m)[0][None, :]
        poly = (T / math.pi) * si @ ghosts
    return np.column_stack([constant, poly])


@dataclasses.dataclass(frozen=True)
class SincGrid:
    """The uniform collocation grid ``t_k = t0 + k T``, ``k = 0..N`` (6.3), and its weights.

    Attributes
    ----------
    N : int
        Number of intervals, ``>= 2``.
    T : float
        Sample spacing [s], ``> 0``.
    t0 : float
        First node [s].
    """

    N: int
    T: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        _check_grid(self.N, self.T)

    @property
    def horizon(self) -> float:
        """``Tp = N T`` [s]."""
        return self.N * self.T

    @property
    def times(self) -> np.ndarray:
        """Nodes ``t_k`` [s], shape ``(N + 1,)``."""
        return self.t0 + self.T * np.arange(self.N + 1)

    @functools.cached_property
    def quadrature(self) -> np.ndarray:
        """``w_k = int_{t0}^{t_N} S_T(t - t_k) dt`` [s], shape ``(N + 1,)``."""
        return quadrature_weights(self.N, self.T)

    def weights(self, order: int = 1) -> np.ndarray:
        """Node integration weights of :func:`sinc_weights`, ``(N + 1, N + 1)`` [s^order]."""
        return _cached_weights(self.N, float(self.T), order)

    def interpolation(self, times: np.ndarray | float) -> np.ndarray:
        """:func:`interpolation_matrix` on this grid, ``(m, N + 1)``."""
        return interpolation_matrix(times, self.N, self.T, self.t0)

    def integration(self, times: np.ndarray | float, order: int = 1) -> np.ndarray:
        """:func:`integration_matrix` on this grid, ``(m, N + 1)`` [s^order]."""
        return integration_matrix(times, self.N, self.T, order, self.t0)

    def derivative(self, times: np.ndarray | float, order: int = 1) -> np.ndarray:
        """:func:`derivative_matrix` on this grid, ``(m, N + 1)`` [1/s^order]."""
        return derivative_matrix(times, self.N, self.T, order, self.t0)

    def start_tail(self, times: np.ndarray | float, order: int = 0) -> np.ndarray:
        """:func:`start_tail_matrix` on this grid, ``(m, 3)``."""
        return start_tail_matrix(times, self.T, order, self.t0)

    @functools.cached_property
    def start_tail_weights(self) -> np.ndarray:
        """Integrals of the start tail from ``t0`` to every node, ``(N + 1, 3)`` [s, s^2, s^3]
        (row 0 is zero): the start-tail columns beside :meth:`weights` ``(1)``."""
        return start_tail_matrix(self.times, self.T, 1, self.t0)


@functools.lru_cache(maxsize=64)
def _cached_weights(N: int, T: float, order: int) -> np.ndarray:
    out = sinc_weights(N, T, order)
    out.setflags(write=False)  # shared between callers: keep it immutable
    return out
