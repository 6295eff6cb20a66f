"""Shared fixtures: compiled models are built once per test session (from the disk cache when
it is warm), so test files do not each pay for the symbolic derivation."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from switchpot import codegen, models


def pytest_configure(config) -> None:
    """The tests keep their own model cache (in pytest's cache folder, kept between runs), never
    the user's: a user's stale or hand-edited entries cannot make a test pass, and the tests
    cannot leave entries a user's runs would load. Subprocesses (the CLI tests) inherit it."""
    import os
    import tempfile

    cache = getattr(config, "cache", None)
    folder = (
        cache.mkdir("switchpot-model-cache")
        if cache is not None
        else Path(tempfile.mkdtemp(prefix="switchpot-test-cache-"))
    )
    os.environ["SWITCHPOT_CACHE_DIR"] = str(folder)
    # the dense NLP solver's functions run in CasADi's VM in the tests (the same numbers to the
    # bit): compiled, each of the suite's problem variants would compile for seconds on a fresh
    # cache; tests/nmpc/test_dense_solver.py compiles one in a subprocess
    os.environ.setdefault("SWITCHPOT_NO_NATIVE_NLP", "1")
    # every summary the suite writes (in-process and in the CLI's subprocesses) must say each
    # number's unit: a new key without one fails the test that wrote it
    os.environ["SWITCHPOT_STRICT_UNITS"] = "1"


def pytest_report_header(config) -> str:
    import os

    import switchpot

    return (
        f"switchpot {switchpot.__version__} imported from {Path(switchpot.__file__).parent}; "
        f"model cache {os.environ.get('SWITCHPOT_CACHE_DIR')}"
    )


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
