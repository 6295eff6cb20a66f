"""Native code for the closed loops (switchpot.codegen.native) against CasADi's virtual machine.

Per call, on the loops the runs actually use (the unicycle's 15-step loop, the pendulum's and
the helicopter's), then end to end: the navigation of the maze, the pendulum's Fig. 4.2-4.4
runs and a helicopter bubble, each run with the virtual machine (``SWITCHPOT_NO_NATIVE=1``) and
with native code in the same process, interleaved; the results are compared to the bit.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from benchmarks.common import best_time, header


def _loops() -> dict[str, object]:
    """The closed loops of three real runs, recorded as they are built."""
    from switchpot import simulate

    seen: dict[str, object] = {}
    original = simulate.closed_loop

    def recording(*args, **kwargs):
        loop = original(*args, **kwargs)
        seen.setdefault(f"{loop.function.name()} ({loop.steps} steps of {loop.dt:g} s)", loop)
        return loop

    simulate.closed_loop = recording
    try:
        for run in _runs().values():
            run()
    finally:
        simulate.closed_loop = original
    return seen


def _runs() -> dict[str, object]:
    from switchpot.kinds.navigation import navigate
    from switchpot.scenario import default_scenario

    def maze():
        result = navigate(default_scenario())
        c = result.certificate
        return (c.time, c.switches, c.min_clearance, c.max_torque_ratio)

    def pendulum():
        import tempfile
        from pathlib import Path

        from switchpot.figures import PRODUCERS

        with tempfile.TemporaryDirectory() as out:
            summary = PRODUCERS["fig4_2-4_4"](Path(out))
        # the figures' numbers, not their file names or timings
        return repr({k: v for k, v in summary.items() if k not in ("files", "figures")
                     and not k.endswith("_s")})

    def helicopter():
        from switchpot.kinds import builtin

        _, entry = builtin("heli-bubble")
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as out:
            info = entry.run(Path(out), gif=False, sampled=False)
        return repr(info.get("certificate"))

    return {"maze navigation": maze, "pendulum Figs. 4.2-4.4": pendulum,
            "helicopter bubble": helicopter}


#: The whole runs timed: label -> the command's words (its summary is read back).
END_TO_END = {
    "switchpot run maze": ["run", "maze", "--no-progress"],
    "switchpot run heli-bubble": ["run", "heli-bubble"],
    "switchpot figures --only fig4_2-4_4": ["figures", "--only", "fig4_2-4_4"],
}


def _command(words: list[str], mode: str) -> tuple[float, dict]:
    import json
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as out:
        environment = {**os.environ, "SWITCHPOT_NO_NATIVE": "1" if mode == "vm" else "0"}
        started = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "switchpot", *words, "--out", out, "-q"],
            env=environment,
            check=False,
        )
        seconds = time.perf_counter() - started
        summary = next(iter(sorted(Path(out).rglob("report.json"))), None) or next(
            iter(sorted(Path(out).rglob("summary.json")))
        )
        return seconds, json.loads(summary.read_text())


def _values(document: object, path: str = "") -> dict[str, object]:
    """Every leaf of a summary but timings and paths."""
    if isinstance(document, dict):
        out: dict[str, object] = {}
        for key, value in document.items():
            out.update(_values(value, f"{path}.{key}"))
        return out
    if isinstance(document, list):
        out = {}
        for i, value in enumerate(document):
            out.update(_values(value, f"{path}[{i}]"))
        return out
    timing = any(t in path.lower() for t in ("time", "_s", "seconds", "wall", "_ms", "real_time"))
    if timing or (isinstance(document, str) and "/" in document):
        return {}
    return {path: document}


def main() -> None:
    from switchpot.codegen import native as native_module

    header("closed loops: native code vs CasADi's virtual machine")
    print(f"load average at the start: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    loops = _loops()
    rng = np.random.default_rng(0)
    print(f"{'loop':44s} {'VM us':>9s} {'native us':>10s} {'ratio':>7s}")
    for label, loop in loops.items():
        f = loop.function
        args = [rng.uniform(-0.05, 0.05, f.nnz_in(i)) for i in range(f.n_in())]
        from switchpot.simulate import FastFunction

        vm = FastFunction(f)
        started = time.perf_counter()
        compiled = native_module.native(f)
        load_ms = 1000 * (time.perf_counter() - started)
        fast = FastFunction(compiled)
        t_vm = best_time(lambda vm=vm, args=args: vm(*args))
        t_native = best_time(lambda fast=fast, args=args: fast(*args))
        print(
            f"{label:44s} {1e6 * t_vm:9.1f} {1e6 * t_native:10.1f} {t_vm / t_native:6.2f}x"
            f"   (load/compile {load_ms:.0f} ms)"
        )
    print("\nend to end, `switchpot ...` in a new process each (median of 3, interleaved; the")
    print("summaries compared value by value, timings and file names left out):")
    for label, words in END_TO_END.items():
        times: dict[str, list[float]] = {"vm": [], "native": []}
        found: dict[str, dict] = {}
        for _ in range(3):
            for mode in ("vm", "native"):
                seconds, summary = _command(words, mode)
                times[mode].append(seconds)
                found[mode] = summary
        vm, nat = statistics.median(times["vm"]), statistics.median(times["native"])
        same = _values(found["vm"]) == _values(found["native"])
        print(
            f"  {label:34s} VM {vm:6.2f} s   native {nat:6.2f} s   x{vm / nat:5.2f}   "
            f"identical: {same} ({len(_values(found['vm']))} values)"
        )
    print(f"load average at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
