"""The two jobs the CLI exposes: one IWP plan (Figs. 6.2-6.6) and a receding-horizon run
(Figs. 6.7-6.8). Both return JSON-able summaries and write PNG figures."""

from __future__ import annotations

import dataclasses
import math
import pathlib
import time
from collections.abc import Sequence

import numpy as np

from switchpot.errors import NmpcScenarioError, ProblemDefinitionError, shown
from switchpot.fields import check_fields, field
from switchpot.nmpc import plots
from switchpot.nmpc.plan import IWPPlan
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, IWPPlanParameters
from switchpot.nmpc.receding import SCENARIOS, RecedingOptions, scenario
from switchpot.nmpc.tracking import TrackingGains, TrackingSimulator, track_plan
from switchpot.summary import labelled

#: What this toolkit does with the degenerate cost (6.15) (SPEC section 7), for reports.
COST_CHOICE = (
    "terminal equality x(tf) = goal (exact end point); running cost |v| (split v = v+ - v-, "
    "exact and smooth) + 0.1 (thetaddot^2 + alphaddot^2) (regularisation: the path length is "
    "blind to re-timing); for an infeasible goal the weighted norm 10 |x(tf) - goal| (smoothed "
    "by 1 mm) gives the closest feasible plan"
)

_PLAN_FIELDS = {f.name for f in dataclasses.fields(IWPPlanParameters)} - {"goal"}


@dataclasses.dataclass(frozen=True)
class PlanJobSettings:
    """What :func:`nmpc_iwp` does around the plan itself; each field's bound and meaning are
    declared with it."""

    early_iterations: int = field(
        10,
        integer=True,
        ge=1,
        le=100_000,
        doc="IPOPT iteration budget of the early-stopped plan of Fig. 6.4.",
    )
    perturbation: float = field(
        0.0,
        gt=-1,
        lt=1,
        doc="Relative error of the tracking plant's ``Iyy, Izz, cz`` against the planner's "
        "model (0: the plant is the model).",
        why="a relative error",
    )

    def __post_init__(self) -> None:
        check_fields(self, ProblemDefinitionError)


def path_deviation(plan: IWPPlan, samples: int = 1501) -> float:
    """Largest distance [m] of the planned path from the straight segment start -> goal."""
    t = np.linspace(plan.t_start, plan.t_end, samples)
    d = plan.dense(t)
    p = np.column_stack([d["xo"], d["yo"]])
    a, b = plan.start[:2], np.asarray(plan.goal, dtype=float)
    ab = b - a
    length2 = float(ab @ ab)
    if length2 == 0.0:
        return float(np.hypot(*(p - a).T).max())
    s = np.clip((p - a) @ ab / length2, 0.0, 1.0)
    return float(np.hypot(*(p - (a + s[:, None] * ab)).T).max())


def _save(fig, out_dir: pathlib.Path, name: str) -> str:
    from switchpot.outputs import save_figure

    # atomically, in the format of the run (switchpot run --format)
    return str(save_figure(fig, out_dir / f"{name}.png"))


def nmpc_iwp(
    goal: tuple[float, float], out_dir: pathlib.Path, **options: object
) -> dict[str, object]:
    """Plan the Sec. 6.3 problem to ``goal``, track it, and write Figs. 6.2-6.6.

    Parameters
    ----------
    goal : tuple of float
        ``(xg, yg)`` [m] from the start at rest at the origin, heading 0 (Table 6.1: (0.5,
        1.3)).
    out_dir : pathlib.Path
        Folder for the PNG figures (created).
    **options
        Fields of :class:`~switchpot.nmpc.problems.IWPPlanParameters` (``N``, ``T``, ``alpha_max``,
        ``tau_max``, ``terminal``, ``formulation``, ``check_points`` ...), and
        ``early_iterations`` (IPOPT budget of Fig. 6.4, default 10), ``perturbation``
        (relative error of the tracking plant's ``Iyy, Izz, cz``, default 0), ``figures``
        (default True), ``results`` (a dict that receives ``plan`` and ``tracked``, the
        :class:`~switchpot.nmpc.tracking.TrackingResult` with feed-forward).

    Returns
    -------
    dict
        JSON-able: the plan (status, iterations, timings, end point, path deviation, final
        heading, pitch, torques at the nodes and on the whole plan, ``check_points`` and
        ``bound_margin``), tracking errors with and without feed-forward, the early-stop
        plan, figure paths and the cost choice. An infeasible goal is reported (``status``),
        with the closest feasible plan under ``closest_plan``.

    Raises
    ------
    ProblemDefinitionError
        Unknown option or malformed goal.
    GridError, InfeasibleProblemError
        Bad ``N`` / ``T``, bounds that cannot hold (e.g. ``alpha_max <= 0``).
    """
    goal_arr = np.asarray(goal, dtype=float).reshape(-1)
    if goal_arr.size != 2 or not np.all(np.isfinite(goal_arr)):
        raise ProblemDefinitionError(
            f"goal must be two finite numbers (x y) [m], got {shown(goal)}."
        )
    extra = {"early_iterations", "perturbation", "figures", "results"}
    unknown = sorted(set(options) - _PLAN_FIELDS - extra)
    if unknown:
        raise ProblemDefinitionError(
            f"unknown option(s) {unknown}; known: {sorted(_PLAN_FIELDS | extra)}."
        )
    early = int(options.pop("early_iterations", 10))
    perturbation = float(options.pop("perturbation", 0.0))
    figures = bool(options.pop("figures", True))
    # a caller's dict to receive the plan and the tracked loop (the run's trajectory files)
    results = options.pop("results", None)
    parameters = dataclasses.replace(
        IWP_PLAN_TABLE_6_1, goal=(float(goal_arr[0]), float(goal_arr[1])), **options
    )
    out_dir = pathlib.Path(out_dir)
    start = time.perf_counter()
    planner = WheeledPendulumPlanner(parameters)
    build = time.perf_counter() - start
    plan = planner.plan()
    summary: dict[str, object] = {
        "goal": [float(goal_arr[0]), float(goal_arr[1])],
        "build_time_ms": 1e3 * build,
        "cost_choice": COST_CHOICE,
        "plan": plan_summary(plan, parameters),
    }
    if not plan.success and parameters.terminal == "equality":
        # the end point cannot be reached: the weighted norm gives the closest feasible plan
        closest = WheeledPendulumPlanner(dataclasses.replace(parameters, terminal="weighted"))
        summary["closest_plan"] = plan_summary(closest.plan(), parameters)
    compiled = planner.compiled
    names = compiled.parameter_names
    overrides = {
        n: compiled.parameter_values[names.index(n)] * (1.0 + perturbation)
        for n in ("Iyy", "Izz", "cz")
    }
    plant = compiled.parameter_vector(**overrides)
    gains = TrackingGains(kp=parameters.kp, kv=parameters.kv)
    tracked = track_plan(plan, TrackingSimulator(compiled, gains, plant_parameters=plant))
    regulator = track_plan(
        plan,
        TrackingSimulator(
            compiled, dataclasses.replace(gains, feedforward=False), plant_parameters=plant
        ),
    )
    if isinstance(results, dict):
        results.update(plan=plan, tracked=tracked)
    summary["tracking"] = tracked.summary()
    summary["tracking_without_feedforward"] = regulator.summary()
    summary["tracking_plant_perturbation"] = perturbation
    early_planner = WheeledPendulumPlanner(dataclasses.replace(parameters, max_iter=early))
    early_plan = early_planner.plan()
    summary["early_stop"] = plan_summary(early_plan, parameters)
    summary["certificate"] = plan_certificate(summary["plan"], parameters)
    summary["fig6_2"] = plots.interpolation_errors()
    if figures:
        out_dir.mkdir(parents=True, exist_ok=True)
        summary["figures"] = {
            "fig6_2": _save(plots.fig6_2(), out_dir, "fig6_2"),
            "fig6_3": _save(plots.fig6_3(plan), out_dir, "fig6_3"),
            "fig6_4": _save(plots.fig6_4(early_plan), out_dir, "fig6_4"),
            "fig6_5": _save(
                plots.fig6_5(plan, parameters.tau_norm, parameters.check_points),
                out_dir,
                "fig6_5",
            ),
            "fig6_6": _save(
                plots.fig6_6([tracked, regulator], ["feed-forward + PD", "PD only (4.49)"]),
                out_dir,
                "fig6_6",
            ),
        }
    return labelled(summary)  # as summary.json holds it: keys with their units


def plan_certificate(plan: dict[str, object], parameters: IWPPlanParameters) -> dict[str, object]:
    """The verdict on one plan, the same for every command that makes one.

    It holds when IPOPT solved the plan *and* the torque and pitch bounds hold on the whole
    band-limited plan (its refined peaks), not only at the nodes where they are enforced.
    Node-only plans (``check_points = 0``, Sec. 6.3) overshoot the torque bound between the
    nodes by a few per cent and so do not hold; ``check_points = 1`` (with its matched back-off)
    makes them hold.

    Parameters
    ----------
    plan : dict
        A plan's summary (``nmpc_iwp(...)["plan"]``).
    parameters : IWPPlanParameters
        The plan's parameters (``tau_max``, ``tau_norm``).

    Returns
    -------
    dict
        ``holds``, the two whole-plan checks, IPOPT's status and the measured peaks.
    """
    tolerance = 1e-6  # IPOPT's constraint tolerance is 1e-8; the peaks are refined maxima
    torque = plan.get("normalised_torque_max_dense")
    torque_ok = parameters.tau_max is None or (
        torque is not None and torque * parameters.tau_norm <= parameters.tau_max * (1 + tolerance)
    )
    pitch_ok = plan["max_abs_alpha_dense"] <= plan["alpha_max_rad"] * (1 + tolerance)
    checks = {"ipopt": bool(plan["success"]), "torque": torque_ok, "pitch": pitch_ok}
    # the certificate table every vehicle writes (switchpot.certificates, read by structure:
    # nmpc does not import it): name, value, limit, verdict
    tables = [
        {"name": "ipopt", "value": plan["status"], "limit": None, "holds": checks["ipopt"],
         "unit": "", "meaning": "IPOPT solved the plan"},
        {"name": "torque", "value": torque,
         "limit": None if parameters.tau_max is None else parameters.tau_max / parameters.tau_norm,
         "holds": bool(torque_ok), "unit": "",
         "meaning": "max |tau| / tau_norm on the whole plan, nodes and between them"},
        {"name": "pitch", "value": plan["max_abs_alpha_dense"], "limit": plan["alpha_max_rad"],
         "holds": bool(pitch_ok), "unit": "rad",
         "meaning": "max |alpha| on the whole plan, nodes and between them"},
    ]  # fmt: skip
    return {
        "holds": bool(all(checks.values())),
        "violations": [name for name, ok in checks.items() if not ok],
        "checks": tables,
        "torque_bound_whole_plan": bool(torque_ok),
        "pitch_bound_whole_plan": bool(pitch_ok),
        "ipopt_status": plan["status"],
        "iterations": plan["iterations"],
        "solve_time_ms": plan["solve_time_ms"],
        "end_point_error_m": plan["end_point_error_m"],
        "max_abs_alpha_rad": plan["max_abs_alpha_dense"],
        "alpha_max_rad": plan["alpha_max_rad"],
        "normalised_torque_max_nodes": plan["normalised_torque_max_nodes"],
        "normalised_torque_max_whole_plan": torque,
        "at_rest_at_end": plan["at_rest_at_end"],
    }


def plan_summary(plan: IWPPlan, parameters: IWPPlanParameters) -> dict[str, object]:
    """One plan as JSON-able numbers: :meth:`IWPPlan.summary` and what the plan's verdict
    (:func:`plan_certificate`) reads: the end-point error, the path deviation, the pitch and
    torque peaks on the whole plan against the bounds of ``parameters``, at rest at the end.

    Parameters
    ----------
    plan : IWPPlan
    parameters : IWPPlanParameters
        The bounds the plan was solved under (``alpha_max``, ``tau_norm``, ``check_points``).

    Returns
    -------
    dict
    """
    out = plan.summary()
    goal = np.asarray(plan.goal)
    end = np.asarray(out["end_point"])
    out["end_point_error_m"] = float(np.hypot(*(end - goal)))
    out["path_deviation_m"] = path_deviation(plan)
    out["heading_to_goal_rad"] = math.atan2(goal[1] - plan.start[1], goal[0] - plan.start[0])
    out["alpha_max_rad"] = parameters.alpha_max
    out["max_abs_alpha_dense"] = plan.peak("alpha")[0]
    out["check_points"] = parameters.check_points
    out["bound_margin"] = parameters.margin
    out["normalised_torque_max_nodes"] = out["max_torque_norm_Nm"] / parameters.tau_norm
    if plan.maps is not None:
        # the whole plan (grid + refined maxima), not only where the bound is enforced
        out["normalised_torque_max_dense"] = plan.peak("torque_norm")[0] / parameters.tau_norm
    out["at_rest_at_end"] = bool(
        abs(plan.nodes["v"][-1]) < 1e-6
        and abs(plan.nodes["alphadot"][-1]) < 1e-6
        and abs(plan.nodes["thetadot"][-1]) < 1e-6
        and abs(plan.nodes["alpha"][-1]) < 1e-6
    )
    return out


def run_nmpc_scenario(
    name: str,
    out_dir: pathlib.Path,
    *,
    waypoints: Sequence[Sequence[float]] | None = None,
    figures: bool = True,
    **options: object,
) -> dict[str, object]:
    """Run a receding-horizon scenario (Sec. 6.4) and write Figs. 6.7-6.8.

    Parameters
    ----------
    name : str
        One of :data:`switchpot.nmpc.receding.SCENARIOS` (``"fig6_8"``: ``Tc = 7.5 s``, ``Tp = 15
        s``,
        1.5 % model error; ``"realtime"``: ``Tc`` = measured solve time; ``"safe_stop"``: two
        plans forced to fail).
    out_dir : pathlib.Path
        Folder for the PNG figures (created).
    waypoints : sequence of (x, y), optional
        Replace the scenario's way-points [m] (``Tp`` apart).
    figures : bool, optional
        Write the figures.
    **options
        Fields of :class:`~switchpot.nmpc.receding.RecedingOptions` (``mode``, ``Tc``, ``period``,
        ``perturbation``, ``fail_plans`` ...).

    Returns
    -------
    dict
        JSON-able run summary (reached, pitch bound, ``Tc / Tp``, every plan's IPOPT status)
        and figure paths.

    Raises
    ------
    NmpcScenarioError
        Unknown scenario or option.
    """
    if name not in SCENARIOS:
        raise NmpcScenarioError(f"unknown scenario {shown(name)}; known: {sorted(SCENARIOS)}.")
    fields = {f.name for f in dataclasses.fields(RecedingOptions)}
    unknown = sorted(set(options) - fields)
    if unknown:
        raise NmpcScenarioError(f"unknown option(s) {unknown}; known: {sorted(fields)}.")
    kwargs = dict(options)
    if waypoints is not None:
        kwargs["waypoints"] = waypoints
    start = time.perf_counter()
    result = scenario(name, **kwargs)
    summary = {"scenario": name, "wall_time_s": time.perf_counter() - start, **result.summary()}
    if figures:
        out_dir = pathlib.Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        summary["figures"] = {
            "fig6_7": _save(plots.fig6_7(result), out_dir, "fig6_7"),
            "fig6_8": _save(plots.fig6_8(result), out_dir, "fig6_8"),
        }
    return labelled(summary)  # as summary.json holds it: keys with their units
