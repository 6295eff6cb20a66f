"""Notebook 03's exploration: the position controller's gain ``kSigma`` against its certified
interval, and the run it gives.

The position controller of Sec. 4.6 certifies ``kSigma`` at the start
(:func:`~switchpot.vehicles.wheeled_pendulum.simulation.k_sigma_certified`, design choice 3 of
:mod:`switchpot.vehicles.wheeled_pendulum`): within ``[k_lo, k_hi]`` the higher level's
equation (4.76) has a root inside ``|alpha_r| <= alpha_max`` all along, even with ``kv = 0``.
:meth:`PendulumGainExplorer.update` runs the controller with the ``kSigma`` set (kept for the
whole run), flags it when it lies outside that interval, and measures what the interval
promises: how long (4.76) had no root inside the bound (the reference pitch held at
``alpha_max``), the largest pitch against ``alpha_m``, and whether the robot got there.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from switchpot.errors import SwitchpotError
from switchpot.explore.ui import ExplorerUI, GainInterval, detached
from switchpot.vehicles.wheeled_pendulum import plots
from switchpot.vehicles.wheeled_pendulum.control import APPROACH
from switchpot.vehicles.wheeled_pendulum.gains import PositionGains
from switchpot.vehicles.wheeled_pendulum.simulation import (
    PendulumRun,
    k_sigma_certified,
    simulate_position,
)

__all__ = ["PendulumGainExplorer", "PendulumGainUpdate"]

#: Where the certified interval of ``kSigma`` comes from.
K_SIGMA_SOURCE = "(4.64), (4.77)"


@dataclasses.dataclass(frozen=True)
class PendulumGainUpdate:
    """One position run of :class:`PendulumGainExplorer`.

    Attributes
    ----------
    gain : GainInterval or None
        ``kSigma`` and its certified interval at the start (``None`` when refused).
    chosen : float or None
        The ``kSigma`` the controller picks by itself (``min(k_sigma_safety k_hi,
        k_sigma_max)``) [1/s^2].
    alpha_m : float
        The pitch limit [rad].
    figure : matplotlib.figure.Figure
        Distance to the target, pitch against ``+-alpha_m`` (dashed) and the reference's bound
        ``+-alpha_max`` (dotted), and speed.
    run : PendulumRun or None
    saturated_s : float or None
        Time of the approach during which (4.76) had no root inside ``|alpha_r| <= alpha_max``
        (the reference held at the bound) [s]: none is certified inside the interval.
    error : str or None
        Why the setting was refused (our error's message).
    """

    gain: GainInterval | None
    chosen: float | None
    alpha_m: float
    figure: Figure
    run: PendulumRun | None = None
    saturated_s: float | None = None
    error: str | None = None

    @property
    def reached(self) -> bool:
        """The run ended with the terminal manoeuvre done (at the target, turned)."""
        return self.run is not None and self.run.events[-1][1].startswith("done")

    @property
    def text(self) -> str:
        """The report: the gain and its interval, then what the run did."""
        if self.error is not None:
            return f"refused: {self.error}"
        run, g = self.run, self.gain
        e = run.x[-1]
        return "\n".join([
            f"kSigma = {g.value:.4g} 1/s^2: {g.note} (the controller would pick "
            f"{self.chosen:.4g})",
            f"{'reached' if self.reached else 'not done'} after {run.duration:.1f} s, final "
            f"distance {1e3 * math.hypot(e[0], e[1]):.1f} mm",
            f"max |alpha| {math.degrees(run.max_abs_alpha):.2f} deg (limit alpha_m = "
            f"{math.degrees(self.alpha_m):.2f} deg); (4.76) without a root inside the pitch "
            f"bound for {self.saturated_s:.1f} s of the approach",
        ])  # fmt: skip

    @property
    def notes(self) -> dict[str, str]:
        """Beside the ``kSigma`` control: its certified interval and the verdict."""
        return {"k_sigma": "refused (see below)" if self.gain is None else self.gain.note}


class PendulumGainExplorer:
    """Run the position controller of Sec. 4.6 with a fixed ``kSigma``.

    Parameters
    ----------
    x0 : array_like, shape (7,), optional
        Start (default ``(2, 1)`` at rest, heading 0: the first run of notebook 03).
    target : array_like, shape (2,), optional
    heading : float or None, optional
        Final heading [rad].
    gains : PositionGains, optional
    duration : float, optional
        Longest run [s].
    """

    def __init__(
        self,
        x0: ArrayLike = (2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        target: ArrayLike = (0.0, 0.0),
        heading: float | None = 0.0,
        *,
        gains: PositionGains = PositionGains(),  # noqa: B008 (frozen, immutable)
        duration: float = 90.0,
    ) -> None:
        self.x0 = np.asarray(x0, dtype=float)
        self.target = np.asarray(target, dtype=float)
        self.heading = heading
        self.gains = gains
        self.duration = duration

    def certified(self, alpha_m: float) -> tuple[float, float, float]:
        """``(k_lo, k_hi, chosen)``: the certified interval of ``kSigma`` at the start and the
        controller's own choice in it [1/s^2] (:func:`k_sigma_certified`, which raises on a bad
        ``alpha_m``)."""
        return k_sigma_certified(self.x0, self.target, alpha_m=alpha_m, gains=self.gains)

    def update(self, k_sigma: float, alpha_m: float = math.radians(20.0)) -> PendulumGainUpdate:
        """Run with ``kSigma = k_sigma`` [1/s^2] and the pitch limit ``alpha_m`` [rad].

        Returns
        -------
        PendulumGainUpdate
            Never raises for a setting the toolkit refuses: its message is ``error``.
        """
        try:
            k_lo, k_hi, chosen = self.certified(alpha_m)
            # kSigma > 0 however low k_lo (0 without a bubble to stay in)
            gain = GainInterval(
                "kSigma", float(k_sigma), k_lo, k_hi, "1/s^2", K_SIGMA_SOURCE,
                low_strict=k_lo == 0.0,
            )  # fmt: skip
            run = simulate_position(
                self.x0, self.target, self.heading, alpha_m=alpha_m, gains=self.gains,
                duration=self.duration, k_sigma=k_sigma,
            )  # fmt: skip
        except SwitchpotError as error:
            figure = Figure(figsize=(6.4, 2.0), layout="constrained")
            figure.text(0.5, 0.5, f"refused: {error}", ha="center", va="center", wrap=True)
            return PendulumGainUpdate(None, None, float(alpha_m), figure, error=str(error))
        alpha_max = self.gains.alpha_margin * run.alpha_m
        approach = run.monitor["mode"] == APPROACH
        at_bound = np.abs(run.monitor["alpha_star"]) >= alpha_max * (1.0 - 1e-9)
        dt = float(run.t[1] - run.t[0])
        label = f"kSigma = {gain.value:.4g} ({'certified' if gain.inside else 'NOT certified'})"
        figure = detached(plots.plot_position_signals({label: run}))
        for sign in (-1.0, 1.0):  # where the reference pitch is held when (4.76) has no root
            figure.axes[1].axhline(sign * math.degrees(alpha_max), color="tab:red", lw=0.7, ls=":")
        return PendulumGainUpdate(
            gain, chosen, run.alpha_m, figure, run, dt * float(np.sum(approach & at_bound))
        )

    def widgets(self, k_sigma: float | None = None, alpha_m: float = math.radians(20.0)):
        """The ipywidgets UI: a ``kSigma`` slider (logarithmic, 0.01 to 10) with its certified
        interval beside it, and the pitch limit ``alpha_m`` [rad].

        Parameters
        ----------
        k_sigma : float, optional
            The slider's start; default the controller's own choice.
        alpha_m : float, optional
        """
        import ipywidgets as w

        if k_sigma is None:
            k_sigma = self.certified(alpha_m)[2]
        common = {"continuous_update": False, "style": {"description_width": "7em"}}
        controls = {
            "k_sigma": w.FloatLogSlider(k_sigma, base=10, min=-2.0, max=1.0, step=0.01,
                                        description="kSigma (1/s^2)", readout_format=".3g",
                                        **common),
            "alpha_m": w.FloatSlider(alpha_m, min=0.05, max=1.4, step=0.01,
                                     description="alpha_m (rad)", **common),
        }  # fmt: skip
        return ExplorerUI(self.update, controls)
