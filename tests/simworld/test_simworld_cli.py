"""The simworld command line, and the benchmark's quick run (so it never rots)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pliss.io import Sequence
from simworld.cli import main
from simworld.generate import generate_home

BENCHMARK = Path(__file__).resolve().parents[2] / "benchmarks" / "simulation.py"


def test_generate_and_show(tmp_path, capsys):
    out = tmp_path / "seq"
    assert main(["generate", "--seed", "2", "--rooms", "5", "--frames", "60", "--no-render",
                 "--out", str(out)]) == 0
    seq = Sequence(out)
    assert seq.n_frames == 60 and seq.scans.shape == (60, 360) and not seq.has_frames
    assert (seq.camera.width, seq.camera.height) == (320, 240)
    # Image-less, the camera block is still the camera asked for (it was always 320x240).
    assert main(["generate", "--seed", "2", "--rooms", "5", "--frames", "20", "--no-render",
                 "--width", "160", "--height", "100", "--fov", "90", "--out",
                 str(tmp_path / "narrow")]) == 0
    camera = Sequence(tmp_path / "narrow").camera
    assert (camera.width, camera.height) == (160, 100)
    assert camera.hfov == pytest.approx(np.pi / 2)
    # A frame count that ends the tour early says which rooms it never enters.
    entered = set(Sequence(out).room_ids.tolist()) - {-1}
    printed = capsys.readouterr().out
    missed = re.search(r"note: the 60 frames never enter rooms (.*) \(the tour is cut", printed)
    assert missed is not None and len(entered) < 5
    assert sorted(int(k) for k in re.findall(r"(\d+) \(", missed.group(1))) == sorted(
        set(range(5)) - entered)
    assert main(["show", str(out), "--out", str(tmp_path / "plan.png")]) == 0
    assert (tmp_path / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Another image format's name, or scans asked of a Sequence without them, were written
    # or drawn without a word.
    assert main(["show", str(out), "--out", str(tmp_path / "plan.jpg")]) == 2
    assert "plan.jpg: expected a file name ending .png" in capsys.readouterr().err
    assert main(["contact-sheet", "--out", str(tmp_path / "sheet.gif")]) == 2
    assert "sheet.gif: expected a file name ending .png" in capsys.readouterr().err
    bare = tmp_path / "bare"
    import shutil

    shutil.copytree(out, bare)
    (bare / "scans.npz").unlink()
    assert main(["show", str(bare), "--scans", "3", "--out", str(tmp_path / "b.png")]) == 2
    assert "--scans 3: the Sequence has no scans.npz" in capsys.readouterr().err
    assert main(["show", str(bare), "--out", str(tmp_path / "b.png")]) == 0
    assert not (tmp_path / "plan.jpg").exists() and not (tmp_path / "sheet.gif").exists()
    # More scans than frames draws each frame's once (a billion of them hung before).
    assert main(["show", str(out), "--scans", "1000000000",
                 "--out", str(tmp_path / "all.png")]) == 0
    assert main(["generate", "--scene", "apartment", "--frames", "30", "--no-render",
                 "--out", str(tmp_path / "apt")]) == 0
    assert Sequence(tmp_path / "apt").meta["home"]["name"] == "apartment"
    assert main(["scenes"]) == 0
    assert "glass_office" in capsys.readouterr().out
    assert main(["generate", "--categories", "lab, printer_room,lab", "--frames", "30",
                 "--no-render", "--out", str(tmp_path / "lab")]) == 0
    rooms = Sequence(tmp_path / "lab").rooms
    assert sorted(r["category"] for r in rooms) == ["corridor", "lab", "lab", "printer_room"]
    # The building's shape from the command line: as generate_home draws it.
    assert main(["generate", "--categories", "lab,office", "--strip-depth", "6,6",
                 "--room-width", "office=9,9", "--room-width", "lab=4,4", "--frames", "5",
                 "--no-render", "--out", str(tmp_path / "wide")]) == 0
    wide = {r["category"]: r for r in Sequence(tmp_path / "wide").rooms}
    drawn = generate_home(rng=0, categories=["lab", "office"], depth=(6.0, 6.0),
                          widths={"office": (9.0, 9.0), "lab": (4.0, 4.0)})
    for room in drawn.rooms:
        np.testing.assert_allclose(np.asarray(wide[room.category]["polygon"], dtype=float),
                                   np.asarray(room.polygon, dtype=float))


def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    scene = tmp_path / "bad.yaml"
    scene.write_text("rooms:\n  - {category: kitchen, polygon: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n")
    out = tmp_path / "never"
    assert main(["generate", "--scene", str(scene), "--no-render", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "rooms[0]" in err and "polygon" in err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
    assert main(["generate", "--plan-format", "r2v", "--no-render", "--out", str(out)]) == 2
    assert main(["show", str(tmp_path / "missing")]) == 2
    assert "missing: no such folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["show", str(tmp_path / "empty")]) == 2
    assert "not a Sequence: sequence.json is missing" in capsys.readouterr().err
    assert main(["show", str(scene)]) == 2
    assert "bad.yaml: a file, not a Sequence folder" in capsys.readouterr().err
    (tmp_path / "empty" / "sequence.json").write_text("{}")
    assert main(["show", str(tmp_path / "empty" / "sequence.json")]) == 2
    assert "a file, not a Sequence folder (give the folder that holds it)" in (
        capsys.readouterr().err)
    (tmp_path / "empty" / "sequence.json").unlink()
    assert main(["generate", "--scene", "apartment", "--categories", "lab,lab", "--no-render",
                 "--out", str(out)]) == 2
    assert "--categories shapes a procedural building" in capsys.readouterr().err
    assert main(["generate", "--scene", "apartment", "--rooms", "5", "--no-render",
                 "--out", str(out)]) == 2  # it was ignored
    assert "--rooms shapes a procedural building; it does not apply to --scene" in (
        capsys.readouterr().err)
    assert main(["generate", "--plan", "x.txt", "--strip-depth", "4,6", "--no-render",
                 "--out", str(out)]) == 2
    assert "--strip-depth shapes a procedural building; it does not apply to --plan" in (
        capsys.readouterr().err)
    for option, value in (("--preset", "hard"), ("--blur", "1"), ("--image-noise", "2"),
                          ("--backend", "osmesa")):  # accepted and unused before
        assert main(["generate", "--rooms", "4", "--frames", "5", "--no-render", option, value,
                     "--out", str(out)]) == 2
        assert f"{option} shapes the images; --no-render writes none" in (
            capsys.readouterr().err)
    assert not out.exists()
    assert main(["generate", "--categories", "lab,lab", "--room-width", "office=6,10",
                 "--no-render", "--out", str(out)]) == 2
    assert ("widths['office'] (--room-width): not one of the home's categories"
            in capsys.readouterr().err)
    ranges = "LOW,HIGH with 2 <= LOW <= HIGH <= 20"
    for option, value, expected in (
            ("--strip-depth", "4", f"expected {ranges}, got '4'"),
            ("--strip-depth", "a,b", f"expected {ranges}, got 'a,b'"),
            ("--strip-depth", "1,2", f"expected {ranges}, got '1,2'"),
            ("--strip-depth", "6,5", f"expected {ranges}, got '6,5'"),
            ("--strip-depth", "nan,5", f"expected {ranges}, got 'nan,5'"),
            ("--room-width", "6,10", f"expected KEY=VALUE, VALUE {ranges}, got '6,10'"),
            ("--room-width", "lab=6", f"expected {ranges}, got '6'"),
            ("--room-width", "lab=1,30", f"expected {ranges}, got '1,30'")):
        with pytest.raises(SystemExit) as exit_:
            main(["generate", "--categories", "lab,lab", option, value, "--no-render",
                  "--out", str(out)])
        assert exit_.value.code == 2
        err = capsys.readouterr().err
        assert option in err and expected in err, err
    assert main(["generate", "--categories", "lab,attic", "--no-render", "--out", str(out)]) == 2
    assert "no room width is known for attic" in capsys.readouterr().err
    assert main(["generate", "--categories", "lab,lab,", "--no-render", "--out", str(out)]) == 2
    assert "each named" in capsys.readouterr().err
    assert main(["generate", "--rooms", "5", "--categories", "lab,lab", "--no-render",
                 "--out", str(out)]) == 2
    assert "--rooms): 5 does not apply with categories (--categories)" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("option, value, message", [
    ("--frames", "0", "--frames: expected an integer >= 1, got 0"),
    ("--seed", "-1", "--seed: expected an integer >= 0, got -1"),
    ("--rooms", "0", "--rooms: expected an integer in [3, 15], got 0"),
    ("--rooms", "2", "--rooms: expected an integer in [3, 15], got 2"),
    ("--speed", "-0.5", "--speed: expected a number > 0, got -0.5"),
    ("--frame-rate", "0", "--frame-rate: expected a number > 0, got 0"),
    ("--laser-noise", "-0.01", "--laser-noise: expected a number >= 0, got -0.01"),
    ("--width", "0", "--width: expected an integer >= 1, got 0"),
    ("--fov", "180", "--fov: expected a number in (0, 180), got 180"),
    ("--blur", "nan", "--blur: expected a number >= 0, got nan"),
])
def test_bad_numbers_are_named_when_parsed(tmp_path, capsys, option, value, message):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exit_:
        main(["generate", option, value, "--no-render", "--out", str(out)])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("argv, message", [
    (["--frames", "2000000"], "n_frames (--frames): expected at most 1,000,000 frames"),
    (["--speed", "1e-9"], "needs more than 1,000,000 frames at 1e-10 m and 0.1 rad a frame"),
    (["--frame-rate", "1e12", "--frames", "20"], None),  # a frame a picosecond: 20 frames
])
def test_extreme_but_valid_numbers_end_quickly(tmp_path, capsys, argv, message):
    out = tmp_path / "home"
    code = main(["generate", "--rooms", "3", "--seed", "1", *argv, "--no-render",
                 "--out", str(out)])
    if message is None:
        assert code == 0 and len((out / "poses.csv").read_text().splitlines()) == 21
    else:
        assert code == 2 and message in capsys.readouterr().err and not out.exists()


def test_benchmark_quick():
    proc = subprocess.run([sys.executable, str(BENCHMARK), "--quick"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "image-less Sequence" in proc.stdout and "scans/s" in proc.stdout
    assert "DIFFERENT" not in proc.stdout


@pytest.mark.parametrize("change, message", [
    (lambda home: "a house", r"field 'home': expected an object, got 'a house'"),
    (lambda home: {**home, "doors": [{k: v for k, v in home["doors"][0].items()
                                      if k != "normal"}]},
     r"field 'home.doors\[0\].normal': expected \[x, y\] in metres, got 'nothing'"),
    (lambda home: {**home, "doors": [{**home["doors"][0], "width": "wide"}]},
     r"field 'home.doors\[0\].width': expected a width in metres, got 'wide'"),
    (lambda home: {**home, "doors": [{**home["doors"][0], "width": -5}]},  # drawn before
     r"field 'home.doors\[0\].width': expected metres > 0, got -5"),
    (lambda home: {**home, "furniture": [{"footprint": [[0, 0], [1]]}]},
     r"field 'home.furniture\[0\].footprint': expected a list of \[x, y\]"),
    (lambda home: {**home, "glass_walls": "none"},
     r"field 'home.glass_walls': expected a list of objects"),
])
def test_show_names_a_damaged_home_block(tmp_path, capsys, change, message):
    out = tmp_path / "seq"
    assert main(["generate", "--seed", "2", "--rooms", "4", "--frames", "10", "--no-render",
                 "--out", str(out)]) == 0
    meta = json.loads((out / "sequence.json").read_text())
    meta["home"] = change(meta["home"])
    (out / "sequence.json").write_text(json.dumps(meta))
    assert main(["show", str(out), "--out", str(tmp_path / "plan.png")]) == 2
    error = capsys.readouterr().err
    assert re.search(message, error) and "sequence.json" in error, error
    assert not (tmp_path / "plan.png").exists()


@pytest.mark.parametrize("argv, message", [
    (["generate", "--no-render", "--out", ""], "simworld generate: error: --out: expected a path"),
    (["generate", "--rooms", "100", "--no-render", "--out", "OUT"],
     "--rooms: expected an integer in [3, 15], got 100"),
    (["generate", "--scene", "nosuchscene", "--no-render", "--out", "OUT"],
     "nosuchscene: no such scene file, nor a shipped scene of that name (shipped: albert_b_lab, "),
    (["contact-sheet", "--homes", "51", "--out", "OUT"],
     "--homes: expected an integer in [1, 50], got 51"),
    (["contact-sheet", "--out", "FILE/sheet.png"],
     "cannot create its folder: a file is in the way"),
])
def test_outputs_and_counts_are_named(tmp_path, capsys, argv, message):
    (tmp_path / "FILE").write_text("in the way")
    argv = [a.replace("OUT", str(tmp_path / "out")).replace("FILE", str(tmp_path / "FILE"))
            for a in argv]
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("preset, written", [("easy", "contact-sheet.png"),
                                             ("hard", "contact-sheet-hard.png")])
def test_the_contact_sheet_of_each_preset_has_its_own_default_file(tmp_path, monkeypatch,
                                                                   capsys, preset, written):
    import simworld.render.contact_sheet as sheet

    drawn = {}
    monkeypatch.setattr(sheet, "default_homes", lambda n, seed: [])
    monkeypatch.setattr(sheet, "contact_sheet",
                        lambda homes, **kw: drawn.update(kw) or np.zeros((2, 3, 3), np.uint8))
    monkeypatch.chdir(tmp_path)
    # Outside a checkout (no docs/) the default is refused rather than making docs/ there.
    assert main(["contact-sheet", "--preset", preset]) == 2
    assert "this folder has no docs/" in capsys.readouterr().err and not drawn
    assert not (tmp_path / "docs").exists()
    (tmp_path / "docs").mkdir()
    assert main(["contact-sheet", "--preset", preset]) == 0
    assert drawn["preset"] == preset
    assert sorted(p.name for p in (tmp_path / "docs").iterdir()) == [written]


def test_the_largest_home_the_parser_allows_is_the_generators():
    from simworld.cli import MAX_ROOMS
    from simworld.generate import CATEGORY_ORDER

    assert MAX_ROOMS == len(CATEGORY_ORDER) + 1


def test_a_category_simworld_does_not_know_is_noted(tmp_path, capsys):
    # A scene's own category (or a typo: kitchne) is built, and said to draw no look of its own.
    scene = tmp_path / "typo.yaml"
    text = (Path(__file__).resolve().parents[2] / "scenes" / "apartment.yaml").read_text()
    scene.write_text(text.replace("category: kitchen", "category: kitchne"))
    assert main(["generate", "--scene", str(scene), "--frames", "5", "--no-render",
                 "--out", str(tmp_path / "seq")]) == 0
    out = capsys.readouterr().out
    assert "note: categories ['kitchne'] are not simworld's (bedroom, kitchen," in out
    assert "their rooms get no furniture of their own (only what the scene places)" in out
    assert "kitchne" in Sequence(tmp_path / "seq").label_names
    assert main(["generate", "--scene", "apartment", "--frames", "5", "--no-render",
                 "--out", str(tmp_path / "known")]) == 0
    assert "are not simworld's" not in capsys.readouterr().out


def test_show_counts_frames_without_a_pose(tmp_path, capsys, monkeypatch):
    """An import without poses writes NaN rows: the title counts them, the start marker and
    scans are drawn at frames that have one, and scans asked of a Sequence with none are
    refused (they were drawn at NaN, that is nowhere, without a word)."""
    import matplotlib.figure

    out = tmp_path / "seq"
    assert main(["generate", "--seed", "2", "--rooms", "4", "--frames", "10", "--no-render",
                 "--out", str(out)]) == 0
    rows = (out / "poses.csv").read_text().splitlines()
    nan_rows = [",".join(r.split(",")[:2] + ["nan"] * 3) for r in rows[1:4]]
    (out / "poses.csv").write_text("\n".join([rows[0], *nan_rows, *rows[4:]]) + "\n")
    titles, starts = [], []
    real_savefig = matplotlib.figure.Figure.savefig

    def savefig(fig, *args, **kwargs):
        ax = fig.axes[0]
        titles.append(ax.get_title())
        starts.extend(line.get_xydata()[0] for line in ax.get_lines()
                      if line.get_marker() == "o")
        return real_savefig(fig, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    assert main(["show", str(out), "--scans", "2", "--out", str(tmp_path / "plan.png")]) == 0
    assert titles[-1].endswith("10 frames, 3 without a pose")
    assert np.isfinite(starts[-1]).all()
    all_nan = [",".join(r.split(",")[:2] + ["nan"] * 3) for r in rows[1:]]
    (out / "poses.csv").write_text("\n".join([rows[0], *all_nan]) + "\n")
    assert main(["show", str(out), "--scans", "2", "--out", str(tmp_path / "none.png")]) == 2
    assert "--scans 2: no frame of poses.csv has a pose" in capsys.readouterr().err
    assert not (tmp_path / "none.png").exists()
    assert main(["show", str(out), "--out", str(tmp_path / "none.png")]) == 0
    assert titles[-1].endswith("10 frames, 10 without a pose")
