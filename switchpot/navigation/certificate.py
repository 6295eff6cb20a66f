"""The certificate of a navigation run (Alg. 3.5.1): :class:`Certificate`.

Every bound the switching navigation guarantees (torque, kinetic energy, clearance, containment
in the active bubble, the Lyapunov function never rising inside a bubble) and the goal, measured
on the simulated trajectory, with the named checks of :mod:`switchpot.certificates`. Apart from
the navigator because summaries, the sweep and the tests read certificates without running one.
"""

from __future__ import annotations

import dataclasses

from switchpot.certificates import Check
from switchpot.navigation.braking import BrakingRecord

__all__ = ["Certificate"]


@dataclasses.dataclass(frozen=True)
class Certificate:
    """Every bound of the run, measured on the simulated trajectory.

    Attributes
    ----------
    max_torque_ratio : float
        ``max |tau|_2 / |tau|max`` (must be <= 1).
    max_kinetic_ratio : float
        ``max U_KE / U_KE_max`` (must be <= 1).
    min_clearance : float
        Smallest distance between the robot's disc (radius ``Ri``) and any obstacle [m] (> 0: no
        collision).
    left_bubble : bool
        Whether ``rho >= R`` ever held in the active bubble (``R`` that bubble's own free
        radius: adaptive bubbles differ in size).
    max_lyapunov_increase : float
        Largest increase of ``V = Kp U_Sigma + U_KE`` between consecutive steps inside one bubble,
        relative to ``V`` (<= ``lyapunov_tolerance``: integration error only).
    lyapunov_tolerance : float
        The tolerance used for ``lyapunov_monotone``.
    goal_reached : bool
        The robot's centre ended within ``delta Ri`` of the goal, heading within
        ``settle_heading`` of the goal heading.
    final_position_error : float
        [m].
    final_heading_error : float
        [rad], wrapped.
    switches : int
        Bubble switches.
    time : float
        Simulated time [s].
    stalled : bool
        The run ended early because the robot made no progress (it stayed safely inside its
        bubble; ``goal_reached`` is then False).
    braking : BrakingRecord or None
        Remark 2.2's braking phase of a too-fast start (``fast_start="brake"``), ``None`` when
        the run started in its first bubble. Its samples count in ``max_torque_ratio``,
        ``min_clearance`` and ``max_lyapunov_increase`` (``V = U_KE`` while braking), not in
        ``max_kinetic_ratio`` (the bound holds from the first switch on; the start's own
        energy is ``braking.start_kinetic_ratio``); its own check ``braking_energy`` is among
        :attr:`checks`.
    """

    max_torque_ratio: float
    max_kinetic_ratio: float
    min_clearance: float
    left_bubble: bool
    max_lyapunov_increase: float
    lyapunov_tolerance: float
    goal_reached: bool
    final_position_error: float
    final_heading_error: float
    switches: int
    time: float
    stalled: bool = False
    braking: BrakingRecord | None = None

    @property
    def lyapunov_monotone(self) -> bool:
        return self.max_lyapunov_increase <= self.lyapunov_tolerance

    @property
    def holds(self) -> bool:
        """All bounds held and the goal was reached: every one of :attr:`checks`."""
        return all(check.holds for check in self.checks)

    @property
    def violations(self) -> dict[str, float | None]:
        """Every part of :attr:`holds` that failed, with the size of the failure.

        Empty exactly when :attr:`holds` is true. ``torque``, ``kinetic_energy``: ratio - 1
        (relative excess); ``clearance``: penetration into an obstacle [m]; ``left_bubble``:
        ``None`` (the run records that it left, not by how much); ``lyapunov_increase``: the
        largest increase minus its tolerance; ``goal``: the final position error [m] (or
        ``goal_heading``: the heading error [rad], when the position was reached);
        ``braking_energy`` (a braked
        start only): the largest relative rise of ``U_KE`` while braking minus its tolerance.
        """
        out: dict[str, float | None] = {}
        if not self.max_torque_ratio <= 1.0:
            out["torque"] = self.max_torque_ratio - 1.0
        if not self.max_kinetic_ratio <= 1.0:
            out["kinetic_energy"] = self.max_kinetic_ratio - 1.0
        if not self.min_clearance > 0.0:
            out["clearance"] = -self.min_clearance
        if self.left_bubble:
            out["left_bubble"] = None
        if not self.lyapunov_monotone:
            out["lyapunov_increase"] = self.max_lyapunov_increase - self.lyapunov_tolerance
        if not self.goal_reached:
            if self.final_position_error:
                out["goal"] = self.final_position_error
            else:
                out["goal_heading"] = self.final_heading_error
        if self.braking is not None and not self.braking.check.holds:
            b = self.braking
            out["braking_energy"] = b.max_kinetic_increase - b.kinetic_tolerance
        return out

    @property
    def checks(self) -> tuple[Check, ...]:
        """The parts of :attr:`holds`, as named checks (:mod:`switchpot.certificates`); their
        names are those of :attr:`violations`."""
        braking = () if self.braking is None else (self.braking.check,)
        return (
            Check("torque", self.max_torque_ratio, 1.0, self.max_torque_ratio <= 1.0, "",
                  "max |tau|_2 / |tau|max <= 1"),
            Check("kinetic_energy", self.max_kinetic_ratio, 1.0, self.max_kinetic_ratio <= 1.0,
                  "", "max U_KE / U_KE_max <= 1"),
            Check("clearance", self.min_clearance, 0.0, self.min_clearance > 0.0, "m",
                  "the robot's disc never touched an obstacle (> 0)"),
            Check("left_bubble", self.left_bubble, None, not self.left_bubble, "",
                  "the robot's centre never left its active bubble"),
            Check("lyapunov_increase", self.max_lyapunov_increase, self.lyapunov_tolerance,
                  self.lyapunov_monotone, "",
                  "V = Kp U_Sigma + U_KE never rose within a bubble (relative increase)"),
            Check("goal", self.final_position_error, None, self.goal_reached, "m",
                  "the robot settled at the goal (position error shown)"),
            *braking,
        )  # fmt: skip

    def as_dict(self) -> dict[str, float | bool | int]:
        out: dict = {name: getattr(self, name) for name in CERTIFICATE_COLUMNS}
        out["checks"] = [check.as_dict() for check in self.checks]
        if self.braking is not None:
            out["braking"] = self.braking.as_dict()
        return out


#: The scalar entries of :meth:`Certificate.as_dict`, in its order: the fields, then the two
#: verdicts (its ``checks`` list aside). A sweep's table has one column each.
#: ``braking`` is a record, not a scalar: it is in :meth:`Certificate.as_dict` only when the start
#: braked.
CERTIFICATE_COLUMNS: tuple[str, ...] = (
    *(field.name for field in dataclasses.fields(Certificate) if field.name != "braking"),
    "lyapunov_monotone",
    "holds",
)
