"""Native code for the closed loops (switchpot.codegen.native): the same values as CasADi's
virtual machine to the bit, compiled once per machine and loaded from the disk cache by other
processes, and the virtual machine itself (with one warning) when no compiler can be used."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import casadi as ca
import numpy as np
import pytest

from switchpot.codegen import native as native_module
from switchpot.codegen.native import native
from switchpot.errors import CacheWarning, CCompilerError


def _pendulum_loop(steps: int = 20) -> ca.Function:
    """A small closed loop like the simulations': damped pendulum, PD law, RK4, mapaccum."""
    x, theta = ca.SX.sym("x", 2), ca.SX.sym("theta", 2)
    u = -theta[0] * ca.sin(x[0]) - theta[1] * x[1]
    f = ca.Function("f", [x, theta], [ca.vertcat(x[1], -9.81 * ca.sin(x[0]) - 0.1 * x[1] + u)])
    dt = 0.01
    k1 = f(x, theta)
    k2 = f(x + dt / 2 * k1, theta)
    k3 = f(x + dt / 2 * k2, theta)
    k4 = f(x + dt * k3, theta)
    step = ca.Function("step", [x, theta], [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    X = ca.MX.sym("x", 2)
    P = ca.MX.sym("theta", 2)
    acc = step.mapaccum("acc", steps, [0], [0])
    return ca.Function("loop", [X, P], [acc(X, ca.repmat(P, 1, steps))])


def _same_to_the_bit(a: ca.Function, b: ca.Function, rng, count: int = 50) -> bool:
    for _ in range(count):
        args = [rng.uniform(-1.0, 1.0, a.nnz_in(i)) for i in range(a.n_in())]
        for left, right in zip(a.call(args), b.call(args), strict=True):
            if not np.array_equal(np.array(left), np.array(right)):
                return False
    return True


def test_native_code_gives_the_virtual_machines_values_to_the_bit(tmp_path, rng):
    loop = _pendulum_loop()
    compiled = native(loop, cache_dir=tmp_path)
    assert compiled is not loop and compiled.name().startswith("switchpot_native_")
    assert len(list((tmp_path / "native").glob("*.so"))) == 1
    assert _same_to_the_bit(loop, compiled, rng)


def test_the_unicycle_closed_loop_is_native_and_bit_identical(tmp_path, rng):
    from switchpot.kinds.navigation import navigator_for
    from switchpot.scenario import default_scenario

    loop = navigator_for(default_scenario()).loop("B")
    compiled = native(loop.function, cache_dir=tmp_path)
    assert compiled is not loop.function
    for _ in range(30):
        x0 = np.array([0.6, 0.6, 0.0, 0.0, 0.0]) + rng.uniform(-0.1, 0.1, 5)
        theta = rng.uniform(0.0, 1.0, loop.function.nnz_in(1))
        pair = zip(loop.function.call([x0, theta]), compiled.call([x0, theta]), strict=True)
        for left, right in pair:
            assert np.array_equal(np.array(left), np.array(right), equal_nan=True)


COUNT_COMPILES = """
import logging, sys
from tests.codegen.test_native import _pendulum_loop
from switchpot.codegen.native import native
records = []
class Keep(logging.Handler):
    def emit(self, record):
        records.append(record.getMessage())
logging.getLogger("switchpot.codegen.native").addHandler(Keep())
logging.getLogger("switchpot.codegen.native").setLevel(logging.DEBUG)
f = native(_pendulum_loop(), cache_dir=sys.argv[1])
print(sum("compiled to native code" in m for m in records), f.name())
"""


def _in_another_process(cache) -> tuple[int, str]:
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    done = subprocess.run(
        [sys.executable, "-c", COUNT_COMPILES, str(cache)],
        capture_output=True,
        text=True,
        check=True,
        cwd=root,
    )
    count, name = done.stdout.split()
    return int(count), name


def test_a_second_process_loads_the_library_instead_of_compiling(tmp_path):
    first = _in_another_process(tmp_path)
    second = _in_another_process(tmp_path)
    assert first[0] == 1 and second[0] == 0
    assert first[1] == second[1]  # the same key in both processes


def test_a_broken_library_is_compiled_again(tmp_path, rng):
    loop = _pendulum_loop(steps=7)
    native_module._loaded.clear()
    native(loop, cache_dir=tmp_path)
    (library,) = list((tmp_path / "native").glob("*.so"))
    broken = library.with_suffix(".tmp")
    broken.write_bytes(b"not a shared library")
    os.replace(broken, library)  # a new file: the loaded one stays mapped in this process
    native_module._loaded.clear()
    again = native(loop, cache_dir=tmp_path)
    assert again is not loop and _same_to_the_bit(loop, again, rng, count=5)


def test_without_a_compiler_the_virtual_machine_runs_with_one_warning(tmp_path, monkeypatch):
    def no_compiler():
        raise CCompilerError("no C compiler found (tried $CC, cc, gcc, clang)")

    monkeypatch.setattr(native_module, "find_compiler", no_compiler)
    monkeypatch.setattr(native_module, "_warned", set())
    loop = _pendulum_loop(steps=3)
    with pytest.warns(CacheWarning, match="no C compiler"):
        assert native(loop, cache_dir=tmp_path) is loop
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once only
        assert native(loop, cache_dir=tmp_path) is loop


def test_a_failing_compiler_falls_back_with_its_message(tmp_path, monkeypatch):
    fake = tmp_path / "cc"
    fake.write_text("#!/bin/sh\necho 'fake: out of disk' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    monkeypatch.setattr(native_module, "_warned", set())
    native_module._compiler_identity.cache_clear()
    loop = _pendulum_loop(steps=4)
    with pytest.warns(CacheWarning, match="out of disk"):
        assert native(loop, cache_dir=tmp_path / "cache") is loop


def test_switchpot_no_native_keeps_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("SWITCHPOT_NO_NATIVE", "1")
    loop = _pendulum_loop(steps=5)
    assert native(loop, cache_dir=tmp_path) is loop
    assert not (tmp_path / "native").exists()


def test_clearing_the_cache_removes_the_native_code(tmp_path):
    from switchpot import codegen

    native(_pendulum_loop(steps=6), cache_dir=tmp_path)
    assert list((tmp_path / "native").glob("*.so"))
    codegen.clear_cache(tmp_path)
    assert not (tmp_path / "native").exists()
