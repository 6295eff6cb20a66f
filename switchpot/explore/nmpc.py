"""Notebook 05's exploration: drag the goal and the pitch bound, the plan re-solves warm.

:class:`PlanExplorer` holds one :class:`~switchpot.nmpc.planners.WheeledPendulumPlanner` (its
NLP built once) and one figure. :meth:`PlanExplorer.update` plans from rest at the origin to the
new goal under the new pitch bound (a per-solve bound: nothing is rebuilt), warm-started from
the last plan that solved, redraws the figure in place (Fig. 6.3's panels with the bound) and
reports IPOPT's status, iterations and time, which bounds bind, and the plan's verdict
(:func:`switchpot.nmpc.jobs.plan_certificate`, the one ``switchpot nmpc iwp`` prints). A
setting the planner refuses (a pitch bound outside ``(0, pi/2)``) gives its message, not a
traceback; a solve that fails is reported, and the next update starts again from the last plan
that solved.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from typing import Any

from matplotlib.figure import Figure

from switchpot.certificates import describe
from switchpot.errors import SwitchpotError
from switchpot.explore.ui import ExplorerUI
from switchpot.nmpc import plots
from switchpot.nmpc.jobs import plan_certificate, plan_summary
from switchpot.nmpc.plan import IWPPlan
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1

__all__ = ["ACTIVE_TOLERANCE", "PlanExplorer", "PlanUpdate"]

#: A bound binds when the plan's peak is within this fraction of where it is enforced.
ACTIVE_TOLERANCE = 1e-4


@dataclasses.dataclass(frozen=True)
class PlanUpdate:
    """One re-plan of :class:`PlanExplorer`.

    Attributes
    ----------
    goal : tuple of float
        ``(xg, yg)`` [m].
    pitch_bound : float
        ``alpha_max`` of the solve [rad].
    figure : matplotlib.figure.Figure
        The explorer's figure, redrawn.
    plan : IWPPlan or None
        The plan (``None`` when the setting was refused); a failed solve's last iterate when
        ``plan.success`` is false.
    warm : bool
        Warm-started from the previous plan that solved.
    certificate : dict or None
        :func:`~switchpot.nmpc.jobs.plan_certificate` of the plan under ``pitch_bound``.
    active : tuple of str
        The bounds that bind (``"torque"``, ``"pitch"``, ``"yaw_rate"``): the plan's peak on
        the whole plan reaches the enforced bound to :data:`ACTIVE_TOLERANCE` (none for a
        failed solve: its last iterate breaks bounds).
    error : str or None
        Why the setting was refused (our error's message).
    """

    goal: tuple[float, float]
    pitch_bound: float
    figure: Figure
    plan: IWPPlan | None = None
    warm: bool = False
    certificate: dict[str, Any] | None = None
    active: tuple[str, ...] = ()
    error: str | None = None

    @property
    def success(self) -> bool:
        """IPOPT solved the plan."""
        return self.plan is not None and self.plan.success

    @property
    def text(self) -> str:
        """The report: status, iterations and time, end point, bounds and the verdict."""
        if self.error is not None:
            return f"refused: {self.error}"
        plan, r = self.plan, self.plan.result
        start = "warm-started from the previous plan" if self.warm else "cold start"
        lines = [f"{r.status}: {r.iterations} IPOPT iterations, {1e3 * r.solve_time:.0f} ms, "
                 f"{start}"]  # fmt: skip
        if not plan.success:
            lines.append(
                "no plan: the goal cannot be reached within the bounds in the horizon, or IPOPT "
                "did not find the way there; the next update starts again from the last plan "
                "that solved"
            )
        end = (float(plan.nodes["xo"][-1]), float(plan.nodes["yo"][-1]))
        c = self.certificate
        lines += [
            f"end ({end[0]:.4f}, {end[1]:.4f}) m, goal ({self.goal[0]:.4g}, {self.goal[1]:.4g}) "
            f"m, error {c['end_point_error_m']:.2g} m",
            f"pitch bound {self.pitch_bound:.4g} rad ({math.degrees(self.pitch_bound):.2f} deg): "
            f"max |alpha| {c['max_abs_alpha_rad']:.4g} rad on the whole plan"
            + (f"; binding: {', '.join(self.active) or 'none'}" if plan.success else ""),
            f"verdict: {'holds' if c['holds'] else 'does not hold'}",
            *(f"  {describe(check)}" for check in c["checks"]),
        ]
        return "\n".join(lines)

    @property
    def notes(self) -> dict[str, str]:
        """Beside the pitch bound: degrees and whether it binds."""
        if self.error is not None:
            return {"pitch_bound": "refused (see below)"}
        binds = "binds" if "pitch" in self.active else "does not bind"
        if not self.success:
            binds = "no plan"
        return {"pitch_bound": f"{math.degrees(self.pitch_bound):.2f} deg, {binds}"}


class PlanExplorer:
    """Re-plan the Sec. 6.3.1 problem for a goal and a pitch bound, warm, redrawn in place.

    Parameters
    ----------
    planner : WheeledPendulumPlanner, optional
        Default: Table 6.1 with one check point per interval (``check_points = 1``, as
        ``switchpot nmpc iwp`` plans), so that the verdict can hold between the nodes too.

    Attributes
    ----------
    planner : WheeledPendulumPlanner
    figure : matplotlib.figure.Figure
        Redrawn by every :meth:`update`.
    last : IWPPlan or None
        The last plan that solved: the next update's warm start.
    """

    def __init__(self, planner: WheeledPendulumPlanner | None = None) -> None:
        if planner is None:
            planner = WheeledPendulumPlanner(
                dataclasses.replace(IWP_PLAN_TABLE_6_1, check_points=1)
            )
        self.planner = planner
        self.figure = Figure(figsize=(8.0, 6.0), layout="constrained")
        self.last: IWPPlan | None = None

    def update(self, goal_x: float, goal_y: float, pitch_bound: float) -> PlanUpdate:
        """Plan from rest at the origin to ``(goal_x, goal_y)`` [m] with ``|alpha| <=
        pitch_bound`` [rad], warm from :attr:`last`, and redraw :attr:`figure`.

        Returns
        -------
        PlanUpdate
            Never raises for a setting the planner refuses: its message is ``error``.
        """
        goal = (float(goal_x), float(goal_y))
        warm = self.last
        try:
            plan = self.planner.plan(goal=goal, warm=warm, alpha_max=pitch_bound)
        except SwitchpotError as error:
            self._message(f"refused: {error}")
            return PlanUpdate(goal, float(pitch_bound), self.figure, error=str(error))
        parameters = dataclasses.replace(self.planner.parameters, alpha_max=float(pitch_bound))
        certificate = plan_certificate(plan_summary(plan, parameters), parameters)
        if plan.success:
            self.last = plan
        plots.fig6_3(plan, figure=self.figure, alpha_max=parameters.alpha_max)
        return PlanUpdate(
            goal,
            parameters.alpha_max,
            self.figure,
            plan,
            warm is not None,
            certificate,
            self._active(plan, parameters, certificate) if plan.success else (),
        )

    @staticmethod
    def _active(plan: IWPPlan, parameters, certificate: dict[str, Any]) -> tuple[str, ...]:
        """The bounds whose whole-plan peak reaches where they are enforced."""
        keep = 1.0 - parameters.margin
        peaks = {
            "pitch": (certificate["max_abs_alpha_rad"], parameters.alpha_max),
            "torque": (
                (certificate["normalised_torque_max_whole_plan"] or 0.0) * parameters.tau_norm,
                parameters.tau_max,
            ),
            "yaw_rate": (plan.peak("thetadot")[0], parameters.thetadot_max),
        }
        return tuple(
            name
            for name, (peak, bound) in peaks.items()
            if bound is not None and peak >= (1.0 - ACTIVE_TOLERANCE) * keep * bound
        )

    def _message(self, text: str) -> None:
        """The figure cleared to a message (a refused setting has no plan to draw)."""
        self.figure.clear()
        self.figure.text(0.5, 0.5, textwrap.fill(text, 70), ha="center", va="center")

    def widgets(
        self, goal: tuple[float, float] = IWP_PLAN_TABLE_6_1.goal, pitch_bound: float | None = None
    ) -> ExplorerUI:
        """The ipywidgets UI: goal ``x``, ``y`` sliders and a logarithmic pitch-bound slider
        (from 0.001 rad, where no plan exists, to 1.5 rad); a change re-plans on release.

        Parameters
        ----------
        goal : tuple of float, optional
            The sliders' start [m].
        pitch_bound : float, optional
            The slider's start [rad]; default the planner's ``alpha_max``.
        """
        import ipywidgets as w

        bound = self.planner.parameters.alpha_max if pitch_bound is None else pitch_bound
        common = {"continuous_update": False, "style": {"description_width": "7em"}}
        controls = {
            "goal_x": w.FloatSlider(goal[0], min=-3.0, max=3.0, step=0.05,
                                    description="goal x (m)", **common),
            "goal_y": w.FloatSlider(goal[1], min=-3.0, max=3.0, step=0.05,
                                    description="goal y (m)", **common),
            "pitch_bound": w.FloatLogSlider(bound, base=10, min=-3.0, max=math.log10(1.5),
                                            step=0.01, description="pitch bound (rad)",
                                            readout_format=".4f", **common),
        }  # fmt: skip
        return ExplorerUI(self.update, controls)
