"""The long-stream benchmark runs on a short stream, so it never rots."""

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "long_stream.py"


def test_long_stream_benchmark_quick():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--block", "1000"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "| CPU ms a frame, last block |" in proc.stdout
    right = float(proc.stdout.split("frames labeled right: ")[1].split(" %")[0])
    assert right > 90.0  # six trained places, each revisited: PLISS labels them
