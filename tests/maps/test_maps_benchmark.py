"""The map benchmark runs on tiny inputs (so it never rots)."""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "maps.py"


def test_benchmark_quick_runs_and_prints_its_tables():
    pytest.importorskip("maxflow")
    done = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert "## Accumulation" in done.stdout and "## CRF by alpha-expansion" in done.stdout
    assert done.stdout.count("| open space") == 3  # accumulation, with range weights, polygon
