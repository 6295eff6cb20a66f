"""App. B as numbers: the exponential rates of the helicopter's two loops (Lemmas B.1-B.5) and
the LLC / HLC sample times ``(dTl, dTh)`` they admit (Sec. 5.4.3).

Pure functions of Table 5.1's parameters and gains (no CasADi): :func:`appendix_b` evaluates
everything for a :class:`~switchpot.vehicles.helicopter.gains.HeliControlParameters` and returns
a :class:`SampleTimeBounds` whose :meth:`~SampleTimeBounds.covers` says whether a pair of sample
times is covered; the flight certificate reports it (``sample_times``).

What the text gives, and what is reconstructed here
---------------------------------------------------
The extraction keeps Lemma B.1, the statement and first step of Lemma B.2, Lemma B.4, and
Lemma B.5 up to (B.37); the proof of Lemma B.3 (a page) and (B.38) onwards are lost, and no
rule for the sample times survives beyond Sec. 5.4.3's "``dTh`` and ``dTl`` have been chosen
based on the exponential-decay constants ``lambda_s`` and ``lambda_f``". So:

* **LLC (App. B.1).** ``Wf_x = kr Vr + 1/2 Om^T Im Om + eps s_delta^T Om`` (B.11). Lemma B.1:
  while ``Wf < W_bar = 4 kr (1 - delta^2)`` (B.10), ``2 delta sqrt(Vr) <= |s_delta| <= 2
  sqrt(Vr)`` (B.9). Lemma B.2 (text): ``Wf_x >= kr Vr + mu_min/2 |Om|^2 - 2 eps sqrt(Vr) |Om|``,
  positive definite for ``eps < sqrt(kr mu_min / 2)`` (:func:`attitude_eps_bound`). Lemma B.3
  (reconstructed, :func:`attitude_rate`): along ``Im Om' = -Om x Im Om - kr s_delta - Kw Om``,
  with ``s_delta' = (tr(Rq) I - Rq) Om`` (B.2) and ``|tr(Rq) I - Rq| <= 2`` (a normal matrix
  whose eigenvalues are ``2 cos phi`` and ``1 + cos phi +- i sin phi``),
  ``|Im^-1 (Om x Im Om)| <= (mu_max - mu_min) / (2 mu_min) |Om|^2`` and ``|Om| <= Om_bar =
  sqrt(2 W_bar / mu_min)`` in the region, ``-Wf_x' - lam Wf_x >= a x^2 + b y^2 - 2 c x y`` in
  ``x = sqrt(Vr)``, ``y = |Om|`` with ``a = 4 delta^2 eps kr / mu_max - lam kr``,
  ``b = min_i(Kw_i - lam I_i / 2) - 2 eps``, ``c = eps (max_i |Kw_i / I_i - lam| + (mu_max -
  mu_min) Om_bar / (2 mu_min))``. The certified rate is the largest ``lam`` with ``a, b >= 0``,
  ``a b >= c^2``: then ``Wf_x(t) <= Wf_x(t0) exp(-lam (t - t0))``. The region is invariant for
  starts with ``Wf(t0) < W_bar (1 - r) / (1 + r)``, ``r = eps / eps_max`` (``Wf_x`` lies within
  ``(1 -+ r) Wf``).
* **HLC (App. B.2).** ``Ws_x = kt Un + 1/2 m |v|^2 + eps m rho^T v`` (B.28), positive definite
  for ``eps < sqrt(2 kt / m)`` (B.31) (:func:`translation_eps_bound`). Lemma B.5 as printed to
  (B.34): ``-Ws_x' = (kv - eps m / Rb) |v|^2 + eps kv rho^T v + eps kt / Rb rho^T dUn/drho``,
  and ``rho^T dUn/drho >= 2 lambda_u Un`` (5.22), ``Un >= |rho|^2`` (5.21). The certified rate
  (:func:`translation_rate`) is the largest ``lam`` making ``[[kt (2 lambda_u eps / Rb - lam),
  -eps |kv - lam m| / 2], [., kv - eps m / Rb - lam m / 2]]`` positive semi-definite (in
  ``sqrt(Un)``, ``|v|``). (B.35) is read ``kv = eps m / Rb + alpha_s`` and (B.37) ``alpha_s =
  lambda_u eps m / Rb`` (an epsilon and the ``m`` lost in extraction): combined with (B.31)
  they give (B.38) ``kv < (1 + lambda_u) sqrt(2 kt m) / Rb`` (:func:`kv_upper_bound`), which is
  exactly the bound (5.41) uses (``kv |v| <= 2 kt (1 + lambda_u) / Rb`` with ``|v| <= sqrt(2 kt
  / m)``), so this reading is checked by the text itself.
* **Sample times (reconstructed rule, :func:`sampled_rate`).** Each loop is sampled with its
  input held (zero-order hold). Near its equilibrium the LLC is, per body axis,
  ``I_i th'' = -2 kr th_k - Kw_i th'_k`` (``s_delta = 2 th`` to first order) and the HLC (with
  the LLC ideal, as App. B.2 assumes) ``m xi'' = -2 kt / (lambda_u Rb^2) xi_k - kv v_k``. A
  period ``dT`` is admitted when the period map of that linearisation contracts the state at
  least at the rate the continuous proof certifies, ``-ln(spectral radius) / dT >= lam / 2``
  (``lam`` is the rate of a quadratic Lyapunov function, the state's is half of it): this is
  "chosen based on ``lambda_f``, ``lambda_s``" made a test, and by Lyapunov's indirect method
  the sampled nonlinear loop is then locally exponentially stable at no less than that rate.
  ``lam`` is Table 5.1's ``lambda_f`` / ``lambda_s`` unless the lemmas certify less (then the
  certified one). The two loops must also stay apart in time (Remark 5.9): the sampled LLC must
  be at least ``separation`` (default 10, a decade) times faster than the sampled HLC.

This is a local statement (linearisation) with App. B's in-region rates as the yardstick.
Beside it, a region-wide emulation bound (:func:`emulation_period`; reported, not used by
:meth:`SampleTimeBounds.covers`): with the input held since ``t_k``, ``W' <= -lam W + beta (t -
t_k) sup W`` (:func:`attitude_hold_constant`, :func:`translation_hold_constant` bound the
drift of the held input through the lemmas' quadratic forms), so ``W`` contracts over a period
``T`` from every state of the region while ``exp(-lam T) + u / (1 - u) <= 1``, ``u = beta T^2 /
2``. For Table 5.1 it admits ``dTh <= 0.297 s`` in a 2 m bubble (1 % short of 0.3 s) but only
``dTl <= 0.15 ms``: the LLC's proved rate (0.77 1/s) is tiny against its Lipschitz constants
(``2 kr / mu_min = 351 1/s^2``), so a region-wide argument cannot have been the LLC's rule.

Where the printed numbers stand against this reconstruction (Table 5.1, tested): at the
printed ``eps_f = 0.1913`` Lemma B.3 certifies 0.774 1/s (``Kw = k_w Im``; 0.765 with ``k_w
mu_min I3``), so the printed ``lambda_f = 0.704`` is covered; the best over ``eps`` is 0.775 at
``eps = 0.200``. At the printed ``eps_s = 0.1757`` Lemma B.5 certifies 0.0920 1/s (printed
``lambda_s = 0.0808``, covered; best 0.0949 at ``eps = 0.165``). (B.35) with (B.37) would tie
``eps_s`` to ``kv``: ``eps_s = kv Rb / ((1 + lambda_u) m) = 0.202``, not the printed 0.1757; the
printed pair satisfies (B.31) and (B.38) nonetheless. The sample times: the LLC keeps
``lambda_f / 2`` up to ``dTl = 0.0705 s`` (the roll axis, the same in both readings of ``Kw``;
0.0695 s with the separation from an HLC at 0.3 s); the HLC keeps ``lambda_s / 2`` up to ``dTh
= 10.1 s`` in a 2 m bubble but only 0.206 s in a 0.26 m one (the smallest bubble of the
``heli-path`` run). So Table 5.1's 0.03 s / 0.3 s is covered in the 2 m bubble of Fig. 5.4 and
not in the smallest bubbles of the path of Figs. 5.5b-5.7.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq, minimize_scalar

from switchpot.two_time_scale import FastSubsystem, SecondOrderLoop, SlowSubsystem, TwoTimeScale
from switchpot.vehicles.helicopter.gains import HeliControlParameters

__all__ = [
    "SampleTimeBounds",
    "appendix_b",
    "attitude_eps_bound",
    "attitude_hold_constant",
    "attitude_rate",
    "best_rate",
    "emulation_factor",
    "emulation_period",
    "kv_of_eps",
    "kv_upper_bound",
    "largest_period",
    "potential_hessian_bound",
    "sampled_rate",
    "translation_eps_bound",
    "translation_hold_constant",
    "translation_rate",
]


# -- App. B.1: the LLC ----------------------------------------------------------------------------
def attitude_eps_bound(kr: float, mu_min: float) -> float:
    """Largest cross-term weight for which ``Wf_x`` (B.11) is positive definite (Lemma B.2).

    ``Wf_x >= kr x^2 + mu_min/2 y^2 - 2 eps x y`` (``x = sqrt(Vr)``, ``y = |Omega|``) is
    positive definite iff ``eps^2 < kr mu_min / 2``.

    Parameters
    ----------
    kr : float
        Attitude stiffness [N m].
    mu_min : float
        Smallest principal inertia [kg m^2].

    Returns
    -------
    float
        ``sqrt(kr mu_min / 2)`` [N m s].
    """
    return math.sqrt(kr * mu_min / 2.0)


def _largest_rate(ok: Callable[[float], bool], hi: float) -> float:
    """Largest ``lam`` in ``[0, hi]`` with ``ok(lam)`` (``ok`` holds on an interval from 0)."""
    if not ok(0.0):
        return 0.0
    lo = 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        if hi - lo <= 1e-15 * max(1.0, hi):
            break
    return lo


def attitude_rate(
    eps: float, kr: float, damping: ArrayLike, inertia: ArrayLike, delta_sq: float
) -> float:
    """Exponential rate of ``Wf_x`` certified by (reconstructed) Lemma B.3 [1/s].

    Parameters
    ----------
    eps : float
        Cross-term weight of (B.11) [N m s], ``0 < eps < attitude_eps_bound(kr, mu_min)``.
    kr : float
        Attitude stiffness [N m].
    damping : array_like, shape (3,)
        Diagonal of ``Kw`` [N m s] (both readings of Table 5.1 give a diagonal ``Kw``).
    inertia : array_like, shape (3,)
        ``(Ixx, Iyy, Izz)`` [kg m^2].
    delta_sq : float
        ``delta^2`` of Lemma B.1; the region is ``Wf < 4 kr (1 - delta^2)``.

    Returns
    -------
    float
        The largest ``lam`` with ``-Wf_x' >= lam Wf_x`` in the region (0 when none is
        certified, e.g. ``eps`` outside Lemma B.2's bound). See the module notes.
    """
    Kw = np.asarray(damping, dtype=float).reshape(3)
    I = np.asarray(inertia, dtype=float).reshape(3)  # noqa: E741 (the text's I)
    mu_min, mu_max = float(I.min()), float(I.max())
    if not 0.0 < eps < attitude_eps_bound(kr, mu_min):
        return 0.0
    W_bar = 4.0 * kr * (1.0 - delta_sq)
    gyro = (mu_max - mu_min) / (2.0 * mu_min) * math.sqrt(2.0 * W_bar / mu_min)

    def ok(lam: float) -> bool:
        a = 4.0 * delta_sq * eps * kr / mu_max - lam * kr
        b = float(np.min(Kw - lam * I / 2.0)) - 2.0 * eps
        c = eps * (float(np.max(np.abs(Kw / I - lam))) + gyro)
        return a >= 0.0 and b >= 0.0 and a * b >= c * c

    return _largest_rate(ok, 4.0 * delta_sq * eps / mu_max)


# -- App. B.2: the HLC ----------------------------------------------------------------------------
def translation_eps_bound(kt: float, m: float) -> float:
    """(B.31): ``Ws_x`` (B.28) is positive definite for ``eps < sqrt(2 kt / m)``.

    Parameters
    ----------
    kt : float
        Potential gain [J].
    m : float
        Mass [kg].

    Returns
    -------
    float
        ``sqrt(2 kt / m)`` [m/s].
    """
    return math.sqrt(2.0 * kt / m)


def kv_of_eps(eps: float, m: float, Rb: float, lambda_u: float) -> float:
    """``kv`` of (B.35) with ``alpha_s`` of (B.37): ``(1 + lambda_u) eps m / Rb`` [N s/m].

    Parameters
    ----------
    eps : float
        Cross-term weight of (B.28) [m/s].
    m : float
        Mass [kg].
    Rb : float
        Bubble radius [m].
    lambda_u : float
        Shape of ``Un`` (5.20).
    """
    return (1.0 + lambda_u) * eps * m / Rb


def kv_upper_bound(kt: float, m: float, Rb: float, lambda_u: float) -> float:
    """(B.38): ``kv < (1 + lambda_u) sqrt(2 kt m) / Rb`` [N s/m], i.e. :func:`kv_of_eps` at the
    bound (B.31); the bound (5.41) uses."""
    return kv_of_eps(translation_eps_bound(kt, m), m, Rb, lambda_u)


def translation_rate(
    eps: float, kt: float, kv: float, m: float, Rb: float, lambda_u: float
) -> float:
    """Exponential rate of ``Ws_x`` certified by Lemma B.5 [1/s] (see the module notes).

    Parameters
    ----------
    eps : float
        Cross-term weight of (B.28) [m/s], ``0 < eps < sqrt(2 kt / m)``.
    kt : float
        Potential gain [J].
    kv : float
        Translational damping [N s/m].
    m : float
        Mass [kg].
    Rb : float
        Bubble radius [m].
    lambda_u : float
        Shape of ``Un`` (5.20), in ``(0, 1]``.

    Returns
    -------
    float
        The largest ``lam`` with ``-Ws_x' >= lam Ws_x`` in the bubble (0 when none).
    """
    if not 0.0 < eps < translation_eps_bound(kt, m):
        return 0.0

    def ok(lam: float) -> bool:
        a = kt * (2.0 * lambda_u * eps / Rb - lam)
        b = kv - eps * m / Rb - lam * m / 2.0
        c = 0.5 * eps * abs(kv - lam * m)
        return a >= 0.0 and b >= 0.0 and a * b >= c * c

    return _largest_rate(ok, 2.0 * lambda_u * eps / Rb)


def best_rate(rate: Callable[[float], float], eps_max: float) -> tuple[float, float]:
    """The cross-term weight in ``(0, eps_max)`` that maximises ``rate`` and that rate.

    Parameters
    ----------
    rate : callable
        ``eps -> lam`` (:func:`attitude_rate` or :func:`translation_rate` with the other
        arguments bound).
    eps_max : float
        The positive-definiteness bound (Lemma B.2 or (B.31)).

    Returns
    -------
    (float, float)
        ``(eps, lam)``.
    """
    grid = np.linspace(0.0, eps_max, 401)[1:-1]
    values = [rate(float(e)) for e in grid]
    i = int(np.argmax(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = minimize_scalar(lambda e: -rate(e), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-10})  # fmt: skip
    if -res.fun >= values[i]:
        return float(res.x), float(-res.fun)
    return float(grid[i]), float(values[i])


# -- sampling -------------------------------------------------------------------------------------
def sampled_rate(period: float, mass: float, stiffness: float, damping: float) -> float:
    """Decay rate of ``mass q'' = -stiffness q_k - damping q'_k`` with the input held [1/s].

    The period map over ``period`` is ``Phi = [[1, T], [0, 1]] + [[T^2 / (2 mass)], [T / mass]]
    [-stiffness, -damping]``; the rate is ``-ln(spectral radius of Phi) / T`` (negative: the
    sampled loop diverges).

    Parameters
    ----------
    period : float
        Sample period ``T`` [s], > 0.
    mass : float
        Inertia of the axis [kg or kg m^2].
    stiffness, damping : float
        Feedback gains [N/m, N s/m or N m/rad, N m s/rad].

    Returns
    -------
    float
        The sampled loop's exponential rate of the state [1/s].
    """
    T = float(period)
    phi = np.array(
        [
            [1.0 - stiffness * T * T / (2.0 * mass), T - damping * T * T / (2.0 * mass)],
            [-stiffness * T / mass, 1.0 - damping * T / mass],
        ]
    )
    radius = float(np.max(np.abs(np.linalg.eigvals(phi))))
    return -math.log(radius) / T if radius > 0.0 else math.inf


def largest_period(
    required: float, axes: list[tuple[float, float, float]], t_max: float = 100.0
) -> float:
    """The first period at which some axis' :func:`sampled_rate` falls to ``required`` [s].

    Parameters
    ----------
    required : float
        Rate the sampled loop must keep [1/s], ``>= 0``.
    axes : list of (mass, stiffness, damping)
        One entry per decoupled axis (see :func:`sampled_rate`).
    t_max : float, optional
        Search up to this period [s]; returned when no axis falls below ``required`` before.

    Returns
    -------
    float
        ``T`` with every axis keeping at least ``required`` on ``(0, T]`` (up to the 1e-12
        relative tolerance of the root).
    """

    distinct = sorted(set(axes))  # the HLC's three axes are one

    def margin(T: float) -> float:
        return min(sampled_rate(T, *axis) for axis in distinct) - required

    # 100 points a decade: the rates are smooth in T, a crossing is then refined to 1e-13
    grid = np.geomspace(1e-6, t_max, 801)
    for lo, hi in zip(grid[:-1], grid[1:], strict=True):
        if margin(hi) < 0.0:
            if margin(lo) < 0.0:  # the continuous loop itself is slower than required
                return 0.0
            return float(brentq(margin, lo, hi, xtol=1e-15, rtol=1e-13))
    return t_max


# -- region-wide emulation bounds -----------------------------------------------------------------
def _lower_form_constants(Q1: np.ndarray, a: np.ndarray) -> tuple[float, float, float]:
    """``sqrt`` of ``max z_1^2``, ``max z_2^2`` and ``max (a . z)^2`` over ``z^T Q1 z <= 1``."""
    Qi = np.linalg.inv(Q1)
    return math.sqrt(Qi[0, 0]), math.sqrt(Qi[1, 1]), math.sqrt(float(a @ Qi @ a))


def attitude_hold_constant(
    eps: float, kr: float, damping: ArrayLike, inertia: ArrayLike, delta_sq: float
) -> float:
    """``beta_f`` [1/s^2]: with the LLC torque held since ``t_k``, ``|Wf_x' - Wf_x'|_cont| <=
    beta_f (t - t_k) sup Wf_x`` in the region ``Wf < 4 kr (1 - delta^2)``.

    ``Wf_x'`` gains ``(Omega + eps Im^-1 s_delta)^T (tau_k - tau)``; ``|s_delta - s_delta_k| <=
    2 (t - t_k) sup |Omega|``, ``|Omega - Omega_k| <= (t - t_k) sup |Omega'|`` with ``Im Omega' =
    -Omega x Im Omega + tau_k``; every norm is bounded by ``sqrt(Wf_x)`` through the lower form of
    Lemma B.2, ``Wf_x >= kr x^2 + mu_min/2 y^2 - 2 eps x y``.

    Parameters
    ----------
    eps, kr, damping, inertia, delta_sq
        As :func:`attitude_rate`.

    Returns
    -------
    float
        ``beta_f`` (``inf`` when ``eps`` is outside Lemma B.2's bound).
    """
    Kw = np.asarray(damping, dtype=float).reshape(3)
    I = np.asarray(inertia, dtype=float).reshape(3)  # noqa: E741 (the text's I)
    mu_min, mu_max = float(I.min()), float(I.max())
    if not 0.0 < eps < attitude_eps_bound(kr, mu_min):
        return math.inf
    Q1 = np.array([[kr, -eps], [-eps, mu_min / 2.0]])
    cx, cy, ca = _lower_form_constants(Q1, np.array([2.0 * eps / mu_min, 1.0]))
    omega_bar = math.sqrt(2.0 * 4.0 * kr * (1.0 - delta_sq) / mu_min)
    norm_kw = float(np.max(Kw))
    spin = (mu_max - mu_min) / 2.0 * omega_bar * cy  # |Omega x Im Omega| per sqrt(W)
    return ca * (2.0 * kr * cy + norm_kw / mu_min * (spin + 2.0 * kr * cx + norm_kw * cy))


def potential_hessian_bound(lambda_u: float) -> float:
    """``max |d^2 Un / drho^2|`` over the closed unit ball (spectral norm), Un of (5.20).

    ``Un = f(|rho|^2)``, ``f(n) = n / (lambda_u + (1 - lambda_u) n)``: the Hessian ``2 f' I + 4
    f'' rho rho^T`` has the eigenvalues ``2 f'`` and ``2 f' + 4 f'' n``.
    """
    n = np.linspace(0.0, 1.0, 2001)
    den = lambda_u + (1.0 - lambda_u) * n
    f1 = lambda_u / den**2
    f2 = -2.0 * lambda_u * (1.0 - lambda_u) / den**3
    return float(np.max(np.maximum(np.abs(2.0 * f1), np.abs(2.0 * f1 + 4.0 * f2 * n))))


def translation_hold_constant(
    eps: float, kt: float, kv: float, m: float, Rb: float, lambda_u: float
) -> float:
    """``beta_s`` [1/s^2]: with the HLC force held since ``t_k`` (the LLC ideal), ``|Ws_x' -
    Ws_x'|_cont| <= beta_s (t - t_k) sup Ws_x`` in the bubble.

    ``Ws_x'`` gains ``(v + eps rho)^T (F_k - F)``, ``F = -kt / Rb dUn/drho - kv v``;
    ``|dUn/drho(rho) - dUn/drho(rho_k)| <= H |rho - rho_k|`` (:func:`potential_hessian_bound`),
    ``|rho - rho_k| <= (t - t_k) sup |v| / Rb``, ``|v - v_k| <= (t - t_k) |F_k| / m`` with
    ``|dUn/drho| <= 2 |rho| / lambda_u`` (5.23); norms through ``Ws_x >= kt Un + m/2 |v|^2 - eps m
    sqrt(Un) |v|`` and ``|rho| <= sqrt(Un)`` (5.21).

    Parameters
    ----------
    eps, kt, kv, m, Rb, lambda_u
        As :func:`translation_rate`.

    Returns
    -------
    float
        ``beta_s`` (``inf`` when ``eps`` is outside (B.31)).
    """
    if not 0.0 < eps < translation_eps_bound(kt, m):
        return math.inf
    Q1 = np.array([[kt, -eps * m / 2.0], [-eps * m / 2.0, m / 2.0]])
    cr, cv, ca = _lower_form_constants(Q1, np.array([eps, 1.0]))
    H = potential_hessian_bound(lambda_u)
    return ca * (kt * H / Rb**2 * cv + kv / m * (2.0 * kt / (Rb * lambda_u) * cr + kv * cv))


def emulation_factor(period: float, rate: float, beta: float) -> float:
    """Bound on ``W(t_k + T) / W(t_k)`` of a loop with its input held for ``T`` [s].

    From ``W' <= -rate W + beta (t - t_k) M``, ``M = sup W`` over the period: ``M <= W_k / (1 -
    u)`` and ``W(t_k + T) <= W_k (exp(-rate T) + u / (1 - u))``, ``u = beta T^2 / 2``.

    Parameters
    ----------
    period : float
        ``T`` [s].
    rate : float
        Continuous rate of ``W`` [1/s] (:func:`attitude_rate`, :func:`translation_rate`).
    beta : float
        Hold constant [1/s^2] (:func:`attitude_hold_constant`, :func:`translation_hold_constant`).

    Returns
    -------
    float
        The factor (``inf`` when ``u >= 1``); below 1: the sampled loop contracts ``W``.
    """
    u = beta * period**2 / 2.0
    return math.exp(-rate * period) + u / (1.0 - u) if u < 1.0 else math.inf


def emulation_period(rate: float, beta: float) -> float:
    """Largest hold ``T`` [s] with :func:`emulation_factor` ``<= 1`` (0 when ``rate <= 0``)."""
    if not (rate > 0.0 and math.isfinite(beta)):
        return 0.0
    if beta <= 0.0:
        return math.inf
    top = math.sqrt(2.0 / beta) * (1.0 - 1e-12)  # u < 1 below it

    def excess(T: float) -> float:
        return emulation_factor(T, rate, beta) - 1.0

    if excess(top) <= 0.0:
        return top
    return float(brentq(excess, 1e-12 * top, top, xtol=1e-16, rtol=1e-13))


# -- the result -----------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SampleTimeBounds:
    """App. B's bounds for one parameter set and bubble, and the sample times they admit.

    Rates are those of the quadratic Lyapunov functions ``Wf_x`` (B.11) and ``Ws_x`` (B.28)
    [1/s]; the states decay at half of them.

    Attributes
    ----------
    damping : str
        The ``Kw`` reading (``"inertia"`` or ``"isotropic"``).
    Kw : tuple of float
        Diagonal of ``Kw`` [N m s].
    mu_min, mu_max : float
        Smallest and largest principal inertia [kg m^2].
    region_Wf : float
        ``4 kr (1 - delta^2)`` [J] (B.10): the LLC bounds hold while ``Wf`` stays below it.
    Omega_max : float
        ``sqrt(2 region_Wf / mu_min)`` [rad/s], the largest rate in that region.
    eps_f_max : float
        Lemma B.2's bound on ``eps_f`` [N m s].
    eps_f : float
        Table's ``eps_f`` [N m s].
    lambda_f_certified : float
        Lemma B.3's rate at ``eps_f`` [1/s].
    eps_f_best, lambda_f_best : float
        The ``eps_f`` maximising Lemma B.3's rate, and that rate.
    start_Wf_max : float
        Largest ``Wf(t0)`` [J] for which the trajectory provably stays in the region
        (``region_Wf (1 - r) / (1 + r)``, ``r = eps_f / eps_f_max``).
    Rb : float
        Bubble radius of the HLC bounds [m].
    eps_s_max : float
        (B.31) [m/s].
    eps_s : float
        Table's ``eps_s`` [m/s].
    lambda_s_certified : float
        Lemma B.5's rate at ``eps_s`` in this bubble [1/s] (0: ``eps_s`` does not fit it).
    eps_s_best, lambda_s_best : float
        The ``eps_s`` maximising Lemma B.5's rate in this bubble, and that rate.
    kv_max : float
        (B.38) [N s/m]; ``kv_ok`` says ``kv < kv_max``.
    kv_ok : bool
    eps_s_from_kv : float
        ``eps_s`` that (B.35) with (B.37) ties to Table's ``kv`` [m/s].
    lambda_f, lambda_s : float
        The rates the sample times must keep: Table's ``lambda_f`` / ``lambda_s``, or the
        certified best when that is smaller [1/s].
    fast_axes, slow_axes : tuple of (float, float, float)
        ``(inertia, stiffness, damping)`` of the linearised LLC (roll, pitch, yaw) and HLC
        (one per translation axis, all equal) used by :func:`sampled_rate`.
    dTl_max, dTh_max : float
        Largest LLC / HLC periods keeping ``lambda_f / 2`` / ``lambda_s / 2`` [s].
    separation : float
        Required ratio of the sampled LLC rate to the sampled HLC rate (Remark 5.9).
    beta_f, beta_s : float
        Hold constants [1/s^2] of :func:`attitude_hold_constant` (at ``eps_f``) and
        :func:`translation_hold_constant` (at ``eps_s``, or ``eps_s_best`` when ``eps_s``
        certifies nothing in this bubble).
    dTl_region, dTh_region : float
        Region-wide (emulation) bounds [s]: holding the LLC (HLC) input for at most this long
        keeps ``Wf_x`` (``Ws_x``) contracting from every state of the region, at the certified
        rates (:func:`emulation_period`). Sufficient and far more conservative than
        ``dTl_max``, ``dTh_max``; reported, not used by :meth:`covers`.
    """

    damping: str
    Kw: tuple[float, float, float]
    mu_min: float
    mu_max: float
    region_Wf: float
    Omega_max: float
    eps_f_max: float
    eps_f: float
    lambda_f_certified: float
    eps_f_best: float
    lambda_f_best: float
    start_Wf_max: float
    Rb: float
    eps_s_max: float
    eps_s: float
    lambda_s_certified: float
    eps_s_best: float
    lambda_s_best: float
    kv_max: float
    kv_ok: bool
    eps_s_from_kv: float
    lambda_f: float
    lambda_s: float
    fast_axes: tuple[tuple[float, float, float], ...]
    slow_axes: tuple[tuple[float, float, float], ...]
    dTl_max: float
    dTh_max: float
    separation: float
    beta_f: float
    beta_s: float
    dTl_region: float
    dTh_region: float

    def fast_rate(self, dt_low: float) -> float:
        """Slowest axis' rate of the LLC sampled every ``dt_low`` [s], [1/s] (state)."""
        return min(sampled_rate(dt_low, *a) for a in self.fast_axes)

    def slow_rate(self, dt_high: float) -> float:
        """Rate of the HLC sampled every ``dt_high`` [s], [1/s] (state)."""
        return min(sampled_rate(dt_high, *a) for a in self.slow_axes)

    def dTl_limit(self, dt_high: float) -> float:
        """Largest LLC period covered together with the HLC period ``dt_high`` [s], [s].

        ``dTl_max`` lowered by the separation: the first ``dt_low`` at which the sampled LLC
        rate falls to ``max(lambda_f / 2, separation * slow_rate(dt_high))``, at most
        ``dt_high``; 0 when ``dt_high`` itself is not covered.
        """
        if not 0.0 < dt_high <= self.dTh_max:
            return 0.0
        required = max(self.lambda_f / 2.0, self.separation * self.slow_rate(dt_high))
        return min(largest_period(required, list(self.fast_axes)), dt_high)

    def coverage(self, dt_low: float, dt_high: float) -> float:
        """How far the pair ``(dt_low, dt_high)`` [s] uses the theory's room: covered iff <= 1.

        The largest of ``dt_low / dTl_max``, ``dt_high / dTh_max``, ``dt_low / dt_high`` and
        ``separation * slow_rate(dt_high) / fast_rate(dt_low)`` (``inf`` for a period that is not
        positive or a sampled LLC that does not decay).
        """
        if not (dt_low > 0.0 and dt_high > 0.0):
            return math.inf
        fast = self.fast_rate(dt_low)
        ratio = self.separation * self.slow_rate(dt_high) / fast if fast > 0.0 else math.inf
        return max(
            dt_low / self.dTl_max if self.dTl_max > 0.0 else math.inf,
            dt_high / self.dTh_max if self.dTh_max > 0.0 else math.inf,
            dt_low / dt_high,
            ratio,
        )

    def covers(self, dt_low: float, dt_high: float) -> bool:
        """Whether the theory covers the LLC period ``dt_low`` and HLC period ``dt_high`` [s].

        Covered when ``dt_low <= dTl_max``, ``dt_high <= dTh_max``, ``dt_low <= dt_high`` and
        the sampled LLC is at least :attr:`separation` times faster than the sampled HLC
        (:meth:`coverage` ``<= 1``). That ``dt_high`` is a whole multiple of ``dt_low`` is the
        implementation's demand, checked by :class:`HeliControlParameters`, not the theory's.
        """
        return self.coverage(dt_low, dt_high) <= 1.0

    def covers_region(self, dt_low: float, dt_high: float) -> bool:
        """Whether the region-wide emulation bounds cover ``(dt_low, dt_high)`` [s]."""
        return 0.0 < dt_low <= self.dTl_region and 0.0 < dt_high <= self.dTh_region

    def time_scales(self) -> TwoTimeScale:
        """Sec. 2.4's form of the helicopter (continuous loops, linearised as :attr:`fast_axes`,
        :attr:`slow_axes`).

        Fast: the attitude ``(R, Omega)``, attitude-controlled by the LLC (5.12), one channel per
        body axis ``I_i th'' = -2 kr th - Kw_i th'``. Slow: the position, driven by the bubble
        potential ``Un`` (5.20) through the HLC's reference attitude (5.24), ``m xi'' = -2 kt /
        (lambda_u Rb^2) xi - kv v`` with the LLC ideal. Table 5.1: ``lambda_f = 10.43`` 1/s (the
        yaw axis), ``lambda_s = kv / (2 m) = 0.0909`` 1/s in every bubble (underdamped),
        ``eps = 0.0087``. App. B's Lyapunov rates, the text's ``lambda_f``, ``lambda_s``, are
        lower bounds far below these (for Table 5.1 their ratio is
        :data:`~switchpot.two_time_scale.SEPARATION_LIMIT`).
        """
        fast = FastSubsystem(
            ("R", "Omega"),
            "attitude-controlled",
            tuple(
                SecondOrderLoop(stiffness, damping, inertia, name=f"{axis} (5.12)")
                for axis, (inertia, stiffness, damping) in zip(
                    ("roll", "pitch", "yaw"), self.fast_axes, strict=True
                )
            ),
        )
        mass, stiffness, damping = self.slow_axes[0]  # the three translation axes are equal
        slow = SlowSubsystem(
            ("p", "v"),
            "Un = |rho|^2 / (|rho|^2 + lambda_u (1 - |rho|^2)) (5.20), f_d (5.24)",
            (SecondOrderLoop(stiffness, damping, mass, name="translation (5.24)"),),
        )
        return TwoTimeScale(fast, slow)

    def report(self, dt_low: float, dt_high: float) -> dict[str, float | bool | str]:
        """JSON-able numbers of the pair ``(dt_low, dt_high)`` [s] against the bounds."""
        return {
            "damping": self.damping,
            "dTl_s": dt_low,
            "dTh_s": dt_high,
            "dTl_max_s": self.dTl_max,
            "dTh_max_s": self.dTh_max,
            "dTl_limit_s": self.dTl_limit(dt_high),
            "Rb_m": self.Rb,
            "lambda_f_per_s": self.lambda_f,
            "lambda_s_per_s": self.lambda_s,
            "lambda_f_certified_per_s": self.lambda_f_certified,
            "lambda_s_certified_per_s": self.lambda_s_certified,
            "sampled_fast_rate_per_s": self.fast_rate(dt_low),
            "sampled_slow_rate_per_s": self.slow_rate(dt_high),
            "separation_required": self.separation,
            "coverage": self.coverage(dt_low, dt_high),
            "covered": self.covers(dt_low, dt_high),
            "dTl_region_max_s": self.dTl_region,
            "dTh_region_max_s": self.dTh_region,
            "covered_region_wide": self.covers_region(dt_low, dt_high),
        }


def appendix_b(
    params: HeliControlParameters,
    m: float,
    inertia: ArrayLike,
    Rb: float | None = None,
    *,
    separation: float = 10.0,
) -> SampleTimeBounds:
    """Evaluate App. B for a parameter set and bubble radius (see the module notes).

    Parameters
    ----------
    params : HeliControlParameters
        Gains (Table 5.1 by default): ``kr``, ``k_w`` and ``damping``, ``delta_sq``,
        ``eps_f``, ``lambda_f``, ``kt``, ``kv``, ``lambda_u``, ``eps_s``, ``lambda_s``.
    m : float
        Mass [kg].
    inertia : array_like, shape (3,)
        ``(Ixx, Iyy, Izz)`` [kg m^2].
    Rb : float, optional
        Bubble radius [m] of the HLC bounds; default ``params.Rb`` (Table 5.1: 2 m). The
        linearised HLC stiffness grows as ``1 / Rb^2``, so a path's smallest bubble governs.
    separation : float, optional
        Required ratio of the sampled LLC and HLC rates (Remark 5.9's "high enough").

    Returns
    -------
    SampleTimeBounds
    """
    P = params
    Rb = P.Rb if Rb is None else float(Rb)
    I = np.asarray(inertia, dtype=float).reshape(3)  # noqa: E741 (the text's I)
    Kw = np.diag(P.damping_matrix(I)).copy()
    mu_min, mu_max = float(I.min()), float(I.max())
    region = 4.0 * P.kr * (1.0 - P.delta_sq)

    def f_rate(e: float) -> float:
        return attitude_rate(e, P.kr, Kw, I, P.delta_sq)

    def s_rate(e: float) -> float:
        return translation_rate(e, P.kt, P.kv, m, Rb, P.lambda_u)

    eps_f_max = attitude_eps_bound(P.kr, mu_min)
    eps_s_max = translation_eps_bound(P.kt, m)
    eps_f_best, lam_f_best = best_rate(f_rate, eps_f_max)
    eps_s_best, lam_s_best = best_rate(s_rate, eps_s_max)
    r = P.eps_f / eps_f_max
    lam_f = min(P.lambda_f, lam_f_best)
    lam_s = min(P.lambda_s, lam_s_best)
    lam_f_cert, lam_s_cert = f_rate(P.eps_f), s_rate(P.eps_s)
    # the region-wide bounds at the printed weights, or the best when the printed one certifies
    # nothing (a small bubble)
    eps_s_hold, lam_s_hold = (P.eps_s, lam_s_cert) if lam_s_cert > 0 else (eps_s_best, lam_s_best)
    beta_f = attitude_hold_constant(P.eps_f, P.kr, Kw, I, P.delta_sq)
    beta_s = translation_hold_constant(eps_s_hold, P.kt, P.kv, m, Rb, P.lambda_u)
    fast = tuple((float(I[i]), 2.0 * P.kr, float(Kw[i])) for i in range(3))
    slow = ((m, 2.0 * P.kt / (P.lambda_u * Rb**2), P.kv),) * 3
    return SampleTimeBounds(
        damping=P.damping,
        Kw=(float(Kw[0]), float(Kw[1]), float(Kw[2])),
        mu_min=mu_min,
        mu_max=mu_max,
        region_Wf=region,
        Omega_max=math.sqrt(2.0 * region / mu_min),
        eps_f_max=eps_f_max,
        eps_f=P.eps_f,
        lambda_f_certified=lam_f_cert,
        eps_f_best=eps_f_best,
        lambda_f_best=lam_f_best,
        start_Wf_max=region * (1.0 - r) / (1.0 + r) if r < 1.0 else 0.0,
        Rb=Rb,
        eps_s_max=eps_s_max,
        eps_s=P.eps_s,
        lambda_s_certified=lam_s_cert,
        eps_s_best=eps_s_best,
        lambda_s_best=lam_s_best,
        kv_max=kv_upper_bound(P.kt, m, Rb, P.lambda_u),
        kv_ok=bool(P.kv < kv_upper_bound(P.kt, m, Rb, P.lambda_u)),
        eps_s_from_kv=P.kv * Rb / ((1.0 + P.lambda_u) * m),
        lambda_f=lam_f,
        lambda_s=lam_s,
        fast_axes=fast,
        slow_axes=slow,
        dTl_max=largest_period(lam_f / 2.0, list(fast)),
        dTh_max=largest_period(lam_s / 2.0, list(slow)),
        separation=separation,
        beta_f=beta_f,
        beta_s=beta_s,
        dTl_region=emulation_period(lam_f_cert, beta_f),
        dTh_region=emulation_period(lam_s_hold, beta_s),
    )
