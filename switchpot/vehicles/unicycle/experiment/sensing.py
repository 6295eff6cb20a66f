"""What the robot's range sensors see in the Sec. 3.6 loop: ray casting, the sensor ring, and the
obstacles ``FindFreeBubble`` is given from a scan.

Obstacles the global planner does not know (and other robots) are seen only by a ring of infrared
range sensors (:class:`SensorRing`: 16 rays from the robot's rim, computed by the vectorised ray
caster :func:`cast_rays` against the true scene). Hits that the known map does not explain become
obstacles (:func:`sensed_obstacles`). Apart from the loop because it is pure geometry on a
:class:`~switchpot.geometry.Scene`: it knows nothing of controllers, plants or bubbles.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from switchpot.errors import InvalidParameterError
from switchpot.fields import check_fields, field
from switchpot.geometry import Scene
from switchpot.potentials import wrap_angle

__all__ = [
    "Scan",
    "SensorRing",
    "cast_rays",
    "cast_rays_in_scene",
    "sensed_obstacles",
]

FloatArray = NDArray[np.float64]


# -- ray casting ----------------------------------------------------------------------------------
def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """z-component of the 2-D cross product, broadcasting over leading axes."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def cast_rays(
    origins: ArrayLike,
    directions: ArrayLike,
    max_range: float,
    *,
    centres: ArrayLike | None = None,
    radii: ArrayLike | None = None,
    segments: ArrayLike | None = None,
) -> FloatArray:
    """Distance along each ray to the first solid circle or segment it meets (vectorised).

    Parameters
    ----------
    origins : array_like, shape (N, 2)
        Ray origins [m].
    directions : array_like, shape (N, 2)
        Ray directions (normalised here; must be non-zero).
    max_range : float
        Hits farther than this are reported as misses [m].
    centres : array_like, shape (K, 2), optional
        Circle centres [m]; the circles are solid.
    radii : array_like, shape (K,), optional
        Circle radii [m], > 0.
    segments : array_like, shape (S, 2, 2), optional
        Zero-thickness segments ``[[ax, ay], [bx, by]]`` [m].

    Returns
    -------
    numpy.ndarray, shape (N,)
        Distance [m] from the origin to the first hit, ``inf`` for a miss within ``max_range``.
        An origin inside (or on) a circle has distance 0. A ray running exactly along a segment
        (parallel and collinear) does not hit it: the wall has no thickness to hit.
    """
    o = np.asarray(origins, dtype=float).reshape(-1, 2)
    d = np.asarray(directions, dtype=float).reshape(-1, 2)
    if d.shape != o.shape:
        raise InvalidParameterError(
            f"origins {o.shape} and directions {d.shape} must both have shape (N, 2)."
        )
    norm = np.hypot(d[:, 0], d[:, 1])
    if not (norm > 0).all():
        raise InvalidParameterError("ray directions must be non-zero.")
    d = d / norm[:, None]
    best = np.full(o.shape[0], np.inf)
    if centres is not None and np.size(centres):
        c = np.asarray(centres, dtype=float).reshape(-1, 2)
        r = np.asarray(radii, dtype=float).reshape(-1)
        oc = o[:, None, :] - c[None, :, :]  # (N, K, 2)
        b = np.einsum("nkj,nj->nk", oc, d)  # (o - c) . d
        cc = np.einsum("nkj,nkj->nk", oc, oc) - r[None, :] ** 2  # > 0: origin outside
        disc = b * b - cc
        # nearer root of |o + t d - c|^2 = r^2; both roots share the sign of -b when cc > 0,
        # so t < 0 there means the circle is behind the origin
        t = -b - np.sqrt(np.maximum(disc, 0.0))
        inside = cc <= 0.0
        t = np.where(inside, 0.0, t)
        hit = inside | ((disc >= 0.0) & (t >= 0.0))
        np.minimum(best, np.where(hit, t, np.inf).min(axis=1), out=best)
    if segments is not None and np.size(segments):
        s = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
        a, e = s[:, 0, :], s[:, 1, :] - s[:, 0, :]  # (S, 2)
        w = a[None, :, :] - o[:, None, :]  # (N, S, 2): o + t d = a + u e  <=>  t d - u e = w
        den = _cross(d[:, None, :], e[None, :, :])  # d x e
        scale = np.hypot(e[:, 0], e[:, 1])[None, :]
        ok = np.abs(den) > 1e-12 * np.maximum(scale, 1e-300)
        safe = np.where(ok, den, 1.0)
        t = _cross(w, e[None, :, :]) / safe
        u = _cross(w, d[:, None, :]) / safe
        hit = ok & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        np.minimum(best, np.where(hit, t, np.inf).min(axis=1), out=best)
    best[best > max_range] = np.inf
    return best


def _bounds_segments(scene: Scene) -> FloatArray:
    """The four walls of a 2-D scene's bounds as segments, shape (4, 2, 2) (or (0, 2, 2))."""
    if scene.bounds is None:
        return np.empty((0, 2, 2))
    (x0, y0), (x1, y1) = scene.bounds
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)


def cast_rays_in_scene(
    scene: Scene, origins: ArrayLike, directions: ArrayLike, max_range: float
) -> FloatArray:
    """:func:`cast_rays` against every obstacle of a 2-D scene, its bounds' walls included.

    Parameters
    ----------
    scene : Scene
        2-D.
    origins, directions : array_like, shape (N, 2)
    max_range : float
        [m].

    Returns
    -------
    numpy.ndarray, shape (N,)
        Distances [m], ``inf`` for misses.
    """
    if scene.dim != 2:
        raise InvalidParameterError(f"ray casting is 2-D; the scene is {scene.dim}-D.")
    segments = np.concatenate([scene.segments, _bounds_segments(scene)])
    return cast_rays(
        origins,
        directions,
        max_range,
        centres=scene.ball_centres,
        radii=scene.ball_radii,
        segments=segments,
    )


@dataclasses.dataclass(frozen=True)
class Scan:
    """One reading of the sensor ring.

    Attributes
    ----------
    angles : numpy.ndarray, shape (n,)
        World angle of each ray [rad], wrapped.
    origins : numpy.ndarray, shape (n, 2)
        Ray origins on the robot's rim [m].
    distances : numpy.ndarray, shape (n,)
        Measured range from the rim [m], ``inf`` where nothing is within range.
    points : numpy.ndarray, shape (n, 2)
        End points: the hit, or the ray's end at full range [m].
    """

    angles: FloatArray
    origins: FloatArray
    distances: FloatArray
    points: FloatArray

    @property
    def hit(self) -> NDArray[np.bool_]:
        """Rays that hit something within range, shape ``(n,)``."""
        return np.isfinite(self.distances)


@dataclasses.dataclass(frozen=True)
class SensorRing:
    """A ring of range sensors on the robot's periphery (16 IR sensors on the Magellan Pro).

    Each field's unit, bound and meaning are declared with it.
    """

    rays: int = field(
        16,
        integer=True,
        ge=3,
        le=10_000,
        doc="Number of sensors, equally spaced in angle from the heading.",
    )
    range: float = field(
        0.6,
        gt=0,
        unit="m",
        doc="Range from the robot's rim. The default, 0.6 m, reaches 0.8 m from the centre, "
        "beyond the farthest point ``xi_m + Ro = 0.55 m`` a new bubble can cover.",
    )

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)

    def scan(self, pose: ArrayLike, robot_radius: float, scene: Scene) -> Scan:
        """Read the ring at ``pose`` against the true ``scene``.

        Parameters
        ----------
        pose : array_like
            ``[x, y, theta]`` [m, m, rad] (extra entries ignored).
        robot_radius : float
            ``Ri`` [m]: the rays start on the rim.
        scene : Scene
            Everything the sensors can see (static obstacles, other robots' discs).

        Returns
        -------
        Scan
        """
        angles, origins, u = self._rays(pose, robot_radius)
        distances = cast_rays_in_scene(scene, origins, u, self.range)
        reach = np.where(np.isfinite(distances), distances, self.range)
        return Scan(angles, origins, distances, origins + reach[:, None] * u)

    def _rays(self, pose: ArrayLike, robot_radius: float) -> tuple[FloatArray, ...]:
        x, y, theta = (float(v) for v in np.asarray(pose, dtype=float)[:3])
        angles = np.asarray(wrap_angle(theta + 2 * np.pi * np.arange(self.rays) / self.rays))
        u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return angles, np.array([x, y]) + robot_radius * u, u

    def reading(self, pose: ArrayLike, robot_radius: float, distances: ArrayLike) -> Scan:
        """Place measured ranges on the map from a (possibly wrong) pose.

        The ranges come from the physical ring (:meth:`scan` at the true pose); a robot that
        believes it is at ``pose`` puts the hits where that pose says they are. With localisation
        noise this is how the sensed obstacles inherit the pose error.

        Parameters
        ----------
        pose : array_like
            ``[x, y, theta]`` the robot believes [m, m, rad] (extra entries ignored).
        robot_radius : float
            ``Ri`` [m].
        distances : array_like, shape (rays,)
            Ranges from the rim [m], ``inf`` for misses.

        Returns
        -------
        Scan
        """
        d = np.asarray(distances, dtype=float).reshape(-1)
        if d.shape != (self.rays,):
            raise InvalidParameterError(
                f"a reading of this ring needs {self.rays} ranges, got shape {d.shape}."
            )
        angles, origins, u = self._rays(pose, robot_radius)
        reach = np.where(np.isfinite(d), d, self.range)
        return Scan(angles, origins, d, origins + reach[:, None] * u)


def sensed_obstacles(
    scan: Scan,
    known: Scene,
    *,
    hit_radius: float,
    explained_tolerance: float,
    join_distance: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Obstacles for ``FindFreeBubble`` from one scan: what the known map does not explain.

    A hit within ``explained_tolerance`` of a known obstacle is that obstacle (the bubble
    already avoids it exactly). Every other hit becomes a disc of radius ``hit_radius``, and
    hits of neighbouring rays closer than ``join_distance`` are joined by a segment: they are
    most likely one object's surface, and a gap that narrow is one the robot could not use
    anyway, so the segment closes the angular gap between the rays without losing a passage.

    Parameters
    ----------
    scan : Scan
    known : Scene
        The map the planner knows.
    hit_radius : float
        [m].
    explained_tolerance : float
        [m].
    join_distance : float
        [m].

    Returns
    -------
    centres : numpy.ndarray, shape (K, 2)
    radii : numpy.ndarray, shape (K,)
    segments : numpy.ndarray, shape (S, 2, 2)
        [m].
    """
    hit = scan.hit
    unexplained = np.zeros_like(hit)
    if hit.any():
        unexplained[hit] = known.clearance(scan.points[hit]) > explained_tolerance
    centres = scan.points[unexplained]
    following = np.roll(np.arange(len(hit)), -1)
    gap = np.linalg.norm(scan.points[following] - scan.points, axis=1)
    edge = unexplained & unexplained[following] & (gap < join_distance)
    segments = np.stack([scan.points[edge], scan.points[following[edge]]], axis=1)
    return centres, np.full(len(centres), float(hit_radius)), segments.reshape(-1, 2, 2)
