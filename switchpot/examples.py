"""The example scenario files shipped with switchpot, found by name.

They are package data (``switchpot.scenarios``, the repository's ``scenarios/`` folder), so an
installed switchpot runs them from anywhere: ``switchpot run two_rooms``. ``switchpot examples``
lists them and ``switchpot examples --copy DIR`` copies them to a folder of yours for editing.

>>> from switchpot import examples
>>> "two_rooms" in examples.names()
True
>>> examples.path("two_rooms").name
'two_rooms.toml'
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from switchpot.errors import ExampleError, shown
from switchpot.outputs import write_atomically

PACKAGE = "switchpot.scenarios"


@dataclass(frozen=True)
class Example:
    """One example scenario file.

    Attributes
    ----------
    name : str
        What ``switchpot run NAME`` takes (the file name without ``.toml``).
    kind : str
        The file's ``kind`` (``navigation`` when it has none).
    description : str
        The comment block at the top of the file, as one line.
    path : Path
        The installed file.
    """

    name: str
    kind: str
    description: str
    path: Path


def folder() -> Path:
    """The installed folder of the example files."""
    # switchpot installs as plain files (its compiled dependencies cannot be zip-imported), so
    # the resource folder is a real directory
    return Path(str(files(PACKAGE)))


def names() -> tuple[str, ...]:
    """Names of the example scenarios, sorted."""
    return tuple(sorted(p.stem for p in folder().glob("*.toml")))


def path(name: str) -> Path:
    """The file of example ``name``.

    Raises
    ------
    ExampleError
        ``name`` is not an example (the message lists them and suggests the closest).
    """
    candidate = folder() / f"{name}.toml"
    if candidate.is_file():
        return candidate
    close = difflib.get_close_matches(name, names(), n=1)
    raise ExampleError(
        f"no example scenario {shown(name)}"
        + (f" (did you mean {shown(close[0])}?)" if close else "")
        + f"; the examples are {', '.join(names())} (`switchpot examples` lists them)."
    )


def describe(name: str) -> Example:
    """Name, kind, description and file of example ``name``."""
    file = path(name)
    text = file.read_text()
    comments = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        comments.append(line.lstrip("#").strip())
    kind = tomllib.loads(text).get("kind", "navigation")
    return Example(name, kind, " ".join(comments), file)


def catalogue() -> list[Example]:
    """Every example, described (:func:`describe`), sorted by name."""
    return [describe(name) for name in names()]


def copy_to(target: str | Path, *, overwrite: bool = False) -> list[Path]:
    """Copy every example file into folder ``target`` (created if needed).

    A file already there with the same contents is left alone; one with other contents is
    replaced only with ``overwrite`` (it may hold the user's edits). Each file is written
    atomically.

    Parameters
    ----------
    target : path
        The folder.
    overwrite : bool
        Replace files that differ from the shipped examples.

    Returns
    -------
    list of Path
        The files written (those already identical are not listed).

    Raises
    ------
    ExampleError
        ``target`` is not a folder, or a file in it differs and ``overwrite`` is false (nothing
        is copied then).
    """
    target = Path(target)
    if target.exists() and not target.is_dir():
        raise ExampleError(f"{target} exists and is not a folder: give a folder to copy into.")
    sources = [path(name) for name in names()]
    pending = []
    conflicts = []
    for source in sources:
        destination = target / source.name
        data = source.read_bytes()
        if destination.exists():
            if destination.read_bytes() == data:
                continue
            if not overwrite:
                conflicts.append(destination)
                continue
        pending.append((destination, data))
    if conflicts:
        raise ExampleError(
            f"{', '.join(map(str, conflicts))} already exist with other contents (your edits?): "
            "copy into another folder, or pass --force to replace them."
        )
    for destination, data in pending:
        write_atomically(destination, data)
    return [destination for destination, _ in pending]
