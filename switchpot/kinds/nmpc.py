"""``kind = "nmpc"``: one sinc-collocation plan of the wheeled pendulum (Ch. 6, Table 6.1),
tracked; no built-in here (``switchpot nmpc`` runs the chapter's plans and receding-horizon
runs).

Its file format is in ``docs/SCENARIO_FILES.md`` (its :attr:`Kind.tables`); the run is
:func:`run_nmpc_plan`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from switchpot import scenario_fields as check
from switchpot.kinds.kind import Kind, Table, numbers
from switchpot.outputs import write_atomically
from switchpot.results import UNITS, UNKNOWN_UNIT, trajectory_files
from switchpot.summary import write_summary

if TYPE_CHECKING:
    from switchpot.nmpc.jobs import PlanJobSettings
    from switchpot.nmpc.problems import IWPPlanParameters

__all__ = ["KIND", "NmpcScenario", "run_nmpc_plan", "tracking_columns"]


@dataclasses.dataclass(frozen=True)
class NmpcScenario:
    """One sinc-collocation plan of the wheeled pendulum, tracked (``kind = "nmpc"``).

    Attributes
    ----------
    name : str
    plan : IWPPlanParameters
        With the file's ``goal`` [m].
    job : PlanJobSettings
    source : str
    """

    name: str
    plan: IWPPlanParameters
    job: PlanJobSettings
    source: str = "built-in"
    kind: ClassVar[str] = "nmpc"


def read(source: str, data: dict, name: str) -> NmpcScenario:
    """An NMPC file's table (see :mod:`switchpot.scenario`) as an :class:`NmpcScenario`."""
    from switchpot.nmpc.jobs import PlanJobSettings
    from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, IWPPlanParameters

    check.keys(source, "", data, {"kind", "name", "goal", "plan", "job"}, ("goal",))
    goal = check.vector(source, "goal", data["goal"], 2)
    plan = check.table(
        source,
        "plan",
        data.get("plan", {}),
        IWPPlanParameters,
        IWP_PLAN_TABLE_6_1,
        exclude={"goal": "give the top-level goal = [x, y]"},
        extra={"goal": (float(goal[0]), float(goal[1]))},
    )
    job = check.table(source, "job", data.get("job", {}), PlanJobSettings, PlanJobSettings())
    return NmpcScenario(name, plan, job, source)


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
        Figs. 6.2-6.6 as PNG, the tracked loop's ``trajectory.npz`` and ``trajectory.csv``
        (:func:`tracking_columns`) and ``summary.json``.

    Returns
    -------
    dict
        :func:`switchpot.nmpc.nmpc_iwp`'s summary, with ``scenario``, ``source``, ``certificate``
        and
        ``files``.
    """
    from switchpot import nmpc

    out = Path(out_dir)
    options = {
        f.name: getattr(scenario.plan, f.name)
        for f in dataclasses.fields(scenario.plan)
        if f.name != "goal"
    }
    results: dict[str, Any] = {}
    info = nmpc.nmpc_iwp(
        scenario.plan.goal,
        out,
        **options,
        early_iterations=scenario.job.early_iterations,
        perturbation=scenario.job.perturbation,
        results=results,
    )
    # the verdict is nmpc's own (nmpc.jobs.plan_certificate), as for `switchpot nmpc iwp`
    info = {"scenario": scenario.name, "source": scenario.source, **info}
    columns, units = tracking_columns(results["tracked"])
    trajectory = []
    for name, data in trajectory_files(columns, units).items():
        write_atomically(out / name, data)
        trajectory.append(str(out / name))
    info["files"] = [*info.get("figures", {}).values(), *trajectory, str(out / "summary.json")]
    return write_summary(out, info)


def tracking_columns(tracked: Any) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The columns of a tracked plan's trajectory files, and their units.

    Parameters
    ----------
    tracked : switchpot.nmpc.tracking.TrackingResult
        The plan followed by the simulated closed loop (feed-forward + PD).

    Returns
    -------
    columns : dict of str to numpy.ndarray
        ``t``, the simulated states (``xo, yo, theta, alpha, alphadot, v, thetadot``), the
        torques ``tau_r, tau_l`` (held on ``[t_k, t_k+1)``: the last row is NaN) and the
        tracking errors ``{state}_error`` (simulated minus planned).
    units : dict of str to str
        Column name -> unit (:data:`switchpot.results.UNITS`, the errors in their state's).
    """
    from switchpot.nmpc.problems import IWP_STATE

    trajectory = tracked.trajectory
    t = np.asarray(trajectory.t, dtype=float)
    x = np.asarray(trajectory.x, dtype=float)
    tau = np.asarray(trajectory.tau, dtype=float)
    # the torque of the last interval ends at the last time: that sample has none of its own
    tau = np.vstack([tau, np.full((t.size - tau.shape[0], tau.shape[1]), np.nan)])
    columns = {"t": t}
    columns.update({name: x[:, i] for i, name in enumerate(IWP_STATE)})
    columns.update({"tau_r": tau[:, 0], "tau_l": tau[:, 1]})
    units = dict(UNITS)
    for name, error in tracked.errors.items():
        columns[f"{name}_error"] = np.asarray(error, dtype=float)
        units[f"{name}_error"] = UNITS.get(name, UNKNOWN_UNIT)
    return columns, units


def _run(
    scenario: NmpcScenario, out: Path, *, gif: bool, progress: bool, sampled: bool | None
) -> dict[str, Any]:
    return run_nmpc_plan(scenario, out)


def _nmpc_plan(out: Path) -> dict[str, Any]:
    """Figs. 6.2-6.6: one plan of Table 6.1."""
    from switchpot import nmpc

    return nmpc.nmpc_iwp((0.5, 1.3), out / "ch6_plan")


def _nmpc_receding(out: Path) -> dict[str, Any]:
    """Figs. 6.7, 6.8: the delay-aware receding horizon."""
    from switchpot import nmpc

    return nmpc.run_nmpc_scenario("fig6_8", out / "ch6_receding")


KIND = Kind(
    name="nmpc",
    scenario_type=NmpcScenario,
    read=read,
    run=_run,
    figure_sets={"fig6_2-6_6": _nmpc_plan, "fig6_7-6_8": _nmpc_receding},
    animates=False,
    tables=(
        Table(
            "goal",
            "The goal ``[x, y]`` [m], from rest at the origin with heading 0 (Table 6.1).",
            required=True,
            schema=numbers(2),
        ),
        Table(
            "[plan]",
            "The planning parameters (default Table 6.1); the goal is the top-level ``goal``.",
            fills="switchpot.nmpc.problems:IWPPlanParameters",
            base="switchpot.nmpc.problems:IWP_PLAN_TABLE_6_1",
            exclude=("goal",),
        ),
        Table(
            "[job]",
            "What is done around the plan.",
            fills="switchpot.nmpc.jobs:PlanJobSettings",
        ),
    ),
    example="""\
kind = "nmpc"
goal = [0.5, 1.3]                # x, y [m] from rest at the origin, heading 0 (Table 6.1)

[plan]
check_points = 1

[job]
perturbation = 0.02
""",
)
