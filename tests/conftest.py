"""Shared fixtures: compiled models are built once per test session (from the disk cache when
it is warm), so test files do not each pay for the symbolic derivation."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from switchpot import codegen, models


def pytest_report_header(config) -> str:
    import switchpot

    return f"switchpot {switchpot.__version__} imported from {Path(switchpot.__file__).parent}"


@functools.cache
def compiled_model(name: str) -> codegen.CompiledModel:
    """The default-parameter compiled model ``name``, cached for the whole session."""
    return codegen.compile(models.get(name))


@functools.cache
def symbolic_model(name: str) -> models.VehicleModel:
    """The default-parameter symbolic model ``name``, cached for the whole session."""
    return models.get(name)


@pytest.fixture
def rng():
    import numpy as np

    return np.random.default_rng(20051)
