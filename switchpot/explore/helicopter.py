"""Notebook 04's exploration: the helicopter's bubble gains ``kt`` and ``kv`` against their
certified intervals, and the flight in one bubble (Fig. 5.4).

The wing certifies (:mod:`switchpot.vehicles.helicopter.gains`,
:mod:`~switchpot.vehicles.helicopter.sampling`): ``kt`` above (5.25)'s
:func:`~switchpot.vehicles.helicopter.gains.kt_lower_bound` for the start (else it could leave
its bubble) and at most (5.42)'s :func:`~switchpot.vehicles.helicopter.gains.kt_upper_bound` for
the bubble (else the commanded force tilts beyond ``gamma_i``), and ``kv`` below (B.38)'s
:func:`~switchpot.vehicles.helicopter.sampling.kv_upper_bound` (the damping App. B's rate holds
for). :meth:`HelicopterGainExplorer.update` flags a gain outside its interval and flies: the
flight itself refuses a ``kt`` outside (5.25) or (5.42) with its message (that is what happens),
while a ``kv`` beyond (B.38) flies and its certificate shows the result.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from switchpot import codegen
from switchpot.certificates import describe
from switchpot.codegen.compiled import CompiledModel
from switchpot.errors import SwitchpotError
from switchpot.explore.ui import ExplorerUI, GainInterval, detached
from switchpot.vehicles.helicopter import plots
from switchpot.vehicles.helicopter.certificate import certificate
from switchpot.vehicles.helicopter.control import controller_for
from switchpot.vehicles.helicopter.flight import fly_bubble
from switchpot.vehicles.helicopter.gains import (
    HeliControlParameters,
    kt_lower_bound,
    kt_upper_bound,
)
from switchpot.vehicles.helicopter.sampling import kv_upper_bound
from switchpot.vehicles.helicopter.simulation import HeliRun

__all__ = ["HelicopterGainExplorer", "HelicopterGainUpdate"]


@dataclasses.dataclass(frozen=True)
class HelicopterGainUpdate:
    """One flight of :class:`HelicopterGainExplorer`.

    Attributes
    ----------
    gains : tuple of GainInterval
        ``kt`` and ``kv`` against their certified intervals.
    sampled : bool
        Sampled LLC/HLC (``dTl``, ``dTh``) instead of continuous.
    figure : matplotlib.figure.Figure
        Position over the radius and the Euler angles (Fig. 5.4a), or the refusal.
    run : HeliRun or None
    certificate : dict or None
        :func:`~switchpot.vehicles.helicopter.certificate.certificate` of the flight.
    error : str or None
        Why there is no flight (our error's message: the flight refuses a ``kt`` outside (5.25)
        or (5.42)).
    """

    gains: tuple[GainInterval, ...]
    sampled: bool
    figure: Figure
    run: HeliRun | None = None
    certificate: dict[str, Any] | None = None
    error: str | None = None

    @property
    def flagged(self) -> tuple[str, ...]:
        """The gains outside their certified intervals."""
        return tuple(g.name for g in self.gains if not g.inside)

    @property
    def text(self) -> str:
        """The report: each gain and its interval, then the flight's certificate."""
        lines = [f"{g.name} = {g.value:.4g} {g.unit}: {g.note}" for g in self.gains]
        if self.error is not None:
            return "\n".join([*lines, f"the flight refuses: {self.error}"])
        c = self.certificate
        lines += [
            f"{'sampled' if self.sampled else 'continuous'} flight of {c['simulated_time_s']:.0f}"
            f" s: max rho/Rb {c['max_rho']:.3f}, final offset "
            f"{100 * c['final_position_error_m']:.1f} cm, speed {c['final_speed_m_per_s']:.3f} m/s",
            f"certificate: {'holds' if c['holds'] else 'does not hold'}",
            *(f"  {describe(check)}" for check in c["checks"]),
        ]
        if "sample_times" in c:
            lines.append(f"  {describe(c['sample_times'])} (App. B, not counted in holds)")
        return "\n".join(lines)

    @property
    def notes(self) -> dict[str, str]:
        """Beside the ``kt`` and ``kv`` controls: their certified intervals and verdicts."""
        return {g.name: g.note for g in self.gains}


class HelicopterGainExplorer:
    """Fly one bubble (Fig. 5.4) with the gains ``kt`` and ``kv`` set.

    Parameters
    ----------
    compiled : CompiledModel, optional
        Default the Table 5.1 helicopter (from the model cache).
    parameters : HeliControlParameters, optional
        The other gains and periods (Table 5.1).
    rho0, v0 : array_like, shape (3,), optional
        Start offset over ``Rb`` and velocity [m/s] (Fig. 5.4's).
    Rb : float, optional
        Bubble radius [m]; default ``parameters.Rb``.
    duration : float, optional
        Simulated time [s].
    """

    def __init__(
        self,
        compiled: CompiledModel | None = None,
        parameters: HeliControlParameters = HeliControlParameters(),  # noqa: B008 (frozen)
        *,
        rho0: ArrayLike = (0.5, 0.3, -0.2),
        v0: ArrayLike = (0.05, -0.05, 0.04),
        Rb: float | None = None,
        duration: float = 40.0,
    ) -> None:
        self.compiled = compiled if compiled is not None else codegen.compile_named("helicopter")
        self.parameters = parameters
        self.rho0 = np.asarray(rho0, dtype=float)
        self.v0 = np.asarray(v0, dtype=float)
        self.Rb = parameters.Rb if Rb is None else float(Rb)
        self.duration = duration

    def intervals(self, kt: float, kv: float) -> tuple[GainInterval, GainInterval]:
        """``kt`` against (5.25) for the start and (5.42) for the bubble, ``kv`` against (B.38)
        at that ``kt``."""
        P, ctrl = self.parameters, controller_for(self.compiled, self.parameters)
        kt_lo = kt_lower_bound(
            ctrl.m, float(np.linalg.norm(self.v0)), float(np.linalg.norm(self.rho0)), P.lambda_u
        )
        kt_hi = kt_upper_bound(ctrl.m, ctrl.g, self.Rb, P.beta_h, P.lambda_u)
        kv_hi = kv_upper_bound(max(float(kt), 0.0), ctrl.m, self.Rb, P.lambda_u)
        return (
            GainInterval("kt", float(kt), kt_lo, kt_hi, "J", "(5.25), (5.42)", low_strict=True),
            GainInterval("kv", float(kv), 0.0, kv_hi, "N/(m/s)", "(B.38)", low_strict=True,
                         high_strict=True),
        )  # fmt: skip

    def update(self, kt: float, kv: float, sampled: bool = False) -> HelicopterGainUpdate:
        """Fly with ``kt`` [J] and ``kv`` [N/(m/s)], continuous or ``sampled``.

        Returns
        -------
        HelicopterGainUpdate
            Never raises for a setting the toolkit refuses: its message is ``error``.
        """
        gains = self.intervals(kt, kv)
        try:
            params = dataclasses.replace(self.parameters, kt=float(kt), kv=float(kv))
            run = fly_bubble(
                controller_for(self.compiled, params), self.rho0, self.v0, Rb=self.Rb,
                duration=self.duration, sampled=bool(sampled),
            )  # fmt: skip
        except SwitchpotError as error:
            figure = Figure(figsize=(9.0, 2.0), layout="constrained")
            figure.text(0.5, 0.5, f"the flight refuses: {error}", ha="center", va="center",
                        wrap=True)  # fmt: skip
            return HelicopterGainUpdate(gains, bool(sampled), figure, error=str(error))
        figure = detached(plots.plot_states(run))
        flagged = [g.name for g in gains if not g.inside]
        if flagged:
            figure.suptitle(f"{figure.get_suptitle()}: {', '.join(flagged)} NOT certified")
        return HelicopterGainUpdate(gains, bool(sampled), figure, run, certificate(run))

    def widgets(self, kt: float | None = None, kv: float | None = None, sampled: bool = False):
        """The ipywidgets UI: ``kt`` and ``kv`` sliders (logarithmic) with their certified
        intervals beside them, and continuous or sampled control.

        Parameters
        ----------
        kt, kv : float, optional
            The sliders' start; default Table 5.1's.
        sampled : bool, optional
        """
        import ipywidgets as w

        kt = self.parameters.kt if kt is None else kt
        kv = self.parameters.kv if kv is None else kv
        common = {"continuous_update": False, "style": {"description_width": "7em"}}
        controls = {
            "kt": w.FloatLogSlider(kt, base=10, min=-2.0, max=math.log10(5.0), step=0.01,
                                   description="kt (J)", readout_format=".3g", **common),
            "kv": w.FloatLogSlider(kv, base=10, min=-1.0, max=1.0, step=0.01,
                                   description="kv (N s/m)", readout_format=".3g", **common),
            "sampled": w.Checkbox(sampled, description="sampled (dTl, dTh)"),
        }  # fmt: skip
        return ExplorerUI(self.update, controls)
