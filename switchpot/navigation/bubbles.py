"""The bubble procedures of Alg. 3.5.1 as functions: ``FindFreeBubble`` (fixed and adaptive
sizes), the adaptive bubble radii and their step limits, and the gain ``CheckDynamicFeasibility``
certifies.

Apart from :mod:`~switchpot.navigation.navigator` (the switching loop) because they depend
only on the scene, the bubble sizes and the sampling settings, not on a run: they can be used and
tested without a navigator. :class:`~switchpot.navigation.navigator.Navigator`'s
methods of the same names call them with its parameters and settings.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from switchpot.bounds import gain_interval, gain_interval_ends
from switchpot.geometry import Scene
from switchpot.navigation import native
from switchpot.navigation.parameters import BubbleControlParameters
from switchpot.navigation.settings import NavigationSettings

__all__ = [
    "bubble_radii",
    "certified_gain",
    "find_free_bubble",
    "find_sized_bubble",
    "largest_free_radius",
    "min_bubble_radius",
    "step_limit",
]


# -- bubble sizes -----------------------------------------------------------------------------
def bubble_radii(
    parameters: BubbleControlParameters, settings: NavigationSettings
) -> tuple[float, ...]:
    """Free radii ``R_k`` (robot-centre radii, workspace radius ``Ri + R_k``) a travelling bubble
    may have, largest first: ``(R,)`` with ``bubble_size="fixed"`` (or one level), else
    ``bubble_levels`` radii equally spaced from ``bubble_min_fraction R`` to ``R = Ro - Ri``.

    Parameters
    ----------
    parameters : BubbleControlParameters
    settings : NavigationSettings

    Returns
    -------
    tuple of float
        [m].
    """
    p, s = parameters, settings
    if s.bubble_size == "fixed" or s.bubble_levels == 1:
        return (p.R,)
    n, f = s.bubble_levels, s.bubble_min_fraction
    # the top level is R itself, not R (f + (1 - f)): chi_m is cached by the exact radius
    # and the full bubble must share it (and its step xi_m) with the fixed navigator
    lower = [p.R * (f + (1.0 - f) * k / (n - 1)) for k in range(n - 2, -1, -1)]
    return tuple(dict.fromkeys([p.R, *lower]))  # f = 1 collapses the levels into one


def step_limit(parameters: BubbleControlParameters, R: float) -> float:
    """Largest step of a new bubble's centre from the robot for a bubble of free radius
    ``R``: ``xi_m R / (Ro - Ri) = sigma_s R`` [m].

    ``xi_m = sigma_s (sigma_o - 1) Ri`` is ``sigma_s`` times the full bubble's free radius;
    keeping the same *fraction* in a smaller bubble starts the robot at ``eps <= sigma_s``
    in every bubble, whatever its size, so the containment margin ``1 - U_Sigma(q0)`` of
    (2.24) and (2.46) is the same as in the full bubble. A step fixed in metres would put
    the robot outside a bubble smaller than ``xi_m``.

    Parameters
    ----------
    parameters : BubbleControlParameters
    R : float
        Free radius of the bubble [m].

    Returns
    -------
    float
        [m].
    """
    return parameters.xi_m * (float(R) / parameters.R)


def min_bubble_radius(parameters: BubbleControlParameters, radii: Sequence[float]) -> float:
    """Workspace radius of the smallest travelling bubble, ``Ri + min R_k`` [m] (``Ro`` with a
    single size, as with ``bubble_size="fixed"``): the clearance the start, the goal and every
    bubble of a ``plan_for="bubble"`` plan need.

    Parameters
    ----------
    parameters : BubbleControlParameters
    radii : sequence of float
        Free radii, largest first (:func:`bubble_radii`) [m].

    Returns
    -------
    float
        [m].
    """
    if len(radii) == 1:  # "fixed", or a single adaptive size: exactly Ro
        return parameters.Ro
    return parameters.Ri + radii[-1]


def largest_free_radius(
    scene: Scene, centre: ArrayLike, *, Ri: float, radii: Sequence[float]
) -> float | None:
    """The largest of ``radii`` whose bubble centred at ``centre`` is free (``None`` if none is).

    Parameters
    ----------
    scene : Scene
    centre : array_like, shape (2,)
        [m].
    Ri : float
        Robot radius [m] (the bubble of free radius ``R`` has workspace radius ``Ri + R``).
    radii : sequence of float
        Free radii, largest first (:func:`bubble_radii`) [m].

    Returns
    -------
    float or None
        Free radius ``R`` [m].
    """
    for R in radii:
        if scene.bubble_is_free(np.asarray(centre, dtype=float), Ri + R):
            return R
    return None


# -- FindFreeBubble ---------------------------------------------------------------------------
def find_free_bubble(
    scene: Scene,
    position: ArrayLike,
    target: ArrayLike,
    *,
    radius: float,
    step: float,
    directions: int,
    radial_steps: int,
) -> np.ndarray | None:
    """``FindFreeBubble``: the free bubble centre within ``step`` of ``position`` closest to
    ``target`` (``None`` if no sampled centre is free).

    The straight step towards the target (the target itself when it is in reach) when its bubble
    is free, else the free centre closest to the target among ``directions x radial_steps``
    samples of the disc of radius ``step`` around ``position``.

    Parameters
    ----------
    scene : Scene
        Obstacles the bubble must not intersect.
    position : array_like, shape (2,)
        Robot centre [m].
    target : array_like, shape (2,)
        Target bubble centre [m].
    radius : float
        Workspace radius of the bubble, ``Ro`` [m].
    step : float
        Largest move of the centre, ``xi_m`` [m].
    directions, radial_steps : int
        Samples of the direction ``beta`` and of the step length ``xi in (0, step]``.

    Returns
    -------
    numpy.ndarray or None
        Shape ``(2,)``.

    Notes
    -----
    For a small 2-D scene this runs in compiled C (:mod:`~switchpot.navigation.native`), with
    the same result to the bit; :func:`_find_free_bubble_python` is the reference.
    """
    compiled = native.kernel(scene)
    if compiled is not None:
        found = compiled.find_free(position, target, radius, step, directions, radial_steps)
        if found is not NotImplemented:
            return found  # type: ignore[return-value]
    return _find_free_bubble_python(
        scene,
        position,
        target,
        radius=radius,
        step=step,
        directions=directions,
        radial_steps=radial_steps,
    )


def _find_free_bubble_python(
    scene: Scene,
    position: ArrayLike,
    target: ArrayLike,
    *,
    radius: float,
    step: float,
    directions: int,
    radial_steps: int,
) -> np.ndarray | None:
    """:func:`find_free_bubble` in NumPy: the reference of the compiled search, and the search
    of 3-D, large or KD-tree scenes and of a run without native code."""
    r = np.asarray(position, dtype=float)
    g = np.asarray(target, dtype=float)
    gap = g - r
    distance = float(np.hypot(*gap))
    if distance <= step:
        straight = g.copy()  # the target itself is reachable: exact, so BNext.rG = rg/G
    else:
        straight = r + gap * (step / distance)
    if scene.bubble_is_free(straight, radius):
        return straight
    xi = np.linspace(0.0, step, radial_steps + 1)
    beta = np.linspace(-np.pi, np.pi, directions, endpoint=False)
    heading = math.atan2(gap[1], gap[0])
    offsets = np.stack(
        [
            np.outer(xi, np.cos(beta + heading)).ravel(),
            np.outer(xi, np.sin(beta + heading)).ravel(),
        ],
        axis=1,
    )
    centres = r + offsets
    free = scene.bubbles_are_free(centres, np.full(len(centres), radius))
    if not free.any():
        return None
    centres = centres[free]
    return centres[np.argmin(np.linalg.norm(centres - g, axis=1))]


def find_sized_bubble(
    scene: Scene,
    position: ArrayLike,
    target: ArrayLike,
    *,
    Ri: float,
    radii: Sequence[float],
    steps: Sequence[float],
    directions: int,
    radial_steps: int,
    preference: float,
) -> tuple[np.ndarray, float] | None:
    """Adaptive ``FindFreeBubble``: a free centre and its free radius ``R``.

    For each size ``R_k`` of ``radii`` the candidates are the straight step and the
    ``directions x radial_steps`` grid within that size's step limit (``steps``, see
    :func:`step_limit`), free for that size. The target itself, when a size is free there and
    in reach, is taken at the largest such size (that is how the goal bubble is recognised).
    Otherwise the largest size whose best centre brings the robot at least ``preference`` of
    the way that the best centre of any size does is taken, at its centre closest to the target,
    with the largest radius free there (larger bubbles allow larger gains and steps, but one that
    cannot enter a narrow passage must not hold the robot at its entrance). Sizes are searched
    largest first and the search stops as soon as the smaller ones (whose steps are shorter)
    cannot change the choice.

    Parameters
    ----------
    scene : Scene
        Obstacles the bubble must not intersect.
    position : array_like, shape (2,)
        Robot centre [m].
    target : array_like, shape (2,)
        Target bubble centre [m].
    Ri : float
        Robot radius [m].
    radii : sequence of float
        Free radii ``R_k``, largest first (:func:`bubble_radii`) [m].
    steps : sequence of float
        Their step limits, same length [m].
    directions, radial_steps : int
        As in :func:`find_free_bubble`.
    preference : float
        ``NavigationSettings.bubble_preference``, in ``[0, 1]``.

    Returns
    -------
    tuple of (numpy.ndarray, float) or None
        The centre, shape ``(2,)``, and the free radius ``R`` [m] (workspace radius
        ``Ri + R``: the bubble with that radius is obstacle-free), or ``None`` when no
        sampled centre is free for any size.

    Notes
    -----
    For a small 2-D scene this runs in compiled C (:mod:`~switchpot.navigation.native`), with
    the same result to the bit; :func:`_find_sized_bubble_python` is the reference.
    """
    compiled = native.kernel(scene)
    if compiled is not None:
        found = compiled.find_sized(
            position, target, Ri, radii, steps, directions, radial_steps, preference,
            _grid(directions, radial_steps)[0],
        )
        if found is not NotImplemented:
            return found  # type: ignore[return-value]
    return _find_sized_bubble_python(
        scene,
        position,
        target,
        Ri=Ri,
        radii=radii,
        steps=steps,
        directions=directions,
        radial_steps=radial_steps,
        preference=preference,
    )


def _find_sized_bubble_python(
    scene: Scene,
    position: ArrayLike,
    target: ArrayLike,
    *,
    Ri: float,
    radii: Sequence[float],
    steps: Sequence[float],
    directions: int,
    radial_steps: int,
    preference: float,
) -> tuple[np.ndarray, float] | None:
    """:func:`find_sized_bubble` in NumPy: the reference of the compiled search, and the
    search of 3-D, large or KD-tree scenes and of a run without native code."""
    r = np.asarray(position, dtype=float)
    g = np.asarray(target, dtype=float)
    gap = g - r
    distance = float(np.hypot(*gap))

    def straight(xi: float) -> np.ndarray:
        # the target itself when in reach: exact, so decide() recognises the goal bubble
        return g.copy() if distance <= xi else r + gap * (xi / distance)

    # the largest bubble's straight step makes the most progress any size can (the smaller
    # ones have shorter steps): take it when free, as the fixed navigator does
    first = straight(steps[0])
    if scene.bubble_is_free(first, Ri + radii[0]):
        return first, radii[0]
    if distance <= steps[0]:
        # the target itself at the largest size free there and in reach: reaching it is
        # what recognises the goal bubble (controller A then pulls the robot to a point,
        # where B only pulls it to its bubble's Y axis)
        room = float(scene.clearance(g[None, :])[0])
        for R, xi in zip(radii, steps, strict=True):
            if distance <= xi and room >= Ri + R:
                return g.copy(), R
    fractions, beta = _grid(directions, radial_steps)
    beta = beta + math.atan2(gap[1], gap[0])
    unit = np.stack(
        [np.outer(fractions, np.cos(beta)).ravel(), np.outer(fractions, np.sin(beta)).ravel()],
        axis=1,
    )
    # per size: (progress towards the target, centre, its clearance) of its best centre
    best: list[tuple[float, np.ndarray | None, float]] = []
    # the candidates of one size: its straight step, then the grid; the first size's alone
    # (most searches end there), the others' all in one clearance query when it does not
    # (each point's clearance is its own: the same doubles as one query per size)
    per_size = len(unit) + 1
    candidates: np.ndarray | None = None
    rooms: np.ndarray | None = None
    for k, (R, xi) in enumerate(zip(radii, steps, strict=True)):
        if k == 0:
            centres = np.vstack([straight(xi)[None, :], r + xi * unit])
            room = scene.clearance(centres)
        else:
            if candidates is None:
                rest = steps[1:]
                candidates = np.empty((len(rest), per_size, 2))
                for j, step in enumerate(rest):
                    candidates[j, 0] = straight(step)
                    candidates[j, 1:] = r + step * unit
                rooms = scene.clearance(candidates.reshape(-1, 2)).reshape(len(rest), per_size)
            centres, room = candidates[k - 1], rooms[k - 1]  # type: ignore[index]
        free = room >= Ri + R
        if free.any():
            d = np.linalg.norm(centres[free] - g, axis=1)
            i = int(np.argmin(d))
            best.append((distance - float(d[i]), centres[free][i], float(room[free][i])))
        else:
            best.append((-np.inf, None, 0.0))
        # the sizes left can make at most their (shorter) step of progress; after the
        # smallest size nothing is left and the choice is made
        rest = min(steps[k + 1], distance) if k + 1 < len(radii) else -np.inf
        chosen = _preferred([b[0] for b in best], rest, preference)
        if chosen is not None:
            break
    assert chosen is not None
    _, centre, room = best[chosen]
    if centre is None:
        return None
    # the largest size free at that centre (each larger size's step limit is longer)
    size = next(R for R in radii[: chosen + 1] if room >= Ri + R)
    return centre.copy(), size


@functools.lru_cache(maxsize=16)
def _grid(directions: int, radial_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The step fractions ``linspace(0, 1, radial_steps + 1)`` and the directions
    ``linspace(-pi, pi, directions, endpoint=False)`` of the sized search (read-only: shared by
    every search with these sample counts)."""
    fractions = np.linspace(0.0, 1.0, radial_steps + 1)
    beta = np.linspace(-np.pi, np.pi, directions, endpoint=False)
    for a in (fractions, beta):
        a.setflags(write=False)
    return fractions, beta


def _preferred(progress: list[float], rest: float, preference: float) -> int | None:
    """Which of the sizes searched so far (``progress`` of each one's best centre, largest
    size first) to take, or ``None`` while the sizes not yet searched (progress at most
    ``rest``) could still change the choice.

    The choice is the first size whose progress is at least ``threshold(best)``, with
    ``threshold(b) = b - (1 - preference) max(b, 0)`` ("at least that fraction of the best
    progress"; when nothing gets closer only the best will do) and ``best`` the largest progress
    of all sizes. ``threshold`` grows with ``best``, and ``best`` lies between ``max(progress)``
    and ``max(max(progress), rest)``: a size that passes the upper threshold, preceded only by
    sizes that fail the lower one, is the choice whatever the rest holds.
    """
    f = preference
    known = max(progress)

    def threshold(b: float) -> float:
        return b - (1.0 - f) * max(b, 0.0)

    if known == -np.inf and rest == -np.inf:
        return 0  # no size has a free centre: the caller reports None
    high, low = threshold(max(known, rest)), threshold(known)
    for i, value in enumerate(progress):
        if value >= high:
            return i
        if value >= low:
            return None  # passes or fails depending on the sizes not yet searched
    return None


# -- CheckDynamicFeasibility ------------------------------------------------------------------
def certified_gain(
    U_sigma0: float,
    U_KE0: float,
    parameters: BubbleControlParameters,
    *,
    B_norm: float,
    chi_m: float,
    kp_fraction: float,
    margin: float = 0.0,
) -> float | None:
    """``CheckDynamicFeasibility``'s verdict: a certified ``Kp`` for a state with bounded
    potential ``U_sigma0`` and kinetic energy ``U_KE0`` in a bubble, or ``None`` when (2.24),
    (2.34) or (2.46) fails (:func:`switchpot.bounds.gain_interval`).

    Parameters
    ----------
    U_sigma0 : float
        ``U_Sigma(q0)`` of the controller's potential in the bubble.
    U_KE0 : float
        ``U_KE(nu0)`` [J].
    parameters : BubbleControlParameters
        Uses ``U_KE_max`` and ``tau_max``.
    B_norm : float
        ``|B|_m``.
    chi_m : float
        (2.45) of the controller in a bubble of that free radius.
    kp_fraction : float
        Where in the interval to pick (``NavigationSettings.kp_fraction``).
    margin : float, optional
        Test the state as if its ``U_Sigma(q0)`` were ``margin`` higher; 0 is exactly (2.24),
        (2.34), (2.46).

    Returns
    -------
    float or None
        ``Kp`` [J].
    """
    p = parameters
    # gain_interval's ends and verdict without building its explanation (a few formatted
    # numbers, a tenth of a decision): the same doubles, the same gain
    ends = {"U_KE_max": p.U_KE_max, "tau_max": p.tau_max, "B_norm": B_norm, "chi_m": chi_m}
    lower, upper_kinetic, upper_torque = gain_interval_ends(U_sigma0 + margin, U_KE0, **ends)
    if not (lower < upper_kinetic and lower < upper_torque):
        return None
    if not 0 < kp_fraction < 1:  # what GainInterval.pick raises
        return gain_interval(U_sigma0 + margin, U_KE0, **ends).pick(kp_fraction)
    upper = min(upper_kinetic, upper_torque)
    return lower + kp_fraction * (upper - lower)
