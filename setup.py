"""Package discovery for the folder mapping in pyproject.toml (all metadata lives there).

``[tool.setuptools.package-dir]`` maps each repository folder to a package of the one import
namespace ``switchpot``; setuptools' own discovery cannot put a prefix in front of the packages
it finds, so this finds every subpackage inside each folder and names it under its package.
"""

import tomllib
from pathlib import Path

from setuptools import find_packages, setup

HERE = Path(__file__).resolve().parent
FOLDERS: dict[str, str] = tomllib.loads((HERE / "pyproject.toml").read_text())["tool"][
    "setuptools"
]["package-dir"]

setup(
    packages=[
        package
        for name, folder in FOLDERS.items()
        for package in (name, *(f"{name}.{sub}" for sub in find_packages(str(HERE / folder))))
    ]
)
