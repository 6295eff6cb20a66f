"""The certificate of one robot's run of the Sec. 3.6 loop: every bound, measured on the onboard
model and on the plant, with its verdicts (:class:`RobotCertificate`).

Apart from the loop and its records because it is a value with its own rules (which bounds must
hold, how far each failed, the JSON form the summaries and the CLI print); the loop fills it in.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from switchpot.certificates import Check

__all__ = ["RobotCertificate"]

#: Relative rise of ``V`` within one onboard integration still counted as integration error
#: (:attr:`RobotCertificate.lyapunov_tolerance`).
_LYAPUNOV_TOLERANCE = 1e-6


@dataclasses.dataclass(frozen=True)
class RobotCertificate:
    """Every bound of one robot's run, measured on the onboard model and on the plant.

    Attributes
    ----------
    max_torque_ratio : float
        ``max |tau|_2 / |tau|max`` of the onboard model (<= 1).
    max_kinetic_ratio : float
        ``max U_KE / U_KE_max`` of the onboard model (<= 1).

        Both include the onboard integrations the guard rejected (see ``guard_stops``): under
        faults they report how far the model's own trajectories went, not what was commanded.
    max_plant_kinetic_ratio : float
        The same for the physical robot's speeds (<= 1).
    max_lyapunov_level : float
        ``max V / Kp`` of the onboard model over all samples (< 1 keeps it in its bubble),
        including the measured states at which the guard braked (see ``guard_stops``).
    max_lyapunov_increase : float
        Largest relative increase of ``V`` between RK4 steps of one onboard integration
        (integration error only; resets at samples are excluded).
    max_reset_increase : float
        Largest increase of ``V / Kp`` from the end of one onboard integration to the measured
        state at the next sample, same bubble (the plant's lag).
    max_rho_ratio : float
        ``max rho / R`` of the physical robot in its active bubble (< 1).
    left_bubble : bool
        ``rho >= R`` ever held for the physical robot.
    min_clearance : float
        Smallest distance between the robot's disc and the true static scene (known and
        unknown obstacles) [m] (> 0: no collision).
    min_unknown_clearance : float
        The same for the unknown obstacles only [m] (``inf`` without any).
    min_robot_distance : float
        Smallest distance between this robot's centre and another robot's [m] (``inf`` alone;
        > ``2 Ri``: no collision).
    unsafe_bubbles : int
        Switched-to bubbles that intersected an obstacle (static, known or not, or another
        robot's disc) at the moment of the switch: what the sensors missed.
    goal_reached : bool
        Ended within ``delta Ri`` of the goal, heading within ``settle_heading`` (never for a
        stalled robot).
    final_position_error, final_heading_error : float
        [m], [rad] (wrapped).
    switches : int
    time : float
        Time the robot finished, was stopped as stalled, or the run ended [s].
    robot_radius : float
        ``Ri`` [m], for the collision test.
    lyapunov_tolerance : float
        Tolerance of ``max_lyapunov_increase``.
    max_plant_torque_ratio : float
        ``max |tau|_2 / |tau|max`` applied by the plant's speed loop, at its RK4 steps (dynamic
        plant only, ``nan`` for the kinematic one, which has no torques). The speed loop is not
        the certified controller, so this is reported, not a bound: with a torque limit it is at
        most ``torque_limit / |tau|max``.
    max_plant_command_ratio : float
        The same for the command before the actuator clipped it (``nan`` without torques).
    torque_saturated_fraction : float
        Fraction of the plant's RK4 steps at which the commanded torque exceeded the limit and
        was clipped (0 without a limit).
    max_setpoint_ratio : float
        ``max(|v_sp| / v_lim, |thetadot_sp| / w_lim)`` of the commanded set-points, before any
        clipping (``nan`` without set-point limits); > 1 means the actuator clipped.
    clipped_setpoints : int
        Set-points the actuator clipped.
    max_localisation_error : float
        Largest distance between measured and true position [m] (0 without noise).
    max_heading_measurement_error : float
        Largest ``|measured - true|`` heading [rad].
    faults : tuple of str
        The active faults (:meth:`Faults.describe`).
    guard_stops : int
        Samples at which the robot braked (zero set-points) instead of following the law: the
        measured state lay outside the level set ``V < Kp`` of its bubble (where containment
        and the torque bound are proven), or the onboard integration from it was not itself
        certified (``V`` rose, or it ended outside that set); 0 without faults.
    max_sent_torque_ratio, max_sent_kinetic_ratio : float
        ``max_torque_ratio`` and ``max_kinetic_ratio`` over the onboard integrations whose
        set-points were sent (0 if none was): each started inside the level set ``V < Kp`` and
        kept ``V`` from rising, so (2.45) and (2.33) bound them by 1 under any fault.
    stalled : bool
        The robot was stopped, while travelling, for making no progress: its centre moved less
        than ``Ri`` in ``ExperimentSettings.stall_time`` (a deadlock, or held by what it
        sensed); it was parked in its bubble, and the goal counts as not reached.
    """

    max_torque_ratio: float
    max_kinetic_ratio: float
    max_plant_kinetic_ratio: float
    max_lyapunov_level: float
    max_lyapunov_increase: float
    max_reset_increase: float
    max_rho_ratio: float
    left_bubble: bool
    min_clearance: float
    min_unknown_clearance: float
    min_robot_distance: float
    unsafe_bubbles: int
    goal_reached: bool
    final_position_error: float
    final_heading_error: float
    switches: int
    time: float
    robot_radius: float
    lyapunov_tolerance: float = _LYAPUNOV_TOLERANCE
    max_plant_torque_ratio: float = math.nan
    max_plant_command_ratio: float = math.nan
    torque_saturated_fraction: float = 0.0
    max_setpoint_ratio: float = math.nan
    clipped_setpoints: int = 0
    max_localisation_error: float = 0.0
    max_heading_measurement_error: float = 0.0
    faults: tuple[str, ...] = ()
    guard_stops: int = 0
    stalled: bool = False
    max_sent_torque_ratio: float = math.nan
    max_sent_kinetic_ratio: float = math.nan

    @property
    def collision_free(self) -> bool:
        """No contact with a static obstacle or another robot."""
        return self.min_clearance > 0.0 and self.min_robot_distance > 2 * self.robot_radius

    @property
    def bounds_hold(self) -> bool:
        """Torque, kinetic energy (model and plant), containment, Lyapunov and no collision:
        every one of :attr:`checks` but the goal."""
        return all(check.holds for check in self.checks if check.name != "goal")

    @property
    def violations(self) -> dict[str, float]:
        """Every bound of :attr:`bounds_hold` that failed, with the size of the failure.

        Empty exactly when :attr:`bounds_hold` is true. A measurement that is ``nan`` (a run
        that diverged) counts as failed, with size ``nan``.

        Returns
        -------
        dict of str to float
            ``torque``, ``kinetic_energy``, ``plant_kinetic_energy``: ratio - 1 (relative
            excess); ``lyapunov_level``: ``max V / Kp - 1`` (containment no longer proven);
            ``lyapunov_increase``: increase minus its tolerance (relative to ``V``);
            ``containment``: ``max rho / R - 1``; ``clearance``: penetration into an obstacle
            [m]; ``robot_distance``: ``2 Ri`` minus the smallest centre distance [m].
        """
        out: dict[str, float] = {}

        def check(name: str, ok: bool, size: float) -> None:
            if not ok:
                out[name] = float(size)

        check("torque", self.max_torque_ratio <= 1.0, self.max_torque_ratio - 1.0)
        check("kinetic_energy", self.max_kinetic_ratio <= 1.0, self.max_kinetic_ratio - 1.0)
        check(
            "plant_kinetic_energy",
            self.max_plant_kinetic_ratio <= 1.0,
            self.max_plant_kinetic_ratio - 1.0,
        )
        check("lyapunov_level", self.max_lyapunov_level < 1.0, self.max_lyapunov_level - 1.0)
        check(
            "lyapunov_increase",
            self.max_lyapunov_increase <= self.lyapunov_tolerance,
            self.max_lyapunov_increase - self.lyapunov_tolerance,
        )
        # left_bubble is rho >= R on the plant, the same samples max_rho_ratio is taken over
        check("containment", not self.left_bubble, self.max_rho_ratio - 1.0)
        check("clearance", self.min_clearance > 0.0, -self.min_clearance)
        check(
            "robot_distance",
            self.min_robot_distance > 2 * self.robot_radius,
            2 * self.robot_radius - self.min_robot_distance,
        )
        return out

    @property
    def holds(self) -> bool:
        """Every bound held and the goal was reached (so never for a stalled robot): every one
        of :attr:`checks`."""
        return all(check.holds for check in self.checks)

    @property
    def checks(self) -> tuple[Check, ...]:
        """The parts of :attr:`holds` as named checks (:mod:`switchpot.certificates`): those of
        :attr:`violations` (same names), then ``goal`` (reached, and not stalled)."""
        two_ri = 2 * self.robot_radius
        return (
            Check("torque", self.max_torque_ratio, 1.0, self.max_torque_ratio <= 1.0, "",
                  "onboard max |tau|_2 / |tau|max <= 1"),
            Check("kinetic_energy", self.max_kinetic_ratio, 1.0, self.max_kinetic_ratio <= 1.0,
                  "", "onboard max U_KE / U_KE_max <= 1"),
            Check("plant_kinetic_energy", self.max_plant_kinetic_ratio, 1.0,
                  self.max_plant_kinetic_ratio <= 1.0, "", "the plant's max U_KE / U_KE_max <= 1"),
            Check("lyapunov_level", self.max_lyapunov_level, 1.0, self.max_lyapunov_level < 1.0,
                  "", "max V / Kp < 1: containment proven"),
            Check("lyapunov_increase", self.max_lyapunov_increase, self.lyapunov_tolerance,
                  self.max_lyapunov_increase <= self.lyapunov_tolerance, "",
                  "V never rose within one onboard integration (relative increase)"),
            Check("containment", self.max_rho_ratio, 1.0, not self.left_bubble, "",
                  "the plant's max rho / R < 1: it never left its bubble"),
            Check("clearance", self.min_clearance, 0.0, self.min_clearance > 0.0, "m",
                  "the robot's disc never touched a static obstacle (> 0)"),
            Check("robot_distance", self.min_robot_distance, two_ri,
                  self.min_robot_distance > two_ri, "m",
                  "no other robot's centre came within 2 Ri"),
            Check("goal", self.final_position_error, None,
                  self.goal_reached and not self.stalled, "m",
                  "the robot settled at the goal, not stalled (position error shown)"),
        )  # fmt: skip

    def as_dict(self) -> dict[str, float | bool | int | None]:
        """The fields and the derived verdicts.

        Returns
        -------
        dict
            JSON-able (infinite distances become ``None``).
        """
        out: dict[str, Any] = dataclasses.asdict(self)
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
        out["faults"] = list(self.faults)
        out.update(
            collision_free=self.collision_free,
            bounds_hold=self.bounds_hold,
            holds=self.holds,
            violations={k: (v if math.isfinite(v) else None) for k, v in self.violations.items()},
            checks=[check.as_dict() for check in self.checks],
        )
        return out
