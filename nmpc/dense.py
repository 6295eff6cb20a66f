"""The largest value of a signal on a whole band-limited plan, not only where it was enforced.

A plan's bounds are imposed at the sinc nodes (and check points); between them the
band-limited plan may exceed them (Fig. 6.5). :func:`refined_max` finds the largest value of a
signal over the whole horizon: on a uniform grid first, then by a bounded scalar search around
the largest grid maxima, so the result depends neither on the grid hitting the peak nor on it
containing the points where the bound is enforced. Every plan of :mod:`switchpot.nmpc` (the
wheeled pendulum's :meth:`~switchpot.nmpc.plan.IWPPlan.peak`, the vehicle plans of
:mod:`switchpot.nmpc.vehicle_plan`) measures its bounds with it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from switchpot.errors import ProblemDefinitionError, shown


def refined_max(
    value: Callable[[np.ndarray], np.ndarray],
    t_start: float,
    horizon: float,
    intervals: int,
    points_per_interval: int = 40,
    refine: int = 8,
) -> tuple[float, float]:
    """Largest ``value(t)`` for ``t`` in ``[t_start, t_start + horizon]`` and when it occurs.

    Parameters
    ----------
    value : callable
        ``times (m,) [s] -> values (m,)``, vectorised.
    t_start : float
        Start of the plan [s].
    horizon : float
        Length of the plan [s], ``> 0``.
    intervals : int
        Number of node intervals ``N`` of the plan (sets the grid density).
    points_per_interval : int, optional
        Grid points per node interval, ``>= 2``.
    refine : int, optional
        Number of grid maxima refined by a bounded scalar search (0: grid only).

    Returns
    -------
    tuple of float
        ``(max value, absolute time [s])``.

    Raises
    ------
    ProblemDefinitionError
        Bad grid density.
    """
    from scipy.optimize import minimize_scalar  # only here: scipy is slow to import

    if not (isinstance(points_per_interval, int) and points_per_interval >= 2):
        raise ProblemDefinitionError(
            f"points_per_interval = {shown(points_per_interval)} must be an integer >= 2."
        )
    n = intervals * points_per_interval + 1
    t = t_start + np.linspace(0.0, horizon, n)
    y = value(t)
    best = int(np.argmax(y))
    peak_value, peak_time = float(y[best]), float(t[best])
    inner = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] >= y[2:])) + 1
    h = t[1] - t[0]
    for i in inner[np.argsort(y[inner])[::-1][:refine]]:
        r = minimize_scalar(
            lambda s: -value(np.array([s]))[0],
            bounds=(t[i] - h, t[i] + h),
            method="bounded",
            options={"xatol": 1e-9 * max(1.0, horizon)},
        )
        if -r.fun > peak_value:
            peak_value, peak_time = float(-r.fun), float(r.x)
    return peak_value, peak_time
