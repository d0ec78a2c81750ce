"""The Sequence folder and map_server maps: round trips, streaming writes, map semantics."""

from __future__ import annotations

import dataclasses
import json

import cv2
import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry, OccupancyMap, read_map, write_map
from pliss.io.sequence import (
    CameraInfo,
    FeatureMap,
    LaserInfo,
    Mount,
    Sequence,
    SequenceWriter,
)


def _grid():
    occupancy = np.full((4, 5), -1.0)
    occupancy[0] = 0.0
    occupancy[1, :2] = 1.0
    return OccupancyMap(occupancy=occupancy, resolution=0.05, origin=(-1.0, 2.0, 0.0))


def test_sequence_round_trip_of_every_file(tmp_path):
    rng = np.random.default_rng(3)
    times = np.array([0.0, 0.1, 0.2])
    poses = rng.normal(size=(3, 3))
    laser = LaserInfo(angle_min=-1.0, angle_increment=0.5, n_beams=5, range_min=0.1,
                      range_max=8.0, mount=Mount(x=0.1, z=0.3))
    camera = CameraInfo(width=8, height=6, hfov=1.2, mount=Mount(z=1.0, pitch=0.1))
    ranges = rng.uniform(0.2, 7.0, (3, 5))
    ranges[1, 2] = np.inf
    images = rng.integers(0, 256, (3, 6, 8, 3), dtype=np.uint8)
    features = FeatureMap(rng.normal(size=(4, 3)), np.array([0, 2, 3, 4]), np.array([0, 1, 2, 3]))
    with SequenceWriter(tmp_path / "s", n_frames=3, frame_rate=10.0, camera=camera,
                        label_names=["kitchen", "hall"]) as writer:
        writer.write_poses(times, poses)
        writer.write_labels(np.array([0, 0, 1]), ["kitchen", "kitchen", "hall"])
        writer.write_scans(ranges, laser)
        writer.write_map(_grid())
        writer.write_rooms([{"id": 0, "category": "kitchen",
                             "polygon": np.array([[0, 0], [1, 0], [1, 1]])}])
        writer.write_label_grid(np.array([[0, -1], [1, 1]]), ["kitchen", "hall"],
                                GridGeometry((2, 2), 0.5, (0.0, 0.0)))
        writer.write_features(features)
        writer.write_viewed(np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]]), np.array([0, 1]))
        for k in range(3):
            writer.write_frame(k, images[k])
    seq = Sequence(tmp_path / "s")
    assert seq.n_frames == 3 and seq.frame_rate == 10.0
    assert np.array_equal(seq.times, times) and np.array_equal(seq.poses, poses)
    assert seq.categories.tolist() == ["kitchen", "kitchen", "hall"]
    assert seq.changepoints().tolist() == [2]
    assert np.array_equal(seq.scans, ranges) and seq.laser == laser and seq.camera == camera
    assert np.array_equal(seq.occupancy_map.occupancy, _grid().occupancy)
    assert seq.rooms[0]["polygon"].shape == (3, 2)
    assert seq.label_grid.labels.tolist() == [[0, -1], [1, 1]]
    assert np.array_equal(seq.features.visible(0), [0, 1])
    assert seq.viewed[0].shape == (3, 2)
    for k in range(3):
        assert np.array_equal(seq.read_frame(k), images[k])
    assert np.array_equal(seq.read_frame(np.int64(2)), images[2])
    # An index outside the frames said so (it read as a missing file, or a format error).
    for frame in (3, -1, 1.5, True):
        with pytest.raises(PlissInputError, match=rf"frame: expected an index in \[0, 3\), "
                                                  rf"got {frame!r}"):
            seq.read_frame(frame)


def test_streaming_writer_sets_the_count_last_and_reorders(tmp_path):
    images = [np.full((4, 4, 3), 10 * k, np.uint8) for k in range(4)]
    with SequenceWriter(tmp_path / "s", n_frames=None, frame_rate=0.0) as writer:
        for k, image in enumerate(images):
            writer.write_frame(k, image)
        with pytest.raises(PlissInputError, match="set_n_frames"):
            writer.write_poses(np.zeros(4), np.zeros((4, 3)))
        writer.reorder_frames(np.array([3, 1, 0]))  # frame 2 dropped
        writer.set_n_frames(3, frame_rate=5.0)
        writer.set_camera(CameraInfo(width=4, height=4, hfov=1.0))
        writer.write_poses(np.arange(3.0), np.zeros((3, 3)))
    seq = Sequence(tmp_path / "s")
    assert seq.n_frames == 3 and seq.frame_rate == 5.0 and seq.camera.width == 4
    assert [seq.read_frame(k)[0, 0, 0] for k in range(3)] == [30, 10, 0]
    assert sorted(p.name for p in (tmp_path / "s" / "frames").iterdir()) == [
        "000000.png", "000001.png", "000002.png"]


def test_streaming_writer_without_a_count_leaves_nothing(tmp_path):
    with pytest.raises(PlissInputError, match="set_n_frames was never called"):
        with SequenceWriter(tmp_path / "s", n_frames=None, frame_rate=0.0) as writer:
            writer.write_frame(0, np.zeros((2, 2, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []


def test_wrong_length_is_refused(tmp_path):
    with pytest.raises(PlissInputError, match="expected 3 frames, got 2"):
        with SequenceWriter(tmp_path / "s", n_frames=3, frame_rate=1.0) as writer:
            writer.write_poses(np.zeros(2), np.zeros((2, 3)))
    assert not (tmp_path / "s").exists()


def _map_files(tmp_path, pixels, **fields):
    cv2.imwrite(str(tmp_path / "m.pgm"), np.asarray(pixels, np.uint8))
    meta = {"image": "m.pgm", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], **fields}
    lines = [f"{k}: {v}" for k, v in meta.items()]
    (tmp_path / "m.yaml").write_text("\n".join(lines) + "\n")
    return tmp_path / "m.yaml"


def test_map_server_trinary_semantics(tmp_path):
    # occ = (255 - p) / 255: 0 -> 1.0 occupied, 254 -> 0.004 free, 205 -> 0.196 unknown
    pixels = [[0, 254, 205], [100, 200, 255]]
    grid = read_map(_map_files(tmp_path, pixels, occupied_thresh=0.65, free_thresh=0.196))
    # row 0 on disk is the top (highest y): map order flips it
    # 100 -> 0.61 and 200 -> 0.22 lie between the thresholds: unknown
    assert grid.occupancy.tolist() == [[-1.0, -1.0, 0.0], [1.0, 0.0, -1.0]]
    assert grid.occupied.tolist() == [[False, False, False], [True, False, False]]


def test_map_server_negate_and_scale_and_raw(tmp_path):
    negated = read_map(_map_files(tmp_path, [[0, 255, 128]], negate=1))
    assert negated.occupancy.tolist() == [[0.0, 1.0, -1.0]]
    scale = read_map(_map_files(tmp_path, [[0, 255, 128, 51]], mode="scale"))
    np.testing.assert_allclose(scale.occupancy, [[1.0, 0.0, -1.0, 0.8]])
    raw = read_map(_map_files(tmp_path, [[0, 65, 100, 101]], mode="raw"))
    np.testing.assert_allclose(raw.occupancy, [[0.0, 0.65, 1.0, -1.0]])


@pytest.mark.parametrize("fields", [{}, {"negate": 1}, {"mode": "scale"},
                                    {"mode": "scale", "negate": 1}, {"mode": "raw"},
                                    {"occupied_thresh": 0.5, "free_thresh": 0.3}])
def test_every_grey_reads_as_map_server_s_rule_and_a_colour_image_as_its_grey(tmp_path, fields):
    # The greys are looked up in a table of the rule's values; a colour map goes through
    # the rule itself: the two agree on every grey.
    pixels = np.arange(256, dtype=np.uint8).reshape(16, 16)
    grey = read_map(_map_files(tmp_path, pixels, **fields))
    cv2.imwrite(str(tmp_path / "m.png"), np.repeat(pixels[..., None], 3, axis=2))
    meta = (tmp_path / "m.yaml").read_text().replace("m.pgm", "m.png")
    (tmp_path / "m.yaml").write_text(meta)
    colour = read_map(tmp_path / "m.yaml")
    np.testing.assert_array_equal(grey.occupancy, colour.occupancy)
    mode, negate = fields.get("mode", "trinary"), fields.get("negate", 0)
    occ = (pixels[::-1] / 255.0) if negate else 1.0 - pixels[::-1] / 255.0
    high, low = fields.get("occupied_thresh", 0.65), fields.get("free_thresh", 0.196)
    if mode == "raw":
        expected = np.where(pixels[::-1] > 100, -1.0, pixels[::-1] / 100.0)
    elif mode == "scale":
        expected = np.where((occ > high) | (occ < low), occ, -1.0)
    else:
        expected = np.where(occ > high, 1.0, np.where(occ < low, 0.0, -1.0))
    np.testing.assert_array_equal(grey.occupancy, expected)


def test_map_round_trip_keeps_the_partition(tmp_path):
    grid = _grid()
    write_map(tmp_path / "map.yaml", grid)
    back = read_map(tmp_path / "map.yaml")
    assert np.array_equal(back.occupied, grid.occupied) and np.array_equal(back.free, grid.free)
    assert back.geometry == grid.geometry
    # Thresholds that leave map_server's 205 outside them: unknown cells stay unknown, and a
    # known cell between the thresholds (a trinary map has no such cell) is written unknown.
    cells = np.array([[1.0, 0.0, -1.0, 0.5]])
    for free, occupied in ((0.25, 0.65), (0.05, 0.15), (0.196, 0.65), (0.003, 0.65),
                           (0.197, 0.2)):
        wide = dataclasses.replace(grid, occupancy=cells, free_thresh=free,
                                   occupied_thresh=occupied)
        write_map(tmp_path / "wide.yaml", wide)
        back = read_map(tmp_path / "wide.yaml")
        assert np.array_equal(back.occupied, wide.occupied)
        assert np.array_equal(back.free, wide.free)
        assert np.array_equal(back.unknown, ~(wide.occupied | wide.free))
        assert back.unknown[0, 2] and back.free[0, 1]
    for free, occupied in ((0.7, 0.3), (0.5, 0.5), (0.197, 0.198)):  # no grey between them
        bad = dataclasses.replace(grid, free_thresh=free, occupied_thresh=occupied)
        with pytest.raises(PlissInputError, match="expected thresholds with a grey level"):
            write_map(tmp_path / "bad.yaml", bad)


@pytest.mark.parametrize(("fields", "match"), [
    ({"image": "missing.pgm"}, "field 'image'"),
    ({"image": "m.yaml"}, "field 'image'"),
    ({"origin": [0.0, 0.0, 0.5]}, "rotated map"),
    ({"resolution": -1}, "field 'resolution'"),
    ({"mode": "fancy"}, "field 'mode'"),
    ({"mode": "[trinary"}, r"cannot read map YAML at line \d+, column \d+: expected ',' or ']', "
                           r"but got '<stream end>'$"),
    # These raised a bare ValueError / TypeError from float() or int().
    ({"origin": ["left", 0.0, 0.0]}, r"field 'origin': expected \[x, y, yaw\] in metres and "
                                     r"radians, got \['left', 0.0, 0.0\]"),
    ({"origin": [0.0, None, 0.0]}, r"field 'origin'"),
    ({"resolution": "fine"}, r"field 'resolution': expected a number, got 'fine'"),
    ({"resolution": True}, r"field 'resolution': expected a number, got True"),
    ({"negate": "maybe"}, r"field 'negate': expected 0 or 1, got 'maybe'"),
    ({"occupied_thresh": "high"}, r"field 'occupied_thresh': expected a number, got 'high'"),
    ({"free_thresh": ".nan"}, r"field 'free_thresh': expected a number, got nan"),
])
def test_yaml_that_does_not_match_its_image_or_format(tmp_path, fields, match):
    with pytest.raises(PlissInputError, match=match):
        read_map(_map_files(tmp_path, [[0, 254]], **fields))


@pytest.mark.parametrize(("meta", "match"), [
    ([1, 2], r"field 'format': expected 'pliss-sequence', got \[1, 2\]"),
    ({"version": 1}, r"missing field 'n_frames'"),
    ({"version": 1, "n_frames": "sixty"}, r"field 'n_frames': expected an integer, got 'sixty'"),
    ({"version": 1, "n_frames": -5}, r"field 'n_frames': expected an integer >= 0, got -5"),
    ({"version": "one", "n_frames": 3},
     r"field 'version': this reader knows versions 1 to 1, got 'one'"),
    ({"version": 1, "n_frames": 3, "frame_rate": "fast"},
     r"field 'frame_rate': expected a finite number, got 'fast'"),
    ({"version": 1, "n_frames": 3, "label_names": "kitchen"},
     r"field 'label_names': expected a list of names, got 'kitchen'"),
    ({"version": 1, "n_frames": 3, "camera": {"width": 160, "height": 120}},
     r"missing field 'camera.hfov'"),
    ({"version": 1, "n_frames": 3, "camera": {"width": 160, "height": 120, "hfov": 1.0,
                                              "mount": {"z": "high"}}},
     r"field 'camera.mount.z': expected a finite number, got 'high'"),
    ({"version": 1, "n_frames": 3, "camera": {"width": 160, "height": 120, "hfov": 1.0,
                                              "mount": {"roll": 0.1}}},
     r"field 'camera.mount': expected an object of x, y, z, yaw, pitch"),
    ({"version": 1, "n_frames": 3, "laser": "sick"},
     r"field 'laser': expected an object, got 'sick'"),
    ({"version": 1, "n_frames": 3, "laser": {"angle_min": -1.5, "angle_increment": 0.01,
                                             "n_beams": "many", "range_min": 0.1,
                                             "range_max": 8}},
     r"field 'laser.n_beams': expected an integer, got 'many'"),
    ({"version": 1, "n_frames": 3, "laser": {"angle_min": -1.5, "angle_increment": 0.01,
                                             "n_beams": 0, "range_min": 0.1, "range_max": 8}},
     r"field 'laser.n_beams': expected at least 1 beam, got 0"),
])
def test_malformed_sequence_json_names_the_field(tmp_path, meta, match):
    if isinstance(meta, dict):
        meta = {"format": "pliss-sequence", **meta}
    (tmp_path / "sequence.json").write_text(json.dumps(meta))
    with pytest.raises(PlissInputError, match=match) as err:
        sequence = Sequence(tmp_path)
        sequence.camera, sequence.laser  # noqa: B018 (the blocks are read on first use)
    assert "sequence.json" in str(err.value)


@pytest.mark.parametrize(("ranges", "match"), [
    (np.ones((5, 4)), r"expected \(3, 4\) numbers .*got \(5, 4\) of float64"),
    (np.ones((3, 9)), r"got \(3, 9\)"),
    (np.ones(12), r"got \(12,\)"),
    (np.full((3, 4), "far"), r"got \(3, 4\) of <U3"),
])
def test_scans_that_do_not_match_the_laser_are_named(tmp_path, ranges, match):
    laser = {"angle_min": -1.5, "angle_increment": 1.0, "n_beams": 4, "range_min": 0.1,
             "range_max": 8.0}
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 3, "laser": laser}))
    np.savez(tmp_path / "scans.npz", ranges=ranges)
    with pytest.raises(PlissInputError, match=r"scans.npz: array .ranges.: .*" + match):
        Sequence(tmp_path).scans  # noqa: B018
    np.savez(tmp_path / "scans.npz", ranges=np.ones((3, 4), np.float32))
    assert Sequence(tmp_path).scans.dtype == np.float32  # as written


def test_a_category_outside_label_names_is_named(tmp_path):
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 2,
         "label_names": ["kitchen", "transition"]}))
    (tmp_path / "labels.csv").write_text("frame,room_id,category\n0,0,kitchen\n1,0,bathroom\n")
    with pytest.raises(PlissInputError, match=r"labels\.csv: line 3, column 'category': "
                                              r"'bathroom' is not one of sequence\.json's "
                                              r"label_names \['kitchen', 'transition'\]"):
        Sequence(tmp_path).categories  # noqa: B018


def test_an_empty_category_is_named_and_a_byte_order_mark_is_read(tmp_path):
    # An empty category was read as a category of no name (pliss eval listed '' among the
    # untrained categories); a spreadsheet's byte-order mark made 'frame' a missing column.
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 3}))
    (tmp_path / "labels.csv").write_text("frame,room_id,category\n0,0,kitchen\n1,0,\n2,0, \n")
    with pytest.raises(PlissInputError, match=r"labels\.csv: line 3, column 'category': "
                                              r"expected a category \(transition in doorways\), "
                                              r"got '' \(2 such row\(s\)\)"):
        Sequence(tmp_path).categories  # noqa: B018
    (tmp_path / "labels.csv").write_text("\ufeffframe,room_id,category\n0,0,a\n1,0,a\n2,0,b\n",
                                         encoding="utf-8")
    assert (tmp_path / "labels.csv").read_bytes()[:3] == b"\xef\xbb\xbf"
    assert Sequence(tmp_path).categories.tolist() == ["a", "a", "b"]


@pytest.mark.parametrize("name, header, rows, match", [
    ("labels.csv", "frame,room_id,category", ["0,0,kitchen", "2,0,kitchen", "1,0,kitchen"],
     r"line 3, column 'frame': expected frame 1 \(one row per frame, in order\), got '2'"),
    ("poses.csv", "frame,t,x,y,yaw", ["0,0.0,0,0,0", "one,0.1,0,0,0", "2,0.2,0,0,0"],
     r"line 3, column 'frame': expected an integer, got 'one'"),
])
def test_rows_out_of_frame_order_are_named(tmp_path, name, header, rows, match):
    # Row k is frame k; a shuffled or gapped file would label the wrong frames.
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 3}))
    (tmp_path / name).write_text("\n".join([header, *rows]) + "\n")
    sequence = Sequence(tmp_path)
    with pytest.raises(PlissInputError, match=rf"{name.replace('.', '[.]')}: {match}"):
        getattr(sequence, "categories" if name == "labels.csv" else "poses")


def test_an_infinite_pose_is_refused_where_nan_means_no_pose(tmp_path):
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 2}))
    (tmp_path / "poses.csv").write_text("frame,t,x,y,yaw\n0,0.0,nan,nan,nan\n1,0.1,1.0,inf,0\n")
    with pytest.raises(PlissInputError, match=r"poses\.csv: line 3, column 'y': expected a "
                                              r"finite pose or nan \(no pose\), got inf"):
        Sequence(tmp_path).poses  # noqa: B018


def test_times_that_go_back_are_refused_naming_the_row(tmp_path):
    (tmp_path / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 3}))
    (tmp_path / "poses.csv").write_text("frame,t,x,y,yaw\n0,0.0,0,0,0\n1,0.5,0,0,0\n"
                                        "2,0.2,0,0,0\n")
    with pytest.raises(PlissInputError, match=r"poses\.csv: line 4, column 't': 0\.2 s goes back "
                                              r"from the row before's 0\.5 s"):
        Sequence(tmp_path).times  # noqa: B018
    # Equal times (two frames of one instant) are kept.
    (tmp_path / "poses.csv").write_text("frame,t,x,y,yaw\n0,0.0,0,0,0\n1,0.5,0,0,0\n"
                                        "2,0.5,0,0,0\n")
    assert Sequence(tmp_path).times.tolist() == [0.0, 0.5, 0.5]


def test_frames_of_another_size_are_named_without_a_camera_block(tmp_path):
    # A Sequence's frames come from one camera; without a camera block frames of two sizes
    # were read as they came (histograms of unequal totals, one hfov for both).
    with SequenceWriter(tmp_path / "s", n_frames=3, frame_rate=1.0) as writer:
        for k, shape in enumerate([(6, 8, 3), (6, 8, 3), (4, 8, 3)]):
            writer.write_frame(k, np.full(shape, 40 * k, np.uint8))
    sequence = Sequence(tmp_path / "s")
    assert sequence.camera is None
    assert sequence.read_frame(1).shape == (6, 8, 3) and sequence.read_frame(0).shape == (6, 8, 3)
    with pytest.raises(PlissInputError, match=r"000002\.png: expected a 8x6 frame \(as frame 0: "
                                              r"a Sequence's frames come from one camera\), "
                                              r"got 8x4"):
        sequence.read_frame(2)
    # Frame 0 sets the size whatever is read first (an unsupervised run samples its prior).
    sequence = Sequence(tmp_path / "s")
    with pytest.raises(PlissInputError, match=r"000002\.png: expected a 8x6 frame \(as frame 0"):
        sequence.read_frame(2)
    assert sequence.read_frame(1).shape == (6, 8, 3)


def test_the_digest_is_the_recordings_not_its_layout_or_its_mended_blocks(tmp_path):
    # A RUN records the digest: re-indenting sequence.json, adding the camera block a map
    # needs or mending label names keeps it; another source, frame count or home does not.
    meta = {"format": "pliss-sequence", "version": 1, "n_frames": 3, "frame_rate": 10.0,
            "source": {"path": "hall.bag"}}

    def digest(**fields):
        (tmp_path / "sequence.json").write_text(json.dumps({**meta, **fields}, indent=4))
        return Sequence(tmp_path).digest

    first = digest()
    assert len(first) == 16 and int(first, 16) >= 0
    (tmp_path / "sequence.json").write_text(json.dumps(dict(reversed(meta.items()))) + "\r\n")
    assert Sequence(tmp_path).digest == first
    assert digest(camera={"width": 8, "height": 6, "hfov": 1.0}, label_names=["hall"]) == first
    assert digest(n_frames=4) != first
    assert digest(source={"path": "kitchen.bag"}) != first
    assert digest(home={"name": "another"}) != first
