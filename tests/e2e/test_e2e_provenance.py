"""What a result was made from: a RUN names its model from any working folder, and rooms
are trained on recordings of one home."""

from __future__ import annotations

import json
import shutil

import pytest

from pliss.cli import main
from pliss.errors import PlissInputError


def test_e2e_a_run_names_its_model_from_any_working_folder(homes, model, tmp_path,
                                                          monkeypatch):
    """``pliss run --model m`` records the model's absolute path, so ``pliss eval`` from
    another folder still finds it (and tells the frames it was trained on); a RUN recorded
    before, naming it relative to where it ran, resumes from there."""
    from pliss.cli.eval import evaluate

    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    elsewhere.mkdir()
    shutil.copytree(model, work / "m")
    monkeypatch.chdir(work)
    assert main(["run", str(homes["short"]), "--model", "m", "--particles", "10",
                 "--out", "run"]) == 0
    meta = json.loads((work / "run" / "run.json").read_text())
    assert meta["settings"]["model"] == str((work / "m").resolve())
    monkeypatch.chdir(elsewhere)
    report = evaluate(homes["short"], work / "run")
    assert "training_frames_left_out" not in report  # found: the short home is no source
    assert report["frames_scored"] == 80
    monkeypatch.chdir(work)
    lines = (work / "run" / "frames.jsonl").read_text().splitlines()
    meta["complete"] = False
    meta["settings"]["model"] = "m"
    (work / "run" / "run.json").write_text(json.dumps(meta))
    (work / "run" / "frames.jsonl").write_text("\n".join(lines[:10]) + "\n")
    assert main(["run", str(homes["short"]), "--model", "m", "--particles", "10",
                 "--resume", "--out", "run"]) == 0
    assert (work / "run" / "frames.jsonl").read_text().splitlines() == lines


def test_e2e_rooms_are_trained_on_recordings_of_one_home(homes, tmp_path, capsys):
    """``pliss train --by room`` over two homes would merge their ``room-1``s (one a living
    room, the other a bathroom): refused; two recordings of one home are rooms alike."""
    from pliss.pipeline.training import _check_rooms_agree, labeled_images

    def parts(*paths):
        return [part for p in paths for part in labeled_images(p, every=3, label_by="room")]

    a, b = homes["train-a"], homes["train-b"]
    assert main(["train", str(a), str(b), "--by", "room", "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert f"--by room: {a} and {b} are of different homes" in err
    assert not (tmp_path / "m").exists()
    again = tmp_path / "again"
    shutil.copytree(a, again)
    _check_rooms_agree(parts(a, again))  # one home twice
    # Its plan written again with rounding (a -0.0 among them) is the same home; a vertex
    # moved is another, named against the first plan.
    plan = json.loads((a / "rooms.geojson").read_text())
    for feature in plan["features"]:
        feature["geometry"]["coordinates"] = [[[x - 1e-9, y + 1e-9] for x, y in ring]
                                              for ring in feature["geometry"]["coordinates"]]
    rounded = tmp_path / "rounded"
    shutil.copytree(a, rounded)
    (rounded / "rooms.geojson").write_text(json.dumps(plan))
    moved = tmp_path / "moved"
    shutil.copytree(a, moved)
    plan["features"][0]["geometry"]["coordinates"][0][1][0] += 0.5
    (moved / "rooms.geojson").write_text(json.dumps(plan))
    _check_rooms_agree(parts(a, again, rounded))
    with pytest.raises(PlissInputError, match=rf"--by room: {a} and {moved} are of different "
                                              r"homes \(their rooms.geojson differ\)"):
        _check_rooms_agree(parts(a, again, moved))
    # Without plans, the rooms' categories tell: a's rooms under other categories.
    relabeled = tmp_path / "relabeled"
    shutil.copytree(a, relabeled)
    for folder in (again, relabeled):
        (folder / "rooms.geojson").unlink()
    rows = [r.split(",") for r in (a / "labels.csv").read_text().splitlines()]
    other = {c: f"other-{c}" for _, _, c in rows[1:] if c != "transition"}
    (relabeled / "labels.csv").write_text("\n".join(
        [",".join(rows[0])] + [f"{f},{r},{other.get(c, c)}" for f, r, c in rows[1:]]) + "\n")
    meta = json.loads((relabeled / "sequence.json").read_text())
    (relabeled / "sequence.json").write_text(json.dumps(
        {**meta, "label_names": sorted({*other.values(), "transition"})}))
    _check_rooms_agree(parts(a, again))
    with pytest.raises(PlissInputError, match=r"--by room: room \d+ is '\w+' in .* and "):
        _check_rooms_agree(parts(again, relabeled))
