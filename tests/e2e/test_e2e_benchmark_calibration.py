"""benchmarks/calibration.py --quick runs and prints one row per learnt place, each beside
its draws alone, and a larger place's calibration within the re-fits' budget beside 40
re-fits."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "calibration.py"


def test_e2e_benchmark_calibration_quick():
    done = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "| place learnt from (frames, visits), 50 draws |" in done.stdout
    rows = [line for line in done.stdout.splitlines() if line.startswith("| ")
            and line.split("|")[1].strip()[:1].isdigit()]
    assert [row.split("|")[1].strip() for row in rows] == ["16, 1", "64, 2", "200, 4", "300, 3"]
    for row in rows:
        calibration, draws, ratio = (float(cell) for cell in row.strip("|").split("|")[1:4])
        assert calibration > 0 and draws > 0 and ratio > 0  # figures, not timings to judge
    gap, spread = rows[-1].strip("|").split("|")[-1].split("/")
    assert spread.strip() == "-"  # one seed: no spread to show
    # The thresholds' largest difference: the two calibrations hold for one place.
    assert 0 <= float(gap) < 1000
