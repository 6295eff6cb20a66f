"""The records of one run of the Sec. 3.6 loop, and how they become each robot's result.

:class:`_World` (the true scene, which grows when an obstacle is injected) and :class:`_Robot`
(one robot's mutable state and everything the loop appends to while it runs) are internal to
:class:`~switchpot.vehicles.unicycle.experiment.loop.Experiment`; :func:`_robot_run` turns a
robot's records, once the run is over, into its
:class:`~switchpot.vehicles.unicycle.experiment.results.RobotRun` and measures every bound of
its :class:`~switchpot.vehicles.unicycle.experiment.certificate.RobotCertificate`. Apart from
the loop because this is bookkeeping after the fact: it makes no decision and steps nothing.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from switchpot.geometry import Scene
from switchpot.navigation.results import Segment
from switchpot.planner import BubbleChain
from switchpot.potentials import wrap_angle
from switchpot.vehicles.unicycle.experiment.certificate import RobotCertificate
from switchpot.vehicles.unicycle.experiment.results import RobotRun
from switchpot.vehicles.unicycle.experiment.settings import ExperimentSettings, RobotTask
from switchpot.vehicles.unicycle.gains import UnicycleControlParameters

FloatArray = NDArray[np.float64]


@dataclasses.dataclass
class _World:
    """The true scene of one run (internal); it grows when an obstacle is injected."""

    scene: Scene  # everything physical now (known, unknown, injected)
    base: Scene  # the true scene at the start of the run
    unknown: Scene | None  # what the planner does not know, the injected obstacle included
    injected: tuple[float, FloatArray, float] | None = None
    injected_row: int = 0  # first plant sample (row of every robot's trajectory) it exists at


@dataclasses.dataclass
class _Robot:
    """Mutable per-robot state of a run (internal)."""

    task: RobotTask
    plan: BubbleChain
    goal: FloatArray
    x: FloatArray
    segment: Segment | None = None
    done: bool = False
    finished_at: float = math.nan
    segments: list[Segment] = dataclasses.field(default_factory=list)
    onboard_x: list[FloatArray] = dataclasses.field(default_factory=list)
    tau: list[FloatArray] = dataclasses.field(default_factory=list)
    mon: list[FloatArray] = dataclasses.field(default_factory=list)
    seg_index: list[NDArray[np.intp]] = dataclasses.field(default_factory=list)
    onboard_t: list[FloatArray] = dataclasses.field(default_factory=list)
    plant_x: list[FloatArray] = dataclasses.field(default_factory=list)
    plant_seg: list[int] = dataclasses.field(default_factory=list)
    setpoints: list[FloatArray] = dataclasses.field(default_factory=list)
    sensed: list[tuple[float, FloatArray]] = dataclasses.field(default_factory=list)
    recent: collections.deque[tuple[float, FloatArray]] = dataclasses.field(
        default_factory=collections.deque
    )
    end_level: float = math.nan
    end_key: tuple[str, float, float, float, float] | None = None
    reset_rises: list[float] = dataclasses.field(default_factory=list)
    unsafe: int = 0
    # faults
    measured: list[FloatArray] = dataclasses.field(default_factory=list)
    applied: list[FloatArray] = dataclasses.field(default_factory=list)
    pending: collections.deque[FloatArray] = dataclasses.field(default_factory=collections.deque)
    setpoint_ratios: list[float] = dataclasses.field(default_factory=list)
    clipped: int = 0
    plant_torque: list[FloatArray] = dataclasses.field(default_factory=list)
    plant_command: list[FloatArray] = dataclasses.field(default_factory=list)
    localisation_error: float = 0.0
    heading_error: float = 0.0
    stop_levels: list[float] = dataclasses.field(default_factory=list)
    rejected: int = 0
    # per onboard integration (one per entry of ``mon``): were its set-points sent?
    sent: list[bool] = dataclasses.field(default_factory=list)
    # stall detection: (time, measured centre) at every decision, the next check, the verdict
    track: collections.deque[tuple[float, FloatArray]] = dataclasses.field(
        default_factory=collections.deque
    )
    next_stall_check: float = 0.0
    stalled: bool = False


def _final_distances(robots: list[_Robot]) -> FloatArray:
    """Centre-to-centre distances between the robots where they ended, shape ``(1, R, R)`` [m]."""
    c = np.stack([r.x[:2] for r in robots])
    return np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)[None]


def _kinetic_energy(nu: FloatArray, stms: FloatArray) -> FloatArray:
    """``U_KE`` [J] of the speeds ``nu``, shape ``(n, 2)``, with ``S^T M S = stms``."""
    return 0.5 * np.einsum("ni,ij,nj->n", nu, stms, nu)


def _robot_run(
    i: int,
    r: _Robot,
    robots: list[_Robot],
    D: FloatArray,
    t_end: float,
    world: _World,
    *,
    settings: ExperimentSettings,
    parameters: UnicycleControlParameters,
    unknown: Scene | None,
    stms: FloatArray,
) -> RobotRun:
    """Robot ``i``'s records of a finished run as its :class:`RobotRun` and certificate.

    Parameters
    ----------
    i : int
        The robot's index in ``robots``.
    r : _Robot
    robots : list of _Robot
    D : numpy.ndarray, shape (N, R, R)
        Centre-to-centre distances between robots at every plant sample [m].
    t_end : float
        When the run ended [s].
    world : _World
    settings : ExperimentSettings
    parameters : UnicycleControlParameters
    unknown : Scene or None
        The static obstacles the planners did not know, as given (without the injected one).
    stms : numpy.ndarray, shape (2, 2)
        ``S^T M S`` of the unicycle (configuration-independent).

    Returns
    -------
    RobotRun
    """
    s, p, f = settings, parameters, settings.faults
    steps = s.plant_steps
    X = np.vstack(r.plant_x + [r.x[None, :]])
    t = np.arange(len(X)) * (s.sample_period / steps)
    # the bubble of each plant sample: the one the onboard model used for that sample
    seg_of_sample = np.repeat(np.array(r.plant_seg), steps)
    seg_of_sample = np.append(seg_of_sample, seg_of_sample[-1])
    moving = seg_of_sample >= 0
    centres = np.array(
        [[r.segments[j].bubble.x, r.segments[j].bubble.y] for j in seg_of_sample[moving]]
    )
    radii = np.array([r.segments[j].bubble.R for j in seg_of_sample[moving]])
    rho_ratio = np.linalg.norm(X[moving, :2] - centres, axis=1) / radii
    OX = np.vstack(r.onboard_x)
    TAU = np.vstack(r.tau)
    MON = np.vstack(r.mon)
    seg = np.concatenate(r.seg_index)
    Kp = np.array([r.segments[j].Kp for j in seg])
    V = MON[:, 2]
    # the integrations whose set-points were sent (the guard rejected the others)
    sent = np.repeat(np.array(r.sent, dtype=bool), [len(m) for m in r.mon])
    MON_sent = MON[sent] if sent.any() else np.zeros((1, MON.shape[1]))
    # V must not increase between RK4 steps of one onboard integration (one sample)
    chunk = np.repeat(np.arange(len(r.mon)), [len(m) for m in r.mon])
    same = chunk[1:] == chunk[:-1]
    rise = (V[1:] - V[:-1]) / np.maximum(np.abs(V[:-1]), 1e-300)
    max_rise = float(rise[same].max()) if same.any() else 0.0
    clearance = float((world.base.clearance(X[:, :2]) - p.Ri).min())
    if unknown is not None and unknown.n_obstacles:
        unknown_clearance = float((unknown.clearance(X[:, :2]) - p.Ri).min())
    else:
        unknown_clearance = math.inf
    if world.injected is not None:
        # the injected obstacle exists only from the sample it appeared at
        _, c_inj, r_inj = world.injected
        after = X[world.injected_row :, :2]
        if len(after):
            gap = float((np.linalg.norm(after - c_inj, axis=1) - r_inj - p.Ri).min())
            clearance = min(clearance, gap)
            unknown_clearance = min(unknown_clearance, gap)
    others = [j for j in range(len(robots)) if j != i]
    robot_distance = float(D[:, i, others].min()) if others else math.inf
    position_error = float(np.hypot(*(X[-1, :2] - r.goal[:2])))
    heading_error = abs(float(wrap_angle(X[-1, 2] - r.goal[2])))
    torque_stats: dict[str, Any] = {}
    if r.plant_torque:
        applied = np.concatenate(r.plant_torque)
        command = np.concatenate(r.plant_command)
        limit = f.torque_limit
        torque_stats = dict(
            max_plant_torque_ratio=float(applied.max() / p.tau_max),
            max_plant_command_ratio=float(command.max() / p.tau_max),
            torque_saturated_fraction=float((command > limit).mean()) if limit else 0.0,
        )
    certificate = RobotCertificate(
        max_torque_ratio=float(MON[:, 0].max() / p.tau_max),
        max_kinetic_ratio=float(MON[:, 1].max() / p.U_KE_max),
        max_plant_kinetic_ratio=float(_kinetic_energy(X[:, 3:5], stms).max() / p.U_KE_max),
        max_lyapunov_level=float(np.concatenate([V / Kp, r.stop_levels]).max()),
        max_lyapunov_increase=max(max_rise, 0.0),
        max_reset_increase=max([0.0, *r.reset_rises]),
        max_rho_ratio=float(rho_ratio.max()),
        left_bubble=bool((rho_ratio >= 1.0).any()),
        min_clearance=clearance,
        min_unknown_clearance=unknown_clearance,
        min_robot_distance=robot_distance,
        unsafe_bubbles=r.unsafe,
        goal_reached=bool(
            r.done
            and not r.stalled
            and position_error <= p.delta * p.Ri
            and heading_error <= s.settle_heading
        ),
        final_position_error=position_error,
        final_heading_error=heading_error,
        switches=int(sum(sg.switched for sg in r.segments)) - 1,
        time=float(r.finished_at if r.done else t_end),
        robot_radius=p.Ri,
        max_setpoint_ratio=max(r.setpoint_ratios) if r.setpoint_ratios else math.nan,
        clipped_setpoints=r.clipped,
        max_localisation_error=r.localisation_error,
        max_heading_measurement_error=r.heading_error,
        faults=f.describe(),
        guard_stops=len(r.stop_levels) + r.rejected,
        stalled=r.stalled,
        max_sent_torque_ratio=float(MON_sent[:, 0].max() / p.tau_max),
        max_sent_kinetic_ratio=float(MON_sent[:, 1].max() / p.U_KE_max),
        **torque_stats,
    )
    late_or_clipped = f.setpoint_limits is not None or f.setpoint_delay > 0
    return RobotRun(
        task=r.task,
        plan=r.plan,
        t=t,
        x=X,
        plant_segment_index=seg_of_sample,
        onboard_t=np.concatenate(r.onboard_t),
        onboard_x=OX,
        tau=TAU,
        kinetic_energy=MON[:, 1],
        lyapunov=V,
        setpoint_t=np.arange(len(r.setpoints)) * s.sample_period,
        setpoints=np.array(r.setpoints),
        segment_index=seg,
        segments=r.segments,
        sensed=r.sensed,
        certificate=certificate,
        applied_setpoints=np.array(r.applied) if late_or_clipped else None,
        measured=np.array(r.measured) if r.measured else None,
        onboard_sent=sent,
    )
