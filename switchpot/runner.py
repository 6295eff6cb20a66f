"""Run a scenario of any kind end to end: plan, simulate, certify, write figures and a summary.

:func:`run_scenario` hands the scenario to its kind's runner (:data:`switchpot.kinds.KINDS`), so
a file and a built-in scenario take the same code path. The unicycle's own entry points
(:func:`~switchpot.kinds.navigation.navigate`,
:func:`~switchpot.kinds.navigation.run_unicycle_scenario`) live with its kind.

Outputs are written atomically (to a temporary name, then renamed), so an interrupted run never
leaves a half-written file behind; every runner writes only once its run has finished, so a
scenario refused by the planner or a controller writes nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from switchpot import kinds
from switchpot.scenario import AnyScenario

__all__ = ["run_scenario"]


def run_scenario(
    scenario: AnyScenario,
    out_dir: str | Path,
    *,
    gif: bool = False,
    progress: bool = False,
    sampled: bool | None = None,
) -> dict[str, Any]:
    """Run a scenario of any kind and write its outputs into ``out_dir``.

    Parameters
    ----------
    scenario : Scenario, KinematicScenario, ExperimentScenario, PendulumScenario,
        HelicopterScenario or NmpcScenario
        From :func:`switchpot.scenario.load_scenario_file` (or built by hand).
    out_dir : path
    gif : bool, optional
        Also write an animation.
    progress : bool, optional
        Progress bar (navigation only).
    sampled : bool, optional
        Helicopter: force the sampled (``True``) or continuous (``False``) loop; default the
        scenario's ``sampled``.

    Returns
    -------
    dict
        The JSON-able summary written to ``summary.json``, with ``files``; its ``certificate``
        (or, for several robots, each of ``robots[i]["certificate"]``) has a ``holds`` flag.

    Raises
    ------
    SwitchpotError
        Whatever the planner or the controllers refuse (no path, a start in an obstacle, an
        infeasible gain...); nothing is written then.
    TypeError
        Not a scenario of a registered kind.
    """
    return kinds.run(scenario, out_dir, gif=gif, progress=progress, sampled=sampled)
