"""What the explorers share: a gain against its certified interval, and the widget builder.

:class:`GainInterval` is one gain with the interval its wing certifies (the value, the ends,
whether each end is strict, the equations that give them) and the verdict. :class:`ExplorerUI`
is the ipywidgets UI of an explorer: its controls with a note beside each, the report and the
figure, re-drawn by the explorer's ``update`` on every change of a control (ipywidgets is
imported there, not with this module). An explorer's result is anything :class:`Shown`.
"""

from __future__ import annotations

import dataclasses
import html
import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Protocol

from switchpot.outputs import figure_png

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ExplorerUI", "GainInterval", "Shown", "detached"]

#: Resolution of the figure shown in the widgets (a notebook's stored figures use 72 dpi).
UI_DPI = 80


class Shown(Protocol):
    """What an explorer's ``update`` returns, as the UI reads it."""

    @property
    def figure(self) -> Figure: ...

    @property
    def text(self) -> str:
        """The report, a few lines."""
        ...

    @property
    def notes(self) -> Mapping[str, str]:
        """A short text to show beside the control of each name (a certified interval)."""
        ...


@dataclasses.dataclass(frozen=True)
class GainInterval:
    """A gain and the interval its wing certifies for it.

    Attributes
    ----------
    name : str
        The gain (``kSigma``, ``kt``, ``kv``).
    value : float
        The gain set.
    low, high : float
        The certified interval's ends (``high`` may be ``inf``).
    unit : str
    source : str
        What certifies it (the equations, e.g. ``"(5.25), (5.42)"``).
    low_strict, high_strict : bool
        Whether the gain must differ from that end (``low < value`` rather than ``<=``).
    """

    name: str
    value: float
    low: float
    high: float
    unit: str = ""
    source: str = ""
    low_strict: bool = False
    high_strict: bool = False

    @property
    def inside(self) -> bool:
        """The gain lies in its certified interval (and is a number)."""
        v = self.value
        above = v > self.low if self.low_strict else v >= self.low
        below = v < self.high if self.high_strict else v <= self.high
        return bool(math.isfinite(v) and above and below)

    @property
    def interval(self) -> str:
        """The interval as text, ``(0.02856, 1.576] J``."""
        unit = f" {self.unit}" if self.unit else ""
        return (
            f"{'(' if self.low_strict else '['}{self.low:.4g}, {self.high:.4g}"
            f"{')' if self.high_strict else ']'}{unit}"
        )

    @property
    def note(self) -> str:
        """The text beside the gain's control: the interval and the verdict."""
        verdict = "inside" if self.inside else "OUTSIDE: not certified"
        return f"certified {self.interval} by {self.source}: {verdict}"


def detached(fig: Figure) -> Figure:
    """``fig`` let go by pyplot (the plot functions of the wings draw through it): it is shown
    only where it is displayed, and slider moves do not pile up open figures."""
    import matplotlib.pyplot as plt

    plt.close(fig)
    return fig


class ExplorerUI:
    """The widgets of one explorer: its controls, a note beside each, the report and the
    figure, refreshed through ``update`` whenever a control's value changes.

    Display it (the last expression of a notebook cell) to show :attr:`box`; where widgets
    cannot be shown, its text stands in.

    Parameters
    ----------
    update : callable
        ``update(**values) -> Shown``, called with every control's value by its name.
    controls : mapping of str to ipywidgets.ValueWidget
        The controls, by the name of ``update``'s argument they set.

    Attributes
    ----------
    controls : dict of str to ipywidgets.ValueWidget
    notes : dict of str to ipywidgets.HTML
        Beside each control.
    report : ipywidgets.HTML
        The result's text.
    image : ipywidgets.Image
        The result's figure (PNG).
    box : ipywidgets.VBox
        All of them.
    result : Shown
        The last result.
    """

    def __init__(self, update: Callable[..., Shown], controls: Mapping[str, Any]) -> None:
        import ipywidgets as w

        self.update = update
        self.controls = dict(controls)
        self.notes = {name: w.HTML() for name in self.controls}
        self.report = w.HTML()
        self.image = w.Image(format="png")
        rows = [w.HBox([control, self.notes[name]]) for name, control in self.controls.items()]
        self.box = w.VBox([*rows, self.report, self.image])
        self.result: Shown | None = None
        self.refresh()
        for control in self.controls.values():
            control.observe(self.refresh, names="value")

    def refresh(self, change: object = None) -> Shown:
        """Call ``update`` with the controls' values and show its result."""
        result = self.update(**{name: c.value for name, c in self.controls.items()})
        self.result = result
        self.report.value = f"<pre>{html.escape(result.text)}</pre>"
        for name, note in self.notes.items():
            note.value = html.escape(result.notes.get(name, ""))
        self.image.value = figure_png(result.figure, dpi=UI_DPI)
        return result

    def _repr_mimebundle_(self, **kwargs: Any) -> dict[str, Any]:
        """:attr:`box`'s view, with a plain-text stand-in where no widget can be shown (a stored
        notebook read on the web, the documentation)."""
        bundle = dict(self.box._repr_mimebundle_(**kwargs))
        bundle["text/plain"] = (
            f"[{', '.join(self.controls)}: interactive controls, shown in a running notebook with "
            "ipywidgets; the cells below call the same callback with set values]"
        )
        return bundle
