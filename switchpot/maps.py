"""Ready-made scenes: the default maze, random circle and sphere fields, a terrain mesh.

Each generator returns a :class:`PlanningProblem` ``(scene, start, goal)`` (a named tuple, so
``scene, start, goal = default_maze()`` works). All lengths are metres.

The default maze
----------------
Fig. 3.6(a) of the dissertation (the unicycle simulation) survives only as its caption: "The
filled bubbles are obstacles, and the rings are the planned bubbles"; the coordinates are not in
the text. What the text does fix is the robot (Table 3.1: ``Ri = 0.203 m``, a fixed bubble of
``Ro = 2 Ri = 0.406 m`` that the switching logic of Sec. 3.5.1 moves along the plan) and the run
(Fig. 3.6(b): about 150 s at speeds near the kinetic-energy limit ``v <= 0.122 m/s``, i.e. a path
of roughly ten metres). :func:`default_maze` is therefore a design of ours in that spirit:

* a 6 m x 4 m room (the bounds are walls);
* two inner walls (segments) that force an S-shaped route: wall A at ``x = 2`` from the floor up
  to ``y = 2.8`` (gap of 1.2 m at the top), wall B at ``x = 4`` from ``y = 1.2`` to the ceiling
  (gap of 1.2 m at the bottom);
* five round obstacles (radii 0.25-0.35 m, like the filled discs of Fig. 3.6) in the three
  corridors, so the path also bends around them;
* start ``(0.8, 0.8)``, goal ``(5.2, 3.2)``; the planned chain (``robot_radius = Ri``) is about
  10 m long, about 19 bubbles, and turns by more than 30 degrees at six or more of them.

Every passage the route needs is about 1.0 m wide or more, wider than the ``2 Ro = 0.812 m`` that
the robot's fixed bubble needs, so a plan made with ``robot_radius = Ro`` exists too (plans exist
up to ``robot_radius = 0.45 m`` with the default ``delta_offset = 0.1``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from switchpot.errors import InvalidParameterError, shown
from switchpot.geometry import Scene

__all__ = [
    "MAZE_ROBOT_RADIUS",
    "PlanningProblem",
    "default_maze",
    "random_circles",
    "random_spheres",
    "terrain_mesh",
]

FloatArray = NDArray[np.float64]

#: Robot radius (m) the default maze is designed for (Table 3.1, ``Ri``).
MAZE_ROBOT_RADIUS = 0.203


class PlanningProblem(NamedTuple):
    """A scene with a start and a goal.

    Attributes
    ----------
    scene : Scene
    start, goal : ndarray, shape (d,)
        Points (m).
    """

    scene: Scene
    start: FloatArray
    goal: FloatArray


def default_maze() -> PlanningProblem:
    """The default 2-D maze for the unicycle (see the module docstring for its design).

    Returns
    -------
    PlanningProblem
        A 6 m x 4 m bounded scene with 2 wall segments and 5 circles, start ``(0.8, 0.8)``, goal
        ``(5.2, 3.2)``; designed for ``robot_radius = MAZE_ROBOT_RADIUS = 0.203 m`` and passable
        with ``robot_radius = 0.406 m`` (the robot's fixed bubble).
    """
    walls = np.array(
        [
            [[2.0, 0.0], [2.0, 2.8]],  # wall A: leave the first corridor over its top
            [[4.0, 1.2], [4.0, 4.0]],  # wall B: leave the second corridor under its bottom
        ]
    )
    circles = np.array(
        [
            # (x, y, r): each leaves a >= 0.9 m passage on the side the route takes
            [0.55, 2.0, 0.30],  # first corridor: the route passes on its right (1.15 m)
            [1.0, 3.6, 0.25],  # above wall A's tip: a 1.03 m passage between them
            [3.4, 2.1, 0.30],  # second corridor: the route passes on its left (1.1 m)
            [2.9, 0.35, 0.25],  # floor of the second corridor: bend over it to the low gap
            [5.35, 1.9, 0.35],  # third corridor: the route passes on its left (1.0 m)
        ]
    )
    scene = Scene(
        2,
        ball_centres=circles[:, :2],
        ball_radii=circles[:, 2],
        segments=walls,
        bounds=([0.0, 0.0], [6.0, 4.0]),
    )
    return PlanningProblem(scene, np.array([0.8, 0.8]), np.array([5.2, 3.2]))


def _check_common(n: int, size: float, coverage: float, robot_radius: float) -> None:
    if int(n) < 0:
        raise InvalidParameterError(f"n must be >= 0, got {shown(n)}.")
    if not (math.isfinite(size) and size > 0.0):
        raise InvalidParameterError(f"size must be finite and > 0 (m), got {shown(size)}.")
    if not (0.0 < coverage < 0.7):
        raise InvalidParameterError(
            f"coverage must lie in (0, 0.7), got {shown(coverage)}; denser fields "
            "leave no free space."
        )
    if not (math.isfinite(robot_radius) and robot_radius > 0.0):
        raise InvalidParameterError(f"robot_radius must be > 0 (m), got {shown(robot_radius)}.")


def _place_balls(
    rng: np.random.Generator,
    n: int,
    lo: FloatArray,
    hi: FloatArray,
    radii: FloatArray,
    keep_free: FloatArray,
    free_radius: float,
) -> FloatArray:
    """Uniform centres in ``[lo, hi]`` whose balls stay ``free_radius`` away from ``keep_free``."""
    d = lo.size
    centres = rng.uniform(lo, hi, size=(n, d))
    for _ in range(1000):
        dist = np.linalg.norm(centres[:, None, :] - keep_free[None], axis=2)
        bad = np.flatnonzero((dist < radii[:, None] + free_radius).any(axis=1))
        if bad.size == 0:
            return centres
        centres[bad] = rng.uniform(lo, hi, size=(bad.size, d))
    raise InvalidParameterError(
        "could not keep the start and goal free after 1000 redraws; lower coverage or "
        "free_radius, or enlarge size."
    )


def random_circles(
    n: int,
    size: float = 10.0,
    seed: int = 0,
    *,
    coverage: float = 0.2,
    robot_radius: float = MAZE_ROBOT_RADIUS,
    free_radius: float | None = None,
) -> PlanningProblem:
    """A square room strewn with random circles, start and goal in opposite corners.

    Parameters
    ----------
    n : int
        Number of circles.
    size : float, optional
        Side of the square room ``[0, size]^2`` (m); the bounds are walls.
    seed : int, optional
        Random seed; the same seed gives the same scene.
    coverage : float, optional
        Target fraction of the room's area covered by circles (ignoring overlaps); the mean
        radius is ``size * sqrt(coverage / (pi n))`` and radii are uniform in
        ``[0.5, 1.5]`` times it.
    robot_radius : float, optional
        Used for the placement of start and goal (m).
    free_radius : float, optional
        No circle comes closer than this (m) to the start or the goal; default
        ``3 * robot_radius``. Start and goal sit ``free_radius`` from the walls.

    Returns
    -------
    PlanningProblem
        ``start = (f, f)``, ``goal = (size - f, size - f)`` with ``f = free_radius``. Start and
        goal have clearance ``>= free_radius``; a path between them need not exist.
    """
    size = float(size)
    _check_common(n, size, coverage, robot_radius)
    f = 3.0 * robot_radius if free_radius is None else float(free_radius)
    if not (0.0 < f < size / 2):
        raise InvalidParameterError(f"free_radius must lie in (0, size/2), got {shown(f)}.")
    rng = np.random.default_rng(seed)
    n = int(n)
    start = np.array([f, f])
    goal = np.array([size - f, size - f])
    r_mean = size * math.sqrt(coverage / (math.pi * max(n, 1)))
    radii = rng.uniform(0.5 * r_mean, 1.5 * r_mean, size=n)
    centres = _place_balls(
        rng, n, np.zeros(2), np.full(2, size), radii, np.stack([start, goal]), f
    )
    scene = Scene(2, ball_centres=centres, ball_radii=radii, bounds=([0.0, 0.0], [size, size]))
    return PlanningProblem(scene, start, goal)


def terrain_mesh(
    cells: int = 8,
    size: float = 10.0,
    amplitude: float = 1.0,
    seed: int = 0,
    *,
    base: float = 0.0,
    bumps: int = 5,
) -> FloatArray:
    """Triangles of a smooth random height field ``z = h(x, y)`` over ``[0, size]^2``.

    The height is ``base`` plus ``amplitude`` times a normalised sum of ``bumps`` Gaussian hills
    and pits (random centres and widths), so ``base <= z <= base + amplitude``.

    Parameters
    ----------
    cells : int, optional
        Grid cells per side; the mesh has ``2 cells^2`` triangles.
    size : float, optional
        Side of the square footprint (m).
    amplitude : float, optional
        Peak-to-valley height (m), ``>= 0``.
    seed : int, optional
        Random seed.
    base : float, optional
        Lowest height (m).
    bumps : int, optional
        Number of Gaussian features.

    Returns
    -------
    ndarray, shape (2 cells^2, 3, 3)
        Vertices (m), ready for ``Scene(3, triangles=...)``.
    """
    cells = int(cells)
    if cells < 1:
        raise InvalidParameterError(f"cells must be >= 1, got {shown(cells)}.")
    if not amplitude >= 0.0:
        raise InvalidParameterError(f"amplitude must be >= 0 (m), got {shown(amplitude)}.")
    rng = np.random.default_rng(seed)
    g = np.linspace(0.0, size, cells + 1)
    X, Y = np.meshgrid(g, g, indexing="ij")
    cx = rng.uniform(0.0, size, bumps)
    cy = rng.uniform(0.0, size, bumps)
    w = rng.uniform(0.15, 0.35, bumps) * size
    sign = rng.choice([-1.0, 1.0], bumps)
    H = np.zeros_like(X)
    for k in range(bumps):
        H += sign[k] * np.exp(-((X - cx[k]) ** 2 + (Y - cy[k]) ** 2) / (2 * w[k] ** 2))
    span = H.max() - H.min()
    H = base + amplitude * ((H - H.min()) / span if span > 0 else np.zeros_like(H))
    V = np.stack([X, Y, H], axis=-1)
    v00, v10, v01, v11 = V[:-1, :-1], V[1:, :-1], V[:-1, 1:], V[1:, 1:]
    t1 = np.stack([v00, v10, v11], axis=-2).reshape(-1, 3, 3)
    t2 = np.stack([v00, v11, v01], axis=-2).reshape(-1, 3, 3)
    return np.concatenate([t1, t2])


def random_spheres(
    n: int,
    size: float = 10.0,
    seed: int = 0,
    *,
    coverage: float = 0.05,
    robot_radius: float = 0.5,
    free_radius: float | None = None,
    terrain_cells: int = 0,
    terrain_amplitude: float | None = None,
) -> PlanningProblem:
    """A cube of random spheres, optionally above a terrain mesh, start and goal in opposite
    corners.

    Parameters
    ----------
    n : int
        Number of spheres.
    size : float, optional
        Side of the cube ``[0, size]^3`` (m); its faces are walls.
    seed : int, optional
        Random seed.
    coverage : float, optional
        Target fraction of the volume (above the terrain) covered by spheres, ignoring overlaps;
        radii are uniform in ``[0.5, 1.5]`` times the mean.
    robot_radius : float, optional
        Used for the placement of start and goal (m); default 0.5 m (about the helicopter's
        half size).
    free_radius : float, optional
        No sphere or terrain point comes closer than this (m) to the start or the goal; default
        ``3 * robot_radius``.
    terrain_cells : int, optional
        If positive, a :func:`terrain_mesh` of that many cells per side forms the floor.
    terrain_amplitude : float, optional
        Its height (m); default ``size / 5``.

    Returns
    -------
    PlanningProblem
        ``start = (f, f, z0)``, ``goal = (size - f, size - f, z0)`` with ``f = free_radius`` and
        ``z0 = f`` above the terrain's top (``z0 = f`` without terrain); both have clearance
        ``>= free_radius``.
    """
    size = float(size)
    _check_common(n, size, coverage, robot_radius)
    f = 3.0 * robot_radius if free_radius is None else float(free_radius)
    rng = np.random.default_rng(seed)
    n = int(n)
    tris = np.empty((0, 3, 3))
    floor = 0.0
    if terrain_cells > 0:
        amp = size / 5 if terrain_amplitude is None else float(terrain_amplitude)
        tris = terrain_mesh(terrain_cells, size, amp, int(rng.integers(2**31)))
        floor = amp
    z0 = floor + f
    if not (f < size / 2 and z0 + f < size):
        raise InvalidParameterError(
            f"free_radius={shown(f)} m does not fit in a {size} m cube above the terrain; lower it "
            "or enlarge size."
        )
    start = np.array([f, f, z0])
    goal = np.array([size - f, size - f, z0])
    volume = size**2 * (size - floor)
    r_mean = (3.0 * coverage * volume / (4.0 * math.pi * max(n, 1))) ** (1.0 / 3.0)
    radii = rng.uniform(0.5 * r_mean, 1.5 * r_mean, size=n)
    centres = _place_balls(
        rng,
        n,
        np.array([0.0, 0.0, floor]),
        np.full(3, size),
        radii,
        np.stack([start, goal]),
        f,
    )
    scene = Scene(
        3,
        ball_centres=centres,
        ball_radii=radii,
        triangles=tris,
        bounds=([0.0, 0.0, 0.0], [size, size, size]),
    )
    return PlanningProblem(scene, start, goal)
