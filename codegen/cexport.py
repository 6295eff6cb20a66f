"""C export: CasADi's code generator, the system C compiler, and ``casadi.external``.

``export_c(compiled, out_dir)`` writes one C file holding every baked function of a compiled
model, compiles it into a shared library and loads each function back, so a user can ship the
library to an embedded target or call it from C, and check here that it returns the same numbers.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

from switchpot.codegen.compiled import CompiledModel, safe_name
from switchpot.errors import CCompilerError


def find_compiler() -> str:
    """``$CC``, else the first of ``cc``, ``gcc``, ``clang`` on the PATH."""
    for candidate in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if candidate and shutil.which(candidate):
            return candidate
    raise CCompilerError(
        "no C compiler found (tried $CC, cc, gcc, clang); install one (e.g. `apt-get install gcc`) "
        "or set CC."
    )


def export_c(
    compiled: CompiledModel,
    out_dir: str | os.PathLike,
    *,
    functions: Sequence[str] | None = None,
    compiler: str | None = None,
    flags: Sequence[str] = ("-O2",),
) -> dict[str, ca.Function]:
    """Generate C for a compiled model, build a shared library and load it back.

    Parameters
    ----------
    compiled : CompiledModel
        From :func:`switchpot.codegen.compile`.
    out_dir : path
        Folder for ``switchpot_<name>.c`` and ``libswitchpot_<name>.so`` (created if missing),
        ``<name>`` the model's :func:`~switchpot.codegen.safe_name`.
    functions : sequence of str, optional
        Which functions to export; default all baked ones.
    compiler : str, optional
        C compiler command; default :func:`find_compiler`.
    flags : sequence of str, optional
        Extra compiler flags (default ``-O2``).

    Returns
    -------
    dict of str to casadi.Function
        The functions loaded from the library with ``casadi.external``, same names and
        signatures as ``compiled.functions``.

    Raises
    ------
    CCompilerError
        No compiler, or compilation failed (the compiler's message is included).
    """
    names = list(functions) if functions is not None else sorted(compiled.functions)
    missing = [n for n in names if n not in compiled.functions]
    if missing:
        raise CCompilerError(
            f"{compiled.name} has no function(s) {missing}; it has {sorted(compiled.functions)}."
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"switchpot_{safe_name(compiled.name)}"
    generator = ca.CodeGenerator(f"{stem}.c", {"with_header": True})
    for n in names:
        generator.add(compiled.functions[n])
    generator.generate(str(out) + os.sep)
    library = out / f"lib{stem}.so"
    cc = compiler or find_compiler()
    command = [cc, *flags, "-fPIC", "-shared", str(out / f"{stem}.c"), "-o", str(library), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise CCompilerError(
            f"compiling {out / (stem + '.c')} failed ({' '.join(command)}):\n"
            f"{result.stderr[-2000:]}"
        )
    return {n: ca.external(n, str(library)) for n in names}
