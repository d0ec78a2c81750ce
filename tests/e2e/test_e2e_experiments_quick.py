"""benchmarks/experiments.py --quick runs to the end and prints every experiment's row."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "experiments.py"
# Row -> how many times it is printed (categorization and maps: online and read by segments;
# the paper's datasets also mapped from the two oracle labelings).
ROWS = {"1. change points": 1, "1. unsupervised labeling": 1, "1. labels found": 1,
        "2. recognition": 1,
        "3. categorization, the paper's 5 categories": 2, "3. categorization, 6 categories": 2,
        "4. map, laser,": 2, "4. map, vslam,": 2, "4. map, vslam-fan,": 2,
        "4. the paper's lab floor, laser,": 4, "4. the paper's glass office, visual SLAM,": 4,
        "4. glass office": 1}


def test_e2e_experiments_quick():
    done = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    for row, count in ROWS.items():
        found = [line for line in lines if line.startswith(f"| {row}")]
        assert len(found) == count, (row, done.stdout)
        for line in found:
            measured = line.split("|")[3]
            assert "nan" not in measured, (row, measured)
            if "labels by segments" in line and "no frame labeled a trained" in measured:
                # The quick homes' runs read by segments can leave no frame with a trained
                # label to map (every segment read as a discovered place): said, not nan.
                continue
            values = [float(v) for v in re.findall(r"\d+\.\d+", measured)]  # percentages
            assert values and all(0.0 <= v <= 100.0 for v in values), (row, measured)
