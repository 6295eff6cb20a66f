"""Compile a symbolic vehicle model into CasADi functions, with an on-disk cache.

:func:`compile` is the one entry point: ``compile(models.get("unicycle"))`` returns a
:class:`CompiledModel` whose ``dynamics`` is a ``casadi.Function(x, u) -> xdot``. The cache key
is a hash of the symbolic *definition* (not of the derived expressions), the parameter values,
the CasADi version, the switchpot version and the source code of the packages that derive and
translate (:data:`DERIVING_PACKAGES`), so a hit skips the derivation entirely and an upgrade or an
edit of that code never meets entries derived by other code.

Every function exists in two flavours: with the parameter values baked in as constants (the
default, fastest), and with a trailing parameter vector ``p`` (``compiled.parametric[name]``) for
sweeps over parameters without regenerating.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import logging
import math
import os
import re
import shutil
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from switchpot.codegen import records
from switchpot.codegen.records import default_cache_dir, safe_name
from switchpot.errors import (
    ArgumentShapeError,
    CacheError,
    InvalidParameterError,
    ModelDefinitionError,
    shown,
)

_log = logging.getLogger(__name__)

if TYPE_CHECKING:
    # symbols only where a model is derived (_build): a cache hit needs no sympy (0.3-0.6 s)
    import sympy as sp

    from switchpot.models.core import VehicleModel

#: Bump when the compiled layout changes: invalidates every cache entry.
CODEGEN_VERSION = "1"


class CheckedFunction:
    """A compiled CasADi function that checks the sizes of numeric arguments.

    CasADi broadcasts a scalar to a whole vector argument (``dynamics(x, [0.2])`` would drive
    both wheels with 0.2 N m) and reports other size errors from deep inside its C++ code; this
    refuses both with one of our errors that names the argument and its entries. Symbolic
    arguments (``SX``, ``MX``: building a larger CasADi graph) pass straight through, and every
    attribute of the CasADi function (``n_in``, ``map``, ``expand``, ``buffer`` ...) is reached
    as before; the function itself is ``.function``.
    """

    def __init__(self, function: ca.Function, names: Mapping[str, Sequence[str]]) -> None:
        self.function = function
        self._names = names  # argument name -> entry names (states, inputs), where known
        # asked of CasADi once: each query is a call through SWIG
        self._arguments = [
            (function.name_in(i), function.numel_in(i)) for i in range(function.n_in())
        ]
        self._sizes = dict(self._arguments)

    def __call__(self, *args: object, **kwargs: object) -> object:
        symbolic = (ca.SX, ca.MX)
        if not any(isinstance(a, symbolic) for a in args) and not any(
            isinstance(a, symbolic) for a in kwargs.values()
        ):
            for (name, expected), value in zip(self._arguments, args, strict=False):
                self._check(name, expected, value)
            for name, value in kwargs.items():
                if name not in self._sizes:
                    raise ArgumentShapeError(
                        f"{self.function.name()}() has no argument {name!r}; its arguments are "
                        f"{list(self._sizes)}."
                    )
                self._check(name, self._sizes[name], value)
        return self.function(*args, **kwargs)

    def _check(self, name: str, expected: int, value: object) -> None:
        if isinstance(value, np.ndarray):
            count = value.size
        elif isinstance(value, float | int):
            count = 1
        elif isinstance(value, ca.DM):
            count = value.numel()
        else:
            try:
                count = int(np.asarray(value, dtype=float).size)
            except (TypeError, ValueError):
                raise ArgumentShapeError(
                    f"{self.function.name()}(): {name} = {value!r} is not numbers; give "
                    f"{expected} values."
                ) from None
        if count != expected:
            entries = self._names.get(name)
            what = f" ({', '.join(entries)})" if entries else ""
            # a single value is the dangerous case: CasADi would silently broadcast it
            why = "; CasADi would broadcast a single value to all of them" if count == 1 else ""
            raise ArgumentShapeError(
                f"{self.function.name()}(): {name} has {count} entr{'y' if count == 1 else 'ies'}, "
                f"expected {expected}{what}{why}; give {expected} values."
            )

    def __getattr__(self, item: str) -> object:
        return getattr(self.function, item)

    def __repr__(self) -> str:
        return f"CheckedFunction({shown(self.function)})"


@dataclasses.dataclass(frozen=True, eq=False)
class CompiledModel:
    """A vehicle model as CasADi functions.

    Attributes
    ----------
    name : str
        Model name.
    key : str
        Cache key (:func:`cache_key`: the definition, parameters, versions, deriving code).
    state_names, input_names, parameter_names : tuple of str
        Names in vector order.
    parameter_values : numpy.ndarray
        Default parameter vector baked into the functions, shape ``(np,)``.
    dynamics : CheckedFunction
        ``(x[nx], u[nu]) -> xdot[nx]`` with the default parameters (a CasADi function that
        refuses numeric arguments of the wrong size).
    functions : dict of str to casadi.Function
        ``dynamics`` and the model's other matrices (``M``, ``C``, ``S``, ``STMS``, ``B`` ...),
        parameters baked in. Also reachable as attributes: ``compiled.B(q)``.
    parametric : dict of str to casadi.Function
        The same functions with a trailing parameter input ``p[np]``.
    from_cache : bool
        True when loaded from disk without deriving anything.
    parameters : dataclass or None
        The model's parameter set (e.g. ``UNICYCLE_TABLE_3_1``); :meth:`parameter_vector` checks
        its overrides against it (a negative mass is refused).
    """

    name: str
    key: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    parameter_values: np.ndarray
    functions: Mapping[str, ca.Function]
    parametric: Mapping[str, ca.Function]
    from_cache: bool = False
    parameters: Any = None

    @property
    def dynamics(self) -> CheckedFunction:
        return self._checked(self.functions["dynamics"])

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.input_names)

    def _checked(self, function: ca.Function) -> CheckedFunction:
        # one wrapper per function, kept (the dataclass is frozen: its __dict__ is not)
        wrappers = self.__dict__.setdefault("_checked_functions", {})
        if function.name() not in wrappers:
            names = {"x": self.state_names, "u": self.input_names, "p": self.parameter_names}
            wrappers[function.name()] = CheckedFunction(function, names)
        return wrappers[function.name()]

    def __getattr__(self, item: str) -> CheckedFunction:
        functions = self.__dict__.get("functions", {})
        if item in functions:
            return self._checked(functions[item])
        raise AttributeError(
            f"{type(self).__name__} {shown(self.__dict__.get('name'))} has no function "
            f"{shown(item)}; "
            f"it has {sorted(functions)}."
        )

    def parameter_vector(self, **overrides: float) -> np.ndarray:
        """Default parameter vector with some entries replaced, for the ``parametric`` functions.

        Raises
        ------
        InvalidParameterError
            Unknown parameter name, or a value that is not a finite number.
        """
        unknown = sorted(set(overrides) - set(self.parameter_names))
        if unknown:
            raise InvalidParameterError(
                f"unknown parameter(s) {unknown} for {self.name}; "
                f"known: {list(self.parameter_names)}."
            )
        p = self.parameter_values.copy()
        for k, v in overrides.items():
            # float("x") / float(None) raise bare ValueError / TypeError, and a NaN parameter
            # would silently turn every output of the parametric functions into NaN
            try:
                value = float(v)
            except (TypeError, ValueError, OverflowError):
                value = math.nan
            if isinstance(v, bool) or not math.isfinite(value):
                raise InvalidParameterError(
                    f"parameter {k} = {shown(v)} of {self.name} must be a finite number (SI)."
                )
            p[self.parameter_names.index(k)] = value
        if self.parameters is not None and dataclasses.is_dataclass(self.parameters):
            fields = {f.name for f in dataclasses.fields(self.parameters)}
            # the parameter set's own checks (positive masses, inertias, lengths ...)
            dataclasses.replace(
                self.parameters, **{k: float(v) for k, v in overrides.items() if k in fields}
            )
        return p

    def index(self, state_name: str) -> int:
        """Position of a state in ``x``."""
        return self.state_names.index(state_name)


def _symbols_for(model: VehicleModel) -> tuple[ca.SX, ca.SX, ca.SX, dict[sp.Symbol, ca.SX]]:
    x = ca.SX.sym("x", len(model.state))
    u = ca.SX.sym("u", len(model.inputs))
    p = ca.SX.sym("p", len(model.parameter_symbols))
    table: dict[sp.Symbol, ca.SX] = {}
    for group, vec in ((model.state, x), (model.inputs, u), (model.parameter_symbols, p)):
        for i, s in enumerate(group):
            table[s] = vec[i]
    return x, u, p, table


def _identity_rows(W: sp.MatrixBase) -> list[int]:
    """Rows of ``W`` that are unit vectors ``e_i^T`` (their ``xdot_i`` needs no solve)."""
    n = W.shape[0]
    return [i for i in range(n) if all(W[i, j] == (1 if i == j else 0) for j in range(n))]


def _dynamics_expr(model: VehicleModel, table: dict[sp.Symbol, ca.SX]) -> ca.SX:
    from switchpot.codegen.translate import to_casadi

    W, F = model.implicit_form()
    F_sx = to_casadi(F, table)
    plain = _identity_rows(W)
    rest = [i for i in range(W.shape[0]) if i not in plain]
    if not rest:
        return F_sx
    # The coupling block of W with the plain rows must vanish for this split to be exact.
    if any(W[i, j] != 0 for i in rest for j in plain):
        return ca.solve(to_casadi(W, table), F_sx)
    W_rest = to_casadi(W.extract(rest, rest), table)
    out = ca.SX.zeros(W.shape[0], 1)
    out[plain] = F_sx[plain]
    out[rest] = ca.solve(W_rest, F_sx[rest])
    return out


def _build(model: VehicleModel, key: str) -> CompiledModel:
    from switchpot.codegen.translate import to_casadi

    x, u, p, table = _symbols_for(model)
    parametric: dict[str, ca.Function] = {
        "dynamics": ca.Function(
            "dynamics", [x, u, p], [_dynamics_expr(model, table)], ["x", "u", "p"], ["xdot"]
        )
    }
    for name, (args, expr) in model.functions().items():
        arg_sx, arg_names = [], []
        local = {s: table[s] for s in model.parameter_symbols}
        for arg_name, syms in args:
            vec = ca.SX.sym(arg_name, len(syms))
            for i, s in enumerate(syms):
                local[s] = vec[i]
            arg_sx.append(vec)
            arg_names.append(arg_name)
        parametric[name] = ca.Function(
            name, [*arg_sx, p], [to_casadi(expr, local)], [*arg_names, "p"], [name]
        )
    values = np.array(list(model.parameters.as_dict().values()), dtype=float)
    return CompiledModel(
        name=model.name,
        key=key,
        state_names=model.state_names,
        input_names=model.input_names,
        parameter_names=tuple(s.name for s in model.parameter_symbols),
        parameter_values=values,
        functions={k: _bake(f, values) for k, f in parametric.items()},
        parametric=parametric,
    )


def _bake(f: ca.Function, values: np.ndarray) -> ca.Function:
    """``f`` with its last input (parameters) replaced by constants, folded at build time."""
    args = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in() - 1)]
    out = f(*args, ca.DM(values))
    out = out if isinstance(out, (list, tuple)) else [out]
    return ca.Function(
        f.name(),
        args,
        list(out),
        [f.name_in(i) for i in range(f.n_in() - 1)],
        [f.name_out(i) for i in range(f.n_out())],
    )


#: The packages whose code derives a model and translates it to CasADi: a change to any of their
#: files (an upgrade, a fix, a local edit) changes every cache key, so no cache ever serves
#: functions derived by other code. Hand-bumped versions alone missed edits (issue 18).
DERIVING_PACKAGES = ("switchpot.models", "switchpot.codegen")


def _package_hash(package: str) -> str:
    import importlib.util

    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise CacheError(f"cannot find the code of {package} to key the model cache.")
    (location,) = (Path(p) for p in spec.submodule_search_locations)
    files = sorted(f for f in location.rglob("*.py") if "__pycache__" not in f.parts)
    return _hash_files(files, location)


def _hash_files(files: Sequence[Path], relative_to: Path | None) -> str:
    import hashlib

    digest = hashlib.sha256()
    for file in files:
        name = file.relative_to(relative_to) if relative_to is not None else Path(file.name)
        digest.update(name.as_posix().encode() + b"\0" + file.read_bytes() + b"\0")
    return digest.hexdigest()


@functools.cache
def derivation_code_hash() -> str:
    """The switchpot version and a SHA-256 of the source of each of :data:`DERIVING_PACKAGES`.

    The same bytes give the same hash in every process, in a wheel or a checkout (files are
    named relative to their package's folder). Computed once per process (~1 ms).
    """
    import switchpot

    parts = [f"switchpot {switchpot.__version__}"]
    parts += [f"{package} {_package_hash(package)}" for package in DERIVING_PACKAGES]
    return "|".join(parts)


def _definition_code_hash(model: VehicleModel) -> str:
    """The source file of a model class defined outside :data:`DERIVING_PACKAGES` (another
    package's subclass): its ``rhs`` may be derived by its own code."""
    import inspect

    cls = type(model)
    if any(cls.__module__.startswith(p) for p in DERIVING_PACKAGES):
        return ""
    try:
        source = inspect.getsourcefile(cls)
    except TypeError:
        return ""
    if source is None or not Path(source).is_file():
        return ""
    return _hash_files([Path(source)], None)


def cache_key(model: VehicleModel) -> str:
    """Hash of the symbolic definition, parameter values, CasADi version and deriving code.

    Raises
    ------
    ModelDefinitionError
        A :class:`VehicleModel` subclass (say, a model of another package) that does not say
        what defines it (``_definition``), so it cannot be keyed.
    """
    import hashlib

    try:
        fingerprint = model.fingerprint()
    except NotImplementedError:
        raise ModelDefinitionError(
            f"model {shown(model.name)}: {type(model).__name__} does not implement "
            "_definition(), the tuple of everything that defines it (its sympy expressions, as "
            "sympy.srepr strings) which the model cache hashes; add it, as "
            "switchpot.models.helicopter.HelicopterModel does."
        ) from None
    text = (
        f"{fingerprint}|casadi {ca.__version__}|codegen {CODEGEN_VERSION}|"
        f"{derivation_code_hash()}|{_definition_code_hash(model)}"
    )
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _entry(cache_dir: Path, model: VehicleModel, key: str) -> Path:
    # the key tells models apart; the name is only there for a person reading the folder
    return cache_dir / f"{safe_name(model.name)}-{key}"


def _save(compiled: CompiledModel, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=target.name + ".", dir=target.parent))
    try:
        for kind, table in (("baked", compiled.functions), ("parametric", compiled.parametric)):
            for name, f in table.items():
                f.save(str(tmp / f"{kind}.{name}.casadi"))
        meta = {
            "name": compiled.name,
            "key": compiled.key,
            "state_names": compiled.state_names,
            "input_names": compiled.input_names,
            "parameter_names": compiled.parameter_names,
            "parameter_values": compiled.parameter_values.tolist(),
            "functions": sorted(compiled.functions),
            "casadi": ca.__version__,
            # what the loader checks before trusting a file (a copied, edited or truncated
            # .casadi file can still load, as a function of the wrong model)
            "sha256": {f.name: _digest(f) for f in sorted(tmp.glob("*.casadi"))},
        }
        (tmp / "meta.json").write_text(json.dumps(meta, indent=1))
        if target.exists():
            shutil.rmtree(target)
        os.replace(tmp, target)  # atomic: readers see a whole entry or none
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not target.exists():
            raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load(entry: Path, key: str) -> CompiledModel | None:
    """The entry's model, or None when the entry is missing, partial, or not what it claims (a
    file whose contents differ from the hash written with it, a function whose inputs do not fit
    the model): the caller rebuilds it then."""
    meta_file = entry / "meta.json"
    if not meta_file.is_file():
        return None
    try:
        meta = json.loads(meta_file.read_text())
        hashes = meta["sha256"]  # entries written before hashes were kept are rebuilt once
        files = {
            kind: {name: entry / f"{kind}.{name}.casadi" for name in meta["functions"]}
            for kind in ("baked", "parametric")
        }
        if meta["key"] != key or any(
            hashes.get(f.name) != _digest(f) for table in files.values() for f in table.values()
        ):
            return None
        tables = {
            kind: {name: ca.Function.load(str(f)) for name, f in table.items()}
            for kind, table in files.items()
        }
        nx, nu, n_p = (len(meta[k]) for k in ("state_names", "input_names", "parameter_names"))
        dynamics = [tables["baked"]["dynamics"], tables["parametric"]["dynamics"]]
        shapes = [[f.size1_in(i) for i in range(f.n_in())] for f in dynamics]
        if shapes != [[nx, nu], [nx, nu, n_p]] or any(f.size1_out(0) != nx for f in dynamics):
            return None
    except (OSError, ValueError, KeyError, TypeError, RuntimeError):
        return None  # corrupt or partial entry: rebuild it
    return CompiledModel(
        name=meta["name"],
        key=meta["key"],
        state_names=tuple(meta["state_names"]),
        input_names=tuple(meta["input_names"]),
        parameter_names=tuple(meta["parameter_names"]),
        parameter_values=np.array(meta["parameter_values"], dtype=float),
        functions=tables["baked"],
        parametric=tables["parametric"],
        from_cache=True,
    )


def compile(  # noqa: A001 - the natural name for this entry point
    model: VehicleModel,
    *,
    cache: bool = True,
    cache_dir: str | os.PathLike | None = None,
    rebuild: bool = False,
) -> CompiledModel:
    """Compile ``model`` to CasADi functions, reusing the on-disk cache when possible.

    Parameters
    ----------
    model : VehicleModel
        From :func:`switchpot.models.get` or :func:`switchpot.models.reduce_lagrangian`.
    cache : bool, optional
        Read and write the on-disk cache (default True).
    cache_dir : path, optional
        Cache location; default :func:`default_cache_dir`.
    rebuild : bool, optional
        Derive and compile even on a cache hit, then overwrite the entry.

    Returns
    -------
    CompiledModel

    Raises
    ------
    ModelDefinitionError
        ``model`` is not a symbolic model (say, a model's name instead of the model).
    CacheError
        The cache folder cannot be written.
    """
    from switchpot.models.core import VehicleModel  # imported already by what built ``model``

    if not isinstance(model, VehicleModel):
        hint = (
            f"switchpot.models.get({shown(model)})"
            if isinstance(model, str)
            else "switchpot.models.get(NAME) or switchpot.models.reduce_lagrangian(...)"
        )
        raise ModelDefinitionError(
            f"codegen.compile takes a symbolic vehicle model, not a {type(model).__name__} "
            f"({shown(model)}); pass {hint}."
        )
    key = cache_key(model)
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    entry = _entry(directory, model, key)
    if cache and not rebuild:
        hit = _load(entry, key)
        if hit is not None:
            _log.debug("model %s: loaded from the cache (%s)", hit.name, entry)
            return dataclasses.replace(hit, parameters=model.parameters)
    if cache:
        # a miss is about to derive the model (seconds): an unwritable cache is said first
        _check_writable(entry.parent, directory)
    started = time.perf_counter()
    compiled = dataclasses.replace(_build(model, key), parameters=model.parameters)
    _log.info(
        "model %s: derived and compiled in %.1f s%s",
        compiled.name,
        time.perf_counter() - started,
        f" (cached in {entry})" if cache else "",
    )
    if cache:
        try:
            _save(compiled, entry)
        except OSError as exc:
            raise _unwritable(directory, exc) from exc
    return compiled


def _unwritable(directory: Path, exc: OSError) -> CacheError:
    return CacheError(
        f"cannot write the model cache at {directory} ({exc}); give a writable folder with "
        "`switchpot --cache-dir DIR` or $SWITCHPOT_CACHE_DIR (in Python: cache_dir=..., or "
        "cache=False for no cache)."
    )


def _check_writable(folder: Path, directory: Path) -> None:
    """Raise :class:`CacheError` unless a file can be created in ``folder``."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
    except OSError as exc:
        raise _unwritable(directory, exc) from exc


#: Bump when what a recipe covers changes (see :func:`compile_named`).
RECIPE_VERSION = "1"


def compile_named(
    name: str,
    /,
    *,
    cache: bool = True,
    cache_dir: str | os.PathLike | None = None,
    **overrides: float,
) -> CompiledModel:
    """``compile(models.get(name, **overrides))``, without building the symbolic model (nor
    importing sympy, 0.3-0.6 s) when the cache holds it.

    The model cache is keyed by a hash of the symbolic definition, which takes sympy to compute.
    For a registered model (one of :func:`switchpot.models.available`) a *recipe* record
    (:mod:`switchpot.codegen.records`, folder ``recipes``) maps what the definition is made
    from to that key: the model's name, the parameter values, :func:`derivation_code_hash` (the
    source of ``switchpot.models`` and ``switchpot.codegen`` and the switchpot version, as the
    model cache's key), the sympy, CasADi and codegen versions. A run finds its recipe, loads
    the entry it names (checked as :func:`compile` checks it) and is done; anything else (no
    recipe, an edited model file, a missing entry, another spec) goes through :func:`compile`,
    which then writes the recipe. ``SWITCHPOT_NO_RECIPE_CACHE=1`` turns the recipes off.

    Parameters
    ----------
    name : str
        A model spec (:func:`switchpot.models.locate`): recipes serve the registered ones.
    cache, cache_dir : optional
        As in :func:`compile`.
    **overrides : float
        Physical parameters replacing the model's defaults.

    Returns
    -------
    CompiledModel
        The same functions :func:`compile` returns, ``parameters`` the model's parameter set.
    """
    from switchpot import models

    if not cache or name not in models.available() or not records.enabled("recipes"):
        return compile(models.get(name, **overrides), cache=cache, cache_dir=cache_dir)
    parameters = models.default_parameters(name).replace(**overrides)
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = records.record_path("recipes", name, _recipe(name, parameters), directory)
    entry = records.read_record(path, lambda data: _recipe_entry(data, name))
    if entry is not None:
        key, folder = entry
        hit = _load(directory / folder, key)
        if hit is not None:
            _log.debug("model %s: loaded from the cache by its recipe (%s)", name, path.name)
            return dataclasses.replace(hit, parameters=parameters)
    model = models.get(name, **overrides)
    compiled = compile(model, cache_dir=cache_dir)
    records.write_record(
        path,
        {"name": name, "key": compiled.key, "entry": _entry(directory, model, compiled.key).name},
    )
    return compiled


def _recipe(name: str, parameters: Any) -> str:
    """The hash of what the registered model ``name``'s definition is made from (no sympy)."""
    import hashlib

    digest = hashlib.sha256()
    for part in (
        f"recipe {RECIPE_VERSION}|{name}|{type(parameters).__qualname__}",
        repr(sorted(parameters.as_dict().items())),  # repr: every bit of every value
        f"casadi {ca.__version__}|codegen {CODEGEN_VERSION}|sympy {_sympy_version()}",
        # the code the model cache's key hashes too (models, codegen, the switchpot version)
        derivation_code_hash(),
    ):
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()[:32]


def _sympy_version() -> str:
    """sympy's version without importing it (its ``.dist-info`` folder's name)."""
    import importlib.util

    spec = importlib.util.find_spec("sympy")
    if spec is None or spec.origin is None:
        return "none"
    found = sorted(Path(spec.origin).parent.parent.glob("sympy-*.dist-info"))
    if found:
        return found[-1].name
    import importlib.metadata

    return importlib.metadata.version("sympy")


def _recipe_entry(data: dict[str, Any], name: str) -> tuple[str, str]:
    """The key and folder a recipe names, checked (``ValueError`` otherwise)."""
    key, folder = data["key"], data["entry"]
    if data["name"] != name or not re.fullmatch(r"[0-9a-f]{24}", key):
        raise ValueError(f"it names model {data['name']!r} with key {key!r}")
    if not re.fullmatch(r"[0-9A-Za-z_]+-" + key, folder):  # a folder _entry names, no path
        raise ValueError(f"its entry {folder!r} is not the folder of key {key!r}")
    return key, folder


def clear_cache(cache_dir: str | os.PathLike | None = None) -> int:
    """Remove every cache entry, and what is kept beside them (gain bounds, model recipes:
    :mod:`switchpot.codegen.records`; native code: :mod:`switchpot.codegen.native`); returns
    how many model entries were removed."""
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    if not directory.is_dir():
        return 0
    for kind in (*records.SWITCHES, "native"):
        shutil.rmtree(directory / kind, ignore_errors=True)
    count = 0
    for child in directory.iterdir():
        if child.is_dir() and (child / "meta.json").exists():
            shutil.rmtree(child)
            count += 1
    return count
