"""Sphinx configuration of the documentation site (``make docs``: docs/_build/html).

The API reference documents the sources of this checkout, not an installed switchpot: the
checkout goes first on ``sys.path`` and its ``switchpot/__init__.py`` maps ``models/``,
``codegen/``, ``nmpc/`` and ``scenarios/`` into the one namespace (as the wheel does), so the
pages always match the docstrings being edited. The notebooks are rendered from their stored
outputs (``nb_execution_mode = "off"``): ``make notebooks`` refreshes those, the tests check them.
"""

from __future__ import annotations

import shutil
import sys
import tomllib
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))

import switchpot  # noqa: E402  (from the checkout: sys.path above)

# Importing the mapped subpackages first, then keeping only switchpot/ on the package's path:
# in a checkout that path also holds the repository root (see switchpot/__init__.py), where
# autosummary's recursive discovery would take setup.py, tests/ and benchmarks/ for submodules
# of switchpot. The mapped subpackages are listed on their own in api/index.md.
import switchpot.codegen  # noqa: E402, F401
import switchpot.models  # noqa: E402, F401
import switchpot.nmpc  # noqa: E402, F401
import switchpot.scenarios  # noqa: E402, F401

switchpot.__path__[:] = [str(REPO / "switchpot")]

project = "switchpot"
author = "the switchpot developers"
copyright = "the switchpot developers (MIT licence)"
release = version = switchpot.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.napoleon",
    "myst_nb",
]

exclude_patterns = ["_build", "**/.ipynb_checkpoints"]
templates_path = ["_templates"]
# the functions and classes are not entries of the navigation tree (about 2000 of them): the
# theme copies that tree into every page, which took 40 % of the build
toc_object_entries = False
root_doc = "index"

# -- the API reference ----------------------------------------------------------------------------
autosummary_generate = True
autodoc_default_options = {"member-order": "bysource"}
# signatures keep the annotations; the docstrings' sections carry the types in prose
autodoc_typehints = "signature"
# one page per module (the templates in _templates/autosummary), not one per function: 120
# pages instead of about 800, the whole reference in a reasonable build time

# The docstrings are numpydoc-style, read by napoleon (the numpydoc extension compiles its jinja
# template anew for each of the ~3500 docstrings: a fifth of the build, for the same pages).
napoleon_google_docstring = False
napoleon_numpy_docstring = True
# The types in "Parameters", "Returns" and "Attributes" are prose ("array (n,)", "CompiledModel
# or None"), kept as text: as type fields every word would become a cross-reference (and "n" has
# several targets). "Attributes" are listed as the parameters are, not as objects of their own.
napoleon_use_param = False
napoleon_use_rtype = False
napoleon_custom_sections = [("Attributes", "params_style")]

# -- markdown and notebooks -----------------------------------------------------------------------
# README.md and the docs link to their own sections (#batch-runs-switchpot-sweep)
myst_heading_anchors = 4
nb_execution_mode = "off"
# the explorers' controls (switchpot.explore) are stored without widget state, which works only
# in a running kernel: the page shows their plain-text stand-in, not an empty widget
nb_mime_priority_overrides = [("html", "application/vnd.jupyter.widget-view+json", None)]

# -- HTML -----------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"switchpot {release}"
html_static_path: list[str] = []


# -- the notebooks gallery ------------------------------------------------------------------------
# Sphinx reads sources below this folder only, so the stored notebooks (../notebooks/*.ipynb,
# with their outputs) are copied into docs/notebooks/ (gitignored) before it reads them; only a
# changed one is copied, so an incremental build stays incremental.
def _copy_notebooks(app) -> None:
    target = DOCS / "notebooks"
    target.mkdir(exist_ok=True)
    sources = sorted((REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    for stale in set(target.glob("*.ipynb")) - {target / s.name for s in sources}:
        stale.unlink()
    for source in sources:
        copy = target / source.name
        if not copy.exists() or copy.read_bytes() != source.read_bytes():
            shutil.copyfile(source, copy)


# autosummary writes a page per module into api/generated/ (gitignored) but never removes one:
# the page of a module since removed or renamed would stay, outside every toctree (a warning).
# So before it runs, the pages of modules that no longer exist go.
def _module_exists(name: str) -> bool:
    folders = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-dir"
    ]
    owners = [p for p in folders if name == p or name.startswith(p + ".")]
    package = max(owners, key=len, default="")
    if not package:
        return False
    path = REPO / folders[package] / Path(*name[len(package) :].split(".")[1:])
    return (path / "__init__.py").is_file() or path.with_name(path.name + ".py").is_file()


def _remove_stale_api_pages(app) -> None:
    for page in (DOCS / "api" / "generated").glob("*.rst"):
        if not _module_exists(page.stem):
            page.unlink()


def setup(app):
    app.connect("builder-inited", _copy_notebooks)
    # before autosummary's own builder-inited handler (priority 500) generates the pages
    app.connect("builder-inited", _remove_stale_api_pages, priority=400)
