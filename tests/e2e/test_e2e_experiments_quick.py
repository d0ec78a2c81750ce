"""benchmarks/experiments.py --quick runs to the end and prints every experiment's row."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "experiments.py"


def test_e2e_experiments_quick():
    done = subprocess.run([sys.executable, "-P", str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    for row in ("1. change points", "1. unsupervised labeling", "2. recognition",
                "3. categorization", "4. map, laser", "4. map, vslam", "4. glass office"):
        assert row in done.stdout, done.stdout
