"""Outputs written safely: output folders checked before any work, atomic file writes, figures
saved as PNG, PDF or SVG (:func:`figure_format`: ``switchpot run --format``).

The ground floor of the package: it imports nothing of the project but the error base and the
interrupt policy, so every module that writes a file can use it without importing the runners
above it.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from switchpot import interrupts
from switchpot.errors import OutputFolderError


def check_output_folder(folder: str | os.PathLike, *, option: str = "--out") -> Path:
    """Make sure ``folder`` can receive outputs, before a command does any work.

    Nothing is created: a missing folder is checked by creating (and removing) a probe folder in
    its nearest existing ancestor, so a run refused later leaves no trace of itself.

    Parameters
    ----------
    folder : path
        The output folder.
    option : str
        The command-line option that named it (for the message).

    Returns
    -------
    Path
        ``folder`` as a :class:`~pathlib.Path`.

    Raises
    ------
    OutputFolderError
        ``folder`` (or a parent) is a file or a dangling link, or cannot be written; the message
        names it and says what to do.
    """
    path = Path(folder)
    fix = f"give {option} a folder you can write (it is created if missing)"
    probe_in = path
    while True:
        if probe_in.is_symlink() and not probe_in.exists():
            raise OutputFolderError(f"output folder {path}: {probe_in} is a dangling link; {fix}.")
        if probe_in.exists():
            break
        if probe_in.parent == probe_in:
            break
        probe_in = probe_in.parent
    if probe_in.exists() and not probe_in.is_dir():
        what = "is a file" if probe_in == path else f"lies under the file {probe_in}"
        raise OutputFolderError(f"output folder {path} {what}; {fix}.")
    try:
        # the only reliable test (read-only mounts, /proc, ACLs): make something and remove it
        os.rmdir(tempfile.mkdtemp(prefix=".switchpot-probe-", dir=probe_in))
    except OSError as error:
        raise OutputFolderError(
            f"output folder {path}: cannot write in {probe_in} ({error.strerror}); {fix}."
        ) from None
    return path


def write_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Nothing is written once the run has been interrupted, even if the interrupt's exception was
    lost on the way (:func:`switchpot.interrupts.raise_if_pending`): a file written must not
    claim a run that did not finish.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", dir=path.parent)
    try:
        # mkstemp makes the file 0600; give it the permissions a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        interrupts.raise_if_pending()  # an interrupted run claims nothing, even if code lost it
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


#: The formats a figure can be saved in (``--format``); the first is the default.
FIGURE_FORMATS = ("png", "pdf", "svg")

#: The format of the figures being written; a context variable, so that a command sets it once
#: (:func:`figure_format`) instead of every runner taking a parameter for it.
_FORMAT: contextvars.ContextVar[str] = contextvars.ContextVar("figure_format", default="png")


@contextlib.contextmanager
def figure_format(name: str) -> Iterator[str]:
    """Save the figures written inside the ``with`` block as ``name`` (``png``, ``pdf`` or
    ``svg``): :func:`save_figure`, :func:`figure_bytes` and :func:`figure_name` follow it.

    Raises
    ------
    ValueError
        Not one of :data:`FIGURE_FORMATS`.
    """
    if name not in FIGURE_FORMATS:
        raise ValueError(f"figure format {name!r}: give one of {', '.join(FIGURE_FORMATS)}")
    token = _FORMAT.set(name)
    try:
        yield name
    finally:
        _FORMAT.reset(token)


def current_figure_format() -> str:
    """The format figures are saved in now (``"png"`` unless :func:`figure_format` says)."""
    return _FORMAT.get()


def figure_name(name: str | Path) -> Path:
    """``name`` (``map.png``) with the suffix of the current figure format (``map.pdf``)."""
    return Path(name).with_suffix("." + current_figure_format())


def figure_bytes(fig, *, dpi: int = 110) -> bytes:
    """Render a matplotlib figure in the current format (:func:`figure_format`) and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : int, optional
        Resolution of raster output (PNG, and the images inside a PDF or SVG).

    Returns
    -------
    bytes
    """
    import io

    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        # no creation date in PDF and SVG: the same run writes the same bytes
        metadata = {"png": None, "pdf": {"CreationDate": None}, "svg": {"Date": None}}
        fmt = current_figure_format()
        fig.savefig(buffer, format=fmt, dpi=dpi, metadata=metadata[fmt])
    finally:
        plt.close(fig)
    return buffer.getvalue()


def figure_png(fig, *, dpi: int = 110) -> bytes:
    """Render a matplotlib figure as PNG bytes at ``dpi`` and close it (whatever the current
    format)."""
    with figure_format("png"):
        return figure_bytes(fig, dpi=dpi)


def save_figure(fig, path: Path, *, dpi: int = 110) -> Path:
    """Save a matplotlib figure atomically in the current format and close it.

    ``path``'s suffix is replaced by the format's (``map.png`` is written ``map.pdf`` under
    ``figure_format("pdf")``); the path written is returned.
    """
    path = figure_name(path)
    write_atomically(path, figure_bytes(fig, dpi=dpi))
    return path


#: Staging folders are named after the process that writes them, so a later run can tell the
#: leftovers of a killed one (SIGKILL runs no cleanup) from a live run's.
STAGING = ".switchpot-staging-"


def staging_prefix() -> str:
    """The name prefix of this process's staging folders (``tempfile.mkdtemp(prefix=...)``)."""
    return f"{STAGING}{os.getpid()}-"


def remove_stale_staging(folder: Path) -> list[Path]:
    """Remove the staging folders in ``folder`` left by processes that no longer run.

    Returns
    -------
    list of Path
        The folders removed.
    """
    import shutil

    removed = []
    for staged in Path(folder).glob(f"{STAGING}*"):
        pid = staged.name.removeprefix(STAGING).split("-", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(staged, ignore_errors=True)
            removed.append(staged)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # somebody else's live process
    return True
