"""Sec. 3.6 experiment loop: real-time factor of the one-robot maze experiment (unknown circles,
range sensors, speed set-points) and of the three-robot run (reactive avoidance, and with
reserved bubbles, against each other), plus the kinematic switching.

Per robot and sample period (0.075 s) the loop makes one compiled call for the onboard dynamic
closed loop and one for the plant; every 0.15 s a 16-ray scan and one Alg. 3.5.1 decision run in
Python. The real-time factor is simulated seconds per wall second (for several robots: of all of
them together, stepped in lock-step). Planning, compilation and ``chi_m`` are excluded.

Run: ``python -m benchmarks.bench_experiment``.
"""

from __future__ import annotations

import statistics
import time

from benchmarks.common import header


def _experiment(model, repeat: int = 3):
    from switchpot.vehicles.unicycle.experiment import Experiment, experiment_problem

    known, unknown, task = experiment_problem()
    experiment = Experiment(model, known, unknown)
    plans = [experiment.plan(task)]
    return [experiment.run([task], plans=plans) for _ in range(repeat)]


def _multi(model, repeat: int = 3, **settings):
    from switchpot.vehicles.unicycle.experiment import (
        Experiment,
        ExperimentSettings,
        multi_robot_problem,
    )

    known, tasks = multi_robot_problem()
    experiment = Experiment(model, known, settings=ExperimentSettings(**settings))
    plans = [experiment.plan(task) for task in tasks]
    return [experiment.run(tasks, plans=plans) for _ in range(repeat)]


def _line(label: str, results) -> None:
    result = results[-1]
    walls = [r.wall_time for r in results]
    wall = statistics.median(walls)
    simulated = float(result.t[-1])
    samples = round(simulated / result.settings.sample_period)
    robots = len(result.robots)
    print(
        f"{label:22s} {robots} robot(s), simulated {simulated:6.1f} s, wall {wall * 1e3:7.1f} ms "
        f"(median of {len(walls)}), real-time factor {simulated / wall:6.0f}, "
        f"{wall / (samples * robots) * 1e6:5.1f} us per robot-sample"
    )
    for run in result.robots:
        c = run.certificate
        print(
            f"    {run.name:8s} reached={c.goal_reached!s:5s} bounds_hold={c.bounds_hold!s:5s} "
            f"tau {c.max_torque_ratio:.3f} KE {c.max_kinetic_ratio:.3f} "
            f"V/Kp {c.max_lyapunov_level:.4f} rho/R {c.max_rho_ratio:.3f} "
            f"clearance {c.min_clearance * 100:.1f} cm"
            + (
                f" robot distance {c.min_robot_distance:.3f} m"
                if robots > 1
                else f" unknown clearance {c.min_unknown_clearance * 100:.1f} cm"
            )
        )


def main() -> None:
    from switchpot import codegen, models
    from switchpot.vehicles.unicycle.kinematic import KinematicNavigator, kinematic_problem

    header("switchpot: Sec. 3.6 experiment loop (set-points, sensors, several robots)")
    model = codegen.compile(models.get("unicycle"))
    start = time.perf_counter()
    experiment = _experiment(model)
    multi = _multi(model)
    reserved = _multi(model, reserve_bubbles=True)
    _line("experiment (maze)", experiment)
    _line("multi-robot (room)", multi)
    _line("  + reserved bubbles", reserved)
    finish = [[r.certificate.time for r in result.robots] for result in (multi[-1], reserved[-1])]
    cost = [
        statistics.median(r.wall_time for r in results) / float(results[-1].t[-1])
        for results in (multi, reserved)
    ]
    print(
        f"    reservation: last arrival {max(finish[1]):.1f} s vs {max(finish[0]):.1f} s reactive "
        f"(x{max(finish[1]) / max(finish[0]):.2f}), wall per simulated second "
        f"x{cost[1] / cost[0]:.2f}, min robot distance {reserved[-1].min_robot_distance():.3f} m "
        f"vs {multi[-1].min_robot_distance():.3f} m"
    )
    scene, begin, goal = kinematic_problem()
    navigator = KinematicNavigator(model, scene)
    plan = navigator.plan(begin, goal)
    runs = [navigator.run(begin, goal, plan=plan) for _ in range(3)]
    wall = statistics.median(r.wall_time for r in runs)
    print(
        f"{'kinematic (maze)':22s} 1 robot(s), simulated {runs[-1].t[-1]:6.1f} s, wall "
        f"{wall * 1e3:7.1f} ms (median of 3), real-time factor {runs[-1].t[-1] / wall:6.0f}, "
        f"certificate holds: {runs[-1].certificate.holds}"
    )
    print(f"total benchmark time {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
