"""Shared test fixtures: where the real data samples live; a process holding a write lock."""

import subprocess
import sys
from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data`` beside the repository; skips when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"shared data samples not found at {SHARED_DATA}")
    return SHARED_DATA


HOLD = """
import sys
from pliss.io.lock import exclusive_writer
with exclusive_writer(sys.argv[1]):
    print("held", flush=True)
    sys.stdin.read()
"""


@pytest.fixture
def lock_holder():
    """``hold(path)``: a child process holding the write lock of output ``path``
    (:mod:`pliss.io.lock`) until its stdin is closed (``child.communicate("")``); any still
    holding one is ended after the test."""
    children = []

    def hold(path) -> subprocess.Popen:
        child = subprocess.Popen([sys.executable, "-c", HOLD, str(path)], stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, text=True)
        children.append(child)
        assert child.stdout.readline() == "held\n"
        return child

    yield hold
    for child in children:
        if child.poll() is None:
            child.communicate("")
