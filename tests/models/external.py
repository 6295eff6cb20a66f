"""A vehicle package outside switchpot, written into a temporary folder: its module (for dotted
paths) and a fake installed distribution declaring its entry points (for the group
``switchpot.models``). Shared by tests/models/test_registry.py and tests/test_cli_models.py."""

from __future__ import annotations

import importlib
import sys
import textwrap
from pathlib import Path

#: The package the tests import by name; removed from sys.modules after each test.
PACKAGE = "rover_vehicles"
MODULE = f"{PACKAGE}.models"
#: The rover's model name: not a file name, so the cache and the C export must make it one.
ROVER_NAME = "rover/v2"

_MODELS = '''
"""The unicycle's definition (models/unicycle.py) under another name and another table."""

import dataclasses

import sympy as sp

from switchpot.fields import field
from switchpot.models import reduce_lagrangian
from switchpot.models.parameters import PhysicalParameters

NOT_CALLABLE = 3


@dataclasses.dataclass(frozen=True)
class RoverParameters(PhysicalParameters):
    m: float = field(12.0, gt=0, unit="kg", doc="Mass.")
    Iz: float = field(0.3, gt=0, unit="kg m^2", doc="Yaw inertia.")
    rw: float = field(0.1, gt=0, unit="m", doc="Wheel radius.")
    bw: float = field(0.2, gt=0, unit="m", doc="Half the track.")


def make(**overrides):
    parameters = RoverParameters().replace(**overrides)
    xc, yc, th = sp.symbols("xc yc theta", real=True)
    xd, yd, thd = sp.symbols("xc_dot yc_dot theta_dot", real=True)
    v, w = sp.symbols("v thetadot", real=True)
    tau_r, tau_l = sp.symbols("tau_r tau_l", real=True)
    dx, dy, dth = sp.symbols("delta_xc delta_yc delta_theta", real=True)
    m, Iz, rw, bw = sp.symbols("m Iz rw bw", positive=True)
    kinetic = sp.Rational(1, 2) * m * (xd**2 + yd**2) + sp.Rational(1, 2) * Iz * thd**2
    rolling = sp.cos(th) * dx + sp.sin(th) * dy
    work = tau_r * (rolling + bw * dth) / rw + tau_l * (rolling - bw * dth) / rw
    return reduce_lagrangian(
        "rover/v2",
        (xc, yc, th),
        velocities=(xd, yd, thd),
        lagrangian=kinetic,
        constraints=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]),
        null_space=sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [0, 1]]),
        speeds=(v, w),
        inputs=(tau_r, tau_l),
        virtual_work=work,
        variations=(dx, dy, dth),
        parameters=parameters,
        parameter_symbols=(m, Iz, rw, bw),
        description="a rover of another package",
    )


def fixed(m: float = 12.0):
    """Takes the mass only."""
    return make(m=m)


def wrong(**overrides):
    return 42
'''

_FILES = {
    "__init__.py": "",
    "models.py": _MODELS,
    "broken.py": 'raise RuntimeError("boom at import")\n',
    "needs_dependency.py": "import switchpot_test_missing_dependency  # noqa: F401\n",
}


def write_package(root: Path) -> Path:
    """Write the package :data:`PACKAGE` under ``root`` (put ``root`` on sys.path yourself)."""
    folder = root / PACKAGE
    folder.mkdir(parents=True)
    for name, text in _FILES.items():
        (folder / name).write_text(textwrap.dedent(text))
    importlib.invalidate_caches()
    return folder


def declare(root: Path, distribution: str, entries: dict[str, str], version: str = "0.1") -> Path:
    """A fake installed distribution under ``root`` whose ``entry_points.txt`` declares
    ``entries`` (name -> ``module:callable``) in the group ``switchpot.models``; importlib.metadata
    finds it once ``root`` is on sys.path."""
    info = root / f"{distribution.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {distribution}\nVersion: {version}\n"
    )
    lines = [f"{name} = {value}" for name, value in entries.items()]
    (info / "entry_points.txt").write_text("[switchpot.models]\n" + "\n".join(lines) + "\n")
    importlib.invalidate_caches()
    return info


def forget_package() -> None:
    """Drop the package from sys.modules, so that the next test imports its own copy."""
    for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
        del sys.modules[name]
