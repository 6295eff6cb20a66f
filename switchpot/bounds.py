"""Gain bounds of the potential-based law (SPEC section 2, dissertation Sec. 2.3.2 and 3.3-3.4).

The law (2.35) ``tau = -B (Kp h'(U_inf) S^T dU_inf/dq + Kd nu)`` keeps the vehicle in its bubble
if ``Kp (1 - U_Sigma(q0)) > U_KE(nu0)`` (2.24), keeps the kinetic energy below ``U_KE_max`` if
``Kp U_Sigma(q0) + U_KE(nu0) < U_KE_max`` (2.33), and keeps ``|tau|_2 <= tau_max`` if
``tau_max / |B|_m >= Kp chi_m`` (2.45), with ``Kd = alpha_hat sqrt(Kp)``, ``alpha_hat <=
alpha_hat_m``, and

- ``chi1(q) = h'(U_inf) |S^T dU_inf/dq|_2`` (2.41), ``chi2bar(q) = sqrt(1 - U_Sigma(q))`` (2.43),
- ``chi_m = max over the closed bubble of chi1 + alpha_hat_m chi2bar / sqrt(mu)`` (2.45),
- ``2 mu`` = smallest eigenvalue of ``S^T M S`` over the bubble, ``|B|_m = max_q |B(q)|_2``.

Maximisations are numerical (:func:`maximise`): the objective is a ``casadi.Function`` of a box
variable ``z``, evaluated on a grid in one vectorised call (``Function.map``), then refined by
``scipy.optimize.minimize`` (L-BFGS-B, exact CasADi gradient) from the best grid points. Each
result is kept on disk beside the model cache (:mod:`switchpot.codegen.records`), keyed by the
objective itself (its serialised expression: the model's functions, the potential, the
parameters and the radius are all in it), the box, the search settings and the library
versions, so a later run loads the same float instead of searching again (0.1-0.3 s each).

Everything here takes a compiled model and a potential and knows no vehicle. The unicycle's
control entries of Table 3.1, its ``chi_m`` (Fig. 3.2) and its speed suprema (Table 3.2) are in
:mod:`switchpot.vehicles.unicycle.gains`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.errors import InfeasibleGainError, SwitchpotError
from switchpot.potentials import analytical_switch, analytical_switch_slope

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "GainInterval",
    "Maximum",
    "B_norm_m",
    "chi_function",
    "chi_m",
    "damping_gain",
    "gain_interval",
    "gain_interval_ends",
    "kinematic_speed_suprema",
    "kinetic_energy_feasible",
    "kinetic_energy_speed_limits",
    "maximise",
    "mu",
    "torque_feasible",
]


# -- inertia and input-matrix bounds ----------------------------------------------------------
def _configurations(configurations: ArrayLike, n: int) -> np.ndarray:
    Q = np.atleast_2d(np.asarray(configurations, dtype=float))
    if Q.shape[1] != n:
        raise SwitchpotError(
            f"configurations must have shape (N, {n}) (one q per row); got {Q.shape}."
        )
    return Q


def _map_matrix(f: ca.Function, Q: np.ndarray) -> np.ndarray:
    """Evaluate a matrix-valued ``f(q)`` at each row of ``Q``; shape ``(N, r, c)``."""
    r, c = f.size_out(0)
    out = np.asarray(f.map(Q.shape[0])(Q.T))  # (r, c*N), blocks side by side
    return out.reshape(r, Q.shape[0], c).transpose(1, 0, 2)


def mu(model: CompiledModel, configurations: ArrayLike) -> float:
    """Half the smallest eigenvalue of ``S^T M S`` over given configurations, ``mu`` (2.38).

    ``U_KE >= mu |nu|^2`` at all of them. When ``S^T M S`` depends on ``q``, pass samples that
    cover the bubble (and the range of the coordinates it does not bound, e.g. a steering angle).

    Parameters
    ----------
    model : CompiledModel
        Must have ``STMS(q)``.
    configurations : array_like
        Configurations ``q``, shape ``(N, n)`` or ``(n,)``.

    Returns
    -------
    float
        ``mu`` [kg, kg m^2 or mixed, as ``S^T M S``].
    """
    Q = _configurations(configurations, model.STMS.size1_in(0))
    mats = _map_matrix(model.STMS, Q)
    return float(0.5 * np.linalg.eigvalsh(0.5 * (mats + mats.transpose(0, 2, 1)))[:, 0].min())


def B_norm_m(model: CompiledModel, configurations: ArrayLike) -> float:
    """Largest spectral norm of ``B(q) = (S^T E)^{-1}`` over given configurations, ``|B|_m``.

    Parameters
    ----------
    model : CompiledModel
        Must have ``B(q)`` (fully actuated reduced system, ``m = n - k``).
    configurations : array_like
        Configurations ``q``, shape ``(N, n)`` or ``(n,)``.

    Returns
    -------
    float
        ``max |B(q)|_2`` [1/m or 1, as ``B``].
    """
    if "B" not in model.functions:
        raise SwitchpotError(
            f"{model.name} has no B = (S^T E)^-1 (it is not fully actuated, m < n - k); the "
            "potential-based law (2.35) needs it."
        )
    Q = _configurations(configurations, model.B.size1_in(0))
    return float(np.linalg.norm(_map_matrix(model.B, Q), ord=2, axis=(1, 2)).max())


# -- numerical maximisation over a box --------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)  # holds arrays: compare fields
class Maximum:
    """Result of :func:`maximise`.

    Attributes
    ----------
    value : float
        Refined maximum.
    argmax : numpy.ndarray
        Where it is attained, shape ``(d,)``.
    grid_value : float
        Best value on the grid (``<= value``).
    grid_points : int
        Number of grid points evaluated.
    """

    value: float
    argmax: np.ndarray
    grid_value: float
    grid_points: int


#: Bump when :func:`maximise` searches differently (grid, refinement): every kept maximum is
#: then recomputed once.
MAXIMISE_VERSION = "1"


def maximise(
    fn: ca.Function,
    lower: Sequence[float],
    upper: Sequence[float],
    *,
    grid: int | Sequence[int] = 41,
    starts: int = 4,
    cache: bool = True,
    label: Mapping[str, Any] | None = None,
) -> Maximum:
    """Maximise a scalar ``fn(z)`` over the box ``lower <= z <= upper``: grid, then refine.

    Parameters
    ----------
    fn : casadi.Function
        ``z[d] -> scalar``, built from SX (differentiable almost everywhere).
    lower, upper : sequence of float
        Box bounds, length ``d``, ``lower <= upper``.
    grid : int or sequence of int, optional
        Points per dimension of the uniform grid (bounds included).
    starts : int, optional
        Number of best grid points from which L-BFGS-B refines.
    cache : bool, optional
        Load the result from the disk cache when it was computed before, and keep it there
        (default True; ``$SWITCHPOT_NO_GAIN_CACHE=1`` turns it off everywhere). The key is the
        serialised ``fn`` with the box, the settings and the CasADi, SciPy and NumPy versions;
        a loaded result is the computed one bit for bit.
    label : mapping, optional
        What the maximum is (``{"bound": "chi_m", "kind": "A", "R": 0.3, ...}``, JSON-able),
        written into the record for a person reading the cache and part of its key.

    Returns
    -------
    Maximum

    Raises
    ------
    SwitchpotError
        ``fn`` is not finite somewhere on the grid (an undefined gradient, a point outside the
        bubble): the bound would be meaningless.
    """
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    d = lo.size
    counts = [int(grid)] * d if np.isscalar(grid) else [int(g) for g in grid]
    from switchpot.codegen import records

    path = None
    if cache and records.enabled():
        key = _maximum_key(fn, lo, hi, counts, int(starts), label)
        if key is not None:
            path = records.record_path("maxima", fn.name(), key)
            kept = records.read_record(
                path, lambda data: _maximum_from(data, key, lo, hi, counts)
            )
            if kept is not None:
                return kept
    found = _search(fn, lo, hi, counts, starts)
    if path is not None:
        records.write_record(path, _maximum_record(found, key, fn.name(), label))
    return found


def _search(
    fn: ca.Function, lo: np.ndarray, hi: np.ndarray, counts: list[int], starts: int
) -> Maximum:
    """:func:`maximise`'s grid search and L-BFGS-B refinement (no cache)."""
    d = lo.size
    axes = [np.linspace(a, b, g) for a, b, g in zip(lo, hi, counts, strict=True)]
    Z = np.stack(np.meshgrid(*axes, indexing="ij"), axis=0).reshape(d, -1)
    values = np.asarray(fn.map(Z.shape[1])(Z)).ravel()
    if not np.all(np.isfinite(values)):
        bad = Z[:, ~np.isfinite(values)][:, 0]
        raise SwitchpotError(
            f"{fn.name()} is not finite at z = {bad.tolist()} (and maybe elsewhere); the "
            "maximisation needs a finite objective on the closed box."
        )
    z = ca.SX.sym("z", d)
    value_and_grad = ca.Function("vg", [z], [fn(z), ca.gradient(fn(z), z)])

    def negative(zk: np.ndarray) -> tuple[float, np.ndarray]:
        f, g = value_and_grad(zk)
        return -float(f), -np.asarray(g, dtype=float).ravel()

    from scipy import optimize  # 0.3 s to import: only when a bound is computed

    order = np.argsort(values)[::-1][: max(1, int(starts))]
    best_value, best_z = float(values[order[0]]), Z[:, order[0]].copy()
    for k in order:
        res = optimize.minimize(
            negative, Z[:, k], jac=True, method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True))
        )
        if np.isfinite(res.fun) and -res.fun > best_value:
            best_value, best_z = float(-res.fun), np.asarray(res.x, dtype=float)
    best_z.setflags(write=False)
    return Maximum(best_value, best_z, float(values[order[0]]), int(Z.shape[1]))


def _maximum_key(
    fn: ca.Function,
    lo: np.ndarray,
    hi: np.ndarray,
    counts: list[int],
    starts: int,
    label: Mapping[str, Any] | None,
) -> str | None:
    """The hash of everything :func:`maximise`'s result depends on, or ``None`` for an objective
    CasADi cannot serialise (an external function): that one is always computed."""
    import scipy  # the package alone (13 ms), for its version: optimize is imported on a miss

    try:
        expression = fn.serialize()
    except RuntimeError:
        return None
    digest = hashlib.sha256()
    for part in (
        f"maximise {MAXIMISE_VERSION}",
        f"casadi {ca.__version__} scipy {scipy.__version__} numpy {np.__version__}",
        expression,
        # repr: shortest round-trip form, so two boxes differing in the last bit differ here
        repr((lo.tolist(), hi.tolist(), counts, starts)),
        json.dumps(label or {}, sort_keys=True),
    ):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:32]


def _maximum_record(
    found: Maximum, key: str, name: str, label: Mapping[str, Any] | None
) -> dict[str, Any]:
    return {
        "key": key,
        "objective": name,
        "label": dict(label or {}),
        "value": found.value,
        "argmax": found.argmax.tolist(),
        "grid_value": found.grid_value,
        "grid_points": found.grid_points,
    }


def _maximum_from(
    data: dict[str, Any], key: str, lo: np.ndarray, hi: np.ndarray, counts: list[int]
) -> Maximum:
    """A kept maximum, checked against what its key promises (raises ``ValueError``,
    ``KeyError`` or ``TypeError`` otherwise: the caller then recomputes it)."""
    if data["key"] != key:
        raise ValueError(f"its key is {data['key']!r}, not {key!r}")
    numbers = (data["value"], data["grid_value"], *data["argmax"])
    if not all(type(v) is float and math.isfinite(v) for v in numbers):  # noqa: E721
        raise TypeError("value, grid_value and argmax must be finite floats")
    argmax = np.array(data["argmax"], dtype=float)
    slack = 1e-9 * (1 + np.maximum(np.abs(lo), np.abs(hi)))  # L-BFGS-B ends on the box
    if argmax.shape != lo.shape or not np.all((lo - slack <= argmax) & (argmax <= hi + slack)):
        raise ValueError(f"argmax {data['argmax']} is not a point of the box")
    if data["grid_points"] != math.prod(counts) or not data["value"] >= data["grid_value"]:
        raise ValueError("its grid size or grid value does not fit the search")
    argmax.setflags(write=False)
    return Maximum(data["value"], argmax, data["grid_value"], int(data["grid_points"]))


# -- chi (2.41)-(2.45) -------------------------------------------------------------------------
def _split_potential(potential: ca.Function, n: int) -> int:
    """Check ``potential(q[n], theta_p) -> scalar``; returns ``len(theta_p)``."""
    if potential.n_in() not in (1, 2) or potential.size1_in(0) != n:
        raise SwitchpotError(
            f"the potential must be a casadi.Function (q[{n}]) or (q[{n}], parameters) -> U_inf; "
            f"got inputs {[potential.size_in(i) for i in range(potential.n_in())]}."
        )
    if potential.size_out(0) != (1, 1):
        raise SwitchpotError(f"the potential must return a scalar, got {potential.size_out(0)}.")
    return potential.numel_in(1) if potential.n_in() == 2 else 0


def _call(potential: ca.Function, q: ca.SX, theta: ca.SX) -> ca.SX:
    return potential(q, theta) if potential.n_in() == 2 else potential(q)


def _vector_norm(v: ca.SX) -> ca.SX:
    """2-norm with a finite derivative at zero (so refinement never sees NaN)."""
    s = ca.sumsqr(v)
    positive = s > 0
    return ca.if_else(positive, ca.sqrt(ca.if_else(positive, s, 1.0)), 0.0)


def chi_function(
    model: CompiledModel,
    potential: ca.Function,
    *,
    lam: float,
    alpha_hat_m: float,
    mu: float,
) -> ca.Function:
    """``chi(q) = chi1(q) + alpha_hat_m chi2bar(q) / sqrt(mu)`` and its parts (2.41)-(2.45).

    Parameters
    ----------
    model : CompiledModel
        Uses ``S(q)``.
    potential : casadi.Function
        ``(q[n], theta_p) -> U_inf`` (or ``(q[n]) -> U_inf``).
    lam : float
        Switch constant.
    alpha_hat_m : float
        Damping bound.
    mu : float
        Half the smallest eigenvalue of ``S^T M S`` (:func:`mu`).

    Returns
    -------
    casadi.Function
        ``(q[n], theta_p) -> (chi, chi1, chi2bar)``.
    """
    n = model.S.size1_in(0)
    n_theta = _split_potential(potential, n)
    q, theta = ca.SX.sym("q", n), ca.SX.sym("theta_p", n_theta)
    U = _call(potential, q, theta)
    chi1 = analytical_switch_slope(U, lam) * _vector_norm(model.S(q).T @ ca.gradient(U, q))
    chi2bar = ca.sqrt(1 - analytical_switch(U, lam))
    chi = chi1 + alpha_hat_m * chi2bar / math.sqrt(mu)
    return ca.Function(
        "chi", [q, theta], [chi, chi1, chi2bar], ["q", "theta_p"], ["chi", "chi1", "chi2bar"]
    )


def chi_m(
    model: CompiledModel,
    potential: ca.Function,
    *,
    lam: float,
    alpha_hat_m: float,
    mu: float,
    parametrisation: ca.Function,
    lower: Sequence[float],
    upper: Sequence[float],
    potential_parameters: ArrayLike = (),
    grid: int | Sequence[int] = 41,
    starts: int = 4,
    cache: bool = True,
    label: Mapping[str, Any] | None = None,
) -> Maximum:
    """``chi_m`` (2.45): the maximum of ``chi`` over the closed bubble.

    The bubble is described by a box of variables ``z`` and a map ``q = parametrisation(z)``
    (e.g. ``z = [eps, phi, theta]``, ``q = [R eps cos phi, R eps sin phi, theta]``).

    Parameters
    ----------
    model : CompiledModel
    potential : casadi.Function
        ``(q, theta_p) -> U_inf``.
    lam, alpha_hat_m, mu : float
        As in :func:`chi_function`.
    parametrisation : casadi.Function
        ``z[d] -> q[n]``.
    lower, upper : sequence of float
        Box of ``z``, length ``d``.
    potential_parameters : array_like, optional
        Numeric ``theta_p`` (e.g. the bubble's ``R``).
    grid, starts, cache, label : optional
        See :func:`maximise` (the result is kept on disk unless ``cache=False``).

    Returns
    -------
    Maximum
        ``value`` is ``chi_m`` [1/m or mixed, as ``S^T dU/dq``].
    """
    chi = chi_function(model, potential, lam=lam, alpha_hat_m=alpha_hat_m, mu=mu)
    z = ca.SX.sym("z", parametrisation.size1_in(0))
    theta = ca.DM(np.asarray(potential_parameters, dtype=float).reshape(-1, 1))
    objective = ca.Function("chi_of_z", [z], [chi(parametrisation(z), theta)[0]])
    return maximise(objective, lower, upper, grid=grid, starts=starts, cache=cache, label=label)


def kinematic_speed_suprema(
    model: CompiledModel,
    potential: ca.Function,
    *,
    lam: float,
    parametrisation: ca.Function,
    lower: Sequence[float],
    upper: Sequence[float],
    potential_parameters: ArrayLike = (),
    grid: int | Sequence[int] = 41,
    starts: int = 4,
) -> tuple[Maximum, ...]:
    """Suprema of ``|nu_i|`` of the kinematic law (3.26) at unit gains, over a box.

    ``nu = -S^T dU_Sigma/dq = -h'(U_inf) S^T dU_inf/dq``; (3.29) then sets ``k_i = nu_m,i / s_i``.

    Parameters
    ----------
    model, potential, lam, parametrisation, lower, upper, potential_parameters, grid, starts
        As in :func:`chi_m`.

    Returns
    -------
    tuple of Maximum
        One per reduced speed; ``value`` is the supremum of ``|nu_i|`` at ``k_i = 1``.
    """
    n = model.S.size1_in(0)
    n_theta = _split_potential(potential, n)
    q, th = ca.SX.sym("q", n), ca.SX.sym("theta_p", n_theta)
    U = _call(potential, q, th)
    nu = -analytical_switch_slope(U, lam) * (model.S(q).T @ ca.gradient(U, q))
    nu_of_q = ca.Function("nu", [q, th], [nu])
    z = ca.SX.sym("z", parametrisation.size1_in(0))
    theta = ca.DM(np.asarray(potential_parameters, dtype=float).reshape(-1, 1))
    nu_z = nu_of_q(parametrisation(z), theta)
    out = []
    for i in range(nu.numel()):
        # maximise nu_i^2 (smooth), report |nu_i|
        square = maximise(
            ca.Function(f"nu{i}_squared", [z], [nu_z[i] ** 2]),
            lower,
            upper,
            grid=grid,
            starts=starts,
        )
        out.append(
            Maximum(
                math.sqrt(square.value),
                square.argmax,
                math.sqrt(square.grid_value),
                square.grid_points,
            )
        )
    return tuple(out)


def kinetic_energy_speed_limits(U_KE_max: float, STMS: ArrayLike) -> np.ndarray:
    """Largest value of each reduced speed allowed by ``U_KE = 1/2 nu^T S^T M S nu <= U_KE_max``.

    ``max |nu_i| = sqrt(2 U_KE_max ((S^T M S)^{-1})_ii)``, attained with the other speeds chosen
    to minimise the energy (so the limits cannot all occur at once).

    Parameters
    ----------
    U_KE_max : float
        Kinetic-energy bound [J].
    STMS : array_like
        ``S^T M S`` at the configuration of interest, shape ``(m, m)``.

    Returns
    -------
    numpy.ndarray
        Shape ``(m,)``, in the units of ``nu`` (unicycle: [m/s, rad/s]).
    """
    M = np.atleast_2d(np.asarray(STMS, dtype=float))
    return np.sqrt(2 * U_KE_max * np.diag(np.linalg.inv(M)))


# -- Kp interval and feasibility (2.24), (2.33), (2.34), (2.45), (2.46) ------------------------
def kinetic_energy_feasible(U_sigma0: float, U_KE0: float, U_KE_max: float) -> bool:
    """Kinetic-energy feasibility (2.34): ``U_KE(nu0) / (1 - U_Sigma(q0)) < U_KE_max``.

    Parameters
    ----------
    U_sigma0 : float
        ``U_Sigma(q0)`` in ``[0, 1)`` (``>= 1`` means outside the bubble: infeasible).
    U_KE0 : float
        Initial kinetic energy [J].
    U_KE_max : float
        Bound [J].

    Returns
    -------
    bool
    """
    return bool(U_sigma0 < 1 and U_KE0 / (1 - U_sigma0) < U_KE_max)


def torque_feasible(
    U_sigma0: float, U_KE0: float, tau_max: float, B_norm: float, chi_m: float
) -> bool:
    """Torque feasibility (2.46): ``tau_max / (|B|_m chi_m) > U_KE(nu0) / (1 - U_Sigma(q0))``.

    Parameters
    ----------
    U_sigma0, U_KE0 : float
        As in :func:`kinetic_energy_feasible`.
    tau_max : float
        Bound on ``|tau|_2`` [N m].
    B_norm : float
        ``|B|_m``.
    chi_m : float
        (2.45).

    Returns
    -------
    bool
    """
    return bool(U_sigma0 < 1 and tau_max / (B_norm * chi_m) > U_KE0 / (1 - U_sigma0))


@dataclasses.dataclass(frozen=True)
class GainInterval:
    """The open interval of admissible ``Kp`` (SPEC section 2) and why it is what it is.

    Attributes
    ----------
    lower : float
        (2.24) ``U_KE0 / (1 - U_Sigma0)`` [J]: containment needs ``Kp > lower``.
    upper : float
        ``min(upper_kinetic, upper_torque)`` [J].
    upper_kinetic : float
        (2.33) ``(U_KE_max - U_KE0) / U_Sigma0`` (``inf`` at ``U_Sigma0 = 0``).
    upper_torque : float
        (2.45) ``tau_max / (|B|_m chi_m)``.
    feasible : bool
        ``lower < upper`` (and the state is inside the bubble, ``U_KE0 < U_KE_max``).
    binding : str
        The constraint that sets ``upper`` when feasible, the one violated when not:
        ``"(2.24) containment"``, ``"(2.34) kinetic energy"`` or ``"(2.46) torque"``.
    explanation : str
        One sentence with the numbers.
    """

    lower: float
    upper: float
    upper_kinetic: float
    upper_torque: float
    feasible: bool
    binding: str
    explanation: str

    def pick(self, fraction: float = 0.5) -> float:
        """A gain inside the interval, ``lower + fraction (upper - lower)``.

        Parameters
        ----------
        fraction : float, optional
            In ``(0, 1)``; larger is faster (the torque bound still holds up to ``upper``).

        Returns
        -------
        float
            ``Kp`` [J].

        Raises
        ------
        InfeasibleGainError
            The interval is empty.
        """
        self.require()
        if not 0 < fraction < 1:
            raise SwitchpotError(f"fraction = {fraction} must lie in (0, 1).")
        return self.lower + fraction * (self.upper - self.lower)

    def require(self) -> GainInterval:
        """``self`` if feasible, else raise :class:`InfeasibleGainError` with the explanation."""
        if not self.feasible:
            raise InfeasibleGainError(self.explanation)
        return self


def gain_interval_ends(
    U_sigma0: float,
    U_KE0: float,
    *,
    U_KE_max: float,
    tau_max: float,
    B_norm: float,
    chi_m: float,
) -> tuple[float, float, float]:
    """The ends of the ``Kp`` interval, ``(lower, upper_kinetic, upper_torque)`` of
    :class:`GainInterval`, without its verdict and explanation (what a decision loop needs).

    Parameters
    ----------
    U_sigma0, U_KE0, U_KE_max, tau_max, B_norm, chi_m
        As in :func:`gain_interval`.

    Returns
    -------
    tuple of float
        (2.24) ``U_KE0 / (1 - U_Sigma0)``, (2.33) ``(U_KE_max - U_KE0) / U_Sigma0`` (``inf``
        at ``U_Sigma0 = 0``), (2.45) ``tau_max / (|B|_m chi_m)`` [J]; ``(inf, -inf,
        upper_torque)`` when ``U_Sigma0`` is not in ``[0, 1)`` (containment fails). The
        interval is feasible exactly when ``lower < upper_kinetic`` and ``lower <
        upper_torque``.
    """
    U_sigma0, U_KE0 = float(U_sigma0), float(U_KE0)
    upper_torque = tau_max / (B_norm * chi_m)
    if not (0 <= U_sigma0 < 1):
        return math.inf, -math.inf, upper_torque
    lower = U_KE0 / (1 - U_sigma0)
    upper_kinetic = (U_KE_max - U_KE0) / U_sigma0 if U_sigma0 > 0 else math.inf
    return lower, upper_kinetic, upper_torque


def gain_interval(
    U_sigma0: float,
    U_KE0: float,
    *,
    U_KE_max: float,
    tau_max: float,
    B_norm: float,
    chi_m: float,
) -> GainInterval:
    """The ``Kp`` interval ``(U_KE0/(1-U_Sigma0), min(tau_max/(|B|_m chi_m),
    (U_KE_max - U_KE0)/U_Sigma0))`` from (2.24), (2.33), (2.45), with (2.34), (2.46).

    Parameters
    ----------
    U_sigma0 : float
        Bounded potential at the initial configuration, ``U_Sigma(q0)``.
    U_KE0 : float
        Initial kinetic energy ``U_KE(nu0)`` [J].
    U_KE_max : float
        Kinetic-energy bound [J].
    tau_max : float
        Bound on ``|tau|_2`` [N m].
    B_norm : float
        ``|B|_m`` (:func:`B_norm_m`).
    chi_m : float
        (2.45) (:func:`chi_m`, :func:`switchpot.vehicles.unicycle.gains.unicycle_chi_m`).

    Returns
    -------
    GainInterval
        Never raises for infeasibility; call :meth:`GainInterval.require` or
        :meth:`GainInterval.pick` for that.
    """
    U_sigma0, U_KE0 = float(U_sigma0), float(U_KE0)
    lower, upper_kinetic, upper_torque = gain_interval_ends(
        U_sigma0, U_KE0, U_KE_max=U_KE_max, tau_max=tau_max, B_norm=B_norm, chi_m=chi_m
    )
    if not (0 <= U_sigma0 < 1):
        return GainInterval(
            lower, upper_torque, upper_kinetic, upper_torque, False, "(2.24) containment",
            f"(2.24) containment fails: U_Sigma(q0) = {U_sigma0:.6g} is not in [0, 1), so the "
            "state is not inside this bubble; choose a bubble that encloses the robot.",
        )
    upper = min(upper_kinetic, upper_torque)
    kinetic_ok = lower < upper_kinetic  # (2.34), equivalent to U_KE0/(1-U_Sigma0) < U_KE_max
    torque_ok = lower < upper_torque  # (2.46)
    if kinetic_ok and torque_ok:
        binding = "(2.46) torque" if upper_torque <= upper_kinetic else "(2.34) kinetic energy"
        return GainInterval(
            lower, upper, upper_kinetic, upper_torque, True, binding,
            f"Kp in ({lower:.6g}, {upper:.6g}); the upper end is set by {binding}.",
        )
    fix = "apply the brakes (or wait while the damping slows the robot) and try again"
    # An energy already above U_KE_max is named as such even when the torque bound fails too
    # (no gain can help); otherwise the tighter of the failing bounds is the binding one.
    if not kinetic_ok and (torque_ok or U_KE0 >= U_KE_max or upper_kinetic <= upper_torque):
        binding = "(2.34) kinetic energy"
        detail = (
            f"U_KE(nu0) / (1 - U_Sigma(q0)) = {U_KE0:.6g} / {1 - U_sigma0:.6g} = {lower:.6g} J "
            f">= U_KE_max = {U_KE_max:.6g} J"
        )
    else:
        binding = "(2.46) torque"
        detail = (
            f"U_KE(nu0) / (1 - U_Sigma(q0)) = {lower:.6g} J >= tau_max / (|B|_m chi_m) = "
            f"{tau_max:.6g} / ({B_norm:.6g} * {chi_m:.6g}) = {upper_torque:.6g} J"
        )
    failing = [name for name, ok in (("(2.34)", kinetic_ok), ("(2.46)", torque_ok)) if not ok]
    return GainInterval(
        lower, upper, upper_kinetic, upper_torque, False, binding,
        f"no feasible Kp: {binding} fails ({detail}); failing: {', '.join(failing)} "
        f"(containment needs Kp > {lower:.6g} J, kinetic energy Kp < {upper_kinetic:.6g} J, "
        f"torque Kp <= {upper_torque:.6g} J); {fix}.",
    )


def damping_gain(alpha_hat: float | ca.SX, Kp: float | ca.SX) -> float | ca.SX:
    """``Kd = alpha_hat sqrt(Kp)`` (Sec. 2.3.2), for numbers or CasADi symbols.

    Parameters
    ----------
    alpha_hat : float or casadi.SX
        Damping schedule value, ``0 < alpha_hat <= alpha_hat_m``.
    Kp : float or casadi.SX
        Proportional gain [J].

    Returns
    -------
    float or casadi.SX
        ``Kd`` [sqrt(J)].
    """
    if isinstance(Kp, (ca.SX, ca.MX, ca.DM)):
        return alpha_hat * ca.sqrt(Kp)
    return alpha_hat * math.sqrt(Kp)
