"""Where a vehicle model comes from: a registered name, another package's entry point, or a
dotted path ``module:callable``.

A model is named by a *spec*, looked up in this order:

1. a registered name, one of :func:`available` (``"unicycle"``, ``"tricycle"``,
   ``"wheeled_pendulum"``, ``"helicopter"``): a module of switchpot and its default table;
2. the name of an entry point that an installed package declares in the group
   :data:`ENTRY_POINT_GROUP` (``switchpot.models``), whose value is ``module:callable``;
3. a dotted path ``module:callable`` (``"my_vehicles.rover:build"``), its module importable
   (on ``PYTHONPATH`` or installed). File paths are refused: a module is imported by name, so
   that it is imported once, under one name, with its package's relative imports working.

:func:`locate` answers "where" without importing anything (so a caller can refuse, or announce,
the import first) and :meth:`ModelSource.build` builds the model; :func:`resolve` does both.
The callable of an entry point or a dotted path is called with the physical parameters to
override as keywords, and with none for the model's defaults: ``callable(**overrides)``.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.metadata
import inspect
from typing import TYPE_CHECKING, Any, Literal

from switchpot.errors import (
    InvalidParameterError,
    ModelImportError,
    ModelImportRefusedError,
    NotAModelError,
    UnknownModelError,
    shown,
)

if TYPE_CHECKING:  # the symbolic core (sympy) is imported only by what builds a model
    from switchpot.models.core import VehicleModel

#: The entry point group in which an installed package declares its models: entry point name =
#: model name, value = ``module:callable`` (see docs/ADDING_A_VEHICLE.md).
ENTRY_POINT_GROUP = "switchpot.models"

# name -> (module, name of its default parameter set)
_REGISTRY: dict[str, tuple[str, str]] = {
    "unicycle": ("switchpot.models.unicycle", "UNICYCLE_TABLE_3_1"),
    "tricycle": ("switchpot.models.tricycle", "TRICYCLE_DEFAULT"),
    "wheeled_pendulum": ("switchpot.models.wheeled_pendulum", "WHEELED_PENDULUM_TABLE_4_1"),
    "helicopter": ("switchpot.models.helicopter", "HELICOPTER_TABLE_5_1"),
}

ModelKind = Literal["registered", "entry point", "dotted path"]

_OWN_VEHICLE = (
    "a model of your own is named module:callable (e.g. my_vehicles.rover:build), its module "
    "importable: put the folder holding it on PYTHONPATH or install its package "
    "(pip install -e .), or declare the callable as an entry point of the group "
    f"{ENTRY_POINT_GROUP} in your package (docs/ADDING_A_VEHICLE.md)"
)


@dataclasses.dataclass(frozen=True)
class ModelSource:
    """Where a model comes from, found by :func:`locate` without importing anything.

    Attributes
    ----------
    spec : str
        What was asked for: a registered name (``"unicycle"``), an entry point's name
        (``"rover"``) or a dotted path (``"my_vehicles.rover:build"``).
    kind : {"registered", "entry point", "dotted path"}
        Which of the three found it.
    module : str
        The module that :meth:`build` imports, e.g. ``"my_vehicles.rover"``; for a registered
        model, switchpot's own (``"switchpot.models.unicycle"``).
    attribute : str
        The callable in ``module``, possibly dotted (``"Rover.build"``); ``"build"`` for a
        registered model (called with its parameter set, not with keywords).
    distribution : str or None
        For an entry point, the installed package that declares it (``"rover-models 1.0"``);
        None otherwise.
    """

    spec: str
    kind: ModelKind
    module: str
    attribute: str
    distribution: str | None = None

    @property
    def target(self) -> str:
        """``module:attribute``, the callable's dotted path."""
        return f"{self.module}:{self.attribute}"

    @property
    def external(self) -> bool:
        """True when :meth:`build` imports a module that is not part of switchpot (what
        ``allow_import=False`` refuses, with every dotted path)."""
        return not _is_switchpot(self.module)

    def import_note(self) -> str | None:
        """The line to print once :meth:`build` has imported a module from outside switchpot,
        e.g. ``"imported module foo.bar for model foo.bar:make"``; None for switchpot's own
        modules (nothing foreign was imported)."""
        if not self.external:
            return None
        note = f"imported module {self.module} for model {self.spec}"
        if self.kind == "entry point":
            note += f" (entry point {self.target} of {self.distribution or 'an installed package'})"
        return note

    def build(self, **overrides: float) -> VehicleModel:
        """Import the module (for an external model) and build the model.

        Parameters
        ----------
        **overrides : float
            Physical parameters (SI) replacing the defaults, e.g. ``m=20.0``. A registered
            model checks them against its parameter set; the callable of an entry point or a
            dotted path receives them as keywords (none: the model with its defaults).

        Returns
        -------
        VehicleModel

        Raises
        ------
        ModelImportError
            The module fails to import (any exception of its import: the message carries its
            type and text and what to do, and it is chained as ``__cause__``), or it has no
            such attribute, or the attribute is not callable.
        InvalidParameterError
            An unknown parameter or a value out of range; keywords the callable's signature
            does not accept (checked before calling it; its parameters are in the message).
        NotAModelError
            The callable returned something other than a :class:`VehicleModel`.

        Anything else the callable raises while building its model propagates unchanged (a
        bug in it keeps its own traceback).
        """
        if self.kind == "registered":
            parameters = default_parameters(self.spec).replace(**overrides)
            return importlib.import_module(self.module).build(parameters)
        function = self._load()
        _check_call(self, function, overrides)
        model = function(**overrides)
        from switchpot.models.core import VehicleModel

        if not isinstance(model, VehicleModel):
            text = shown(model)
            text = text if len(text) <= 80 else text[:77] + "..."
            raise NotAModelError(
                f"model {self.spec!r}: {self.target}() returned {text} (of type "
                f"{type(model).__name__}), not a switchpot.models.VehicleModel; return "
                "switchpot.models.reduce_lagrangian(...) or a VehicleModel of your own."
            )
        return model

    def _load(self) -> Any:
        """The callable, its module imported."""
        where = f"model {self.spec!r}"
        if self.kind == "entry point":
            where += f" (entry point {self.target} of {self.distribution or 'a package'})"
        try:
            obj: Any = importlib.import_module(self.module)
        except Exception as exc:  # whatever the module raises, it is the module's problem
            raise ModelImportError(
                f"{where}: importing module {self.module} failed: {type(exc).__name__}: {exc}; "
                f"{_import_remedy(self, exc)}."
            ) from exc
        for depth, part in enumerate(self.attribute.split(".")):
            try:
                obj = getattr(obj, part)
            except AttributeError:
                owner = ".".join([self.module, *self.attribute.split(".")[:depth]])
                public = sorted(
                    name
                    for name, value in vars(obj).items()
                    if not name.startswith("_") and callable(value)
                )[:12]
                raise ModelImportError(
                    f"{where}: {owner} has no attribute {part!r}; its public callables are "
                    f"{', '.join(public) or 'none'}. Name the function that builds the model."
                ) from None
        if not callable(obj):
            raise ModelImportError(
                f"{where}: {self.target} is not callable (it is of type {type(obj).__name__}); "
                "name the function that builds the model (called with no arguments for its "
                "defaults)."
            )
        return obj


def available() -> tuple[str, ...]:
    """Names of the registered (built-in) models, in the dissertation's order.

    Models declared by other packages are not listed here (see :func:`entry_point_models`):
    this is the set that ``switchpot regen`` and ``switchpot demo`` build by default, and it
    must neither import third-party code nor change when an unrelated package is installed.
    """
    return tuple(_REGISTRY)


def entry_point_models() -> tuple[ModelSource, ...]:
    """The models installed packages declare in :data:`ENTRY_POINT_GROUP`, read from their
    metadata without importing anything, sorted by name.

    A name declared by two packages appears twice (:func:`locate` refuses it as ambiguous); a
    name that is also a registered one is listed, though :func:`locate` gives the registered
    model.
    """
    found = []
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        module, _, attribute = entry.value.partition(":")
        dist = getattr(entry, "dist", None)
        found.append(
            ModelSource(
                spec=entry.name,
                kind="entry point",
                module=module.strip(),
                attribute=attribute.split("[")[0].strip(),  # extras ("[gpu]") are not ours
                distribution=f"{dist.name} {dist.version}" if dist is not None else None,
            )
        )
    return tuple(sorted(set(found), key=lambda s: (s.spec, s.distribution or "")))


def locate(
    spec: str,
    /,
    *,
    allow_import: bool = True,
    requested_by: str | None = None,
    remedy: str | None = None,
) -> ModelSource:
    """Find where the model ``spec`` comes from, importing nothing.

    The refusals of ``allow_import=False`` happen here, before any module of the model is
    imported; for a spec that is not a registered name, the installed packages' metadata
    (their ``entry_points.txt``) is read, which imports nothing either. The returned
    :class:`ModelSource` says which module :meth:`ModelSource.build` will import
    (``module``, ``external``), for a caller to announce it (:meth:`ModelSource.import_note`).

    Parameters
    ----------
    spec : str
        A registered name (:func:`available`), the name of an entry point of the group
        :data:`ENTRY_POINT_GROUP`, or a dotted path ``module:callable`` (the module's name, not
        a file path). Looked up in this order: a built-in name shadows an entry point of the
        same name, and an entry point a dotted path of the same text. Matched exactly (no
        stripping of blanks, case-sensitive).
    allow_import : bool, optional
        False, for a spec read from a file that is not trusted to run code, refuses every
        dotted path (one into switchpot too: it could call any of its functions, with the
        file's keywords) and every entry point whose module is not part of switchpot ("part
        of switchpot": ``switchpot`` or a name starting with ``switchpot.``, whether or not it
        is imported already). Registered names, and entry points into switchpot's own modules
        (their callable chosen by an installed package, not by the file), are allowed.
    requested_by : str, optional
        Who asks, for the refusal's message (``"scenario file maze.toml"``); default "this
        request".
    remedy : str, optional
        How to allow the import, for the refusal's message (``"pass --allow-import"``);
        default: call with ``allow_import=True``.

    Returns
    -------
    ModelSource
        Build the model with its :meth:`~ModelSource.build`.

    Raises
    ------
    UnknownModelError
        No registered name or entry point ``spec``, and no ``:`` in it (the message lists the
        known names and how to name a model of your own).
    ModelImportError
        A file path (any ``/`` or ``\\``, or a module part ending in ``.py``), a malformed
        ``module:callable`` (each side dot-separated Python identifiers, one colon), an entry
        point whose value is not ``module:callable``, or a name two packages declare.
    ModelImportRefusedError
        ``allow_import=False`` and a dotted path, or an entry point whose module is not part
        of switchpot (the message names the module, who asked, and how to allow it).
    """
    if not isinstance(spec, str) or not spec:
        raise UnknownModelError(
            f"a model is named by a non-empty string, not {type(spec).__name__} {shown(spec)}; "
            f"known models are {', '.join(available())}."
        )
    if spec in _REGISTRY:
        return ModelSource(spec, "registered", _REGISTRY[spec][0], "build")
    if "/" in spec or "\\" in spec or spec.partition(":")[0].endswith(".py"):
        raise ModelImportError(
            f"model {spec!r} is a file path; models are imported by module name: "
            "write module:callable (e.g. my_vehicles.rover:build) and put the folder holding "
            "the module on PYTHONPATH, or install its package (pip install -e .)."
        )
    source = _from_entry_point(spec)
    if source is None:
        if ":" not in spec:
            raise UnknownModelError(_unknown(spec))
        source = ModelSource(spec, "dotted path", *spec.split(":", 1))
    _check_target(source)
    if not allow_import and (source.external or source.kind == "dotted path"):
        raise ModelImportRefusedError(
            _refusal(source, requested_by, remedy), spec=spec, module=source.module
        )
    return source


def resolve(spec: str, /, *, allow_import: bool = True, **overrides: float) -> VehicleModel:
    """Build the model ``spec`` (a registered name, an entry point or ``module:callable``).

    ``resolve(spec, allow_import=..., **overrides)`` is
    ``locate(spec, allow_import=...).build(**overrides)``; use the two steps to print
    :meth:`ModelSource.import_note` or to word the refusal (``requested_by``, ``remedy``).

    Parameters
    ----------
    spec : str
        See :func:`locate`.
    allow_import : bool, optional
        False refuses dotted paths, and entry points into modules that are not part of
        switchpot (:class:`ModelImportRefusedError`), before anything is imported; see
        :func:`locate`.
    **overrides : float
        Physical parameters (SI) replacing the model's defaults, e.g. ``m=20.0``; none gives
        the model with its defaults.

    Returns
    -------
    VehicleModel

    Raises
    ------
    UnknownModelError, ModelImportError, ModelImportRefusedError
        From :func:`locate`, and :class:`ModelImportError` when the module fails to import
        or lacks the callable.
    InvalidParameterError
        An unknown parameter, a value out of range, or keywords the callable does not take.
    NotAModelError
        The callable did not return a :class:`VehicleModel`.
    """
    return locate(spec, allow_import=allow_import).build(**overrides)


def default_parameters(name: str) -> Any:
    """The parameter set (a frozen dataclass) the model ``name`` uses by default: for a
    registered model, the dissertation's table; for another spec (:func:`locate`), the
    parameters of the model its callable builds with no arguments (this imports its module)."""
    if name in _REGISTRY:
        module, table = _REGISTRY[name]
        return getattr(importlib.import_module(module), table)
    return resolve(name).parameters


def get(name: str, **overrides: float) -> VehicleModel:
    """Build a model, optionally overriding some of its default parameters.

    Parameters
    ----------
    name : str
        One of :func:`available`, or any spec :func:`resolve` takes (an entry point's name,
        ``module:callable``; imports allowed).
    **overrides : float
        Parameter values (SI) replacing the defaults, e.g. ``m=20.0``.

    Returns
    -------
    VehicleModel

    Raises
    ------
    UnknownModelError
        ``name`` is not registered nor declared (the message lists the known names).
    InvalidParameterError
        Unknown parameter name, or a value out of range (e.g. a negative mass).
    """
    return resolve(name, **overrides)


# -- helpers ----------------------------------------------------------------------------------
def _is_switchpot(module: str) -> bool:
    return module == "switchpot" or module.startswith("switchpot.")


def _is_dotted_name(text: str) -> bool:
    return bool(text) and all(part.isidentifier() for part in text.split("."))


def _from_entry_point(spec: str) -> ModelSource | None:
    matches = [source for source in entry_point_models() if source.spec == spec]
    if len({(s.module, s.attribute) for s in matches}) > 1:
        raise ModelImportError(
            f"model {spec!r} is declared by several installed packages ("
            + "; ".join(f"{s.distribution}: {s.target}" for s in matches)
            + "); name the one you mean by its dotted path, or uninstall the other."
        )
    return matches[0] if matches else None


def _check_target(source: ModelSource) -> None:
    """A ``module:callable`` that can be imported by name (checked before importing)."""
    if _is_dotted_name(source.module) and _is_dotted_name(source.attribute):
        return
    if source.kind == "entry point":
        raise ModelImportError(
            f"model {source.spec!r}: the entry point of {source.distribution} is "
            f"{source.target!r}, not module:callable; its package must declare "
            f'{source.spec} = "package.module:function" in [project.entry-points'
            f'."{ENTRY_POINT_GROUP}"].'
        )
    raise ModelImportError(
        f"model {source.spec!r} is not module:callable (dot-separated Python names on each "
        "side of one colon, e.g. my_vehicles.rover:build)."
    )


def _refusal(source: ModelSource, requested_by: str | None, remedy: str | None) -> str:
    who = requested_by or "this request"
    allow = remedy or "build it with allow_import=True if you trust it"
    if not source.external:  # a dotted path into switchpot
        return (
            f"{who} asks to call {source.target} by its dotted path, and dotted paths are not "
            f"allowed here (one can call any function); name a registered model "
            f"({', '.join(available())}), or {allow}."
        )
    origin = f", an entry point of {source.distribution}" if source.kind == "entry point" else ""
    return (
        f"{who} asks to import module {source.module} (for model {source.spec!r}{origin}), "
        f"which is not part of switchpot, and importing modules is not allowed here; {allow}."
    )


def _check_call(source: ModelSource, function: Any, overrides: dict[str, float]) -> None:
    """Refuse keywords the callable cannot take, before calling it: a TypeError from the call
    could come from anywhere inside it."""
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):  # no signature to read (a C function): the call will say
        return
    try:
        signature.bind(**overrides)
    except TypeError as exc:
        given = ", ".join(f"{k}={shown(v)}" for k, v in overrides.items()) or "no arguments"
        raise InvalidParameterError(
            f"model {source.spec!r}: {source.target}({', '.join(signature.parameters)}) cannot "
            f"be called with {given} "
            f"({exc}); a model's callable takes its physical parameters as keywords, each "
            "with a default (called with none, it builds the model with its defaults)."
        ) from None


def _import_remedy(source: ModelSource, exc: Exception) -> str:
    missing = exc.name if isinstance(exc, ModuleNotFoundError) else None
    if missing and (source.module == missing or source.module.startswith(missing + ".")):
        if source.kind == "entry point":
            return (
                f"{source.distribution} declares it but its module is not importable: "
                "reinstall that package"
            )
        return (
            f"put the folder holding {missing.split('.')[0]} on PYTHONPATH, or install its "
            "package (pip install -e .)"
        )
    if missing:
        return f"{source.module} imports {missing}, which is not installed: install it"
    return f"fix the module (python -c 'import {source.module}' shows the traceback)"


def _unknown(spec: str) -> str:
    declared = sorted({s.spec for s in entry_point_models()} - set(_REGISTRY))
    others = (
        f"; installed packages declare {', '.join(declared)} (entry points)" if declared else ""
    )
    colon = " (a dotted path separates the module and the callable by a colon)"
    hint = colon if "." in spec else ""
    return (
        f"unknown model {shown(spec)}; known models are {', '.join(available())} "
        f"(built-in){others}; {_OWN_VEHICLE}{hint}."
    )


__all__ = [
    "ENTRY_POINT_GROUP",
    "ModelKind",
    "ModelSource",
    "available",
    "default_parameters",
    "entry_point_models",
    "get",
    "locate",
    "resolve",
]
