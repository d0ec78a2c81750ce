"""Image folders (timestamps from names, a CSV or a rate; labels), videos, TUM poses."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from io_recording_makers import sample_image

from pliss.errors import PlissInputError
from pliss.io.images import (
    ImageFolderRecording,
    find_image_folders,
    through_midnight,
    time_from_name,
)
from pliss.io.importer import import_recording
from pliss.io.recording import PoseTrack
from pliss.io.sequence import Sequence
from pliss.io.tum import read_tum, write_tum
from pliss.io.video import VideoRecording

CATEGORIES = ["kitchen", "kitchen", "corridor", "corridor", "bedroom", "bedroom"]


def _folder(tmp_path, n=6, name="frames", suffix=".png"):
    folder = tmp_path / name
    folder.mkdir(parents=True)
    for k in range(n):
        cv2.imwrite(str(folder / f"frame_{1000 + 250 * k}{suffix}"), sample_image(k)[..., ::-1])
    return folder


def _labels(path, folder, key="file"):
    files = sorted(p.name for p in folder.iterdir())
    rows = [f"{key},category"]
    rows += [f"{name if key == 'file' else k},{c}"
             for k, (name, c) in enumerate(zip(files, CATEGORIES, strict=False))]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_image_folder_with_labels_round_trips(tmp_path):
    folder = _folder(tmp_path)
    labels = _labels(tmp_path / "labels.csv", folder)
    recording = ImageFolderRecording(folder, time_unit="ms")
    summary = import_recording(recording, tmp_path / "seq", labels=labels)
    seq = Sequence(tmp_path / "seq")
    assert summary.frames == 6 and summary.poses == 0 and summary.scans == 0
    np.testing.assert_allclose(seq.times, 1.0 + 0.25 * np.arange(6), atol=1e-12)
    assert np.isnan(seq.poses).all()
    assert list(seq.categories) == CATEGORIES
    assert seq.label_names == ("bedroom", "corridor", "kitchen")
    assert list(seq.changepoints()) == [2, 4]
    for k in range(6):
        assert np.array_equal(seq.read_frame(k), sample_image(k))


def test_timestamps_csv_frame_rate_and_trajectory(tmp_path):
    folder = _folder(tmp_path)
    stamps = tmp_path / "t.csv"
    times = 50.0 + 0.1 * np.arange(6)
    stamps.write_text("file,t\n" + "".join(
        f"frame_{1000 + 250 * k}.png,{float(t)!r}\n" for k, t in enumerate(times)))
    track = PoseTrack(times, np.c_[np.arange(6.0), np.zeros(6), np.linspace(-3, 3, 6)])
    write_tum(tmp_path / "traj.txt", track)
    trajectory = read_tum(tmp_path / "traj.txt")
    import_recording(ImageFolderRecording(folder, timestamps=stamps), tmp_path / "seq",
                     trajectory=trajectory)
    seq = Sequence(tmp_path / "seq")
    np.testing.assert_allclose(seq.times, times, atol=1e-12)
    np.testing.assert_allclose(seq.poses, track.poses, atol=1e-9)
    by_rate = ImageFolderRecording(folder, frame_rate=4.0)
    assert np.allclose(by_rate.times, np.arange(6) / 4.0)


def test_image_that_fails_to_decode_is_skipped_and_counted(tmp_path):
    folder = _folder(tmp_path)
    (folder / "frame_1125.png").write_bytes(b"\x89PNG broken")
    summary = import_recording(ImageFolderRecording(folder, time_unit="ms"), tmp_path / "seq")
    assert summary.frames == 6
    assert summary.skipped == {"image failed to decode: not an image OpenCV decodes": 1}
    # The summary names the image, so it can be found; no gap among 250 ms steps.
    assert ("images skipped (image failed to decode: not an image OpenCV decodes): 1, the "
            "first 'frame_1125.png'") in summary.notes
    assert not any("gap" in note for note in summary.notes)


def test_a_gap_in_the_frames_is_said(tmp_path):
    folder = _folder(tmp_path, n=6)
    (folder / "frame_2250.png").rename(folder / "frame_9250.png")  # 7.25 s after frame_2000
    summary = import_recording(ImageFolderRecording(folder, time_unit="ms"), tmp_path / "seq")
    assert "the frames leave a gap of 7.25 s (the median step 0.25 s) after 'frame_2000.png'" \
        in summary.notes


def test_missing_label_is_an_error_and_nothing_is_written(tmp_path):
    folder = _folder(tmp_path)
    labels = tmp_path / "labels.csv"
    labels.write_text("file,category\nframe_1000.png,kitchen\n")
    with pytest.raises(PlissInputError, match="no label for 5 frame"):
        import_recording(ImageFolderRecording(folder, time_unit="ms"), tmp_path / "seq",
                         labels=labels)
    assert not (tmp_path / "seq").exists()


def test_labels_by_frame_index_and_stride(tmp_path):
    folder = _folder(tmp_path)
    labels = _labels(tmp_path / "labels.csv", folder, key="frame")
    recording = ImageFolderRecording(folder, time_unit="ms")
    summary = import_recording(recording, tmp_path / "seq", labels=labels, stride=2)
    seq = Sequence(tmp_path / "seq")
    assert summary.frames == 3
    assert list(seq.categories) == ["kitchen", "corridor", "bedroom"]
    assert np.array_equal(seq.read_frame(1), sample_image(2))


def test_names_without_numbers_need_a_csv_or_rate(tmp_path):
    folder = tmp_path / "x"
    folder.mkdir()
    cv2.imwrite(str(folder / "first.png"), sample_image(0))
    with pytest.raises(PlissInputError, match="timestamp in the file name"):
        ImageFolderRecording(folder)
    assert time_from_name(folder / "img_1700000000.250.jpg") == 1700000000.25


def test_names_that_count_the_frames_are_read_as_asked_and_said_to(tmp_path):
    folder = tmp_path / "counted"
    folder.mkdir()
    for k in range(100, 104):
        cv2.imwrite(str(folder / f"frame_{k:06d}.jpg"), sample_image(k)[..., ::-1])
    counted = ImageFolderRecording(folder)
    assert counted.times.tolist() == [100.0, 101.0, 102.0, 103.0]  # seconds, as asked
    assert any("count the frames one by one (100 .. 103), read as seconds" in note
               and "--frame-rate HZ" in note for note in counted.notes)
    # Times that only happen to be whole numbers are not taken for a counter.
    assert not any("count the frames" in n for n in ImageFolderRecording(_folder(tmp_path),
                                                                         time_unit="ms").notes)
    assert not any("count the frames" in n
                   for n in ImageFolderRecording(folder, frame_rate=10.0).notes)
    epoch = tmp_path / "epoch"  # a 1 Hz camera named by its seconds since 1970
    epoch.mkdir()
    for k in range(4):
        cv2.imwrite(str(epoch / f"cam_{1700000000 + k}.png"), sample_image(k)[..., ::-1])
    assert not any("count the frames" in n for n in ImageFolderRecording(epoch).notes)


def test_vpc_like_tree_is_found(tmp_path):
    for home in ("home1/floor1", "home1/floor2", "home2/floor1"):
        _folder(tmp_path / "vpc", n=2, name=home)
    found = find_image_folders(tmp_path / "vpc")
    assert [p.relative_to(tmp_path / "vpc").as_posix() for p in found] == [
        "home1/floor1", "home1/floor2", "home2/floor1"]


def test_video_round_trip_with_stride(tmp_path):
    path = tmp_path / "clip.mkv"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 10.0, (64, 48))
    if not writer.isOpened():
        pytest.skip("this OpenCV build cannot write FFV1 video")
    for k in range(10):
        writer.write(sample_image(k)[..., ::-1].copy())
    writer.release()
    summary = import_recording(VideoRecording(path), tmp_path / "all")
    seq = Sequence(tmp_path / "all")
    assert summary.frames == 10
    np.testing.assert_allclose(seq.times, 0.1 * np.arange(10), atol=1e-9)
    for k in (0, 4, 9):
        assert np.array_equal(seq.read_frame(k), sample_image(k))
    strided = import_recording(VideoRecording(path), tmp_path / "strided", stride=3)
    seq = Sequence(tmp_path / "strided")
    assert strided.frames == 4
    np.testing.assert_allclose(seq.times, [0.0, 0.3, 0.6, 0.9], atol=1e-9)
    assert np.array_equal(seq.read_frame(2), sample_image(6))
    # The camera's own times from a frame,t CSV replace the container's.
    stamps = tmp_path / "stamps.csv"
    stamps.write_text("frame,t\n" + "".join(f"{k},{1700000000 + 0.1 * k:.3f}\n"
                                              for k in range(10)))
    import_recording(VideoRecording(path, timestamps=stamps), tmp_path / "stamped", stride=3)
    np.testing.assert_allclose(Sequence(tmp_path / "stamped").times,
                               1700000000 + np.array([0.0, 0.3, 0.6, 0.9]), atol=1e-6)
    padded = tmp_path / "padded.csv"  # zero-padded frame numbers, and rows past the video
    padded.write_text("frame,t\n" + "".join(f"{k:04d},{0.5 * k}\n" for k in range(12)))
    recording = VideoRecording(path, timestamps=padded)
    import_recording(recording, tmp_path / "padded")
    np.testing.assert_allclose(Sequence(tmp_path / "padded").times, 0.5 * np.arange(10))
    assert any("2 row(s) of" in note and "(it has 10)" in note for note in recording.tracks.notes)
    stamps.write_text("frame,t\n0,1.0\n1,1.1\n")
    with pytest.raises(PlissInputError, match=r"stamps\.csv: no row for frame 3 of the video"):
        import_recording(VideoRecording(path, timestamps=stamps), tmp_path / "short", stride=3)
    assert not (tmp_path / "short").exists()


def test_unreadable_video_is_a_clear_error(tmp_path):
    path = tmp_path / "clip.mp4"
    path.write_bytes(b"not a video")
    with pytest.raises(PlissInputError, match="OpenCV cannot open"):
        VideoRecording(path)


def test_tum_malformed_line_names_its_number(tmp_path):
    path = tmp_path / "traj.txt"
    path.write_text("# comment\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n")
    with pytest.raises(PlissInputError, match="line 3"):
        read_tum(path)


def test_hidden_files_are_not_images(tmp_path):
    # macOS's ._ companions of copied images were imported as frames.
    from pliss.io.images import list_images

    for name in ("img_2.png", "img_10.png", "._img_2.png", ".thumb.png"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in list_images(tmp_path)] == ["img_2.png", "img_10.png"]


def _clock_folder(tmp_path, names):
    folder = tmp_path / "clock"
    folder.mkdir()
    for k, name in enumerate(names):
        cv2.imwrite(str(folder / name), sample_image(k)[..., ::-1])
    return folder


def test_names_that_end_in_a_time_of_day_are_read_as_clocks(tmp_path):
    names = ["12-00-58.png", "12-00-59.png", "12-01-00.png", "12-01-01.5.png"]
    folder = _clock_folder(tmp_path, names)
    # their last number is the seconds: 58, 59, 0, 1.5 would put the minute's turn first
    with pytest.raises(PlissInputError, match=r"12-00-58\.png.*time of day.*--time-unit clock"):
        ImageFolderRecording(folder)
    recording = ImageFolderRecording(folder, time_unit="clock")
    assert np.allclose(recording.times, [43258, 43259, 43260, 43261.5])
    summary = import_recording(recording, tmp_path / "seq")
    assert summary.frames == 4
    seq = Sequence(tmp_path / "seq")
    assert np.allclose(seq.times, [43258, 43259, 43260, 43261.5])
    for k in range(4):  # the frames keep the names' order
        assert np.array_equal(seq.read_frame(k), sample_image(k))


@pytest.mark.parametrize(("name", "expected"), [
    ("2026-12-24_12-00-58.125.jpg", 1_798_113_658.125),
    ("cam0_2026-12-24-12-00-58.jpg", 1_798_113_658.0),  # not 12-24-12, which overlaps it
    ("20261224T120058.png", 1_798_113_658.0),
    ("frame_12:00:58,25.png", 43258.25),
    ("shot_120058.png", 43258.0),
    ("IMG_20261224_120058.jpg", 1_798_113_658.0),
    ("2026-12-24-12-00-58-900.png", 1_798_113_658.9),  # milliseconds after the separator
    ("2026_12_24_12_00_58.png", 1_798_113_658.0),
    ("2026.12.24_12-00-58.png", 1_798_113_658.0),
    ("2026-12-24T12:00:58+01:00.png", 1_798_110_058.0),  # an hour east of UTC
    ("2026-12-24T12:00:58.5Z.png", 1_798_113_658.5),
])
def test_clock_names_with_and_without_a_date(tmp_path, name, expected):
    assert time_from_name(tmp_path / name, unit="clock") == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize(("name", "match"), [
    ("25-00-00.png", "hours 0-23"),
    ("2026-13-24_12-00-00.png", "month must be in 1..12"),
    ("frame_0001.png", "time of day HH-MM-SS"),
])
def test_bad_clock_names_are_refused_naming_the_file(tmp_path, name, match):
    with pytest.raises(PlissInputError, match=match) as info:
        time_from_name(tmp_path / name, unit="clock")
    assert name in str(info.value)


@pytest.mark.parametrize("name", ["12-00-58.png", "IMG_20261224_120058.jpg",
                                  "2026-12-24-12-00-58-900.png", "2026-12-24T12:00:58Z.png"])
def test_a_time_of_day_is_not_read_as_a_number(tmp_path, name):
    # Their last number is the seconds (or milliseconds, or the date and time run together):
    # frames a second apart came out a minute's turn or an hour apart, or out of order.
    with pytest.raises(PlissInputError, match=r"looks like a time of day.*--time-unit clock"):
        time_from_name(tmp_path / name)


def test_numbers_that_are_no_clock_keep_their_unit(tmp_path):
    assert time_from_name(tmp_path / "frame_0001_2.png") == 2.0
    assert time_from_name(tmp_path / "img_1700000000.250.jpg", unit="ms") == 1700000.00025
    assert time_from_name(tmp_path / "12-00-58_frame7.png") == 7.0  # a number after the clock
    assert time_from_name(tmp_path / "frame_000123.png") == 123.0  # six digits, no date
    assert time_from_name(tmp_path / "cam0_00012_3.png") == 3.0


def test_undated_clock_names_through_midnight_are_ordered_across_it(tmp_path):
    # Names sort the frames after midnight first; the recording began before it.
    names = ["cam_00-00-00.png", "cam_00-00-01.png", "cam_00-00-02.png",
             "cam_23-59-58.png", "cam_23-59-59.png"]
    folder = _clock_folder(tmp_path, names)
    recording = ImageFolderRecording(folder, time_unit="clock")
    assert [p.name for p in recording.files] == names[3:] + names[:3]
    assert np.allclose(recording.times, [86398, 86399, 86400, 86401, 86402])
    assert any("midnight" in note and "cam_00-00-00.png" in note for note in recording.notes)
    import_recording(recording, tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert np.allclose(seq.times, [86398, 86399, 86400, 86401, 86402])
    for k, source in enumerate([3, 4, 0, 1, 2]):  # the images follow their times
        assert np.array_equal(seq.read_frame(k), sample_image(source))


@pytest.mark.parametrize(("times", "after"), [
    ([0.0, 1.0, 2.0, 86_398.0, 86_399.0], [1, 1, 1, 0, 0]),     # through midnight
    ([86_398.0, 0.5, 0.25, 86_399.5, 0.0], [0, 1, 1, 0, 1]),    # the same in any order
    ([0.0, 1.0, 2.0, 50_000.0, 50_001.0], [0] * 5),             # the wrap is no frame step
    ([28_800.0, 28_801.0, 28_802.0, 75_600.0, 75_601.0], [0] * 5),  # two sessions a day
    ([100.0, 101.0, 102.0, 103.0], [0] * 4),                    # no gap
    ([0.0, 86_399.0], [0, 0]),                                  # too few to tell
])
def test_through_midnight_reads_only_a_recording_through_it(times, after):
    assert through_midnight(np.array(times)).tolist() == [bool(a) for a in after]


def test_names_through_midnight_out_of_name_order_are_ordered_by_time(tmp_path):
    # Fractions of another width sort out of time order by name; two cameras interleave.
    names = ["a_00-00-00.5.png", "a_00-00-00.25.png", "b_00-00-00.png", "a_23-59-59.png",
             "b_23-59-59.5.png"]
    recording = ImageFolderRecording(_clock_folder(tmp_path, names), time_unit="clock")
    assert [p.name for p in recording.files] == [
        "a_23-59-59.png", "b_23-59-59.5.png", "b_00-00-00.png", "a_00-00-00.25.png",
        "a_00-00-00.5.png"]
    assert np.all(np.diff(recording.times) > 0) and recording.times[0] == 86_399.0
    assert any("b_00-00-00.png on come last" in note for note in recording.notes)


def test_a_long_gap_in_undated_names_is_said(tmp_path):
    # 20:00 to 08:00 cannot be told from a recording of one day: ordered so, and said.
    names = ["08-00-00.png", "08-00-01.png", "20-00-00.png", "20-00-01.png"]
    recording = ImageFolderRecording(_clock_folder(tmp_path, names), time_unit="clock")
    assert [p.name for p in recording.files] == names
    assert any("gap of 12.00 h" in note and "--timestamps" in note for note in recording.notes)


def test_names_mixing_dated_and_undated_times_are_refused(tmp_path):
    names = ["2026-12-24_23-59-58.png", "2026-12-24_23-59-59.png", "00-00-00.png"]
    with pytest.raises(PlissInputError, match=r"mix a date.*'00-00-00\.png'.*--timestamps"):
        ImageFolderRecording(_clock_folder(tmp_path, names), time_unit="clock")


def test_dated_clock_names_are_ordered_by_their_dates(tmp_path):
    names = ["2026-12-24_23-59-58.png", "2026-12-24_23-59-59.png", "2026-12-25_00-00-00.png"]
    recording = ImageFolderRecording(_clock_folder(tmp_path, names), time_unit="clock")
    assert [p.name for p in recording.files] == names and not recording.notes
    assert np.allclose(np.diff(recording.times), 1.0)
