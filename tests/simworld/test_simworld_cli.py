"""The simworld command line, and the benchmark's quick run (so it never rots)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from pliss.io import Sequence
from simworld.cli import main

BENCHMARK = Path(__file__).resolve().parents[2] / "benchmarks" / "simulation.py"


def test_generate_and_show(tmp_path, capsys):
    out = tmp_path / "seq"
    assert main(["generate", "--seed", "2", "--rooms", "5", "--frames", "60", "--no-render",
                 "--out", str(out)]) == 0
    seq = Sequence(out)
    assert seq.n_frames == 60 and seq.scans.shape == (60, 360) and not seq.has_frames
    assert main(["show", str(out), "--out", str(tmp_path / "plan.png")]) == 0
    assert (tmp_path / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["generate", "--scene", "apartment", "--frames", "30", "--no-render",
                 "--out", str(tmp_path / "apt")]) == 0
    assert Sequence(tmp_path / "apt").meta["home"]["name"] == "apartment"
    assert main(["scenes"]) == 0
    assert "glass_office" in capsys.readouterr().out


def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    scene = tmp_path / "bad.yaml"
    scene.write_text("rooms:\n  - {category: kitchen, polygon: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n")
    out = tmp_path / "never"
    assert main(["generate", "--scene", str(scene), "--no-render", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "rooms[0]" in err and "polygon" in err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
    assert main(["generate", "--plan-format", "r2v", "--no-render", "--out", str(out)]) == 2
    assert main(["generate", "--frames", "0", "--no-render", "--out", str(out)]) == 2
    assert "n_frames: expected" in capsys.readouterr().err and not out.exists()
    assert main(["show", str(tmp_path / "missing")]) == 2
    assert "sequence.json is missing" in capsys.readouterr().err


def test_benchmark_quick():
    proc = subprocess.run([sys.executable, str(BENCHMARK), "--quick"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "image-less Sequence" in proc.stdout and "scans/s" in proc.stdout
    assert "DIFFERENT" not in proc.stdout
