"""Benchmark scripts are not a package: the tests load them by path."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def load_script(name: str):
    """The module ``benchmarks/<name>.py``."""
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def losses():
    return load_script("losses")


@pytest.fixture(scope="module")
def null_level():
    return load_script("null_level")


@pytest.fixture(scope="module")
def map_experiments():
    return load_script("map_experiments")
