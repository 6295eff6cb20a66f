"""The Sec. 3.6 loop itself: speed set-points, range sensors, reactive multi-robot avoidance
(:class:`Experiment`).

Every sample period each robot measures its state, and every decision period it senses, runs one
decision of Alg. 3.5.1 and checks its new bubble; it then integrates the onboard model over one
sample and sends the set-points to its plant (see :mod:`switchpot.vehicles.unicycle.experiment`
for the whole loop, the faults and the safeguard). What the robots record while they run, and
how that becomes each robot's result and certificate, is in
:mod:`~switchpot.vehicles.unicycle.experiment.records`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from switchpot.bounds import kinetic_energy_speed_limits
from switchpot.codegen.compiled import CompiledModel
from switchpot.control import BubbleFrame
from switchpot.errors import InvalidParameterError, shown
from switchpot.geometry import Scene
from switchpot.navigation.planning import NavigationError
from switchpot.navigation.results import Segment
from switchpot.planner import BubbleChain
from switchpot.vehicles.unicycle.experiment.certificate import _LYAPUNOV_TOLERANCE
from switchpot.vehicles.unicycle.experiment.plant import (
    dynamic_speed_loop_plant,
    speed_loop_plant,
)
from switchpot.vehicles.unicycle.experiment.records import (
    _final_distances,
    _Robot,
    _robot_run,
    _World,
)
from switchpot.vehicles.unicycle.experiment.results import ExperimentResult
from switchpot.vehicles.unicycle.experiment.sensing import sensed_obstacles
from switchpot.vehicles.unicycle.experiment.settings import ExperimentSettings, RobotTask
from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1, UnicycleControlParameters
from switchpot.vehicles.unicycle.navigation import UnicycleNavigator

__all__ = ["Experiment"]

FloatArray = NDArray[np.float64]


def _true_scene(known: Scene, unknown: Scene | None) -> Scene:
    if unknown is None or unknown.n_obstacles == 0:
        return known
    return known.extended(
        ball_centres=unknown.ball_centres, ball_radii=unknown.ball_radii, segments=unknown.segments
    )


class Experiment:
    """The Sec. 3.6 loop for one or several robots among known and unknown obstacles.

    Parameters
    ----------
    model : CompiledModel
        The compiled unicycle (``switchpot.codegen.compile(models.get("unicycle"))``).
    known : Scene
        The map the planners know (2-D).
    unknown : Scene, optional
        Static obstacles the planners do not know; only the sensors see them.
    parameters : UnicycleControlParameters, optional
        Table 3.1 by default; the same for every robot.
    settings : ExperimentSettings, optional
        Its ``faults`` choose the plant (:func:`speed_loop_plant`, or
        :func:`dynamic_speed_loop_plant` for other plant parameters or a torque limit), the
        measurement noise, the actuator limits, the delay and an injected obstacle.

    Notes
    -----
    The :class:`~switchpot.navigation.navigator.UnicycleNavigator` holds no per-run
    state (each robot's active bubble, gain and mode live in its own
    :class:`~switchpot.navigation.results.Segment`), so one instance, and its compiled
    loops, serves every robot; each robot has its own plan, bubble and scan.
    """

    def __init__(
        self,
        model: CompiledModel,
        known: Scene,
        unknown: Scene | None = None,
        parameters: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
        settings: ExperimentSettings | None = None,
    ) -> None:
        self.settings = settings or ExperimentSettings()
        self.parameters = parameters
        self.known = known
        self.unknown = unknown
        self.scene = _true_scene(known, unknown)
        self.navigator = UnicycleNavigator(model, known, parameters, self.settings.navigation())
        s, f = self.settings, self.settings.faults
        if f.dynamic_plant:
            self.plant = dynamic_speed_loop_plant(
                model,
                s.sample_period,
                s.plant_steps,
                s.speed_time_constant,
                parameters=dict(f.plant_parameters),
                torque_limit=f.torque_limit,
            )
        else:
            self.plant = speed_loop_plant(s.sample_period, s.plant_steps, s.speed_time_constant)
        # S^T M S = diag(m, Iz) is configuration-independent for the unicycle
        self._STMS = np.asarray(model.STMS(np.zeros(3)), dtype=float)

    def prepare(self) -> None:
        """Compile the onboard loops and compute ``chi_m`` (done before a run is timed)."""
        self.navigator.prepare()

    def check_feasibility(self, x: np.ndarray, bubble: BubbleFrame, kind: str) -> float | None:
        """``CheckDynamicFeasibility`` with a containment margin for the plant's lag.

        The state is tested as if its ``U_Sigma(q0)`` were ``margin`` higher: (2.24) then
        gives ``V0 <= (1 - margin) Kp`` and (2.33) ``V0 <= U_KE_max - margin Kp``, so the
        jumps of ``V`` at the samples (the onboard model restarts from the measured state) have
        ``margin Kp`` of room before containment or the energy bound could be lost. ``margin =
        0`` is exactly (2.24), (2.34), (2.46).

        Parameters
        ----------
        x : numpy.ndarray, shape (5,)
            Measured state.
        bubble : BubbleFrame
        kind : {"A", "B"}

        Returns
        -------
        float or None
            ``Kp`` [J] at ``kp_fraction`` of the (narrowed) interval, ``None`` if empty.
        """
        # the navigator's chi_m cache: prepare() already filled it, so the run computes none
        return self.navigator.check_dynamic_feasibility(
            x, bubble, kind, margin=self.settings.containment_margin
        )

    def plan(self, task: RobotTask) -> BubbleChain:
        """Alg. 1.2.1 on the known map for ``task`` (robot radius ``Ri``).

        Parameters
        ----------
        task : RobotTask

        Returns
        -------
        BubbleChain

        Raises
        ------
        NavigationError
            Start or goal closer than ``Ro`` to a known obstacle.
        """
        return self.navigator.plan(task.start[:2], task.goal[:2])

    # -- one robot, one sample -------------------------------------------------------------------
    def _level(self, kind: str, x: FloatArray, seg: Segment) -> float:
        nav = self.navigator
        V, _, _ = nav.energies(kind, x, nav.controllers[kind].params(seg.Kp, seg.bubble))
        return float(V[0, 0]) / seg.Kp

    def _measure(self, robot: _Robot, rng: np.random.Generator | None) -> FloatArray:
        """The state the robot measures: the plant's, with noise on the pose if any."""
        measured = robot.x.copy()
        if rng is not None:
            f = self.settings.faults
            noise = rng.normal(0.0, [f.position_noise, f.position_noise, f.heading_noise])
            measured[:3] += noise
            robot.localisation_error = max(robot.localisation_error, float(np.hypot(*noise[:2])))
            robot.heading_error = max(robot.heading_error, abs(float(noise[2])))
            robot.measured.append(measured[:3].copy())
        return measured

    def _memory_scene(self, robot: _Robot, segments: FloatArray | None = None) -> Scene:
        """The known map plus the hits of the last ``memory`` seconds (and ``segments``)."""
        recent = [c for _, c in robot.recent if len(c)]
        if not recent:
            return self.known
        remembered = np.vstack(recent)
        return self.known.extended(
            ball_centres=remembered,
            ball_radii=np.full(len(remembered), self.settings.hit_radius),
            segments=segments,
        )

    def _sense(
        self, robot: _Robot, measured: FloatArray, others: list[_Robot], t: float, world: _World
    ) -> Scene:
        """Scan against the true scene and the other robots; the scene ``FindFreeBubble`` uses.

        The rays are cast from the true pose (the ring is on the physical robot); the hits are
        placed on the map from the measured pose, as the robot would place them."""
        s, Ri = self.settings, self.parameters.Ri
        visible = world.scene
        if others:
            visible = world.scene.extended(
                ball_centres=np.array([o.x[:2] for o in others]),
                ball_radii=np.full(len(others), Ri),
            )
        scan = s.sensor.reading(measured, Ri, s.sensor.scan(robot.x, Ri, visible).distances)
        centres, _, segments = sensed_obstacles(
            scan,
            self.known,
            hit_radius=s.hit_radius,
            explained_tolerance=s.explained_tolerance,
            join_distance=s.join_distance,
        )
        robot.sensed.append((t, centres))
        # hits of the last `memory` seconds: the sparse ring sweeps over an object as the robot
        # moves and turns, so a short memory fills in its outline (and lets moving robots go)
        robot.recent.append((t, centres))
        while t - robot.recent[0][0] > s.memory + 1e-9:
            robot.recent.popleft()
        return self._memory_scene(robot, segments)

    def _inject(self, robot: _Robot, measured: FloatArray, t: float, k: int, world: _World) -> None:
        """Put the :class:`InjectedObstacle` into the true scene, inside the robot's next bubble
        and outside its current one (see there for the placement)."""
        spec = self.settings.faults.obstacle
        assert spec is not None and robot.segment is not None
        bubble = robot.segment.bubble
        b = np.array([bubble.x, bubble.y])
        # the bubble decide() would propose from what the robot knows now: the target of the
        # current bubble, FindFreeBubble on the known map plus the remembered hits
        target = self.navigator.target(robot.plan, b)
        c = self.navigator.find_free_bubble(measured[:2], target, scene=self._memory_scene(robot))
        step = float(np.hypot(*(c - b))) if c is not None else 0.0
        if step > 1e-9:
            w, beyond = (c - b) / step, 0.5 * step
        else:
            w, beyond = np.array([math.cos(measured[2]), math.sin(measured[2])]), 0.01
        centre = b + (self.parameters.Ro + spec.radius + beyond) * w
        radius = np.array([spec.radius])
        world.scene = world.scene.extended(ball_centres=centre[None], ball_radii=radius)
        if world.unknown is None:
            world.unknown = Scene(2, ball_centres=centre[None], ball_radii=radius)
        else:
            world.unknown = world.unknown.extended(ball_centres=centre[None], ball_radii=radius)
        world.injected = (t, centre, float(spec.radius))
        world.injected_row = k * self.settings.plant_steps

    def _stalled(self, robot: _Robot, measured: FloatArray, t: float) -> bool:
        """Record the measured centre at this decision; whether it moved less than ``Ri`` over
        the last ``stall_time`` seconds (as ``UnicycleNavigator._stalled``; only samples of
        that window are kept, so a check is cheap)."""
        window = self.settings.stall_time
        robot.track.append((t, measured[:2].copy()))
        while robot.track and robot.track[0][0] < t - window - 1e-9:
            robot.track.popleft()
        # checked once per simulated second, as the navigator does: progress is slow by nature
        if robot.segment is None or robot.segment.mode != "run" or t < robot.next_stall_check:
            return False
        robot.next_stall_check = t + 1.0
        if t < window - 1e-9:
            return False
        recent = np.array([xy for _, xy in robot.track])
        return bool(np.linalg.norm(recent - recent[-1], axis=1).max() < self.parameters.Ri)

    def _reserved_discs(self, robots: Sequence[_Robot]) -> tuple[FloatArray, FloatArray]:
        """Centres [m], shape ``(n, 2)``, and radii ``R + Ri`` [m], shape ``(n,)``, of the
        robots' active bubbles (the room each body may use)."""
        segments = [r.segment for r in robots if r.segment is not None]
        centres = np.array([[g.bubble.x, g.bubble.y] for g in segments]).reshape(-1, 2)
        radii = np.array([g.bubble.R + self.parameters.Ri for g in segments])
        return centres, radii

    def _with_reservations(self, scene: Scene, others: list[_Robot]) -> Scene:
        """``scene`` plus the other robots' reserved discs, grown by the margin: a bubble of
        radius ``Ro`` is free of them exactly when it keeps ``reservation_margin`` off each."""
        centres, radii = self._reserved_discs(others)
        if not len(centres):
            return scene
        return scene.extended(
            ball_centres=centres, ball_radii=radii + self.settings.reservation_margin
        )

    def _check_reservations(self, robots: list[_Robot]) -> None:
        """With ``reserve_bubbles``: the first bubbles must already be apart, and so must the
        goal bubbles (else the later robot could never enter its own)."""
        s, p = self.settings, self.parameters
        centres, radii = self._reserved_discs(robots)
        goals = [r.goal[:2] for r in robots]
        for i in range(len(robots)):
            for j in range(i + 1, len(robots)):
                a, b = robots[i].task.name, robots[j].task.name
                gap = float(np.hypot(*(centres[i] - centres[j])) - radii[i] - radii[j])
                if gap < s.reservation_margin:
                    raise NavigationError(
                        f"robots {shown(a)} and {shown(b)} start with bubbles "
                        f"{gap:.3f} m apart, less than "
                        f"ExperimentSettings.reservation_margin = {s.reservation_margin} m: start "
                        f"them at least 2 Ro + margin = {2 * p.Ro + s.reservation_margin:.3f} m "
                        "apart, or lower the margin."
                    )
                gap = float(np.hypot(*(goals[i] - goals[j])) - 2 * p.Ro)
                if gap < s.reservation_margin:
                    raise NavigationError(
                        f"the goals of robots {shown(a)} and {shown(b)} are closer "
                        "than 2 Ro + margin = "
                        f"{2 * p.Ro + s.reservation_margin:.3f} m: with reserve_bubbles the one "
                        "that arrives second could never enter its goal bubble. Move the goals "
                        "apart or switch the reservation off."
                    )

    def _unsafe(self, seg: Segment, others: list[_Robot], scene: Scene) -> bool:
        """Whether a freshly switched-to bubble meets a true obstacle or another robot."""
        Ro, Ri = self.parameters.Ro, self.parameters.Ri
        centre = np.array([seg.bubble.x, seg.bubble.y])
        if scene.clearance(centre)[0] < Ro * (1 - 1e-12):
            return True
        return any(np.hypot(*(o.x[:2] - centre)) < Ro + Ri for o in others)

    def _onboard(self, robot: _Robot, measured: FloatArray, t: float) -> tuple[FloatArray, bool]:
        """Integrate the dynamic closed loop over one sample from the measured state; the
        speeds it ends with are the set-points. Also says whether that integration is itself
        certified: ``V`` non-increasing (within the tolerance) and the end inside the level set
        ``V < Kp``; RK4 can fail that from a state near the boundary of a small bubble."""
        seg = robot.segment
        assert seg is not None
        nav = self.navigator
        loop = nav.loop(seg.kind)
        params = nav.controllers[seg.kind].params(seg.Kp, seg.bubble)
        key = (seg.kind, seg.Kp, seg.bubble.x, seg.bubble.y, seg.bubble.angle)
        if key == robot.end_key:
            # V at the measured state vs V where the model ended, same bubble: the plant's lag
            robot.reset_rises.append(self._level(seg.kind, measured, seg) - robot.end_level)
        X, TAU, MON, x_end = loop(measured, params)
        robot.onboard_x.append(X.T)
        robot.tau.append(TAU.T)
        robot.mon.append(MON.T)
        robot.onboard_t.append(t + loop.dt * np.arange(loop.steps))
        robot.seg_index.append(np.full(loop.steps, len(robot.segments) - 1))
        robot.end_level, robot.end_key = self._level(seg.kind, x_end, seg), key
        V = MON[2]
        rise = float(np.max((V[1:] - V[:-1]) / np.maximum(np.abs(V[:-1]), 1e-300), initial=0.0))
        certified = bool(robot.end_level < 1.0 and rise <= _LYAPUNOV_TOLERANCE)
        return x_end[3:5].copy(), certified

    def _actuate(self, robot: _Robot, setpoint: FloatArray) -> FloatArray:
        """What reaches the plant: the set-point clipped at the actuator's limits, and late."""
        f = self.settings.faults
        command = setpoint
        if f.setpoint_limits is not None:
            limits = np.asarray(f.setpoint_limits)
            ratio = float(np.max(np.abs(setpoint) / limits))
            robot.setpoint_ratios.append(ratio)
            if ratio > 1.0:
                robot.clipped += 1
                command = np.clip(setpoint, -limits, limits)
        if f.setpoint_delay:
            robot.pending.append(command)
            late = len(robot.pending) > f.setpoint_delay
            command = robot.pending.popleft() if late else np.zeros(2)
        return command

    # -- the run ---------------------------------------------------------------------------------
    def run(
        self, tasks: Sequence[RobotTask], *, plans: Sequence[BubbleChain] | None = None
    ) -> ExperimentResult:
        """Run every robot to its goal (or until ``t_max``) in lock-step.

        Parameters
        ----------
        tasks : sequence of RobotTask
        plans : sequence of BubbleChain, optional
            One per task, from :meth:`plan`; planned on the known map when omitted.

        Returns
        -------
        ExperimentResult

        Raises
        ------
        NavigationError
            A start or goal too close to a known obstacle (from the planner's check), a start
            whose first bubble meets an unknown obstacle or another robot, plans that do not
            match the tasks.
        InvalidParameterError
            An injected obstacle for a robot that is not in ``tasks``.
        """
        s, p, f = self.settings, self.parameters, self.settings.faults
        tasks = list(tasks)
        if not tasks:
            raise NavigationError("give at least one RobotTask.")
        if not all(isinstance(task, RobotTask) for task in tasks):
            raise NavigationError("tasks must be RobotTask instances.")
        if f.obstacle is not None and f.obstacle.robot >= len(tasks):
            raise InvalidParameterError(
                f"Faults.obstacle.robot = {f.obstacle.robot} but there are {len(tasks)} robots."
            )
        plans = list(plans) if plans is not None else [self.plan(task) for task in tasks]
        if len(plans) != len(tasks):
            raise NavigationError(f"{len(plans)} plans for {len(tasks)} tasks: give one per task.")
        robots = []
        for task, plan in zip(tasks, plans, strict=True):
            x = np.zeros(5)
            x[:3] = np.asarray(task.start, dtype=float)
            robots.append(_Robot(task, plan, np.asarray(task.goal, dtype=float), x))
        for i, r in enumerate(robots):
            clearance = float(self.scene.clearance(r.x[:2])[0])
            near = [o for j, o in enumerate(robots) if j != i]
            gap = min((np.hypot(*(o.x[:2] - r.x[:2])) for o in near), default=math.inf)
            if clearance < p.Ro or gap < p.Ro + p.Ri:
                raise NavigationError(
                    f"robot {shown(r.task.name)} starts {clearance:.3f} m from an obstacle and "
                    f"{gap:.3f} m from another robot; its first bubble (radius Ro = {p.Ro:.3f} m) "
                    f"needs clearance >= Ro and >= Ro + Ri from the others."
                )
        self.prepare()
        world = _World(self.scene, self.scene, self.unknown)
        rng = np.random.default_rng(f.seed) if f.noisy else None
        started = time.perf_counter()
        nav, per_decision = self.navigator, s.samples_per_decision
        feasibility = self.check_feasibility
        exact = s.speed_time_constant == 0
        distances = []
        k, t = 0, 0.0
        while True:
            t = k * s.sample_period
            setpoints = []
            for i, r in enumerate(robots):
                others = [o for j, o in enumerate(robots) if j != i]
                if r.done:
                    setpoints.append(np.zeros(2))  # parked at its goal
                    continue
                measured = self._measure(r, rng)
                if k == 0:
                    r.segment = nav.first_segment(measured, r.plan, feasibility=feasibility)
                    r.segments.append(r.segment)
                    r.track.append((t, measured[:2].copy()))  # where progress is counted from
                    if s.reserve_bubbles and i == len(robots) - 1:
                        self._check_reservations(robots)
                elif k % per_decision == 0:
                    if self._stalled(r, measured, t):
                        # no progress for stall_time (a deadlock of reserved bubbles, or held
                        # by what it senses): park it in the bubble it has, which it keeps, so
                        # it is still an obstacle (and a reservation) the others plan around
                        r.done, r.stalled, r.finished_at = True, True, t
                        setpoints.append(np.zeros(2))
                        continue
                    if (
                        f.obstacle is not None
                        and world.injected is None
                        and i == f.obstacle.robot
                        and t >= f.obstacle.time - 1e-9
                        and r.segment is not None
                        and r.segment.mode == "run"
                    ):
                        self._inject(r, measured, t, k, world)
                    sensed = self._sense(r, measured, others, t, world)
                    if s.reserve_bubbles:
                        sensed = self._with_reservations(sensed, others)
                    following = nav.decide(
                        r.segment,
                        measured,
                        t,
                        r.plan,
                        r.goal,
                        scene=sensed,
                        feasibility=feasibility,
                        bubble_axis=s.bubble_axis,
                    )
                    if following is None:
                        r.done, r.finished_at = True, t
                        setpoints.append(np.zeros(2))
                        continue
                    r.segment = following
                    r.segments.append(following)
                    if following.switched and self._unsafe(following, others, world.scene):
                        r.unsafe += 1
                level = self._level(r.segment.kind, measured, r.segment)
                if not level < 1.0:
                    # Outside the level set V < Kp of its bubble (possible only under faults:
                    # noise, delay, a slow plant) neither containment nor the torque bound is
                    # proven, and outside the bubble the law is not even defined: brake, and let
                    # the next decision find a bubble the measured state is feasible in.
                    r.stop_levels.append(level)
                    r.end_key = None
                    setpoints.append(np.zeros(2))
                    continue
                setpoint, certified = self._onboard(r, measured, t)
                r.sent.append(certified)
                if not certified:
                    # the model's own trajectory broke its bounds (recorded, so the certificate
                    # reports it): its speeds are not sent
                    r.rejected += 1
                    r.end_key = None
                    setpoint = np.zeros(2)
                setpoints.append(setpoint)
            for r, sp in zip(robots, setpoints, strict=True):
                r.setpoints.append(sp)
                applied = self._actuate(r, sp)
                r.applied.append(applied)
                x0 = r.x.copy()
                if exact:
                    x0[3:5] = applied
                X, U, MON, x_end = self.plant(x0, applied)
                if f.dynamic_plant:
                    r.plant_torque.append(np.linalg.norm(U, axis=0))
                    r.plant_command.append(MON[0].copy())
                r.plant_x.append(X.T)
                # a parked robot that still receives a (late) non-zero set-point keeps its bubble;
                # a stalled one keeps it for good (it stopped short of its goal, and containment
                # is still measured while it brakes)
                parked = r.done and not r.stalled and not np.any(applied)
                r.plant_seg.append(-1 if parked else len(r.segments) - 1)
                r.x = x_end
            centres = np.stack([r.plant_x[-1][:, :2] for r in robots], axis=1)  # (steps, R, 2)
            distances.append(
                np.linalg.norm(centres[:, :, None, :] - centres[:, None, :, :], axis=3)
            )
            k += 1
            if all(r.done for r in robots) or (k * s.sample_period >= s.t_max - 1e-9):
                break
            if not all(np.isfinite(r.x).all() for r in robots):
                break
        wall = time.perf_counter() - started
        t_end = k * s.sample_period
        D = np.concatenate(distances + [_final_distances(robots)])
        records = dict(settings=s, parameters=p, unknown=self.unknown, stms=self._STMS)
        runs = [_robot_run(i, r, robots, D, t_end, world, **records) for i, r in enumerate(robots)]
        limits = kinetic_energy_speed_limits(p.U_KE_max, self._STMS)
        return ExperimentResult(
            runs,
            self.known,
            world.unknown,
            p,
            s,
            D,
            wall,
            (float(limits[0]), float(limits[1])),
            world.injected,
        )
