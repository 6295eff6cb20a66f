"""A compiled model seen as a planar vehicle the switched potentials can drive:
:class:`PlanarVehicle` and :func:`planar_vehicle`.

What the navigator needs of a model beyond its compiled functions: where its position and heading
are in ``q`` (:class:`~switchpot.models.layout.PlanarLayout`), the radius ``Ri`` of the disc that
encloses it, which coordinates steer its heading, and the rest value and range of every other
coordinate. Checked once, when the vehicle is made: a model that cannot serve (not fully
actuated, no position found, no radius) is refused here with the condition and the remedy, not
deep inside a CasADi call.

Steering. A coordinate the heading's rate depends on (the tricycle's ``thetadot = v tan(beta) /
l``) is a *steering* coordinate: such a vehicle cannot turn in place, and a potential that
weighs its heading alone gives the steering no reason to move. The potentials of
:mod:`switchpot.navigation.potentials` therefore weigh the *steered heading* ``theta + beta``
(the heading of the steered wheel), which the steering input turns directly, as the unicycle's
turning input turns ``theta``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from switchpot.errors import LayoutError, SingularInputMatrixError, shown
from switchpot.fields import check_fields, field
from switchpot.models.layout import PlanarLayout, planar_layout

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel
    from switchpot.navigation.parameters import BubbleControlParameters
    from switchpot.navigation.settings import NavigationSettings

__all__ = [
    "DEFAULT_SPREAD",
    "NavigationProfile",
    "PlanarVehicle",
    "VehicleLayout",
    "planar_vehicle",
    "reference_points",
]

#: Half-width [rad or model units] of the barrier that keeps a coordinate other than the
#: position and heading near its rest value, unless given (57 deg: a steering angle stays well
#: away from the ``tan(beta)`` singularity at 90 deg).
DEFAULT_SPREAD = 1.0


@dataclasses.dataclass(frozen=True)
class PlanarVehicle:
    """A compiled, fully actuated reduced model with a planar position and a heading.

    Build it with :func:`planar_vehicle` (it checks the model); hashable, so bounds computed for
    it are cached per process.

    Attributes
    ----------
    model : CompiledModel
        State ``x = [q (n); nu (m)]``, ``m = n - k`` inputs (``B = (S^T E)^-1`` exists).
    layout : PlanarLayout
        Position and heading indices in ``q``.
    radius : float
        ``Ri`` [m], the disc centred at the position that encloses the vehicle.
    steering : tuple of int
        Indices in ``q`` of the coordinates the heading's rate depends on; the potentials weigh
        ``heading + sum(steering)``.
    rest : tuple of float
        Rest value of each of ``layout.others``.
    spread : tuple of float
        Half-width of each of ``layout.others``' barrier: ``|q_j - rest_j| < spread_j`` holds
        for the whole run (it is part of the bounded potential).
    rest_weight : float
        Weight of the rest terms in the potentials (dimensionless).
    offset : float
        Distance [m] of the *reference point* ahead of the position coordinates along the
        heading: the point the bubbles hold (the centre of the disc of radius ``radius``) and the
        potentials drive. 0 for the unicycle; the tricycle's steered wheel (``l``), where a
        car-like vehicle moves as a unicycle does (its velocity is along the steered heading,
        which the steering turns with the vehicle at rest).
    """

    model: CompiledModel
    layout: PlanarLayout
    radius: float
    steering: tuple[int, ...] = ()
    rest: tuple[float, ...] = ()
    spread: tuple[float, ...] = ()
    rest_weight: float = 1.0
    offset: float = 0.0
    free: float = 0.0

    @property
    def name(self) -> str:
        """The model's name."""
        return self.model.name

    @property
    def n(self) -> int:
        """Coordinates ``n``."""
        return self.layout.n

    @property
    def nx(self) -> int:
        """State size ``n + m``."""
        return self.model.nx

    @property
    def is_unicycle_like(self) -> bool:
        """``q = [x, y, heading]`` and no steering: the potentials are the unicycle's own."""
        return self.layout.is_pose and not self.steering and self.offset == 0.0

    def position(self, x: np.ndarray) -> np.ndarray:
        """The reference point [m] of state(s) ``x`` (last axis the state), shape ``(..., 2)``:
        the position coordinates, moved ``offset`` ahead along the heading."""
        return reference_points(x, self.layout.position, self.layout.heading, self.offset)

    def heading(self, x: np.ndarray) -> np.ndarray:
        """The *steered* heading [rad] of state(s) ``x``: the heading plus every steering
        coordinate (the heading of the steered wheel; the heading itself without steering). The
        potentials turn it, and a goal heading is reached in it."""
        x = np.asarray(x, dtype=float)
        heading = x[..., self.layout.heading]
        for j in self.steering:
            heading = heading + x[..., j]
        return heading

    def heading_rate(self, x: np.ndarray) -> float:
        """The steered heading's rate [rad/s] at state ``x``: rows ``heading`` and ``steering``
        of ``S(q) nu``."""
        q, nu = x[: self.n], x[self.n :]
        if self.is_unicycle_like and self.layout.m == 2:
            return float(nu[1])  # S's heading row is [0, 1]: exactly thetadot
        rates = np.asarray(self.model.S(q)).reshape(self.n, -1) @ nu
        return float(rates[self.layout.heading] + sum(rates[j] for j in self.steering))

    def state(self, pose: Sequence[float]) -> np.ndarray:
        """The state at rest with reference point and heading ``pose = [x, y, heading]`` (and the
        other coordinates at their rest values), or a full state (returned as given).

        Parameters
        ----------
        pose : sequence of float
            ``[x, y, heading]`` [m, m, rad] of the reference point, or a full state of length
            ``nx``.

        Returns
        -------
        numpy.ndarray
            Shape ``(nx,)``.
        """
        values = np.asarray(pose, dtype=float).ravel()
        if values.size == self.nx:
            return values.copy()
        x = np.zeros(self.nx)
        x[list(self.layout.others)] = self.rest
        # the pose is the reference point's: the position coordinates sit offset behind it
        back = self.offset * np.array([np.cos(values[2]), np.sin(values[2])])
        x[list(self.layout.position)] = values[:2] - back if self.offset else values[:2]
        x[self.layout.heading] = values[2]
        return x

    def describe(self) -> str:
        """One line: the model, its layout, radius, steering and rest values."""
        lay = self.layout
        parts = [
            f"{self.name}: position ({lay.coordinates[lay.position[0]]}, "
            f"{lay.coordinates[lay.position[1]]}), heading {lay.coordinates[lay.heading]}",
            f"Ri = {self.radius:g} m",
        ]
        if self.offset:
            parts.append(f"reference point {self.offset:g} m ahead of the position")
        if self.steering:
            parts.append("steering " + ", ".join(lay.coordinates[i] for i in self.steering))
        for name, r, s in zip(lay.other_names, self.rest, self.spread, strict=True):
            parts.append(f"{name} -> {r:g} (|{name} - {r:g}| < {s:g})")
        return "; ".join(parts)


def reference_points(
    x: np.ndarray, position: tuple[int, int], heading: int, offset: float
) -> np.ndarray:
    """The point ``offset`` [m] ahead of the position ``x[position]`` along the heading
    ``x[heading]``, for one state (shape ``(2,)``) or many (last axis the state, ``(..., 2)``).

    Shared by :meth:`PlanarVehicle.position` and
    :attr:`switchpot.navigation.results.NavigationResult.positions` (which keeps the indices and
    the offset, not the vehicle).
    """
    x = np.asarray(x, dtype=float)
    px, py = position
    if x.ndim == 1:  # one state: scalar maths (called several times per decision)
        return np.array(
            [x[px] + offset * math.cos(x[heading]), x[py] + offset * math.sin(x[heading])]
        )
    point = x[..., [px, py]]
    if offset == 0.0:
        return point
    return point + offset * np.stack([np.cos(x[..., heading]), np.sin(x[..., heading])], axis=-1)


def _steering(model: CompiledModel, layout: PlanarLayout) -> tuple[int, ...]:
    """The coordinates the heading's row of ``S(q)`` depends on."""
    q = ca.SX.sym("q", layout.n)
    row = model.S(q)[layout.heading, :]
    return tuple(j for j in layout.others if ca.depends_on(row, q[j]))


def planar_vehicle(
    model: CompiledModel,
    *,
    position: Sequence[str] | None = None,
    heading: str | None = None,
    radius: float | None = None,
    steering: Sequence[str] | None = None,
    rest: Mapping[str, float] | None = None,
    spread: Mapping[str, float] | None = None,
    rest_weight: float = 1.0,
    offset: float | str = 0.0,
    free: float = 0.0,
) -> PlanarVehicle:
    """Check a compiled model and describe it as a planar vehicle.

    Parameters
    ----------
    model : CompiledModel
        ``switchpot.codegen.compile(...)`` of a reduced nonholonomic model.
    position : sequence of two str, optional
        Position coordinates; default recognised by name (``x, y`` or ``xc, yc``).
    heading : str, optional
        Heading coordinate; default ``theta``.
    radius : float, optional
        ``Ri`` [m]; default the model's parameter ``Ri``.
    steering : sequence of str, optional
        Coordinates added to the heading in the potentials; default those the heading's rate
        depends on (read from ``S(q)``). ``[]`` turns it off.
    rest : mapping of str to float, optional
        Rest value of each other coordinate (default 0).
    spread : mapping of str to float, optional
        Barrier half-width of each other coordinate (default :data:`DEFAULT_SPREAD`).
    rest_weight : float, optional
        Weight of the rest terms (default 1).
    offset : float or str, optional
        Distance [m] of the reference point ahead of the position, or the name of the model
        parameter that holds it (the tricycle's ``"l"``); default 0.

    Returns
    -------
    PlanarVehicle

    Raises
    ------
    SingularInputMatrixError
        The model is not fully actuated (no ``B = (S^T E)^-1``).
    LayoutError
        No position or heading, no radius, or rest / spread / steering naming a coordinate the
        model does not have (or the position or heading).
    """
    if "B" not in model.functions:
        raise SingularInputMatrixError(
            f"{model.name} cannot be navigated by the potential law: it has no B = (S^T E)^-1 "
            f"(S^T E is not square and invertible: {model.nu} inputs for "
            f"{model.S.size2_out(0)} reduced speeds, or singular), so (2.22) cannot be solved "
            "for the inputs. Give the vehicle one independent input per reduced speed, or use "
            "the two-time-scale design of Sec. 2.4 (as the wheeled pendulum does)."
        )
    n = model.S.size1_in(0)
    if model.nx != n + model.S.size2_out(0):
        raise LayoutError(
            f"{model.name}: the state has {model.nx} entries but q has {n} and nu "
            f"{model.S.size2_out(0)}; the navigator needs x = [q; nu]."
        )
    layout = planar_layout(
        model.state_names, n, position=position, heading=heading, model_name=model.name
    )
    if radius is None:
        names = tuple(model.parameter_names)
        if "Ri" not in names:
            raise LayoutError(
                f"{model.name} has no parameter Ri (the radius of the disc that encloses it): "
                "give [vehicle] radius = ... [m] in the scenario file (radius= in Python)."
            )
        radius = float(model.parameter_values[names.index("Ri")])
    radius = float(radius)
    if not (math.isfinite(radius) and radius > 0):
        raise LayoutError(f"the robot radius Ri must be finite and > 0 m, got {shown(radius)}.")
    others = layout.other_names
    rests = layout.per_other(rest, 0.0, "[vehicle] rest", model.name)
    spreads = layout.per_other(spread, DEFAULT_SPREAD, "[vehicle] spread", model.name)
    if not all(s > 0 for s in spreads):
        raise LayoutError(f"[vehicle] spread must be > 0 for every coordinate, got {spreads}.")
    if steering is None:
        steer = _steering(model, layout)
    else:
        steer = tuple(layout.coordinates.index(s) for s in steering if s in others)
        missing = [s for s in steering if s not in others]
        if missing:
            raise LayoutError(
                f"[vehicle] steering names {', '.join(map(str, missing))}, not among the "
                f"coordinates other than the position and heading ({', '.join(others)})."
            )
    if not (math.isfinite(rest_weight) and rest_weight > 0):
        raise LayoutError(f"rest_weight must be finite and > 0, got {shown(rest_weight)}.")
    if isinstance(offset, str):
        names = tuple(model.parameter_names)
        if offset not in names:
            raise LayoutError(
                f"[vehicle] offset = {shown(offset)} is not a parameter of {model.name} "
                f"({', '.join(names)}); give a distance in m or one of those names."
            )
        offset = float(model.parameter_values[names.index(offset)])
    offset = float(offset)
    if not math.isfinite(offset):
        raise LayoutError(f"[vehicle] offset must be a finite distance [m], got {shown(offset)}.")
    if not 0.0 <= free < 1.0:
        raise LayoutError(f"[vehicle] free must be in [0, 1), got {shown(free)}.")
    return PlanarVehicle(
        model, layout, radius, steer, rests, spreads, float(rest_weight), offset, float(free)
    )


@dataclasses.dataclass(frozen=True)
class VehicleLayout:
    """How a model is navigated: the keys of a scenario file's ``[vehicle]`` table beside
    ``model`` and the physical parameters (all optional: by default read from the model). Each
    field's meaning is declared with it; :meth:`vehicle` applies them to a compiled model.
    """

    position: tuple[str, str] | None = field(
        None,
        checked=False,
        doc='The two position coordinates, e.g. ``["x", "y"]`` (default: ``x, y`` or ``xc, yc``, '
        "found by name).",
    )
    heading: str | None = field(
        None, checked=False, doc="The heading coordinate (default ``theta``)."
    )
    radius: float | None = field(
        None,
        gt=0,
        unit="m",
        doc="Radius ``Ri`` of the disc that encloses the vehicle (default the model's "
        "parameter ``Ri``).",
    )
    offset: float | None = field(
        None,
        unit="m",
        doc="Distance of the reference point (the disc's centre, which the bubbles hold) ahead "
        "of the position along the heading (default 0; the tricycle: its wheelbase ``l``, the "
        "steered wheel).",
    )
    steering: tuple[str, ...] | None = field(
        None,
        checked=False,
        doc="Coordinates added to the heading in the potentials (default: those the heading's "
        "rate depends on, read from ``S(q)``; ``[]``: none).",
    )
    rest: dict[str, float] | None = field(
        None,
        checked=False,
        doc="Rest value of each coordinate other than the position and heading, e.g. "
        "``{beta = 0.0}`` (default 0).",
    )
    spread: dict[str, float] | None = field(
        None,
        checked=False,
        doc="Half-width of each such coordinate's barrier: ``|q_j - rest_j| < spread_j`` holds "
        f"for the whole run (default {DEFAULT_SPREAD} each).",
    )
    rest_weight: float = field(
        1.0, gt=0, doc="Weight of the rest barriers in the potentials (dimensionless)."
    )
    free: float | None = field(
        None,
        ge=0,
        lt=1,
        doc="Fraction of each spread in which the rest barrier does not pull (0: it pulls to "
        "the rest value everywhere; default 0, the tricycle 0.7: its steering must stay free "
        "to turn the steered wheel at the goal).",
    )

    def __post_init__(self) -> None:
        check_fields(self, LayoutError)

    def vehicle(
        self, model: CompiledModel, *, radius: float | None = None, **defaults: object
    ) -> PlanarVehicle:
        """:func:`planar_vehicle` of ``model`` with these keys; ``defaults`` (e.g. the wing's
        ``offset="l"``, ``free=0.7``) fill the keys left unset.

        Parameters
        ----------
        model : CompiledModel
        radius : float, optional
            Used when :attr:`radius` is unset (a ``[control] Ri`` of the file).
        **defaults
            Keywords of :func:`planar_vehicle`.

        Returns
        -------
        PlanarVehicle
        """
        given = {
            name: getattr(self, name)
            for name in ("position", "heading", "radius", "offset", "steering", "rest", "spread",
                         "free")
            if getattr(self, name) is not None
        }
        keywords = {**defaults, **given, "rest_weight": self.rest_weight}
        if "radius" not in keywords and radius is not None:
            keywords["radius"] = radius
        return planar_vehicle(model, **keywords)


@dataclasses.dataclass(frozen=True)
class NavigationProfile:
    """A vehicle's navigation defaults, declared by its wing (``UNICYCLE_PROFILE``,
    ``TRICYCLE_PROFILE``): what a scenario's ``[control]``, ``[simulation]`` and ``[vehicle]``
    keys start from for that model.

    Attributes
    ----------
    control : BubbleControlParameters
        Its ``Ri`` is replaced by the vehicle's radius.
    settings : NavigationSettings
    layout : dict
        Keywords of :func:`planar_vehicle` the scenario's ``[vehicle]`` keys override (e.g.
        ``{"offset": "l", "free": 0.7}``).
    description : str
        One line for listings.
    """

    control: BubbleControlParameters
    settings: NavigationSettings
    layout: Mapping[str, object] = dataclasses.field(default_factory=dict)
    description: str = ""

