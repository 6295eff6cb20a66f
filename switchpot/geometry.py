"""Obstacles and clearance (SPEC section 4; dissertation Sec. 1.2.1).

A :class:`Scene` is a union of obstacles in 2-D or 3-D:

* balls: circles (2-D) or spheres (3-D), solid, so the clearance is negative inside them;
* segments: zero-thickness walls in 2-D, rods in 3-D;
* triangles (3-D only): plates of a terrain mesh or of any triangulated surface;
* optional axis-aligned workspace bounds ``[lo, hi]``, whose faces also count as obstacles and
  whose outside counts as inside an obstacle.

Everything is stored as packed, read-only numpy arrays, and :meth:`Scene.clearance` evaluates
many points at once by broadcasting. When one kind of obstacle is numerous (more than
``kdtree_threshold``), a :class:`scipy.spatial.cKDTree` over one reference point per obstacle
(centre, midpoint, centroid) prunes the candidates; the pruning uses an upper bound on the size of
the obstacles, so the result is exact, not approximate.

Units are whatever the caller uses for coordinates (metres throughout the toolkit).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.errors import GeometryError, shown

__all__ = [
    "Circle",
    "Obstacle",
    "Scene",
    "Segment",
    "Sphere",
    "Triangle",
    "as_scene",
    "point_segment_distance",
    "point_triangle_distance",
]

FloatArray = NDArray[np.float64]

#: Above this many obstacles of one kind, clearance queries go through a KD-tree.
KDTREE_THRESHOLD = 64

# Dense evaluation materialises (points x obstacles) arrays; keep each block near this many
# entries so memory stays bounded (~50 MB for triangles) whatever the number of query points.
_BLOCK_ENTRIES = 1 << 18


def _floats(a: ArrayLike, what: str) -> FloatArray:
    """``np.array(a, dtype=float64)``, with a :class:`GeometryError` instead of numpy's bare
    ``ValueError`` / ``TypeError`` for text, ``None`` or ragged rows."""
    try:
        return np.array(a, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise GeometryError(
            f"{what} must be numbers (one row of equal length per obstacle), got {shown(a)} "
            f"({exc})."
        ) from None


def _readonly(a: ArrayLike, shape_tail: tuple[int, ...], what: str) -> FloatArray:
    """``a`` as a C-contiguous read-only float64 array whose trailing shape is ``shape_tail``."""
    arr = _floats(a, what)
    if arr.ndim == len(shape_tail) and arr.size == 0:
        arr = arr.reshape((0, *shape_tail))
    if arr.ndim != len(shape_tail) + 1 or arr.shape[1:] != shape_tail:
        raise GeometryError(
            f"{what} must have shape (n, {', '.join(map(str, shape_tail))}), got {arr.shape}; "
            "pass one row per obstacle."
        )
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{what} contains NaN or infinite values; use finite coordinates.")
    arr.setflags(write=False)
    return arr


def _vector(a: ArrayLike, dim: int, what: str) -> FloatArray:
    v = _floats(a, what).reshape(-1)
    if v.shape != (dim,) or not np.all(np.isfinite(v)):
        raise GeometryError(f"{what} must be a finite vector of length {dim}, got {shown(a)}.")
    v.setflags(write=False)
    return v


# --------------------------------------------------------------------------------------------
# Obstacle records (what a user writes); the Scene packs them into arrays.
# --------------------------------------------------------------------------------------------


def _validate_ball(ball: Circle | Sphere, dim: int, kind: str) -> None:
    """Check and normalise a circle's or sphere's centre and radius in place (frozen fields)."""
    object.__setattr__(ball, "centre", _vector(ball.centre, dim, f"{kind} centre"))
    r = _floats(ball.radius, f"{kind} radius").reshape(-1)
    if r.size != 1 or not (np.isfinite(r[0]) and r[0] > 0.0):
        raise GeometryError(f"{kind} radius must be finite and > 0, got {shown(ball.radius)}.")
    object.__setattr__(ball, "radius", float(r[0]))


@dataclasses.dataclass(frozen=True, eq=False)
class Circle:
    """A solid disc in 2-D.

    Parameters
    ----------
    centre : array_like, shape (2,)
        Centre (m).
    radius : float
        Radius (m), ``> 0``.
    """

    centre: FloatArray
    radius: float

    def __post_init__(self) -> None:
        _validate_ball(self, 2, "Circle")


@dataclasses.dataclass(frozen=True, eq=False)
class Sphere:
    """A solid ball in 3-D.

    Parameters
    ----------
    centre : array_like, shape (3,)
        Centre (m).
    radius : float
        Radius (m), ``> 0``.
    """

    centre: FloatArray
    radius: float

    def __post_init__(self) -> None:
        _validate_ball(self, 3, "Sphere")


@dataclasses.dataclass(frozen=True, eq=False)
class Segment:
    """A zero-thickness segment from ``a`` to ``b`` (a wall in 2-D, a rod in 3-D).

    Parameters
    ----------
    a, b : array_like, shape (d,)
        End points (m), ``d`` in {2, 3}.
    """

    a: FloatArray
    b: FloatArray

    def __post_init__(self) -> None:
        a = _floats(self.a, "Segment end point a").reshape(-1)
        if a.shape not in ((2,), (3,)):
            raise GeometryError(f"Segment end points must have length 2 or 3, got {shown(self.a)}.")
        object.__setattr__(self, "a", _vector(self.a, a.size, "Segment end point a"))
        object.__setattr__(self, "b", _vector(self.b, a.size, "Segment end point b"))

    @property
    def dim(self) -> int:
        """Dimension of the segment's space (2 or 3)."""
        return int(self.a.size)


@dataclasses.dataclass(frozen=True, eq=False)
class Triangle:
    """A zero-thickness triangular plate in 3-D with vertices ``a, b, c``.

    Parameters
    ----------
    a, b, c : array_like, shape (3,)
        Vertices (m); the triangle must have non-zero area.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray

    def __post_init__(self) -> None:
        for name in "abc":
            vertex = _vector(getattr(self, name), 3, f"Triangle vertex {name}")
            object.__setattr__(self, name, vertex)
        _check_triangles(np.stack([self.a, self.b, self.c])[None])


Obstacle = Circle | Sphere | Segment | Triangle


def _check_triangles(tri: FloatArray) -> None:
    """Raise if any triangle of ``tri`` (shape (T, 3, 3)) is degenerate (area ~ 0)."""
    if tri.shape[0] == 0:
        return
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
    scale2 = np.maximum(np.sum(e1 * e1, axis=1), np.sum(e2 * e2, axis=1))
    # Relative test: a sliver whose area is at rounding level of its edge lengths has no
    # reliable normal, and the face-region projection below divides by it.
    bad = np.flatnonzero(area2 <= 1e-12 * np.maximum(scale2, np.finfo(float).tiny))
    if bad.size:
        i = int(bad[0])
        raise GeometryError(
            f"triangle {i} with vertices {tri[i].tolist()} is degenerate (zero area); "
            "drop it or replace it by its longest edge as a Segment."
        )


# --------------------------------------------------------------------------------------------
# Point-to-primitive distances, vectorised by broadcasting.
# --------------------------------------------------------------------------------------------


def point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Euclidean distance from points to segments, broadcasting over leading axes.

    Parameters
    ----------
    p, a, b : ndarray, shape (..., d)
        Query points and segment end points (m); leading axes broadcast against each other.

    Returns
    -------
    ndarray, shape (...)
        Distances (m), ``>= 0``. A degenerate segment (``a == b``) is treated as the point ``a``.
    """
    ab = b - a
    ap = p - a
    den = np.sum(ab * ab, axis=-1)
    num = np.sum(ap * ab, axis=-1)
    # den == 0 only for a point-segment; t = 0 then picks the end point a.
    t = np.clip(np.divide(num, den, out=np.zeros(np.broadcast(num, den).shape), where=den > 0),
                0.0, 1.0)
    d = ap - t[..., None] * ab
    return np.sqrt(np.sum(d * d, axis=-1))


def _hypot2(dx: FloatArray, dy: FloatArray) -> FloatArray:
    """``sqrt(dx*dx + dy*dy)``: what ``np.linalg.norm(..., axis=-1)`` of the stacked
    ``[dx, dy]`` computes (its sum of two terms is one addition), without the stacking."""
    return np.sqrt(dx * dx + dy * dy)


def _segment_distance_2d(q: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """:func:`point_segment_distance` of the points ``q`` (N, 2) to the segments ``a -> b``
    (K, 2) as an (N, K) array, its sums of two products written out: the same doubles."""
    abx, aby = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    apx, apy = q[:, :1] - a[:, 0], q[:, 1:] - a[:, 1]
    den = abx * abx + aby * aby
    num = apx * abx + apy * aby
    t = np.clip(np.divide(num, den, out=np.zeros(num.shape), where=den > 0), 0.0, 1.0)
    return _hypot2(apx - t * abx, apy - t * aby)


def point_triangle_distance(
    p: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray
) -> FloatArray:
    """Euclidean distance from points to solid (filled) triangles in 3-D, broadcasting.

    The closest point is either the orthogonal projection onto the triangle's plane, when that
    projection falls inside the triangle (face region), or a point of the boundary, i.e. of one of
    the three edges (edge and vertex regions, the vertex ones being end points of the edges).
    Taking the minimum over the three edges therefore covers all seven Voronoi regions.

    Parameters
    ----------
    p : ndarray, shape (..., 3)
        Query points (m).
    a, b, c : ndarray, shape (..., 3)
        Vertices (m) of non-degenerate triangles; broadcast against ``p``.

    Returns
    -------
    ndarray, shape (...)
        Distances (m), ``>= 0``.
    """
    ab = b - a
    ac = c - a
    ap = p - a
    n = np.cross(ab, ac)
    nn = np.sum(n * n, axis=-1)
    # Barycentric coordinates of the projection of p: with n = ab x ac,
    # v = ((ap x ac) . n) / |n|^2, w = ((ab x ap) . n) / |n|^2, u = 1 - v - w.
    v = np.sum(np.cross(ap, ac) * n, axis=-1) / nn
    w = np.sum(np.cross(ab, ap) * n, axis=-1) / nn
    inside = (v >= 0.0) & (w >= 0.0) & (v + w <= 1.0)
    face = np.abs(np.sum(ap * n, axis=-1)) / np.sqrt(nn)
    edges = np.minimum(
        np.minimum(point_segment_distance(p, a, b), point_segment_distance(p, b, c)),
        point_segment_distance(p, c, a),
    )
    return np.where(inside, face, edges)


# --------------------------------------------------------------------------------------------
# Scene
# --------------------------------------------------------------------------------------------


class _Pruner:
    """Exact nearest-primitive search through a KD-tree over one reference point per primitive.

    Each primitive ``k`` has a reference point ``c_k`` and the caller guarantees
    ``dist(p, k) >= |p - c_k| - b`` with one size bound ``b`` for all of them (ball radius,
    segment half-length, triangle centroid-to-vertex reach). The exact distance to the primitive
    whose reference point is nearest is an upper bound ``U`` on the minimum, and every primitive
    that could beat it has ``|p - c_k| <= U + b``: one ball query, then exact distances.
    """

    def __init__(self, refs: FloatArray, bound: float) -> None:
        from scipy.spatial import cKDTree  # 0.6 s to import: only for large scenes

        self.tree = cKDTree(refs)
        self.bound = float(bound)

    def min_distance(
        self, points: FloatArray, exact: Callable[[FloatArray, NDArray[np.intp]], FloatArray]
    ) -> FloatArray:
        """Minimum over primitives of ``exact(points_rows, primitive_indices)`` per point."""
        n = points.shape[0]
        _, nearest = self.tree.query(points, k=1)
        nearest = np.asarray(nearest, dtype=np.intp).reshape(n)
        upper = exact(points, nearest)
        # The slack keeps a primitive that ties with the bound at rounding level.
        radii = np.maximum(upper + self.bound, 0.0) * (1.0 + 1e-12) + 1e-12
        lists = self.tree.query_ball_point(points, radii, return_sorted=False)
        counts = np.fromiter((len(x) for x in lists), dtype=np.intp, count=n)
        if counts.sum() == 0:
            return upper
        rows = np.repeat(np.arange(n, dtype=np.intp), counts)
        cols = np.fromiter(
            (j for x in lists for j in x), dtype=np.intp, count=int(counts.sum())
        )
        out = upper.copy()
        np.minimum.at(out, rows, exact(points[rows], cols))
        return out


class _PointClearance:
    """:meth:`Scene.clearance` of one point of a 2-D scene without KD-trees, in Python floats.

    Every step is the arrays' own IEEE operation on the same operands in the same order (a
    norm is ``sqrt(x*x + y*y)``, a clip ``min(max(t, 0), 1)``, the segment's ``b - a`` and
    ``|b - a|^2`` are the same products and sums), so the value is the same double; a point
    that is not finite is left to the arrays (``None``: their NaN rules).
    """

    __slots__ = ("balls", "segments", "bounds")

    def __init__(
        self,
        centres: FloatArray,
        radii: FloatArray,
        segs: FloatArray,
        bounds: tuple[FloatArray, FloatArray] | None,
    ) -> None:
        self.balls = [
            (float(c[0]), float(c[1]), float(r)) for c, r in zip(centres, radii, strict=True)
        ]
        self.segments = []
        for (ax, ay), (bx, by) in segs.tolist():
            abx, aby = bx - ax, by - ay
            self.segments.append((ax, ay, abx, aby, abx * abx + aby * aby))
        self.bounds = None if bounds is None else (*bounds[0].tolist(), *bounds[1].tolist())

    def __call__(self, px: float, py: float) -> float | None:
        if not (math.isfinite(px) and math.isfinite(py)):
            return None
        sqrt = math.sqrt
        # np.minimum(a, b) is `a if a < b else b` (a tie takes b: the sign of a zero follows)
        out = math.inf
        if self.balls:
            kind = math.inf
            for cx, cy, r in self.balls:
                dx, dy = px - cx, py - cy
                value = sqrt(dx * dx + dy * dy) - r
                kind = kind if kind < value else value
            out = out if out < kind else kind
        if self.segments:
            kind = math.inf
            for ax, ay, abx, aby, den in self.segments:
                apx, apy = px - ax, py - ay
                t = (apx * abx + apy * aby) / den if den > 0.0 else 0.0
                t = min(max(t, 0.0), 1.0)
                dx, dy = apx - t * abx, apy - t * aby
                value = sqrt(dx * dx + dy * dy)
                kind = kind if kind < value else value
            out = out if out < kind else kind
        if self.bounds is not None:
            lox, loy, hix, hiy = self.bounds
            a, b = px - lox, hix - px
            x = a if a < b else b
            a, b = py - loy, hiy - py
            y = a if a < b else b
            inner = x if x < y else y
            if inner >= 0.0:
                value = inner
            else:
                ox = max(max(lox - px, px - hix), 0.0)
                oy = max(max(loy - py, py - hiy), 0.0)
                value = -sqrt(ox * ox + oy * oy)
            out = out if out < value else value
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """A union of obstacles in 2-D or 3-D, with optional axis-aligned workspace bounds.

    Parameters
    ----------
    dim : int
        2 or 3.
    ball_centres : array_like, shape (K, dim), optional
        Centres (m) of the circles (``dim == 2``) or spheres (``dim == 3``).
    ball_radii : array_like, shape (K,), optional
        Their radii (m), ``> 0``.
    segments : array_like, shape (S, 2, dim), optional
        End points (m) of zero-thickness segments (walls).
    triangles : array_like, shape (T, 3, 3), optional
        Vertices (m) of zero-thickness triangles; only for ``dim == 3``.
    bounds : tuple of array_like, each shape (dim,), optional
        ``(lo, hi)`` of an axis-aligned box (m). Its faces are obstacles and its outside counts as
        inside an obstacle (negative clearance). ``None``: unbounded workspace.
    kdtree_threshold : int, optional
        Obstacle count of one kind above which queries use a KD-tree (exact either way).

    Notes
    -----
    Instances are immutable: every array is read-only. Build one from obstacle records with
    :meth:`from_obstacles`, add obstacles with :meth:`extended`.
    """

    dim: int
    ball_centres: FloatArray = None  # type: ignore[assignment]
    ball_radii: FloatArray = None  # type: ignore[assignment]
    segments: FloatArray = None  # type: ignore[assignment]
    triangles: FloatArray = None  # type: ignore[assignment]
    bounds: tuple[FloatArray, FloatArray] | None = None
    kdtree_threshold: int = KDTREE_THRESHOLD

    def __post_init__(self) -> None:
        d = self.dim
        if d not in (2, 3):
            raise GeometryError(f"Scene dim must be 2 or 3, got {shown(d)}.")
        centres = _readonly(
            np.empty((0, d)) if self.ball_centres is None else self.ball_centres, (d,),
            "ball_centres",
        )
        radii = _floats(
            np.empty(0) if self.ball_radii is None else self.ball_radii, "ball_radii"
        ).reshape(-1)
        if radii.shape != (centres.shape[0],):
            raise GeometryError(
                f"ball_radii has {radii.size} entries for {centres.shape[0]} ball_centres; "
                "give one radius per centre."
            )
        if not np.all(np.isfinite(radii) & (radii > 0.0)):
            raise GeometryError("ball_radii must be finite and > 0; drop zero-size balls.")
        radii.setflags(write=False)
        segs = _readonly(
            np.empty((0, 2, d)) if self.segments is None else self.segments, (2, d), "segments"
        )
        if self.triangles is not None and d != 3:
            if _floats(self.triangles, "triangles").size:
                raise GeometryError(
                    "triangles are 3-D obstacles; in 2-D use segments for the edges instead."
                )
        tris = _readonly(
            np.empty((0, 3, 3)) if (self.triangles is None or d != 3) else self.triangles,
            (3, 3), "triangles",
        )
        _check_triangles(tris)
        bounds = None
        if self.bounds is not None:
            try:
                pair = tuple(self.bounds)  # a dict would give KeyError on bounds[0]
            except TypeError:
                pair = ()
            if len(pair) != 2:
                raise GeometryError(
                    f"bounds must be a pair (lo, hi) of {d}-vectors, got {shown(self.bounds)}."
                )
            lo = _vector(pair[0], d, "bounds lo")
            hi = _vector(pair[1], d, "bounds hi")
            if not np.all(hi > lo):
                raise GeometryError(
                    f"bounds need lo < hi on every axis, got lo={lo.tolist()}, hi={hi.tolist()}; "
                    "swap or widen them."
                )
            bounds = (lo, hi)
        set_ = object.__setattr__
        set_(self, "ball_centres", centres)
        set_(self, "ball_radii", radii)
        set_(self, "segments", segs)
        set_(self, "triangles", tris)
        set_(self, "bounds", bounds)
        thr = self.kdtree_threshold
        # int(nan) / int(inf) would raise bare ValueError / OverflowError
        whole = isinstance(thr, numbers.Real) and not isinstance(thr, bool)
        if not (whole and np.isfinite(thr) and thr == int(thr) and thr >= 0):
            raise GeometryError(f"kdtree_threshold must be a whole number >= 0, got {shown(thr)}.")
        thr = int(thr)
        set_(self, "kdtree_threshold", thr)
        # Pruners are derived data; building them here keeps queries free of lazy-init races.
        many_balls = centres.shape[0] > thr
        set_(self, "_ball_pruner", _Pruner(centres, radii.max()) if many_balls else None)
        set_(self, "_seg_pruner", self._make_seg_pruner(segs) if segs.shape[0] > thr else None)
        set_(self, "_tri_pruner", self._make_tri_pruner(tris) if tris.shape[0] > thr else None)
        # One point of a small 2-D scene (every FindFreeBubble asks that first): the same
        # arithmetic as the arrays' in plain floats, without NumPy's per-call overhead
        small = d == 2 and not (many_balls or segs.shape[0] > thr)
        single = _PointClearance(centres, radii, segs, bounds) if small else None
        set_(self, "_point_clearance", single)

    # -- construction ------------------------------------------------------------------------
    @staticmethod
    def _make_seg_pruner(segs: FloatArray) -> _Pruner:
        mid = 0.5 * (segs[:, 0] + segs[:, 1])
        half = 0.5 * np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1)
        return _Pruner(mid, half.max())

    @staticmethod
    def _make_tri_pruner(tris: FloatArray) -> _Pruner:
        g = tris.mean(axis=1)
        reach = np.linalg.norm(tris - g[:, None, :], axis=2).max()
        return _Pruner(g, reach)

    @classmethod
    def from_obstacles(
        cls,
        obstacles: Iterable[Obstacle],
        *,
        dim: int | None = None,
        bounds: tuple[ArrayLike, ArrayLike] | None = None,
        kdtree_threshold: int = KDTREE_THRESHOLD,
    ) -> Scene:
        """Pack obstacle records into a scene.

        Parameters
        ----------
        obstacles : iterable of Circle, Sphere, Segment or Triangle
            All of one dimension.
        dim : int, optional
            2 or 3; inferred from the obstacles (or the bounds) when omitted.
        bounds : tuple of array_like, optional
            ``(lo, hi)`` workspace box (m), see :class:`Scene`.
        kdtree_threshold : int, optional
            See :class:`Scene`.

        Returns
        -------
        Scene
        """
        obstacles = list(obstacles)
        dims = set()
        for o in obstacles:
            if isinstance(o, Circle):
                dims.add(2)
            elif isinstance(o, Sphere | Triangle):
                dims.add(3)
            elif isinstance(o, Segment):
                dims.add(o.dim)
            else:
                raise GeometryError(
                    f"unknown obstacle {shown(o)}; use Circle, Sphere, Segment or Triangle."
                )
        if dim is None:
            if not dims and bounds is not None:
                dims.add(len(np.asarray(bounds[0]).reshape(-1)))
            if len(dims) != 1:
                raise GeometryError(
                    "cannot infer the scene dimension from obstacles of dimensions "
                    f"{sorted(dims)}; pass dim= and obstacles of that dimension only."
                )
            dim = dims.pop()
        elif dims - {dim}:
            raise GeometryError(
                f"obstacles of dimension {sorted(dims - {dim})} in a {dim}-D scene; "
                "convert them or change dim."
            )
        balls = [o for o in obstacles if isinstance(o, Circle | Sphere)]
        segs = [o for o in obstacles if isinstance(o, Segment)]
        tris = [o for o in obstacles if isinstance(o, Triangle)]
        return cls(
            dim,
            ball_centres=np.array([o.centre for o in balls]).reshape(-1, dim),
            ball_radii=np.array([o.radius for o in balls], dtype=float),
            segments=np.array([[o.a, o.b] for o in segs]).reshape(-1, 2, dim),
            triangles=np.array([[o.a, o.b, o.c] for o in tris]).reshape(-1, 3, 3),
            bounds=bounds,
            kdtree_threshold=kdtree_threshold,
        )

    def extended(
        self,
        *,
        ball_centres: ArrayLike | None = None,
        ball_radii: ArrayLike | None = None,
        segments: ArrayLike | None = None,
        triangles: ArrayLike | None = None,
    ) -> Scene:
        """A new scene with extra obstacles (e.g. other robots seen by range sensors).

        Parameters
        ----------
        ball_centres : array_like, shape (K, dim), optional
        ball_radii : array_like, shape (K,), optional
        segments : array_like, shape (S, 2, dim), optional
        triangles : array_like, shape (T, 3, 3), optional
            As in :class:`Scene`; appended to this scene's arrays.

        Returns
        -------
        Scene
            Same ``dim``, ``bounds`` and ``kdtree_threshold``.
        """
        d = self.dim

        def cat(old: FloatArray, new: ArrayLike | None, tail: tuple[int, ...]) -> FloatArray:
            if new is None:
                return old
            extra = _floats(new, "extra obstacles")
            if extra.size % int(np.prod(tail, dtype=int)):
                raise GeometryError(
                    f"extra obstacles of shape {extra.shape} do not fit rows of shape {tail}."
                )
            return np.concatenate([old, extra.reshape((-1, *tail))])

        return Scene(
            d,
            ball_centres=cat(self.ball_centres, ball_centres, (d,)),
            ball_radii=cat(self.ball_radii, ball_radii, ()),
            segments=cat(self.segments, segments, (2, d)),
            triangles=cat(self.triangles, triangles, (3, 3)),
            bounds=self.bounds,
            kdtree_threshold=self.kdtree_threshold,
        )

    # -- inspection --------------------------------------------------------------------------
    @property
    def n_obstacles(self) -> int:
        """Number of balls, segments and triangles (the bounds are not counted)."""
        return int(self.ball_radii.size + self.segments.shape[0] + self.triangles.shape[0])

    def obstacles(self) -> list[Obstacle]:
        """The obstacles as records (for plotting, serialising), bounds excluded.

        Returns
        -------
        list of Circle, Sphere, Segment, Triangle
        """
        ball = Circle if self.dim == 2 else Sphere
        out: list[Obstacle] = [ball(c, r) for c, r in zip(self.ball_centres, self.ball_radii,
                                                          strict=True)]
        out += [Segment(s[0], s[1]) for s in self.segments]
        out += [Triangle(t[0], t[1], t[2]) for t in self.triangles]
        return out

    def extent(self, margin: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """Axis-aligned box ``(lo, hi)`` (m) holding every obstacle and the bounds.

        Parameters
        ----------
        margin : float, optional
            Added on every side (m).

        Returns
        -------
        lo, hi : ndarray, shape (dim,)
            For an empty unbounded scene, the box ``[-margin, margin]^dim``.
        """
        d = self.dim
        los: list[FloatArray] = []
        his: list[FloatArray] = []
        if self.ball_radii.size:
            los.append((self.ball_centres - self.ball_radii[:, None]).min(axis=0))
            his.append((self.ball_centres + self.ball_radii[:, None]).max(axis=0))
        for arr in (self.segments, self.triangles):
            if arr.shape[0]:
                flat = arr.reshape(-1, d)
                los.append(flat.min(axis=0))
                his.append(flat.max(axis=0))
        if self.bounds is not None:
            los.append(self.bounds[0])
            his.append(self.bounds[1])
        if not los:
            return np.full(d, -margin), np.full(d, margin)
        return np.min(los, axis=0) - margin, np.max(his, axis=0) + margin

    # -- queries -----------------------------------------------------------------------------
    def _points(self, points: ArrayLike) -> FloatArray:
        p = np.asarray(points, dtype=np.float64)
        if p.ndim == 1:
            p = p.reshape(1, -1)
        if p.ndim != 2 or p.shape[1] != self.dim:
            raise GeometryError(
                f"points must have shape (N, {self.dim}) for this {self.dim}-D scene, "
                f"got {np.shape(points)}."
            )
        return p

    def clearance(self, points: ArrayLike) -> FloatArray:
        """Signed distance (m) from each point to the nearest obstacle surface.

        Parameters
        ----------
        points : array_like, shape (N, dim)
            Query points (m). A single point of shape ``(dim,)`` is treated as ``(1, dim)``.

        Returns
        -------
        ndarray, shape (N,)
            ``+inf`` for an empty, unbounded scene. Outside every obstacle the value is the exact
            Euclidean distance to the union of obstacles. Inside a circle/sphere (or outside the
            bounds) it is negative; its magnitude is then the penetration into the single deepest
            obstacle, which is a lower bound on the depth inside the union.
        """
        p = self._points(points)
        n = p.shape[0]
        single: _PointClearance | None = self._point_clearance  # type: ignore[attr-defined]
        if n == 1 and single is not None:
            value = single(float(p[0, 0]), float(p[0, 1]))
            if value is not None:
                return np.array([value])
        out = np.full(n, np.inf)
        if n == 0:
            return out
        if self.ball_radii.size:
            np.minimum(out, self._ball_clearance(p), out=out)
        if self.segments.shape[0]:
            np.minimum(out, self._segment_distance(p), out=out)
        if self.triangles.shape[0]:
            np.minimum(out, self._triangle_distance(p), out=out)
        if self.bounds is not None:
            np.minimum(out, self._bounds_clearance(p), out=out)
        return out

    def nearest_obstacle_distance(self, point: ArrayLike) -> float:
        """Signed clearance (m) of one point, as :meth:`clearance`.

        Parameters
        ----------
        point : array_like, shape (dim,)

        Returns
        -------
        float
        """
        p = np.asarray(point, dtype=float)
        if p.shape != (self.dim,):
            raise GeometryError(f"point must have shape ({self.dim},), got {p.shape}.")
        return float(self.clearance(p[None])[0])

    def bubble_is_free(self, centre: ArrayLike, radius: float) -> bool:
        """Whether the open ball ``|x - centre| < radius`` meets no obstacle (and stays in bounds).

        Parameters
        ----------
        centre : array_like, shape (dim,)
            Bubble centre (m).
        radius : float
            Bubble radius (m).

        Returns
        -------
        bool
            ``clearance(centre) >= radius``: exact, since the clearance is the distance to the
            nearest obstacle point. A bubble whose boundary touches an obstacle is free.
        """
        return self.nearest_obstacle_distance(centre) >= float(radius)

    def bubbles_are_free(self, centres: ArrayLike, radii: ArrayLike) -> NDArray[np.bool_]:
        """Vectorised :meth:`bubble_is_free`.

        Parameters
        ----------
        centres : array_like, shape (N, dim)
        radii : array_like, shape (N,) or scalar

        Returns
        -------
        ndarray of bool, shape (N,)
        """
        return self.clearance(centres) >= np.asarray(radii, dtype=float)

    def path_clearance(self, path: ArrayLike, spacing: float) -> float:
        """Minimum clearance (m) over a polyline, sampled every ``spacing`` metres or finer.

        Parameters
        ----------
        path : array_like, shape (M, dim)
            Vertices of the polyline (m), ``M >= 1``.
        spacing : float
            Largest distance between consecutive samples (m), ``> 0``.

        Returns
        -------
        float
            The smallest sampled clearance. The clearance is 1-Lipschitz, so the true minimum
            along the polyline is at least this value minus ``spacing / 2``.
        """
        v = self._points(path)
        spacing = float(spacing)
        if not spacing > 0.0:
            raise GeometryError(f"spacing must be > 0, got {shown(spacing)}.")
        if v.shape[0] == 1:
            return float(self.clearance(v)[0])
        seg = np.diff(v, axis=0)
        counts = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) / spacing).astype(int), 1)
        owner = np.repeat(np.arange(seg.shape[0]), counts)
        start = np.cumsum(counts) - counts
        t = (np.arange(counts.sum()) - np.repeat(start, counts)) / np.repeat(counts, counts)
        pts = np.concatenate([v[owner] + t[:, None] * seg[owner], v[-1:]])
        return float(self.clearance(pts).min())

    # -- per kind ----------------------------------------------------------------------------
    def _dense_min(
        self, p: FloatArray, count: int, block: Callable[[FloatArray], FloatArray]
    ) -> FloatArray:
        """Row-blocked ``block(p_rows).min(axis=1)`` so memory stays bounded."""
        rows = max(1, _BLOCK_ENTRIES // max(count, 1))
        if p.shape[0] <= rows:
            return block(p).min(axis=1)
        return np.concatenate(
            [block(p[i : i + rows]).min(axis=1) for i in range(0, p.shape[0], rows)]
        )

    def _ball_clearance(self, p: FloatArray) -> FloatArray:
        c, r = self.ball_centres, self.ball_radii
        pruner: _Pruner | None = self._ball_pruner  # type: ignore[attr-defined]
        if pruner is not None:
            return pruner.min_distance(
                p, lambda q, k: np.linalg.norm(q - c[k], axis=1) - r[k]
            )
        if self.dim == 2:  # the norm's sum of two squares written out: the same doubles
            cx, cy = c[:, 0], c[:, 1]
            return self._dense_min(p, r.size, lambda q: _hypot2(q[:, :1] - cx, q[:, 1:] - cy) - r)
        return self._dense_min(
            p, r.size, lambda q: np.linalg.norm(q[:, None, :] - c[None], axis=2) - r[None]
        )

    def _segment_distance(self, p: FloatArray) -> FloatArray:
        a, b = self.segments[:, 0], self.segments[:, 1]
        pruner: _Pruner | None = self._seg_pruner  # type: ignore[attr-defined]
        if pruner is not None:
            return pruner.min_distance(p, lambda q, k: point_segment_distance(q, a[k], b[k]))
        if self.dim == 2:
            return self._dense_min(p, a.shape[0], lambda q: _segment_distance_2d(q, a, b))
        return self._dense_min(
            p, a.shape[0], lambda q: point_segment_distance(q[:, None, :], a[None], b[None])
        )

    def _triangle_distance(self, p: FloatArray) -> FloatArray:
        t = self.triangles
        pruner: _Pruner | None = self._tri_pruner  # type: ignore[attr-defined]
        if pruner is not None:
            return pruner.min_distance(
                p, lambda q, k: point_triangle_distance(q, t[k, 0], t[k, 1], t[k, 2])
            )
        return self._dense_min(
            p,
            t.shape[0],
            lambda q: point_triangle_distance(
                q[:, None, :], t[None, :, 0], t[None, :, 1], t[None, :, 2]
            ),
        )

    def _bounds_clearance(self, p: FloatArray) -> FloatArray:
        lo, hi = self.bounds  # type: ignore[misc]
        inward = np.minimum(p - lo, hi - p)
        if self.dim == 2:  # the reductions over two columns written out: the same doubles
            inner = np.minimum(inward[:, 0], inward[:, 1])
            if (inner >= 0.0).all():  # every point inside (no NaN): the outside is not used
                return inner
            o = np.maximum(np.maximum(lo - p, p - hi), 0.0)
            outside = _hypot2(o[:, 0], o[:, 1])
        else:
            inner = inward.min(axis=1)
            outside = np.sqrt(np.sum(np.maximum(np.maximum(lo - p, p - hi), 0.0) ** 2, axis=1))
        return np.where(inner >= 0.0, inner, -outside)


def as_scene(obstacles: Scene | Sequence[Obstacle], **kwargs: object) -> Scene:
    """``obstacles`` itself if it is a :class:`Scene`, else ``Scene.from_obstacles(obstacles)``.

    Parameters
    ----------
    obstacles : Scene or sequence of obstacle records
    **kwargs
        Passed to :meth:`Scene.from_obstacles`.

    Returns
    -------
    Scene
    """
    if isinstance(obstacles, Scene):
        return obstacles
    return Scene.from_obstacles(obstacles, **kwargs)  # type: ignore[arg-type]
