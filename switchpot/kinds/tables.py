"""The TOML tables that several scenario kinds share: ``[map]`` (2-D and 3-D, with
``[map.terrain]``: :class:`Terrain`) and the unicycle's ``start``, ``goal``, ``[vehicle]``,
``[control]`` and ``[simulation]``, with their entries in the reference (:class:`Table`).

Apart from the kinds because three of them read the same tables the same way; each function
checks its table key by key and raises a :class:`~switchpot.errors.ScenarioError`
naming the file and the dotted key.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from switchpot import scenario_fields as check
from switchpot.errors import InvalidParameterError, ScenarioError, SwitchpotError, shown
from switchpot.fields import check_fields, field
from switchpot.geometry import Scene
from switchpot.kinds.kind import Table, numbers, rows_of
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1, UnicycleParameters
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationSettings,
    UnicycleControlParameters,
)

__all__ = [
    "CONTROL",
    "GOAL_POSE",
    "MAP_2D",
    "MAP_3D",
    "MAP_TERRAIN",
    "SIMULATION",
    "START_POSE",
    "VEHICLE",
    "Terrain",
    "box_bounds",
    "map_2d",
    "map_3d",
    "terrain",
    "unicycle_run",
    "unicycle_tables",
]


# -- maps ------------------------------------------------------------------------------------------
def box_bounds(source: str, key: str, value: Any, dim: int) -> tuple[np.ndarray, np.ndarray]:
    b = check.rows(source, key, value, dim)
    if b.shape != (2, dim) or not (b[0] < b[1]).all():
        lo, hi = (", ".join(f"{axis}{end}" for axis in "xyz"[:dim]) for end in ("min", "max"))
        raise check.fail(source, key, f"must be [[{lo}], [{hi}]] with min < max.")
    return b[0], b[1]


def map_2d(source: str, key: str, raw: Any, *, bounds: bool = True) -> Scene | None:
    """A 2-D scene from ``[map]`` (or ``[unknown]``: no bounds, may be empty -> ``None``)."""
    allowed = {"circles", "segments"} | ({"bounds"} if bounds else set())
    if not isinstance(raw, dict):
        raise check.fail(source, key, f"must be a table with {' / '.join(sorted(allowed))}.")
    for k in raw:
        if k not in allowed:
            raise check.fail(
                source, f"{key}.{k}", f"is unknown; known keys: {', '.join(sorted(allowed))}."
            )
    circles = check.rows(source, f"{key}.circles", raw.get("circles", []), 3)
    segments = check.rows(source, f"{key}.segments", raw.get("segments", []), 4)
    box = box_bounds(source, f"{key}.bounds", raw["bounds"], 2) if "bounds" in raw else None
    for i, (_, _, r) in enumerate(circles):
        if r <= 0:
            raise check.fail(source, f"{key}.circles[{i}]", f"radius must be > 0, got {shown(r)}.")
    for i, (x1, y1, x2, y2) in enumerate(segments):
        if x1 == x2 and y1 == y2:
            # a wall of zero length is almost surely a typo (a post is a small circle)
            raise check.fail(
                source, f"{key}.segments[{i}]", "has zero length; give two distinct end points."
            )
    if not len(circles) and not len(segments) and box is None:
        if not bounds:
            return None
        raise check.fail(source, key, "has no obstacles and no bounds; give at least one.")
    try:
        return Scene(
            2,
            ball_centres=circles[:, :2] if len(circles) else None,
            ball_radii=circles[:, 2] if len(circles) else None,
            segments=segments.reshape(-1, 2, 2) if len(segments) else None,
            bounds=box,
        )
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{key}] {exc}") from exc


@dataclasses.dataclass(frozen=True)
class Terrain:
    """``[map.terrain]``: a smooth random height field ``z = h(x, y)`` over ``[0, size]^2``
    (:func:`switchpot.maps.terrain_mesh`), whose triangles join the map's. Each field's unit,
    bound and meaning are declared with it."""

    cells: int = field(
        8,
        integer=True,
        ge=1,
        le=64,
        doc="Grid cells per side; the mesh has ``2 cells^2`` triangles.",
    )
    size: float = field(10.0, gt=0, unit="m", doc="Side of the square footprint.")
    amplitude: float = field(
        1.0, ge=0, unit="m", doc="Peak-to-valley height: ``base <= z <= base + amplitude``."
    )
    seed: int = field(0, integer=True, ge=0, doc="Random seed.")
    base: float = field(0.0, unit="m", doc="Lowest height.")
    bumps: int = field(5, integer=True, ge=1, le=100, doc="Number of Gaussian hills and pits.")

    def __post_init__(self) -> None:
        check_fields(self, InvalidParameterError)

    def mesh(self) -> np.ndarray:
        """The triangles, shape ``(2 cells^2, 3, 3)`` [m]."""
        from switchpot.maps import terrain_mesh

        return terrain_mesh(
            self.cells, self.size, self.amplitude, self.seed, base=self.base, bumps=self.bumps
        )


def terrain(source: str, key: str, raw: Any) -> np.ndarray:
    """The triangles of a ``[map.terrain]`` table (:class:`Terrain`)."""
    settings = check.table(source, key, raw, Terrain, Terrain())
    try:
        return settings.mesh()
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{key}] {exc}") from exc


def map_3d(source: str, key: str, raw: Any) -> Scene:
    """A 3-D scene (z up) from the helicopter's ``[map]``."""
    allowed = {"spheres", "segments", "triangles", "bounds", "terrain"}
    if not isinstance(raw, dict):
        raise check.fail(source, key, f"must be a table with {' / '.join(sorted(allowed))}.")
    for k in raw:
        if k not in allowed:
            raise check.fail(
                source, f"{key}.{k}", f"is unknown; known keys: {', '.join(sorted(allowed))}."
            )
    spheres = check.rows(source, f"{key}.spheres", raw.get("spheres", []), 4)
    segments = check.rows(source, f"{key}.segments", raw.get("segments", []), 6).reshape(-1, 2, 3)
    triangles = check.rows(source, f"{key}.triangles", raw.get("triangles", []), 9).reshape(
        -1, 3, 3
    )
    box = box_bounds(source, f"{key}.bounds", raw["bounds"], 3) if "bounds" in raw else None
    for i, r in enumerate(spheres[:, 3]):
        if r <= 0:
            raise check.fail(source, f"{key}.spheres[{i}]", f"radius must be > 0, got {shown(r)}.")
    for i, (a, b) in enumerate(segments):
        if (a == b).all():
            raise check.fail(
                source, f"{key}.segments[{i}]", "has zero length; give two distinct end points."
            )
    for i, (a, b, c) in enumerate(triangles):
        e1, e2 = b - a, c - a
        scale = max(float(e1 @ e1), float(e2 @ e2), np.finfo(float).tiny)
        if float(np.linalg.norm(np.cross(e1, e2))) <= 1e-12 * scale:  # as the Scene's own test
            raise check.fail(source, f"{key}.triangles[{i}]", "is degenerate (zero area).")
    if "terrain" in raw:
        triangles = np.concatenate([triangles, terrain(source, f"{key}.terrain", raw["terrain"])])
    if not len(spheres) and not len(segments) and not len(triangles) and box is None:
        raise check.fail(source, key, "has no obstacles and no bounds; give at least one.")
    try:
        return Scene(
            3,
            ball_centres=spheres[:, :3] if len(spheres) else None,
            ball_radii=spheres[:, 3] if len(spheres) else None,
            segments=segments if len(segments) else None,
            triangles=triangles if len(triangles) else None,
            bounds=box,
        )
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: [{key}] {exc}") from exc


# -- the shared tables in the reference (docs/SCENARIO_FILES.md) ---------------------------------
START_POSE = Table(
    "start",
    "The start pose ``[x, y, theta]``: x [m], y [m], theta [rad].",
    required=True,
    schema=numbers(3),
)
GOAL_POSE = Table("goal", "The goal pose ``[x, y, theta]``.", required=True, schema=numbers(3))


def map_schema(dimension: int, *, bounds: bool = True) -> dict[str, Any]:
    """The JSON Schema of ``[map]`` (``[unknown]``: ``bounds=False``) in 2 or 3 dimensions."""
    if dimension == 2:
        properties = {"circles": rows_of(3), "segments": rows_of(4)}
    else:
        properties = {"spheres": rows_of(4), "segments": rows_of(6), "triangles": rows_of(9)}
    if bounds:
        properties["bounds"] = {
            "type": "array", "items": numbers(dimension), "minItems": 2, "maxItems": 2
        }
    return {"type": "object", "properties": properties, "additionalProperties": False}


MAP_2D = Table(
    "[map]",
    "The obstacles and walls: ``circles = [[x, y, r], ...]`` [m], ``segments = [[x1, y1, x2, "
    "y2], ...]`` (walls, of non-zero length), ``bounds = [[xmin, ymin], [xmax, ymax]]`` (the "
    "walls of the workspace); at least one of them.",
    required=True,
    schema=map_schema(2),
)
MAP_3D = Table(
    "[map]",
    "The obstacles, z up: ``spheres = [[x, y, z, r], ...]``, ``segments = [[x1, y1, z1, x2, y2, "
    "z2], ...]``, ``triangles = [[9 numbers: the three vertices], ...]`` (non-degenerate), "
    "``bounds = [[xmin, ymin, zmin], [xmax, ymax, zmax]]`` [m], and ``[map.terrain]``; at least "
    "one of them.",
    required=True,
    schema=map_schema(3),
)
MAP_TERRAIN = Table(
    "[map.terrain]",
    "Optional: a height field added to the map's triangles.",
    fills="switchpot.kinds.tables:Terrain",
)
VEHICLE = Table(
    "[vehicle]",
    "The unicycle's physical constants (default Table 3.1).",
    fills="switchpot.models.unicycle:UnicycleParameters",
    base="switchpot.models.unicycle:UNICYCLE_TABLE_3_1",
)
CONTROL = Table(
    "[control]",
    "The unicycle's controller (default Table 3.1); ``Ri`` defaults to ``vehicle.Ri``.",
    fills="switchpot.vehicles.unicycle.gains:UnicycleControlParameters",
    base="switchpot.vehicles.unicycle.gains:UNICYCLE_CONTROL_TABLE_3_1",
)
SIMULATION = Table(
    "[simulation]",
    "The navigator's simulation and switching settings.",
    fills="switchpot.navigation.settings:NavigationSettings",
)


# -- the unicycle's tables -------------------------------------------------------------------
def unicycle_tables(
    source: str, data: dict
) -> tuple[UnicycleParameters, UnicycleControlParameters]:
    """``[vehicle]`` and ``[control]`` of the unicycle kinds; ``control.Ri`` defaults to the
    vehicle's."""
    vehicle = check.table(
        source, "vehicle", data.get("vehicle", {}), UnicycleParameters, UNICYCLE_TABLE_3_1
    )
    raw = data.get("control", {})
    extra = {} if isinstance(raw, dict) and "Ri" in raw else {"Ri": vehicle.Ri}
    control = check.table(
        source, "control", raw, UnicycleControlParameters, UNICYCLE_CONTROL_TABLE_3_1, extra=extra
    )
    return vehicle, control


def unicycle_run(
    source: str, data: dict, extra_keys: set[str], base: NavigationSettings, **simulation: Any
) -> tuple[Scene, np.ndarray, np.ndarray, UnicycleParameters, UnicycleControlParameters, Any]:
    """What navigation and kinematic files share: ``start``, ``goal``, ``[map]``,
    ``[vehicle]``, ``[control]`` and ``[simulation]`` (over ``base``, with ``simulation`` as
    :func:`check.table`'s keywords), in the field order of both scenario classes."""
    check.keys(
        source,
        "",
        data,
        {"kind", "name", "start", "goal", "map", "vehicle", "control", "simulation", *extra_keys},
        ("start", "goal", "map"),
    )
    start = check.vector(source, "start", data["start"], 3)
    goal = check.vector(source, "goal", data["goal"], 3)
    scene = map_2d(source, "map", data["map"])
    vehicle, control = unicycle_tables(source, data)
    settings = check.table(
        source, "simulation", data.get("simulation", {}), NavigationSettings, base, **simulation
    )
    return scene, start, goal, vehicle, control, settings
