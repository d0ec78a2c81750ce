"""benchmarks/pipeline.py --quick runs and prints its table, with training's calibration
timed apart from the per-frame work."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "pipeline.py"


def test_e2e_benchmark_pipeline_quick():
    done = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = [line for line in done.stdout.splitlines() if line.startswith("| PLISS online")]
    # the default, model choice, the places' views without and with model choice,
    # unsupervised at two numbers of draws, and without learning
    assert len(rows) == 7
    for row in rows:
        fps, reference, ratio = (float(cell) for cell in row.strip("|").split("|")[1:4])
        assert fps > 0 and reference > 0 and ratio > 0  # figures, not timings to judge
    assert "training's calibration of the" in done.stdout
    assert done.stdout.count(" calibrations in the loop") == 3
    assert "unsupervised, 100 draws: " in done.stdout and "unsupervised, 50 draws: " in done.stdout
    assert "unsupervised, 100 draws, revisits not learnt: " in done.stdout
