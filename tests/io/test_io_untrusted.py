"""Files from elsewhere (a downloaded dataset, a colleague's RUN): a bad one is one error."""

from __future__ import annotations

import json

import pytest

from pliss.errors import PlissInputError
from pliss.io import Sequence
from pliss.io.run import RunWriter, read_run


def _run(path):
    with RunWriter(path, label_names=["a"]) as run:
        run.write({"frame": 0, "label": "a", "distribution": {"a": 1.0}})
    return path


@pytest.mark.parametrize("document", ["[" * 200_000 + "]" * 200_000,
                                      '{"format": "pliss-run", "version": 1' + "0" * 5000 + "}"],
                         ids=["nested", "long-integer"])
def test_json_nested_past_the_stack_or_with_a_huge_integer_is_a_named_error(tmp_path, document):
    path = _run(tmp_path / "run")
    (path / "run.json").write_text(document)
    with pytest.raises(PlissInputError, match=r"run\.json: not a RUN folder"):
        read_run(path)
    sequence = tmp_path / "seq"
    sequence.mkdir()
    (sequence / "sequence.json").write_text(document)
    with pytest.raises(PlissInputError, match=r"sequence\.json"):
        Sequence(sequence)
    (path / "run.json").write_text(json.dumps({"format": "pliss-run", "version": 1,
                                               "label_names": ["a"], "complete": False}))
    (path / "frames.jsonl").write_text(document + "\n" + document + "\n")
    with pytest.raises(PlissInputError, match="line 1: not valid JSON"):
        read_run(path)


def test_a_yaml_alias_bomb_is_refused_without_being_written_out(tmp_path):
    # Ten aliases a level, 10^7 items from a few hundred bytes (two levels more would make
    # their full repr exhaust the memory: the message must not hold it).
    from pliss.io.mapserver import read_map

    levels = ["a0: &a0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]"]
    levels += [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]" for k in range(1, 7)]
    (tmp_path / "map.yaml").write_text("\n".join(levels) + "\nimage: m.pgm\nresolution: 0.05\n"
                                       "origin: *a6\n")
    with pytest.raises(PlissInputError, match=r"field 'origin': expected \[x, y, yaw\]") as info:
        read_map(tmp_path / "map.yaml")
    assert len(str(info.value)) < 400


BAD_NAMES = {"escape": "\x1b[2Jliving_room", "nul": "a\x00b", "newline": "a\n## heading",
             "direction": "a\u202eb", "long": "W" * 20_000}


@pytest.mark.parametrize("bad", BAD_NAMES.values(), ids=BAD_NAMES.keys())
def test_a_name_with_a_control_character_or_of_a_page_is_refused_where_it_is_read(tmp_path,
                                                                                  bad):
    import numpy as np

    from pliss.io import SequenceWriter
    from pliss.places import PlaceModels, fit_place_models

    path = _run(tmp_path / "run")
    meta = json.loads((path / "run.json").read_text())
    (path / "run.json").write_text(json.dumps({**meta, "label_names": ["a", bad]}))
    with pytest.raises(PlissInputError, match=r"run\.json: field 'label_names': (the name|a "
                                              r"name of)"):
        read_run(path)
    with pytest.raises(PlissInputError, match="label_names"):
        SequenceWriter(tmp_path / "seq", n_frames=1, frame_rate=1.0, label_names=[bad])
    with SequenceWriter(tmp_path / "seq", n_frames=1, frame_rate=1.0) as writer:
        writer.write_poses(np.zeros(1), np.zeros((1, 3)))
        with pytest.raises(PlissInputError, match="categories"):
            writer.write_labels(np.zeros(1, int), [bad])
        writer.write_labels(np.zeros(1, int), ["kitchen"])
    sequence = tmp_path / "seq"
    (sequence / "labels.csv").write_text(f'frame,room_id,category\n0,0,"{bad}"\n')
    with pytest.raises(PlissInputError, match=r"labels\.csv: column 'category'"):
        _ = Sequence(sequence).categories
    meta = json.loads((sequence / "sequence.json").read_text())
    (sequence / "sequence.json").write_text(json.dumps({**meta, "label_names": [bad]}))
    with pytest.raises(PlissInputError, match=r"sequence\.json: field 'label_names'"):
        Sequence(sequence)
    rng = np.random.default_rng(0)
    fitted = fit_place_models(rng.integers(0, 9, (20, 6)), np.repeat(["a", "b"], 10), rng=0)
    fitted.save(tmp_path / "places.npz")
    with np.load(tmp_path / "places.npz") as data:
        fields = {**data, "names": np.array(["a", bad])}
    np.savez(tmp_path / "places.npz", **fields)
    with pytest.raises(PlissInputError, match=r"places\.npz: field 'names'"):
        PlaceModels.load(tmp_path / "places.npz")


def test_names_in_any_script_are_taken():
    from pliss.validation import check_label_names

    names = ("küche", "办公室", "salle de bain", "غرفة", "a | b", "x" * 200)
    assert check_label_names(names, "names") == names


@pytest.mark.parametrize("camera", [True, False], ids=["camera-block", "first-frame"])
def test_a_frame_declaring_a_huge_size_is_refused_before_it_is_decoded(tmp_path, monkeypatch,
                                                                      camera):
    import struct
    import zlib

    import numpy as np

    import pliss.io.sequence as module
    from pliss.io import CameraInfo, SequenceWriter

    with SequenceWriter(tmp_path / "seq", n_frames=2, frame_rate=1.0,
                        **({"camera": CameraInfo(width=8, height=6, hfov=1.0)} if camera
                           else {})) as writer:
        writer.write_poses(np.arange(2.0), np.zeros((2, 3)))
        for k in range(2):
            writer.write_frame(k, np.zeros((6, 8, 3), np.uint8))
    header = struct.pack(">IIBBBBB", 20_000, 20_000, 8, 2, 0, 0, 0)  # a 1.2 GB RGB image
    chunk = b"IHDR" + header
    (tmp_path / "seq" / "frames" / "000001.png").write_bytes(
        b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk
        + struct.pack(">I", zlib.crc32(chunk)))
    sequence = Sequence(tmp_path / "seq")
    assert sequence.read_frame(0).shape == (6, 8, 3)
    monkeypatch.setattr(module, "read_image_file", lambda path: pytest.fail("decoded"))
    with pytest.raises(PlissInputError, match=r"000001\.png: (expected a 8x6 frame .*got "
                                              r"20000x20000|a frame of 20000x20000 pixels)"):
        sequence.read_frame(1)
    if not camera:  # the first frame read, too, when nothing gives the size
        first = Sequence(tmp_path / "seq")
        (tmp_path / "seq" / "frames" / "000000.png").write_bytes(
            (tmp_path / "seq" / "frames" / "000001.png").read_bytes())
        with pytest.raises(PlissInputError, match=r"000000\.png: a frame of 20000x20000 "
                                                  r"pixels; expected at most 100 megapixels"):
            first.read_frame(0)


def test_a_sequence_claiming_more_frames_than_it_holds_is_refused_before_any_work(tmp_path):
    import numpy as np

    from pliss.features.extract import ImageSource
    from pliss.io import SequenceWriter

    with SequenceWriter(tmp_path / "seq", n_frames=2, frame_rate=1.0) as writer:
        writer.write_poses(np.arange(2.0), np.zeros((2, 3)))
        for k in range(2):
            writer.write_frame(k, np.zeros((6, 8, 3), np.uint8))
    source = ImageSource(tmp_path / "seq")
    assert len(source) == 2 and [p.name for p in source.files] == ["000000.png", "000001.png"]
    assert source.files[-1].name == "000001.png" and len(source.files[:5]) == 2
    meta = json.loads((tmp_path / "seq" / "sequence.json").read_text())
    (tmp_path / "seq" / "sequence.json").write_text(json.dumps({**meta, "n_frames": 10**12}))
    with pytest.raises(PlissInputError, match=r"n_frames is 1000000000000, and frames/ has no "
                                              r"frame 999999999999"):
        ImageSource(tmp_path / "seq")


def test_an_npz_declaring_a_huge_array_is_a_named_error(tmp_path):
    import io
    import zipfile

    import numpy as np

    from pliss.io.npz import load_npz

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (10**15, 3)})  # past any address space
    with zipfile.ZipFile(tmp_path / "posterior.npz", "w") as archive:
        archive.writestr("triplets.npy", header.getvalue() + b"\0" * 64)
    with pytest.raises(PlissInputError, match=r"posterior\.npz: cannot read a posterior: an "
                                              r"array in it is larger than this machine's memory"):
        load_npz(tmp_path / "posterior.npz", ("triplets",), content="a posterior")


def test_a_row_without_a_category_or_a_label_that_is_no_name_is_named_as_before(tmp_path):
    import numpy as np

    from pliss.io import SequenceWriter

    with SequenceWriter(tmp_path / "seq", n_frames=2, frame_rate=1.0) as writer:
        writer.write_poses(np.arange(2.0), np.zeros((2, 3)))
    (tmp_path / "seq" / "labels.csv").write_text("frame,room_id,category\n0,0,kitchen\n1,0\n")
    with pytest.raises(PlissInputError, match="line 3, column 'category': expected a category"):
        _ = Sequence(tmp_path / "seq").categories
    path = _run(tmp_path / "run")
    meta = json.loads((path / "run.json").read_text())
    (path / "run.json").write_text(json.dumps({**meta, "complete": False}))
    (path / "frames.jsonl").write_text(json.dumps(
        {"frame": 0, "label": ["a"], "distribution": {"a": 1.0}}) + "\n")
    with pytest.raises(PlissInputError, match=r"label \['a'\] is not in run\.json"):
        read_run(path)


def test_a_model_is_refused_a_name_before_training_not_when_it_is_read_back(tmp_path):
    import numpy as np

    from pliss.pipeline.training import labeled_images
    from pliss.places import fit_place_models

    rng = np.random.default_rng(0)
    with pytest.raises(PlissInputError, match=r"labels: a name of 230 characters"):
        fit_place_models(rng.integers(0, 9, (20, 6)), np.repeat(["a", "b" * 230], 10), rng=0)
    (tmp_path / "images" / ("k" * 230)).mkdir(parents=True)
    with pytest.raises(PlissInputError, match=r"images: category folders: a name of 230"):
        labeled_images(tmp_path / "images")


@pytest.mark.parametrize("resume", [False, True])
def test_a_run_json_that_is_no_object_is_named_when_a_run_would_continue_it(tmp_path, resume):
    from pliss.pipeline.online import _existing_run

    path = _run(tmp_path / "run")
    (path / "run.json").write_text("[1]")
    with pytest.raises(PlissInputError, match=r"run\.json: field 'format': expected "
                                              r"'pliss-run', got \[1\]"):
        _existing_run(path, {}, resume=resume, overwrite=False, digest="x")
