"""Where a planar vehicle's position and heading sit in its configuration: :class:`PlanarLayout`.

The navigator of :mod:`switchpot.navigation` and the vehicle NMPC planner of
:mod:`switchpot.nmpc` need to know which coordinates of ``q`` are the robot's position in the
plane and which is its heading; every other coordinate (a steering angle, a wheel angle) is one
they bring to a rest value. The layout is read from the coordinates' names (``x, y`` or ``xc,
yc``; ``theta``), or given (``[vehicle] position = ["x", "y"]``, ``heading = "theta"`` in a
scenario file). Names only: it works on a symbolic model and on a compiled one alike.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

from switchpot.errors import LayoutError, shown

__all__ = ["HEADING_NAMES", "POSITION_NAMES", "PlanarLayout", "planar_layout"]

#: Coordinate pairs recognised as the position, in order of preference.
POSITION_NAMES: tuple[tuple[str, str], ...] = (("x", "y"), ("xc", "yc"))

#: Coordinate names recognised as the heading.
HEADING_NAMES: tuple[str, ...] = ("theta",)


@dataclasses.dataclass(frozen=True)
class PlanarLayout:
    """The roles of a planar vehicle's coordinates ``q`` (state ``x = [q; nu]``).

    Attributes
    ----------
    coordinates : tuple of str
        Names of ``q`` in order, length ``n``.
    speeds : tuple of str
        Names of the reduced speeds ``nu``, length ``m``.
    position : tuple of int
        Indices in ``q`` of the position ``(x, y)`` [m].
    heading : int
        Index in ``q`` of the heading [rad].
    """

    coordinates: tuple[str, ...]
    speeds: tuple[str, ...]
    position: tuple[int, int]
    heading: int

    @property
    def n(self) -> int:
        """Number of coordinates ``n``."""
        return len(self.coordinates)

    @property
    def m(self) -> int:
        """Number of reduced speeds ``m``."""
        return len(self.speeds)

    @property
    def others(self) -> tuple[int, ...]:
        """Indices of the coordinates that are neither the position nor the heading."""
        used = {*self.position, self.heading}
        return tuple(i for i in range(self.n) if i not in used)

    @property
    def other_names(self) -> tuple[str, ...]:
        """Names of :attr:`others`."""
        return tuple(self.coordinates[i] for i in self.others)

    def per_other(
        self,
        values: Mapping[str, float] | None,
        default: float,
        what: str,
        model_name: str = "the model",
    ) -> tuple[float, ...]:
        """One value for each of :attr:`other_names`, from ``values`` by name (``default`` for
        those not named): rest values, barrier spreads.

        Parameters
        ----------
        values : mapping of str to float, optional
        default : float
        what : str
            What they are, for messages (``"[vehicle] rest"``).
        model_name : str, optional

        Returns
        -------
        tuple of float

        Raises
        ------
        LayoutError
            A name that is not one of the other coordinates, or a value that is not finite.
        """
        given = dict(values or {})
        unknown = sorted(set(given) - set(self.other_names))
        if unknown:
            applies = (
                ", ".join(self.other_names) or "none: the model has only a position and a heading"
            )
            raise LayoutError(
                f"{what} names {', '.join(map(str, unknown))}, not among the coordinates of "
                f"{model_name} other than the position and heading ({applies})."
            )
        try:
            out = tuple(float(given.get(name, default)) for name in self.other_names)
        except (TypeError, ValueError):
            out = (math.nan,)
        if not all(math.isfinite(v) for v in out):
            raise LayoutError(f"{what} must be finite numbers, got {shown(given)}.")
        return out

    @property
    def is_pose(self) -> bool:
        """Whether ``q`` is exactly ``[x, y, heading]`` in that order (the unicycle)."""
        return self.n == 3 and self.position == (0, 1) and self.heading == 2

    @property
    def state_names(self) -> tuple[str, ...]:
        """``coordinates + speeds``."""
        return self.coordinates + self.speeds


def planar_layout(
    state_names: Sequence[str],
    n_coordinates: int,
    *,
    position: Sequence[str] | None = None,
    heading: str | None = None,
    model_name: str = "the model",
) -> PlanarLayout:
    """The layout of a model whose state is ``[q (n_coordinates); nu]``.

    Parameters
    ----------
    state_names : sequence of str
        The state's names, ``q`` first (``CompiledModel.state_names``, or the names of
        ``VehicleModel.state``).
    n_coordinates : int
        ``n``, the length of ``q``.
    position : sequence of two str, optional
        The position coordinates' names; default the first pair of :data:`POSITION_NAMES`
        found.
    heading : str, optional
        The heading coordinate's name; default the first of :data:`HEADING_NAMES` found.
    model_name : str, optional
        For messages.

    Returns
    -------
    PlanarLayout

    Raises
    ------
    LayoutError
        No position or heading found, a given name that is not a coordinate, or a coordinate
        used twice.
    """
    names = tuple(str(s) for s in state_names)
    n = int(n_coordinates)
    if not 3 <= n <= len(names):
        raise LayoutError(
            f"{model_name} has {n} coordinates in a state of {len(names)}: a planar vehicle needs "
            "at least a position (2) and a heading."
        )
    coordinates, speeds = names[:n], names[n:]

    def index(name: object, role: str) -> int:
        if name not in coordinates:
            raise LayoutError(
                f"[vehicle] {role} = {shown(name)} is not a coordinate of {model_name}; its "
                f"coordinates are {', '.join(coordinates)}."
            )
        return coordinates.index(str(name))

    if position is None:
        pair = next((p for p in POSITION_NAMES if set(p) <= set(coordinates)), None)
        if pair is None:
            raise LayoutError(
                f"no position coordinates found in {model_name} (coordinates "
                f"{', '.join(coordinates)}): name them x, y (or xc, yc), or give them, e.g. "
                '[vehicle] position = ["px", "py"] in the scenario file.'
            )
        position = pair
    if isinstance(position, str) or len(position) != 2:
        raise LayoutError(
            f"[vehicle] position must be two coordinate names, e.g. [\"x\", \"y\"]; got "
            f"{shown(position)}."
        )
    if heading is None:
        heading = next((h for h in HEADING_NAMES if h in coordinates), None)
        if heading is None:
            raise LayoutError(
                f"no heading coordinate found in {model_name} (coordinates "
                f"{', '.join(coordinates)}): name it theta, or give it, e.g. "
                '[vehicle] heading = "psi".'
            )
    px, py = index(position[0], "position"), index(position[1], "position")
    h = index(heading, "heading")
    if len({px, py, h}) != 3:
        raise LayoutError(
            f"the position ({coordinates[px]}, {coordinates[py]}) and the heading "
            f"({coordinates[h]}) of {model_name} must be three different coordinates."
        )
    return PlanarLayout(coordinates, speeds, (px, py), h)
