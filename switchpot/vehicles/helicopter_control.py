"""Two-time-scale control of the hover-mode helicopter and 3-D bubble switching (Ch. 5).

Everything here runs on the compiled model
(``switchpot.codegen.compile(models.get("helicopter"))``):
CasADi functions built once per parameter set, with the nonlinear solves unrolled in SX so they
live inside the compiled closed loops. Python runs once per higher-level period (``dTh``), never
once per integration step.

Layers (SPEC section 8, dissertation Sec. 5.3-5.4):

* **LLC** (5.12), attitude on SO(3) without any angle parametrisation:
  ``Vr = 3 - tr(Rr^T R)``, ``s_delta = vee(Rr^T R - R^T Rr)``,
  ``tau_cmd = -kr s_delta - Kw Omega`` with ``Kw = k_w Im`` (see :class:`HeliControlParameters`),
  and the inversion ``tau_b(Tm, Tt, a, b) = tau_cmd`` by an unrolled Levenberg-Marquardt solve
  warm-started at the HLC's steady inputs; ``Tm`` leaves the HLC's value only when it must.
* **HLC** (5.20)-(5.38): bubble potential ``Un``, desired force
  ``f_d = -(m g e3 + kt/Rb dUn/drho + kv v)``, the 2-unknown Newton solve of (5.30)/(5.33) for
  ``(Tm, Tt)`` with ``G`` from the steady torque balance (5.16)/(5.31), ``Rr`` by Rodrigues
  (5.34) and the yaw compensator (5.36)-(5.38).
* **Path** (Sec. 5.4): a 3-D plan (Alg. 1.2.1) shrunk by half the vehicle length with auxiliary
  bubbles, switched by (5.25) at constant ``kt``; ``W_path = index kt + Ws`` (5.46).
* **Sampling** (Sec. 5.4.3): LLC every ``dTl``, HLC every ``dTh``, inputs held, the plant
  integrated by fixed-step RK4 at ``dt``.

Frames: NED for the vehicle (``e3`` down). Scenes and plans (``switchpot.maps``) are z-up; the
map-to-NED map is the half turn about x, ``p_ned = diag(1, -1, -1) p_map`` (its own inverse).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import time
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import (
    FlipCommandError,
    HelicopterControlError,
    HeliGainError,
    UnreachableGoalError,
)
from switchpot.geometry import Scene
from switchpot.models.errors import InvalidParameterError, SwitchpotError, shown
from switchpot.planner import BubbleChain, densify_chain, plan_bubbles
from switchpot.simulate import ClosedLoop, closed_loop
from switchpot.vehicles.helicopter import HoverTrim, hover_trim

__all__ = [
    "MAP_TO_NED",
    "HeliControlParameters",
    "HeliPath",
    "HeliRun",
    "AttitudeRun",
    "HelicopterController",
    "MONITOR_NAMES",
    "HeliPathSettings",
    "SCENARIOS",
    "certificate",
    "controller_for",
    "default_path_problem",
    "fly_bubble",
    "fly_path",
    "heading_of",
    "kt_upper_bound",
    "plan_heli_path",
    "rotation_angle",
    "s_delta",
    "simulate_attitude",
    "tilt_limit",
    "vr_of",
]

FloatArray = NDArray[np.float64]

#: Half turn about x: z-up map coordinates <-> NED (self-inverse, det +1).
MAP_TO_NED = np.diag([1.0, -1.0, -1.0])

_E3 = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------------------------
# Parameters and closed-form bounds
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class HeliControlParameters:
    """Control gains and sample times; Table 5.1's control rows are the defaults.

    Attributes
    ----------
    kr : float
        Attitude stiffness of (5.12) [N m]; ``tau = -kr s_delta - ...``.
    k_w : float
        Normalised angular damping [1/s]: ``Kw = k_w Im`` [N m s]. Table 5.1's ``k_w = 28.087``
        equals ``4 / Ixx`` to 5 digits; read as ``k_w I3`` it would give a roll pole of about
        -197 1/s, which a zero-order hold at ``dTl = 0.03 s`` cannot follow (``k_w dTl / Ixx = 5.9
        > 2``: the sampled loop diverges). As ``k_w Im`` every axis gets a damping rate of
        28 1/s, ``k_w dTl = 0.84``, and the sampled loop of Fig. 5.7 is stable.
    delta_sq : float
        ``delta^2`` of Lemma B.1 / (B.10): the run starts only if ``Wf(t0) < 4 kr (1 - delta^2)``,
        which keeps the attitude error below ``acos(2 delta^2 - 1)`` (90 deg) for all time.
    lambda_f, eps_f : float
        Exponential rate and cross-term weight of the LLC proof (App. B.1) [1/s, -]; the
        attitude-test asserts the measured rate of ``Vr`` is at least ``lambda_f``.
    Rb : float
        Bubble radius of the single-bubble run (Fig. 5.4) [m]; also the cap on the shrunk radii
        of a path (``radius_cap = half_length + Rb``).
    kv : float
        Translational damping [N/(m/s)].
    kt : float
        Potential gain [J]; constant across bubbles (Sec. 5.4.2), bounded by (5.42).
    beta_h : float
        Relative horizontal force of (5.39) [-]; tilt ``gamma_i = asin(beta_h)`` (5.45).
    lambda_u : float
        Shape of ``Un`` (5.20), in ``(0, 1]``.
    lambda_s, eps_s : float
        Exponential rate and cross-term weight of the HLC proof (App. B.2) [1/s, -].
    dTl, dTh : float
        LLC and HLC sample periods of the sampled run [s]; ``dTh`` is also the period at which
        the switching logic runs in both modes.
    k_phi : float
        Yaw-compensator gain of (5.36) [rad/s]; not given in the text ("low enough to achieve
        gradual change"): 0.3 gives a heading time constant of about 6.7 s, slow against the
        LLC (0.1 s) and fast against a bubble transit (10-30 s).
    dt : float
        Fixed RK4 step of the plant [s]; divides ``dTl`` and ``dTh``.
    hlc_iterations, llc_iterations : int
        Unrolled Newton (HLC, 2 unknowns) and Levenberg-Marquardt (LLC, 4 unknowns) iterations.
        The text reports about 6 each.
    llc_thrust_weight : float
        Weight [N m / N] of ``Tm - Tm_hlc`` in the LLC's least squares. Small, so the torque
        equations win whenever they cannot be met at the HLC's ``Tm`` ("raise ``Tm`` only when
        it must", Remark 5.5); where they can, the minimiser keeps ``Tm = Tm_hlc`` exactly.
    llc_damping : float
        Levenberg-Marquardt damping ``mu`` added to ``J^T J`` [(N m)^2].
    """

    kr: float = 25.0
    k_w: float = 28.087
    delta_sq: float = 0.5
    lambda_f: float = 0.704
    eps_f: float = 0.1913
    Rb: float = 2.0
    kv: float = 0.891
    kt: float = 0.131
    beta_h: float = 0.1
    lambda_u: float = 0.8
    lambda_s: float = 0.0808
    eps_s: float = 0.1757
    dTl: float = 0.03
    dTh: float = 0.3
    k_phi: float = 0.3
    dt: float = 0.01
    hlc_iterations: int = 8
    llc_iterations: int = 10
    llc_thrust_weight: float = 1e-3
    llc_damping: float = 1e-9

    def __post_init__(self) -> None:
        positive = ("kr", "k_w", "Rb", "kv", "kt", "dTl", "dTh", "dt", "k_phi")
        for name in positive:
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidParameterError(f"{name} must be finite and > 0, got {shown(value)}.")
        if not 0.0 < self.lambda_u <= 1.0:
            raise InvalidParameterError(f"lambda_u must lie in (0, 1], got {shown(self.lambda_u)}.")
        if not 0.0 < self.beta_h < 1.0:
            raise InvalidParameterError(f"beta_h must lie in (0, 1), got {shown(self.beta_h)}.")
        if not 0.0 < self.delta_sq <= 1.0:
            raise InvalidParameterError(f"delta_sq must lie in (0, 1], got {shown(self.delta_sq)}.")
        for name in ("hlc_iterations", "llc_iterations"):
            if int(getattr(self, name)) < 1:
                raise InvalidParameterError(f"{name} must be >= 1.")
        for name, period in (("dTl", self.dTl), ("dTh", self.dTh)):
            ratio = period / self.dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise InvalidParameterError(
                    f"{name} = {period} s must be a whole multiple of dt = {self.dt} s."
                )
        ratio = self.dTh / self.dTl
        if abs(ratio - round(ratio)) > 1e-9:
            raise InvalidParameterError(
                f"dTh = {self.dTh} s must be a whole multiple of dTl = {self.dTl} s."
            )

    @property
    def gamma_i(self) -> float:
        """Largest tilt of the commanded force from the vertical, (5.45) [rad]."""
        return tilt_limit(self.beta_h)

    @property
    def steps_per_llc(self) -> int:
        """RK4 steps per LLC sample."""
        return int(round(self.dTl / self.dt))

    @property
    def llc_per_hlc(self) -> int:
        """LLC samples per HLC sample."""
        return int(round(self.dTh / self.dTl))

    @property
    def steps_per_hlc(self) -> int:
        """RK4 steps per HLC sample (and per switching decision)."""
        return self.steps_per_llc * self.llc_per_hlc


def kt_upper_bound(m: float, g: float, Rb: float, beta_h: float, lambda_u: float) -> float:
    """Largest ``kt`` for which the HLC's horizontal force stays below ``beta_h m g``, (5.42).

    ``kt <= beta_h m g Rb lambda_u / (2 (1 + lambda_u + lambda_u^2))``.

    Parameters
    ----------
    m, g : float
        Mass [kg] and gravity [m/s^2].
    Rb : float
        Bubble radius [m].
    beta_h, lambda_u : float
        See :class:`HeliControlParameters`.

    Returns
    -------
    float
        Bound on ``kt`` [J].
    """
    return beta_h * m * g * Rb * lambda_u / (2.0 * (1.0 + lambda_u + lambda_u**2))


def tilt_limit(beta_h: float) -> float:
    """``gamma_i`` of (5.45): ``cos gamma_i = sqrt(1 - beta_h^2)``, i.e. ``asin(beta_h)`` [rad]."""
    return math.asin(beta_h)


# ---------------------------------------------------------------------------------------------
# numpy helpers (analysis and plots; the controllers have SX twins below)
# ---------------------------------------------------------------------------------------------


def _as_R(R: ArrayLike) -> FloatArray:
    a = np.asarray(R, dtype=float)
    return a.reshape(3, 3, order="F") if a.shape == (9,) else a.reshape(3, 3)


def vr_of(R: ArrayLike, R_r: ArrayLike) -> float:
    """``Vr = 3 - tr(Rr^T R)`` (5.13)/(5.17), in ``[0, 4]``."""
    return float(3.0 - np.trace(_as_R(R_r).T @ _as_R(R)))


def s_delta(R: ArrayLike, R_r: ArrayLike) -> FloatArray:
    """``s_delta = vee(Rr^T R - R^T Rr)``, shape ``(3,)``: ``2 sin(phi) n`` for ``Rr^T R =
    Rot(n, phi)``, so that ``Vr' = Omega^T s_delta``."""
    M = _as_R(R_r).T @ _as_R(R)
    A = M - M.T
    return np.array([A[2, 1], A[0, 2], A[1, 0]])


def rotation_angle(R: ArrayLike, R_r: ArrayLike | None = None) -> float:
    """Angle ``phi`` of ``Rr^T R`` (of ``R`` when ``R_r`` is None) [rad], in ``[0, pi]``."""
    M = _as_R(R) if R_r is None else _as_R(R_r).T @ _as_R(R)
    return float(np.arccos(np.clip((np.trace(M) - 1.0) / 2.0, -1.0, 1.0)))


def heading_of(R: ArrayLike) -> float:
    """Heading (5.35): direction of the body x-axis projected on the horizontal [rad].

    A single angle about the vertical (what the yaw compensator regulates), not an Euler
    decomposition: it never enters the attitude law.
    """
    Rm = _as_R(R)
    return float(math.atan2(Rm[1, 0], Rm[0, 0]))


def _rot_z(phi: float) -> FloatArray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _orthonormalise(R: FloatArray) -> FloatArray:
    """Nearest rotation (polar factor): removes the slow RK4 drift off SO(3)."""
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def _tilt(vec: FloatArray) -> FloatArray:
    """Angle of each row of ``vec`` (shape (n, 3)) from the upward vertical ``-e3`` [rad]."""
    n = np.linalg.norm(vec, axis=1)
    return np.arccos(np.clip(-vec[:, 2] / np.where(n > 0, n, 1.0), -1.0, 1.0))


# ---------------------------------------------------------------------------------------------
# SX building blocks
# ---------------------------------------------------------------------------------------------


def _skew(w: ca.SX) -> ca.SX:
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )


def _vee(M: ca.SX) -> ca.SX:
    return ca.vertcat(M[2, 1], M[0, 2], M[1, 0])


def _rz(phi: ca.SX) -> ca.SX:
    c, s = ca.cos(phi), ca.sin(phi)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _wrap(angle: ca.SX) -> ca.SX:
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def _angle_from_down(vec: ca.SX) -> ca.SX:
    """Angle of ``vec`` from ``-e3`` (straight up in NED) [rad]."""
    return ca.atan2(ca.sqrt(vec[0] ** 2 + vec[1] ** 2 + 1e-300), -vec[2])


#: Scale [N] of the softplus that keeps the LLC's tail thrust positive.
_TT_SOFT = 0.05


def _softplus(s: ca.SX) -> ca.SX:
    z = s / _TT_SOFT
    return _TT_SOFT * (ca.fmax(z, 0.0) + ca.log1p(ca.exp(-ca.fabs(z))))


def _softplus_inverse(t: ca.SX) -> ca.SX:
    t = ca.fmax(t, 1e-9)  # a warm start at Tt <= 0 restarts just above it
    return t + _TT_SOFT * ca.log(-ca.expm1(-t / _TT_SOFT))


#: Layout of the augmented closed-loop state: the plant's 18 states and the yaw reference.
NX_AUG = 19
#: ``theta`` of the bubble loops: ``[centre (3, NED), radius, heading phi_h]``.
NTHETA = 5
#: Extra rows the bubble controllers output after ``[Tm, Tt, a, b, phi_r']`` (monitors).
MONITOR_NAMES = (
    "Ws",
    "Un",
    "rho",
    "Vr",
    "Wf",
    "llc_residual",
    "tilt_cmd",
    "Tm_hlc",
    "hlc_residual",
)


# ---------------------------------------------------------------------------------------------
# The controller
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class HelicopterController:
    """LLC, HLC and their compiled closed loops for one compiled helicopter and parameter set.

    Build once and reuse: every ``casadi.Function`` is created on first use and cached on the
    instance.

    Parameters
    ----------
    compiled : CompiledModel
        ``switchpot.codegen.compile(models.get("helicopter", ...))``.
    params : HeliControlParameters, optional
        Gains and periods; default Table 5.1.

    Attributes
    ----------
    trim : HoverTrim
        Hover trim at yaw 0, the warm start of the HLC's Newton solve.
    m, g : float
        Mass [kg] and gravity [m/s^2] baked into ``compiled``.
    Im : ndarray, shape (3, 3)
        Inertia [kg m^2].
    """

    compiled: CompiledModel
    params: HeliControlParameters = dataclasses.field(default_factory=HeliControlParameters)

    def __post_init__(self) -> None:
        need = ("body_torque", "body_torque_G", "body_force_G", "thrust_direction")
        missing = [f for f in need if f not in self.compiled.functions]
        if missing:
            raise HelicopterControlError(
                f"model {shown(self.compiled.name)} lacks the compiled functions {missing}; pass "
                "codegen.compile(models.get('helicopter'))."
            )

    # -- constants -------------------------------------------------------------------------------
    @functools.cached_property
    def _p(self) -> dict[str, float]:
        return dict(
            zip(
                self.compiled.parameter_names,
                map(float, self.compiled.parameter_values),
                strict=True,
            )
        )

    @property
    def m(self) -> float:
        return self._p["m"]

    @property
    def g(self) -> float:
        return self._p["g"]

    @property
    def weight(self) -> float:
        """``m g`` [N]."""
        return self.m * self.g

    @functools.cached_property
    def Im(self) -> FloatArray:
        return np.diag([self._p["Ixx"], self._p["Iyy"], self._p["Izz"]])

    @functools.cached_property
    def trim(self) -> HoverTrim:
        return hover_trim(self.compiled)

    def kt_bound(self, Rb: float) -> float:
        """(5.42) for this vehicle in a bubble of radius ``Rb`` [m]."""
        P = self.params
        return kt_upper_bound(self.m, self.g, Rb, P.beta_h, P.lambda_u)

    def check_kt(self, Rb: float) -> None:
        """Raise :class:`HeliGainError` if ``kt`` exceeds (5.42) for radius ``Rb`` [m]."""
        bound = self.kt_bound(Rb)
        if not self.params.kt <= bound:
            Rb_min = self.params.kt / bound * Rb
            raise HeliGainError(
                f"kt = {self.params.kt:.4g} J exceeds the tilt bound (5.42) "
                f"beta_h m g Rb lambda_u / (2 (1 + lambda_u + lambda_u^2)) = {bound:.4g} J for a "
                f"bubble of radius Rb = {Rb:.4g} m (beta_h = {self.params.beta_h}, lambda_u = "
                f"{self.params.lambda_u}); lower kt to <= {bound:.4g}, or keep every bubble "
                f"radius >= {Rb_min:.4g} m (plan with a larger delta_offset)."
            )

    # -- SX pieces -------------------------------------------------------------------------------
    def _steady_direction(self, thrusts: ca.SX) -> ca.SX:
        """``G`` solving the steady torque balance (5.16) for given ``(Tm, Tt)``: (5.31)/(5.32).

        ``tau_b`` is affine in ``G`` (``(Tm S(lm) - Qm I) G + Tt lt x e2 - Qt e2``), so the
        closed form is one 3x3 linear solve; both pieces come from the compiled
        ``body_torque_G``, so the solve follows the model whatever its lever arms.
        """
        G = ca.SX.sym("G", 3)
        tau = self.compiled.functions["body_torque_G"](thrusts, G)
        A = ca.jacobian(tau, G)
        b = ca.substitute(tau, G, ca.DM.zeros(3))
        return -ca.solve(A, b)

    @functools.cached_property
    def bubble_potential(self) -> ca.Function:
        """``(p[3], v[3], theta[5]) -> (Ws, Un, rho)``: (5.20), (5.26) and ``|rho|``."""
        P = self.params
        p, v, theta = ca.SX.sym("p", 3), ca.SX.sym("v", 3), ca.SX.sym("theta", NTHETA)
        rho = (p - theta[0:3]) / theta[3]
        n2 = ca.dot(rho, rho)
        Un = n2 / (n2 + P.lambda_u * (1.0 - n2))
        Ws = 0.5 * self.m * ca.dot(v, v) + P.kt * Un
        return ca.Function("bubble_potential", [p, v, theta], [Ws, Un, ca.sqrt(n2)])

    @functools.cached_property
    def hlc_thrust_solve(self) -> ca.Function:
        """``(f_norm2) -> (Tm, Tt, G_ss[3], residual)``: (5.30) and (5.33) by unrolled Newton.

        Unknowns ``z = (Tm, Tt)``; equations ``|G_ss(z)|^2 = 1`` and ``|Tm G_ss + Tt e2|^2 =
        |f_d|^2`` (scaled by ``(m g)^2``); start at the hover trim.
        """
        z = ca.SX.sym("z", 2)
        f2 = ca.SX.sym("f2")
        G = self._steady_direction(z)
        force = self.compiled.functions["body_force_G"](z, G)
        r = ca.vertcat(ca.dot(G, G) - 1.0, (ca.dot(force, force) - f2) / self.weight**2)
        J = ca.jacobian(r, z)
        step = ca.Function("hlc_newton_step", [z, f2], [z - ca.solve(J, r)])
        residual = ca.Function("hlc_residual", [z, f2], [ca.norm_inf(r), G])
        f2_in = ca.SX.sym("f_norm2")
        zk = ca.SX(ca.DM([self.trim.Tm, self.trim.Tt]))
        for _ in range(self.params.hlc_iterations):
            zk = step(zk, f2_in)
        res, Gk = residual(zk, f2_in)
        return ca.Function(
            "hlc_thrust_solve",
            [f2_in],
            [zk[0], zk[1], Gk, res],
            ["f_norm2"],
            ["Tm", "Tt", "G", "residual"],
        )

    @functools.cached_property
    def hlc(self) -> ca.Function:
        """The higher-level controller (5.20)-(5.38).

        ``(p[3], v[3], phi_r, theta[5]) -> (R_r[3x3], u_ss[4], phi_r_dot, f_d[3], Ws, Un, rho,
        residual)`` with ``theta = [centre (NED), Rb, phi_h]``; ``u_ss = [Tm, Tt, a, b]`` are the
        steady inputs for ``R_r`` (warm start of the LLC), ``f_d`` the desired inertial force
        ``-(m g e3 + kt/Rb dUn/drho + kv v)``, ``Ws = 1/2 m |v|^2 + kt Un`` (5.26).
        """
        P = self.params
        p, v = ca.SX.sym("p", 3), ca.SX.sym("v", 3)
        phi_r = ca.SX.sym("phi_r")
        theta = ca.SX.sym("theta", NTHETA)
        centre, Rb, phi_h = theta[0:3], theta[3], theta[4]
        rho = (p - centre) / Rb
        n2 = ca.dot(rho, rho)
        den = n2 + P.lambda_u * (1.0 - n2)
        Un = n2 / den  # (5.20)
        dUn = 2.0 * P.lambda_u * rho / den**2  # (5.22)
        f_d = -(self.weight * ca.DM(_E3) + P.kt / Rb * dUn + P.kv * v)  # (5.24)
        Tm, Tt, G, res = self.hlc_thrust_solve(ca.dot(f_d, f_d))
        f_ss = Tm * G + Tt * ca.DM([0.0, 1.0, 0.0])
        # Rr = Rz(psi) Rod(f_ss -> Rz(psi)^T f_d) maps f_ss onto f_d exactly for any psi
        # (5.34), (5.37)-(5.38). The Rodrigues factor turns about a nearly horizontal axis, so
        # its own heading h0 is of order tilt^2 (about 1e-3 rad at trim); one fixed-point step
        # psi = phi_r - h0(phi_r) takes the heading of Rr to phi_r within O(h0^2).
        a = f_ss / ca.norm_2(f_ss)
        b = f_d / ca.norm_2(f_d)

        def aligned(psi: ca.SX) -> ca.SX:
            Rz = _rz(psi)
            bz = ca.mtimes(Rz.T, b)
            K = _skew(ca.cross(a, bz))
            R0 = ca.SX.eye(3) + K + ca.mtimes(K, K) / (1.0 + ca.dot(a, bz))  # Rodrigues
            return ca.mtimes(Rz, R0)

        R_1 = aligned(phi_r)
        h0 = _wrap(ca.atan2(R_1[1, 0], R_1[0, 0]) - phi_r)
        R_r = aligned(phi_r - h0)
        phi_dot = -P.k_phi * ca.sin(_wrap(phi_r - phi_h) / 2.0)  # (5.36), difference wrapped
        a_ss = ca.atan2(-G[0], -G[2])
        b_ss = ca.asin(ca.fmin(1.0, ca.fmax(-1.0, G[1])))
        u_ss = ca.vertcat(Tm, Tt, a_ss, b_ss)
        Ws = 0.5 * self.m * ca.dot(v, v) + P.kt * Un
        return ca.Function(
            "hlc",
            [p, v, phi_r, theta],
            [R_r, u_ss, phi_dot, f_d, Ws, Un, ca.sqrt(n2), res],
            ["p", "v", "phi_r", "theta"],
            ["R_r", "u_ss", "phi_r_dot", "f_d", "Ws", "Un", "rho", "residual"],
        )

    @functools.cached_property
    def attitude_law(self) -> ca.Function:
        """The attitude law (5.12) and its Lyapunov function (5.13).

        ``(R[9] column-major, Omega[3], R_r[3x3]) -> (tau_cmd[3], s_delta[3], Vr, Wf)``.
        """
        P = self.params
        Rv, Om = ca.SX.sym("R", 9), ca.SX.sym("Omega", 3)
        R_r = ca.SX.sym("R_r", 3, 3)
        R = ca.reshape(Rv, 3, 3)  # column-major, as the state stores it
        M = ca.mtimes(R_r.T, R)
        s = _vee(M - M.T)
        Im = ca.DM(self.Im)
        tau = -P.kr * s - P.k_w * ca.mtimes(Im, Om)
        Vr = 3.0 - ca.trace(M)
        Wf = P.kr * Vr + 0.5 * ca.dot(Om, ca.mtimes(Im, Om))
        return ca.Function(
            "attitude_law",
            [Rv, Om, R_r],
            [tau, s, Vr, Wf],
            ["R", "Omega", "R_r"],
            ["tau_cmd", "s_delta", "Vr", "Wf"],
        )

    @functools.cached_property
    def torque_inverse(self) -> ca.Function:
        """``(tau_cmd[3], u0[4]) -> (u[4], residual)``: Levenberg-Marquardt, unrolled (Remark 5.5).

        Minimises ``|tau_b(u) - tau_cmd|^2 + w^2 (Tm - Tm0)^2`` over ``u = [Tm, Tt, a, b]`` from
        ``u0`` (the HLC's steady inputs; ``Tm0 = u0[0]``). The flapping angles parametrise
        ``|G| = 1``; the tail thrust is ``Tt = softplus(s)`` (scale :data:`_TT_SOFT` N), so it
        stays positive and, where the demanded yaw torque needs ``Tt < 0``, its Jacobian column
        fades and the solve turns to ``Tm`` (the main-rotor reaction torque grows with it).
        Where the torque is reachable at ``Tm0`` the minimum is exact with ``Tm = Tm0``; where not,
        ``Tm`` rises just enough. Steps are scaled down to at most 0.3 rad and ``0.25 m g`` so a
        large demand is approached along a path the Gauss-Newton model still describes.
        ``residual`` is ``|tau_b(u) - tau_cmd|`` [N m].
        """
        P = self.params
        q = ca.SX.sym("q", 4)  # [Tm, s, a, b]
        tau_cmd, Tm0 = ca.SX.sym("tau_cmd", 3), ca.SX.sym("Tm0")
        u = ca.vertcat(q[0], _softplus(q[1]), q[2], q[3])
        tau = self.compiled.functions["body_torque"](u)
        r = ca.vertcat(tau - tau_cmd, P.llc_thrust_weight * (q[0] - Tm0))
        J = ca.jacobian(r, q)
        H = ca.mtimes(J.T, J) + P.llc_damping * ca.SX.eye(4)
        dq = -ca.solve(H, ca.mtimes(J.T, r))
        cap = ca.vertcat(0.25 * self.weight, 0.25 * self.weight, 0.3, 0.3)
        scale = ca.fmin(1.0, ca.mmin(cap / (ca.fabs(dq) + 1e-300)))  # keep the direction
        step = ca.Function("llc_lm_step", [q, tau_cmd, Tm0], [q + scale * dq])
        tau_in, u0 = ca.SX.sym("tau_cmd", 3), ca.SX.sym("u0", 4)
        qk = ca.vertcat(u0[0], _softplus_inverse(u0[1]), u0[2], u0[3])
        for _ in range(self.params.llc_iterations):
            qk = step(qk, tau_in, u0[0])
        uk = ca.vertcat(ca.fabs(qk[0]), _softplus(qk[1]), qk[2], qk[3])
        res = ca.norm_2(self.compiled.functions["body_torque"](uk) - tau_in)
        return ca.Function(
            "torque_inverse", [tau_in, u0], [uk, res], ["tau_cmd", "u0"], ["u", "residual"]
        )

    @functools.cached_property
    def llc(self) -> ca.Function:
        """The lower-level controller: (5.12) and its torque inversion.

        ``(x[18], R_r[3x3], u_ss[4]) -> (u[4], Vr, Wf, residual)``.
        """
        x = ca.SX.sym("x", 18)
        R_r, u_ss = ca.SX.sym("R_r", 3, 3), ca.SX.sym("u_ss", 4)
        tau, _, Vr, Wf = self.attitude_law(x[6:15], x[15:18], R_r)
        u, res = self.torque_inverse(tau, u_ss)
        return ca.Function(
            "llc", [x, R_r, u_ss], [u, Vr, Wf, res], ["x", "R_r", "u_ss"],
            ["u", "Vr", "Wf", "residual"],
        )  # fmt: skip

    # -- closed loops -------------------------------------------------------------------------
    @functools.cached_property
    def _dynamics_aug(self) -> ca.Function:
        """``(x_aug[19], w[5 + monitors]) -> x_aug'``: the plant plus ``phi_r' = w[4]``.

        The controllers output their monitors after the 5 rows the plant reads, so one
        controller evaluation per step serves both (unused rows are pruned from the RK4 stages).
        """
        x = ca.SX.sym("x", NX_AUG)
        w = ca.SX.sym("w", 5 + len(MONITOR_NAMES))
        xdot = self.compiled.dynamics(x[0:18], w[0:4])
        return ca.Function("dynamics_aug", [x, w], [ca.vertcat(xdot, w[4])])

    def _controller_outputs(self, x: ca.SX, hlc_out: list, llc_out: list) -> ca.SX:
        R_r, u_ss, phi_dot, f_d, Ws, Un, rho, hres = hlc_out
        u, Vr, Wf, lres = llc_out
        return ca.vertcat(
            u, phi_dot, Ws, Un, rho, Vr, Wf, lres, _angle_from_down(f_d), u_ss[0], hres
        )

    @functools.cached_property
    def continuous_controller(self) -> ca.Function:
        """``(x_aug[19], theta[5]) -> w``: HLC and LLC evaluated together (Sec. 5.4.3, continuous).

        ``w = [Tm, Tt, a, b, phi_r', *MONITOR_NAMES]``.
        """
        x, theta = ca.SX.sym("x", NX_AUG), ca.SX.sym("theta", NTHETA)
        hlc_out = self.hlc(x[0:3], x[3:6], x[18], theta)
        llc_out = self.llc(x[0:18], hlc_out[0], hlc_out[1])
        return ca.Function(
            "continuous_controller", [x, theta], [self._controller_outputs(x, hlc_out, llc_out)]
        )

    @functools.cached_property
    def continuous_loop(self) -> ClosedLoop:
        """One HLC period of the continuous closed loop (:func:`switchpot.simulate.closed_loop`):
        ``(x_aug, theta) -> (X[19, n], W[5 + nm, n], MON[0, n], x_end)`` over ``n = dTh / dt``
        RK4 steps, the controllers at every RK4 stage."""
        return closed_loop(
            self._dynamics_aug,
            self.continuous_controller,
            self.params.dt,
            self.params.steps_per_hlc,
            unroll_limit=0,  # mapaccum: the one-step graph is large, keep it built once
        )

    @functools.cached_property
    def sampled_loop(self) -> ca.Function:
        """One HLC period of the sampled closed loop (Sec. 5.4.3, Fig. 5.7).

        ``(x_aug[19], theta[5]) -> (X[19, n], W[5 + nm, n], x_end[19])``: the HLC once at the
        start (its ``R_r``, steady inputs and ``phi_r'`` held for ``dTh``), the LLC every
        ``dTl`` (its inputs held), the plant by ``dt`` RK4 steps between; ``n = dTh / dt``.
        The yaw reference advances between HLC samples (see the comment in the body).
        Fully unrolled in SX (about 7e4 instructions with the defaults), one call per ``dTh``.
        """
        P = self.params
        dt = P.dt
        f = self._dynamics_aug
        x0, theta = ca.SX.sym("x", NX_AUG), ca.SX.sym("theta", NTHETA)
        hlc_out = list(self.hlc(x0[0:3], x0[3:6], x0[18], theta))
        R_r0, f_d = hlc_out[0], hlc_out[3]
        # The yaw compensator (5.36) runs at the LLC rate: its rate phi_r' is the HLC's (held),
        # and the LLC turns the held Rr about the commanded force by the yaw advanced since the
        # HLC sample, so Rr f_ss = f_d still holds. Holding Rr itself for dTh would step the
        # heading by up to k_phi dTh (5 deg), and a step of the positive-yaw sign needs more yaw
        # torque than Tt >= 0 gives (2.1 N m), so the LLC would have to raise Tm to ~2 m g and
        # kick the vehicle vertically at every HLC sample.
        axis = -f_d / ca.norm_2(f_d)  # nearly +e3: a positive turn is a positive yaw
        N = _skew(axis)
        xk, cols_x, cols_w = x0, [], []
        for _ in range(P.llc_per_hlc):
            turn = xk[18] - x0[18]
            hlc_out[0] = ca.mtimes(
                ca.SX.eye(3) + ca.sin(turn) * N + (1.0 - ca.cos(turn)) * ca.mtimes(N, N), R_r0
            )
            llc_out = self.llc(xk[0:18], hlc_out[0], hlc_out[1])
            w = self._controller_outputs(xk, hlc_out, llc_out)
            for _ in range(P.steps_per_llc):
                # The state-based monitors (Ws, Un, rho) are recomputed at every fine step; the
                # LLC's (Vr, Wf, residual) and the HLC's are those of their latest sample.
                Ws, Un, rho = self.bubble_potential(xk[0:3], xk[3:6], theta)
                cols_x.append(xk)
                cols_w.append(ca.vertcat(w[0:5], Ws, Un, rho, w[8:]))
                k1 = f(xk, w)
                k2 = f(xk + dt / 2 * k1, w)
                k3 = f(xk + dt / 2 * k2, w)
                k4 = f(xk + dt * k3, w)
                xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function(
            "sampled_loop",
            [x0, theta],
            [ca.horzcat(*cols_x), ca.horzcat(*cols_w), xk],
            ["x0", "theta"],
            ["X", "W", "x_end"],
        )

    @functools.cached_property
    def rigid_body(self) -> ca.Function:
        """``(x[18], tau[3]) -> xdot``: the attitude dynamics with the body torque as the input.

        ``R' = R S(Omega)`` (the model's compiled ``rotation_rate``), ``Im Omega' = -Omega x
        Im Omega + tau``; translation frozen. The ideal actuator of the LLC-alone study, which
        separates the law (5.12) from the rotor's authority.
        """
        x, tau = ca.SX.sym("x", 18), ca.SX.sym("tau", 3)
        Om = x[15:18]
        Im = ca.DM(self.Im)
        Rdot = self.compiled.functions["rotation_rate"](x[6:15], Om)
        wdot = ca.solve(Im, -ca.cross(Om, ca.mtimes(Im, Om)) + tau)
        return ca.Function("rigid_body", [x, tau], [ca.vertcat(ca.SX.zeros(6), ca.vec(Rdot), wdot)])

    def attitude_loop(self, steps: int, dt: float, *, actuation: str = "rotor") -> ClosedLoop:
        """LLC alone about a fixed reference (Sec. 5.3.1).

        Parameters
        ----------
        steps : int
            RK4 steps per call.
        dt : float
            Step [s].
        actuation : {"rotor", "torque"}
            ``"rotor"``: the commanded torque is realised through the torque inversion and the
            full model (inputs ``[Tm, Tt, a, b]``); ``"torque"``: applied directly
            (:attr:`rigid_body`), for attitude errors beyond the rotor's authority.

        Returns
        -------
        switchpot.simulate.ClosedLoop
            ``theta = [R_r (9, column-major), u_ss (4)]``; ``TAU`` rows ``[Tm, Tt, a, b]`` (or
            the torque), ``MON`` rows ``(Vr, Wf, residual)``; the LLC at every RK4 stage.
        """
        if actuation not in ("rotor", "torque"):
            raise InvalidParameterError(
                f"actuation must be 'rotor' or 'torque', got {shown(actuation)}."
            )
        x, theta = ca.SX.sym("x", 18), ca.SX.sym("theta", 13)
        R_r = ca.reshape(theta[0:9], 3, 3)
        tau_cmd, _, Vr, Wf = self.attitude_law(x[6:15], x[15:18], R_r)
        if actuation == "rotor":
            u = self.llc(x, R_r, theta[9:13])[0]
            dynamics = self.compiled.dynamics
            applied = lambda w: self.compiled.functions["body_torque"](w)  # noqa: E731
        else:
            u, dynamics, applied = tau_cmd, self.rigid_body, (lambda w: w)
        controller = ca.Function("llc_only", [x, theta], [u])
        w = ca.SX.sym("w", u.shape[0])
        monitor = ca.Function(
            "llc_monitor", [x, w, theta], [ca.vertcat(Vr, Wf, ca.norm_2(applied(w) - tau_cmd))]
        )
        return closed_loop(
            dynamics, controller, dt, steps, monitor, ("Vr", "Wf", "residual"), unroll_limit=0
        )

    # -- admissibility -------------------------------------------------------------------------
    def check_attitude_start(self, R: ArrayLike, Omega: ArrayLike, R_r: ArrayLike) -> dict:
        """Check Remark 5.3 (5.19) and (B.10) at the start of an attitude manoeuvre.

        Parameters
        ----------
        R, R_r : array_like, shape (3, 3) or (9,) column-major
            Attitude and reference.
        Omega : array_like, shape (3,)
            Body rates [rad/s].

        Returns
        -------
        dict
            ``Vr``, ``Vk`` [J], ``Wf`` [J], ``flip_margin = kr (4 - Vr) - Vk`` [J] (> 0: no
            flip, (5.19)), ``max_error_deg``: the bound ``acos(1 - Wf / (2 kr))`` on the
            attitude error for all later times, and ``delta_ok``: ``Wf < 4 kr (1 - delta^2)``.

        Raises
        ------
        FlipCommandError
            ``kr (4 - Vr(t0)) <= Vk(t0)``: the reference is a half turn away (``phi(R_p) =
            pi``) or the spin is too large, so the attitude could pass through a flip.
        """
        P = self.params
        Rm, Rr = _as_R(R), _as_R(R_r)
        Om = np.asarray(Omega, dtype=float).reshape(3)
        Vr = vr_of(Rm, Rr)
        Vk = 0.5 * float(Om @ self.Im @ Om)
        Wf = P.kr * Vr + Vk
        margin = P.kr * (4.0 - Vr) - Vk
        if not margin > 1e-9 * P.kr:
            raise FlipCommandError(
                f"commanded attitude violates (5.19) kr (4 - Vr) > Vk: Vr = {Vr:.6g} (rotation "
                f"of {math.degrees(rotation_angle(Rm, Rr)):.2f} deg from the reference, a flip "
                f"at 180 deg), Vk = {Vk:.4g} J, kr = {P.kr:.4g}; the LLC could turn the vehicle "
                "over. Command a reference less than a half turn away (or spin down first), or "
                f"raise kr above {Vk / max(4.0 - Vr, 1e-300):.4g}."
            )
        return {
            "Vr": Vr,
            "Vk": Vk,
            "Wf": Wf,
            "flip_margin": margin,
            "max_error_deg": math.degrees(math.acos(max(-1.0, 1.0 - Wf / (2.0 * P.kr)))),
            "delta_ok": bool(Wf < 4.0 * P.kr * (1.0 - P.delta_sq)),
        }


@functools.lru_cache(maxsize=8)
def _controller_for(compiled: CompiledModel, params: HeliControlParameters) -> HelicopterController:
    return HelicopterController(compiled, params)


def controller_for(
    compiled: CompiledModel, params: HeliControlParameters | None = None
) -> HelicopterController:
    """A cached :class:`HelicopterController` (its compiled loops are built once per process)."""
    return _controller_for(compiled, params or HeliControlParameters())


# ---------------------------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class AttitudeRun:
    """LLC alone about a fixed reference.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    X : ndarray, shape (n, 18)
        States.
    U : ndarray, shape (n, 4)
        Inputs ``[Tm, Tt, a, b]``.
    Vr, Wf, residual, angle : ndarray, shape (n,)
        ``Vr``, ``Wf = kr Vr + Vk`` [J], torque-inversion residual [N m], attitude error [rad].
    start : dict
        :meth:`HelicopterController.check_attitude_start` at ``t = 0``.
    wall_time : float
        Seconds spent in the compiled loop.
    """

    t: FloatArray
    X: FloatArray
    U: FloatArray
    Vr: FloatArray
    Wf: FloatArray
    residual: FloatArray
    angle: FloatArray
    start: dict
    wall_time: float

    def decay_rate(self, lo: float = 1e-6, hi_fraction: float = 0.5) -> tuple[float, float]:
        """Least-squares fit ``log Vr ~ c - lambda t`` where ``lo < Vr < hi_fraction Vr(0)``.

        ``lo`` stays above the floor (about 1e-8) where the RK4 drift of ``R`` off SO(3)
        dominates ``3 - tr(Rr^T R)``; ``hi_fraction`` skips the initial transient.

        Returns
        -------
        (float, float)
            ``lambda`` [1/s] and the largest deviation of ``log Vr`` from the line.
        """
        sel = (self.Vr > lo) & (self.Vr < hi_fraction * self.Vr[0])
        t, y = self.t[sel], np.log(self.Vr[sel])
        A = np.column_stack([np.ones_like(t), t])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        return float(-coef[1]), float(np.abs(y - A @ coef).max())


def simulate_attitude(
    controller: HelicopterController,
    R0: ArrayLike,
    Omega0: ArrayLike,
    R_r: ArrayLike | None = None,
    *,
    duration: float = 3.0,
    dt: float = 0.002,
    actuation: str = "rotor",
) -> AttitudeRun:
    """Fly the LLC alone from ``(R0, Omega0)`` towards the fixed reference ``R_r``.

    The HLC is absent: the reference and the nominal main thrust are the hover trim's (so the
    steady state is the trim). Translation is integrated but irrelevant.

    Parameters
    ----------
    controller : HelicopterController
    R0 : array_like, shape (3, 3)
        Initial attitude.
    Omega0 : array_like, shape (3,)
        Initial body rates [rad/s].
    R_r : array_like, shape (3, 3), optional
        Reference; default the trim attitude.
    duration, dt : float
        Simulated time and RK4 step [s].
    actuation : {"rotor", "torque"}, optional
        Realise the commanded torque through the rotor model and the LLC's inversion (default),
        or apply it directly (see :meth:`HelicopterController.attitude_loop`).

    Returns
    -------
    AttitudeRun

    Raises
    ------
    FlipCommandError
        (5.19) fails at the start (see :meth:`HelicopterController.check_attitude_start`).
    """
    trim = controller.trim
    Rr = trim.R if R_r is None else _as_R(R_r)
    start = controller.check_attitude_start(R0, Omega0, Rr)
    steps = max(1, int(round(duration / dt)))
    loop = controller.attitude_loop(steps, dt, actuation=actuation)
    x0 = np.concatenate([np.zeros(6), _as_R(R0).ravel(order="F"), np.asarray(Omega0, float)])
    theta = np.concatenate([Rr.ravel(order="F"), trim.inputs])
    tic = time.perf_counter()
    X, U, M, x_end = loop(x0, theta)
    wall = time.perf_counter() - tic
    X = np.column_stack([X, x_end]).T
    t = dt * np.arange(X.shape[0])
    angle = np.array([rotation_angle(x[6:15], Rr) for x in X])
    return AttitudeRun(
        t=t,
        X=X,
        U=U.T,
        Vr=np.append(M[0], vr_of(x_end[6:15], Rr)),
        Wf=np.append(
            M[1],
            controller.params.kr * vr_of(x_end[6:15], Rr)
            + 0.5 * x_end[15:18] @ controller.Im @ x_end[15:18],
        ),
        residual=M[2],
        angle=angle,
        start=start,
        wall_time=wall,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class HeliPath:
    """A helicopter plan: the planner's chain, shrunk and densified (Sec. 5.4.1).

    Attributes
    ----------
    scene : Scene
        Obstacles, z-up map coordinates [m].
    raw : BubbleChain
        Alg. 1.2.1's chain (planned for ``robot_radius = half_length``).
    chain : BubbleChain
        After :func:`switchpot.planner.densify_chain` (radii reduced by ``half_length``,
        auxiliary bubbles so each centre lies ``enclose``-deep in the next).
    half_length : float
        Half the vehicle length [m]: the clearance the centre of mass keeps.
    centres_ned : ndarray, shape (N, 3)
        Bubble centres in NED, start first.
    radii : ndarray, shape (N,)
        Shrunk radii [m].
    headings : ndarray, shape (N,)
        ``phi_h`` per bubble (Sec. 5.4.2): direction of the next centre in the NED x-y plane;
        the goal bubble keeps the previous heading plus ``goal_yaw``.
    """

    scene: Scene
    raw: BubbleChain
    chain: BubbleChain
    half_length: float
    centres_ned: FloatArray
    radii: FloatArray
    headings: FloatArray

    def __len__(self) -> int:
        return len(self.radii)

    @property
    def start_ned(self) -> FloatArray:
        return self.centres_ned[0]

    @property
    def goal_ned(self) -> FloatArray:
        return self.centres_ned[-1]


def _headings(centres_ned: FloatArray, initial: float, goal_yaw: float) -> FloatArray:
    out = np.empty(len(centres_ned))
    prev = initial
    for i in range(len(centres_ned) - 1):
        d = centres_ned[i + 1] - centres_ned[i]
        # A next centre straight above or below says nothing about the heading: keep it.
        if math.hypot(d[0], d[1]) > 1e-6 * max(1.0, float(np.linalg.norm(d))):
            prev = math.atan2(d[1], d[0])
        out[i] = prev
    out[-1] = prev + goal_yaw
    return out


def plan_heli_path(
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    half_length: float = 1.0,
    delta_offset: float = 0.3,
    radius_cap: float | None = None,
    enclose: float = 0.5,
    goal_yaw: float = 0.0,
    initial_heading: float = 0.0,
    samples: int | None = None,
    seed: int | None = 0,
    Rb: float = 2.0,
) -> HeliPath:
    """Plan a 3-D path for the helicopter's centre of mass (Alg. 1.2.1 + Sec. 5.4.1).

    Parameters
    ----------
    scene : Scene
        3-D obstacles (spheres, triangles, bounds), z-up [m].
    start, goal : array_like, shape (3,)
        Map points [m].
    half_length : float, optional
        Half the vehicle length [m]; the plan is made for ``robot_radius = half_length`` and
        every radius is then reduced by it. The default 1.0 m covers the tail rotor hub at
        ``|lt| = 0.88 m`` plus a small rotor.
    delta_offset : float, optional
        Planner's minimum bubble factor; shrunk radii exceed ``delta_offset * half_length``.
    radius_cap : float, optional
        Cap on planned radii [m]; default ``half_length + Rb`` so no shrunk bubble exceeds
        ``Rb`` (Table 5.1's bubble radius).
    enclose : float, optional
        Depth of each centre in the next bubble (fraction of its radius), ``densify_chain``.
    goal_yaw : float, optional
        Extra heading of the goal bubble [rad] (Fig. 5.6 uses 10 deg).
    initial_heading : float, optional
        Heading used until the path gives one [rad].
    samples, seed : optional
        Planner sampling (see :func:`switchpot.planner.plan_bubbles`).
    Rb : float, optional
        See ``radius_cap``.

    Returns
    -------
    HeliPath

    Raises
    ------
    UnreachableGoalError
        The planner finds no chain (goal enclosed, inside an obstacle, passages too narrow) or
        the vehicle does not fit in the shrunk bubbles. Also a :class:`NoPathError`.
    """
    if scene.dim != 3:
        raise InvalidParameterError(f"the helicopter plans in 3-D; got a {scene.dim}-D scene.")
    half = float(half_length)
    cap = half + float(Rb) if radius_cap is None else float(radius_cap)
    try:
        raw = plan_bubbles(
            scene,
            start,
            goal,
            half,
            samples=samples,
            delta_offset=delta_offset,
            radius_cap=cap,
            seed=seed,
        )
        chain = densify_chain(raw, scene, shrink=half, enclose=enclose)
    except SwitchpotError as exc:
        if isinstance(exc, InvalidParameterError):
            raise
        raise UnreachableGoalError(
            f"no helicopter path from {np.round(np.asarray(start, float), 3).tolist()} to "
            f"{np.round(np.asarray(goal, float), 3).tolist()} for a vehicle of half length "
            f"{half} m: {exc}"
        ) from exc
    centres = chain.centres() @ MAP_TO_NED.T
    return HeliPath(
        scene=scene,
        raw=raw,
        chain=chain,
        half_length=half,
        centres_ned=centres,
        radii=chain.radii(),
        headings=_headings(centres, initial_heading, goal_yaw),
    )


@dataclasses.dataclass(frozen=True, eq=False)
class HeliRun:
    """A bubble or path flight.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s] (every RK4 step).
    X : ndarray, shape (n, 19)
        ``[p (NED), v, R column-major, Omega, phi_r]``.
    U : ndarray, shape (n, 4)
        Inputs applied on ``[t_k, t_k+1)``: ``[Tm, Tt, a, b]`` [N, N, rad, rad].
    monitors : dict of str to ndarray, shape (n,)
        ``MONITOR_NAMES`` (in the current bubble), plus ``W_path`` (5.46) and ``bubble``.
    bubble : ndarray of int, shape (n,)
        Index (start 0) of the current bubble.
    switches : list of dict
        ``t``, ``from``, ``to``, ``W_before``, ``W_after`` (5.46), ``Ws_after`` per switch.
    centres_ned, radii : ndarray
        The bubbles flown (one for a single-bubble run).
    sampled : bool
        Sampled (``dTl``/``dTh``) or continuous control.
    reached : bool
        In the last bubble with ``|p - centre| <= goal_tolerance`` and ``|v| <= speed_tolerance``.
    wall_time : float
        Seconds in the compiled loops and the Python switching logic.
    trim : HoverTrim
    params : HeliControlParameters
    weight : float
        ``m g`` [N], for the input limits of Table 5.1.
    """

    t: FloatArray
    X: FloatArray
    U: FloatArray
    monitors: dict[str, FloatArray]
    bubble: NDArray[np.int64]
    switches: list[dict]
    centres_ned: FloatArray
    radii: FloatArray
    sampled: bool
    reached: bool
    wall_time: float
    trim: HoverTrim
    params: HeliControlParameters
    weight: float

    @property
    def real_time_factor(self) -> float:
        return float(self.t[-1] / self.wall_time) if self.wall_time > 0 else math.inf

    @property
    def position_map(self) -> FloatArray:
        """Positions in z-up map coordinates, shape ``(n, 3)``."""
        return self.X[:, 0:3] @ MAP_TO_NED.T

    def rho(self) -> FloatArray:
        """``|p - c_i| / R_i`` in the current bubble, shape ``(n,)``."""
        c = self.centres_ned[self.bubble]
        return np.linalg.norm(self.X[:, 0:3] - c, axis=1) / self.radii[self.bubble]

    def thrust_tilt(self) -> FloatArray:
        """Angle of the main-rotor thrust ``R G`` from the vertical [rad], shape ``(n,)``."""
        a, b = self.U[:, 2], self.U[:, 3]
        G = np.column_stack([-np.sin(a) * np.cos(b), np.sin(b), -np.cos(a) * np.cos(b)])
        R = self.X[:, 6:15].reshape(-1, 3, 3, order="F")
        return _tilt(np.einsum("nij,nj->ni", R, G))

    def force_tilt(self) -> FloatArray:
        """Angle of the total rotor force ``R f_b`` from the vertical [rad], shape ``(n,)``."""
        a, b, Tm, Tt = self.U[:, 2], self.U[:, 3], self.U[:, 0], self.U[:, 1]
        f = np.column_stack(
            [-Tm * np.sin(a) * np.cos(b), Tm * np.sin(b) + Tt, -Tm * np.cos(a) * np.cos(b)]
        )
        R = self.X[:, 6:15].reshape(-1, 3, 3, order="F")
        return _tilt(np.einsum("nij,nj->ni", R, f))

    def body_tilt(self) -> FloatArray:
        """Angle between body z and the downward vertical [rad], shape ``(n,)``."""
        return np.arccos(np.clip(self.X[:, 14], -1.0, 1.0))


def _initial_state(trim: HoverTrim, p: FloatArray, v: FloatArray, yaw: float) -> FloatArray:
    R = _rot_z(yaw) @ trim.R
    return np.concatenate([p, v, R.ravel(order="F"), np.zeros(3), [heading_of(R)]])


def _ws(ctrl: HelicopterController, x: FloatArray, centre: FloatArray, Rb: float) -> float:
    P = ctrl.params
    rho = (x[0:3] - centre) / Rb
    n2 = float(rho @ rho)
    Un = n2 / (n2 + P.lambda_u * (1.0 - n2))
    return 0.5 * ctrl.m * float(x[3:6] @ x[3:6]) + P.kt * Un


def _fly(
    ctrl: HelicopterController,
    x0: FloatArray,
    centres: FloatArray,
    radii: FloatArray,
    headings: FloatArray,
    *,
    sampled: bool,
    t_max: float,
    goal_tolerance: float,
    speed_tolerance: float,
    min_time: float,
) -> HeliRun:
    """Python loop once per ``dTh``: a compiled period, then the switching decision (5.25)."""
    P = ctrl.params
    N = len(radii)
    for r in radii:
        ctrl.check_kt(float(r))
    i = 0
    if not _ws(ctrl, x0, centres[0], float(radii[0])) < P.kt:
        raise HeliGainError(
            "the start violates (5.25) kt (1 - Un(rho0)) > 1/2 m |v0|^2 in the first bubble "
            f"(Ws = {_ws(ctrl, x0, centres[0], float(radii[0])):.4g} J >= kt = {P.kt:.4g} J): "
            "it could leave the bubble. Start closer to the centre or slower, or raise kt "
            "within (5.42)."
        )
    loop = ctrl.sampled_loop if sampled else ctrl.continuous_loop.function
    periods = int(math.ceil(t_max / P.dTh - 1e-9))
    xs, ws, bubbles, switches = [], [], [], []
    x = np.asarray(x0, dtype=float).copy()
    reached = False
    tic = time.perf_counter()
    for k in range(periods):
        R = x[6:15].reshape(3, 3, order="F")
        x[6:15] = _orthonormalise(R).ravel(order="F")
        theta = np.array([*centres[i], radii[i], headings[i]])
        out = loop(x, theta)
        X, W, x_end = np.array(out[0]), np.array(out[1]), np.array(out[-1]).ravel()
        if not np.all(np.isfinite(x_end)):
            raise HelicopterControlError(
                f"the closed loop diverged in bubble {i} at t = {k * P.dTh:.2f} s (non-finite "
                "state); check dt and the gains."
            )
        xs.append(X.T)
        ws.append(W.T)
        bubbles.append(np.full(X.shape[1], i))
        x = x_end
        t_now = (k + 1) * P.dTh
        if i < N - 1:
            W_before = (N - 1 - i) * P.kt + _ws(ctrl, x, centres[i], float(radii[i]))
            Ws_next = _ws(ctrl, x, centres[i + 1], float(radii[i + 1]))
            if Ws_next < P.kt:  # (5.25) in the next bubble, same kt
                switches.append(
                    {
                        "t": t_now,
                        "from": i,
                        "to": i + 1,
                        "W_before": W_before,
                        "W_after": (N - 2 - i) * P.kt + Ws_next,
                        "Ws_after": Ws_next,
                    }
                )
                i += 1
        elif t_now >= min_time:
            err = float(np.linalg.norm(x[0:3] - centres[i]))
            if err <= goal_tolerance and float(np.linalg.norm(x[3:6])) <= speed_tolerance:
                reached = True
                break
    wall = time.perf_counter() - tic
    X = np.vstack([*xs, x[None]])
    Wm = np.vstack(ws)
    Wm = np.vstack([Wm, Wm[-1:]])  # the input row of the final state: the last one held
    bubble = np.concatenate([*bubbles, [i]])
    t = P.dt * np.arange(X.shape[0])
    mon = {name: Wm[:, 5 + j] for j, name in enumerate(MONITOR_NAMES)}
    # The final sample's monitors belong to the bubble current after the last switch.
    mon["Ws"][-1] = _ws(ctrl, x, centres[i], float(radii[i]))
    mon["W_path"] = (N - 1 - bubble) * P.kt + mon["Ws"]
    return HeliRun(
        t=t,
        X=X,
        U=Wm[:, 0:4],
        monitors=mon,
        bubble=bubble,
        switches=switches,
        centres_ned=np.asarray(centres, float),
        radii=np.asarray(radii, float),
        sampled=sampled,
        reached=reached,
        wall_time=wall,
        trim=ctrl.trim,
        params=P,
        weight=ctrl.weight,
    )


def fly_bubble(
    controller: HelicopterController,
    rho0: ArrayLike = (0.5, 0.3, -0.2),
    v0: ArrayLike = (0.05, -0.05, 0.04),
    *,
    yaw_target: float = math.radians(5.0),
    initial_yaw: float = 0.0,
    Rb: float | None = None,
    duration: float = 60.0,
    sampled: bool = False,
    goal_tolerance: float = 0.05,
    speed_tolerance: float = 0.01,
) -> HeliRun:
    """Stabilise at the centre of one bubble (Fig. 5.4).

    Parameters
    ----------
    controller : HelicopterController
    rho0 : array_like, shape (3,)
        Initial offset from the centre as a fraction of ``Rb`` (NED).
    v0 : array_like, shape (3,)
        Initial velocity [m/s] (Fig. 5.4: ``[0.05, -0.05, 0.04]``).
    yaw_target : float, optional
        ``phi_h`` [rad] (Fig. 5.4: 5 deg).
    initial_yaw : float, optional
        Initial heading [rad]; the attitude is the trim's rotated to it.
    Rb : float, optional
        Bubble radius [m]; default ``params.Rb`` (2 m). Centre at the NED origin.
    duration : float, optional
        Simulated time [s].
    sampled : bool, optional
        Sampled LLC/HLC (``dTl``, ``dTh``) instead of continuous.
    goal_tolerance, speed_tolerance : float, optional
        ``reached`` means within these of the centre and of rest at the end [m], [m/s].

    Returns
    -------
    HeliRun

    Raises
    ------
    HeliGainError
        ``kt`` above (5.42) for ``Rb``, or the start violates (5.25).
    """
    P = controller.params
    Rb = P.Rb if Rb is None else float(Rb)
    p0 = Rb * np.asarray(rho0, dtype=float)
    x0 = _initial_state(controller.trim, p0, np.asarray(v0, dtype=float), initial_yaw)
    return _fly(
        controller,
        x0,
        np.zeros((1, 3)),
        np.array([Rb]),
        np.array([float(yaw_target)]),
        sampled=sampled,
        t_max=duration,
        goal_tolerance=goal_tolerance,
        speed_tolerance=speed_tolerance,
        min_time=duration,  # fly the whole duration; "reached" is judged at its end
    )


def fly_path(
    controller: HelicopterController,
    path: HeliPath,
    *,
    sampled: bool = False,
    t_max: float = 900.0,
    goal_tolerance: float = 0.05,
    speed_tolerance: float = 0.01,
    v0: ArrayLike = (0.0, 0.0, 0.0),
    initial_yaw: float | None = None,
) -> HeliRun:
    """Fly a :class:`HeliPath` from its start bubble to its goal bubble (Sec. 5.4.2).

    Switches from bubble ``i`` to ``i + 1`` (towards the goal) at the first HLC instant where
    (5.25) holds in ``i + 1`` with the same ``kt``, i.e. ``Ws_{i+1} < kt``; so
    ``W_path = (N - 1 - i) kt + Ws_i`` drops at every switch.

    Parameters
    ----------
    controller : HelicopterController
    path : HeliPath
    sampled : bool, optional
        Sampled LLC/HLC instead of continuous.
    t_max : float, optional
        Give up after this simulated time [s] (``reached`` is then False).
    goal_tolerance, speed_tolerance : float, optional
        Arrival test in the goal bubble [m], [m/s].
    v0 : array_like, shape (3,), optional
        Initial velocity, NED [m/s].
    initial_yaw : float, optional
        Initial heading [rad]; default the first bubble's ``phi_h``.

    Returns
    -------
    HeliRun

    Raises
    ------
    HeliGainError
        ``kt`` above (5.42) for the smallest bubble, or the start violates (5.25).
    """
    yaw = float(path.headings[0]) if initial_yaw is None else float(initial_yaw)
    x0 = _initial_state(controller.trim, path.start_ned, np.asarray(v0, dtype=float), yaw)
    return _fly(
        controller,
        x0,
        path.centres_ned,
        path.radii,
        path.headings,
        sampled=sampled,
        t_max=t_max,
        goal_tolerance=goal_tolerance,
        speed_tolerance=speed_tolerance,
        min_time=0.0,
    )


# ---------------------------------------------------------------------------------------------
# Certificates and scenarios
# ---------------------------------------------------------------------------------------------


def certificate(run: HeliRun, path: HeliPath | None = None) -> dict[str, Any]:
    """What the run shows, as JSON-able numbers (the bounds of Sec. 5.3-5.4).

    Returns
    -------
    dict
        ``reached``, ``left_bubble`` (max ``rho >= 1``), ``max_rho``, input ranges and whether
        they lie in Table 5.1's limits, tilt maxima against ``trim + gamma_i``, ``W_path`` at
        the switches and whether it dropped at each, the LLC/HLC solve residuals,
        ``min_clearance_margin`` (clearance of the centre of mass minus the half length, for a
        path) and ``holds``: all of reached, inside, no collision, inputs in range, tilt bound,
        ``W_path`` dropping.
    """
    P, trim = run.params, run.trim
    U = run.U
    weight = run.weight
    gamma = P.gamma_i
    G_trim = np.array(
        [
            -math.sin(trim.a) * math.cos(trim.b),
            math.sin(trim.b),
            -math.cos(trim.a) * math.cos(trim.b),
        ]
    )
    thrust_trim = float(_tilt((trim.R @ G_trim)[None])[0])
    body_trim = float(math.acos(min(1.0, trim.R[2, 2])))
    rho = run.rho()
    W_switch = [(s["W_before"], s["W_after"]) for s in run.switches]
    out: dict[str, Any] = {
        "reached": bool(run.reached),
        "sampled": bool(run.sampled),
        "bubbles": int(len(run.radii)),
        "switches": len(run.switches),
        "max_rho": float(rho.max()),
        "left_bubble": bool(rho.max() >= 1.0),
        "Tm_range_N": [float(U[:, 0].min()), float(U[:, 0].max())],
        "Tt_range_N": [float(U[:, 1].min()), float(U[:, 1].max())],
        "a_range_deg": [float(np.degrees(U[:, 2].min())), float(np.degrees(U[:, 2].max()))],
        "b_range_deg": [float(np.degrees(U[:, 3].min())), float(np.degrees(U[:, 3].max()))],
        "inputs_within_limits": bool(
            U[:, 0].min() >= 0.5 * weight
            and U[:, 0].max() <= 2.0 * weight
            and U[:, 1].min() >= 0.0
            and U[:, 1].max() <= 0.5 * weight
        ),
        "gamma_i_deg": math.degrees(gamma),
        "max_thrust_tilt_deg": float(np.degrees(run.thrust_tilt().max())),
        "trim_thrust_tilt_deg": math.degrees(thrust_trim),
        "max_force_tilt_deg": float(np.degrees(run.force_tilt().max())),
        "max_commanded_tilt_deg": float(np.degrees(run.monitors["tilt_cmd"].max())),
        "max_body_tilt_deg": float(np.degrees(run.body_tilt().max())),
        "trim_body_tilt_deg": math.degrees(body_trim),
        "tilt_within_bound": bool(run.thrust_tilt().max() <= thrust_trim + gamma),
        "W_path_at_switches": W_switch,
        "W_path_drops_at_switches": bool(all(b > a for b, a in W_switch)),
        "W_path_start": float(run.monitors["W_path"][0]),
        "W_path_end": float(run.monitors["W_path"][-1]),
        "max_llc_residual_Nm": float(run.monitors["llc_residual"].max()),
        "max_hlc_residual": float(run.monitors["hlc_residual"].max()),
        "final_position_error_m": float(np.linalg.norm(run.X[-1, 0:3] - run.centres_ned[-1])),
        "final_speed_m_s": float(np.linalg.norm(run.X[-1, 3:6])),
        "final_heading_deg": float(np.degrees(heading_of(run.X[-1, 6:15]))),
        "simulated_time_s": float(run.t[-1]),
        "wall_time_s": float(run.wall_time),
        "real_time_factor": float(run.real_time_factor),
    }
    if path is not None:
        clearance = path.scene.clearance(run.position_map)
        out["min_clearance_margin_m"] = float((clearance - path.half_length).min())
        out["collision"] = bool(clearance.min() <= path.half_length)
    checks = {
        "goal": out["reached"],
        "left_bubble": not out["left_bubble"],
        "collision": not out.get("collision", False),
        "inputs": out["inputs_within_limits"],
        "tilt": out["tilt_within_bound"],
        "W_path_drops": out["W_path_drops_at_switches"],
    }
    out["holds"] = bool(all(checks.values()))
    out["violations"] = [name for name, ok in checks.items() if not ok]
    return out


#: Scenario names understood by :func:`run_heli_scenario`.
SCENARIOS = ("heli-bubble", "heli-path")


def default_path_problem() -> tuple[Scene, FloatArray, FloatArray]:
    """The scene of ``heli-path``: 30 random spheres above a terrain mesh in a 14 m cube.

    :func:`switchpot.maps.random_spheres` with seed 4, 8 % sphere coverage, an 8 x 8 terrain of
    3 m relief, start and goal 2 m clear of everything. The plan for a half length of 1 m climbs
    about 5 m between spheres and comes back down (22 m, 106 bubbles after augmentation, the
    smallest of radius 0.26 m, so ``kt = 0.131`` sits within (5.42) down to 0.17 m).

    Returns
    -------
    (Scene, ndarray, ndarray)
        Scene (z up), start and goal (map coordinates) [m].
    """
    from switchpot.maps import random_spheres

    problem = random_spheres(
        30, size=14.0, seed=4, coverage=0.08, robot_radius=1.0, free_radius=2.0,
        terrain_cells=8, terrain_amplitude=3.0,
    )  # fmt: skip
    return problem.scene, problem.start, problem.goal


@dataclasses.dataclass(frozen=True)
class HeliPathSettings:
    """How :func:`run_heli_path` plans and flies a path (``heli-path``: ``goal_yaw = 10 deg``).

    The ``plan`` fields are the keyword arguments of :func:`plan_heli_path`, the ``flight`` fields
    those of :func:`fly_path` (see there for the details).

    Attributes
    ----------
    half_length : float
        Half the vehicle length [m], > 0 (plan).
    delta_offset : float
        Planner's minimum bubble factor, >= 0 (plan).
    radius_cap : float or None
        Cap on planned radii [m], > ``half_length``; ``None``: ``half_length + Rb`` (plan).
    enclose : float
        Depth of each centre in the next bubble, in ``(0, 1)`` (plan).
    goal_yaw : float
        Extra heading of the goal bubble [rad] (plan).
    initial_heading : float
        Heading used until the path gives one [rad] (plan).
    samples : int or None
        Planner samples per bubble, >= 4; ``None``: its 3-D default (plan).
    seed : int
        Planner seed, >= 0 (plan).
    t_max : float
        Give up after this simulated time [s] (flight).
    goal_tolerance, speed_tolerance : float
        Arrival test in the goal bubble [m], [m/s] (flight).
    """

    half_length: float = 1.0
    delta_offset: float = 0.3
    radius_cap: float | None = None
    enclose: float = 0.5
    goal_yaw: float = 0.0
    initial_heading: float = 0.0
    samples: int | None = None
    seed: int = 0
    t_max: float = 900.0
    goal_tolerance: float = 0.05
    speed_tolerance: float = 0.01

    _PLAN = (
        "half_length", "delta_offset", "radius_cap", "enclose", "goal_yaw", "initial_heading",
        "samples", "seed",
    )  # fmt: skip

    def __post_init__(self) -> None:
        checks = {
            "half_length": (lambda v: v > 0, "> 0 [m]"),
            "delta_offset": (lambda v: v >= 0, ">= 0"),
            "enclose": (lambda v: 0 < v < 1, "in (0, 1)"),
            "goal_yaw": (lambda v: True, "finite [rad]"),
            "initial_heading": (lambda v: True, "finite [rad]"),
            "t_max": (lambda v: v > 0, "> 0 [s]"),
            "goal_tolerance": (lambda v: v > 0, "> 0 [m]"),
            "speed_tolerance": (lambda v: v > 0, "> 0 [m/s]"),
        }
        if self.radius_cap is not None:
            checks["radius_cap"] = (lambda v: v > self.half_length, "> half_length [m]")
        for name, (ok, what) in checks.items():
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, numbers.Real)
                or not math.isfinite(value)
                or not ok(value)
            ):
                raise InvalidParameterError(
                    f"HeliPathSettings.{name} = {shown(value)} must be {what}."
                )
        for name, low in (("samples", 4), ("seed", 0)):
            value = getattr(self, name)
            if value is None and name == "samples":
                continue
            if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
                raise InvalidParameterError(
                    f"HeliPathSettings.{name} = {shown(value)} must be a whole number >= {low}."
                )

    def plan(self) -> dict[str, Any]:
        """Keyword arguments of :func:`plan_heli_path`."""
        return {name: getattr(self, name) for name in self._PLAN}

    def flight(self) -> dict[str, Any]:
        """Keyword arguments of :func:`fly_path`."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in self._PLAN
        }
