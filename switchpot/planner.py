"""The bubble planner, Alg. 1.2.1 (SPEC section 4), and the helicopter's plan augmentation.

:func:`plan_bubbles` grows a tree of obstacle-free bubbles best-first from the goal until a
popped bubble encloses the start, and returns the chain of bubbles joining them as a
:class:`BubbleChain`, **ordered from the start (index 0) to the goal (last index)**. Each bubble's
``parent`` is the next index (towards the goal); the goal bubble has none. The dissertation's
"bubble index" navigation function (goal 0, start N) is ``len(chain) - 1 - i``.

What the algorithm guarantees, and the tests assert:

* every bubble's radius is ``min(clearance(centre), radius_cap)``, so the open bubble is free;
* every bubble except the root (the goal bubble) is centred on the boundary of its parent, since
  children are sampled on their parent's boundary; the start bubble's centre lies strictly inside
  its parent (the popped bubble whose priority ``|rs - r| - R`` was negative). So in chain order
  ``|c_i - c_{i+1}| <= r_{i+1}`` for every ``i``: **each centre lies in the closure of the next
  bubble**, hence consecutive bubbles overlap (``|c_i - c_{i+1}| < r_i + r_{i+1}``) and the segment
  ``c_i -> c_{i+1}`` lies in the closed bubble ``i + 1``. The converse (``c_{i+1}`` inside bubble
  ``i``) holds only when ``r_i >= r_{i+1}``; :func:`densify_chain` is what makes each centre lie
  *well* inside the next bubble (Sec. 5.4.1).
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import numbers
import time
from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.errors import (
    GoalInsideObstacleError,
    InvalidParameterError,
    NoPathError,
    PlannerError,
    StartInsideObstacleError,
    shown,
)
from switchpot.geometry import Scene

__all__ = [
    "Bubble",
    "BubbleChain",
    "DEFAULT_SAMPLES",
    "densify_chain",
    "fibonacci_sphere",
    "plan_bubbles",
]

FloatArray = NDArray[np.float64]

#: Boundary samples per popped bubble when ``samples`` is not given, by dimension.
DEFAULT_SAMPLES = {2: 32, 3: 64}


@dataclasses.dataclass(frozen=True, eq=False)
class Bubble:
    """One obstacle-free ball of a plan.

    Attributes
    ----------
    centre : ndarray, shape (d,)
        Centre (m), read-only.
    radius : float
        Radius (m): ``min(clearance(centre), radius_cap) - shrink``.
    parent : int or None
        Index in the chain of the next bubble towards the goal, ``None`` for the goal bubble.
    clearance : float
        Clearance of the centre (m), signed distance to the nearest obstacle.
    auxiliary : bool
        True for a bubble added by :func:`densify_chain`, False for one of the planner's.
    """

    centre: FloatArray
    radius: float
    parent: int | None
    clearance: float
    auxiliary: bool = False

    def __post_init__(self) -> None:
        c = np.array(self.centre, dtype=np.float64).reshape(-1)
        c.setflags(write=False)
        object.__setattr__(self, "centre", c)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "clearance", float(self.clearance))

    def contains(self, point: ArrayLike, *, closed: bool = True) -> bool:
        """Whether a point lies in the bubble.

        Parameters
        ----------
        point : array_like, shape (d,)
            Point (m).
        closed : bool, optional
            Test the closed ball ``|p - c| <= r`` (default) or the open one ``< r``.

        Returns
        -------
        bool
        """
        dist = float(np.linalg.norm(np.asarray(point, dtype=float) - self.centre))
        return dist <= self.radius if closed else dist < self.radius


@dataclasses.dataclass(frozen=True, eq=False)
class BubbleChain:
    """A string of overlapping bubbles from the start (index 0) to the goal (last index).

    Attributes
    ----------
    bubbles : tuple of Bubble
        Ordered start to goal; ``bubbles[i].parent == i + 1`` except for the last.
    start, goal : ndarray, shape (d,)
        Start and goal points (m); ``bubbles[0].centre == start``, ``bubbles[-1].centre == goal``.
    robot_radius : float
        Robot radius the plan was made for (m).
    delta_offset : float
        Minimum bubble size factor: every planner bubble has clearance
        ``> (1 + delta_offset) robot_radius`` except possibly the start and goal bubbles.
    radius_cap : float or None
        Upper bound on the radii used when planning (m).
    shrink : float
        Amount (m) subtracted from every radius by :func:`densify_chain` (0 for a raw plan).
    tree_size : int
        Bubbles in the search tree when the plan was found (popped ones, plus the start bubble).
    queue_size : int
        Bubbles still in the priority queue then.
    clearance_evals : int
        Points whose clearance was computed.
    time_total_s, time_clearance_s : float
        Wall time of the planner (s), and the part spent in clearance queries.
    """

    bubbles: tuple[Bubble, ...]
    start: FloatArray
    goal: FloatArray
    robot_radius: float
    delta_offset: float
    radius_cap: float | None = None
    shrink: float = 0.0
    tree_size: int = 0
    queue_size: int = 0
    clearance_evals: int = 0
    time_total_s: float = 0.0
    time_clearance_s: float = 0.0

    @property
    def dim(self) -> int:
        """Dimension of the workspace (2 or 3)."""
        return int(self.start.size)

    def __len__(self) -> int:
        return len(self.bubbles)

    def __iter__(self) -> Iterator[Bubble]:
        return iter(self.bubbles)

    def __getitem__(self, i: int) -> Bubble:
        return self.bubbles[i]

    def centres(self) -> FloatArray:
        """Bubble centres (m), shape (N, d), start first."""
        return np.array([b.centre for b in self.bubbles])

    def radii(self) -> FloatArray:
        """Bubble radii (m), shape (N,), start first."""
        return np.array([b.radius for b in self.bubbles])

    def _arrays(self) -> tuple[FloatArray, FloatArray]:
        """:meth:`centres` and :meth:`radii`, built once (the bubbles are immutable; every
        decision of a navigation asks :meth:`enclosing`); read-only."""
        cached = self.__dict__.get("_centres_radii")
        if cached is None:
            cached = (self.centres(), self.radii())
            for a in cached:
                a.setflags(write=False)
            object.__setattr__(self, "_centres_radii", cached)
        return cached

    def length(self) -> float:
        """Length (m) of the polyline through the centres."""
        return float(np.linalg.norm(np.diff(self.centres(), axis=0), axis=1).sum())

    def enclosing(self, point: ArrayLike) -> int | None:
        """Index of the bubble nearest the goal whose closure contains ``point``.

        This is the "plan bubble that encloses the current bubble's centre" of Sec. 3.5.1: its
        parent (``index + 1``, or itself at the goal) is the switching target of Fig. 3.5.

        Parameters
        ----------
        point : array_like, shape (d,)
            Point (m).

        Returns
        -------
        int or None
            ``None`` when no bubble contains the point.
        """
        p = np.asarray(point, dtype=float).reshape(1, -1)
        centres, radii = self._arrays()
        inside = np.linalg.norm(centres - p, axis=1) <= radii
        idx = np.flatnonzero(inside)
        return int(idx[-1]) if idx.size else None


# --------------------------------------------------------------------------------------------
# Sampling
# --------------------------------------------------------------------------------------------


def fibonacci_sphere(n: int) -> FloatArray:
    """``n`` nearly uniform unit vectors in 3-D (Fibonacci lattice).

    Parameters
    ----------
    n : int
        Number of points, ``>= 1``.

    Returns
    -------
    ndarray, shape (n, 3)
        Unit vectors.
    """
    i = np.arange(n, dtype=float) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _random_rotation(rng: np.random.Generator) -> FloatArray:
    """A uniformly random rotation matrix (3x3), from a normalised Gaussian quaternion."""
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


class _Directions:
    """Unit sampling directions for one popped bubble, randomly rotated per bubble.

    The rotation is the "random" of "random/uniform sampling" in Alg. 1.2.1: a fixed pattern
    would put the samples of every bubble at the same angles, so a passage missed once would be
    missed by every neighbour too.
    """

    def __init__(self, dim: int, n: int, rng: np.random.Generator) -> None:
        self.dim, self.n, self.rng = dim, n, rng
        if dim == 2:
            self.base = 2.0 * math.pi * np.arange(n) / n
        else:
            self.base = fibonacci_sphere(n)

    def draw(self) -> FloatArray:
        if self.dim == 2:
            a = self.base + self.rng.uniform(0.0, 2.0 * math.pi / self.n)
            return np.column_stack([np.cos(a), np.sin(a)])
        return self.base @ _random_rotation(self.rng).T


# --------------------------------------------------------------------------------------------
# Alg. 1.2.1
# --------------------------------------------------------------------------------------------


def _point(a: ArrayLike, dim: int, what: str) -> FloatArray:
    v = np.asarray(a, dtype=float).reshape(-1)
    if v.shape != (dim,) or not np.all(np.isfinite(v)):
        raise InvalidParameterError(
            f"{what} must be a finite point of length {dim} for this {dim}-D scene, got {shown(a)}."
        )
    return v


def _real(value: object, what: str) -> float:
    """``value`` as a float, or an :class:`InvalidParameterError` (``float("a")`` would raise a
    bare ``ValueError``, ``float(None)`` a ``TypeError``)."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameterError(f"{what} must be a number, got {shown(value)}.")
    return float(value)


def _count(value: object, what: str, minimum: int) -> int:
    """``value`` as a whole number >= ``minimum`` (``int(nan)``, ``int(inf)`` raise bare
    ``ValueError`` / ``OverflowError``; ``int(2.5)`` truncates silently)."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value != int(value)
        or int(value) < minimum
    ):
        raise InvalidParameterError(
            f"{what} must be a whole number >= {minimum}, got {shown(value)}."
        )
    return int(value)


def _fmt(p: FloatArray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in p) + ")"


def plan_bubbles(
    scene: Scene,
    start: ArrayLike,
    goal: ArrayLike,
    robot_radius: float,
    *,
    samples: int | None = None,
    delta_offset: float = 0.1,
    max_bubbles: int = 50_000,
    radius_cap: float | None = None,
    seed: int | None = 0,
) -> BubbleChain:
    """Find a chain of obstacle-free bubbles from ``start`` to ``goal`` (Alg. 1.2.1).

    Best-first search from the goal. The root bubble sits at the goal with radius equal to the
    goal's clearance and priority ``|rg - rs| - Rb``. Each iteration pops the bubble of least
    priority and adds it to the tree; a negative priority means the start is inside it, so a
    final bubble at the start (radius = its clearance) is added with it as parent and the chain
    is returned. Otherwise ``samples`` points are drawn on the popped bubble's boundary (2-D:
    equally spaced angles, 3-D: a Fibonacci sphere, both randomly rotated per bubble); points
    inside any bubble of the tree or queue are dropped; each remaining point ``p`` with clearance
    ``Ri > (1 + delta_offset) robot_radius`` is pushed as a bubble of radius ``Ri`` and priority
    ``|p - rs| - Ri``.

    Parameters
    ----------
    scene : Scene
        Obstacles (2-D or 3-D).
    start, goal : array_like, shape (d,)
        Start and goal points (m).
    robot_radius : float
        Radius (m) of the ball that bounds the robot, ``> 0``.
    samples : int, optional
        Boundary points per popped bubble; default :data:`DEFAULT_SAMPLES` (32 in 2-D, 64 in
        3-D). At least 3 (2-D) or 4 (3-D).
    delta_offset : float, optional
        Bubbles need clearance ``> (1 + delta_offset) robot_radius`` (``>= 0``); sets the
        minimum bubble size, hence the narrowest passage used (width ``2 (1 + delta_offset)
        robot_radius``).
    max_bubbles : int, optional
        Upper bound on the bubbles held in the tree and queue together; reaching it raises
        :class:`NoPathError`.
    radius_cap : float, optional
        Upper bound (m) on every bubble radius (``> (1 + delta_offset) robot_radius``). Needed
        in an unbounded scene without obstacles, where clearances are infinite; also useful to
        keep steps short in open space.
    seed : int or None, optional
        Seed of the random rotation of the boundary samples; the same seed gives the same chain.

    Returns
    -------
    BubbleChain
        Ordered from the start (index 0, centred at ``start``) to the goal (last, centred at
        ``goal``); see the module docstring for the guarantees.

    Raises
    ------
    StartInsideObstacleError
        If ``clearance(start) <= robot_radius``.
    GoalInsideObstacleError
        If ``clearance(goal) <= robot_radius``.
    NoPathError
        If the queue empties, or the tree and queue reach ``max_bubbles``.
    InvalidParameterError
        For malformed arguments.
    PlannerError
        If a clearance is infinite and no ``radius_cap`` is given.

    Notes
    -----
    Within one popped bubble the kept points are pushed in order of priority, and each pushed
    bubble already counts as "in the queue" for the later points of the same bubble (the
    sequential reading of the algorithm's loop over the points). Pushing all of them unfiltered
    would insert a fan of nearly coincident bubbles per expansion and inflate the tree several
    times over without changing the result's guarantees.
    """
    t0 = time.perf_counter()
    dim = scene.dim
    rs = _point(start, dim, "start")
    rg = _point(goal, dim, "goal")
    R_robot = _real(robot_radius, "robot_radius")
    if not (math.isfinite(R_robot) and R_robot > 0.0):
        raise InvalidParameterError(
            f"robot_radius must be finite and > 0 (m), got {shown(robot_radius)}."
        )
    delta = _real(delta_offset, "delta_offset")
    if not (math.isfinite(delta) and delta >= 0.0):
        raise InvalidParameterError(
            f"delta_offset must be finite and >= 0, got {shown(delta_offset)}."
        )
    n = DEFAULT_SAMPLES[dim] if samples is None else _count(samples, "samples", 0)
    if n < dim + 1:
        raise InvalidParameterError(
            f"samples must be at least {dim + 1} in {dim}-D, got {shown(samples)}; use 16 or more."
        )
    max_bubbles = _count(max_bubbles, "max_bubbles", 1)
    if seed is not None:
        # numpy would raise a bare ValueError / TypeError for a negative or non-integer seed
        seed = _count(seed, "seed", 0)
    keep_above = (1.0 + delta) * R_robot
    cap = math.inf
    if radius_cap is not None:
        cap = _real(radius_cap, "radius_cap")
        if not cap > keep_above:
            raise InvalidParameterError(
                f"radius_cap={shown(radius_cap)} m must exceed the minimum bubble clearance "
                f"(1 + delta_offset) * robot_radius = {keep_above:.4g} m; raise it or lower "
                "delta_offset."
            )

    clearance_time = 0.0
    clearance_evals = 0

    def clearance(points: FloatArray) -> FloatArray:
        nonlocal clearance_time, clearance_evals
        tc = time.perf_counter()
        out = scene.clearance(points)
        clearance_time += time.perf_counter() - tc
        clearance_evals += points.shape[0]
        return out

    c_ends = clearance(np.stack([rs, rg]))
    c_s, c_g = float(c_ends[0]), float(c_ends[1])
    if c_s <= R_robot:
        raise StartInsideObstacleError(
            f"start {_fmt(rs)} has clearance {c_s:.4g} m <= robot radius {R_robot:.4g} m: the "
            "robot there overlaps an obstacle or the workspace bounds; move the start to a point "
            f"with clearance > {R_robot:.4g} m."
        )
    if c_g <= R_robot:
        raise GoalInsideObstacleError(
            f"goal {_fmt(rg)} has clearance {c_g:.4g} m <= robot radius {R_robot:.4g} m: no root "
            "bubble fits there; move the goal to a point with clearance > "
            f"{R_robot:.4g} m."
        )

    def radius_of(c: float | FloatArray) -> float | FloatArray:
        return np.minimum(c, cap)

    if not math.isfinite(float(radius_of(c_g))):
        raise PlannerError(
            "the goal's clearance is infinite (no obstacles and no bounds), so bubbles would be "
            "unbounded; pass radius_cap= or give the scene bounds."
        )

    # Every bubble ever pushed is in T or Q; the tree is the popped subset. Arrays grow by
    # doubling so the vectorised containment test sees one contiguous block.
    size = 1024
    C = np.empty((size, dim))
    Rb = np.empty(size)
    clear = np.empty(size)
    parent = np.empty(size, dtype=np.intp)
    C[0], Rb[0], clear[0], parent[0] = rg, radius_of(c_g), c_g, -1
    m = 1
    heap: list[tuple[float, int]] = [(float(np.linalg.norm(rg - rs) - Rb[0]), 0)]
    popped = 0
    best = heap[0][0]
    dirs = _Directions(dim, n, np.random.default_rng(seed))

    def finish(last: int) -> BubbleChain:
        chain = [last]
        while parent[chain[-1]] >= 0:
            chain.append(int(parent[chain[-1]]))
        end = Bubble(rs, float(radius_of(c_s)), 1, c_s)
        bubbles = [end] + [
            Bubble(C[k], Rb[k], i + 2 if parent[k] >= 0 else None, clear[k])
            for i, k in enumerate(chain)
        ]
        return BubbleChain(
            tuple(bubbles),
            start=rs.copy(),
            goal=rg.copy(),
            robot_radius=R_robot,
            delta_offset=delta,
            radius_cap=None if radius_cap is None else cap,
            tree_size=popped + 1,
            queue_size=len(heap),
            clearance_evals=clearance_evals,
            time_total_s=time.perf_counter() - t0,
            time_clearance_s=clearance_time,
        )

    while heap:
        prio, i = heapq.heappop(heap)
        popped += 1
        if prio < 0.0:
            return finish(i)
        ci, Ri = C[i], Rb[i]
        pts = ci + Ri * dirs.draw()

        # Only bubbles whose ball meets this one can contain its boundary points; the O(m)
        # pre-filter keeps the O(n x k) test small as the tree grows.
        dc = C[:m] - ci
        near = np.einsum("ij,ij->i", dc, dc) < (Ri + Rb[:m]) ** 2
        near[i] = False  # the points lie on this bubble's own boundary: not "inside" it
        idx = np.flatnonzero(near)
        if idx.size:
            diff = pts[:, None, :] - C[idx][None]
            inside = (np.einsum("ijk,ijk->ij", diff, diff) < Rb[idx][None] ** 2).any(axis=1)
            pts = pts[~inside]
        if pts.shape[0] == 0:
            continue
        cl = clearance(pts)
        ok = cl > keep_above
        pts, cl = pts[ok], cl[ok]
        if pts.shape[0] == 0:
            continue
        rad = radius_of(cl)
        pr = np.linalg.norm(pts - rs, axis=1) - rad
        order = np.argsort(pr, kind="stable")
        pts, rad, cl, pr = pts[order], rad[order], cl[order], pr[order]
        # Greedy pass within the batch: a point inside a bubble just pushed from this batch is
        # dropped like one inside an older bubble.
        k = pts.shape[0]
        if k > 1:
            dp = pts[:, None, :] - pts[None]
            covers = np.einsum("ijk,ijk->ij", dp, dp) < rad[:, None] ** 2  # [a, b]: a covers b
            accepted = np.zeros(k, dtype=bool)
            for a in range(k):
                if not (covers[accepted, a]).any():
                    accepted[a] = True
            pts, rad, cl, pr = pts[accepted], rad[accepted], cl[accepted], pr[accepted]
        k = pts.shape[0]
        if m + k > max_bubbles:
            raise NoPathError(
                f"max_bubbles={max_bubbles} reached after expanding {popped} bubbles without "
                f"enclosing the start {_fmt(rs)} (closest bubble boundary {max(best, 0.0):.4g} m "
                "from it); raise max_bubbles, or cap radii / lower samples to grow a leaner tree."
            )
        if m + k > size:
            size = max(2 * size, m + k)
            C = np.resize(C, (size, dim))
            Rb = np.resize(Rb, size)
            clear = np.resize(clear, size)
            parent = np.resize(parent, size)
        C[m : m + k], Rb[m : m + k], clear[m : m + k], parent[m : m + k] = pts, rad, cl, i
        for j in range(k):
            heapq.heappush(heap, (float(pr[j]), m + j))
        best = min(best, float(pr[0]))
        m += k

    raise NoPathError(
        f"no path: the queue emptied after {popped} bubbles; no chain of bubbles with clearance "
        f"> (1 + delta_offset) * robot_radius = {keep_above:.4g} m joins start {_fmt(rs)} and goal "
        f"{_fmt(rg)} (closest bubble boundary came within {max(best, 0.0):.4g} m of the start). "
        "One of them may be enclosed by obstacles, or the passages are narrower than "
        f"{2 * keep_above:.4g} m; lower delta_offset or robot_radius, or raise samples."
    )


# --------------------------------------------------------------------------------------------
# Sec. 5.4.1: shrink by the vehicle half size, add auxiliary bubbles
# --------------------------------------------------------------------------------------------


def densify_chain(
    chain: BubbleChain,
    scene: Scene,
    *,
    shrink: float = 0.0,
    enclose: float = 0.5,
    min_radius: float = 0.0,
    probes: int = 16,
    max_bubbles: int = 100_000,
) -> BubbleChain:
    """Augment a plan for a vehicle of finite size (Sec. 5.4.1).

    Two steps, as for the helicopter: (1) every radius is reduced by ``shrink`` (half the
    vehicle's length), giving the free volume for the vehicle's centre of mass; (2) auxiliary
    bubbles are inserted on the segment between consecutive centres until every centre lies well
    inside the next bubble: ``|c_i - c_{i+1}| <= enclose * r_{i+1}``.

    Parameters
    ----------
    chain : BubbleChain
        A plan from :func:`plan_bubbles` (start first), not yet shrunk.
    scene : Scene
        The scene it was planned in (auxiliary radii come from its clearance).
    shrink : float, optional
        Subtracted from every radius (m), ``>= 0``.
    enclose : float, optional
        In ``(0, 1]``: how deep each centre must lie in the next bubble, as a fraction of that
        bubble's radius ("sufficiently away from its boundary"). 1 only asks for enclosure.
    min_radius : float, optional
        Every shrunk radius must exceed this (m), ``>= 0``.
    probes : int, optional
        Candidate points tried along the remaining segment per auxiliary bubble.
    max_bubbles : int, optional
        Upper bound on the length of the result.

    Returns
    -------
    BubbleChain
        Same start, goal and statistics, ``shrink`` recorded; auxiliary bubbles have
        ``auxiliary=True``; every radius is ``min(clearance, radius_cap) - shrink``.

    Raises
    ------
    PlannerError
        If a bubble, original or auxiliary, would be no larger than ``min_radius`` after
        shrinking (the vehicle does not fit: plan again with ``robot_radius >= shrink`` and a
        larger ``delta_offset``), or ``max_bubbles`` is exceeded.

    Notes
    -----
    Each auxiliary centre is the farthest probe on the straight segment towards the next centre
    that the current centre lies ``enclose``-deep in. If no probe qualifies, a step of
    ``enclose * r / (1 + enclose)`` always does, because the shrunk radius is 1-Lipschitz in the
    centre; so the loop ends whenever the radii along the segment stay above ``min_radius``.
    """
    shrink = float(shrink)
    enclose = float(enclose)
    min_radius = float(min_radius)
    if not (math.isfinite(shrink) and shrink >= 0.0):
        raise InvalidParameterError(f"shrink must be finite and >= 0 (m), got {shown(shrink)}.")
    if not (0.0 < enclose <= 1.0):
        raise InvalidParameterError(f"enclose must lie in (0, 1], got {shown(enclose)}.")
    if not (math.isfinite(min_radius) and min_radius >= 0.0):
        raise InvalidParameterError(
            f"min_radius must be finite and >= 0 (m), got {shown(min_radius)}."
        )
    if chain.shrink:
        raise InvalidParameterError(
            f"this chain was already shrunk by {chain.shrink} m; densify the original plan."
        )
    if scene.dim != chain.dim:
        raise InvalidParameterError(
            f"scene is {scene.dim}-D but the chain is {chain.dim}-D; pass the planning scene."
        )
    cap = math.inf if chain.radius_cap is None else chain.radius_cap

    def radius_at(points: FloatArray) -> tuple[FloatArray, FloatArray]:
        cl = scene.clearance(points)
        return np.minimum(cl, cap) - shrink, cl

    def too_small(p: FloatArray, r: float, cl: float, what: str) -> PlannerError:
        return PlannerError(
            f"{what} at {_fmt(p)} has clearance {cl:.4g} m, radius {r + shrink:.4g} m, i.e. "
            f"{r:.4g} m after shrinking by {shrink:.4g} m, not above min_radius={min_radius:.4g} "
            "m: the vehicle does not fit there; plan again with robot_radius >= the vehicle's "
            "half size and a larger delta_offset."
        )

    out: list[tuple[FloatArray, float, float, bool]] = []
    src = chain.bubbles
    for b in src:
        if b.radius - shrink <= min_radius:
            raise too_small(b.centre, b.radius - shrink, b.clearance, "plan bubble")
    fr = np.arange(1, probes + 1, dtype=float)[::-1] / probes  # farthest first
    for k, b in enumerate(src):
        out.append((b.centre, b.radius - shrink, b.clearance, b.auxiliary))
        if k == len(src) - 1:
            break
        nxt = src[k + 1]
        target, r_target = nxt.centre, nxt.radius - shrink
        x, r_x = b.centre, b.radius - shrink
        while np.linalg.norm(target - x) > enclose * r_target:
            seg = target - x
            length = float(np.linalg.norm(seg))
            # Probes exclude the target itself (checked by the loop condition).
            cand = x + fr[1:, None] * seg if probes > 1 else np.empty((0, x.size))
            rc, cc = radius_at(cand)
            good = (fr[1:] * length <= enclose * rc) & (rc > min_radius)
            if good.any():
                j = int(np.flatnonzero(good)[0])
                y, r_y, c_y = cand[j], float(rc[j]), float(cc[j])
            else:
                step = enclose * r_x / (1.0 + enclose)
                y = x + (step / length) * seg
                r_arr, c_arr = radius_at(y[None])
                r_y, c_y = float(r_arr[0]), float(c_arr[0])
                if r_y <= min_radius:
                    raise too_small(y, r_y, c_y, "auxiliary bubble")
            out.append((y, r_y, c_y, True))
            if len(out) > max_bubbles:
                raise PlannerError(
                    f"densify_chain exceeded max_bubbles={max_bubbles}; use a larger enclose or "
                    "a plan with larger bubbles."
                )
            x, r_x = y, r_y
    last = len(out) - 1
    bubbles = tuple(
        Bubble(c, r, i + 1 if i < last else None, cl, aux)
        for i, (c, r, cl, aux) in enumerate(out)
    )
    return dataclasses.replace(chain, bubbles=bubbles, shrink=shrink)
