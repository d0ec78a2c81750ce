"""``pliss import`` on damaged recordings: each is an error naming the file, line or field,
or a note in the import report; nothing is left behind."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from io_recording_makers import sample_image
from test_io_carmen import flaser, odom, write_log

from pliss.cli import main
from pliss.errors import PlissInputError
from pliss.io.carmen import CarmenRecording
from pliss.io.images import ImageFolderRecording, read_timestamps_csv
from pliss.io.importer import import_recording
from pliss.io.label_csv import read_label_csv
from pliss.io.sequence import Sequence
from pliss.io.tum import read_tum


def _folder(tmp_path, n=4, sizes=None):
    folder = tmp_path / "images"
    folder.mkdir(parents=True)
    for k in range(n):
        image = sample_image(k)
        if sizes is not None and sizes[k] != image.shape[:2]:
            image = cv2.resize(image, sizes[k][::-1])
        cv2.imwrite(str(folder / f"img_{k}.png"), image)
    return folder


@pytest.mark.parametrize("text, message", [
    ("file,t\nimg_0.png,0.1\nimg_1.png\n", r"line 3: expected 2 fields \(file,t\)"),
    ("file,t\nimg_0.png,0.1,9\n", r"line 2: expected 2 fields"),
    ("file,t\nimg_0.png,nan\n", r"line 2, column 't': expected finite seconds, got 'nan'"),
    ("file,t\nimg_0.png,inf\n", r"line 2, column 't': expected finite seconds"),
    ("file,t\nimg_0.png,0.1\n\nimg_0.png,0.2\n", r"line 4: 'img_0.png' has another time on "
                                                  r"line 2"),
])
def test_timestamp_rows_are_checked(tmp_path, text, message):
    path = tmp_path / "ts.csv"
    path.write_text(text)
    with pytest.raises(PlissInputError, match=r"ts.csv: " + message):
        read_timestamps_csv(path)


@pytest.mark.parametrize("text, message", [
    ("file,category\nimg_0.png\n", r"line 2: expected 2 fields"),
    # A field too many raised TypeError while the message was built.
    ("file,category\nimg_0.png,kitchen,extra\n", r"line 2: expected 2 fields \(file,category\)"),
    ("file,category\nimg_0.png,kitchen\n\nimg_0.png,hall\n",
     r"line 4: file 'img_0.png' is labeled otherwise on line 2"),
    ("t,category\n2.5,kitchen\n2.50,hall\n", r"line 3: t '2.5' is labeled otherwise on line 2"),
    ("file,category\nimg_0.png,\n", r"line 2, column 'category': expected a category"),
    ("file,room_id,category\nimg_0.png,-7,kitchen\n",
     r"line 2, column 'room_id': expected an integer >= 0 \(-1 outside every room\), "
     r"got '-7'"),
    ("file,room_id,category\nimg_0.png,one,kitchen\n",
     r"line 2, column 'room_id': expected an integer >= 0 .*got 'one'"),
    ("file,room_id,category\nimg_0.png,1,kitchen\nimg_1.png,1,hall\n",
     r"line 3: room 1 is 'hall' here and 'kitchen' before"),
    ("t,category\nnan,kitchen\n", r"line 2, column 't': expected finite seconds"),
])
def test_label_rows_are_checked(tmp_path, text, message):
    path = tmp_path / "labels.csv"
    path.write_text(text)
    with pytest.raises(PlissInputError, match=r"labels.csv: " + message):
        read_label_csv(path)


def test_a_sequence_s_own_labels_read_back(tmp_path):
    """A Sequence's labels.csv imports as it is: doorway frames are `transition` in the room
    they are in, and -1 is outside every room."""
    path = tmp_path / "labels.csv"
    path.write_text("frame,room_id,category\n0,3,kitchen\n1,3,transition\n2,1,transition\n"
                    "3,1,hall\n4,-1,transition\n5,3,kitchen\n")
    key, labels = read_label_csv(path)
    assert key == "frame"
    assert labels == {"0": (3, "kitchen"), "1": (3, "transition"), "2": (1, "transition"),
                      "3": (1, "hall"), "4": (-1, "transition"), "5": (3, "kitchen")}
    path.write_text("frame,room_id,category\n0,3,kitchen\n1,3,transition\n2,3,hall\n")
    with pytest.raises(PlissInputError, match="line 4: room 3 is 'hall' here and 'kitchen'"):
        read_label_csv(path)


def test_unused_label_and_timestamp_rows_are_noted(tmp_path):
    folder = _folder(tmp_path)
    (tmp_path / "ts.csv").write_text("file,t\n" + "".join(f"img_{k}.png,{k / 4}\n"
                                                          for k in range(4)) + "gone.png,9\n")
    (tmp_path / "labels.csv").write_text("frame,category\n" + "".join(
        f"{k},kitchen\n" for k in range(6)))
    summary = import_recording(ImageFolderRecording(folder, timestamps=tmp_path / "ts.csv"),
                               tmp_path / "seq", labels=tmp_path / "labels.csv")
    notes = " ".join(summary.notes)
    assert "1 timestamp row(s) name no image of the folder, first ['gone.png']" in notes
    assert "2 of the 6 label rows match no imported frame" in notes
    assert Sequence(tmp_path / "seq").meta["source"]["notes"] == list(summary.notes)


def test_frames_of_another_size_or_one_time_are_refused(tmp_path):
    folder = _folder(tmp_path, sizes=[(48, 64), (48, 64), (80, 100), (48, 64)])
    with pytest.raises(PlissInputError, match=r"image 'img_2.png' is 100x80, the first 64x48"):
        import_recording(ImageFolderRecording(folder, frame_rate=5.0), tmp_path / "seq")
    same = tmp_path / "same"
    _folder(same)
    (tmp_path / "ts.csv").write_text("file,t\n" + "".join(f"img_{k}.png,1.5\n"
                                                          for k in range(4)))
    with pytest.raises(PlissInputError, match=r"all 4 frames have the time 1.5 s; expected "
                                              r"times that advance"):
        import_recording(ImageFolderRecording(same / "images", timestamps=tmp_path / "ts.csv"),
                         tmp_path / "seq")
    assert not (tmp_path / "seq").exists()


@pytest.mark.parametrize("line, message", [
    ("1.0 0 0 0 0 0 0 0", r"line 2: the quaternion is zero"),
    ("1.0 0.5 0 0 0 0 0 1", r"line 2: timestamp 1.0 has another pose on line 1"),
    ("1.0 0 0 0 0 0 1 0", r"line 2: timestamp 1.0 has another pose on line 1"),
])
def test_tum_orientations_are_checked(tmp_path, line, message):
    path = tmp_path / "poses.tum"
    path.write_text("1.0 0 0 0 0 0 0 1\n" + line + "\n")
    with pytest.raises(PlissInputError, match=r"poses.tum: " + message):
        read_tum(path)


def test_tum_repeated_timestamps_with_one_pose_are_kept_once(tmp_path):
    path = tmp_path / "poses.tum"
    # yaw pi written twice, once as +pi and once as -pi (the same pose)
    path.write_text("1.0 1 2 0 0 0 1 0\n1.0 1 2 0 0 0 -1 1e-12\n2.0 3 4 0 0 0 0 1\n")
    track = read_tum(path)
    np.testing.assert_array_equal(track.times, [1.0, 2.0])
    np.testing.assert_allclose(track.poses[:, :2], [[1, 2], [3, 4]])


def test_tum_quaternions_are_normalised(tmp_path):
    path = tmp_path / "poses.tum"
    path.write_text("1.0 0 0 0 0 0 3 3\n")  # yaw pi / 2, unnormalised
    assert read_tum(path).poses[0, 2] == pytest.approx(np.pi / 2)


@pytest.mark.parametrize("edit, message", [
    (lambda line: "FLASER 0 " + " ".join(line.split()[182:]),
     r"expected at least 2 range readings"),
    (lambda line: line.rsplit(" ", 3)[0] + " nan localhost 1.001",
     r"expected a finite number \(ipc_timestamp\)"),
    (lambda line: " ".join([*line.split()[:182], "abc", *line.split()[183:]]),
     r"expected a finite number \(x y theta\) at field 182, got 'abc'"),
])
def test_carmen_values_are_checked_by_field(tmp_path, edit, message):
    log = write_log(tmp_path / "bad.log", [odom(0.9), edit(flaser(1, 1.0)), flaser(2, 1.2)])
    with pytest.raises(PlissInputError, match=message):
        import_recording(CarmenRecording(log), tmp_path / "seq")
    assert not (tmp_path / "seq").exists()


def test_options_another_format_ignores_are_refused(tmp_path, capsys):
    folder = _folder(tmp_path)
    for argv, message in [
        (["--format", "images", "--scan-topic", "/scan"], "--scan-topic: read by --format rosbag"),
        (["--format", "images", "--frame-rate", "5", "--timestamps", "ts.csv"],
         "--timestamps and --frame-rate both give the image times"),
        (["--format", "images", "--frame-rate", "5", "--time-unit", "ms"], "--time-unit"),
        (["--format", "video", "--frame-rate", "5"], "--frame-rate: read by --format images"),
    ]:
        assert main(["import", str(folder), *argv, "--out", str(tmp_path / "seq")]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "seq").exists()


def test_an_images_tree_is_imported_whole_or_not_at_all(tmp_path, capsys):
    root = tmp_path / "tree"
    for home in ("home1", "home2"):
        _folder(root / home)
        (root / home / "images" / "labels.csv").write_text("frame,category\n" + "".join(
            f"{k},kitchen\n" for k in range(4 if home == "home1" else 2)))
    out = tmp_path / "out"
    argv = ["import", str(root), "--format", "images", "--frame-rate", "5", "--labels",
            "labels.csv", "--out", str(out)]
    assert main(argv) == 2 and "no label for 2 frame(s)" in capsys.readouterr().err
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["tree"]
    (root / "home2" / "images" / "labels.csv").write_text("frame,category\n" + "".join(
        f"{k},hall\n" for k in range(4)))
    assert main(argv) == 0
    assert Sequence(out / "home2" / "images").categories.tolist() == ["hall"] * 4
    assert main([*argv[:-1], str(out / "home1" / "images")]) == 2  # into a Sequence
    assert "this is a Sequence or a file" in capsys.readouterr().err
    assert main(argv) == 0  # an earlier import is replaced


def test_out_under_a_file_is_named(tmp_path, capsys):
    folder = _folder(tmp_path)
    (tmp_path / "afile").write_text("x")
    assert main(["import", str(folder), "--format", "images", "--frame-rate", "5",
                 "--out", str(tmp_path / "afile" / "seq")]) == 2
    assert "cannot create its folder: a file is in the way" in capsys.readouterr().err


def test_agreeing_duplicates_pass_and_shared_times_are_noted(tmp_path):
    (tmp_path / "ts.csv").write_text("file,t\nimg_0.png,0.0\nimg_0.png,0.0\nimg_1.png,0.0\n"
                                     "img_2.png,0.5\nimg_3.png,0.75\n")
    (tmp_path / "labels.csv").write_text("frame,category\n0,kitchen\n0,kitchen\n1,kitchen\n"
                                         "2,hall\n3,hall\n")
    summary = import_recording(
        ImageFolderRecording(_folder(tmp_path), timestamps=tmp_path / "ts.csv"),
        tmp_path / "seq", labels=tmp_path / "labels.csv")
    assert summary.frames == 4
    assert any("1 frame(s) share their time with another, first 'img_0.png' and 'img_1.png'"
               in note for note in summary.notes)


def test_a_nested_images_tree_moves_in_whole(tmp_path, capsys):
    root = tmp_path / "nest"
    for folder in (root / "a", root / "a" / "b", root / "c"):
        folder.mkdir(parents=True)
        for k in range(3):
            cv2.imwrite(str(folder / f"img_{k}.png"), sample_image(k))
    out = tmp_path / "out"
    argv = ["import", str(root), "--format", "images", "--frame-rate", "5", "--out", str(out)]
    for _ in range(2):  # the second replaces the first
        assert main(argv) == 0
        printed = capsys.readouterr().out
        assert f"-> {out / 'a' / 'b'}" in printed and ".import-tree." not in printed
        for name in ("a", "a/b", "c"):
            assert Sequence(out / name).n_frames == 3
        assert sorted(p.name for p in out.iterdir()) == ["a", "c"]  # no staging left


def test_poses_and_the_laser_description_must_be_finite():
    from pliss.io.importer import _check_laser, _check_track
    from pliss.io.recording import PoseTrack
    from pliss.io.sequence import LaserInfo

    good = LaserInfo(angle_min=-1.0, angle_increment=-0.01, n_beams=200, range_min=0.0,
                     range_max=8.0)
    _check_laser(good, "bag")  # a negative increment is a scan from the left
    for bad in (dict(angle_min=float("nan")), dict(angle_increment=0.0),
                dict(range_min=9.0), dict(range_max=float("inf"))):
        with pytest.raises(PlissInputError, match=r"bag: the laser's description"):
            _check_laser(LaserInfo(**{**good.__dict__, **bad}), "bag")
    track = PoseTrack(np.array([0.0, 1.0]), np.array([[0.0, 0.0, 0.0], [1.0, np.nan, 0.0]]))
    with pytest.raises(PlissInputError, match=r"log: the recording's poses: pose 1 \(t = 1.0\)"):
        _check_track(track, "the recording's poses", "log")


def test_out_may_be_the_empty_working_folder(tmp_path, monkeypatch, capsys):
    folder = _folder(tmp_path)
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    assert main(["import", str(folder), "--format", "images", "--frame-rate", "5",
                 "--out", "."]) == 0
    assert Sequence(here).n_frames == 4


def test_folders_made_for_out_are_removed_on_error(tmp_path, capsys):
    folder = _folder(tmp_path)
    (tmp_path / "labels.csv").write_text("frame,category\n0,kitchen\n")  # 3 frames unlabeled
    assert main(["import", str(folder), "--format", "images", "--frame-rate", "5", "--labels",
                 str(tmp_path / "labels.csv"), "--out", str(tmp_path / "new" / "a" / "seq")]) == 2
    assert "no label for 3 frame(s)" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_a_binary_file_is_not_a_carmen_log(tmp_path):
    path = tmp_path / "run.log"
    path.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(PlissInputError, match=r"run.log: a binary file \(NUL bytes\), not a "
                                              r"CARMEN log"):
        CarmenRecording(path)


def test_a_bag_without_rosbags_installed_names_the_extra(tmp_path, monkeypatch, capsys):
    import sys

    bag = tmp_path / "drive.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n")
    monkeypatch.setitem(sys.modules, "rosbags", None)  # as if not installed
    status = main(["import", str(bag), "--format", "rosbag", "--image-topic", "/camera/image",
                   "--out", str(tmp_path / "seq")])
    err = capsys.readouterr().err
    assert status == 2 and "Traceback" not in err
    assert "reading ROS bags needs rosbags, not installed; pip install 'pliss[ros]'" in err
    assert not (tmp_path / "seq").exists()
