"""The unicycle's wing (dissertation Ch. 3): its switched bounded potentials, the switching
navigation of Alg. 3.5.1, the kinematic unicycle and the Sec. 3.6 experiment.

Modules
-------
* :mod:`.gains` - the control entries of Table 3.1 (:class:`UnicycleControlParameters`), ``chi_m``
  of controllers A and B (Fig. 3.2), the kinematic speed suprema (Table 3.2) and gains (3.29),
  and :func:`default_unicycle`, the compiled unicycle every default uses;
* :mod:`.potentials` - the bubble potentials A (3.15) and B (3.19), in Cartesian and polar bubble
  coordinates, with gradients finite at the bubble centre;
* :mod:`.control` - controllers A and B (:class:`UnicycleController`) on the general law of
  :mod:`switchpot.control`, and the kinematic law (3.26) with potential A or B;
* :mod:`~switchpot.navigation.settings` - :class:`NavigationSettings`;
* :mod:`~switchpot.navigation.bubbles` - ``FindFreeBubble`` (fixed and adaptive sizes), the
  adaptive bubble radii and the gain ``CheckDynamicFeasibility`` certifies, as functions;
* :mod:`~switchpot.navigation.planning` - the plan (Alg. 1.2.1) for the robot's bubbles,
  :class:`NavigationError`;
* :mod:`.navigation` - :class:`UnicycleNavigator`, the switching loop;
* :mod:`~switchpot.navigation.certificate`, :mod:`~switchpot.navigation.results` -
  :class:`Certificate`, :class:`NavigationResult` and its :class:`Segment`\\ s;
* :mod:`.kinematic` - the kinematic unicycle switched on geometric feasibility (end of
  Sec. 3.5.1);
* :mod:`.experiment` - the Sec. 3.6 experiment loop (range sensors, the physical robot, faults,
  several robots, their certificates), a package with its own face;
* :mod:`.plots`, :mod:`.experiment_plots` - the figures; :mod:`.jobs` - the built-in runs that
  draw and write files.

This face re-exports the public names of the library modules (not of :mod:`.experiment`, which
is imported by name, nor of the plots and jobs, which load matplotlib: a controller never
imports its plots).
"""

from switchpot.navigation.bubbles import (
    bubble_radii,
    certified_gain,
    find_free_bubble,
    find_sized_bubble,
    largest_free_radius,
    min_bubble_radius,
    step_limit,
)
from switchpot.navigation.certificate import (
    Certificate,
)
from switchpot.navigation.planning import (
    NavigationError,
    plan_route,
)
from switchpot.navigation.results import (
    NavigationResult,
    Segment,
)
from switchpot.navigation.settings import (
    MAX_BUBBLE_LEVELS,
    MAX_SAMPLES,
    MAX_STEPS,
    NavigationSettings,
)
from switchpot.vehicles.unicycle.control import (
    UnicycleController,
    unicycle_bubble_potential,
    unicycle_controller,
    unicycle_damping,
    unicycle_kinematic_law,
)
from switchpot.vehicles.unicycle.gains import (
    UNICYCLE_CONTROL_TABLE_3_1,
    SpeedSuprema,
    UnicycleControlParameters,
    default_unicycle,
    kinematic_gains,
    unicycle_chi_m,
    unicycle_speed_suprema,
)
from switchpot.vehicles.unicycle.kinematic import (
    KinematicCertificate,
    KinematicNavigator,
    KinematicResult,
    KinematicSettings,
    kinematic_problem,
)
from switchpot.vehicles.unicycle.navigation import (
    Feasibility,
    UnicycleNavigator,
)
from switchpot.vehicles.unicycle.potentials import (
    POTENTIAL_KINDS,
    bubble_cartesian_from_polar,
    polar_null_space,
    polar_reduced_gradient,
    potential_a,
    potential_b,
    unicycle_potential,
    unicycle_potential_cartesian,
    unicycle_reduced_gradient,
)

__all__ = [
    "Certificate",
    "Feasibility",
    "KinematicCertificate",
    "KinematicNavigator",
    "KinematicResult",
    "KinematicSettings",
    "MAX_BUBBLE_LEVELS",
    "MAX_SAMPLES",
    "MAX_STEPS",
    "NavigationError",
    "NavigationResult",
    "NavigationSettings",
    "POTENTIAL_KINDS",
    "Segment",
    "SpeedSuprema",
    "UNICYCLE_CONTROL_TABLE_3_1",
    "UnicycleControlParameters",
    "UnicycleController",
    "UnicycleNavigator",
    "bubble_cartesian_from_polar",
    "bubble_radii",
    "certified_gain",
    "default_unicycle",
    "find_free_bubble",
    "find_sized_bubble",
    "kinematic_gains",
    "kinematic_problem",
    "largest_free_radius",
    "min_bubble_radius",
    "plan_route",
    "polar_null_space",
    "polar_reduced_gradient",
    "potential_a",
    "potential_b",
    "step_limit",
    "unicycle_bubble_potential",
    "unicycle_chi_m",
    "unicycle_controller",
    "unicycle_damping",
    "unicycle_kinematic_law",
    "unicycle_potential",
    "unicycle_potential_cartesian",
    "unicycle_reduced_gradient",
    "unicycle_speed_suprema",
]
