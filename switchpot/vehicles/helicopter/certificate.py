"""What a helicopter flight shows (Sec. 5.3-5.4): containment, Table 5.1's input ranges, the
tilt bound (5.42)/(5.45), ``W_path`` (5.46) dropping at every switch, the solve residuals.

Apart because it reads a finished run (and its plan) and nothing else: the flights never
consult it; the jobs write it into ``summary.json``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from switchpot.certificates import Check
from switchpot.vehicles.helicopter.flight import HeliPath
from switchpot.vehicles.helicopter.rotations import _tilt, heading_of
from switchpot.vehicles.helicopter.sampling import SampleTimeBounds, appendix_b
from switchpot.vehicles.helicopter.simulation import HeliRun


def certificate(run: HeliRun, path: HeliPath | None = None) -> dict[str, Any]:
    """What the run shows, as JSON-able numbers (the bounds of Sec. 5.3-5.4).

    Returns
    -------
    dict
        ``reached``, ``left_bubble`` (max ``rho >= 1``), ``max_rho``, input ranges and whether
        they lie in Table 5.1's limits, tilt maxima against ``trim + gamma_i``, ``W_path`` at
        the switches and whether it dropped at each, the LLC/HLC solve residuals,
        ``min_clearance_margin`` (clearance of the centre of mass minus the half length, for a
        path) and ``holds``: all of reached, inside, no collision, inputs in range, tilt bound,
        ``W_path`` dropping; ``time_scales`` (:func:`time_scale_entry`, Sec. 2.4's separation)
        and, for a sampled run, ``sample_times`` (:func:`sample_time_entry`), neither counted
        in ``holds``.
    """
    P, trim = run.params, run.trim
    U = run.U
    weight = run.weight
    gamma = P.gamma_i
    G_trim = np.array(
        [
            -math.sin(trim.a) * math.cos(trim.b),
            math.sin(trim.b),
            -math.cos(trim.a) * math.cos(trim.b),
        ]
    )
    thrust_trim = float(_tilt((trim.R @ G_trim)[None])[0])
    body_trim = float(math.acos(min(1.0, trim.R[2, 2])))
    rho = run.rho()
    W_switch = [(s["W_before"], s["W_after"]) for s in run.switches]
    out: dict[str, Any] = {
        "reached": bool(run.reached),
        "sampled": bool(run.sampled),
        "bubbles": int(len(run.radii)),
        "switches": len(run.switches),
        "max_rho": float(rho.max()),
        "left_bubble": bool(rho.max() >= 1.0),
        "Tm_range_N": [float(U[:, 0].min()), float(U[:, 0].max())],
        "Tt_range_N": [float(U[:, 1].min()), float(U[:, 1].max())],
        "a_range_deg": [float(np.degrees(U[:, 2].min())), float(np.degrees(U[:, 2].max()))],
        "b_range_deg": [float(np.degrees(U[:, 3].min())), float(np.degrees(U[:, 3].max()))],
        "inputs_within_limits": bool(
            U[:, 0].min() >= 0.5 * weight
            and U[:, 0].max() <= 2.0 * weight
            and U[:, 1].min() >= 0.0
            and U[:, 1].max() <= 0.5 * weight
        ),
        "gamma_i_deg": math.degrees(gamma),
        "max_thrust_tilt_deg": float(np.degrees(run.thrust_tilt().max())),
        "trim_thrust_tilt_deg": math.degrees(thrust_trim),
        "max_force_tilt_deg": float(np.degrees(run.force_tilt().max())),
        "max_commanded_tilt_deg": float(np.degrees(run.monitors["tilt_cmd"].max())),
        "max_body_tilt_deg": float(np.degrees(run.body_tilt().max())),
        "trim_body_tilt_deg": math.degrees(body_trim),
        "tilt_within_bound": bool(run.thrust_tilt().max() <= thrust_trim + gamma),
        "W_path_at_switches": W_switch,
        "W_path_drops_at_switches": bool(all(b > a for b, a in W_switch)),
        "W_path_start": float(run.monitors["W_path"][0]),
        "W_path_end": float(run.monitors["W_path"][-1]),
        "max_llc_residual_Nm": float(run.monitors["llc_residual"].max()),
        "max_hlc_residual": float(run.monitors["hlc_residual"].max()),
        "final_position_error_m": float(np.linalg.norm(run.X[-1, 0:3] - run.centres_ned[-1])),
        "final_speed_m_per_s": float(np.linalg.norm(run.X[-1, 3:6])),
        "final_heading_deg": float(np.degrees(heading_of(run.X[-1, 6:15]))),
        "simulated_time_s": float(run.t[-1]),
        "wall_time_s": float(run.wall_time),
        "real_time_factor": float(run.real_time_factor),
    }
    if path is not None:
        clearance = path.scene.clearance(run.position_map)
        out["min_clearance_margin_m"] = float((clearance - path.half_length).min())
        out["collision"] = bool(clearance.min() <= path.half_length)
    checks = (
        Check("goal", out["final_position_error_m"], None, out["reached"], "m",
              "the helicopter reached the last bubble's centre (position error shown)"),
        Check("left_bubble", out["max_rho"], 1.0, not out["left_bubble"], "",
              "max rho / R < 1: it never left its active bubble"),
        Check("collision", out.get("min_clearance_margin_m"), 0.0,
              not out.get("collision", False), "m",
              "the body (half length) never touched an obstacle (a path's margin shown)"),
        Check("inputs", out["inputs_within_limits"], None, out["inputs_within_limits"], "",
              "Tm in [0.5, 2] mg and Tt in [0, 0.5] mg (Table 5.1)"),
        Check("tilt", out["max_thrust_tilt_deg"],
              out["trim_thrust_tilt_deg"] + out["gamma_i_deg"], out["tilt_within_bound"], "deg",
              "thrust tilt <= trim + gamma_i (5.42), (5.45)"),
        Check("W_path_drops", out["W_path_drops_at_switches"], None,
              out["W_path_drops_at_switches"], "", "W_path (5.46) dropped at every switch"),
    )  # fmt: skip
    out["holds"] = bool(all(c.holds for c in checks))
    out["violations"] = [c.name for c in checks if not c.holds]
    out["checks"] = [c.as_dict() for c in checks]
    if run.inertia is not None:
        bounds = _bounds(run)
        out["time_scales"] = time_scale_entry(run, bounds)
        if run.sampled:
            out["sample_times"] = sample_time_entry(run, bounds)
    return out


def _bounds(run: HeliRun) -> SampleTimeBounds:
    """App. B in the smallest bubble flown (its linearised HLC stiffness grows as ``1 / Rb^2``,
    so it needs the shortest ``dTh``)."""
    return appendix_b(run.params, run.mass, run.inertia, float(np.min(run.radii)))


def time_scale_entry(run: HeliRun, bounds: SampleTimeBounds | None = None) -> dict[str, Any]:
    """Sec. 2.4's separation of the run's two loops, as a check table plus its numbers.

    The rates of :meth:`~switchpot.vehicles.helicopter.sampling.SampleTimeBounds.time_scales`
    (the continuous loops' linearisations) and, beside them, App. B's (``lambda_f_appendix_b``,
    ``lambda_s_appendix_b`` and their ratio ``eps_appendix_b``). A statement about the design,
    like :func:`sample_time_entry`: reported beside ``checks``, not counted in ``holds``.

    Parameters
    ----------
    run : HeliRun
    bounds : SampleTimeBounds, optional
        App. B for the run (default: in its smallest bubble).
    """
    bounds = _bounds(run) if bounds is None else bounds
    return {
        **bounds.time_scales().report(),
        "Rb_m": bounds.Rb,
        "lambda_f_appendix_b": bounds.lambda_f,
        "lambda_s_appendix_b": bounds.lambda_s,
        "eps_appendix_b": bounds.lambda_s / bounds.lambda_f,
    }


def sample_time_entry(run: HeliRun, bounds: SampleTimeBounds | None = None) -> dict[str, Any]:
    """Whether App. B covers the run's ``(dTl, dTh)``, as a check table plus its numbers.

    The HLC bounds are evaluated in the smallest bubble flown (its linearised stiffness grows
    as ``1 / Rb^2``, so it needs the shortest ``dTh``). A statement about the theory, not a
    bound the run measured: it is reported beside ``checks`` and does not count towards
    ``holds`` (a pair outside the covered region may still fly well; the checks say whether
    this run did).

    Returns
    -------
    dict
        :class:`~switchpot.certificates.Check` fields (``name = "sample_times"``, ``value`` =
        :meth:`~switchpot.vehicles.helicopter.sampling.SampleTimeBounds.coverage`, ``limit =
        1``, ``holds`` = covered) and the numbers of
        :meth:`~switchpot.vehicles.helicopter.sampling.SampleTimeBounds.report`.
    """
    P = run.params
    bounds = _bounds(run) if bounds is None else bounds
    report = bounds.report(P.dTl, P.dTh)
    check = Check(
        "sample_times", report["coverage"], 1.0, bool(report["covered"]), "",
        f"App. B covers dTl = {P.dTl:g} s, dTh = {P.dTh:g} s: each sampled loop decays at the "
        f"rate App. B proves (lambda_f, lambda_s) and the LLC stays {bounds.separation:g}x "
        "faster than the HLC",
    )  # fmt: skip
    return {**check.as_dict(), **report}
