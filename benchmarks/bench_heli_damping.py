"""The two readings of Table 5.1's ``k_w`` measured on the same runs (issue 16, item 1).

``Kw = k_w Im`` (``damping = "inertia"``, the default) against ``Kw = k_w mu_min I3``
(``"isotropic"``): App. B's bounds for each, then the LLC alone (30 deg and a spin, ideal torque;
5 deg through the rotor model), the single bubble of Fig. 5.4 and the path of Figs. 5.5-5.7,
continuous and sampled (0.03 s / 0.3 s). Numbers, not timings: run
``python -m benchmarks.bench_heli_damping``; docs/DEVELOPMENT.md quotes them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks.common import header
from switchpot import codegen, models
from switchpot.vehicles.helicopter import (
    HeliControlParameters,
    HelicopterController,
    appendix_b,
    certificate,
    default_path_problem,
    fly_bubble,
    fly_path,
    plan_heli_path,
    simulate_attitude,
)

READINGS = ("inertia", "isotropic")


def settling_time(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time after which ``y`` stays below ``level`` [s] (NaN: never)."""
    above = np.nonzero(y >= level)[0]
    if len(above) == 0:
        return float(t[0])
    return float(t[above[-1] + 1]) if above[-1] + 1 < len(t) else math.nan


def attitude(ctrl: HelicopterController) -> None:
    axis = np.array([1.0, -0.6, 0.4]) / np.linalg.norm([1.0, -0.6, 0.4])
    R0 = ctrl.trim.R @ Rotation.from_rotvec(math.radians(30.0) * axis).as_matrix()
    run = simulate_attitude(
        ctrl, R0, np.array([0.4, -0.3, 0.8]), duration=2.0, dt=0.002, actuation="torque"
    )
    rate, _ = run.decay_rate()
    torque = np.linalg.norm(run.U, axis=1)
    spin = np.linalg.norm(run.X[:, 15:18], axis=1)
    print(
        f"  LLC 30 deg + spin (torque): Vr rate {rate:6.2f} 1/s, settles to 1 deg in "
        f"{settling_time(run.t, np.degrees(run.angle), 1.0):5.3f} s, to 0.01 deg in "
        f"{settling_time(run.t, np.degrees(run.angle), 0.01):5.3f} s; max |tau| {torque.max():5.2f}"
        f" N m, max |Omega| {spin.max():5.2f} rad/s"
    )
    axis = np.array([-0.3, 1.0, 0.5]) / np.linalg.norm([-0.3, 1.0, 0.5])
    R0 = ctrl.trim.R @ Rotation.from_rotvec(math.radians(5.0) * axis).as_matrix()
    run = simulate_attitude(ctrl, R0, np.array([0.1, -0.1, 0.2]), duration=2.0, dt=0.002)
    weight = ctrl.weight
    print(
        f"  LLC 5 deg + spin (rotor):   Vr rate {run.decay_rate()[0]:6.2f} 1/s, settles to 0.01 "
        f"deg in {settling_time(run.t, np.degrees(run.angle), 0.01):5.3f} s; max Tt / (0.5 m g) "
        f"{run.U[:, 1].max() / (0.5 * weight):5.3f}, max residual {run.residual.max():.1e} N m"
    )


def flight(ctrl: HelicopterController, label: str, run, path=None) -> None:
    cert = certificate(run, path)
    P = ctrl.params
    v_bound = math.sqrt(2.0 * P.kt / ctrl.m)  # (5.40)
    speed = np.linalg.norm(run.X[:, 3:6], axis=1)
    spin = np.linalg.norm(run.X[:, 15:18], axis=1)
    rho = run.rho()
    if path is None:
        arrive = f"rho < 0.01 from {settling_time(run.t, rho, 0.01):6.2f} s"
    else:
        arrive = f"reached {bool(run.reached)} at {run.t[-1]:6.1f} s"
    # the LLC's tracking error of the HLC's R_r (its latest sample in the sampled loop)
    angles = np.degrees(np.arccos(np.clip(1.0 - run.monitors["Vr"] / 2.0, -1.0, 1.0)))
    error, rms = float(angles.max()), float(np.sqrt(np.mean(angles**2)))
    entry = cert.get("sample_times")
    covered = "" if entry is None else f", App. B covers the pair: {entry['holds']}"
    print(
        f"  {label:16s} {arrive}; max rho {rho.max():.3f}; max |v| / sqrt(2 kt/m) "
        f"{speed.max() / v_bound:.3f}; max |Omega| {spin.max():.3f} rad/s; max LLC error "
        f"{error:.3f} deg (rms {rms:.3f}); max body tilt "
        f"{cert['max_body_tilt_deg']:.2f} deg; Tm / m g in [{run.U[:, 0].min() / ctrl.weight:.3f}, "
        f"{run.U[:, 0].max() / ctrl.weight:.3f}], max Tt / (0.5 m g) "
        f"{run.U[:, 1].max() / (0.5 * ctrl.weight):.3f}; max LLC residual "
        f"{cert['max_llc_residual_Nm']:.1e} N m; holds {cert['holds']}{covered}"
    )


def main() -> None:
    header("helicopter: the two readings of k_w (Kw = k_w Im or k_w mu_min I3)")
    compiled = codegen.compile(models.get("helicopter"))
    scene, start, goal = default_path_problem()
    path = plan_heli_path(scene, start, goal, goal_yaw=math.radians(10.0))
    for reading in READINGS:
        ctrl = HelicopterController(compiled, HeliControlParameters(damping=reading))
        inertia = np.diag(ctrl.Im)
        b = appendix_b(ctrl.params, ctrl.m, inertia)
        small = appendix_b(ctrl.params, ctrl.m, inertia, float(path.radii.min()))
        print(f"\n{reading}: Kw = {np.round(b.Kw, 3).tolist()} N m s")
        print(
            f"  App. B: lambda_f certified {b.lambda_f_certified:.4f} 1/s at eps_f = {b.eps_f} "
            f"(best {b.lambda_f_best:.4f}); LLC sampled rate at 0.03 s "
            f"{b.fast_rate(0.03):.3f} 1/s; dTl_max {b.dTl_max:.4f} s; dTh_max {b.dTh_max:.2f} s"
            f" (Rb 2 m), {small.dTh_max:.3f} s (Rb {small.Rb:.3f} m); region-wide dTl "
            f"{b.dTl_region * 1e3:.3f} ms, dTh {b.dTh_region:.4f} s (Rb 2 m), "
            f"{small.dTh_region:.4f} s (Rb {small.Rb:.3f} m)"
        )
        attitude(ctrl)
        for sampled in (False, True):
            mode = "sampled" if sampled else "continuous"
            flight(ctrl, f"bubble {mode}", fly_bubble(ctrl, sampled=sampled, duration=60.0))
        for sampled in (False, True):
            mode = "sampled" if sampled else "continuous"
            flight(ctrl, f"path {mode}", fly_path(ctrl, path, sampled=sampled), path)


if __name__ == "__main__":
    main()
