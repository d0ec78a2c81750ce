"""The places benchmark runs on a tiny input, so it never rots."""

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "places.py"


def test_places_benchmark_quick():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    for figure in ("change points F1", "unsupervised accuracy", "false-rejection rate",
                   "PLISS frames/s", "peak MB", "Training with views"):
        assert figure in proc.stdout
