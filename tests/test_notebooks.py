"""The notebooks are jupytext pairs: ``notebooks/NN_name.py`` (percent format, the source that is
reviewed and linted) and ``notebooks/NN_name.ipynb`` (the same cells with their stored outputs,
for reading before running anything and for the docs gallery).

Every source runs top to bottom without error (and its own asserts hold), executed from the
``.py`` itself through jupytext, so what runs is what is reviewed; every ``.ipynb`` holds exactly
the cells of its ``.py``, executed, without an error and of a modest size.

``python -m tests.test_notebooks [NAME ...]`` (``make notebooks``) executes the sources and
rewrites their ``.ipynb`` with the new outputs (cell ids and metadata kept, so a diff shows only
what changed).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest
from jupytext.combine import combine_inputs_with_outputs
from nbclient import NotebookClient

FOLDER = Path(__file__).resolve().parent.parent / "notebooks"
SOURCES = sorted(FOLDER.glob("[0-9][0-9]_*.py"))
# a stored notebook above this holds figures at too high a resolution (or too many of them)
MAX_STORED_BYTES = 1_000_000
STORED_FIGURES = '--InlineBackend.print_figure_kwargs={"bbox_inches": "tight", "dpi": 72}'


def execute(notebook: nbformat.NotebookNode, folder: Path, **options) -> nbformat.NotebookNode:
    """``notebook`` executed in place, in ``folder`` (where its relative paths point);
    ``options`` go to :class:`nbclient.NotebookClient`."""
    NotebookClient(
        notebook,
        timeout=180,
        kernel_name="python3",
        resources={"metadata": {"path": str(folder)}},
        # no execution time stamps in the cells' metadata: they would change every diff
        record_timing=False,
        **options,
    ).execute()
    return notebook


def errors(notebook: nbformat.NotebookNode) -> list:
    return [
        output
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.get("outputs", [])
        if output.get("output_type") == "error"
    ]


def cells(notebook: nbformat.NotebookNode) -> list[tuple[str, str]]:
    return [(cell.cell_type, cell.source) for cell in notebook.cells]


def test_every_notebook_is_a_pair():
    assert SOURCES, f"no notebook sources in {FOLDER}"
    stored = sorted(FOLDER.glob("*.ipynb"))
    assert [p.stem for p in stored] == [p.stem for p in SOURCES]


@pytest.mark.parametrize("source", SOURCES, ids=[p.stem for p in SOURCES])
def test_notebook_runs(source, monkeypatch):
    # figures need no display here (the stored outputs are made by `make notebooks`)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    assert not errors(execute(jupytext.read(source), source.parent))


@pytest.mark.parametrize("source", SOURCES, ids=[p.stem for p in SOURCES])
def test_stored_notebook_is_in_sync_with_its_source(source):
    stored_path = source.with_suffix(".ipynb")
    stored = nbformat.read(stored_path, as_version=4)
    nbformat.validate(stored)
    assert cells(stored) == cells(jupytext.read(source)), (
        f"{stored_path.name} differs from {source.name}: run `make notebooks`"
    )
    assert stored.metadata["kernelspec"]["name"] == "python3"
    code = [cell for cell in stored.cells if cell.cell_type == "code"]
    # stored executed, top to bottom, in one run
    assert [cell.execution_count for cell in code] == list(range(1, len(code) + 1))
    assert not errors(stored)
    assert stored_path.stat().st_size < MAX_STORED_BYTES


def write(source: Path) -> Path:
    """Execute ``source`` and store its outputs in the paired .ipynb (ids and metadata kept)."""
    target = source.with_suffix(".ipynb")
    notebook = jupytext.read(source)
    if target.exists():
        notebook = combine_inputs_with_outputs(notebook, nbformat.read(target, as_version=4))
    for cell in notebook.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    # figures as PNG at 72 dpi (not the 100 of matplotlib): about half the bytes, still legible;
    # a cell's prints as one output, however the kernel happened to flush them; no widget state
    # (the explorers' controls, switchpot.explore): it would store a copy of their figure, which
    # the next cells show anyway, and a widget works only in a running kernel
    execute(
        notebook,
        source.parent,
        extra_arguments=[STORED_FIGURES],
        coalesce_streams=True,
        store_widget_state=False,
    )
    if errors(notebook):
        raise RuntimeError(f"{source.name} failed: {errors(notebook)[0].get('evalue')}")
    # as `jupytext --sync` stores it: the format is the pairing's (notebooks/jupytext.toml); and
    # no widget state kept from an earlier run (see above)
    notebook.metadata.pop("jupytext", None)
    notebook.metadata.pop("widgets", None)
    nbformat.write(notebook, target)
    return target


if __name__ == "__main__":
    # the stored figures are the kernel's inline PNGs (a MPLBACKEND of the shell would drop them)
    os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
    names = sys.argv[1:]
    for source in SOURCES:
        if not names or any(name in source.stem for name in names):
            target = write(source)
            print(f"{target.relative_to(FOLDER.parent)}: {target.stat().st_size / 1e3:.0f} kB")
