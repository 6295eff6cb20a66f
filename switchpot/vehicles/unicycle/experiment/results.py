"""What one run of the Sec. 3.6 loop returns: each robot's :class:`RobotRun` (plant and onboard
trajectories, set-points, segments, sensed hits, certificate) and the :class:`ExperimentResult`
of all robots together.

Apart from the loop because plots, jobs and tests read these and never the loop itself; frozen
containers of arrays, with the few derived quantities they are asked for.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from switchpot.geometry import Scene
from switchpot.navigation.results import Segment
from switchpot.planner import BubbleChain
from switchpot.vehicles.unicycle.experiment.certificate import RobotCertificate
from switchpot.vehicles.unicycle.experiment.settings import ExperimentSettings, RobotTask
from switchpot.vehicles.unicycle.gains import UnicycleControlParameters

__all__ = ["ExperimentResult", "RobotRun"]

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True, eq=False)
class RobotRun:
    """One robot's run.

    Attributes
    ----------
    task : RobotTask
    plan : BubbleChain
        Made on the known map only.
    t : numpy.ndarray, shape (N,)
        Plant sample times [s] (``plant_steps`` per sample period).
    x : numpy.ndarray, shape (N, 5)
        Physical robot ``[xc, yc, theta, v, thetadot]``.
    plant_segment_index : numpy.ndarray, shape (N,)
        Segment whose bubble the robot was in at each plant sample (-1 once parked at the
        goal).
    onboard_t : numpy.ndarray, shape (M,)
        Onboard RK4 sample times [s].
    onboard_x : numpy.ndarray, shape (M, 5)
        Onboard model states (restarted from the measurement at every sample period).
    tau : numpy.ndarray, shape (M, 2)
        Onboard wheel torques [N m].
    kinetic_energy, lyapunov : numpy.ndarray, shape (M,)
        Onboard ``U_KE`` [J] and ``V`` [J].
    setpoint_t : numpy.ndarray, shape (K,)
        Start of each sample period [s].
    setpoints : numpy.ndarray, shape (K, 2)
        ``(v, thetadot)`` sent for it [m/s, rad/s].
    segment_index : numpy.ndarray, shape (M,)
        Segment of each onboard sample.
    segments : list of Segment
    sensed : list of (float, numpy.ndarray)
        Decision time [s] and the unexplained hits seen then, shape ``(k, 2)`` [m].
    certificate : RobotCertificate
    applied_setpoints : numpy.ndarray or None, shape (K, 2)
        What the plant actually received for each period (after delay and clipping); ``None``
        when it is ``setpoints`` itself (no set-point fault).
    measured : numpy.ndarray or None, shape (K, 3)
        The measured pose at the start of each period [m, m, rad]; ``None`` without noise (it is
        then the true pose, ``x[::plant_steps, :3]``).
    onboard_sent : numpy.ndarray of bool, shape (M,), or None
        Whether the onboard integration of each sample was sent as set-points (the guard
        rejects integrations that broke their own bounds; ``None`` for results built without).
    """

    task: RobotTask
    plan: BubbleChain
    t: FloatArray
    x: FloatArray
    plant_segment_index: NDArray[np.intp]
    onboard_t: FloatArray
    onboard_x: FloatArray
    tau: FloatArray
    kinetic_energy: FloatArray
    lyapunov: FloatArray
    setpoint_t: FloatArray
    setpoints: FloatArray
    segment_index: NDArray[np.intp]
    segments: list[Segment]
    sensed: list[tuple[float, FloatArray]]
    certificate: RobotCertificate
    applied_setpoints: FloatArray | None = None
    measured: FloatArray | None = None
    onboard_sent: NDArray[np.bool_] | None = None

    @property
    def name(self) -> str:
        return self.task.name

    def sensed_points(self) -> FloatArray:
        """Every unexplained hit of the run, shape ``(k, 2)`` [m]."""
        pts = [p for _, p in self.sensed if len(p)]
        return np.vstack(pts) if pts else np.empty((0, 2))


@dataclasses.dataclass(frozen=True, eq=False)
class ExperimentResult:
    """A run of one or several robots.

    Attributes
    ----------
    robots : list of RobotRun
    known : Scene
        The map the planners knew.
    unknown : Scene or None
        Static obstacles only the sensors could see.
    parameters : UnicycleControlParameters
    settings : ExperimentSettings
    distances : numpy.ndarray, shape (N, R, R)
        Centre-to-centre distances between robots at every plant sample [m].
    wall_time : float
        Wall-clock time of the loop (planning and compilation excluded) [s].
    speed_limits : tuple of float
        Largest ``|v|`` [m/s] and ``|thetadot|`` [rad/s] that ``U_KE <= U_KE_max`` allows
        (not both at once).
    injected_obstacle : tuple or None
        ``(time [s], centre [m] shape (2,), radius [m])`` of the :class:`InjectedObstacle` once
        it appeared (it is then part of ``unknown``), ``None`` otherwise.
    """

    robots: list[RobotRun]
    known: Scene
    unknown: Scene | None
    parameters: UnicycleControlParameters
    settings: ExperimentSettings
    distances: FloatArray
    wall_time: float
    speed_limits: tuple[float, float]
    injected_obstacle: tuple[float, FloatArray, float] | None = None

    @property
    def t(self) -> FloatArray:
        """Plant sample times [s], shape ``(N,)`` (shared by every robot)."""
        return self.robots[0].t

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds (of all robots together, stepped in lock-step) per wall second."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    def min_robot_distance(self) -> float:
        """Smallest centre-to-centre distance between any two robots over the run.

        Returns
        -------
        float
            [m]; ``inf`` for a single robot.
        """
        n = len(self.robots)
        if n < 2:
            return math.inf
        iu = np.triu_indices(n, 1)
        return float(self.distances[:, iu[0], iu[1]].min())
