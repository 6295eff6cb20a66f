"""The tricycle's wing (dissertation Sec. 2.2.1): navigated by the switched potentials of
:mod:`switchpot.navigation` like the unicycle, with its own control entries.

The tricycle is steered: its heading turns only while it rolls (``thetadot = v tan(beta) / l``),
so it cannot turn in place. Seen from its steered wheel's contact point ``S`` (a wheelbase ``l``
ahead of the rear axle) with the steered heading ``theta + beta``, it moves as a unicycle does:
``S`` rolls along the steered heading, and the steering turns that heading with the tricycle at
rest. So the potentials hold ``S`` in the bubbles (the disc of radius ``Ri`` is centred there)
and turn the steered heading; a barrier keeps ``|beta| < 1.3 rad`` for the whole run, free within
60 % of it, controller A faces the goal (it drives forward into it: reversing, the steering
jack-knifes) and controller B's heading term is smooth (the kink of (3.19) at ``+-pi``, which a
reversing tricycle crosses, made ``V`` jump within a bubble). What the pose cannot do: at the
goal the steering can turn the steered wheel by at most its range, so the goal heading is
*reported*, not required (``goal_heading = "reported"``): no smooth feedback stabilises a car
to a pose.

The control entries differ from the unicycle's Table 3.1 in the damping only: the steering's
inertia (its servo's, ``Js``) is a twentieth of the unicycle's ``min(m, Iz)``, and ``chi_m``
(2.45) grows with ``alpha_hat_m / sqrt(mu)``; with Table 3.1's ``alpha_hat_m = 10`` it is 4-5
times the unicycle's and the certified gains (hence the speeds) are as many times smaller.
``alpha_hat_m = 2`` gives the tricycle ``chi_m`` of 23-30, like the unicycle's 25-31. The floor
of the schedules, 0.2 (a tenth of the bound; the unicycle's is a hundredth), was chosen on
random rooms (``switchpot sweep random:40 --seed 7 --vehicle tricycle``): 0.02 left the
tricycle circling the goal, lightly damped, in most rooms; 0.2 reaches it in 35 of the 36 rooms
with a path, and crosses the maze. ``switchpot sweep random:200 --seed 2005``: 184 of the 186
rooms with a path for the tricycle, 190 of 192 for the unicycle, every bound held in all.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from switchpot.models.tricycle import TRICYCLE_DEFAULT
from switchpot.navigation.parameters import BubbleControlParameters
from switchpot.navigation.settings import NavigationSettings
from switchpot.navigation.vehicle import NavigationProfile, PlanarVehicle, planar_vehicle

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "TRICYCLE_CONTROL",
    "TRICYCLE_LAYOUT",
    "TRICYCLE_PROFILE",
    "TRICYCLE_SETTINGS",
    "default_tricycle",
    "tricycle_vehicle",
]

#: The tricycle's control entries: Table 3.1 with the damping scaled to its steering (see the
#: module docstring) and its radius.
TRICYCLE_CONTROL = BubbleControlParameters(
    Ri=TRICYCLE_DEFAULT.Ri,
    alpha_hat_A=(0.2, 1.8, 50.0),
    alpha_hat_m_A=2.0,
    alpha_hat_B=(0.2, 1.8, 100.0),
    alpha_hat_m_B=2.0,
)

#: The navigation settings: the goal heading is reported, not required.
TRICYCLE_SETTINGS = NavigationSettings(goal_heading="reported")

#: How the tricycle is seen by the navigator: its steered wheel (``offset = l``), the steering
#: kept within 1.3 rad (74 deg, ``tan(beta)`` is singular at 90 deg), free within 60 % of it.
TRICYCLE_LAYOUT: dict[str, object] = {"offset": "l", "spread": {"beta": 1.3}, "free": 0.6}

#: The tricycle's navigation defaults (what ``[vehicle] model = "tricycle"`` starts from).
TRICYCLE_PROFILE = NavigationProfile(
    TRICYCLE_CONTROL,
    TRICYCLE_SETTINGS,
    TRICYCLE_LAYOUT,
    "the back-driven tricycle (Sec. 2.2.1), held at its steered wheel; heading reported",
)


@functools.cache
def default_tricycle() -> CompiledModel:
    """The default tricycle (:data:`switchpot.models.tricycle.TRICYCLE_DEFAULT`), compiled once
    per process (and read from the model cache)."""
    from switchpot import codegen, models

    return codegen.compile(models.get("tricycle"))


def tricycle_vehicle(model: CompiledModel | None = None) -> PlanarVehicle:
    """The tricycle as the navigator sees it (:data:`TRICYCLE_LAYOUT`).

    Parameters
    ----------
    model : CompiledModel, optional
        A compiled tricycle; default :func:`default_tricycle`.

    Returns
    -------
    PlanarVehicle
    """
    return planar_vehicle(default_tricycle() if model is None else model, **TRICYCLE_LAYOUT)
