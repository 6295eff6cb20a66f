"""The ``switchpot`` command line: the one place that knows every package.

Exit codes: 0 success, 2 bad input (one of our
:class:`switchpot.errors.SwitchpotError`; the message says what to fix), 3 a run finished
but its certificate does not hold (a bound or the goal was missed; details in summary.json),
130 interrupted (Ctrl-C), 143 terminated (SIGTERM), 1 anything else (a bug: please report it).

Examples
--------
``switchpot models``                      list the vehicle models
``switchpot regen``                       re-derive and recompile the built-in models
``switchpot regen unicycle tricycle``     only these
``switchpot regen my_pkg.rover:build``    a model of your own package (module:callable)
``switchpot codegen unicycle --out build/c``  C library of the compiled unicycle
``switchpot run``                         navigate the default maze, write out/maze/*
``switchpot run my_map.toml --gif``       a scenario file (any kind), with an animation
``switchpot run two_rooms``               an example file shipped with switchpot, by name
``switchpot examples --copy my_scenarios``  copy the example files for editing
``switchpot run multi-robot``             a built-in scenario of another vehicle
``switchpot demo``                        the default job (see README)
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
import textwrap
import time
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

# Light imports only: `switchpot --help` and `--version` must answer at once (issue 17), so
# NumPy, CasADi, sympy and the scenario kinds are imported by the commands that use them.
# (`models` is the registry face: its symbolic core is imported on first use.)
from switchpot import __version__, certificates, interrupts, models
from switchpot.errors import SwitchpotError
from switchpot.outputs import check_output_folder

if TYPE_CHECKING:
    from switchpot.codegen import CompiledModel
    from switchpot.models import VehicleModel
    from switchpot.scenario import AnyScenario, Scenario


def _cmd_models(args: argparse.Namespace) -> int:
    for name in models.available():
        parameters = models.default_parameters(name)
        print(
            f"{name:18s} {type(parameters).__name__}: "
            + ", ".join(f"{k}={v:g}" for k, v in parameters.as_dict().items())
        )
    # read from the packages' metadata: listing them imports none of their code
    for source in models.entry_point_models():
        shadowed = (
            f"; shadowed by the built-in {source.spec}: name it {source.target}"
            if source.spec in models.available()
            else ""
        )
        print(
            f"{source.spec:18s} entry point {source.target} of "
            f"{source.distribution or 'an installed package'} (not imported{shadowed})"
        )
    return 0


def _model(spec: str) -> VehicleModel:
    """The model ``spec`` (a name, an entry point or ``module:callable``: the command line is
    the user's own, so imports are allowed), saying which module of theirs it imported."""
    source = models.locate(spec)
    model = source.build()
    note = source.import_note()
    if note:
        print(note)
    return model


def _regen(
    specs: Sequence[str], cache_dir: str | None, rebuild: bool
) -> list[CompiledModel]:
    from switchpot import codegen

    out = []
    for spec in specs or models.available():
        start = time.perf_counter()
        compiled = codegen.compile(_model(spec), cache_dir=cache_dir, rebuild=rebuild)
        elapsed = time.perf_counter() - start
        how = "cache" if compiled.from_cache else "derived+compiled"
        print(
            f"{spec:18s} nx={compiled.nx:2d} nu={compiled.nu} {how:17s} {elapsed * 1e3:8.1f} ms  "
            f"x=[{', '.join(compiled.state_names)}]  u=[{', '.join(compiled.input_names)}]"
        )
        out.append(compiled)
    return out


def _cmd_regen(args: argparse.Namespace) -> int:
    _regen(args.specs, args.cache_dir, rebuild=not args.if_changed)
    return 0


def _cmd_codegen(args: argparse.Namespace) -> int:
    import numpy as np

    from switchpot import codegen

    check_output_folder(args.out)
    codegen.find_compiler()  # no compiler: exit 2 now, not after the model is compiled
    compiled = codegen.compile(_model(args.spec), cache_dir=args.cache_dir)
    library = codegen.export_c(compiled, args.out)
    x = np.zeros(compiled.nx)
    u = np.zeros(compiled.nu)
    worst = float(
        np.max(np.abs(np.array(library["dynamics"](x, u)) - np.array(compiled.dynamics(x, u))))
    )
    stem = "switchpot_" + codegen.safe_name(compiled.name)  # the names export_c wrote
    print(
        f"wrote {args.out}/{stem}.c and lib{stem}.so "
        f"({len(library)} functions; |C - CasADi| = {worst:.1e} at x=0, u=0)"
    )
    return 0


def _length(metres: float | None) -> str:
    """A length as the console shows it (in summary.json's metres), or ``None``."""
    return "None" if metres is None else f"{metres:.4f} m"


def _print_certificate(info: dict) -> bool:
    c = info["certificate"]
    reported = info.get("vehicle", {}).get("goal_heading") == "reported"
    # the console's units are summary.json's (SI, angles in rad): a number read on the screen
    # is the number in the file
    print(
        f"  goal reached: {c['goal_reached']} (position error {c['final_position_error_m']:.4f}"
        f" m, heading error {c['final_heading_error_rad']:.4f} rad"
        + (", reported, not required)\n" if reported else ")\n")
        + f"  max |tau|/|tau|max = {c['max_torque_ratio']:.3f}   "
        f"max U_KE/U_KE_max = {c['max_kinetic_ratio']:.3f}\n"
        f"  min clearance = {c['min_clearance_m']:.4f} m   left bubble: {c['left_bubble']}   "
        f"Lyapunov monotone: {c['lyapunov_monotone']}   switches: {c['switches']}\n"
        f"  simulated {info['simulated_time_s']:.1f} s in {info['wall_time_s']:.2f} s wall "
        f"(real-time factor {info['real_time_factor']:.0f})"
    )
    if info.get("violations"):
        print(
            "  violations: "
            + ", ".join(
                f"{name} {size:.3g}" if size is not None else name
                for name, size in info["violations"].items()
            )
        )
    print("  wrote " + ", ".join(info["files"]))
    return bool(c["holds"])


def _run_unicycle(
    scenario: Scenario,
    out: str | None,
    gif: bool,
    progress: bool,
    *,
    allow_import: bool = True,
) -> int:
    from switchpot.kinds.navigation import check_imports, run_unicycle_scenario

    note = check_imports(scenario, allow_import=allow_import)  # before anything is imported
    out_dir = check_output_folder(out if out else Path("out") / scenario.name)
    print(f"switchpot run {scenario.name} ({scenario.source}) -> {out_dir}")
    if scenario.model != "unicycle":
        print(f"  vehicle: {scenario.model} ({scenario.profile.description})")
    if note:
        print(f"  {note}")
    info = run_unicycle_scenario(scenario, out_dir, gif=gif, progress=progress)
    _SUMMARY["summary"] = info
    holds = _print_certificate(info)
    print("  certificate: " + ("every bound held" if holds else "NOT MET (see summary.json)"))
    return 0 if holds else 3


def _run_builtin(name: str, out: str | None, gif: bool, sampled: bool) -> int:
    """A built-in scenario that runs on its own (:attr:`switchpot.kinds.Builtin.run`)."""
    from switchpot import kinds

    _, entry = kinds.builtin(name)
    out_dir = check_output_folder(out if out else Path("out") / name)
    print(f"switchpot run {name} -> {out_dir}")
    return _report(entry.run(out_dir, gif=gif, sampled=sampled), out_dir)


def _run_file(scenario: AnyScenario, out: str | None, gif: bool, sampled: bool) -> int:
    """A scenario file of a kind other than navigation (see docs/SCENARIO_FILES.md)."""
    from switchpot.runner import run_scenario

    out_dir = check_output_folder(out if out else Path("out") / scenario.name)
    print(f"switchpot run {scenario.name} ({scenario.kind}, {scenario.source}) -> {out_dir}")
    info = run_scenario(scenario, out_dir, gif=gif, sampled=True if sampled else None)
    return _report(info, out_dir)


def _report(info: dict, out_dir: Path) -> int:
    """Print a finished scenario's certificate, write its summary if the runner did not; the
    exit code (0, or 3 when the certificate does not hold)."""
    from switchpot.summary import write_summary

    files = [str(f) for f in info.get("files", info.get("figures", []))]
    summary = out_dir / "summary.json"
    if str(summary) not in files:
        info = write_summary(out_dir, info)
        files.append(str(summary))
    _SUMMARY["summary"] = info
    top = info.get("certificate", {})
    if "checks" not in top:  # a certificate of measured quantities only (no named checks yet)
        for key, value in top.items():
            if not isinstance(value, (dict, list)):
                print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    for robot in info.get("robots", []):
        c = robot.get("certificate", {})
        print(
            f"  {robot.get('name')}: reached={robot.get('reached')} holds={c.get('holds')} "
            f"max |tau|/|tau|max={c.get('max_torque_ratio', float('nan')):.3f} "
            f"min clearance={_length(c.get('min_clearance_m'))} "
            f"min robot distance={_length(c.get('min_robot_distance_m'))}"
            + (f" violations={c['violations']}" if c.get("violations") else "")
        )
    for label, values in info.get("runs", {}).items():
        print(
            f"  {label}: "
            + ", ".join(f"{k}={v}" for k, v in values.items() if not isinstance(v, (dict, list)))
        )
    for label, table in certificates.certificates_in(info):
        for check in table.get("checks", []):
            print(f"  {label + ': ' if label else ''}{certificates.describe(check)}")
        # check-shaped entries beside ``checks`` (the helicopter's ``sample_times``: whether a
        # theory covers the run) are shown but not part of the verdict
        for value in table.values():
            if isinstance(value, dict) and {"name", "value", "holds"} <= value.keys():
                line = certificates.describe(value)
                print(f"  {label + ': ' if label else ''}{line} (reported, not counted)")
    print("  wrote " + ", ".join(files))
    holds = certificates.verdict(info)
    print("  certificate: " + ("every bound held" if holds else "NOT MET (see summary.json)"))
    return 0 if holds else 3


def _refuse_gif(what: str) -> None:
    from switchpot.kinds import KINDS

    raise SwitchpotError(
        f"--gif: {what} draws no animation; leave --gif out ("
        + ", ".join(k.name for k in KINDS.values() if k.animates)
        + " runs animate)."
    )


def _in_format(command):
    """``command`` with its figures saved in ``--format`` (:func:`switchpot.outputs.
    figure_format`): every runner's :func:`~switchpot.outputs.save_figure` follows it."""

    def run(args: argparse.Namespace) -> int:
        from switchpot.outputs import figure_format

        with figure_format(args.format):
            return command(args)

    run.__doc__ = command.__doc__
    return run


def _add_format(p: argparse.ArgumentParser) -> None:
    from switchpot.outputs import FIGURE_FORMATS

    p.add_argument(
        "--format",
        choices=FIGURE_FORMATS,
        default=FIGURE_FORMATS[0],
        help="the figures' file format (default png; pdf and svg are vector graphics)",
    )


@_in_format
def _cmd_run(args: argparse.Namespace) -> int:
    from switchpot import kinds
    from switchpot.scenario import resolve_any_scenario

    found = kinds.builtin(args.scenario) if args.scenario else None
    if found and args.vehicle and found[0].name != "navigation":
        raise SwitchpotError(
            f"--vehicle applies to navigation scenarios; {args.scenario} is a {found[0].name} "
            "run of its own vehicle."
        )
    if found:
        kind, entry = found
        if args.gif and not entry.animates:
            _refuse_gif(f"the built-in {args.scenario}")
        if args.sampled and not entry.sampled:
            print(_SAMPLED_ONLY, file=sys.stderr)
            return 2
        if entry.run:
            return _run_builtin(args.scenario, args.out, args.gif, args.sampled)
    # a bad file raises before anything is run
    scenario = resolve_any_scenario(args.scenario)
    if scenario.source != "built-in":
        args.source = scenario.source  # errors found from here on name the file
    kind = kinds.kind_of(scenario)
    if args.gif and not kind.animates:
        _refuse_gif(f"a kind = {scenario.kind!r} scenario")
    if args.sampled and not kind.sampled:
        print(_SAMPLED_ONLY, file=sys.stderr)
        return 2
    if args.vehicle and scenario.kind != "navigation":
        raise SwitchpotError(
            f"--vehicle applies to navigation scenarios; this is a kind = {scenario.kind!r} file."
        )
    if scenario.kind == "navigation":  # the navigation's own, fuller certificate report
        if args.vehicle:
            from switchpot.kinds.navigation import with_vehicle

            scenario = with_vehicle(scenario, args.vehicle)
        return _run_unicycle(
            scenario, args.out, args.gif, not args.no_progress, allow_import=not args.no_import
        )
    return _run_file(scenario, args.out, args.gif, args.sampled)


_SAMPLED_ONLY = "switchpot run: --sampled applies to the helicopter scenarios only"


def _cmd_demo(args: argparse.Namespace) -> int:
    print(
        "switchpot demo: compile the models (cached after the first run), then navigate the "
        "default maze with switched potentials"
    )
    from switchpot.scenario import default_scenario

    _regen([], args.cache_dir, rebuild=False)
    return _run_unicycle(default_scenario(), args.out, args.gif, progress=True)


#: The arguments of each `nmpc` action (as the user writes them) and their attributes.
_NMPC_ARGUMENTS: dict[str, dict[str, str]] = {
    "iwp": {"--goal": "goal", "--check-points": "check_points"},
    "receding": {"SCENARIO": "scenario"},
    "plan": {
        "--vehicle": "vehicle",
        "--goal": "goal",
        "--start": "start",
        "--map": "map",
        "--check-points": "check_points",
        "--u-max": "u_max",
        "--state-bound": "state_bound",
        "--horizon": "horizon",
        "--radius": "radius",
        "--offset": "offset",
    },
}


def _refuse_misplaced_nmpc_arguments(args: argparse.Namespace) -> None:
    """Arguments of another action: given (not None), they would be silently ignored."""
    own = _NMPC_ARGUMENTS[args.action]
    every = {name: dest for table in _NMPC_ARGUMENTS.values() for name, dest in table.items()}
    misplaced = [
        name for name, dest in every.items() if name not in own and getattr(args, dest) is not None
    ]
    if misplaced:
        where = "; ".join(
            f"{', '.join(table)} for `nmpc {action}`" for action, table in _NMPC_ARGUMENTS.items()
        )
        raise SwitchpotError(
            f"{' and '.join(misplaced)} do(es) not apply to `nmpc {args.action}`: {where} (see "
            "switchpot nmpc -h)."
        )


def _goal(args: argparse.Namespace, count: int, what: str) -> list[float] | None:
    if args.goal is not None and len(args.goal) != count:
        raise SwitchpotError(
            f"`nmpc {args.action} --goal` takes {count} numbers ({what}), got {len(args.goal)}: "
            f"{' '.join(f'{g:g}' for g in args.goal)}."
        )
    return args.goal


def _cmd_nmpc(args: argparse.Namespace) -> int:
    from switchpot import nmpc
    from switchpot.summary import write_summary

    _refuse_misplaced_nmpc_arguments(args)
    if args.action == "plan":
        return _nmpc_plan(args)
    if args.action == "iwp":
        goal = _goal(args, 2, "X Y [m]") or [0.5, 1.3]
        check_points = 1 if args.check_points is None else args.check_points
        out_dir = check_output_folder(args.out or "out/nmpc-iwp")
        print(
            f"switchpot nmpc iwp --goal {goal[0]} {goal[1]} --check-points {check_points} "
            f"-> {out_dir}"
        )
        info = nmpc.nmpc_iwp(tuple(goal), out_dir, check_points=check_points)
        info = write_summary(out_dir, info)
        plan = info["plan"]
        solver = {"dense": "dense interior point", "dense+ipopt": "IPOPT (after the dense solver)"}
        print(
            f"  {solver.get(plan.get('solver', 'ipopt'), 'IPOPT')}: {plan['status']} in "
            f"{plan['iterations']} iterations, "
            f"{plan['solve_time_ms']:.1f} ms (NLP built once in {info['build_time_ms']:.0f} ms)\n"
            f"  end point error {plan['end_point_error_m']:.2e} m, path deviation "
            f"{plan['path_deviation_m']:.4f} m, final theta {plan['final_theta_rad']:.4f} rad, "
            f"max |alpha| {plan['max_abs_alpha_rad']:.4f} rad, at rest: {plan['at_rest_at_end']}\n"
            f"  |tau|/tau_m: {plan['normalised_torque_max_nodes']:.3f} at the nodes, "
            f"{plan['normalised_torque_max_dense']:.3f} between them"
        )
        # the same verdict as the plan's scenario file (kind = "nmpc"): the whole plan counts
        ok = bool(info["certificate"]["holds"])
    else:
        name = args.scenario or "fig6_8"
        out_dir = check_output_folder(args.out or f"out/nmpc-{name}")
        print(f"switchpot nmpc receding {name} -> {out_dir}")
        info = write_summary(out_dir, nmpc.run_nmpc_scenario(name, out_dir))
        keys = (
            "reached_last_waypoint",
            "final_distance_m",
            "pitch_bound_respected",
            "max_abs_alpha_rad",
            "plans",
            "accepted_plans",
            "Tc_over_Tp_max",
            "solve_time_median_ms",
        )
        print("  " + ", ".join(f"{k}={info[k]}" for k in keys if k in info))
        print(f"  failed plans (safe stops): {len(info.get('failed_plans', []))}")
        ok = bool(info.get("reached_last_waypoint")) and bool(info.get("pitch_bound_respected"))
    _SUMMARY["summary"] = info
    print(f"  wrote {out_dir}/summary.json and the figures")
    return 0 if ok else 3


def _nmpc_plan(args: argparse.Namespace) -> int:
    """`nmpc plan`: the vehicle planner of switchpot.nmpc.vehicle, through a map if given."""
    from switchpot.kinds.nmpc_vehicle import describe_failure, run_vehicle_plan

    if args.vehicle is None or args.goal is None:
        raise SwitchpotError(
            "`nmpc plan` needs --vehicle NAME and --goal X Y THETA (m, m, rad), e.g. "
            "switchpot nmpc plan --vehicle unicycle --goal 2 1 0."
        )
    goal = _goal(args, 3, "X Y THETA [m, m, rad]")
    out_dir = check_output_folder(args.out or f"out/nmpc-plan-{args.vehicle}")
    bounds = None
    if args.state_bound is not None:
        bounds = []
        for name, lo, hi in args.state_bound:
            try:
                bounds.append((name, float(lo), float(hi)))
            except ValueError:
                raise SwitchpotError(
                    f"--state-bound {name} {lo} {hi}: LO and HI must be numbers (inf allowed)."
                ) from None
    start = args.start if args.start is not None else [0.0, 0.0, 0.0]
    where = f" --map {args.map}" if args.map else ""
    print(
        f"switchpot nmpc plan --vehicle {args.vehicle} --start {' '.join(map(str, start))} "
        f"--goal {' '.join(map(str, goal))}{where} -> {out_dir}"
    )
    info = run_vehicle_plan(
        args.vehicle,
        goal,
        out_dir,
        start=start,
        map_file=args.map,
        u_max=args.u_max,
        state_bounds=bounds,
        check_points=1 if args.check_points is None else args.check_points,
        horizon=args.horizon,
        radius=args.radius,
        offset=args.offset,
    )
    _SUMMARY["summary"] = info
    plan = info["plan"]
    if info["corridor_bubbles"]:
        print(
            f"  corridor: {info['corridor_bubbles']} bubbles ({info['planner_bubbles']} planned "
            f"for a robot radius of {info['robot_radius_m']:.3g} m), route "
            f"{info['route_length_m']:.2f} m"
        )
    print(
        f"  horizon {plan['horizon_s']:.2f} s (N = {plan['N']}, T = {plan['T_s']:.3g} s), "
        f"{plan['check_points']} check point(s) per interval, back-off "
        f"{100 * plan['bound_margin']:.1f} %\n"
        f"  IPOPT: {plan['status']} in {plan['iterations']} iterations, "
        f"{plan['solve_time_ms']:.1f} ms"
    )
    if not plan["success"]:
        print(f"  {describe_failure(plan['status'])}")
        closest = plan.get("closest_plan")
        if closest is not None:
            print(
                f"  closest plan (weighted end): {closest['status']}, end position error "
                f"{closest['end_errors']['position_m']:.3g} m"
            )
    for check in info["certificate"]["checks"]:
        print(f"  {certificates.describe(check)}")
    holds = bool(info["certificate"]["holds"])
    print("  wrote " + ", ".join(info["files"]))
    print(
        "  certificate: "
        + ("every bound held on the whole plan" if holds else "NOT MET (see summary.json)")
    )
    return 0 if holds else 3


def _cmd_examples(args: argparse.Namespace) -> int:
    from switchpot import examples

    if args.copy is not None:
        check_output_folder(args.copy, option="--copy")
        written = examples.copy_to(args.copy, overwrite=args.force)
        total = len(examples.names())
        unchanged = total - len(written)
        print(
            f"copied {len(written)} of {total} example files to {args.copy}"
            + (f" ({unchanged} already there, unchanged)" if unchanged else "")
            + f"; run one with `switchpot run {Path(args.copy) / examples.names()[0]}.toml`"
        )
        return 0
    for example in examples.catalogue():
        print(f"{example.name:20s} {example.kind:17s} " + textwrap.shorten(example.description, 72))
    print(f"(files in {examples.folder()}; `switchpot run NAME` runs one)")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from switchpot.outputs import write_atomically
    from switchpot.scenario_schema import schema

    document = schema(args.kind)
    text = json.dumps(document, indent=2) + "\n"
    if args.out:
        write_atomically(Path(args.out), text.encode())
        print(f"wrote the JSON Schema of kind = {args.kind!r} scenario files to {args.out}")
    elif not getattr(args, "json", False):  # --json prints it once, as the summary
        sys.stdout.write(text)
    _SUMMARY["summary"] = document
    return 0


@_in_format
def _cmd_figures(args: argparse.Namespace) -> int:
    from switchpot.figures import make_figures

    check_output_folder(args.out)
    print(f"switchpot figures -> {args.out}")
    report = make_figures(args.out, args.only or None)
    _SUMMARY["summary"] = report
    failed = [name for name, entry in report.items() if "error" in entry]
    for name in failed:
        print(f"  {name}: {report[name]['error']}", file=sys.stderr)
    print(f"  wrote {args.out}/report.json ({len(report) - len(failed)}/{len(report)} figure sets)")
    return 0 if not failed else 3


def _fill(text: str) -> str:
    """A help paragraph wrapped for the terminal (the raw formatter keeps the examples' layout
    but would not wrap prose)."""
    return textwrap.fill(text, 92)


_EXIT_CODES = _fill(
    "exit codes: 0 ok, 2 bad input (the message names the problem and the fix), 3 a run "
    "finished but its certificate does not hold (see summary.json), 1 internal error (a bug)."
)

_RUN_DESCRIPTION = """\
Plan, simulate and certify a scenario; write its figures (--format png, pdf or svg), its
trajectory (trajectory.npz, trajectory.csv: named columns, units in the CSV header) and
summary.json (the certificate).

SCENARIO is a built-in name, the name of an example file shipped with switchpot
(`switchpot examples` lists them) or the path of a TOML scenario file. Built-ins:
{builtins}.
A file's top-level `kind` chooses what it runs (every key is checked; the formats are in
docs/SCENARIO_FILES.md, one example per kind in `switchpot examples`):

  navigation        (default) a planar vehicle driven by switched potentials (the unicycle
                    of Ch. 3 unless [vehicle] model names another, e.g. "tricycle" or
                    "module:callable"): start, goal, [map], [vehicle], [control],
                    [simulation]
  kinematic         the kinematic unicycle switched on geometric feasibility (end of
                    Sec. 3.5.1): start, goal, [map], [kinematic], [vehicle], [control],
                    [simulation]
  experiment        the Sec. 3.6 loop (speed set-points, range sensors) for one or several
                    robots, with faults: [map], [unknown], [[robots]], [experiment],
                    [sensor], [faults] (+ [faults.plant_parameters], [faults.obstacle]),
                    [vehicle], [control]
  wheeled_pendulum  the inverted wheeled pendulum (Ch. 4) crossing a map along bubbles:
                    start, goal, [map], [pendulum], [gains], [vehicle], [plant]
  helicopter        the hover-mode helicopter (Ch. 5) flying a 3-D path: start, goal,
                    sampled, [map] (spheres, segments, triangles, bounds, [map.terrain]),
                    [helicopter], [control], [vehicle]
  nmpc              one sinc-collocation NMPC plan of the wheeled pendulum (Ch. 6), tracked:
                    goal, [plan], [job]; it holds when IPOPT solves it and the torque and
                    pitch bounds hold on the whole plan (set check_points = 1 in [plan])

Exit codes: 0 every bound held, 2 bad input (a bad file writes nothing), 3 the run finished
but its certificate does not hold (see summary.json).
"""

_RUN_EXAMPLES = """\
examples:
  switchpot run                                     the default maze, out/maze/
  switchpot run maze --gif
  switchpot run maze --vehicle tricycle             the tricycle crosses the same maze
  switchpot run two_rooms                           an example file, by name
  switchpot run scenarios/two_rooms.toml --out res  a navigation file, by path
  switchpot run scenarios/kinematic_two_rooms.toml  the kinematic unicycle
  switchpot run scenarios/three_robots_noise.toml   three robots under 1 cm / 1 deg noise
  switchpot run scenarios/unknown_obstacle.toml     an obstacle appears in the next bubble
  switchpot run scenarios/pendulum_corridor.toml    the wheeled pendulum
  switchpot run scenarios/helicopter_room.toml --sampled
  switchpot run scenarios/nmpc_plan.toml            an NMPC plan to a goal of yours
  switchpot run multi-robot                         a built-in scenario of another kind
"""


def _model_names() -> str:
    return ", ".join(models.available())  # read from the registry: no model is imported


def _specs() -> str:
    """What SPEC means, for the help of the commands that take one."""
    return _fill(
        "SPEC is a built-in name (" + _model_names() + "), the name of a model another "
        f"installed package declares (entry point group {models.ENTRY_POINT_GROUP}), or "
        "module:callable, a function of an importable module (on PYTHONPATH or installed; not "
        "a file path) that returns the model; see docs/ADDING_A_VEHICLE.md."
    )


_RAW = argparse.RawDescriptionHelpFormatter


def _add_models(sub: argparse._SubParsersAction, line: str) -> None:
    p = sub.add_parser(
        "models",
        help=line,
        description=_fill(
            "List the vehicle models (" + _model_names() + ") with their parameter "
            "dataclass and default values (the dissertation's tables), then the models "
            f"installed packages declare (entry point group {models.ENTRY_POINT_GROUP}), read "
            "from their metadata without importing them."
        ),
        epilog="examples:\n  switchpot models\n\n" + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.set_defaults(run=_cmd_models)


def _add_regen(sub: argparse._SubParsersAction, line: str) -> None:
    p = sub.add_parser(
        "regen",
        help=line,
        description=_fill(
            "Re-derive models from their symbols (the nonholonomic reduction) and "
            "recompile them into the on-disk cache; prints each model's states, inputs and time. "
            "The cache is keyed by a hash of the model's definition, so an edited model file is "
            "picked up by --if-changed."
        )
        + "\n\n"
        + _specs(),
        epilog="examples:\n"
        "  switchpot regen                             every built-in model, from scratch\n"
        "  switchpot regen unicycle wheeled_pendulum   only these\n"
        "  switchpot regen --if-changed                only what changed since the last build\n"
        "  switchpot regen my_vehicles.rover:build     a model of your own (module:callable)\n"
        "  switchpot --cache-dir /tmp/c regen          into another cache\n\n" + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.add_argument(
        "specs",
        nargs="*",
        metavar="SPEC",
        help=f"models (default: the built-ins, {_model_names()})",
    )
    p.add_argument(
        "--if-changed",
        action="store_true",
        help="only rebuild models whose symbols changed (use the cache otherwise)",
    )
    p.set_defaults(run=_cmd_regen)


def _add_codegen(sub: argparse._SubParsersAction, line: str) -> None:
    p = sub.add_parser(
        "codegen",
        help=line,
        description=_fill(
            "Generate C code of a compiled model's functions with CasADi, compile it "
            "into a shared library (needs a C compiler), load it back and check it against "
            "CasADi. The files are switchpot_NAME.c and libswitchpot_NAME.so, NAME the "
            "model's name with characters other than letters, digits and _ replaced by _."
        )
        + "\n\n"
        + _specs(),
        epilog="examples:\n  switchpot codegen unicycle --out build/c\n"
        "  switchpot codegen helicopter --out build/heli\n"
        "  switchpot codegen my_vehicles.rover:build --out build/rover\n\n" + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.add_argument(
        "spec",
        metavar="SPEC",
        help=f"the model: {_model_names()}, an entry point's name or module:callable",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the .c and .so")
    p.set_defaults(run=_cmd_codegen)


def _add_run(sub: argparse._SubParsersAction, line: str) -> None:
    # the built-ins' names are the kinds' (every kind module, CasADi, imported: for `run` only)
    from switchpot.kinds import builtins
    from switchpot.kinds.navigation import default_scenario

    p = sub.add_parser(
        "run",
        help=line,
        # laid out already (the table of kinds): the raw formatter keeps it as written
        description=_RUN_DESCRIPTION.format(
            builtins=textwrap.fill(
                ", ".join(
                    f"{name} (the default)" if entry.scenario is default_scenario else name
                    for name, (_, entry) in builtins().items()
                ),
                92,
                initial_indent="  ",
                subsequent_indent="  ",
                break_on_hyphens=False,
            )
        ),
        epilog=_RUN_EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help="a built-in name (default maze), an example name or a .toml scenario file",
    )
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default out/NAME)")
    p.add_argument("--gif", action="store_true", help="also write an animation")
    _add_format(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--vehicle",
        default=None,
        metavar="MODEL",
        help="navigation: another vehicle for the scenario (a model name such as tricycle, an "
        "entry point's name or module:callable; `switchpot models` lists them)",
    )
    p.add_argument(
        "--no-import",
        action="store_true",
        help="refuse a scenario whose vehicle would import a module from outside switchpot "
        "(for scenario files from elsewhere)",
    )
    p.add_argument(
        "--sampled",
        action="store_true",
        help="helicopter: LLC every 0.03 s, HLC every 0.3 s, inputs held",
    )
    p.set_defaults(run=_cmd_run)


def _add_nmpc(sub: argparse._SubParsersAction, line: str) -> None:
    p = sub.add_parser(
        "nmpc",
        help=line,
        description=_fill(
            "Action iwp: plan the Sec. 6.3 problem (rest to rest, Table 6.1) with IPOPT "
            "on the sinc grid and track the plan (Figs. 6.3-6.6); exit 3 unless IPOPT solved it "
            "and the torque and pitch bounds hold on the whole plan. Action receding: a "
            "delay-aware receding-horizon run; SCENARIO is fig6_8 (Figs. 6.7-6.8: Tc 7.5 s, "
            "Tp 15 s, plant 1.5 % off), realtime (plans on the wall clock) or safe_stop (forced "
            "IPOPT failures fall back to the safe stopping plan). Action plan: a rest-to-rest "
            "plan of any registered vehicle (--vehicle unicycle, tricycle, ...) from its "
            "compiled dynamics, to --goal X Y THETA, through the bubbles of --map FILE.toml "
            "(its [map] table, as in the scenario files) when given; exit 3 unless IPOPT "
            "solved it, it ends at the goal at rest, and the input bound (unicycle: |tau| <= "
            "0.7 N m), the state bounds (tricycle: |beta| <= 1 rad) and the corridor hold on "
            "the whole plan, between the nodes too. Writes figures and summary.json."
        ),
        epilog="examples:\n"
        "  switchpot nmpc iwp                           the Table 6.1 goal (0.5, 1.3) m\n"
        "  switchpot nmpc iwp --goal 1.0 -0.5 --out out/plan\n"
        "  switchpot nmpc receding fig6_8 --out out/fig6_8\n"
        "  switchpot nmpc receding safe_stop\n"
        "  switchpot nmpc plan --vehicle unicycle --goal 1.5 1 1.57\n"
        "  switchpot nmpc plan --vehicle unicycle --start 0.6 0.6 0 --goal 3.4 0.6 0 "
        "--map scenarios/two_rooms.toml\n"
        "  switchpot nmpc plan --vehicle tricycle --goal 2 1 0 --state-bound beta -0.5 0.5\n\n"
        + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.add_argument("action", choices=["iwp", "receding", "plan"], help="iwp, receding or plan")
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help="receding: fig6_8 (default), realtime or safe_stop",
    )
    p.add_argument(
        "--goal",
        nargs="+",
        type=float,
        default=None,
        metavar="V",
        help="iwp: X Y, the goal [m] from rest at the origin (default Table 6.1's 0.5 1.3); "
        "plan: X Y THETA, the goal pose [m, m, rad] (required)",
    )
    p.add_argument(
        "--check-points",
        type=int,
        default=None,
        metavar="C",
        help="iwp and plan: bounds also imposed at C points between the sinc nodes (default 1, "
        "so they hold on the whole plan; 0 is Sec. 6.3's node-only plan, which overshoots "
        "|tau| between the nodes and so fails its certificate: exit 3)",
    )
    p.add_argument(
        "--vehicle",
        default=None,
        metavar="NAME",
        help="plan: the vehicle, a registered model name (" + _model_names() + "; see "
        "switchpot models)",
    )
    p.add_argument(
        "--start",
        nargs=3,
        type=float,
        default=None,
        metavar=("X", "Y", "THETA"),
        help="plan: the start pose [m, m, rad], at rest (default the origin, heading 0)",
    )
    p.add_argument(
        "--map",
        default=None,
        metavar="FILE",
        help="plan: a TOML file whose [map] table (circles, segments, bounds; "
        "docs/SCENARIO_FILES.md) is planned through, along a chain of bubbles",
    )
    p.add_argument(
        "--u-max",
        type=float,
        default=None,
        metavar="U",
        help="plan: bound on |u|_2 in the inputs' units (default: the unicycle's 0.7 N m, the "
        "tricycle's 0.5 N m; required for other models)",
    )
    p.add_argument(
        "--state-bound",
        nargs=3,
        action="append",
        default=None,
        metavar=("NAME", "LO", "HI"),
        help="plan: LO <= state NAME <= HI (repeatable; replaces the vehicle's default, the "
        "tricycle's beta -1 1)",
    )
    p.add_argument(
        "--horizon",
        type=float,
        default=None,
        metavar="S",
        help="plan: the horizon N T [s] (default max(6 s, 2.5 s per metre of route))",
    )
    p.add_argument(
        "--radius",
        type=float,
        default=None,
        metavar="R",
        help="plan: the robot disc's radius for the map's bubbles [m] (default the model's Ri)",
    )
    p.add_argument(
        "--offset",
        type=float,
        default=None,
        metavar="M",
        help="plan: the disc's centre (the point kept in the bubbles) M metres ahead of the "
        "position along the heading (default 0; the tricycle: its wheelbase l, its steered "
        "wheel)",
    )
    p.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (default out/nmpc-...)"
    )
    p.set_defaults(run=_cmd_nmpc)


def _add_figures(sub: argparse._SubParsersAction, line: str) -> None:
    from switchpot.figures import PRODUCERS  # the kinds' figure sets: for `figures` only

    p = sub.add_parser(
        "figures",
        help=line,
        description=_fill(
            "Run every reproduction of Chs. 3-6 into one folder, with report.json "
            "(each set's summary and time; a set that fails is reported and the others still run). "
            "The README's reproduction table says what each one shows against the dissertation. "
            "Figure sets: " + ", ".join(PRODUCERS) + "."
        ),
        epilog="examples:\n"
        "  switchpot figures                            everything into figures/ (make figures)\n"
        "  switchpot figures --out figs --only fig3_6 table5_1_trim\n\n"
        + _fill(
            "exit codes: 0 every set made, 2 bad input (an unknown set: nothing is made), 3 a "
            "set failed (see report.json), 1 internal error."
        ),
        formatter_class=_RAW,
    )
    p.add_argument("--out", default="figures", metavar="DIR", help="output folder (figures)")
    p.add_argument("--only", nargs="*", metavar="NAME", help="a subset of the figure sets")
    _add_format(p)
    p.set_defaults(run=_cmd_figures)


def _add_examples(sub: argparse._SubParsersAction, line: str) -> None:
    p = sub.add_parser(
        "examples",
        help=line,
        description=_fill(
            "List the example scenario files shipped with switchpot (name, kind, what it "
            "shows); `switchpot run NAME` runs one. With --copy, copy them all into a folder "
            "of yours to edit: files already there with the same contents are left alone, and "
            "one that differs (your edits) is replaced only with --force."
        ),
        epilog="examples:\n  switchpot examples\n  switchpot examples --copy my_scenarios\n"
        "  switchpot run my_scenarios/two_rooms.toml\n\n" + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.add_argument("--copy", default=None, metavar="DIR", help="copy the files into DIR")
    p.add_argument(
        "--force", action="store_true", help="with --copy: replace files that differ"
    )
    p.set_defaults(run=_cmd_examples)


def _add_schema(sub: argparse._SubParsersAction, line: str) -> None:
    from switchpot.kinds import KINDS

    p = sub.add_parser(
        "schema",
        help=line,
        description=_fill(
            "Print the JSON Schema (draft 2020-12) of a scenario file of kind KIND: every key "
            "and table, each field's type, bounds, unit, meaning and default, as "
            "docs/SCENARIO_FILES.md lists them. An editor's TOML support (Even Better TOML, "
            "taplo) uses it for completion and validation as you type."
        ),
        epilog="examples:\n  switchpot schema navigation > navigation.schema.json\n"
        "  switchpot schema helicopter --out helicopter.schema.json\n\n" + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.add_argument("kind", choices=list(KINDS), metavar="KIND", help=", ".join(KINDS))
    p.add_argument("--out", default=None, metavar="FILE", help="write it here (default: print)")
    p.set_defaults(run=_cmd_schema)


def _add_demo(sub: argparse._SubParsersAction, line: str) -> None:
    p = sub.add_parser(
        "demo",
        help=line,
        description=_fill(
            "Compile the four models (from the cache after the first time), then run "
            "the default maze scenario: the same as `switchpot regen --if-changed` followed by "
            "`switchpot run maze`."
        ),
        epilog="examples:\n  switchpot demo\n  switchpot demo --gif --out out/demo\n\n"
        + _EXIT_CODES,
        formatter_class=_RAW,
    )
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default out/maze)")
    p.add_argument("--gif", action="store_true", help="also write an animation")
    p.set_defaults(run=_cmd_demo)


def _add_sweep(sub: argparse._SubParsersAction, line: str) -> None:
    # its one-line help is its own (tests/test_cli.py checks that it is the line below)
    from switchpot.sweep import add_sweep_subcommand

    add_sweep_subcommand(sub)


#: Every command, in the order of ``switchpot --help``: its one-line help and the function that
#: adds its parser in full (description, arguments, what it runs). Only the command being run is
#: added in full (:func:`build_parser`): the others' descriptions need the scenario kinds, the
#: figure sets or the sweep, which import CasADi, and ``switchpot --help`` must not wait for them.
_COMMANDS: dict[str, tuple[str, Callable[[argparse._SubParsersAction, str], None]]] = {
    "models": (
        "list the vehicle models and their default parameters",
        _add_models,
    ),
    "regen": (
        "re-derive and recompile models into the cache",
        _add_regen,
    ),
    "codegen": (
        "write and build a C library of a compiled model",
        _add_codegen,
    ),
    "run": (
        "plan and simulate a scenario, write figures and a certificate",
        _add_run,
    ),
    "nmpc": (
        "sinc-collocation NMPC: the wheeled pendulum's plans and receding horizon, and a "
        "plan for any vehicle",
        _add_nmpc,
    ),
    "figures": (
        "regenerate every reproduced figure of the dissertation",
        _add_figures,
    ),
    "examples": (
        "list the example scenario files, or copy them for editing",
        _add_examples,
    ),
    "schema": (
        "print the JSON Schema of a kind's scenario files (for editors)",
        _add_schema,
    ),
    "demo": (
        "the default job (what `make demo` runs)",
        _add_demo,
    ),
    "sweep": (
        "run many scenarios or random scenes, tabulate their certificates (resumable)",
        _add_sweep,
    ),
}


def build_parser(commands: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser (exposed for tests and documentation).

    Parameters
    ----------
    commands : collection of str, optional
        The commands whose parsers are built in full; the others get their name and one-line
        help only (all that ``switchpot --help`` shows of them). Default: every command.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(
        prog="switchpot",
        description="Vehicle Lagrangians to certified switched-potential and sinc-NMPC "
        "controllers.",
        epilog="Exit codes: 0 ok, 2 bad input (message says what to fix), 3 certificate not met, "
        "1 internal error.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"switchpot {__version__}")
    parser.add_argument(
        "--cache-dir",
        default=None,
        help="cache of compiled models and gain bounds (default $SWITCHPOT_CACHE_DIR or "
        "~/.cache/switchpot)",
    )
    _add_output_options(parser, argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (line, add) in _COMMANDS.items():
        if commands is None or name in commands:
            add(sub, line)
            # before or after the command: `switchpot --json run maze`, `switchpot run maze -q`
            _add_output_options(sub.choices[name], argparse.SUPPRESS)
        else:
            sub.add_parser(name, help=line)
    return parser


#: What the command said it produced (its summary), for ``--json``.
_SUMMARY: dict[str, object] = {}


def _add_output_options(parser: argparse.ArgumentParser, default: object) -> None:
    group = parser.add_argument_group("output")
    loudness = group.add_mutually_exclusive_group()
    loudness.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        default=default,
        help="print errors only (no progress bars, no report lines, no warnings)",
    )
    loudness.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        default=default,
        help="also print the library's log (cache hits, solver statistics, timings)",
    )
    group.add_argument(
        "--json",
        action="store_true",
        default=default,
        help="print the command's summary (summary.json, report.json) as JSON on standard "
        "output, and nothing else there (the report lines go to standard error); an error is "
        'printed as {"error": ..., "exit_code": ...}',
    )


class _LogFormatter(logging.Formatter):
    """``switchpot: message`` (a warning or an error says so); ``--verbose`` adds the logger."""

    def __init__(self, verbose: bool) -> None:
        super().__init__()
        self.verbose = verbose

    def format(self, record: logging.LogRecord) -> str:
        text = record.getMessage()
        if record.exc_info:
            text += "\n" + self.formatException(record.exc_info)
        if record.levelno >= logging.WARNING and not text.startswith("switchpot"):
            text = f"switchpot: {record.levelname.lower()}: {text}"
        elif self.verbose:
            text = f"[{record.name}] {text}"
        return text


@contextlib.contextmanager
def _output(quiet: bool, verbose: bool, as_json: bool):
    """Where the command's report lines and the library's log go, for the command's duration:
    the log (logger ``switchpot``, and Python warnings) on standard error at INFO (``-v``:
    DEBUG, ``-q``: ERROR); the report lines on standard output, on standard error with
    ``--json``, nowhere with ``--quiet``; no progress bars with ``--quiet``."""
    logger = logging.getLogger("switchpot")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_LogFormatter(verbose))
    previous = (logger.level, logger.propagate, os.environ.get("TQDM_DISABLE"))
    logger.addHandler(handler)
    logger.setLevel(logging.ERROR if quiet else logging.DEBUG if verbose else logging.INFO)
    logger.propagate = False
    logging.captureWarnings(True)
    warnings_logger = logging.getLogger("py.warnings")
    warnings_logger.addHandler(handler)
    if quiet:
        os.environ["TQDM_DISABLE"] = "1"  # tqdm reads it (the sweep's workers inherit it)
    target = open(os.devnull, "w") if quiet else sys.stderr if as_json else None  # noqa: SIM115
    try:
        if target is None:
            yield
        else:
            with contextlib.redirect_stdout(target):
                yield
    finally:
        if quiet:
            target.close()
        logger.removeHandler(handler)
        warnings_logger.removeHandler(handler)
        logging.captureWarnings(False)
        logger.setLevel(previous[0])
        logger.propagate = previous[1]
        if previous[2] is None:
            os.environ.pop("TQDM_DISABLE", None)
        else:
            os.environ["TQDM_DISABLE"] = previous[2]


def _command_in(argv: Sequence[str]) -> str | None:
    """The command ``argv`` names (its first word that is one, skipping the value of
    ``--cache-dir``, also abbreviated or given as ``--cache-dir=DIR``), or ``None`` (none, or
    ``-h`` / ``--version`` before it: argparse answers those and stops)."""
    skip = False
    for word in argv:
        if skip:
            skip = False
        elif word in ("--", "-h") or (
            len(word) > 2 and ("--help".startswith(word) or "--version".startswith(word))
        ):
            return None
        elif word.startswith("--c") and "--cache-dir".startswith(word):
            skip = True  # its value follows
        elif word in _COMMANDS:
            return word
    return None


def main(argv: Sequence[str] | None = None, *, restore_signals: bool = True) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit code.

    Ctrl-C and SIGTERM end a command with 130 / 143 (:mod:`switchpot.interrupts`); once a run
    has been interrupted, further signals are ignored until the report is out, and with
    ``restore_signals`` (for callers in the same process) the handlers are then put back.
    """
    words = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(commands={_command_in(words)} - {None}).parse_args(words)
    if not hasattr(args, "run"):  # not the command _command_in found: parse with every one
        args = build_parser().parse_args(words)
    import matplotlib

    matplotlib.use("Agg")  # the CLI only writes files
    # --cache-dir reaches every compile of every command (and the processes a sweep starts)
    # through the variable that codegen.default_cache_dir reads; restored for in-process callers
    previous_cache = os.environ.get("SWITCHPOT_CACHE_DIR")
    if args.cache_dir:
        os.environ["SWITCHPOT_CACHE_DIR"] = str(args.cache_dir)
    handlers = interrupts.current_handlers()
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", False)
    as_json = getattr(args, "json", False)
    stdout = sys.stdout
    _SUMMARY.clear()
    error = None
    try:
        with (
            _output(quiet, verbose, as_json),
            interrupts.signals_as_exceptions() as received,
        ):
            try:
                code = args.run(args)
                interrupts.raise_if_pending()  # a signal whose exception compiled code lost
            except Exception as exc:
                if received:  # compiled code wrapped the interrupt in an error of its own
                    raise interrupts.interrupt_for(received[0]) from exc
                raise
    except SwitchpotError as exc:
        source = getattr(args, "source", None)
        where = f"{source}: " if source and str(source) not in str(exc) else ""
        error = f"{where}{exc}"
        print(f"switchpot {args.command}: error: {error}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt as interrupt:  # Ctrl-C, or SIGTERM (interrupts.Terminated)
        interrupts.ignore_further()  # a second Ctrl-C must not cut the report short
        print(
            f"switchpot {args.command}: {interrupts.describe(interrupt)}: the unfinished run "
            "wrote nothing (files already written are complete); run the command again to redo "
            "it",
            file=sys.stderr,
        )
        error = interrupts.describe(interrupt)
        code = interrupts.exit_code(interrupt)
    finally:
        if previous_cache is None:
            os.environ.pop("SWITCHPOT_CACHE_DIR", None)
        else:
            os.environ["SWITCHPOT_CACHE_DIR"] = previous_cache
    if code in interrupts.EXIT_CODES:
        interrupts.ignore_further()  # the process is ending: no traceback from a second signal
    if as_json:
        import json

        document = (
            {"command": args.command, "exit_code": code, "error": error}
            if error is not None or ("summary" not in _SUMMARY and not hasattr(args, "summary"))
            else _SUMMARY.get("summary", getattr(args, "summary", None))
        )
        stdout.write(json.dumps(document, indent=2, default=str) + "\n")
        stdout.flush()
    _SUMMARY.clear()
    if restore_signals:
        interrupts.restore(handlers)
    return code


def console() -> None:
    """The ``switchpot`` console script: :func:`main`, then exit with its code."""
    code = main(restore_signals=False)
    interrupts.ignore_further()  # its outputs are complete: a signal now must not kill it by -15
    sys.exit(code)


if __name__ == "__main__":
    console()
