"""sympy -> CasADi compilation, on-disk cache and C export.

>>> from switchpot import codegen, models
>>> uni = codegen.compile(models.get("unicycle"))
>>> uni.dynamics([0, 0, 0, 0.1, 0], [0.1, 0.1])  # doctest: +SKIP
"""

from switchpot.codegen.cexport import export_c, find_compiler
from switchpot.codegen.compiled import (
    CheckedFunction,
    CompiledModel,
    cache_key,
    clear_cache,
    compile,
    default_cache_dir,
    safe_name,
)
from switchpot.codegen.translate import to_casadi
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
    "default_cache_dir",
    "export_c",
    "find_compiler",
    "safe_name",
    "to_casadi",
]
