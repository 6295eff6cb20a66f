"""Models and codegen: cold derive+compile vs cache load; CasADi (VM and C library) vs
sympy.lambdify (numpy), for one call and for a 100k batch.

Run: ``python -m benchmarks.bench_models``. Every ratio is against a baseline measured in the
same run on the same machine.
"""

from __future__ import annotations

import tempfile
import time

import casadi as ca
import numpy as np
import sympy as sp

from benchmarks.common import best_time, header
from switchpot import codegen, models

BATCH = 100_000


def _lambdify_rhs(model):
    """numpy baseline: lambdify of the same symbolic right-hand side (2.9)."""
    rhs = model.rhs.subs(model.parameter_values)
    return sp.lambdify([model.state, model.inputs], list(rhs), modules="numpy")


def cache_versus_cold() -> dict[str, codegen.CompiledModel]:
    print(f"\n{'model':18s} {'cold derive+compile':>20s} {'cache load':>12s} {'ratio':>8s}")
    compiled = {}
    total_cached = 0.0
    with tempfile.TemporaryDirectory() as cache:
        for name in models.available():
            start = time.perf_counter()
            cold = codegen.compile(models.get(name), cache_dir=cache)
            t_cold = time.perf_counter() - start
            start = time.perf_counter()
            warm = codegen.compile(models.get(name), cache_dir=cache)
            t_warm = time.perf_counter() - start
            assert warm.from_cache and not cold.from_cache
            total_cached += t_warm
            compiled[name] = warm
            print(
                f"{name:18s} {t_cold * 1e3:17.0f} ms {t_warm * 1e3:9.1f} ms {t_cold / t_warm:7.0f}x"
            )
    print(f"all {len(compiled)} models from cache: {total_cached * 1e3:.0f} ms (target < 1000 ms)")
    return compiled


def _buffer_call(function):
    """Zero-copy evaluation through ``Function.buffer``: the per-call cost without CasADi's
    argument conversion (what a compiled loop pays per step)."""
    buffer, evaluate = function.buffer()
    arrays = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
    result = np.zeros(function.nnz_out(0))
    for i, a in enumerate(arrays):
        buffer.set_arg(i, memoryview(a))
    buffer.set_res(0, memoryview(result))
    # the caller must keep `buffer`, the arrays and `result` alive while calling `evaluate`
    return arrays, result, buffer, evaluate


def _measure_one(name: str, cm: codegen.CompiledModel, out: str, rng) -> None:
    """One row of the CasADi-vs-numpy table."""
    model = models.get(name)
    f_np = _lambdify_rhs(model)
    x = rng.uniform(-0.5, 0.5, cm.nx)
    u = rng.uniform(0.1, 1.0, cm.nu)
    if name == "helicopter":
        x[6:15] = np.eye(3).ravel(order="F")
    dyn = cm.dynamics
    t_call = best_time(lambda: dyn(x, u))
    (xb, ub), _result, _buffer, evaluate = _buffer_call(dyn)
    xb[:], ub[:] = x, u
    t_buf = best_time(evaluate)
    t_np = best_time(lambda: f_np(x, u))

    X = x[:, None] + rng.normal(0, 1e-3, (cm.nx, BATCH))
    U = np.tile(u[:, None], (1, BATCH))
    Xd, Ud = ca.DM(X), ca.DM(U)  # conversion is paid once by a real batch job

    def numpy_batch():
        return np.vstack([np.broadcast_to(r, (BATCH,)) for r in f_np(X, U)])

    library = codegen.export_c(cm, out, functions=["dynamics"])["dynamics"]
    vm, lib = dyn.map(BATCH, "serial"), library.map(BATCH, "serial")
    t_vec = best_time(numpy_batch, repeat=3, min_time=0.0)
    t_vm = best_time(lambda: vm(Xd, Ud), repeat=3, min_time=0.0)
    t_c = best_time(lambda: lib(Xd, Ud), repeat=3, min_time=0.0)
    expected = numpy_batch()
    np.testing.assert_allclose(np.array(vm(Xd, Ud)), expected, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(np.array(lib(Xd, Ud)), expected, rtol=1e-8, atol=1e-10)
    print(
        f"{name:18s} {t_call * 1e6:7.1f} {t_buf * 1e6:7.2f} {t_np * 1e6:8.1f} "
        f"{t_np / t_buf:5.0f}x | {t_vec * 1e3:7.1f} {t_vm * 1e3:7.1f} {t_c * 1e3:7.1f} "
        f"{t_vec / t_c:7.1f}x"
    )


def casadi_versus_numpy(compiled: dict[str, codegen.CompiledModel]) -> None:
    """One call and a 100k batch: CasADi (VM and C library) against sympy.lambdify (numpy)."""
    rng = np.random.default_rng(0)
    print(
        "\none call [us]: casadi from Python (numpy args) | casadi zero-copy buffer | lambdify"
        f"\n{BATCH // 1000}k batch [ms]: numpy vectorised lambdify | casadi map (VM) | "
        "C library map"
    )
    print(
        f"{'model':18s} {'call':>7s} {'buffer':>7s} {'lambdify':>8s} {'ratio':>6s} | "
        f"{'numpy':>7s} {'VM':>7s} {'C':>7s} {'numpy/C':>8s}"
    )
    with tempfile.TemporaryDirectory() as out:
        for name, cm in compiled.items():
            _measure_one(name, cm, out, rng)
    print("ratio = lambdify one call / casadi buffer call; numpy/C = batch time ratio")


def main() -> None:
    header("models: derive/compile/cache, CasADi vs numpy, C vs VM")
    compiled = cache_versus_cold()
    casadi_versus_numpy(compiled)


if __name__ == "__main__":
    main()
