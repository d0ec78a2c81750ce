"""The change-point benchmark runs on a tiny input, so it never rots."""

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "changepoint.py"


def test_changepoint_benchmark_quick():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "pliss-exact" in proc.stdout and "fast-bocpd" in proc.stdout
    assert "DIFFERENT" not in proc.stdout
