"""CasADi functions as native code, compiled once and cached on disk beside the models.

The closed loops of the simulations (:func:`switchpot.simulate.closed_loop`: controller ->
dynamics -> RK4 over one decision period) are called thousands of times per run. CasADi's
virtual machine evaluates them in ~50 us (the unicycle's 15-step loop); the same function as C,
compiled by the system's compiler, takes ~13 us. :func:`native` generates that C
(``casadi.CodeGenerator``), compiles it with ``-O2 -ffp-contract=off`` (no fused multiply-add:
the compiled code rounds as the virtual machine does, so results are the same to the bit) and
loads it back with ``casadi.external``. The library is kept in ``<model cache>/native/``, keyed
by the serialised function, the CasADi version, the compiler and its flags: a function is
compiled once per machine (1.5-3 s), then loaded in about a millisecond.

Without a C compiler, or when compiling fails, :func:`native` warns once
(:class:`~switchpot.errors.CacheWarning`) and returns the function itself: the run is slower,
not different. ``SWITCHPOT_NO_NATIVE=1`` turns native code off (the virtual machine everywhere),
for comparisons and debugging.

:func:`shared_library` does the same for hand-written C (the bubble search of
:mod:`switchpot.navigation.native`): compiled with the same flags, kept in the same folder under
a key of its source, the compiler and the flags, loaded with :mod:`ctypes`.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import logging
import os
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

from switchpot.codegen.cexport import find_compiler
from switchpot.codegen.records import default_cache_dir
from switchpot.errors import CacheWarning, CCompilerError

__all__ = ["COUNTS", "FLAGS", "enabled", "library_path", "native", "shared_library"]

_log = logging.getLogger(__name__)

#: Compiler flags. ``-ffp-contract=off``: no fused multiply-add, which would round differently
#: from CasADi's virtual machine on machines that have it.
FLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")

#: Bump when how the library is generated or named changes.
NATIVE_VERSION = "1"

#: What this process did: libraries ``"built"`` (compiled) and ``"loaded"`` from the disk cache.
COUNTS = {"built": 0, "loaded": 0}
_loaded: dict[str, ca.Function] = {}
_warned: set[str] = set()
#: The library file of each compiled function this process loaded, by the function's name.
_paths: dict[str, Path] = {}


def enabled() -> bool:
    """Whether :func:`native` compiles (``SWITCHPOT_NO_NATIVE`` unset or ``0``)."""
    return os.environ.get("SWITCHPOT_NO_NATIVE", "0") in ("", "0")


@functools.cache
def _compiler_identity(compiler: str) -> str:
    """The compiler's first ``--version`` line (part of the key: another compiler, another
    library)."""
    try:
        done = subprocess.run(
            [compiler, "--version"], capture_output=True, text=True, check=False, timeout=30
        )
    except (OSError, subprocess.SubprocessError):
        return compiler
    return (done.stdout.splitlines() or [compiler])[0]


def _warn_once(reason: str, message: str) -> None:
    if reason not in _warned:
        _warned.add(reason)
        warnings.warn(message, CacheWarning, stacklevel=3)


def _key(function: ca.Function, compiler: str, flags: tuple[str, ...]) -> str:
    digest = hashlib.sha256()
    for part in (
        f"native {NATIVE_VERSION}|casadi {ca.__version__}|{_compiler_identity(compiler)}",
        " ".join(flags),
        function.serialize(),
    ):
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()[:24]


def native(
    function: ca.Function,
    *,
    cache_dir: str | os.PathLike | None = None,
    flags: tuple[str, ...] = FLAGS,
) -> ca.Function:
    """``function`` as compiled C, from the disk cache or compiled now.

    Parameters
    ----------
    function : casadi.Function
        Any CasADi function that code generation supports (SX, MX, ``mapaccum``).
    cache_dir : path, optional
        The model cache (default ``$SWITCHPOT_CACHE_DIR`` or ``~/.cache/switchpot``); the
        libraries go into its ``native/`` folder.
    flags : tuple of str, optional
        Compiler flags (part of the key); default :data:`FLAGS`. Keep ``-ffp-contract=off``
        for the virtual machine's values to the bit.

    Returns
    -------
    casadi.Function
        The compiled function (same inputs, outputs and values), or ``function`` itself when
        native code is off, no compiler exists, or compiling fails (with one warning).
    """
    if not enabled():
        return function
    try:
        compiler = find_compiler()
    except CCompilerError as exc:
        _warn_once(
            "compiler", f"{exc} Compiled functions run in CasADi's virtual machine (slower)."
        )
        return function
    key = _key(function, compiler, flags)
    if key in _loaded:
        return _loaded[key]
    name = f"switchpot_native_{key}"  # unique: two libraries never export the same symbol
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    library = folder / "native" / f"{name}.so"
    if library.is_file():
        try:
            _loaded[key] = ca.external(name, str(library))
            _paths[name] = library
            COUNTS["loaded"] += 1
            _log.debug("%s: native code loaded from %s", function.name(), library)
            return _loaded[key]
        except RuntimeError:  # truncated or foreign file: compile it again
            _log.info("%s: the native library %s does not load; compiling it again",
                      function.name(), library)
    try:
        compiled = _compile(function, name, library, compiler, flags)
    except (OSError, RuntimeError, CCompilerError) as exc:
        _warn_once(
            "compile",
            f"cannot compile {function.name()} to native code ({exc}); it runs in CasADi's "
            "virtual machine (slower). Set SWITCHPOT_NO_NATIVE=1 to skip trying.",
        )
        return function
    _loaded[key] = compiled
    _paths[name] = library
    COUNTS["built"] += 1
    return compiled


def library_path(compiled: ca.Function) -> Path | None:
    """The shared library a function returned by :func:`native` was loaded from (its C symbol
    is ``compiled.name()``, CasADi's calling convention), or ``None`` for a function that is
    not native code."""
    return _paths.get(compiled.name())


def _compile(
    function: ca.Function, name: str, library: Path, compiler: str, flags: tuple[str, ...]
) -> ca.Function:
    import time

    started = time.perf_counter()
    inputs = function.mx_in()
    renamed = ca.Function(
        name, inputs, function.call(inputs), function.name_in(), function.name_out()
    )
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".native-", dir=library.parent) as work:
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        generator.add(renamed)
        generator.generate(work + os.sep)
        _build(compiler, flags, Path(work) / f"{name}.c", library)
    _log.info(
        "%s: compiled to native code in %.1f s (%s)",
        function.name(),
        time.perf_counter() - started,
        library,
    )
    return ca.external(name, str(library))


#: Hand-written libraries this process loaded, by key (a library is loaded once per process).
_libraries: dict[str, ctypes.PyDLL] = {}


def shared_library(
    source: str,
    name: str,
    *,
    cache_dir: str | os.PathLike | None = None,
    flags: tuple[str, ...] = FLAGS,
    fallback: str = "the Python code runs instead (slower)",
) -> ctypes.PyDLL | None:
    """Hand-written C ``source`` as a :class:`ctypes.PyDLL`, from the disk cache or compiled now.

    ``PyDLL``, not ``CDLL``: a call keeps the GIL. The functions are microseconds of arithmetic
    that never call back into Python, and releasing and taking the GIL around each of them cost
    ~8 % of the maze's run (5700-5760 vs 6200-6260 real-time factor, interleaved).

    Parameters
    ----------
    source : str
        The C file's text (plain C99 with ``<math.h>``; linked with ``-lm``).
    name : str
        A short identifier (``[A-Za-z0-9_]``): the library is
        ``<cache>/native/switchpot_<name>_<key>.so``, the key a digest of the source, the
        compiler's ``--version`` and ``flags``.
    cache_dir : path, optional
        As in :func:`native`.
    flags : tuple of str, optional
        As in :func:`native` (keep ``-ffp-contract=off``).
    fallback : str, optional
        What happens instead, for the one warning.

    Returns
    -------
    ctypes.PyDLL or None
        ``None`` when native code is off (``SWITCHPOT_NO_NATIVE=1``, silently), or no compiler
        exists or compiling fails (one :class:`~switchpot.errors.CacheWarning` per ``name`` and
        reason).
    """
    if not enabled():
        return None
    try:
        compiler = find_compiler()
    except CCompilerError as exc:
        _warn_once(f"compiler:{name}", f"{exc} {fallback[:1].upper()}{fallback[1:]}.")
        return None
    digest = hashlib.sha256()
    for part in (
        f"native-source {NATIVE_VERSION}|{_compiler_identity(compiler)}",
        " ".join(flags),
        source,
    ):
        digest.update(part.encode() + b"\0")
    key = digest.hexdigest()[:24]
    if key in _libraries:
        return _libraries[key]
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    library = folder / "native" / f"switchpot_{name}_{key}.so"
    if library.is_file():
        try:
            _libraries[key] = ctypes.PyDLL(str(library))
            COUNTS["loaded"] += 1
            return _libraries[key]
        except OSError:  # truncated or foreign file: compile it again
            _log.info("the native library %s does not load; compiling it again", library)
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=".native-", dir=library.parent) as work:
            c_file = Path(work) / f"switchpot_{name}.c"
            c_file.write_text(source)
            _build(compiler, flags, c_file, library)
        _libraries[key] = ctypes.PyDLL(str(library))
    except (OSError, CCompilerError) as exc:
        _warn_once(
            f"compile:{name}",
            f"cannot compile {name} to native code ({exc}); {fallback}. Set "
            "SWITCHPOT_NO_NATIVE=1 to skip trying.",
        )
        return None
    COUNTS["built"] += 1
    return _libraries[key]


def _build(compiler: str, flags: tuple[str, ...], c_file: Path, library: Path) -> None:
    """Compile ``c_file`` into ``library`` beside it first, then move it into place: atomic, so
    another process loads a whole library or none, and a loaded ``.so`` is never rewritten in
    place (that kills the process using it, SIGBUS). Raises :class:`CCompilerError`."""
    staged = c_file.with_suffix(".so")
    done = subprocess.run(
        [compiler, *flags, str(c_file), "-o", str(staged), "-lm"],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise CCompilerError(
            f"{compiler} exited with {done.returncode}: {done.stderr.strip()[-400:]}"
        )
    os.replace(staged, library)
