"""sympy -> CasADi compilation, on-disk cache and C export.

>>> import models, codegen
>>> uni = codegen.compile(models.get("unicycle"))
>>> uni.dynamics([0, 0, 0, 0.1, 0], [0.1, 0.1])  # doctest: +SKIP
"""

from codegen.cexport import CCompilerError, export_c, find_compiler
from codegen.compiled import (
    CacheError,
    CompiledModel,
    cache_key,
    clear_cache,
    compile,
    default_cache_dir,
)
from codegen.translate import UnsupportedExpressionError, to_casadi

__all__ = [
    "CCompilerError",
    "CacheError",
    "CompiledModel",
    "UnsupportedExpressionError",
    "cache_key",
    "clear_cache",
    "compile",
    "default_cache_dir",
    "export_c",
    "find_compiler",
    "to_casadi",
]
