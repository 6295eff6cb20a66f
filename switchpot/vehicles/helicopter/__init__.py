"""The hover-mode helicopter's wing (Ch. 5, SPEC section 8): hover trim, two-time-scale control
on SO(3), 3-D bubble paths and their certificate.

Everything runs on the compiled model (``switchpot.codegen.compile(models.get("helicopter"))``).
One module per role, each importing only those listed before it:

* :mod:`.trim` -- the steady hover ``R f_b + m g e3 = 0``, ``tau_b = 0`` (:func:`hover_trim`);
* :mod:`.gains` -- :class:`HeliControlParameters` (Table 5.1) and the bounds (5.25), (5.42),
  (5.45);
* :mod:`.sampling` -- App. B: the rates of Lemmas B.2-B.5, (B.31), (B.38) and the sample times
  ``(dTl, dTh)`` they cover (:func:`appendix_b`, :class:`SampleTimeBounds`);
* :mod:`.rotations` -- the map-to-NED map and the SO(3) helpers (numpy and CasADi SX);
* :mod:`.control` -- :class:`HelicopterController`: the LLC (5.12), the HLC (5.20)-(5.38) and
  their compiled closed loops, continuous and sampled (Sec. 5.4.3);
* :mod:`.simulation` -- :func:`simulate_attitude` and the flight loop with its switching
  decision, and their results :class:`AttitudeRun`, :class:`HeliRun`;
* :mod:`.flight` -- paths (Alg. 1.2.1 shrunk and densified, Sec. 5.4.1), :func:`fly_bubble`,
  :func:`fly_path`, the ``heli-path`` problem and :class:`HeliPathSettings`;
* :func:`certificate` (its own module) -- what a flight shows, as a JSON-able dict.

Above them, and not imported here: :mod:`.plots` (figures, matplotlib) and :mod:`.jobs` (the
built-in scenarios ``heli-bubble``, ``heli-path`` and files of kind ``helicopter``, which write
figures and ``summary.json``).
"""

from switchpot.errors import TrimError
from switchpot.vehicles.helicopter.certificate import certificate
from switchpot.vehicles.helicopter.control import (
    MONITOR_NAMES,
    HelicopterController,
    controller_for,
)
from switchpot.vehicles.helicopter.flight import (
    HeliPath,
    HeliPathSettings,
    default_path_problem,
    fly_bubble,
    fly_path,
    plan_heli_path,
)
from switchpot.vehicles.helicopter.gains import (
    HeliControlParameters,
    kt_lower_bound,
    kt_upper_bound,
    normalised_potential,
    tilt_limit,
)
from switchpot.vehicles.helicopter.rotations import (
    MAP_TO_NED,
    heading_of,
    rotation_angle,
    s_delta,
    vr_of,
)
from switchpot.vehicles.helicopter.sampling import SampleTimeBounds, appendix_b
from switchpot.vehicles.helicopter.simulation import AttitudeRun, HeliRun, simulate_attitude
from switchpot.vehicles.helicopter.trim import HoverTrim, hover_trim

__all__ = [
    "MAP_TO_NED",
    "MONITOR_NAMES",
    "AttitudeRun",
    "HeliControlParameters",
    "HeliPath",
    "HeliPathSettings",
    "HeliRun",
    "HelicopterController",
    "HoverTrim",
    "SampleTimeBounds",
    "TrimError",
    "appendix_b",
    "certificate",
    "controller_for",
    "default_path_problem",
    "fly_bubble",
    "fly_path",
    "heading_of",
    "hover_trim",
    "kt_lower_bound",
    "kt_upper_bound",
    "normalised_potential",
    "plan_heli_path",
    "rotation_angle",
    "s_delta",
    "simulate_attitude",
    "tilt_limit",
    "vr_of",
]
