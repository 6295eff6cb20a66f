"""Runs of the helicopter's closed loops and their results: the LLC alone about a fixed reference
(Sec. 5.3.1, :func:`simulate_attitude`) and the bubble loop with its switching decision once per
``dTh`` (:func:`_fly`, Sec. 5.4.2), which :mod:`switchpot.vehicles.helicopter.flight` starts.

Apart from the controller because these hold the Python-side loop, the timing and the result
types; the controller only builds CasADi functions.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.errors import HelicopterControlError, HeliGainError
from switchpot.results import SimulationResult
from switchpot.vehicles.helicopter.control import MONITOR_NAMES, HelicopterController
from switchpot.vehicles.helicopter.gains import HeliControlParameters, normalised_potential
from switchpot.vehicles.helicopter.rotations import (
    MAP_TO_NED,
    FloatArray,
    _as_R,
    _orthonormalise,
    _tilt,
    rotation_angle,
    vr_of,
)
from switchpot.vehicles.helicopter.trim import HoverTrim


@dataclasses.dataclass(frozen=True, eq=False)
class AttitudeRun(SimulationResult):
    """LLC alone about a fixed reference.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    X : ndarray, shape (n, 18)
        States.
    U : ndarray, shape (n - 1, 4)
        Inputs ``[Tm, Tt, a, b]``, one row per step.
    Vr, Wf, residual, angle : ndarray, shape (n,)
        ``Vr``, ``Wf = kr Vr + Vk`` [J], torque-inversion residual [N m], attitude error [rad].
    start : dict
        :meth:`HelicopterController.check_attitude_start` at ``t = 0``.
    wall_time : float
        Seconds spent in the compiled loop.
    """

    # the common result face (switchpot.results): the plant's 18 states
    STATE_NAMES: ClassVar[tuple[str, ...]] = (
        "px", "py", "pz", "vx", "vy", "vz", "R11", "R21", "R31", "R12", "R22", "R32",
        "R13", "R23", "R33", "wx", "wy", "wz",
    )  # fmt: skip
    INPUT_NAMES: ClassVar[tuple[str, ...]] = ("Tm", "Tt", "a", "b")
    STATE_FIELD: ClassVar[str] = "X"

    t: FloatArray
    X: FloatArray
    U: FloatArray
    Vr: FloatArray
    Wf: FloatArray
    residual: FloatArray
    angle: FloatArray
    start: dict
    wall_time: float

    @property
    def inputs(self) -> FloatArray:
        """``U`` at every sample time: ``U`` holds one row per step, the last one is held."""
        return np.vstack([self.U, self.U[-1:]])

    @property
    def monitors(self) -> dict[str, FloatArray]:
        """``Vr``, ``Wf`` and the attitude error ``angle`` (the residual is per step)."""
        return {"Vr": self.Vr, "Wf": self.Wf, "angle": self.angle}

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
class HeliRun(SimulationResult):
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
    mass : float
        ``m`` [kg] (NaN when not given), and
    inertia : tuple of float or None
        ``(Ixx, Iyy, Izz)`` [kg m^2]: what App. B's sample-time bounds need
        (:mod:`switchpot.vehicles.helicopter.sampling`).
    """

    # the common result face (switchpot.results): the plant's 18 states and the yaw reference
    STATE_NAMES: ClassVar[tuple[str, ...]] = (
        "px", "py", "pz", "vx", "vy", "vz", "R11", "R21", "R31", "R12", "R22", "R32",
        "R13", "R23", "R33", "wx", "wy", "wz", "phi_r",
    )  # fmt: skip
    INPUT_NAMES: ClassVar[tuple[str, ...]] = ("Tm", "Tt", "a", "b")
    STATE_FIELD: ClassVar[str] = "X"
    INPUT_FIELD: ClassVar[str] = "U"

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
    mass: float = math.nan
    inertia: tuple[float, float, float] | None = None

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


def _ws(ctrl: HelicopterController, x: FloatArray, centre: FloatArray, Rb: float) -> float:
    P = ctrl.params
    rho = (x[0:3] - centre) / Rb
    Un = normalised_potential(float(rho @ rho), P.lambda_u)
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
        mass=ctrl.m,
        inertia=(float(ctrl.Im[0, 0]), float(ctrl.Im[1, 1]), float(ctrl.Im[2, 2])),
    )
