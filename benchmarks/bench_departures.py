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
import os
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
        for name, g in (
            ("ours", VelocityGains()),
            ("fixed", VelocityGains(kr=kr20, kv=kv20)),
            ("T4.1", VelocityGains(kr=20.0, kv=4.0)),  # Table 4.1's garbled kr = 20, kv = 4
        ):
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
            f"  {name:8s} goal {c['goal_reached']} at {c['time_s']:.1f} s, switches "
            f"{c['switches']}, position error {100 * c['final_position_error_m']:.2f} cm, heading "
            f"error {math.degrees(c['final_heading_error_rad']):.1f} deg, min clearance "
            f"{100 * c['min_clearance_m']:.1f} cm, max V rise {c['max_lyapunov_increase']:.2e}, "
            f"tau {c['max_torque_ratio']:.3f}, KE {c['max_kinetic_ratio']:.3f}, holds {c['holds']}"
        )


# -- the tricycle's kinetic energy: physical form (ours) vs (2.15)-(2.18) -------------------------
_TRICYCLE_KE = """
import inspect, json, sys
import numpy as np
import switchpot.models.tricycle as T
if sys.argv[1] == "literal":  # (2.15), (2.18): v^2 = xdot^2 + ydot^2 of (2.13) for C and S
    src = inspect.getsource(T.build)
    for a, b in (("mp * translational(d, 0)", "mp * (xd**2 + yd**2 + thd**2 * d**2)"),
                 ("mw * translational(l, 0)", "mw * (xd**2 + yd**2 + thd**2 * l**2)")):
        assert a in src
        src = src.replace(a, b)
    ns = dict(vars(T))
    exec("from __future__ import annotations\\n" + src, ns)
    T.build = ns["build"]
from switchpot import codegen, models
m = codegen.compile(models.get("tricycle"))
rng = np.random.default_rng(0)
X = rng.uniform(-1, 1, (200, 6))
U = rng.uniform(-1, 1, (200, 2))
out = [np.array(m.dynamics(x, u)).ravel().tolist() for x, u in zip(X, U)]
print(json.dumps({"key": m.key, "xdot": out}))
"""


def tricycle_kinetic_energy() -> None:
    print(
        "\n-- tricycle kinetic energy: physical form (ours) vs (2.15)/(2.18) with v^2 = xdot^2 + "
        "ydot^2, both derived (fresh model cache), xdot at 200 random states and inputs --"
    )
    got = {}
    for name in ("ours", "literal"):
        with tempfile.TemporaryDirectory() as tmp:
            env = {**os.environ, "SWITCHPOT_CACHE_DIR": tmp}
            out = subprocess.run(
                [sys.executable, "-c", _TRICYCLE_KE, name],
                capture_output=True,
                text=True,
                timeout=600,
                env=env,
            )
        try:
            got[name] = json.loads(out.stdout.strip().splitlines()[-1])
        except (IndexError, json.JSONDecodeError):
            print(f"  {name}: failed: {out.stderr[-500:]}")
            return
    a, b = (np.array(got[k]["xdot"]) for k in ("ours", "literal"))
    print(
        f"  model keys {got['ours']['key']} (ours) and {got['literal']['key']} (literal): "
        f"max |xdot difference| {np.abs(a - b).max():.3e} (max |xdot| {np.abs(a).max():.3g})"
    )


# -- chi_m (Fig. 3.2) and Table 3.2: refined maxima (ours) vs the text's grid values ---------------
def unicycle_bounds() -> None:
    from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1 as P
    from switchpot.vehicles.unicycle.gains import unicycle_chi_m, unicycle_speed_suprema

    print("\n-- chi_m (Fig. 3.2) and Table 3.2: refined maxima (ours) vs grid and the text --")
    text = {("A", None): 30.74, ("B", None): 24.80, ("B", "last"): 82.04}
    for (kind, which), printed in text.items():
        m = unicycle_chi_m(kind, R=P.R_last if which else None)
        print(
            f"  chi_m {kind}{' (last bubble)' if which else '':14s} text {printed:.2f}, grid "
            f"(45x49x49) {m.grid_value:.6f}, refined {m.value:.6f} "
            f"(grid {100 * (m.grid_value / m.value - 1):+.4f} %, "
            f"text {100 * (printed / m.value - 1):+.4f} %): a gain Kp ~ 1/chi_m from the "
            f"text's value is {100 * (m.value / printed - 1):+.4f} % above the certified one"
        )
    table = {"A": (10.65178, 0.306647), "B": (9.75369, 0.504752)}
    for kind, (v_t, w_t) in table.items():
        s = unicycle_speed_suprema(kind)
        print(
            f"  Table 3.2 {kind}: v_s text {v_t}, ours {s.v_s:.6f} "
            f"({100 * (v_t / s.v_s - 1):+.4f} %); "
            f"w_s text {w_t}, ours {s.w_s:.6f} ({100 * (w_t / s.w_s - 1):+.4f} %)"
        )


# -- navigation of the unicycle (Ch. 3): Alg. 3.5.1's literal choices on the default maze ---------
def navigation() -> None:
    from switchpot import codegen, models
    from switchpot.kinds.navigation import navigate
    from switchpot.maps import default_maze
    from switchpot.navigation.settings import NavigationSettings
    from switchpot.scenario import default_scenario
    from switchpot.vehicles.unicycle import UnicycleNavigator

    print(
        "\n-- default maze (unicycle): ours (adaptive bubbles, plan for the bubble Ro, bubble "
        "axis along the step) vs Alg. 3.5.1 / Sec. 3.5.1 literal (fixed Ro, plan for the "
        "disc Ri, axis at the target) --"
    )
    base = default_scenario()
    variants = {
        "ours": {},
        "fixed bubble": dict(bubble_size="fixed"),
        "fixed, plan for Ri": dict(bubble_size="fixed", plan_for="robot"),
        "fixed, axis at target": dict(bubble_size="fixed", bubble_axis="target"),
        "fixed, plan for Ri, axis at target (literal)": dict(
            bubble_size="fixed", plan_for="robot", bubble_axis="target"
        ),
    }
    for name, kw in variants.items():
        sc = dataclasses.replace(base, settings=dataclasses.replace(base.settings, **kw))
        r = navigate(sc)
        c = r.certificate.as_dict()
        print(
            f"  {name:46s} goal {c['goal_reached']} at {c['time']:.2f} s, switches "
            f"{c['switches']}, stalled {c['stalled']}, min clearance "
            f"{100 * c['min_clearance']:.1f} cm, holds {c['holds']}"
        )

    print("\n-- the same on 40 random rooms (`sweep random:40 --seed 2005` scenes) --")
    from switchpot.sweep.jobs import random_scenario, scene_seed

    rooms = [random_scenario(scene_seed(2005, k)) for k in range(40)]
    for name in ("ours", "fixed bubble", "fixed, plan for Ri, axis at target (literal)"):
        counts: dict[str, int] = {}
        times = []
        for room in rooms:
            sc = dataclasses.replace(
                room, settings=dataclasses.replace(room.settings, **variants[name])
            )
            try:
                c = navigate(sc).certificate.as_dict()
            except Exception as exc:
                status = type(exc).__name__
            else:
                status = (
                    "reached" if c["goal_reached"] else "stalled" if c["stalled"] else "timeout"
                )
                if not c["holds"] and c["goal_reached"]:
                    status = "reached, bound missed"
                if c["goal_reached"]:
                    times.append(c["time"])
            counts[status] = counts.get(status, 0) + 1
        mean = f"{np.mean(times):.1f} s" if times else "n/a"
        print(f"  {name:46s} {dict(sorted(counts.items()))}, mean time to goal {mean}")

    print("\n-- Remark 2.2: maze start at 0.5 m/s (U_KE 16.7 U_KE_max): refuse (ours) vs brake --")
    model = codegen.compile(models.get("unicycle"))
    fast = np.array([*base.start, 0.5, 0.0])
    for mode in ("refuse", "brake"):
        nav = UnicycleNavigator(
            model, default_maze().scene, settings=NavigationSettings(fast_start=mode)
        )
        try:
            r = nav.run(fast, base.goal)
        except Exception as exc:
            print(f"  {mode}: {type(exc).__name__}: {str(exc)[:160]}...")
            continue
        c = r.certificate
        b = c.braking
        print(
            f"  {mode}: braking {b}; goal {c.as_dict()['goal_reached']} at "
            f"{c.as_dict()['time']:.1f} s, holds {c.holds}"
        )


# -- the helicopter's kr = 25 (Table 5.1): a small-error gain ------------------------------------
def helicopter() -> None:
    from scipy.spatial.transform import Rotation

    from switchpot import codegen, models
    from switchpot.vehicles.helicopter import (
        HeliControlParameters,
        HelicopterController,
        simulate_attitude,
    )

    print(
        "\n-- helicopter LLC (kr = 25, Kw = k_w Im) from an attitude error, through the rotor "
        "model: the torque it asks and what the rotors realise --"
    )
    ctrl = HelicopterController(codegen.compile(models.get("helicopter")), HeliControlParameters())
    axis = np.array([1.0, -0.6, 0.4]) / np.linalg.norm([1.0, -0.6, 0.4])
    for angle in (5.0, 10.0, 20.0, 30.0):
        R0 = ctrl.trim.R @ Rotation.from_rotvec(math.radians(angle) * axis).as_matrix()
        try:
            run = simulate_attitude(ctrl, R0, np.zeros(3), duration=2.0, dt=0.002)
        except Exception as exc:
            print(f"  {angle:4.0f} deg: {type(exc).__name__}: {str(exc)[:200]}")
            continue
        ang = np.degrees(run.angle)
        print(
            f"  {angle:4.0f} deg: max residual of the torque inversion {run.residual.max():.2e} "
            f"N m, max Tt / (0.5 m g) {run.U[:, 1].max() / (0.5 * ctrl.weight):.3f}, error at "
            f"2 s {ang[-1]:.4f} deg, finite {bool(np.isfinite(run.X).all())}"
        )

    print(
        "\n-- helicopter Kw read literally as k_w I3 = 28.087 I3 N m s (forced by a subclass of "
        "HeliControlParameters) vs ours k_w Im, single bubble of Fig. 5.4, 20 s --"
    )
    from switchpot.vehicles.helicopter import fly_bubble
    from switchpot.vehicles.helicopter.gains import HeliControlParameters as _P

    class IdentityDamping(_P):
        # used by the attitude law when damping != "inertia"
        def damping_matrix(self, inertia):  # the text's Kw = k_w I
            return self.k_w * np.eye(3)

    compiled = codegen.compile(models.get("helicopter"))
    for name, params in (
        ("ours k_w Im", _P()),
        ("literal k_w I3", IdentityDamping(damping="isotropic")),
    ):
        c = HelicopterController(compiled, params)
        for sampled in (False, True):
            try:
                with np.errstate(all="ignore"):
                    run = fly_bubble(c, sampled=sampled, duration=20.0)
            except Exception as exc:
                print(
                    f"  {name:15s} {'sampled' if sampled else 'continuous':10s}: "
                    f"{type(exc).__name__}: {str(exc)[:200]}"
                )
                continue
            rho = run.rho()
            spin = np.linalg.norm(run.X[:, 15:18], axis=1)
            finite = bool(np.isfinite(run.X).all())
            print(
                f"  {name:15s} {'sampled' if sampled else 'continuous':10s}: finite {finite}, "
                f"max rho {np.nanmax(rho):.3g}, rho at {run.t[-1]:.1f} s {rho[-1]:.3g}, max "
                f"|Omega| {np.nanmax(spin):.3g} rad/s"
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
    from switchpot.vehicles.unicycle.experiment.settings import ExperimentSettings

    fig38 = dataclasses.replace(base, U_KE_max=0.00375, delta=0.5)
    long = ExperimentSettings(t_max=3000.0, stall_time=3000.0)
    variants = {
        "ours (U_KE_max 0.13644 J, delta 0.125)": (base, None),
        "Fig. 3.8 U_KE_max 0.00375 J, delta 0.125": (
            dataclasses.replace(base, U_KE_max=0.00375),
            None,
        ),
        "Fig. 3.8 U_KE_max 0.00375 J, delta 0.5": (fig38, None),
        "Fig. 3.8, no stall stop, t_max 3000 s": (fig38, long),
    }
    for name, (p, settings) in variants.items():
        known, unknown, task = experiment_problem()
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            try:
                s = run_experiment_problem(
                    "experiment",
                    known,
                    unknown,
                    [task],
                    Path(tmp),
                    model=model,
                    parameters=p,
                    settings=settings,
                )
            except Exception as exc:
                print(f"  {name}: refused: {type(exc).__name__}: {exc}")
                continue
        robots = s.get("robots") or [s]
        r = robots[0]
        keys = (
            "reached",
            "goal_reached",
            "time_s",
            "simulated_time_s",
            "final_position_error_m",
            "max_kinetic_ratio",
            "max_torque_ratio",
            "min_clearance_m",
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
    for part in (
        pendulum,
        nmpc,
        unicycle_bounds,
        navigation,
        tricycle,
        tricycle_kinetic_energy,
        experiment,
        helicopter,
    ):
        if not only or part.__name__ in only:
            part()
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
