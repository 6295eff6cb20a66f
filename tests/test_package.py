"""The distribution as a user gets it: the wheel and sdist hold every module under the one
``switchpot`` namespace with its metadata, and the installed console script works from a folder
outside the repository with decoy ``models.py`` / ``codegen.py`` / ``nmpc.py`` lying there.

``make test`` builds the sdist and the wheel, installs the wheel non-editable and names both in
``SWITCHPOT_WHEEL`` / ``SWITCHPOT_SDIST``; then the suite must be running that installed wheel,
not the checkout. Without those variables (a developer's editable install) the distributions
are built here into a temporary folder.
"""

from __future__ import annotations

import email
import os
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import pytest

import switchpot

REPO = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
#: package name -> repository folder (pyproject's package-dir)
FOLDERS: dict[str, str] = PYPROJECT["tool"]["setuptools"]["package-dir"]


def _tracked_package_files() -> list[str]:
    """Every file of the package folders the repository tracks (or holds, without git)."""
    folders = sorted(set(FOLDERS.values()))
    if (REPO / ".git").exists():
        listed = subprocess.run(
            ["git", "ls-files", "--", *folders],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
        return [f for f in listed if (REPO / f).is_file()]
    return [
        str(p.relative_to(REPO))
        for folder in folders
        for p in (REPO / folder).rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    ]


def _installed_name(repository_path: str) -> str:
    """Where a repository file lands in the wheel: ``models/core.py`` ->
    ``switchpot/models/...``."""
    folder, _, rest = repository_path.partition("/")
    package = next(name for name, f in FOLDERS.items() if f == folder)
    return "/".join([*package.split("."), rest])


def _is_installed(package: Path) -> bool:
    """``package`` is an installed copy (in a site-packages folder), not the checkout's."""
    return package != REPO / "switchpot" and "site-packages" in package.parts


def _build(kind: str, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp(kind)
    subprocess.run(
        [sys.executable, "-m", "build", f"--{kind}", "--outdir", str(out), str(REPO)],
        check=True,
        capture_output=True,
    )
    return next(out.iterdir())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    given = os.environ.get("SWITCHPOT_WHEEL", "").strip()
    return Path(given) if given else _build("wheel", tmp_path_factory)


@pytest.fixture(scope="module")
def sdist(tmp_path_factory) -> Path:
    given = os.environ.get("SWITCHPOT_SDIST", "").strip()
    return Path(given) if given else _build("sdist", tmp_path_factory)


def test_package_folders_map_to_the_one_namespace():
    assert set(FOLDERS) == {
        "switchpot",
        "switchpot.models",
        "switchpot.codegen",
        "switchpot.nmpc",
        "switchpot.scenarios",
    }
    assert all(name == "switchpot" or name.startswith("switchpot.") for name in FOLDERS)


def test_wheel_holds_every_tracked_module_and_nothing_at_top_level_but_switchpot(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    tracked = _tracked_package_files()
    assert any(f.startswith("switchpot/vehicles/") for f in tracked)  # the file that was missed
    missing = sorted(f for f in tracked if _installed_name(f) not in names)
    assert not missing, f"tracked files left out of {wheel.name}: {missing}"
    top = {name.split("/")[0] for name in names}
    assert top == {"switchpot", f"switchpot-{switchpot.__version__}.dist-info"}, top
    assert "switchpot/py.typed" in names
    assert "switchpot/scenarios/two_rooms.toml" in names
    assert "switchpot/navigation/bubbles.c" in names  # the compiled search's source


def test_wheel_metadata(wheel):
    archive = zipfile.ZipFile(wheel)
    info = f"switchpot-{switchpot.__version__}.dist-info"
    metadata = email.message_from_bytes(archive.read(f"{info}/METADATA"))
    assert metadata["Name"] == "switchpot"
    assert metadata["Version"] == switchpot.__version__
    assert metadata["License-Expression"] == "MIT"
    assert metadata["License-File"] == "LICENSE"
    assert f"{info}/licenses/LICENSE" in archive.namelist()
    assert metadata["Requires-Python"] == ">=3.11"
    classifiers = metadata.get_all("Classifier")
    tested = f"{sys.version_info.major}.{sys.version_info.minor}"
    assert f"Programming Language :: Python :: {tested}" in classifiers
    assert "Typing :: Typed" in classifiers
    requires = " ".join(metadata.get_all("Requires-Dist"))
    for dependency in ("casadi", "sympy", "numpy", "scipy", "matplotlib", "tqdm"):
        assert dependency in requires
    entry_points = archive.read(f"{info}/entry_points.txt").decode()
    assert "switchpot = switchpot.cli:console" in entry_points


def test_sdist_holds_every_tracked_module_where_the_repository_has_it(sdist):
    with tarfile.open(sdist) as archive:
        root = archive.getnames()[0].split("/")[0]
        names = {name.removeprefix(root + "/") for name in archive.getnames()}
    missing = sorted(f for f in _tracked_package_files() if f not in names)
    assert not missing, f"tracked files left out of {sdist.name}: {missing}"
    for needed in ("pyproject.toml", "setup.py", "LICENSE", "README.md", "tests/conftest.py"):
        assert needed in names


@pytest.mark.skipif(
    not os.environ.get("SWITCHPOT_WHEEL"), reason="make test installs the wheel; not here"
)
def test_the_suite_runs_the_installed_wheel_of_the_current_sources():
    installed = Path(switchpot.__file__).resolve().parent
    assert _is_installed(installed), f"switchpot imported from the checkout: {installed}"
    stale = [
        f
        for f in _tracked_package_files()
        if (installed.parent / _installed_name(f)).read_bytes() != (REPO / f).read_bytes()
    ]
    assert not stale, f"the installed wheel is older than the checkout: {stale}"


# --- the installed console script from a folder outside the repository ---------------------

DECOY = "raise ImportError('decoy {name}.py: switchpot must never import a top-level {name}')\n"


@pytest.fixture(scope="module")
def outside(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("user_folder")
    for name in ("models", "codegen", "nmpc"):
        (folder / f"{name}.py").write_text(DECOY.format(name=name))
    return folder


def _switchpot(outside: Path, *arguments: str, timeout: float = 300) -> subprocess.CompletedProcess:
    script = Path(sys.executable).with_name("switchpot")
    assert script.exists(), f"no console script next to {sys.executable}"
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [str(script), *arguments],
        cwd=outside,
        env=environment,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def test_version_from_outside(outside):
    done = _switchpot(outside, "--version")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"switchpot {switchpot.__version__}"


IMPORT_CHECK = "import switchpot.runner, switchpot.nmpc; print(switchpot.__file__)"


def test_import_from_outside_ignores_the_decoys(outside):
    done = subprocess.run(
        [sys.executable, "-c", IMPORT_CHECK],
        cwd=outside,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    if os.environ.get("SWITCHPOT_WHEEL"):
        assert _is_installed(Path(done.stdout.strip()).resolve().parent), done.stdout


def test_examples_list_and_copy_from_outside(outside):
    done = _switchpot(outside, "examples")
    assert done.returncode == 0, done.stderr
    for name in ("two_rooms", "nmpc_plan", "helicopter_room", "three_robots_noise"):
        assert name in done.stdout
    done = _switchpot(outside, "examples", "--copy", "mine")
    assert done.returncode == 0, done.stderr
    copied = sorted(p.name for p in (outside / "mine").iterdir())
    assert copied == sorted(p.name for p in (REPO / "scenarios").glob("*.toml"))
    (outside / "mine" / "two_rooms.toml").write_text("# my edits\n")
    done = _switchpot(outside, "examples", "--copy", "mine")
    assert done.returncode == 2 and "--force" in done.stderr, done.stderr
    assert (outside / "mine" / "two_rooms.toml").read_text() == "# my edits\n"


#: one fast built-in per vehicle, the NMPC plan, an example by name, one figure set a chapter
COMMANDS = {
    "maze": ("run", "maze", "--no-progress"),
    "iwp-velocity": ("run", "iwp-velocity"),
    "heli-bubble": ("run", "heli-bubble"),
    "nmpc-iwp": ("nmpc", "iwp"),
    "two_rooms": ("run", "two_rooms", "--no-progress"),
    "figures": ("figures", "--only", "fig3_6", "fig4_5-4_6", "table5_1_trim", "fig6_2-6_6"),
}


@pytest.mark.parametrize("label", COMMANDS)
def test_command_from_outside(outside, label):
    out = outside / "out" / label
    done = _switchpot(outside, *COMMANDS[label], "--out", str(out))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    summary = "report.json" if label == "figures" else "summary.json"
    assert (out / summary).is_file()
    assert any(p.suffix == ".png" for p in out.rglob("*.png"))


def test_no_source_imports_a_top_level_models_codegen_or_nmpc():
    """Every import names the one namespace (a lazy import in a rarely run branch included)."""
    import ast

    folders = [*sorted(set(FOLDERS.values())), "tests", "benchmarks", "notebooks"]
    offenders = []
    for folder in folders:
        for path in (REPO / folder).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    modules = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    modules = [node.module or ""]
                else:
                    continue
                offenders += [
                    f"{path.relative_to(REPO)}:{node.lineno} {module}"
                    for module in modules
                    if module.split(".")[0] in {"models", "codegen", "nmpc", "scenarios"}
                ]
    assert not offenders
