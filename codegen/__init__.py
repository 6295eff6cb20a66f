"""sympy -> CasADi compilation, on-disk cache and C export.

>>> from switchpot import codegen, models
>>> uni = codegen.compile(models.get("unicycle"))
>>> uni.dynamics([0, 0, 0, 0.1, 0], [0.1, 0.1])  # doctest: +SKIP

The translation (:func:`to_casadi`, sympy) is imported on first use: loading a cached model, or
importing this package, imports no sympy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from switchpot.codegen.cexport import export_c, find_compiler
from switchpot.codegen.compiled import (
    CheckedFunction,
    CompiledModel,
    cache_key,
    clear_cache,
    compile,
    compile_named,
    default_cache_dir,
    safe_name,
)
from switchpot.errors import (
    ArgumentShapeError,
    CacheError,
    CCompilerError,
    UnsupportedExpressionError,
)

__all__ = [
    "ArgumentShapeError",
    "CCompilerError",
    "CacheError",
    "CheckedFunction",
    "CompiledModel",
    "UnsupportedExpressionError",
    "cache_key",
    "clear_cache",
    "compile",
    "compile_named",
    "default_cache_dir",
    "export_c",
    "find_compiler",
    "safe_name",
    "to_casadi",
]

if TYPE_CHECKING:
    from switchpot.codegen.translate import to_casadi


def __getattr__(name: str) -> Any:
    # PEP 562: sympy only when a model is translated
    if name == "to_casadi":
        from switchpot.codegen.translate import to_casadi

        return to_casadi
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
