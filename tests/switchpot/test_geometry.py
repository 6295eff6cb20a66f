"""Clearance against analytic values and brute force (switchpot.geometry)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from switchpot.errors import GeometryError, SwitchpotError
from switchpot.geometry import (
    Circle,
    Scene,
    Segment,
    Sphere,
    Triangle,
    point_segment_distance,
    point_triangle_distance,
)

# -- independent references -------------------------------------------------------------------


def ericson_closest_point(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest point of triangle abc to p, by explicit Voronoi-region tests (Ericson, RTCD 5.1.5).

    A scalar implementation of a different algorithm than the library's, used as the reference.
    """
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = ab @ ap, ac @ ap
    if d1 <= 0 and d2 <= 0:
        return a
    bp = p - b
    d3, d4 = ab @ bp, ac @ bp
    if d3 >= 0 and d4 <= d3:
        return b
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        return a + d1 / (d1 - d3) * ab
    cp = p - c
    d5, d6 = ab @ cp, ac @ cp
    if d6 >= 0 and d5 <= d6:
        return c
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        return a + d2 / (d2 - d6) * ac
    va = d3 * d6 - d5 * d4
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)
    denom = 1.0 / (va + vb + vc)
    return a + ab * (vb * denom) + ac * (vc * denom)


def brute_clearance(scene: Scene, p: np.ndarray) -> float:
    """Minimum over every obstacle record, one at a time, with the scalar reference distances."""
    best = math.inf
    for o in scene.obstacles():
        if isinstance(o, Circle | Sphere):
            best = min(best, float(np.linalg.norm(p - o.centre)) - o.radius)
        elif isinstance(o, Segment):
            ab = o.b - o.a
            t = 0.0 if ab @ ab == 0 else min(1.0, max(0.0, (p - o.a) @ ab / (ab @ ab)))
            best = min(best, float(np.linalg.norm(p - (o.a + t * ab))))
        else:
            q = ericson_closest_point(p, o.a, o.b, o.c)
            best = min(best, float(np.linalg.norm(p - q)))
    if scene.bounds is not None:
        lo, hi = scene.bounds
        if np.all(p >= lo) and np.all(p <= hi):
            best = min(best, float(np.min(np.minimum(p - lo, hi - p))))
        else:
            best = min(best, -float(np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0))))
    return best


# -- primitives -------------------------------------------------------------------------------


def test_point_segment_distance_regions():
    a, b = np.array([0.0, 0.0]), np.array([2.0, 0.0])
    pts = np.array([[1.0, 1.5], [-3.0, 4.0], [5.0, -4.0], [0.5, 0.0]])
    expected = [1.5, 5.0, 5.0, 0.0]
    np.testing.assert_allclose(point_segment_distance(pts, a, b), expected, atol=1e-15)
    # A degenerate segment is its end point.
    np.testing.assert_allclose(point_segment_distance(pts, a, a), np.linalg.norm(pts, axis=1))


TRI = (np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))


@pytest.mark.parametrize("h", [0.0, 0.7, -1.3])
@pytest.mark.parametrize(
    ("region", "xy", "planar"),
    [
        ("face", (0.2, 0.3), 0.0),
        ("vertex A", (-1.0, -2.0), math.sqrt(5.0)),
        ("vertex B", (3.0, -1.0), math.sqrt(5.0)),
        ("vertex C", (-1.0, 3.0), math.sqrt(5.0)),
        ("edge AB", (0.4, -2.0), 2.0),
        ("edge AC", (-0.5, 0.6), 0.5),
        ("edge BC", (1.0, 1.0), math.sqrt(0.5)),
    ],
)
def test_point_triangle_distance_every_voronoi_region(region, xy, planar, h):
    p = np.array([xy[0], xy[1], h])
    d = point_triangle_distance(p, *TRI)
    assert d == pytest.approx(math.hypot(planar, h), abs=1e-14), region


tri_coords = st.lists(
    st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False), min_size=12, max_size=12
)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(tri_coords)
def test_point_triangle_distance_matches_ericson(coords):
    c = np.array(coords).reshape(4, 3)
    a, b, cc, p = c
    area = np.linalg.norm(np.cross(b - a, cc - a))
    scale = max(np.linalg.norm(b - a), np.linalg.norm(cc - a), np.linalg.norm(cc - b))
    if area < 1e-3 * max(scale, 1e-9) ** 2:
        return  # slivers: no meaningful normal; Scene rejects degenerate ones
    ref = np.linalg.norm(p - ericson_closest_point(p, a, b, cc))
    got = point_triangle_distance(p, a, b, cc)
    assert got == pytest.approx(ref, abs=1e-9 * (1 + ref))


def test_point_triangle_distance_bounded_by_dense_sampling(rng):
    # Dense barycentric samples give an upper bound; the sample spacing bounds the gap.
    a, b, c = rng.normal(size=(3, 3))
    k = 200
    u, v = np.meshgrid(np.linspace(0, 1, k + 1), np.linspace(0, 1, k + 1))
    m = (u + v) <= 1
    samples = a + u[m][:, None] * (b - a) + v[m][:, None] * (c - a)
    spacing = max(np.linalg.norm(b - a), np.linalg.norm(c - a)) / k
    for p in rng.normal(scale=2.0, size=(50, 3)):
        dense = np.linalg.norm(samples - p, axis=1).min()
        d = point_triangle_distance(p, a, b, c)
        assert d <= dense + 1e-12
        assert d >= dense - 2 * spacing


# -- scenes -----------------------------------------------------------------------------------


def test_circle_clearance_signed_and_bounds():
    scene = Scene(2, ball_centres=[[0.0, 0.0]], ball_radii=[1.0], bounds=([-5, -5], [5, 5]))
    pts = np.array([[3.0, 0.0], [0.5, 0.0], [0.0, -4.5], [6.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(scene.clearance(pts), [2.0, -0.5, 0.5, -1.0, -1.0])
    assert scene.nearest_obstacle_distance([3.0, 0.0]) == pytest.approx(2.0)
    assert scene.bubble_is_free([3.0, 0.0], 2.0)
    assert not scene.bubble_is_free([3.0, 0.0], 2.0 + 1e-9)
    np.testing.assert_array_equal(scene.bubbles_are_free(pts, 0.6), [True, False, False, False,
                                                                       False])


def test_empty_unbounded_scene_is_infinitely_clear():
    scene = Scene(3)
    assert np.all(np.isinf(scene.clearance(np.zeros((4, 3)))))
    assert scene.n_obstacles == 0


def _random_scene(rng, dim, n_balls, n_segs, n_tris, threshold, bounds=True):
    return Scene(
        dim,
        ball_centres=rng.uniform(0, 10, (n_balls, dim)),
        ball_radii=rng.uniform(0.05, 1.0, n_balls),
        segments=rng.uniform(0, 10, (n_segs, 2, dim)),
        triangles=rng.uniform(0, 10, (n_tris, 3, 3)) if dim == 3 else None,
        bounds=(np.zeros(dim), np.full(dim, 10.0)) if bounds else None,
        kdtree_threshold=threshold,
    )


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("threshold", [0, 10**9])  # KD-tree path and dense path
def test_clearance_matches_brute_force(rng, dim, threshold):
    scene = _random_scene(rng, dim, 30, 12, 15 if dim == 3 else 0, threshold)
    pts = rng.uniform(-1.0, 11.0, (60, dim))
    got = scene.clearance(pts)
    ref = np.array([brute_clearance(scene, p) for p in pts])
    np.testing.assert_allclose(got, ref, atol=1e-9)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1), st.sampled_from([2, 3]))
def test_kdtree_pruning_is_exact(seed, dim):
    rng = np.random.default_rng(seed)
    kd = _random_scene(rng, dim, 150, 80, 90 if dim == 3 else 0, 64, bounds=False)
    dense = Scene(
        dim,
        ball_centres=kd.ball_centres,
        ball_radii=kd.ball_radii,
        segments=kd.segments,
        triangles=kd.triangles,
        kdtree_threshold=10**9,
    )
    pts = rng.uniform(-3.0, 13.0, (200, dim))
    np.testing.assert_allclose(kd.clearance(pts), dense.clearance(pts), atol=1e-12)


def test_large_dense_query_is_blocked_consistently(rng):
    scene = _random_scene(rng, 3, 40, 40, 60, 10**9)
    pts = rng.uniform(0, 10, (9000, 3))  # several row blocks
    np.testing.assert_allclose(
        scene.clearance(pts), np.concatenate([scene.clearance(p) for p in np.split(pts, 9)])
    )


def test_from_obstacles_extended_and_extent():
    obs = [Circle([1.0, 1.0], 0.5), Segment([3.0, 0.0], [3.0, 2.0])]
    scene = Scene.from_obstacles(obs)
    assert scene.dim == 2 and scene.n_obstacles == 2
    assert scene.nearest_obstacle_distance([2.0, 1.0]) == pytest.approx(0.5)
    more = scene.extended(ball_centres=[[2.0, 3.0]], ball_radii=[0.25])
    assert more.n_obstacles == 3 and scene.n_obstacles == 2
    assert more.nearest_obstacle_distance([2.0, 2.5]) == pytest.approx(0.25)
    lo, hi = more.extent()
    np.testing.assert_allclose(lo, [0.5, 0.0])
    np.testing.assert_allclose(hi, [3.0, 3.25])
    s3 = Scene.from_obstacles([Sphere([0, 0, 0], 1.0), Triangle([0, 0, 2], [1, 0, 2], [0, 1, 2])])
    assert s3.dim == 3
    assert s3.nearest_obstacle_distance([0.1, 0.1, 3.0]) == pytest.approx(1.0)
    assert len(s3.obstacles()) == 2


def test_path_clearance_lipschitz_bound():
    scene = Scene(2, ball_centres=[[0.0, 0.0]], ball_radii=[1.0])
    path = np.array([[-3.0, 1.5], [3.0, 1.5]])  # passes 0.5 m above the circle
    for spacing in (0.7, 0.05):
        c = scene.path_clearance(path, spacing)
        assert 0.5 - 1e-12 <= c <= 0.5 + spacing / 2


def test_arrays_are_read_only():
    scene = Scene(2, ball_centres=[[0.0, 0.0]], ball_radii=[1.0])
    with pytest.raises(ValueError):
        scene.ball_centres[0, 0] = 1.0


@pytest.mark.parametrize(
    "build",
    [
        lambda: Scene(4),
        lambda: Scene(2, ball_centres=[[0, 0]], ball_radii=[-1.0]),
        lambda: Scene(2, ball_centres=[[0, 0]], ball_radii=[1.0, 2.0]),
        lambda: Scene(2, triangles=np.zeros((1, 3, 3))),
        lambda: Scene(3, triangles=[[[0, 0, 0], [1, 1, 1], [2, 2, 2]]]),
        lambda: Scene(2, bounds=([0, 0], [1, -1])),
        lambda: Scene(2, segments=[[0, 0], [1, 1]]),
        lambda: Circle([0, 0, 0], 1.0),
        lambda: Triangle([0, 0, 0], [1, 0, 0], [2, 0, 0]),
        lambda: Scene.from_obstacles([Circle([0, 0], 1.0), Sphere([0, 0, 0], 1.0)]),
        lambda: Scene(2).clearance(np.zeros((3, 3))),
    ],
)
def test_malformed_geometry_raises_our_error(build):
    with pytest.raises(GeometryError) as info:
        build()
    assert isinstance(info.value, SwitchpotError) and isinstance(info.value, ValueError)


def test_one_point_of_a_small_2d_scene_has_the_clearance_of_the_array_path_to_the_bit():
    """The scalar path (one point, no KD-tree) returns the double the arrays return, the sign
    of a zero included: points inside circles, outside the bounds, on walls, at -0.0."""
    rng = np.random.default_rng(17)
    scenes = [
        Scene(
            2,
            ball_centres=[[0.55, 2.0], [3.4, 2.1], [5.35, 1.9]],
            ball_radii=[0.3, 0.3, 0.35],
            segments=[[[2.0, 0.0], [2.0, 2.8]], [[4.0, 1.2], [4.0, 4.0]], [[1.0, 1.0], [1.0, 1.0]]],
            bounds=([0.0, 0.0], [6.0, 4.0]),
        ),
        Scene(2, ball_centres=[[0.0, 0.0]], ball_radii=[0.5]),
        Scene(2, segments=[[[0.0, 0.0], [1.0, 3.0]]]),
        Scene(2, bounds=([-1.0, -1.0], [1.0, 1.0])),
    ]
    for scene in scenes:
        assert scene._point_clearance is not None
        points = rng.uniform(-1.5, 6.5, size=(3000, 2))
        points = np.vstack([points, np.round(points, 1), -np.round(points, 0) * 0.0])
        together = scene.clearance(points)
        alone = np.array([scene.clearance(p)[0] for p in points])
        assert together.tobytes() == alone.tobytes()
    nan = scenes[0].clearance([np.nan, 1.0])  # not finite: the arrays' rules
    assert nan.shape == (1,)


def test_a_large_or_3d_scene_has_no_scalar_path():
    many = Scene(2, ball_centres=np.arange(200.0).reshape(100, 2), ball_radii=np.full(100, 0.1))
    assert many._point_clearance is None
    assert Scene(3, ball_centres=[[0.0, 0.0, 0.0]], ball_radii=[1.0])._point_clearance is None


def test_the_2d_array_path_has_the_clearance_of_the_generic_formulas_to_the_bit():
    """Circles and walls of a 2-D scene are measured with their sums of two squares written
    out; the doubles are those of the generic (any dimension) norm and segment distance."""
    rng = np.random.default_rng(23)
    scene = Scene(
        2,
        ball_centres=rng.uniform(0, 5, size=(7, 2)),
        ball_radii=rng.uniform(0.1, 0.5, size=7),
        segments=np.vstack([rng.uniform(0, 5, size=(5, 2, 2)), [[[1.0, 1.0], [1.0, 1.0]]]]),
        bounds=([0.0, 0.0], [5.0, 5.0]),
    )
    q = rng.uniform(-1, 6, size=(5000, 2))
    q = np.vstack([q, np.round(q, 1), -0.0 * q[:50]])
    c, r = scene.ball_centres, scene.ball_radii
    a, b = scene.segments[:, 0], scene.segments[:, 1]
    generic = np.minimum(
        (np.linalg.norm(q[:, None, :] - c[None], axis=2) - r[None]).min(axis=1),
        point_segment_distance(q[:, None, :], a[None], b[None]).min(axis=1),
    )
    lo, hi = scene.bounds
    inner = np.minimum(q - lo, hi - q).min(axis=1)
    outside = np.sqrt(np.sum(np.maximum(np.maximum(lo - q, q - hi), 0.0) ** 2, axis=1))
    generic = np.minimum(generic, np.where(inner >= 0.0, inner, -outside))
    assert scene.clearance(q).tobytes() == generic.tobytes()
    inside = q[(q > 0.0).all(axis=1) & (q < 5.0).all(axis=1)]  # the bounds' shortcut
    assert scene._bounds_clearance(inside).tobytes() == np.minimum(
        inside - lo, hi - inside).min(axis=1).tobytes()
