"""The cache folder (:func:`default_cache_dir`), and the small computed results kept in it
beside the models: JSON records keyed by a hash.

The model cache (:mod:`switchpot.codegen.compiled`) keeps compiled functions; what is computed
*from* them and costs seconds, such as the gain bounds' maximisations
(:func:`switchpot.bounds.maximise`: ``chi_m`` for every bubble radius), is kept here, in one
folder per kind of record under :func:`default_cache_dir`
(``$SWITCHPOT_CACHE_DIR``, which ``switchpot --cache-dir`` sets). A record is one JSON file
named by its kind, a readable name and its key.

The rules, so that a cache can only make a run faster, never wrong nor failed:

- writes are atomic (a temporary file in the same folder, then ``os.replace``): a reader sees a
  whole record or none, also with several processes (a sweep's workers) writing the same one;
- a record that cannot be read or fails its caller's check (corrupt, truncated, of another
  shape, another key) is ignored with a :class:`~switchpot.errors.CacheWarning` and the value
  recomputed (and the record rewritten);
- a folder that cannot be written costs a warning (once per folder and process), not the run;
- ``SWITCHPOT_NO_GAIN_CACHE=1`` turns the gain bounds' records off (benchmarks measure the
  cold setup so), ``SWITCHPOT_NO_RECIPE_CACHE=1`` the model recipes
  (:func:`~switchpot.codegen.compiled.compile_named`).
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from switchpot.errors import CacheWarning

__all__ = [
    "DISABLE_VARIABLE",
    "SWITCHES",
    "default_cache_dir",
    "enabled",
    "read_record",
    "record_path",
    "safe_name",
    "write_record",
]

#: The environment variable that turns the gain bounds' records off when set to anything but
#: "" or "0" (``SWITCHPOT_NO_GAIN_CACHE=1``).
DISABLE_VARIABLE = "SWITCHPOT_NO_GAIN_CACHE"

#: Kind of record (its folder) -> the variable that turns it off.
SWITCHES = {"maxima": DISABLE_VARIABLE, "recipes": "SWITCHPOT_NO_RECIPE_CACHE"}

T = TypeVar("T")

# folders an unwritable-cache warning was shown for (once each per process: a sweep would
# otherwise repeat it for every radius of every run)
_warned: set[Path] = set()


def default_cache_dir() -> Path:
    """``$SWITCHPOT_CACHE_DIR`` or ``~/.cache/switchpot``."""
    env = os.environ.get("SWITCHPOT_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "switchpot"


def safe_name(name: str) -> str:
    """``name`` with every run of characters other than ``[A-Za-z0-9_]`` replaced by ``_``: a
    model's name as it appears in the cache's folder names and in C file names. A model from
    outside the package may be named ``"rover/v2"`` or ``"my rover"``; the built-ins' names
    are unchanged (their cache entries stay valid)."""
    return re.sub(r"[^0-9A-Za-z_]+", "_", name).strip("_") or "model"


def enabled(kind: str = "maxima") -> bool:
    """Whether records of ``kind`` are read and written: its variable (:data:`SWITCHES`,
    ``$SWITCHPOT_NO_GAIN_CACHE`` for the gain bounds) unset, "" or "0"."""
    return os.environ.get(SWITCHES[kind], "") in ("", "0")


def record_path(kind: str, name: str, key: str, cache_dir: str | os.PathLike | None = None) -> Path:
    """Where the record ``key`` of ``kind`` lives: ``CACHE/kind/NAME-KEY.json``.

    Parameters
    ----------
    kind : str
        The folder, one per kind of record (``"maxima"``).
    name : str
        A readable part of the file name (what the record is); characters other than
        ``[A-Za-z0-9_.]`` become ``_``.
    key : str
        The hash that identifies the record.
    cache_dir : path, optional
        Default :func:`default_cache_dir`.

    Returns
    -------
    pathlib.Path
    """
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    readable = "_".join(safe_name(part) for part in name.split("."))
    return folder / kind / f"{readable}-{key}.json"


def read_record(path: Path, check: Callable[[dict[str, Any]], T]) -> T | None:
    """The record at ``path`` as ``check`` makes it, or ``None`` to recompute.

    Parameters
    ----------
    path : pathlib.Path
    check : callable
        Takes the parsed JSON object and returns the value, or raises ``ValueError``,
        ``KeyError`` or ``TypeError`` when the record is not what its key promises.

    Returns
    -------
    value or None
        ``None`` when there is no record (silently) or when it is unreadable or fails
        ``check`` (with a :class:`~switchpot.errors.CacheWarning`).
    """
    try:
        text = path.read_text()
    except (FileNotFoundError, NotADirectoryError):  # never written (or no folder for it)
        return None
    except OSError as exc:
        _warn(f"cannot read the cache record {path} ({exc}); computing it instead")
        return None
    try:
        data = json.loads(text)
        if not isinstance(data, dict):
            raise TypeError(f"a JSON {type(data).__name__}, not an object")
        return check(data)
    except (ValueError, KeyError, TypeError, IndexError) as exc:
        _warn(
            f"ignoring the cache record {path}: {exc or type(exc).__name__}; computing it "
            "again (the record is then rewritten)"
        )
        return None


def write_record(path: Path, data: dict[str, Any]) -> bool:
    """Write ``data`` as JSON at ``path`` atomically; ``False`` (and a warning, once per folder)
    when the folder cannot be written: the caller has its value and goes on.

    Floats are written by ``repr``, which reads back as the same double: a value loaded from a
    record is bit for bit the one computed.
    """
    text = json.dumps(data, indent=1, allow_nan=False)
    tmp: str | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
        os.replace(tmp, path)  # atomic: readers see the whole record or the one before
        return True
    except BaseException as exc:  # no temporary file left behind, whatever stopped us
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        if not isinstance(exc, OSError):
            raise
        if path.parent not in _warned:
            _warned.add(path.parent)
            _warn(
                f"cannot write the cache at {path.parent} ({exc}); values are computed on every "
                "run (set SWITCHPOT_CACHE_DIR, or --cache-dir, to a writable folder)"
            )
        return False


def _warn(message: str) -> None:
    warnings.warn(message, CacheWarning, stacklevel=3)
