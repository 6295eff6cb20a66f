"""Closed-loop runs of the wheeled pendulum: the result type, the loops and the drivers.

:class:`PendulumRun` (one sampled run), the compiled closed loops (memoised per model, plant, limit,
gains and step), the driver that runs them period by period with a Python decision between calls,
the choice of ``kSigma`` and the terminal phases at a target (design choices 3 and 4 of the package
docstring, :mod:`switchpot.vehicles.wheeled_pendulum`), and :func:`simulate_velocity` (Sec. 4.5) and
:func:`simulate_position` (Sec. 4.6). Apart from :mod:`~switchpot.vehicles.wheeled_pendulum.control`
because here time passes and decisions are taken; the bubble-chain crossing built on these pieces is
:mod:`~switchpot.vehicles.wheeled_pendulum.navigation`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import PendulumControlError, PitchIneffectiveError, PitchLimitError, shown
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1, WheeledPendulumParameters
from switchpot.potentials import wrap_angle
from switchpot.results import SimulationResult
from switchpot.simulate import closed_loop
from switchpot.vehicles.wheeled_pendulum.control import (
    ALPHA,
    ALPHADOT,
    APPROACH,
    POSITION_MONITOR,
    TERMINAL,
    THETA,
    THETADOT,
    V,
    augmented_dynamics,
    compiled_pendulum,
    plant_dynamics,
    position_law,
    velocity_law,
)
from switchpot.vehicles.wheeled_pendulum.gains import (
    PositionGains,
    VelocityGains,
    check_centre_of_mass,
    check_pitch_limit,
    k_sigma_interval,
)

__all__ = [
    "DEFAULT_DT",
    "PendulumRun",
    "k_sigma_certified",
    "simulate_position",
    "simulate_velocity",
]

#: Integration step of every closed loop [s]: 10x below the fastest lower-level time constant
#: (1/50 s with the default gains).
DEFAULT_DT = 0.005


@dataclasses.dataclass(frozen=True, eq=False)
class PendulumRun(SimulationResult):
    """A simulated closed-loop run.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Times [s].
    x : numpy.ndarray, shape (N, 8)
        Augmented state ``[xo, yo, theta, alpha, alphadot, v, thetadot, alpha_r]``.
    tau : numpy.ndarray, shape (N, 2)
        Motor torques [N m].
    monitor : dict of str to numpy.ndarray
        Extra signals, each shape (N,).
    alpha_m : float
        Pitch limit [rad].
    wall_time_s : float
        Time spent in the compiled loops and the decision logic [s] (not building them).
    build_time_s : float
        Time spent building the closed-loop functions [s] (0 when memoised).
    events : tuple of (float, str)
        Decisions taken: (time [s], what).
    """

    # the common result face (switchpot.results): x is the model's 7 states and the pitch
    # reference alpha_r the controller integrates
    STATE_NAMES: ClassVar[tuple[str, ...]] = (
        "xo", "yo", "theta", "alpha", "alphadot", "v", "thetadot", "alpha_r"
    )  # fmt: skip
    INPUT_NAMES: ClassVar[tuple[str, ...]] = ("tau_r", "tau_l")
    WALL_TIME_FIELD: ClassVar[str] = "wall_time_s"
    MONITOR_FIELD: ClassVar[str] = "monitor"
    # the crossing's monitors beyond the shared units (V, kv_eff, k_sigma stay "unit unknown")
    UNITS: ClassVar[dict[str, str]] = {
        "bubble_x": "m", "bubble_y": "m", "bubble_R": "m", "alpha_star": "rad", "mode": "index"
    }  # fmt: skip

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    monitor: dict
    alpha_m: float
    wall_time_s: float
    build_time_s: float
    events: tuple = ()

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock second of the loop (excluding its construction)."""
        return self.duration / max(self.wall_time_s, 1e-12)

    @property
    def max_abs_alpha(self) -> float:
        """``max |alpha|`` over the run [rad]."""
        return float(np.abs(self.x[:, ALPHA]).max())

    def settling_time(self, signal: np.ndarray, band: float) -> float:
        """First time after which ``|signal| <= band`` for the rest of the run.

        Parameters
        ----------
        signal : numpy.ndarray, shape (N,)
            Sampled like :attr:`t`.
        band : float
            Half width of the band, same unit as ``signal``.

        Returns
        -------
        float
            [s]; ``inf`` if the signal is outside the band at the end.
        """
        outside = np.flatnonzero(np.abs(signal) > band)
        if outside.size == 0:
            return float(self.t[0])
        if outside[-1] == len(signal) - 1:
            return math.inf
        return float(self.t[outside[-1] + 1])


def _plant_key(plant: dict[str, float] | None) -> tuple:
    return tuple(sorted((plant or {}).items()))


@functools.cache
def _velocity_loop(
    compiled: CompiledModel, plant_key: tuple, alpha_m: float, gains: VelocityGains, dt: float,
    steps: int,
):
    plant = plant_dynamics(compiled, **dict(plant_key))
    law = velocity_law(compiled, alpha_m, gains)
    # mapaccum (unroll_limit=0): constant graph size, built in milliseconds
    return closed_loop(augmented_dynamics(plant), law, dt, steps, unroll_limit=0)


@functools.cache
def _position_loop(
    compiled: CompiledModel, plant_key: tuple, alpha_m: float, gains: PositionGains, dt: float,
    steps: int,
):
    plant = plant_dynamics(compiled, **dict(plant_key))
    law, monitor = position_law(compiled, alpha_m, gains)
    return closed_loop(
        augmented_dynamics(plant), law, dt, steps, monitor, POSITION_MONITOR, unroll_limit=0
    )


def _drive(loop, xa: np.ndarray, duration: float, decide) -> tuple:
    """Run ``loop`` period by period; ``decide(t, xa)`` returns the next ``theta`` or None to
    stop. Returns ``(X, U, M, T, wall)`` sampled every step (parameters ``T`` too)."""
    n_max = max(1, math.ceil(duration / loop.period - 1e-9))
    Xs, Us, Ms, Ts = [], [], [], []
    start = time.perf_counter()
    for k in range(n_max):
        theta = decide(k * loop.period, xa)
        if theta is None:
            break
        X, U, M, xa = loop(xa, np.asarray(theta, dtype=float))
        Xs.append(X)
        Us.append(U)
        Ms.append(M)
        Ts.append(np.repeat(np.asarray(theta, dtype=float)[:, None], loop.steps, axis=1))
    wall = time.perf_counter() - start
    X = np.concatenate([*Xs, xa[:, None]], axis=1).T
    U = np.concatenate(Us, axis=1).T
    M = np.concatenate(Ms, axis=1).T
    T = np.concatenate(Ts, axis=1).T
    # the final state repeats the last input, monitor and parameters
    return X, np.vstack([U, U[-1]]), np.vstack([M, M[-1]]), np.vstack([T, T[-1]]), wall


def _checked_setup(alpha_m: float, parameters) -> tuple[float, CompiledModel]:
    """The checked pitch limit and the compiled controller model every simulation starts from
    (raises :class:`PitchLimitError` / :class:`PitchIneffectiveError` on bad input)."""
    alpha_m = check_pitch_limit(alpha_m)
    compiled = compiled_pendulum(parameters)
    check_centre_of_mass(compiled)
    return alpha_m, compiled


def _initial_state(x0: ArrayLike, alpha_m: float) -> np.ndarray:
    x0 = np.asarray(x0, dtype=float).reshape(7)
    if not np.isfinite(x0).all():
        raise PendulumControlError(f"initial state {x0} is not finite.")
    if not abs(x0[ALPHA]) < alpha_m:
        raise PitchLimitError(
            f"initial pitch {x0[ALPHA]:.4g} rad is not inside the limit alpha_m = "
            f"{alpha_m:.4g} rad (Sec. 4.5: alpha(t0) must lie in As = {{|alpha| < alpha_m}})."
        )
    return np.concatenate([x0, [x0[ALPHA]]])  # alpha_r(t0) = alpha(t0)


def simulate_velocity(
    x0: ArrayLike,
    v_d: float,
    theta_d: float,
    *,
    alpha_m: float,
    duration: float = 25.0,
    gains: VelocityGains = VelocityGains(),  # noqa: B008 (frozen, immutable)
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: dict[str, float] | None = None,
    dt: float = DEFAULT_DT,
    period: float = 1.0,
) -> PendulumRun:
    """Run the velocity controller of Sec. 4.5 (Figs. 4.3, 4.4).

    Parameters
    ----------
    x0 : array_like, shape (7,)
        Initial state ``[xo, yo, theta, alpha, alphadot, v, thetadot]``; ``alpha_r(0) =
        alpha(0)``.
    v_d, theta_d : float
        Set-points [m/s], [rad].
    alpha_m : float
        Pitch limit [rad], ``|alpha(0)| < alpha_m < pi/2``.
    duration : float, optional
        Simulated time [s].
    gains : VelocityGains, optional
    parameters : WheeledPendulumParameters, optional
        Controller model (and the plant's, unless ``plant`` overrides some).
    plant : dict, optional
        Plant parameter overrides (model mismatch), e.g. ``{"Iyy": 1.914}``.
    dt : float, optional
        RK4 step [s].
    period : float, optional
        Simulated time per compiled call [s] (the set-points are constant: no decisions).

    Returns
    -------
    PendulumRun
        ``monitor`` has ``alpha_r_dot``.

    Raises
    ------
    PitchLimitError
        ``alpha_m`` outside ``(0, pi/2)`` or ``|alpha(0)| >= alpha_m``.
    PitchIneffectiveError
        ``cz <= 0`` in the controller model.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    xa0 = _initial_state(x0, alpha_m)
    steps = max(1, round(period / dt))
    t_build = time.perf_counter()
    loop = _velocity_loop(compiled, _plant_key(plant), alpha_m, gains, dt, steps)
    build = time.perf_counter() - t_build
    theta = [float(v_d), float(theta_d)]
    X, U, _M, _T, wall = _drive(loop, xa0, duration, lambda _t, _x: theta)
    return PendulumRun(
        t=dt * np.arange(X.shape[0]),
        x=X,
        tau=U[:, :2],
        monitor={"alpha_r_dot": U[:, 2]},
        alpha_m=alpha_m,
        wall_time_s=wall,
        build_time_s=build,
    )


def _geometry(xa: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """``(rho, xi)`` of the state relative to a target point."""
    e = xa[:2] - target
    rho = float(np.hypot(*e))
    if rho < 1e-12:
        return 0.0, 1.0
    return rho, float((e[0] * math.cos(xa[THETA]) + e[1] * math.sin(xa[THETA])) / rho)


class _Gain:
    """``kSigma`` selection (design choice 3) for one controller model and pitch limit."""

    def __init__(self, compiled: CompiledModel, alpha_m: float, gains: PositionGains):
        self.gains = gains
        self.f_max = float(compiled.f_ss(gains.alpha_margin * alpha_m, 0.0))
        if not self.f_max > 0.0:
            raise PitchIneffectiveError(
                f"f_ss(alpha_max, 0) = {self.f_max:.4g} m/s^2: no positive kSigma exists."
            )

    def interval(
        self,
        xa: np.ndarray,
        targets: np.ndarray,
        rho_limit: ArrayLike | None = None,
        heading_energy: ArrayLike = 0.0,
    ) -> tuple:
        targets = np.atleast_2d(targets)
        e = xa[None, :2] - targets
        rho = np.linalg.norm(e, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = np.where(
                rho > 1e-12,
                (e[:, 0] * math.cos(xa[THETA]) + e[:, 1] * math.sin(xa[THETA])) / rho,
                1.0,
            )
        g = self.gains
        k_lo, k_hi = k_sigma_interval(
            rho, xi, xa[V], xa[THETADOT], self.f_max, g.sigma, rho_limit,
            heading_energy=heading_energy, yaw_weight=g.yaw_weight,
        )
        return rho, k_lo, k_hi

    def choose(self, k_hi: ArrayLike) -> np.ndarray:
        return np.minimum(self.gains.k_sigma_safety * np.asarray(k_hi), self.gains.k_sigma_max)


class _Terminal:
    """Phases at a final target (design choice 4): ``approach`` (Prop. 4.2) -> ``align`` (turn
    to face, or back onto, the target under the position hold, which rolls it onto the target)
    -> ``rotate`` (in place to the goal heading) -> ``done``."""

    def __init__(self, target: np.ndarray, heading: float | None, gains: PositionGains):
        self.target, self.heading, self.gains = target, heading, gains
        self.phase = "approach"
        self.heading_cmd = 0.0

    def update(self, xa: np.ndarray, t: float, events: list) -> None:
        g = self.gains
        rho, _ = _geometry(xa, self.target)
        at_rest = (
            abs(xa[V]) < g.rotate_speed and abs(xa[THETADOT]) < 0.01 and abs(xa[ALPHADOT]) < 0.01
        )
        if self.phase == "approach" and rho < g.terminal_radius:
            self.phase = "align"
            events.append((t, f"terminal: align and roll onto the target (rho = {rho:.3g} m)"))
        if self.phase == "align":
            if rho > g.rotate_radius:
                e = self.target - xa[:2]
                facing = math.atan2(e[1], e[0])
                backing = wrap_angle(facing + math.pi)
                nearer_facing = abs(wrap_angle(facing - xa[THETA])) <= abs(
                    wrap_angle(backing - xa[THETA])
                )
                self.heading_cmd = facing if nearer_facing else backing
            elif at_rest:
                self.phase = "done" if self.heading is None else "rotate"
                if self.heading is not None:
                    self.heading_cmd = self.heading
                events.append((t, f"{self.phase} (rho = {rho:.3g} m)"))
        if self.phase == "rotate":
            err = abs(wrap_angle(xa[THETA] - self.heading))
            if err < g.heading_tolerance and at_rest:
                self.phase = "done"
                events.append((t, f"done (rho = {rho:.3g} m, heading error {err:.2g} rad)"))

    @property
    def mode(self) -> float:
        return APPROACH if self.phase == "approach" else TERMINAL


def k_sigma_certified(
    x0: ArrayLike,
    target: ArrayLike = (0.0, 0.0),
    *,
    alpha_m: float,
    gains: PositionGains = PositionGains(),  # noqa: B008 (frozen, immutable)
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
) -> tuple[float, float, float]:
    """The certified interval of ``kSigma`` at the start of :func:`simulate_position` and the
    gain that run picks in it (design choice 3).

    Parameters
    ----------
    x0, target, alpha_m, gains, parameters
        As for :func:`simulate_position`.

    Returns
    -------
    (k_lo, k_hi, k_chosen) : tuple of float
        ``k_lo <= kSigma <= k_hi`` keeps (4.76) feasible with ``kv = 0`` all along
        (:func:`~switchpot.vehicles.wheeled_pendulum.gains.k_sigma_interval`; ``k_lo = 0``:
        no bubble to stay in); ``k_chosen = min(k_sigma_safety k_hi, k_sigma_max)`` [1/s^2].

    Raises
    ------
    PitchLimitError, PitchIneffectiveError
        As :func:`simulate_position`.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    xa0 = _initial_state(x0, alpha_m)
    gain = _Gain(compiled, alpha_m, gains)
    _, k_lo, k_hi = gain.interval(xa0, np.asarray(target, dtype=float).reshape(2))
    return float(k_lo[0]), float(k_hi[0]), float(gain.choose(k_hi)[0])


def simulate_position(
    x0: ArrayLike,
    target: ArrayLike = (0.0, 0.0),
    heading: float | None = 0.0,
    *,
    alpha_m: float,
    duration: float = 90.0,
    gains: PositionGains = PositionGains(),  # noqa: B008 (frozen, immutable)
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: dict[str, float] | None = None,
    dt: float = DEFAULT_DT,
    decision_period: float = 0.1,
    reschedule: bool = True,
    stop_when_done: bool = True,
    k_sigma: float | None = None,
) -> PendulumRun:
    """Run the position controller of Sec. 4.6 and its terminal manoeuvre to ``heading``.

    Every ``decision_period`` (the higher level's sample time) Python may raise ``kSigma`` to
    what the current state allows (``reschedule``), move to the next terminal phase, or stop;
    between decisions the loop runs compiled.

    Parameters
    ----------
    x0 : array_like, shape (7,)
        Initial state; ``alpha_r(0) = alpha(0)``.
    target : array_like, shape (2,)
        Target position [m].
    heading : float or None, optional
        Final heading [rad]; None skips the final rotation.
    alpha_m : float
        Pitch limit [rad].
    duration : float, optional
        Maximum simulated time [s].
    gains : PositionGains, optional
    parameters : WheeledPendulumParameters, optional
        Controller model.
    plant : dict, optional
        Plant parameter overrides (model mismatch).
    dt : float, optional
        RK4 step [s].
    decision_period : float, optional
        Higher-level sample time [s].
    reschedule : bool, optional
        Allow ``kSigma`` to increase at decisions (design choice 3).
    stop_when_done : bool, optional
        End the run once the terminal manoeuvre is complete.
    k_sigma : float, optional
        A fixed ``kSigma`` [1/s^2], kept for the whole run (no rescheduling), in or out of its
        certified interval (:func:`k_sigma_certified`): to see what a gain does. Default: the
        certified choice of design choice 3, raised at decisions when ``reschedule``.

    Returns
    -------
    PendulumRun
        ``monitor`` has ``rho, V, kv_eff, alpha_star, k_sigma, mode, heading_cmd``.

    Raises
    ------
    PitchLimitError
        ``alpha_m`` outside ``(0, pi/2)`` or ``|alpha(0)| >= alpha_m``.
    PitchIneffectiveError
        ``cz <= 0`` in the controller model.
    PendulumControlError
        ``k_sigma`` not a positive number.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    xa0 = _initial_state(x0, alpha_m)
    target = np.asarray(target, dtype=float).reshape(2)
    steps = max(1, round(decision_period / dt))
    t_build = time.perf_counter()
    loop = _position_loop(compiled, _plant_key(plant), alpha_m, gains, dt, steps)
    build = time.perf_counter() - t_build
    gain = _Gain(compiled, alpha_m, gains)
    fixed = k_sigma is not None
    if fixed:
        k_sigma = float(k_sigma)
        if not (math.isfinite(k_sigma) and k_sigma > 0.0):
            raise PendulumControlError(f"k_sigma = {shown(k_sigma)} must be finite and > 0.")
    else:
        k_sigma = float(gain.choose(gain.interval(xa0, target)[2])[0])
    terminal = _Terminal(target, heading, gains)
    events: list = [(0.0, f"approach, kSigma = {k_sigma:.4g}")]

    def decide(t: float, xa: np.ndarray):
        nonlocal k_sigma
        if t > 0 and terminal.phase == "approach" and reschedule and not fixed:
            k_new = float(gain.choose(gain.interval(xa, target)[2])[0])
            if k_new > 1.1 * k_sigma:
                k_sigma = k_new
                events.append((t, f"kSigma -> {k_sigma:.4g}"))
        terminal.update(xa, t, events)
        if terminal.phase == "done" and stop_when_done:
            return None
        return [target[0], target[1], terminal.heading_cmd, terminal.mode, k_sigma, 0.0]

    X, U, M, T, wall = _drive(loop, xa0, duration, decide)
    monitor = {name: M[:, i] for i, name in enumerate(POSITION_MONITOR)}
    monitor.update(k_sigma=T[:, 4], mode=T[:, 3], heading_cmd=T[:, 2])
    return PendulumRun(
        t=dt * np.arange(X.shape[0]),
        x=X,
        tau=U[:, :2],
        monitor=monitor,
        alpha_m=alpha_m,
        wall_time_s=wall,
        build_time_s=build,
        events=tuple(events),
    )
