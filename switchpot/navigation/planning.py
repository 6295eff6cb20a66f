"""Alg. 1.2.1 for the robot's bubbles: the plan a navigation run follows.

:func:`plan_route` checks that the start and the goal have the clearance the robot's bubbles need
(:func:`_not_free` says why not, in the words of what is wrong there), then plans for the robot's
disc or for the largest of its bubble sizes that has a path. Apart from
:mod:`~switchpot.navigation.navigator` (the switching loop, which plans once before a run)
because it is the one place where the navigator calls the planner, with errors of its own.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from switchpot.errors import (
    GoalInsideObstacleError,
    NavigationError,
    NoPathError,
    StartInsideObstacleError,
)
from switchpot.geometry import Scene
from switchpot.navigation.bubbles import min_bubble_radius
from switchpot.navigation.parameters import BubbleControlParameters
from switchpot.navigation.settings import NavigationSettings
from switchpot.planner import BubbleChain, plan_bubbles

__all__ = ["NavigationError", "plan_route"]


def plan_route(
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    parameters: BubbleControlParameters,
    settings: NavigationSettings,
    *,
    radii: Sequence[float],
) -> BubbleChain:
    """Alg. 1.2.1 from ``start`` to ``goal`` for the robot's bubble (radius ``Ro``; with
    ``bubble_size="adaptive"`` the largest of its sizes that has a path, down to the smallest
    bubble's radius) or its disc (``Ri``), as ``settings.plan_for`` says.

    Parameters
    ----------
    scene : Scene
    start, goal : array_like
        ``[x, y, ...]`` [m]; only the position is used.
    parameters : BubbleControlParameters
    settings : NavigationSettings
    radii : sequence of float
        The travelling bubbles' free radii, largest first
        (:func:`~switchpot.navigation.bubbles.bubble_radii`) [m].

    Returns
    -------
    BubbleChain

    Raises
    ------
    NavigationError
        The start or the goal lacks the clearance the robot's bubble needs.
    NoPathError
        No chain of the smallest bubble joins them.
    """
    adaptive = settings.bubble_size == "adaptive"
    p = parameters
    smallest = min_bubble_radius(parameters, radii)
    for label, point in (("start", start), ("goal", goal)):
        xy = np.asarray(point, dtype=float)[:2]
        clearance = float(scene.clearance(xy[None, :])[0])
        if adaptive:
            needed = smallest
            if label == "goal":
                # the final bubble (free radius delta Ri) is centred on the goal and is not
                # searched for: it must be free there, and it can be larger than the
                # smallest adaptive bubble
                needed = max(needed, p.Ri + p.R_last)
            what = (
                "the radius of the final bubble ((1 + delta) Ri) centred on it; lower delta"
                if needed > smallest
                else "the radius of the robot's smallest adaptive bubble (Ri + "
                "bubble_min_fraction (Ro - Ri)); lower bubble_min_fraction"
            )
        else:
            needed = p.Ro
            what = "Ro, the radius of the robot's bubble (sigma_o Ri); lower sigma_o"
        if clearance < needed:
            raise NavigationError(
                _not_free(label, xy, clearance, needed, p.Ri, what, scene)
            )
    ends = np.asarray(start)[:2], np.asarray(goal)[:2]
    if settings.plan_for == "robot":
        return plan_bubbles(scene, *ends, parameters.Ri, delta_offset=0.1)
    # bubble centres need clearance >= the bubble radius, exactly what the robot's bubble
    # needs. Adaptive: the largest size with a path, Ro first (the fixed navigator's own
    # plan), so the route keeps to wide passages where there are some and uses narrow ones
    # only where it must (a plan for the smallest size alone took the default maze through
    # narrower passages: 291 s instead of 237 s). Planning costs ~1 ms a size.
    sizes = [parameters.Ro] + [parameters.Ri + R for R in radii[1:]]
    for radius in sizes[:-1]:
        try:
            return plan_bubbles(scene, *ends, radius, delta_offset=0.0)
        except (NoPathError, StartInsideObstacleError, GoalInsideObstacleError):
            continue  # a smaller bubble may pass (or fit at the start / goal)
    try:
        return plan_bubbles(scene, *ends, sizes[-1], delta_offset=0.0)
    except NoPathError as exc:
        # the planner's advice names its own knobs (samples, delta_offset), which a
        # navigation scenario does not have: say what this navigator can change
        fix = (
            "lower bubble_min_fraction under [simulation]"
            if adaptive
            else 'set bubble_size = "adaptive" under [simulation] (smaller bubbles in narrow '
            "passages)"
        )
        raise NoPathError(
            f"no path: no chain of bubbles of radius {sizes[-1]:.3g} m (the robot's "
            f"{'smallest adaptive ' if adaptive else ''}bubble) joins the start "
            f"({ends[0][0]:.3g}, {ends[0][1]:.3g}) and the goal ({ends[1][0]:.3g}, "
            f"{ends[1][1]:.3g}): a passage on every route is narrower than "
            f"{2 * sizes[-1]:.3g} m, or one of them is walled in. Widen the passages, move "
            f"the start or the goal, or {fix}."
        ) from exc


def _not_free(
    label: str, xy: np.ndarray, clearance: float, needed: float, Ri: float, what: str, scene: Scene
) -> str:
    """Why a start or goal cannot be used, in the words of what is wrong there: outside the map,
    inside an obstacle, closer to one than the robot's radius, or too close for the bubble the
    controller needs (and only then the setting that can change it)."""
    where = f"the {label} ({xy[0]:.3g}, {xy[1]:.3g})"
    if scene.bounds is not None:
        lo, hi = (np.asarray(b, dtype=float)[:2] for b in scene.bounds)
        if np.any(xy < lo) or np.any(xy > hi):
            return (
                f"{where} lies outside the map's bounds ({lo[0]:.3g}, {lo[1]:.3g}) to "
                f"({hi[0]:.3g}, {hi[1]:.3g}); put the {label} inside them."
            )
    if clearance <= 0.0:
        return f"{where} lies inside an obstacle (clearance {clearance:.3g} m); move it out."
    if clearance < Ri:
        return (
            f"{where} has clearance {clearance:.3g} m, less than the robot's radius Ri = "
            f"{Ri:.3g} m: the robot would overlap an obstacle; move the {label} further away."
        )
    fix = what.rsplit("; ", 1)
    return (
        f"{where} has clearance {clearance:.3g} m < {needed:.3g} m, {fix[0]}; move the {label} "
        f"further from every obstacle or {fix[1]}."
    )
