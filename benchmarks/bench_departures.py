"""The dissertation's literal choices against ours, where the literal choice runs
(``docs/DEPARTURES.md`` cites these numbers).

Run: ``python -m benchmarks.bench_departures``. Nothing in the library is changed: a literal
choice without a parameter is forced here (a frozen gain dataclass set past its check, a
potential swapped in a subprocess) and said so. Each run is short (a few seconds).
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import header

deg = math.radians


# -- the wheeled pendulum (Ch. 4) ----------------------------------------------------------------
def _forced_lower(kqv: float, kav: float):
    """Table 4.1's dampings, which ``LowerLevelGains`` refuses (under-damped): set past the
    check on a valid instance (frozen dataclass)."""
    from switchpot.vehicles.wheeled_pendulum.gains import LowerLevelGains

    g = LowerLevelGains()
    object.__setattr__(g, "kqv", kqv)
    object.__setattr__(g, "kav", kav)
    return g


def _overshoot(signal: np.ndarray, target: float, start: float) -> float:
    """Largest excursion past ``target`` on the far side from ``start``."""
    s = np.sign(target - start) or 1.0
    return float(max(0.0, np.max(s * (signal - target))))


def pendulum() -> None:
    from switchpot.potentials import wrap_angle
    from switchpot.vehicles.wheeled_pendulum.control import THETA, V, compiled_pendulum, fss_slope
    from switchpot.vehicles.wheeled_pendulum.gains import (
        LowerLevelGains,
        PositionGains,
        VelocityGains,
    )
    from switchpot.vehicles.wheeled_pendulum.simulation import simulate_position, simulate_velocity

    print(
        "\n-- pendulum lower level: ours (kqv 20, kav 70) vs Table 4.1 (kqv 5, kav 50), forced --"
    )
    for name, lo in (("ours", LowerLevelGains()), ("Table 4.1", _forced_lower(5.0, 50.0))):
        r = simulate_velocity(
            [0, 0, 0, deg(10), 0, 1.0, 0],
            0.0,
            math.pi / 6,
            alpha_m=deg(20),
            duration=25.0,
            gains=VelocityGains(lower=lo),
        )
        he = wrap_angle(r.x[:, THETA] - math.pi / 6)
        print(
            f"  {name:10s} Fig. 4.3 stop (cz = R): v within 2 cm/s after "
            f"{r.settling_time(r.x[:, V], 0.02):6.2f} s, "
            f"heading within 1 deg after {r.settling_time(he, deg(1)):5.2f} s "
            f"(overshoot {math.degrees(_overshoot(r.x[:, THETA], math.pi / 6, 0.0)):.2f} deg), "
            f"max |alpha| {math.degrees(r.max_abs_alpha):.2f} deg"
        )
        r = simulate_velocity(
            [0, 0, 0, 0, 0, 0, 0],
            7.0,
            math.pi / 6,
            alpha_m=deg(45),
            duration=30.0,
            gains=VelocityGains(lower=lo),
        )
        print(
            f"  {'':10s} Fig. 4.4 step to 7 m/s, alpha_m 45 deg: within 2 % after "
            f"{r.settling_time(r.x[:, V] - 7.0, 0.14):6.2f} s, max |alpha| "
            f"{math.degrees(r.max_abs_alpha):.2f} deg, finite {bool(np.isfinite(r.x).all())}"
        )
        r = simulate_position(
            [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            (0.0, 0.0),
            0.0,
            alpha_m=deg(20),
            duration=90.0,
            gains=PositionGains(lower=lo),
        )
        e = r.x[-1]
        done = [t for t, what in r.events if what.startswith("done")]
        print(
            f"  {'':10s} position (2, 1) -> 0: done at {done[0] if done else 'never':} s, "
            f"final error {1e3 * math.hypot(e[0], e[1]):.2f} mm, max |alpha| "
            f"{math.degrees(r.max_abs_alpha):.2f} deg"
        )

    print("\n-- pendulum velocity gains: (omega, zeta) per alpha_m (ours) vs one fixed (kr, kv) --")
    c = fss_slope(compiled_pendulum())
    kr20, kv20 = VelocityGains().resolve(c, deg(20))
    print(f"  fixed pair = ours at alpha_m 20 deg: kr {kr20:.4f}, kv {kv20:.4f}")
    for am in (20, 45):
        for name, g in (("ours", VelocityGains()), ("fixed", VelocityGains(kr=kr20, kv=kv20))):
            r = simulate_velocity(
                [0, 0, 0, 0, 0, 0, 0], 7.0, math.pi / 6, alpha_m=deg(am), duration=30.0, gains=g
            )
            kr, kv = g.resolve(c, deg(am))
            v = r.x[:, V]
            print(
                f"  alpha_m {am} deg {name:5s} (kr {kr:.3f}, kv {kv:.4f}): 7 m/s within 2 % after "
                f"{r.settling_time(v - 7.0, 0.14):6.2f} s, "
                f"overshoot {_overshoot(v, 7.0, 0.0):.3f} m/s, "
                f"max |alpha| {math.degrees(r.max_abs_alpha):.2f} deg"
            )

    print(
        "\n-- pendulum position controller: alpha_r filtered + gated (ours) vs nearly the text's "
        "solved alpha_r, and without the terminal manoeuvre --"
    )
    variants = {
        "ours": PositionGains(),
        "alpha_r ~ solved (rate 200/s, no gate)": PositionGains(tracking_rate=200.0, eps=1e3),
        "no terminal manoeuvre (Prop. 4.2 alone)": PositionGains(terminal_radius=1e-9),
    }
    for name, g in variants.items():
        t0 = time.perf_counter()
        try:
            r = simulate_position(
                [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                (0.0, 0.0),
                0.0,
                alpha_m=deg(20),
                duration=90.0,
                gains=g,
            )
        except Exception as exc:  # a refusal is a measurement too
            print(f"  {name}: refused: {type(exc).__name__}: {exc}")
            continue
        x = r.x
        rho = np.hypot(x[:, 0], x[:, 1])
        done = [t for t, what in r.events if what.startswith("done")]
        finite = bool(np.isfinite(x).all())
        within = np.flatnonzero(rho < 0.01)
        print(
            f"  {name}: finite {finite}, done at "
            f"{done[0] if done else 'never'} s, first within 1 cm "
            f"at {r.t[within[0]] if within.size else float('nan'):.1f} s, rho at end "
            f"({r.t[-1]:.1f} s) {1e3 * rho[-1]:.2f} mm, heading error at end "
            f"{math.degrees(float(wrap_angle(x[-1, THETA]))):.2f} deg, max |alpha| "
            f"{math.degrees(r.max_abs_alpha):.2f} deg (limit 20), "
            f"wall {time.perf_counter() - t0:.1f} s"
        )


# -- NMPC (Ch. 6) --------------------------------------------------------------------------------
def nmpc() -> None:
    from switchpot.nmpc.planners import WheeledPendulumPlanner
    from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1

    print(
        "\n-- NMPC Sec. 6.3 plan (Table 6.1 goal): effort term 0.1 (ours) vs 0 (the text's |v| "
        "alone), and without the added bounds --"
    )
    base = IWP_PLAN_TABLE_6_1
    variants = {
        "ours (c = 0.1, |tau| <= 0.7, |thetadot| <= 0.5)": base,
        "c = 0 (cost |v| only)": dataclasses.replace(base, effort_weight=0.0),
        "c = 0.1, no torque / yaw-rate bounds": dataclasses.replace(
            base, tau_max=None, thetadot_max=None
        ),
        "c = 0, no torque / yaw-rate bounds (Table 6.1 literal)": dataclasses.replace(
            base, effort_weight=0.0, tau_max=None, thetadot_max=None
        ),
    }
    planner0 = WheeledPendulumPlanner()
    for name, pp in variants.items():
        pl = WheeledPendulumPlanner(pp, planner0.compiled)
        t0 = time.perf_counter()
        plan = pl.plan()
        wall = time.perf_counter() - t0
        t = np.linspace(0.0, plan.grid.horizon, 3001)
        d = plan.dense(t)
        path = float(np.trapezoid(np.abs(d["v"]), t))
        effort = float(np.trapezoid(d["thetaddot"] ** 2 + d["alphaddot"] ** 2, t))
        s = plan.summary()
        tau = (
            np.hypot(d["tau_r"], d["tau_l"])
            if "tau_r" in d
            else np.hypot(plan.nodes["tau_r"], plan.nodes["tau_l"])
        )
        # when the vehicle is within 1 cm of the end point (re-timing shows as a different arrival)
        end = np.array(s["end_point"])
        dist = np.hypot(d["xo"] - end[0], d["yo"] - end[1])
        arrive = float(t[np.flatnonzero(dist > 0.01)[-1] + 1]) if np.any(dist > 0.01) else 0.0
        print(
            f"  {name}: {plan.result.status}, {plan.result.iterations} iterations, "
            f"{1e3 * wall:.0f} ms; "
            f"path {path:.4f} m, effort int(thetaddot^2+alphaddot^2) {effort:.3f}, "
            f"max |v| {s['max_abs_v']:.3f} m/s, "
            f"max |thetadot| {float(np.abs(d['thetadot']).max()):.3f} rad/s, "
            f"max |alpha| {s['max_abs_alpha']:.4f} rad, max |tau| {float(tau.max()):.3f} N m, "
            f"within 1 cm of the end from {arrive:.2f} s of {plan.grid.horizon:.2f} s, end "
            f"({end[0]:.4f}, {end[1]:.4f})"
        )


# -- steered vehicles: B smooth vs (3.19)'s kinked one, on the tricycle maze ---------------------
_TRICYCLE = """
import json, sys
import switchpot.navigation.potentials as P
if sys.argv[1] == "literal":
    P.potential_b_smooth = P.potential_b  # (3.19): gamma sin^2(theta/4) of the wrapped heading
from switchpot.cli import main
rc = main(["run", "maze", "--vehicle", "tricycle", "--out", sys.argv[2], "--no-progress"])
print(json.dumps(json.load(open(sys.argv[2] + "/summary.json"))["certificate"]))
"""


def tricycle() -> None:
    print(
        "\n-- tricycle maze (switchpot run maze --vehicle tricycle): B's heading term "
        "sin^2(theta/2) (ours) vs (3.19)'s sin^2(theta/4), swapped in a subprocess --"
    )
    for name in ("ours", "literal"):
        with tempfile.TemporaryDirectory() as tmp:
            out = subprocess.run(
                [sys.executable, "-c", _TRICYCLE, name, tmp + "/run"],
                capture_output=True,
                text=True,
                timeout=600,
            )
            try:
                c = json.loads(out.stdout.strip().splitlines()[-1])
            except (IndexError, json.JSONDecodeError):
                print(f"  {name}: failed: {out.stderr[-500:]}")
                continue
        print(
            f"  {name:8s} goal {c['goal_reached']} at {c['time']:.1f} s, switches {c['switches']}, "
            f"position error {100 * c['final_position_error']:.2f} cm, heading error "
            f"{math.degrees(c['final_heading_error']):.1f} deg, min clearance "
            f"{100 * c['min_clearance']:.1f} cm, max V rise {c['max_lyapunov_increase']:.2e}, "
            f"tau {c['max_torque_ratio']:.3f}, KE {c['max_kinetic_ratio']:.3f}, holds {c['holds']}"
        )


# -- the Sec. 3.6 experiment with Fig. 3.8's U_KE_max and delta ----------------------------------
def experiment() -> None:
    from switchpot import codegen, models
    from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1
    from switchpot.vehicles.unicycle.experiment.problems import experiment_problem
    from switchpot.vehicles.unicycle.jobs import run_experiment_problem

    print(
        "\n-- Sec. 3.6 experiment (built-in `experiment`): Table 3.1 (ours) vs Fig. 3.8's "
        "U_KE_max = 0.00375 J, delta = 0.5 --"
    )
    model = codegen.compile(models.get("unicycle"))
    base = UNICYCLE_CONTROL_TABLE_3_1
    variants = {
        "ours (U_KE_max 0.13644 J, delta 0.125)": base,
        "Fig. 3.8 U_KE_max 0.00375 J, delta 0.125": dataclasses.replace(base, U_KE_max=0.00375),
        "Fig. 3.8 U_KE_max 0.00375 J, delta 0.5": dataclasses.replace(
            base, U_KE_max=0.00375, delta=0.5
        ),
    }
    for name, p in variants.items():
        known, unknown, task = experiment_problem()
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            try:
                s = run_experiment_problem(
                    "experiment", known, unknown, [task], Path(tmp), model=model, parameters=p
                )
            except Exception as exc:
                print(f"  {name}: refused: {type(exc).__name__}: {exc}")
                continue
        robots = s.get("robots") or [s]
        r = robots[0]
        keys = (
            "reached",
            "goal_reached",
            "time",
            "simulated_time_s",
            "final_position_error",
            "max_kinetic_ratio",
            "max_torque_ratio",
            "min_clearance",
            "switches",
            "stalled",
            "holds",
            "bounds_hold",
        )
        flat = {k: r[k] for k in keys if k in r}
        cert = r.get("certificate", {})
        flat.update({k: cert[k] for k in keys if k in cert})
        print(f"  {name}: {json.dumps(flat)} (wall {time.perf_counter() - t0:.1f} s)")


def main() -> None:
    header("departures: the dissertation's literal choices against ours")
    t0 = time.perf_counter()
    only = set(sys.argv[1:])
    for part in (pendulum, nmpc, tricycle, experiment):
        if not only or part.__name__ in only:
            part()
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
