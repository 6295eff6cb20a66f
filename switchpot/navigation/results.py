"""What a navigation run (Alg. 3.5.1) returns: :class:`NavigationResult` and its
:class:`Segment`\\ s (one per decision period).

Result types only, apart from the navigator (:mod:`~switchpot.navigation.navigator`, whose
``run`` is the closed loop that fills them) because the plots, the summaries, the sweep and the
experiment loop read them without running one.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal

import numpy as np

from switchpot.control import BubbleFrame
from switchpot.navigation.certificate import Certificate
from switchpot.navigation.parameters import BubbleControlParameters
from switchpot.navigation.vehicle import reference_points
from switchpot.planner import BubbleChain
from switchpot.results import SimulationResult

__all__ = ["NavigationResult", "Segment"]


@dataclasses.dataclass(frozen=True)
class Segment:
    """One decision period: which bubble and controller ran, and from when.

    A period of Remark 2.2's brake (``NavigationSettings(fast_start="brake")``, before the
    first bubble) has ``kind = mode = "brake"``, ``Kp = 0``, ``switched = False`` and as
    ``bubble`` the first bubble that was found infeasible at its start (where the robot would
    have started; it does not hold the robot).
    """

    t0: float
    kind: str
    bubble: BubbleFrame
    Kp: float
    mode: Literal["brake", "run", "goal", "final"]
    switched: bool


@dataclasses.dataclass(frozen=True)
class NavigationResult(SimulationResult):
    """A navigation run.

    Attributes
    ----------
    t : numpy.ndarray
        Times [s], shape ``(N,)``.
    x : numpy.ndarray
        States ``[q; nu]`` (the unicycle's ``[xc, yc, theta, v, thetadot]``), shape
        ``(N, nx)``.
    tau : numpy.ndarray
        Inputs (the unicycle's wheel torques [N m]), shape ``(N, nu)``.
    kinetic_energy, lyapunov, rho_ratio : numpy.ndarray
        ``U_KE`` [J], ``V`` and ``rho / R`` in the active bubble, shape ``(N,)``. While the
        start brakes (Remark 2.2) ``V = U_KE`` and ``rho / R`` is NaN (no bubble).
    segment_index : numpy.ndarray
        Index into ``segments`` of the segment active at each sample, shape ``(N,)``.
    segments : list of Segment
    plan : BubbleChain
    certificate : Certificate
    wall_time : float
        Wall-clock time of the simulation (planning excluded) [s].
    parameters : BubbleControlParameters
    state_names, input_names : tuple of str
        The vehicle's (default the unicycle's).
    position, heading : tuple of int, int
        Where the position and the heading sit in the state (default ``(0, 1)``, 2).
    offset : float
        Distance [m] of the reference point (the disc the bubbles hold) ahead of the position
        along the heading (0: the position itself).
    """

    # the unicycle's states and wheel torques: the defaults of state_names and input_names
    STATE_NAMES: ClassVar[tuple[str, ...]] = ("xc", "yc", "theta", "v", "thetadot")
    INPUT_NAMES: ClassVar[tuple[str, ...]] = ("tau_r", "tau_l")

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    kinetic_energy: np.ndarray
    lyapunov: np.ndarray
    rho_ratio: np.ndarray
    segment_index: np.ndarray
    segments: list[Segment]
    plan: BubbleChain
    certificate: Certificate
    wall_time: float
    parameters: BubbleControlParameters
    state_names: tuple[str, ...] = STATE_NAMES
    input_names: tuple[str, ...] = INPUT_NAMES
    position: tuple[int, int] = (0, 1)
    heading: int = 2
    offset: float = 0.0

    @property
    def positions(self) -> np.ndarray:
        """The reference point (the centre of the robot's disc) at every sample [m], shape
        ``(N, 2)``."""
        return reference_points(self.x, self.position, self.heading, self.offset)

    @property
    def monitors(self) -> dict[str, np.ndarray]:
        """``kinetic_energy`` [J], ``lyapunov`` [J], ``rho_ratio`` and ``segment_index``."""
        return {
            "kinetic_energy": self.kinetic_energy,
            "lyapunov": self.lyapunov,
            "rho_ratio": self.rho_ratio,
            "segment_index": self.segment_index,
        }

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    def mode_times(self) -> dict[str, float]:
        """Start time of each mode (``brake`` when the start braked, ``run``, ``goal``,
        ``final``) [s] (Fig. 3.6b's regions)."""
        out: dict[str, float] = {}
        for s in self.segments:
            out.setdefault(s.mode, s.t0)
        return out
