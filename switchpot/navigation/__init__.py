"""Switched bounded potentials for any planar vehicle (Alg. 3.5.1, SPEC sections 2-3): bring a
compiled, fully actuated reduced model with a position and a heading, get certified navigation.

>>> from switchpot import codegen, models
>>> from switchpot.maps import default_maze
>>> from switchpot.navigation import Navigator, planar_vehicle
>>> vehicle = planar_vehicle(codegen.compile(models.get("tricycle")))   # doctest: +SKIP
>>> problem = default_maze()
>>> navigator = Navigator(vehicle, problem.scene)                        # doctest: +SKIP
>>> result = navigator.run([*problem.start, 0.0], [*problem.goal, 1.57])  # doctest: +SKIP
>>> result.certificate.holds                                             # doctest: +SKIP
True

Modules
-------
* :mod:`.vehicle` - :class:`PlanarVehicle`: a compiled model's position, heading, radius,
  steering and rest values, checked (:func:`planar_vehicle`);
* :mod:`.parameters` - :class:`BubbleControlParameters` (Table 3.1's entries, the defaults);
* :mod:`.settings` - :class:`NavigationSettings`;
* :mod:`.potentials` - potentials A (3.15) and B (3.19) for any planar vehicle;
* :mod:`.controller` - controllers A and B on the general law, with ``chi_m``, ``|B|_m``, ``mu``
  and the ``Kp`` interval for the vehicle's model;
* :mod:`.bubbles` - ``FindFreeBubble`` (fixed and adaptive sizes), the gain
  ``CheckDynamicFeasibility`` certifies;
* :mod:`.planning` - the plan (Alg. 1.2.1) for the robot's bubbles, :class:`NavigationError`;
* :mod:`.navigator` - :class:`Navigator`, the switching loop;
* :mod:`.certificate`, :mod:`.results` - :class:`Certificate`, :class:`NavigationResult`.

The unicycle of Ch. 3 is one instance (:mod:`switchpot.vehicles.unicycle`).
"""

from switchpot.navigation.certificate import Certificate
from switchpot.navigation.controller import (
    BubbleController,
    bubble_chi_m,
    bubble_controller,
    bubble_damping,
)
from switchpot.navigation.navigator import Feasibility, Navigator
from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1, BubbleControlParameters
from switchpot.navigation.planning import NavigationError, plan_route
from switchpot.navigation.potentials import bubble_potential, potential_a, potential_b
from switchpot.navigation.results import NavigationResult, Segment
from switchpot.navigation.settings import NavigationSettings
from switchpot.navigation.vehicle import PlanarVehicle, planar_vehicle

__all__ = [
    "UNICYCLE_CONTROL_TABLE_3_1",
    "BubbleControlParameters",
    "BubbleController",
    "Certificate",
    "Feasibility",
    "NavigationError",
    "NavigationResult",
    "NavigationSettings",
    "Navigator",
    "PlanarVehicle",
    "Segment",
    "bubble_chi_m",
    "bubble_controller",
    "bubble_damping",
    "bubble_potential",
    "plan_route",
    "planar_vehicle",
    "potential_a",
    "potential_b",
]
