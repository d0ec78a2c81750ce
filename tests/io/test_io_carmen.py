"""CARMEN logs written here from the logfile format description, imported and compared."""

from __future__ import annotations

import re

import cv2
import numpy as np
import pytest
from io_recording_makers import sample_image

from pliss.errors import PlissInputError
from pliss.io.carmen import CarmenRecording, laser_fov, laser_increment
from pliss.io.importer import import_recording
from pliss.io.sequence import Sequence

HEADER = """# CARMEN Logfile
# file format is one message per line
# message_name [message contents] ipc_timestamp ipc_hostname logger_timestamp
# message formats defined: PARAM SYNC ODOM RAWLASER1 ROBOTLASER1 FLASER RLASER
# PARAM param_name param_value
# ODOM x y theta tv rv accel
"""


def _pose(t):
    return 1.0 + 0.3 * t, -2.0 + 0.1 * t, 0.5 - 0.2 * t


def assert_poses(actual, times, atol=1e-9):
    expected = np.array([_pose(t) for t in times])
    np.testing.assert_allclose(actual[:, :2], expected[:, :2], rtol=0, atol=atol)
    yaw_error = (actual[:, 2] - expected[:, 2] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(yaw_error).max() < atol
    assert np.all((actual[:, 2] >= -np.pi) & (actual[:, 2] < np.pi))


def _ranges(k, n=180):
    ranges = 1.0 + 0.01 * np.arange(n) + 0.1 * k
    ranges[5] = 50.0  # the maximum range: no return
    return ranges


def _num(v):
    return repr(float(v))


def flaser(k, t, kind="FLASER"):
    x, y, th = _pose(t)
    ranges = " ".join(_num(r) for r in _ranges(k))
    return (f"{kind} 180 {ranges} {_num(x)} {_num(y)} {_num(th)} {_num(x)} {_num(y)} {_num(th)} "
            f"{_num(t)} localhost {_num(t + 0.001)}")


def robotlaser(k, t):
    x, y, th = _pose(t)
    ranges = " ".join(_num(r) for r in _ranges(k, 90))
    return (f"ROBOTLASER1 0 -1.5 3.0 0.0337 40.0 0.01 0 90 {ranges} 0 {_num(x)} {_num(y)} "
            f"{_num(th)} {_num(x)} {_num(y)} {_num(th)} 0.0 0.0 0.1 0.1 0.0 {_num(t)} nohost "
            f"{_num(t)}")


def odom(t):
    x, y, th = _pose(t)
    return f"ODOM {_num(x)} {_num(y)} {_num(th)} 0.3 0.0 0.0 {_num(t)} localhost {_num(t)}"


def write_log(path, lines):
    path.write_text(HEADER + "\n".join(lines) + "\n", encoding="utf-8")
    return path


def _standard_log(tmp_path, times):
    lines = ["PARAM robot_front_laser_max 50.0 0.0 localhost 0.0",
             "PARAM robot_frontlaser_offset 0.25 0.0 localhost 0.0"]
    for k, t in enumerate(times):
        lines += [odom(t - 0.02), flaser(k, t), f"SYNC tag{k} {t} localhost {t}"]
    lines += ["TRUEPOS 0 0 0 0 0 0 1.0 localhost 1.0", odom(times[-1] + 0.02)]
    return write_log(tmp_path / "run.log", lines)


def test_log_without_images_imports_scans_as_frames(tmp_path):
    times = 100.0 + 0.2 * np.arange(5)
    log = _standard_log(tmp_path, times)
    summary = import_recording(CarmenRecording(log), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert summary.frames == 5 == seq.n_frames and not seq.has_frames
    assert summary.skipped == {"SYNC messages": 5, "TRUEPOS messages": 1}
    np.testing.assert_allclose(seq.times, times, rtol=0, atol=1e-12)
    assert_poses(seq.poses, times)
    expected = np.array([_ranges(k) for k in range(5)], dtype=np.float32)
    expected[:, 5] = np.inf
    assert np.array_equal(seq.scans, expected)
    laser = seq.laser
    assert laser.n_beams == 180 and laser.angle_min == pytest.approx(-np.pi / 2)
    assert laser.angle_increment == pytest.approx(np.pi / 180) and laser.range_max == 50.0
    assert laser.mount.x == 0.0  # poses are the laser's own


def test_odometry_poses_are_interpolated_and_offset_read(tmp_path):
    times = 100.0 + 0.2 * np.arange(5)
    log = _standard_log(tmp_path, times)
    import_recording(CarmenRecording(log, pose="odom"), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert_poses(seq.poses, times)
    assert seq.laser.mount.x == pytest.approx(0.25)


def test_robotlaser1_carries_its_own_geometry(tmp_path):
    times = 10.0 + 0.1 * np.arange(3)
    log = write_log(tmp_path / "rl.log", [robotlaser(k, t) for k, t in enumerate(times)])
    import_recording(CarmenRecording(log), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert seq.laser.n_beams == 90 and seq.laser.angle_min == -1.5
    assert seq.laser.angle_increment == 0.0337 and seq.laser.range_max == 40.0
    expected = np.array([_ranges(k, 90) for k in range(3)], dtype=np.float32)
    expected[expected >= 40.0] = np.inf
    assert np.array_equal(seq.scans, expected)
    assert_poses(seq.poses, times)


def test_images_beside_the_log_are_the_frames(tmp_path):
    times = 100.0 + 0.2 * np.arange(5)
    log = _standard_log(tmp_path, times)
    folder = tmp_path / "cam"
    folder.mkdir()
    image_times = times[:4] + 0.03
    for k, t in enumerate(image_times):
        cv2.imwrite(str(folder / f"image_{t:.3f}.png"), sample_image(k)[..., ::-1])
    summary = import_recording(CarmenRecording(log, images=folder), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert summary.frames == 4 and summary.scans == 4
    np.testing.assert_allclose(seq.times, image_times, atol=1e-9)
    assert_poses(seq.poses, image_times)
    for k in range(4):
        assert np.array_equal(seq.read_frame(k), sample_image(k))
    assert seq.scans[2, 0] == np.float32(_ranges(2)[0])


def test_rear_laser_lines_are_counted_when_front_is_chosen(tmp_path):
    log = write_log(tmp_path / "r.log", [flaser(0, 1.0), flaser(1, 1.1, "RLASER"), flaser(2, 1.2)])
    summary = import_recording(CarmenRecording(log), tmp_path / "front")
    assert summary.frames == 2 and summary.skipped == {"RLASER messages": 1}
    rear = import_recording(CarmenRecording(log, laser="rear"), tmp_path / "rear")
    assert rear.frames == 1 and rear.skipped == {"FLASER messages": 2}


@pytest.mark.parametrize("bad", [
    lambda: flaser(0, 1.0).replace(" 1.01 ", " oops ", 1),
    lambda: flaser(0, 1.0).rsplit(" ", 2)[0],          # truncated line
    lambda: "FLASER 180 1.0 2.0",
    lambda: "ODOM 1 2 3 0.1 0 0 5.0 host",
    lambda: flaser(0, 1.0) + " extra",
])
def test_malformed_line_names_its_number(tmp_path, bad):
    log = write_log(tmp_path / "bad.log", [odom(0.9), flaser(1, 1.0), bad(), flaser(2, 1.2)])
    header_lines = HEADER.count("\n")
    with pytest.raises(PlissInputError, match=f"line {header_lines + 3}"):
        import_recording(CarmenRecording(log), tmp_path / "seq")
    assert not (tmp_path / "seq").exists()


def test_out_of_order_lines_are_sorted(tmp_path):
    times = [1.0, 1.2, 1.1, 1.3]
    log = write_log(tmp_path / "o.log", [flaser(k, t) for k, t in enumerate(times)])
    summary = import_recording(CarmenRecording(log), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert summary.reordered == 2
    np.testing.assert_allclose(seq.times, sorted(times))
    assert seq.scans[1, 0] == np.float32(_ranges(2)[0])  # t=1.1 was the third line


def test_carmen_beam_conventions():
    assert laser_fov(181) == pytest.approx(np.pi)
    assert laser_increment(181) == pytest.approx(np.pi / 180)
    assert laser_fov(361) == pytest.approx(np.pi)
    assert laser_increment(360) == pytest.approx(np.pi / 360)
    assert laser_increment(401) == pytest.approx(np.pi / 720)
    assert laser_increment(91) == pytest.approx(np.pi / 90)


def test_image_timestamps_from_a_csv_beside_the_log(tmp_path):
    times = 100.0 + 0.2 * np.arange(5)
    log = _standard_log(tmp_path, times)
    folder = tmp_path / "camera"
    folder.mkdir()
    rows = ["file,t"]
    for k in range(3):
        cv2.imwrite(str(folder / f"img{k}.jpg"), sample_image(k)[..., ::-1])
        rows.append(f"img{k}.jpg,{float(times[k] + 0.01)!r}")
    (tmp_path / "stamps.csv").write_text("\n".join(rows) + "\n")
    recording = CarmenRecording(log, images=folder, image_timestamps=tmp_path / "stamps.csv")
    summary = import_recording(recording, tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert summary.frames == 3 and summary.scans == 3
    np.testing.assert_allclose(seq.times, times[:3] + 0.01, atol=1e-12)
    assert seq.read_frame(1).shape == (48, 64, 3)


def test_a_log_with_no_line_to_take_poses_from_is_refused(tmp_path):
    # An empty or foreign log gave a Sequence of images without one pose or scan, exit 0.
    for name, lines, pose, message in (
            ("empty.log", [], "laser", "no FLASER/ROBOTLASER1 line to take the poses from "
                                       "(--pose laser, --laser front); other lines read: none"),
            ("garbage.log", ["hello world"], "laser", "other lines read: 1 hello messages"),
            ("laser.log", [flaser(0, 1.0)], "odom", "no ODOM line to take the poses from")):
        log = write_log(tmp_path / name, lines)
        with pytest.raises(PlissInputError, match=re.escape(message)) as raised:
            import_recording(CarmenRecording(log, pose=pose), tmp_path / "seq")
        assert str(raised.value).startswith(f"{log}: no ")
        assert not (tmp_path / "seq").exists()
