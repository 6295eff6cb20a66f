"""What the safety checks cost: size-checked compiled functions and the verified model cache.

- ``cm.dynamics(x, u)`` (a :class:`~switchpot.codegen.CheckedFunction`: argument sizes checked)
  against the raw CasADi function ``cm.functions["dynamics"](x, u)``, the baseline, on the same
  numeric arguments; the decision loops call neither (they use compiled closed loops and
  ``FastFunction``), so this is what a user's own numeric calls pay.
- A cache hit of :func:`switchpot.codegen.compile` (SHA-256 of every file, shape checks, loading)
  against hashing alone, for each built-in model.

Run: ``python -m benchmarks.bench_checks``.
"""

from __future__ import annotations

import hashlib
import time

import numpy as np

from benchmarks.common import best_time, header
from switchpot import codegen, models


def main() -> None:
    header("checks: size-checked compiled functions, verified cache hits")
    cm = codegen.compile(models.get("unicycle"))
    x, u = np.array([0.1, 0.2, 0.3, 0.4, 0.5]), np.array([0.7, -0.2])
    raw = cm.functions["dynamics"]
    checked = cm.dynamics
    t_raw = best_time(lambda: raw(x, u))
    t_checked = best_time(lambda: checked(x, u))
    print(
        f"unicycle dynamics(x, u): raw CasADi {1e6 * t_raw:.1f} us, checked "
        f"{1e6 * t_checked:.1f} us (x{t_checked / t_raw:.2f}, +{1e6 * (t_checked - t_raw):.1f} us)"
    )
    for name in models.available():
        model = models.get(name)
        codegen.compile(model)  # make sure the entry exists
        start = time.perf_counter()
        hit = codegen.compile(model)
        total = time.perf_counter() - start
        entry = codegen.default_cache_dir() / f"{hit.name}-{hit.key}"
        start = time.perf_counter()
        for file in sorted(entry.glob("*.casadi")):
            hashlib.sha256(file.read_bytes()).hexdigest()
        hashing = time.perf_counter() - start
        size = sum(f.stat().st_size for f in entry.glob("*.casadi"))
        print(
            f"{name:18s} cache hit {1e3 * total:7.1f} ms, of which hashing {1e3 * hashing:5.2f} ms "
            f"({100 * hashing / total:4.1f} %, {size / 1024:.0f} KiB of functions)"
        )


if __name__ == "__main__":
    main()
