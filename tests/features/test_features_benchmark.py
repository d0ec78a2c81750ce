import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "features.py"


def test_benchmark_quick_runs_and_prints_every_kind():
    result = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                            text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    kinds = ("sift", "centrist3", "centrist5", "texton")
    rows = [[cell.strip() for cell in line.split("|")[1:-1]]
            for line in result.stdout.splitlines() if line.startswith("| ")]
    rows = [row for row in rows if row[0] in kinds]
    assert sorted(row[0] for row in rows) == sorted(kinds)
    for row in rows:  # figure, frames/s, primitive and ratio are positive numbers
        assert all(float(row[i]) > 0 for i in (2, 3, 4, 5))
