"""The unicycle's switching navigation (Alg. 3.5.1, Ch. 3): :class:`UnicycleNavigator`, the
navigator of :mod:`switchpot.navigation` with the compiled unicycle and its Table 3.1 radius.
"""

from __future__ import annotations

from switchpot.codegen.compiled import CompiledModel
from switchpot.geometry import Scene
from switchpot.navigation.navigator import Feasibility, Navigator
from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1, BubbleControlParameters
from switchpot.navigation.planning import NavigationError
from switchpot.navigation.settings import NavigationSettings
from switchpot.navigation.vehicle import planar_vehicle

__all__ = ["Feasibility", "NavigationError", "UnicycleNavigator"]


class UnicycleNavigator(Navigator):
    """Alg. 3.5.1 for the dynamic unicycle among known obstacles.

    Parameters
    ----------
    model : CompiledModel
        The compiled unicycle (:func:`~switchpot.vehicles.unicycle.gains.default_unicycle`, or
        ``switchpot.codegen.compile(models.get("unicycle"))``).
    scene : Scene
        2-D obstacles.
    parameters : UnicycleControlParameters, optional
        Table 3.1 by default; ``Ri`` is the robot radius.
    settings : NavigationSettings, optional
    """

    def __init__(
        self,
        model: CompiledModel,
        scene: Scene,
        parameters: BubbleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
        settings: NavigationSettings | None = None,
    ) -> None:
        super().__init__(planar_vehicle(model, radius=parameters.Ri), scene, parameters, settings)
