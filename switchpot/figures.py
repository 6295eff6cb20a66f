"""The reproduction report: regenerate every figure of the dissertation that the toolkit
reproduces (``make figures`` / ``switchpot figures``) into one folder, with a ``REPORT.md``
table of what was measured next to the dissertation's values.

Each entry runs one scenario or plot through the same functions the CLI uses, so the figures are
the product's own output, not special-cased code.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from switchpot.outputs import save_figure, write_atomically


def _chi(out: Path) -> dict[str, Any]:
    from switchpot import plots
    from switchpot.bounds import UNICYCLE_CONTROL_TABLE_3_1 as P
    from switchpot.bounds import unicycle_chi_m, unicycle_speed_suprema

    save_figure(plots.plot_chi("A"), out / "fig3_2a_chi_A.png")
    save_figure(plots.plot_chi("B"), out / "fig3_2b_chi_B.png")
    save_figure(plots.plot_chi("B", R=P.R_last), out / "fig3_2c_chi_B_last.png")
    save_figure(plots.plot_kinematic_speeds("A"), out / "fig3_3a_kinematic_speeds_A.png")
    save_figure(plots.plot_kinematic_speeds("B"), out / "fig3_3b_kinematic_speeds_B.png")
    a, b = unicycle_speed_suprema("A"), unicycle_speed_suprema("B")
    return {
        "chi_m_A": unicycle_chi_m("A").value,
        "chi_m_B": unicycle_chi_m("B").value,
        "chi_m_B_last": unicycle_chi_m("B", R=P.R_last).value,
        "table_3_2": {"A": [a.v_s, a.w_s], "B": [b.v_s, b.w_s]},
    }


def _maze(out: Path) -> dict[str, Any]:
    from switchpot.runner import run_unicycle_scenario
    from switchpot.scenario import default_scenario

    return run_unicycle_scenario(default_scenario(), out / "fig3_6_maze")


def _experiment(name: str) -> Callable[[Path], dict[str, Any]]:
    def run(out: Path) -> dict[str, Any]:
        from switchpot.vehicles.unicycle.jobs import run_experiment_scenario

        return run_experiment_scenario(name, out / f"fig3_8-10_{name}")

    return run


def _iwp(name: str) -> Callable[[Path], dict[str, Any]]:
    def run(out: Path) -> dict[str, Any]:
        from switchpot.vehicles.wheeled_pendulum_scenarios import run_iwp_scenario

        return run_iwp_scenario(name, out / f"ch4_{name}")

    return run


def _heli(name: str, sampled: bool) -> Callable[[Path], dict[str, Any]]:
    def run(out: Path) -> dict[str, Any]:
        from switchpot.vehicles.helicopter_jobs import run_heli_scenario

        folder = f"ch5_{name}" + ("_sampled" if sampled else "")
        return run_heli_scenario(name, out / folder, sampled=sampled)

    return run


def _trim(out: Path) -> dict[str, Any]:
    from switchpot import codegen, models
    from switchpot.vehicles.helicopter import hover_trim

    trim = hover_trim(codegen.compile(models.get("helicopter")))
    return {
        "Tm": trim.Tm,
        "Tt": trim.Tt,
        "a_deg": math.degrees(trim.a),
        "b_deg": math.degrees(trim.b),
        "roll_deg": math.degrees(trim.roll),
        "pitch_deg": math.degrees(trim.pitch),
    }


def _nmpc_plan(out: Path) -> dict[str, Any]:
    from switchpot import nmpc
    return nmpc.nmpc_iwp((0.5, 1.3), out / "ch6_plan")


def _nmpc_receding(out: Path) -> dict[str, Any]:
    from switchpot import nmpc
    return nmpc.run_nmpc_scenario("fig6_8", out / "ch6_receding")


#: name -> producer; each writes into the output folder and returns a JSON-able summary.
PRODUCERS: dict[str, Callable[[Path], dict[str, Any]]] = {
    "fig3_2_table3_2": _chi,
    "fig3_6": _maze,
    "fig3_8_experiment": _experiment("experiment"),
    "fig3_9_10_multi_robot": _experiment("multi-robot"),
    "sec3_5_kinematic": _experiment("kinematic"),
    "fig4_2-4_4": _iwp("iwp-velocity"),
    "fig4_5-4_6": _iwp("iwp-position"),
    "ch4_maze": _iwp("iwp-maze"),
    "table5_1_trim": _trim,
    "fig5_4": _heli("heli-bubble", sampled=False),
    "fig5_5-5_6": _heli("heli-path", sampled=False),
    "fig5_5b-5_7": _heli("heli-path", sampled=True),
    "fig6_2-6_6": _nmpc_plan,
    "fig6_7-6_8": _nmpc_receding,
}


def make_figures(out_dir: str | Path, only: list[str] | None = None) -> dict[str, Any]:
    """Run every producer (or those in ``only``) into ``out_dir`` and write ``report.json``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    only : list of str, optional
        Names from :data:`PRODUCERS`.

    Returns
    -------
    dict
        ``name -> {"summary": ..., "seconds": ...}`` (``{"error": message}`` for a producer that
        failed: the others still run).
    """
    from switchpot.models.errors import SwitchpotError

    out = Path(out_dir)
    names = list(PRODUCERS) if not only else only
    unknown = [n for n in names if n not in PRODUCERS]
    if unknown:
        raise SwitchpotError(f"unknown figure set(s) {unknown}; known: {list(PRODUCERS)}.")
    out.mkdir(parents=True, exist_ok=True)  # only once the request is known to be valid
    report: dict[str, Any] = {}
    for name in names:
        start = time.perf_counter()
        try:
            summary = PRODUCERS[name](out)
            report[name] = {"summary": summary, "seconds": time.perf_counter() - start}
        except Exception as exc:  # noqa: BLE001 - a report lists failures, it does not stop
            report[name] = {"error": f"{type(exc).__name__}: {exc}"}
        status = "error" if "error" in report[name] else f"{report[name]['seconds']:.1f} s"
        print(f"  {name:24s} {status}")
    write_atomically(out / "report.json", json.dumps(report, indent=1, default=str).encode())
    return report
