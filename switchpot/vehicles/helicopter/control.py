"""Two-time-scale control of the hover-mode helicopter (Ch. 5): the LLC, the HLC and their
compiled closed loops.

Everything here runs on the compiled model
(``switchpot.codegen.compile(models.get("helicopter"))``):
CasADi functions built once per parameter set, with the nonlinear solves unrolled in SX so they
live inside the compiled closed loops. Python runs once per higher-level period (``dTh``), never
once per integration step (that loop is :mod:`switchpot.vehicles.helicopter.simulation`).

Layers (SPEC section 8, dissertation Sec. 5.3-5.4):

* **LLC** (5.12), attitude on SO(3) without any angle parametrisation:
  ``Vr = 3 - tr(Rr^T R)``, ``s_delta = vee(Rr^T R - R^T Rr)``,
  ``tau_cmd = -kr s_delta - Kw Omega`` with ``Kw = k_w Im`` (or ``k_w mu_min I3``: the field
  ``damping`` of :class:`HeliControlParameters`),
  and the inversion ``tau_b(Tm, Tt, a, b) = tau_cmd`` by an unrolled Levenberg-Marquardt solve
  warm-started at the HLC's steady inputs; ``Tm`` leaves the HLC's value only when it must.
* **HLC** (5.20)-(5.38): bubble potential ``Un``, desired force
  ``f_d = -(m g e3 + kt/Rb dUn/drho + kv v)``, the 2-unknown Newton solve of (5.30)/(5.33) for
  ``(Tm, Tt)`` with ``G`` from the steady torque balance (5.16)/(5.31), ``Rr`` by Rodrigues
  (5.34) and the yaw compensator (5.36)-(5.38).
* **Sampling** (Sec. 5.4.3): LLC every ``dTl``, HLC every ``dTh``, inputs held, the plant
  integrated by fixed-step RK4 at ``dt``.

Frames: NED for the vehicle (see :mod:`switchpot.vehicles.helicopter.rotations`).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import (
    FlipCommandError,
    HelicopterControlError,
    HeliGainError,
    InvalidParameterError,
    shown,
)
from switchpot.simulate import ClosedLoop, closed_loop
from switchpot.two_time_scale import TwoLevelController
from switchpot.vehicles.helicopter.gains import HeliControlParameters, kt_upper_bound
from switchpot.vehicles.helicopter.rotations import (
    FloatArray,
    _angle_from_down,
    _as_R,
    _rz,
    _skew,
    _vee,
    _wrap,
    rotation_angle,
    vr_of,
)
from switchpot.vehicles.helicopter.trim import HoverTrim, hover_trim

_E3 = np.array([0.0, 0.0, 1.0])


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
        if P.damping == "inertia":
            tau = -P.kr * s - P.k_w * ca.mtimes(Im, Om)  # the default: kept as it always was
        else:
            tau = -P.kr * s - ca.mtimes(ca.DM(P.damping_matrix(np.diag(self.Im))), Om)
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

    # -- the two levels -----------------------------------------------------------------------
    def levels(self, theta: ca.SX) -> TwoLevelController:
        """Sec. 2.4's composition (Fig. 2.4) in bubble ``theta``: the HLC (slow, the potential
        ``Un``) makes the reference ``(R_r, u_ss)`` from ``x_aug[19]``, the LLC (fast, the
        attitude) tracks it.

        Returns
        -------
        TwoLevelController
            ``x_aug -> (hlc outputs, llc outputs)`` (:attr:`hlc`'s and :attr:`llc`'s, as lists);
            ``.fast(x_aug, hlc outputs)`` alone serves the sampled loop, whose LLC runs on a
            held reference.
        """
        return TwoLevelController(
            lambda x: list(self.hlc(x[0:3], x[3:6], x[18], theta)),
            lambda x, reference: list(self.llc(x[0:18], reference[0], reference[1])),
        )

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
        hlc_out, llc_out = self.levels(theta)(x)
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
        levels = self.levels(theta)
        hlc_out = levels.slow(x0)  # sampled once, held for dTh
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
            llc_out = levels.fast(xk, hlc_out)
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
