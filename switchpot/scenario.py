"""Scenario files (TOML) for the unicycle navigation, and the built-in default maze.

A scenario names a map, a start and a goal pose, and optionally overrides the vehicle's
parameters, the control limits and the simulation settings::

    name = "corridor"
    start = [0.8, 0.8, 0.0]          # x [m], y [m], theta [rad]
    goal = [5.2, 3.2, 1.5708]

    [map]
    bounds = [[0.0, 0.0], [6.0, 4.0]]        # optional walls of the workspace
    circles = [[3.0, 2.0, 0.3]]              # x, y, radius [m]
    segments = [[2.0, 0.0, 2.0, 2.8]]        # x1, y1, x2, y2 [m]

    [vehicle]          # models.unicycle.UnicycleParameters fields: m, Iz, rw, bw, Ri
    m = 18.2

    [control]          # switchpot.bounds.UnicycleControlParameters: gamma, lam, tau_max,
    tau_max = 0.7      # U_KE_max, sigma_s, sigma_o, delta, alpha_hat_A = [a0, a1, k], ...

    [simulation]       # switchpot.switching.NavigationSettings: dt, decision_period, t_max,
    t_max = 600.0      # kp_fraction, directions, radial_steps, settle_speed, settle_heading

Every key is checked; a wrong one raises :class:`ScenarioError` naming the file, the key and
what was expected.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from models.errors import SwitchpotError
from models.unicycle import UNICYCLE_TABLE_3_1, UnicycleParameters
from switchpot.bounds import UNICYCLE_CONTROL_TABLE_3_1, UnicycleControlParameters
from switchpot.geometry import Scene
from switchpot.maps import default_maze
from switchpot.switching import NavigationSettings


class ScenarioError(SwitchpotError):
    """A malformed scenario file or an unknown built-in scenario."""


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A unicycle navigation problem.

    Attributes
    ----------
    name : str
    scene : Scene
    start, goal : numpy.ndarray
        ``[x, y, theta]`` [m, m, rad], shape ``(3,)``.
    vehicle : UnicycleParameters
    control : UnicycleControlParameters
    settings : NavigationSettings
    source : str
        File path or ``"built-in"``.
    """

    name: str
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    vehicle: UnicycleParameters = UNICYCLE_TABLE_3_1
    control: UnicycleControlParameters = UNICYCLE_CONTROL_TABLE_3_1
    settings: NavigationSettings = NavigationSettings()
    source: str = "built-in"


def default_scenario() -> Scenario:
    """The built-in maze (like Fig. 3.6) with Table 3.1; the goal heading is +y."""
    problem = default_maze()
    return Scenario(
        name="maze",
        scene=problem.scene,
        start=np.array([*problem.start, 0.0]),
        goal=np.array([*problem.goal, math.pi / 2]),
    )


BUILTIN = {"maze": default_scenario}


def _fail(source: str, key: str, message: str) -> ScenarioError:
    return ScenarioError(f"{source}: `{key}` {message}")


def _vector(source: str, key: str, value: Any, length: int) -> np.ndarray:
    if (
        not isinstance(value, list)
        or len(value) != length
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise _fail(source, key, f"must be a list of {length} numbers, got {value!r}.")
    try:
        out = np.array(value, dtype=float)
    except OverflowError:  # a TOML integer beyond float range (10**400)
        raise _fail(source, key, f"must be finite, got {value!r}.") from None
    if not np.isfinite(out).all():
        raise _fail(source, key, f"must be finite, got {value!r}.")
    return out


def _rows(source: str, key: str, value: Any, width: int) -> np.ndarray:
    if not isinstance(value, list):
        raise _fail(source, key, f"must be a list of [{width} numbers] rows, got {value!r}.")
    return np.array(
        [_vector(source, f"{key}[{i}]", row, width) for i, row in enumerate(value)], dtype=float
    ).reshape(-1, width)


def _overrides(source: str, table: str, value: Any, cls: type) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _fail(source, table, f"must be a table of {cls.__name__} fields.")
    names = {f.name: f for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {}
    defaults = cls()
    for key, v in value.items():
        if key not in names:
            raise _fail(source, f"{table}.{key}", f"is unknown; known keys: {sorted(names)}.")
        default = getattr(defaults, key)
        expected = type(default) if key != "Ri" else float
        if expected is tuple:
            # e.g. the damping schedules alpha_hat_A = [a0, a1, k]
            out[key] = tuple(_vector(source, f"{table}.{key}", v, len(default)))
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise _fail(source, f"{table}.{key}", f"must be a number, got {v!r}.")
        try:
            float(v)
        except OverflowError:  # a TOML integer beyond float range (10**400)
            raise _fail(source, f"{table}.{key}", f"is too large, got {v!r}.") from None
        if expected is int:
            # int(2.5) would truncate silently, int(nan) / int(inf) raise bare ValueError /
            # OverflowError
            if not (isinstance(v, int) or (math.isfinite(v) and v == int(v))):
                raise _fail(source, f"{table}.{key}", f"must be a whole number, got {v!r}.")
            out[key] = int(v)
        else:
            out[key] = float(v)
    return out


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file.

    Parameters
    ----------
    path : path
        The ``.toml`` file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Unreadable file, invalid TOML, a missing, unknown or ill-typed key, or parameters out of
        range (the message names the file and the key).
    """
    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the scenario file ({exc}).") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{source}: not a UTF-8 text file, so not TOML ({exc}).") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML ({exc}).") from exc
    known = {"name", "start", "goal", "map", "vehicle", "control", "simulation"}
    for key in data:
        if key not in known:
            raise _fail(source, key, f"is unknown; known keys: {sorted(known)}.")
    for key in ("start", "goal", "map"):
        if key not in data:
            raise _fail(source, key, "is missing.")
    start = _vector(source, "start", data["start"], 3)
    goal = _vector(source, "goal", data["goal"], 3)
    raw_map = data["map"]
    if not isinstance(raw_map, dict):
        raise _fail(source, "map", "must be a table with circles / segments / bounds.")
    for key in raw_map:
        if key not in {"circles", "segments", "bounds"}:
            raise _fail(source, f"map.{key}", "is unknown; known keys: bounds, circles, segments.")
    circles = _rows(source, "map.circles", raw_map.get("circles", []), 3)
    segments = _rows(source, "map.segments", raw_map.get("segments", []), 4)
    bounds = None
    if "bounds" in raw_map:
        b = _rows(source, "map.bounds", raw_map["bounds"], 2)
        if b.shape != (2, 2) or not (b[0] < b[1]).all():
            raise _fail(
                source, "map.bounds", "must be [[xmin, ymin], [xmax, ymax]] with min < max."
            )
        bounds = (b[0], b[1])
    if (circles[:, 2] <= 0).any() if len(circles) else False:
        raise _fail(source, "map.circles", "radii must be > 0.")
    for i, (x1, y1, x2, y2) in enumerate(segments):
        if x1 == x2 and y1 == y2:
            # a wall of zero length is almost surely a typo (a post is a small circle)
            raise _fail(
                source, f"map.segments[{i}]", "has zero length; give two distinct end points."
            )
    if not len(circles) and not len(segments) and bounds is None:
        raise _fail(source, "map", "has no obstacles and no bounds; give at least one.")
    try:
        scene = Scene(
            2,
            ball_centres=circles[:, :2] if len(circles) else None,
            ball_radii=circles[:, 2] if len(circles) else None,
            segments=segments.reshape(-1, 2, 2) if len(segments) else None,
            bounds=bounds,
        )
        vehicle = UNICYCLE_TABLE_3_1.replace(
            **_overrides(source, "vehicle", data.get("vehicle", {}), UnicycleParameters)
        )
        control_overrides = _overrides(
            source, "control", data.get("control", {}), UnicycleControlParameters
        )
        control_overrides.setdefault("Ri", vehicle.Ri)
        control = dataclasses.replace(UNICYCLE_CONTROL_TABLE_3_1, **control_overrides)
        settings = dataclasses.replace(
            NavigationSettings(),
            **_overrides(source, "simulation", data.get("simulation", {}), NavigationSettings),
        )
    except ScenarioError:
        raise
    except SwitchpotError as exc:
        raise ScenarioError(f"{source}: {exc}") from exc
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str):
        raise _fail(source, "name", f"must be a string, got {name!r}.")
    return Scenario(name, scene, start, goal, vehicle, control, settings, source)


def resolve_scenario(spec: str | None) -> Scenario:
    """A built-in scenario name (``maze``) or a path to a TOML file; ``None`` is the default."""
    if spec is None or spec in BUILTIN:
        return BUILTIN[spec or "maze"]()
    if spec.endswith(".toml") or Path(spec).exists():
        return load_scenario(spec)
    raise ScenarioError(
        f"unknown scenario {spec!r}: give a built-in name ({', '.join(sorted(BUILTIN))}) or the "
        "path of a .toml scenario file."
    )
