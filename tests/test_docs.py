"""The documentation site (``make docs``) builds without a single warning, from the sources of
this checkout: the API reference of every module, the README tour, the scenario-file reference,
the guide to adding a vehicle and the notebooks with their stored outputs.

Sphinx runs in a process of its own: its ``docs/conf.py`` imports switchpot from the checkout,
which must not replace the installed package the rest of the suite imports.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

from tests.test_architecture import _modules

REPO = Path(__file__).resolve().parent.parent


def build(out: Path) -> Path:
    """The site built into ``out`` (in a process of its own), every warning an error."""
    start = time.perf_counter()
    done = subprocess.run(
        # -W --keep-going: every warning is an error, all of them reported at once
        [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q"]
        + ["-d", str(out / "doctrees"), str(REPO / "docs"), str(out / "html")],
        cwd=out,
        capture_output=True,
        text=True,
        timeout=600,
    )
    print(f"docs built in {time.perf_counter() - start:.0f} s")
    assert done.returncode == 0, done.stdout[-5000:] + done.stderr[-20000:]
    return out / "html"


# One test for the whole site, not one per page: the build is the cost (about 35 s of CPU), and
# pytest-xdist would build it once per worker that runs a test of this module.
def test_site_builds_without_warnings_and_holds_every_part(tmp_path):
    site = build(tmp_path)
    assert (site / "index.html").is_file()

    # the API reference: a page per public module, the members described by autodoc
    public = {name for name in _modules() if not any(p.startswith("_") for p in name.split("."))}
    pages = {p.stem for p in (site / "api" / "generated").glob("*.html")}
    # switchpot.scenarios holds the example TOML files, no code
    assert public - pages == {"switchpot.scenarios"}
    navigator = (site / "api" / "generated" / "switchpot.navigation.navigator.html").read_text()
    assert 'id="switchpot.navigation.navigator.Navigator"' in navigator

    # the README tour, its links pointing into the site, and the references beside it
    overview = (site / "overview.html").read_text()
    assert "Navigate a map with certified switched potentials" in overview
    assert 'href="SCENARIO_FILES.html"' in overview
    for page in ("SCENARIO_FILES", "ADDING_A_VEHICLE", "DEVELOPMENT", "gallery"):
        assert (site / f"{page}.html").is_file(), page

    # the gallery: every notebook with every figure it stored
    for stored in sorted((REPO / "notebooks").glob("*.ipynb")):
        page = (site / "notebooks" / f"{stored.stem}.html").read_text()
        figures = stored.read_text().count('"image/png"')
        assert len(re.findall(r"<img [^>]*src=\"../_images/", page)) == figures, stored.name
