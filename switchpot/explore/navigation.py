"""Notebook 02's exploration: a room seed, the bubble size and the controller; the chain, the
path and the certificate.

:meth:`NavigationExplorer.update` draws the random room of a seed (the rooms of ``switchpot
sweep random:N``, :func:`switchpot.sweep.jobs.random_scenario`), plans its chain of bubbles
(Alg. 1.2.1), drives the unicycle through it and returns the certificate's checks with the map.
The controllers: ``"dynamic"``, the torque-level controllers A and B switched by Alg. 3.5.1 with a
certified ``Kp`` (the default navigation, :class:`~switchpot.navigation.navigator.Navigator`),
and ``"kinematic"``, the kinematic law (3.26) switched on geometric feasibility
(:class:`~switchpot.vehicles.unicycle.kinematic.KinematicNavigator`, fixed bubbles only). The
bubble size is ``NavigationSettings.bubble_size`` and ``bubble_min_fraction``. A room without a
path (or any setting the toolkit refuses) gives its message, not a traceback.
"""

from __future__ import annotations

import dataclasses
import textwrap
from typing import Literal

from matplotlib.figure import Figure

from switchpot.certificates import Check, describe
from switchpot.errors import InvalidParameterError, SwitchpotError
from switchpot.explore.ui import ExplorerUI
from switchpot.kinds.navigation import Scenario, navigator_for
from switchpot.navigation.settings import NavigationSettings
from switchpot.planner import BubbleChain
from switchpot.plots import draw_plan, draw_scene
from switchpot.sweep.jobs import RandomSceneSettings, random_scenario
from switchpot.vehicles.unicycle.gains import default_unicycle
from switchpot.vehicles.unicycle.kinematic import KinematicNavigator, KinematicResult
from switchpot.vehicles.unicycle.plots import draw_run

__all__ = ["CONTROLLERS", "NavigationExplorer", "NavigationUpdate"]

#: The controllers the explorer offers.
CONTROLLERS = ("dynamic", "kinematic")


@dataclasses.dataclass(frozen=True)
class NavigationUpdate:
    """One room planned and navigated by :class:`NavigationExplorer`.

    Attributes
    ----------
    scenario : Scenario
        The room of the seed, with the settings used.
    controller : str
        One of :data:`CONTROLLERS`.
    figure : matplotlib.figure.Figure
        The room, the chain, the robot's bubbles at its switches and its path.
    plan : BubbleChain or None
        The chain (``None`` when there is no path).
    result : NavigationResult or KinematicResult or None
        The run.
    error : str or None
        Why there is no run (our error's message: no path, a start too close to a wall...).
    """

    scenario: Scenario
    controller: str
    figure: Figure
    plan: BubbleChain | None = None
    result: object | None = None
    error: str | None = None

    @property
    def checks(self) -> tuple[Check, ...]:
        """The run's certificate, as named checks (none without a run)."""
        return () if self.result is None else tuple(self.result.certificate.checks)

    @property
    def holds(self) -> bool:
        """The run's certificate holds (every bound, and the goal reached)."""
        return self.result is not None and self.result.certificate.holds

    @property
    def text(self) -> str:
        """The report: the room, the chain, the certificate's checks."""
        s = self.scenario.settings
        size = f"{s.bubble_size} bubbles"
        if s.bubble_size == "adaptive":
            size += f" (min fraction {s.bubble_min_fraction:g})"
        lines = [f"{self.scenario.name}: {self.controller} controller, {size}"]
        if self.error is not None:
            return "\n".join([*lines, f"refused: {self.error}"])
        c = self.result.certificate
        lines += [
            f"chain of {len(self.plan)} bubbles, {c.switches} switches, {c.time:.1f} s simulated",
            f"certificate: {'holds' if self.holds else 'does not hold'}",
            *(f"  {describe(check.as_dict())}" for check in self.checks),
        ]
        return "\n".join(lines)

    @property
    def notes(self) -> dict[str, str]:
        """Beside the bubble controls: what the kinematic controller does with them."""
        if self.controller == "kinematic":
            return {"bubble_size": "the kinematic controller takes fixed bubbles"}
        if self.scenario.settings.bubble_size == "fixed":
            return {"min_fraction": "unused with fixed bubbles"}
        return {}


class NavigationExplorer:
    """Plan and navigate the random room of a seed with a chosen bubble size and controller.

    Parameters
    ----------
    scenes : RandomSceneSettings, optional
        How the rooms are drawn (the sweep's defaults).
    """

    def __init__(self, scenes: RandomSceneSettings = RandomSceneSettings()) -> None:  # noqa: B008
        self.scenes = scenes

    def update(
        self,
        seed: int,
        bubble_size: Literal["adaptive", "fixed"] = "adaptive",
        min_fraction: float = NavigationSettings().bubble_min_fraction,
        controller: str = "dynamic",
    ) -> NavigationUpdate:
        """Plan and navigate room ``seed``.

        Parameters
        ----------
        seed : int
            The room (:func:`~switchpot.sweep.jobs.random_scenario`).
        bubble_size : {"adaptive", "fixed"}, optional
            ``NavigationSettings.bubble_size`` (the kinematic controller takes ``"fixed"``).
        min_fraction : float, optional
            ``NavigationSettings.bubble_min_fraction``: the smallest adaptive bubble's free
            radius over ``Ro - Ri``.
        controller : {"dynamic", "kinematic"}, optional

        Returns
        -------
        NavigationUpdate
            Never raises for a room or setting the toolkit refuses: its message is ``error``.
        """
        scenario = random_scenario(int(seed), settings=self.scenes)
        figure = Figure(figsize=(6.0, 5.5), layout="constrained")
        try:
            if controller not in CONTROLLERS:
                raise InvalidParameterError(
                    f"controller {controller!r}: choose one of {', '.join(CONTROLLERS)}."
                )
            if controller == "kinematic":
                bubble_size = "fixed"
            settings = NavigationSettings(
                bubble_size=bubble_size, bubble_min_fraction=float(min_fraction)
            )
            scenario = dataclasses.replace(scenario, settings=settings)
            navigator = (
                KinematicNavigator(default_unicycle(), scenario.scene, settings=settings)
                if controller == "kinematic"
                else navigator_for(scenario)
            )
            plan = navigator.plan(scenario.start, scenario.goal)
            result = navigator.run(scenario.start, scenario.goal, plan=plan)
        except SwitchpotError as error:
            update = NavigationUpdate(scenario, controller, figure, error=str(error))
        else:
            update = NavigationUpdate(scenario, controller, figure, plan, result)
        self._draw(update)
        return update

    @staticmethod
    def _draw(update: NavigationUpdate) -> None:
        scenario = update.scenario
        ax = update.figure.subplots()
        draw_scene(ax, scenario.scene)
        if update.plan is not None:
            draw_plan(ax, update.plan)
        result = update.result
        if result is not None:
            q = result.q if isinstance(result, KinematicResult) else result.positions
            draw_run(ax, q, result.segments, result.parameters.Ri)
            c = result.certificate
            title = (
                f"{scenario.name}, {update.controller}: {c.switches} switches, {c.time:.0f} s, "
                f"certificate {'holds' if update.holds else 'does not hold'}"
            )
        else:
            ax.plot(*scenario.start[:2], "go", label="start")
            ax.plot(*scenario.goal[:2], "k*", ms=10, label="goal")
            title = f"{scenario.name}: {textwrap.shorten(update.error or '', 60)}"
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(title, fontsize=9)
        ax.legend(loc="upper left", fontsize=7)

    def widgets(
        self,
        seed: int = 2,
        bubble_size: str = "adaptive",
        min_fraction: float = NavigationSettings().bubble_min_fraction,
        controller: str = "dynamic",
    ) -> ExplorerUI:
        """The ipywidgets UI: room seed, bubble size, smallest adaptive fraction, controller."""
        import ipywidgets as w

        style = {"description_width": "7em"}
        controls = {
            "seed": w.BoundedIntText(seed, min=0, max=2**31 - 1, description="room seed",
                                     style=style),
            "bubble_size": w.ToggleButtons(value=bubble_size, options=["adaptive", "fixed"],
                                           description="bubbles", style=style),
            "min_fraction": w.FloatSlider(min_fraction, min=0.05, max=1.0, step=0.05,
                                          continuous_update=False, description="min fraction",
                                          style=style),
            "controller": w.ToggleButtons(value=controller, options=list(CONTROLLERS),
                                          description="controller", style=style),
        }  # fmt: skip
        return ExplorerUI(self.update, controls)
