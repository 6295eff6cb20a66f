"""Crossing a bubble chain with the wheeled pendulum (*Beyond the text: bubbles* in the package
docstring, :mod:`switchpot.vehicles.wheeled_pendulum`).

:func:`centred_path` (the plan pulled to the middle of the free space),
:func:`simulate_bubble_chain` (Alg. 3.5.1's moving bubble, the position controller as its potential)
and :class:`CrossingSettings`, how a map is planned and crossed (the ``[pendulum]`` table of a
``kind = "wheeled_pendulum"`` scenario file, the defaults those of ``iwp-maze``). Apart from
:mod:`~switchpot.vehicles.wheeled_pendulum.simulation` because this works on a plan and a map, which
the single-target runs there know nothing of.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from switchpot.errors import InfeasibleGainError, InvalidParameterError, PitchLimitError, shown
from switchpot.fields import check_fields, field
from switchpot.geometry import Scene
from switchpot.models.wheeled_pendulum import WHEELED_PENDULUM_TABLE_4_1, WheeledPendulumParameters
from switchpot.planner import BubbleChain
from switchpot.vehicles.wheeled_pendulum.control import APPROACH, POSITION_MONITOR, THETA
from switchpot.vehicles.wheeled_pendulum.gains import (
    BUBBLE_GAINS,
    PositionGains,
)
from switchpot.vehicles.wheeled_pendulum.simulation import (
    DEFAULT_DT,
    PendulumRun,
    _checked_setup,
    _drive,
    _Gain,
    _plant_key,
    _position_loop,
    _Terminal,
)

__all__ = [
    "MAZE_ROBOT_RADIUS",
    "CrossingSettings",
    "centred_path",
    "simulate_bubble_chain",
]

#: Robot radius used to plan the maze for the pendulum [m] (see ``iwp-maze`` in
#: :mod:`switchpot.vehicles.wheeled_pendulum.jobs`).
MAZE_ROBOT_RADIUS = 0.3


def _resample(points: np.ndarray, spacing: float) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    grid = np.linspace(0.0, s[-1], max(2, math.ceil(s[-1] / spacing) + 1))
    return np.column_stack([np.interp(grid, s, points[:, k]) for k in range(points.shape[1])])


def centred_path(
    chain: BubbleChain,
    scene: Scene,
    *,
    spacing: float = 0.02,
    iterations: int = 200,
    step: float = 0.01,
) -> np.ndarray:
    """The plan's polyline pulled towards the middle of the free space, shape ``(N, 2)`` [m].

    The polyline through the chain's centres lies in the union of its bubbles but can pass close
    to obstacles between two centres (a centre is sampled on its parent's boundary). Each
    iteration moves the interior points up the clearance gradient, across the path only, by
    ``step`` times the gradient, and smooths them (a quarter of the discrete Laplacian); the end
    points stay. This only proposes bubble centres: every bubble is still checked with the
    clearance at its centre.

    Parameters
    ----------
    chain : BubbleChain
        Plan, start first.
    scene : Scene
        Its obstacles (2-D).
    spacing : float, optional
        Spacing of the returned points [m].
    iterations : int, optional
        Gradient/smoothing iterations (on a 5 cm grid).
    step : float, optional
        Gradient step [m per unit clearance slope].

    Returns
    -------
    numpy.ndarray
        Points from the start to the goal.
    """
    P = _resample(chain.centres(), 0.05)
    h = 1e-3
    for it in range(iterations):
        inner = P[1:-1]
        grad = np.column_stack(
            [
                scene.clearance(inner + [h, 0.0]) - scene.clearance(inner - [h, 0.0]),
                scene.clearance(inner + [0.0, h]) - scene.clearance(inner - [0.0, h]),
            ]
        ) / (2.0 * h)
        tangent = P[2:] - P[:-2]
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-12)[:, None]
        across = grad - (grad * tangent).sum(axis=1)[:, None] * tangent
        P[1:-1] = inner + step * across + 0.25 * (P[:-2] - 2.0 * inner + P[2:])
        if it % 20 == 19:  # keep the points evenly spread as the path moves
            P = _resample(P, 0.05)
    return _resample(P, spacing)


def simulate_bubble_chain(
    chain: BubbleChain,
    scene: Scene,
    *,
    alpha_m: float,
    robot_radius: float,
    heading0: float | None = None,
    duration: float = 200.0,
    gains: PositionGains = BUBBLE_GAINS,
    parameters: WheeledPendulumParameters = WHEELED_PENDULUM_TABLE_4_1,
    plant: dict[str, float] | None = None,
    dt: float = DEFAULT_DT,
    decision_period: float = 0.1,
    containment: float = 0.9,
    lookahead: float = 1.0,
    radius_cap: float | None = 1.0,
    spacing: float = 0.02,
    tangent_window: float = 0.3,
    goal_tolerance: float = 0.01,
    centre_path: bool = True,
) -> PendulumRun:
    """Cross a bubble chain with the position controller as the potential of a moving bubble.

    As in Alg. 3.5.1 (``FindFreeBubble``, ``CheckDynamicFeasibility``, ``SwitchTo``), the robot
    always runs the potential of one obstacle-free bubble: (4.73) centred at ``c`` plus the
    heading term along the plan's local direction ``theta_b`` (see the package docstring). Its
    centre lies on the plan (the polyline through the chain's centres, which lies in the union
    of the chain's bubbles), its radius is ``min(clearance(c), radius_cap)`` and the
    containment radius for the robot's centre is ``R = containment * (radius - robot_radius)``.
    Every decision period the robot switches to the candidate centre farthest along the plan
    (at most ``lookahead`` ahead of the current one, candidates every ``spacing``) in which its
    state is certified: ``rho0 < R`` and the interval of :func:`k_sigma_interval` with
    ``rho_limit = R`` holds ``kSigma = min(safety * k_hi, k_sigma_max)``. So, in the higher
    level's time scale, the robot's centre never leaves its bubble (so the robot never touches
    an obstacle) and (4.76) is always solvable with ``|alpha_r| <= alpha_max``. When no
    candidate is certified the robot keeps its bubble, whose potential slows it until one is.
    The last candidate is the goal: there the heading term is dropped and the terminal
    manoeuvre of :func:`simulate_position` stops the robot within ``goal_tolerance``.

    Parameters
    ----------
    chain : BubbleChain
        Plan from the start (index 0) to the goal (:func:`switchpot.planner.plan_bubbles`).
    scene : Scene
        The obstacles the plan was made in.
    alpha_m : float
        Pitch limit [rad].
    robot_radius : float
        Radius of the disc bounding the robot [m].
    heading0 : float or None, optional
        Initial heading [rad]; default the plan's initial direction. The robot starts at rest
        at the chain's start.
    duration : float, optional
        Maximum simulated time [s].
    gains : PositionGains, optional
        Default :data:`BUBBLE_GAINS`.
    parameters, plant, dt, decision_period
        As :func:`simulate_position`.
    containment : float, optional
        Fraction of the free radius used, in ``(0, 1]`` (a margin for the lower level's lag).
    lookahead : float, optional
        How far ahead along the plan a switch may move the bubble [m].
    radius_cap : float or None, optional
        Upper bound on bubble radii [m].
    spacing : float, optional
        Spacing of the candidate centres along the plan [m].
    tangent_window : float, optional
        The plan's direction at a candidate: towards the plan point this far ahead [m].
    goal_tolerance : float, optional
        Distance to the goal at which the run ends (at rest) [m].
    centre_path : bool, optional
        Propose centres along :func:`centred_path` (default) instead of the raw polyline.

    Returns
    -------
    PendulumRun
        ``monitor`` has ``rho, V, kv_eff, alpha_star, k_sigma, mode, bubble_x, bubble_y,
        bubble_R`` (active centre and containment radius), ``containment`` (``bubble_R`` minus
        the robot centre's distance from the centre: >= 0 while contained) and ``clearance``
        (of the robot's centre: > ``robot_radius`` means no contact).

    Raises
    ------
    InfeasibleGainError
        The start is not certified in any candidate bubble.
    PitchLimitError, PitchIneffectiveError
        As :func:`simulate_position`.
    """
    alpha_m, compiled = _checked_setup(alpha_m, parameters)
    steps = max(1, round(decision_period / dt))
    t_build = time.perf_counter()
    loop = _position_loop(compiled, _plant_key(plant), alpha_m, gains, dt, steps)
    build = time.perf_counter() - t_build
    gain = _Gain(compiled, alpha_m, gains)
    # candidate centres along the (centred) plan, their containment radii and directions
    path = centred_path(chain, scene, spacing=spacing) if centre_path else _resample(
        chain.centres(), spacing
    )
    s_grid = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    cap = math.inf if radius_cap is None else float(radius_cap)
    free = containment * (np.minimum(scene.clearance(path), cap) - robot_radius)
    last = len(s_grid) - 1
    ahead_pts = path[np.minimum(np.arange(len(path)) + max(1, round(tangent_window / spacing)),
                                last)]
    direction = np.arctan2(ahead_pts[:, 1] - path[:, 1], ahead_pts[:, 0] - path[:, 0])
    direction[last] = direction[last - 1]
    ahead = max(1, round(lookahead / spacing))
    heading0 = float(direction[0]) if heading0 is None else float(heading0)
    xa0 = np.array([path[0][0], path[0][1], heading0, 0, 0, 0, 0, 0], dtype=float)
    terminal = _Terminal(path[last], None, dataclasses.replace(gains, rotate_radius=goal_tolerance))
    gamma = gains.gamma

    def best_switch(i: int, xa: np.ndarray) -> tuple[int, float, float] | None:
        idx = np.arange(i + 1, min(last, i + ahead) + 1)
        if idx.size == 0:
            return None
        e = path[idx] - xa[None, :2]
        rho = np.linalg.norm(e, axis=1)
        # theta_b: from the robot towards the candidate (the plan's direction when on it); a
        # constant of the bubble once chosen, so the potential does not depend on it
        theta_b = np.where(rho > 0.01, np.arctan2(e[:, 1], e[:, 0]), direction[idx])
        g_i = np.where(idx == last, 0.0, gamma)
        energy = g_i * (1.0 - np.cos(xa[THETA] - theta_b))
        _, k_lo, k_hi = gain.interval(xa, path[idx], free[idx], energy)
        k = gain.choose(k_hi)
        ok = (free[idx] > 0.0) & (rho < free[idx]) & (k >= k_lo) & (k > 0.0)
        if not ok.any():
            return None
        m = int(np.flatnonzero(ok)[-1])
        return int(idx[m]), float(k[m]), float(theta_b[m])

    first = best_switch(0, xa0)
    if first is None:
        raise InfeasibleGainError(
            f"the start {path[0]} is not certified in any bubble within {lookahead} m along the "
            f"plan (containment radii {free[: ahead + 1].min():.3g} to "
            f"{free[: ahead + 1].max():.3g} m); plan with a smaller robot radius or start at rest."
        )
    i_target, k_sigma, theta_b = first
    events: list = [(0.0, f"bubble at s = {s_grid[i_target]:.2f} m, kSigma = {k_sigma:.3g}")]
    switches = 0
    radii: list = []

    def decide(t: float, xa: np.ndarray):
        nonlocal i_target, k_sigma, theta_b, switches
        if t > 0 and i_target < last:
            switch = best_switch(i_target - 1, xa)  # the current centre is a candidate too
            if switch is not None:
                if switch[0] != i_target:
                    switches += 1
                i_target, k_sigma, theta_b = switch
                if i_target == last:
                    events.append((t, f"goal bubble, kSigma = {k_sigma:.3g}"))
        if i_target == last:
            terminal.update(xa, t, events)
            if terminal.phase == "done":
                return None
        final = i_target == last
        radii.append(free[i_target])
        return [
            path[i_target][0],
            path[i_target][1],
            terminal.heading_cmd if final else theta_b,
            terminal.mode if final else APPROACH,
            k_sigma,
            0.0 if final else gamma,
        ]

    X, U, M, T, wall = _drive(loop, xa0, duration, decide)
    events.append((float(X.shape[0] - 1) * dt, f"{switches} bubble switches"))
    R_active = np.append(np.repeat(np.asarray(radii[: (X.shape[0] - 1) // steps]), steps),
                         radii[-1])
    monitor = {name: M[:, i] for i, name in enumerate(POSITION_MONITOR)}
    monitor.update(
        k_sigma=T[:, 4], mode=T[:, 3], bubble_x=T[:, 0], bubble_y=T[:, 1], bubble_R=R_active
    )
    monitor["containment"] = R_active - np.linalg.norm(X[:, :2] - T[:, :2], axis=1)
    monitor["clearance"] = scene.clearance(X[:, :2])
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


@dataclasses.dataclass(frozen=True)
class CrossingSettings:
    """How :func:`~switchpot.vehicles.wheeled_pendulum.jobs.run_crossing` plans a map and
    crosses it; the defaults are ``iwp-maze``'s.

    Every field but the ``plan_*`` ones is the keyword argument of the same name of
    :func:`~switchpot.vehicles.wheeled_pendulum.simulate_bubble_chain` (see there). Each field's
    unit, bound and meaning are declared with it.
    """

    alpha_m: float = field(
        math.radians(20.0),
        gt=0,
        lt=math.pi / 2,
        unit="rad",
        error=PitchLimitError,
        doc="Pitch limit (20 deg).",
        why="at |alpha| = pi/2 the body is horizontal and the pitch no longer controls the "
        "acceleration",
    )
    robot_radius: float = field(
        MAZE_ROBOT_RADIUS,
        gt=0,
        unit="m",
        doc="Radius of the disc bounding the robot: the plan is made for it and the clearance of "
        "the robot's centre must stay above it (:data:`MAZE_ROBOT_RADIUS`).",
    )
    heading0: float | None = field(
        None, unit="rad", doc="Initial heading; ``None``: the plan's initial direction."
    )
    duration: float = field(300.0, gt=0, unit="s", doc="Maximum simulated time.")
    dt: float = field(DEFAULT_DT, gt=0, unit="s", doc="RK4 step.")
    decision_period: float = field(
        0.1, gt=0, unit="s", doc="Higher-level sample time, ``>= dt``."
    )
    containment: float = field(
        0.9, gt=0, le=1, doc="Fraction of each bubble's free radius used."
    )
    lookahead: float = field(
        1.0, gt=0, unit="m", doc="How far ahead along the plan a switch may go."
    )
    radius_cap: float | None = field(
        1.0, optional=True, unit="m", doc="Upper bound on bubble radii, above ``robot_radius``."
    )
    spacing: float = field(0.02, gt=0, unit="m", doc="Spacing of the candidate centres.")
    tangent_window: float = field(
        0.3, gt=0, unit="m", doc="Window of the plan's direction."
    )
    goal_tolerance: float = field(
        0.01, gt=0, unit="m", doc="Distance to the goal at which the run ends, at rest."
    )
    centre_path: bool = field(
        True,
        flag=True,
        doc="Propose bubble centres along the plan pulled to the middle of the free space.",
    )
    plan_samples: int | None = field(
        None,
        integer=True,
        ge=3,
        doc="Boundary samples per bubble of the planner (Alg. 1.2.1); ``None``: its default.",
    )
    plan_seed: int = field(0, integer=True, ge=0, doc="Seed of the planner's sampling.")

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)
        # across fields
        if self.radius_cap is not None and not self.radius_cap > self.robot_radius:
            raise InvalidParameterError(
                f"CrossingSettings.radius_cap = {shown(self.radius_cap)} must be > robot_radius "
                "[m]."
            )
        if self.decision_period < self.dt:
            raise InvalidParameterError(
                f"CrossingSettings.decision_period = {shown(self.decision_period)} s is shorter "
                f"than the RK4 step dt = {shown(self.dt)} s."
            )

    def simulation(self) -> dict[str, Any]:
        """Keyword arguments of :func:`~switchpot.vehicles.wheeled_pendulum.simulate_bubble_chain`.

        Returns
        -------
        dict
        """
        out = dataclasses.asdict(self)
        del out["plan_samples"], out["plan_seed"]
        return out

