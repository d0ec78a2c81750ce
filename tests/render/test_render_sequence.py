"""Frames and viewed fractions reach the Sequence: write_sequence's seam, re-rendering, CLI."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io import Sequence
from simworld.cli import main as simworld_main
from simworld.generate import generate_home
from simworld.render.materials import SURFACES, category_weights
from simworld.render.sequence import render_sequence, sequence_renderer
from simworld.sequence_writer import write_sequence
from simworld.trajectory import make_trajectory

pytestmark = pytest.mark.render
ROOT = Path(__file__).resolve().parents[2]


def test_write_sequence_with_the_renderer(gl_backend, tmp_path):
    home = generate_home(4, rng=2)
    trajectory = make_trajectory(home, 12, rng=2)
    render = sequence_renderer(home, rng=2, width=48, height=36, fov=100.0, backend=gl_backend)
    write_sequence(home, trajectory, tmp_path / "seq", render=render, rng=2)
    render.close()
    sequence = Sequence(tmp_path / "seq")
    assert sequence.camera.width == 48
    assert sequence.camera.hfov == pytest.approx(np.deg2rad(100.0))
    fractions, room_ids = sequence.viewed
    assert fractions.shape == (12, len(home.rooms))
    np.testing.assert_array_equal(room_ids, np.arange(len(home.rooms)))
    assert np.all(fractions >= 0) and np.all(fractions.sum(axis=1) <= 1 + 1e-9)
    # The robot's own room is in view in most frames of a tour.
    own = fractions[np.arange(12), np.clip(sequence.room_ids, 0, None)]
    assert np.mean(own > 0.2) > 0.7
    assert sequence.read_frame(11).shape == (36, 48, 3)
    # The render block says how the frames were drawn: each room's families are ones its
    # category can draw on the preset.
    drawn = sequence.meta["render"]
    assert (drawn["preset"], drawn["noise_std"], drawn["blur_sigma"]) == ("easy", 0.0, 0.0)
    # and what drew them: the backends' pixels differ slightly for one seed.
    assert drawn["backend"] == gl_backend
    assert "Mesa" in drawn["gl_version"] and drawn["gl_renderer"]
    assert [m["room_id"] for m in drawn["materials"]] == list(range(len(home.rooms)))
    for room, looks in zip(home.rooms, drawn["materials"], strict=True):
        for surface in SURFACES:
            assert category_weights(room.category, surface, "easy")[looks[surface]] > 0


def test_the_render_block_names_the_families_a_scene_asks_for(gl_backend, tmp_path):
    home = generate_home(3, rng=4)
    home.extra["materials"] = {0: {"wall": "brick", "floor": "parquet"}}
    trajectory = make_trajectory(home, 4, rng=4)
    render = sequence_renderer(home, rng=4, width=32, height=24, backend=gl_backend,
                               preset="hard", noise_std=2.0)
    write_sequence(home, trajectory, tmp_path / "seq", render=render, rng=4)
    render.close()
    drawn = Sequence(tmp_path / "seq").meta["render"]
    assert (drawn["preset"], drawn["noise_std"]) == ("hard", 2.0)
    assert (drawn["materials"][0]["wall"], drawn["materials"][0]["floor"]) == ("brick", "parquet")


def test_render_sequence_adds_frames_to_an_image_less_sequence(gl_backend, tmp_path):
    home = generate_home(4, rng=3)
    trajectory = make_trajectory(home, 6, rng=3)
    from simworld.render.camera import camera_from_degrees

    camera = camera_from_degrees(40, 30, 65)
    write_sequence(home, trajectory, tmp_path / "seq", camera=camera, rng=3)
    assert not Sequence(tmp_path / "seq").has("frames")
    with pytest.raises(PlissInputError, match=r"features\.npz visibility was computed for"):
        render_sequence(tmp_path / "seq", home, camera=camera_from_degrees(40, 30, 100))
    render_sequence(tmp_path / "seq", home, backend=gl_backend, rng=0)
    sequence = Sequence(tmp_path / "seq")
    assert sequence.has("frames") and sequence.has("viewed.npz") and sequence.has("scans.npz")
    assert sequence.read_frame(5).shape == (30, 40, 3)
    assert sequence.viewed[0].shape == (6, len(home.rooms))
    assert sequence.meta["render"]["preset"] == "easy"
    assert len(sequence.meta["render"]["materials"]) == len(home.rooms)
    assert [p.name for p in tmp_path.iterdir()] == ["seq"]  # no temporary left behind


def test_cli_generate_renders_and_refuses_impossible_cameras(gl_backend, tmp_path, capsys):
    common = ["generate", "--rooms", "3", "--frames", "4", "--seed", "1", "--backend", gl_backend]
    for option, value in (("--fov", "0"), ("--width", "0")):  # refused when parsed
        with pytest.raises(SystemExit) as exit_:
            simworld_main([*common, option, value, "--out", str(tmp_path / "bad")])
        assert exit_.value.code == 2 and option in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
    assert simworld_main([*common, "--width", "32", "--height", "24", "--fov", "100",
                          "--out", str(tmp_path / "ok")]) == 0
    assert Sequence(tmp_path / "ok").read_frame(3).shape == (24, 32, 3)


def test_benchmark_quick_runs():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "render.py"), "--quick"],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert re.search(r"80x60\s+\d+\.\d\s+\d+\.\d", out.stdout), out.stdout
