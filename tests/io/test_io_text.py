"""Every text file PLISS and simworld read: a binary or non-UTF-8 file is named, not a
UnicodeDecodeError traceback; so is a CSV the csv module cannot read."""

from __future__ import annotations

import shutil

import pytest

from pliss.errors import PlissInputError
from pliss.io import Sequence
from pliss.io.images import read_timestamps_csv
from pliss.io.label_csv import read_label_csv
from pliss.io.mapserver import read_map
from pliss.io.run import read_run
from pliss.io.series import read_series
from pliss.io.text import read_text
from pliss.io.tum import read_tum
from pliss.maps.crf import read_adjacency
from pliss.pipeline.bundle import ModelBundle
from simworld.cli import main as simworld
from simworld.floorplans import load_houseexpo, load_r2v
from simworld.scene import load_scene

BINARY = bytes(range(128, 256)) * 4  # no UTF-8 text starts with 0x80
NOT_UTF8 = r"not UTF-8 text: byte 0x80 at offset 0"


def test_read_text_names_the_file_and_the_byte(tmp_path):
    path = tmp_path / "f.txt"
    path.write_bytes(b"ok\n" + BINARY)
    with pytest.raises(PlissInputError, match=r"f.txt: not UTF-8 text: byte 0x80 at offset 3"):
        read_text(path)
    with pytest.raises(PlissInputError, match=r"missing.txt: cannot read \(No such file"):
        read_text(tmp_path / "missing.txt")
    path.write_text("é\n", encoding="utf-8")
    assert read_text(path) == "é\n"


@pytest.mark.parametrize("reader, name", [
    (read_map, "map.yaml"), (read_tum, "poses.tum"), (read_series, "series.csv"),
    (read_timestamps_csv, "times.csv"), (read_label_csv, "labels.csv"),
    (lambda p: read_adjacency(p, ("a", "b")), "adjacency.csv"),
    (load_scene, "scene.yaml"), (load_r2v, "plan.txt"), (load_houseexpo, "plan.json"),
])
def test_a_binary_file_is_named(tmp_path, reader, name):
    path = tmp_path / name
    path.write_bytes(BINARY)
    with pytest.raises(PlissInputError, match=rf"{name}: {NOT_UTF8}"):
        reader(path)


def test_a_csv_field_past_the_csv_modules_limit_is_named(tmp_path):
    path = tmp_path / "times.csv"
    path.write_text("file,t\n" + "x" * 200_000 + ",1\n", encoding="utf-8")
    with pytest.raises(PlissInputError, match=r"times.csv: not a CSV file \(field larger"):
        read_timestamps_csv(path)


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    out = tmp_path_factory.mktemp("seq") / "seq"
    assert simworld(["generate", "--rooms", "3", "--frames", "12", "--no-render",
                     "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("name", ["sequence.json", "poses.csv", "labels.csv"])
def test_a_sequence_file_of_binary_bytes_is_named(sequence, tmp_path, name):
    copy = tmp_path / "copy"
    shutil.copytree(sequence, copy)
    (copy / name).write_bytes(BINARY)
    with pytest.raises(PlissInputError, match=rf"{name}: {NOT_UTF8}"):
        seq = Sequence(copy)
        seq.poses, seq.categories  # noqa: B018 (read when asked)
    (copy / name).write_bytes(b"\x00" * 64 if name != "sequence.json" else b"{}")
    with pytest.raises(PlissInputError, match=name):
        seq = Sequence(copy)
        seq.poses, seq.categories  # noqa: B018


@pytest.mark.parametrize("name", ["run.json", "frames.jsonl"])
def test_a_run_file_of_binary_bytes_is_named(tmp_path, name):
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_text('{"format": "pliss-run", "version": 1, "label_names": []}')
    (run / "frames.jsonl").write_text("")
    (run / name).write_bytes(BINARY)
    with pytest.raises(PlissInputError, match=rf"{name}: {NOT_UTF8}"):
        read_run(run)


def test_a_model_description_of_binary_bytes_is_named(tmp_path):
    (tmp_path / "model.json").write_bytes(BINARY)
    with pytest.raises(PlissInputError, match=rf"model.json: {NOT_UTF8}"):
        ModelBundle.load(tmp_path)
    with pytest.raises(PlissInputError, match=r"not a model folder: model\.json is missing"):
        ModelBundle.load(tmp_path / "nothing")
