"""TRANSITIONAL: the four names that switchpot/bounds.py, control.py, potentials.py and
switching.py still import from here; every error class is defined in :mod:`switchpot.errors`.

Those four modules are being split by another branch (issue 12) and may not be edited on this
one, not even their import lines. Once both branches are merged, point their imports at
``switchpot.errors`` and delete this module; ``tests/test_architecture.py`` refuses any other
importer of it meanwhile.
"""

from __future__ import annotations

from switchpot.errors import (
    InvalidParameterError,
    SingularInputMatrixError,
    SwitchpotError,
    shown,
)

__all__ = ["InvalidParameterError", "SingularInputMatrixError", "SwitchpotError", "shown"]
