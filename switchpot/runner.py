"""Run a scenario end to end: plan, navigate, certify, write figures and a summary.

:func:`run_scenario` runs a scenario of any kind (:mod:`switchpot.scenario`): the unicycle
navigation here (:func:`run_unicycle_scenario`), the other kinds through the runners of their
built-in scenarios (:func:`switchpot.vehicles.unicycle.jobs.run_experiment_problem`,
:func:`switchpot.vehicles.wheeled_pendulum_scenarios.run_crossing`,
:func:`switchpot.vehicles.helicopter_jobs.run_heli_path`), so a file and a built-in scenario
take the same code path.

Outputs are written atomically (to a temporary name, then renamed), so an interrupted run never
leaves a half-written file behind; and :func:`run_unicycle_scenario` renders every output before
it writes any, so a run that fails (bad input, a diverged simulation, a plotting error) writes
nothing at all. The other runners write only once their run has finished, so a scenario refused
by the planner or a controller writes nothing either.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from switchpot import codegen, models
from switchpot.models.errors import shown
from switchpot.outputs import figure_png, remove_stale_staging, staging_prefix, write_atomically
from switchpot.scenario import (
    AnyScenario,
    ExperimentScenario,
    HelicopterScenario,
    KinematicScenario,
    NmpcScenario,
    PendulumScenario,
    Scenario,
)
from switchpot.switching import NavigationResult, UnicycleNavigator


def navigate(scenario: Scenario, *, progress: bool = False) -> NavigationResult:
    """Plan and simulate ``scenario``; returns the :class:`NavigationResult`."""
    compiled = codegen.compile(models.get("unicycle", **scenario.vehicle.as_dict()))
    navigator = UnicycleNavigator(compiled, scenario.scene, scenario.control, scenario.settings)
    return navigator.run(scenario.start, scenario.goal, progress=progress)


def summary(scenario: Scenario, result: NavigationResult, setup_time: float) -> dict[str, Any]:
    """JSON-able summary: the certificate, timings and the plan's size."""
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "certificate": result.certificate.as_dict(),
        # what failed and by how much (empty when the certificate holds), as in experiment runs
        "violations": result.certificate.violations,
        "plan_bubbles": len(result.plan),
        "setup_time_s": setup_time,
        "simulated_time_s": float(result.t[-1]),
        "wall_time_s": result.wall_time,
        "real_time_factor": result.real_time_factor,
        "mode_start_times_s": result.mode_times(),
        "final_state": result.x[-1].tolist(),
    }


def run_unicycle_scenario(
    scenario: Scenario, out_dir: str | Path, *, gif: bool = False, progress: bool = False
) -> dict[str, Any]:
    """Plan, navigate and write ``map.png`` (Fig. 3.6a), ``limits.png`` (Fig. 3.6b),
    ``summary.json`` and optionally ``navigation.gif`` into ``out_dir``.

    Parameters
    ----------
    scenario : Scenario
    out_dir : path
    gif : bool, optional
        Also write an animation (a few seconds more).
    progress : bool, optional
        Progress bar over simulated time.

    Returns
    -------
    dict
        The summary written to ``summary.json`` plus the list of files.
    """
    from switchpot import plots

    out = Path(out_dir)
    start = time.perf_counter()
    result = navigate(scenario, progress=progress)
    total = time.perf_counter() - start
    info = summary(scenario, result, setup_time=max(total - result.wall_time, 0.0))
    # Everything is rendered before anything is written: a failure on the way leaves `out`
    # untouched instead of holding map.png without its summary.
    outputs = {
        "map.png": figure_png(plots.plot_navigation_map(scenario.scene, result)),
        "limits.png": figure_png(plots.plot_limits(result)),
    }
    names = [*outputs, *(["navigation.gif"] if gif else []), "summary.json"]
    info["files"] = [str(out / name) for name in names]
    outputs["summary.json"] = json.dumps(info, indent=2).encode()
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(out)
    with tempfile.TemporaryDirectory(prefix=staging_prefix(), dir=out) as tmp:
        staged = Path(tmp)
        if gif:  # the animation writes a file itself: stage it next to the others
            plots.animate_navigation(scenario.scene, result, staged / "navigation.gif")
        for name, data in outputs.items():
            (staged / name).write_bytes(data)  # plain open(): the usual permissions
        for name in names:
            os.replace(staged / name, out / name)
    if not gif:
        # an animation of an earlier run would pass for this run's
        (out / "navigation.gif").unlink(missing_ok=True)
    return info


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
    """
    out = Path(out_dir)
    if isinstance(scenario, Scenario):
        return run_unicycle_scenario(scenario, out, gif=gif, progress=progress)
    if isinstance(scenario, KinematicScenario):
        from switchpot.vehicles.unicycle.jobs import run_kinematic_problem

        return run_kinematic_problem(
            scenario.name,
            scenario.scene,
            scenario.start,
            scenario.goal,
            out,
            parameters=scenario.control,
            settings=scenario.settings,
            limits=scenario.limits,
            model=codegen.compile(models.get("unicycle", **scenario.vehicle.as_dict())),
            source=scenario.source,
        )
    if isinstance(scenario, ExperimentScenario):
        from switchpot.vehicles.unicycle.jobs import run_experiment_problem

        model = codegen.compile(models.get("unicycle", **scenario.vehicle.as_dict()))
        return run_experiment_problem(
            scenario.name,
            scenario.known,
            scenario.unknown,
            scenario.tasks,
            out,
            parameters=scenario.control,
            settings=scenario.settings,
            model=model,
            gif=gif,
            source=scenario.source,
        )
    if isinstance(scenario, PendulumScenario):
        from switchpot.vehicles.wheeled_pendulum_scenarios import run_crossing

        return run_crossing(
            scenario.name,
            scenario.scene,
            scenario.start,
            scenario.goal,
            out,
            settings=scenario.settings,
            parameters=scenario.vehicle,
            plant=dict(scenario.plant),
            gains=scenario.gains,
            gif=gif,
            source=scenario.source,
        )
    if isinstance(scenario, HelicopterScenario):
        from switchpot.vehicles.helicopter_jobs import run_heli_path

        return run_heli_path(
            scenario.name,
            scenario.scene,
            scenario.start,
            scenario.goal,
            out,
            sampled=scenario.sampled if sampled is None else sampled,
            settings=scenario.settings,
            params=scenario.control,
            compiled=codegen.compile(models.get("helicopter", **scenario.vehicle.as_dict())),
            gif=gif,
            source=scenario.source,
        )
    if isinstance(scenario, NmpcScenario):
        return run_nmpc_plan(scenario, out)
    raise TypeError(f"not a scenario: {shown(scenario)}")


def run_nmpc_plan(scenario: NmpcScenario, out_dir: str | Path) -> dict[str, Any]:
    """Plan, track and plot one sinc-collocation NMPC problem (``kind = "nmpc"``).

    :func:`switchpot.nmpc.nmpc_iwp` on the scenario's
    :class:`~switchpot.nmpc.problems.IWPPlanParameters`, with a
    ``certificate`` of :func:`switchpot.nmpc.jobs.plan_certificate`: it holds when IPOPT solved
    the plan *and* the torque and pitch bounds hold on the whole band-limited plan, not only at
    the nodes (so node-only plans, ``check_points = 0``, do not hold).

    Parameters
    ----------
    scenario : NmpcScenario
    out_dir : path
        Figs. 6.2-6.6 as PNG and ``summary.json``.

    Returns
    -------
    dict
        :func:`switchpot.nmpc.nmpc_iwp`'s summary, with ``scenario``, ``source``, ``certificate``
        and
        ``files``.
    """
    import dataclasses

    from switchpot import nmpc
    out = Path(out_dir)
    options = {
        f.name: getattr(scenario.plan, f.name)
        for f in dataclasses.fields(scenario.plan)
        if f.name != "goal"
    }
    info = nmpc.nmpc_iwp(
        scenario.plan.goal,
        out,
        **options,
        early_iterations=scenario.job.early_iterations,
        perturbation=scenario.job.perturbation,
    )
    # the verdict is nmpc's own (nmpc.jobs.plan_certificate), as for `switchpot nmpc iwp`
    info = {"scenario": scenario.name, "source": scenario.source, **info}
    info["files"] = [*info.get("figures", {}).values(), str(out / "summary.json")]
    write_atomically(out / "summary.json", json.dumps(info, indent=2, default=str).encode())
    return info
