"""benchmarks/experiments.py --quick runs to the end and prints every experiment's row."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "experiments.py"
ROWS = ("1. change points", "1. unsupervised labeling", "2. recognition",
        "3. categorization, the paper's 5 categories", "3. categorization, 6 categories",
        "4. map, laser", "4. map, vslam ", "4. map, vslam-fan", "4. glass office")


def test_e2e_experiments_quick():
    # -P: benchmarks/simworld.py must not shadow the simworld package.
    done = subprocess.run([sys.executable, "-P", str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    for row in ROWS:
        found = [line for line in lines if line.startswith(f"| {row}")]
        assert len(found) == 1, (row, done.stdout)
        measured = found[0].split("|")[3]
        values = [float(v) for v in re.findall(r"\d+\.\d+", measured)]  # the percentages
        assert values and all(0.0 <= v <= 100.0 for v in values), (row, measured)
