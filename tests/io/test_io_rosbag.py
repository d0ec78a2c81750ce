"""ROS1 and ROS2 bags written here with the rosbags writer, imported and compared."""

from __future__ import annotations

import numpy as np
import pytest
from io_recording_makers import default_pose, write_bag

from pliss.errors import PlissInputError
from pliss.io.importer import import_recording
from pliss.io.rosbag import BagRecording
from pliss.io.sequence import Sequence

pytest.importorskip("rosbags")

KINDS = [(True, "", False), (True, "", True), (False, "sqlite3", False),
         (False, "sqlite3", True), (False, "mcap", False), (False, "mcap", True)]


def _bag_path(tmp_path, ros1, storage):
    return tmp_path / ("in.bag" if ros1 else f"in_{storage}")


def _angle_error(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


@pytest.mark.parametrize(("ros1", "storage", "compressed"), KINDS)
def test_bag_round_trip(tmp_path, ros1, storage, compressed):
    bag = _bag_path(tmp_path, ros1, storage)
    written = write_bag(bag, ros1=ros1, storage=storage, compressed=compressed)
    summary = import_recording(BagRecording(bag), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    n = len(written["image_times"])
    assert summary.frames == n == seq.n_frames and summary.scans == n and summary.poses == n
    np.testing.assert_allclose(seq.times, written["image_times"], rtol=0, atol=1e-9)
    expected = np.array([default_pose(t, 1000.0) for t in written["image_times"]])
    np.testing.assert_allclose(seq.poses[:, :2], expected[:, :2], rtol=0, atol=1e-9)
    assert _angle_error(seq.poses[:, 2], expected[:, 2]).max() < 1e-9
    # the yaw crosses +-pi between odometry samples: interpolation went the short way round
    assert np.ptp(np.unwrap(seq.poses[:, 2])) < 1.5
    ranges = np.array(written["ranges"])
    assert seq.scans.dtype == np.float32
    assert np.array_equal(seq.scans, ranges, equal_nan=True)
    assert np.isnan(seq.scans[:, 3]).all() and np.isposinf(seq.scans[:, 7]).all()
    assert np.isneginf(seq.scans[:, 11]).all()
    for k in range(n):
        assert np.array_equal(seq.read_frame(k), written["images"][k])
    laser = seq.laser
    assert laser.n_beams == 20 and laser.angle_min == pytest.approx(-1.5)
    assert (laser.mount.x, laser.mount.y, laser.mount.z) == pytest.approx((0.1, 0.05, 0.3))
    camera = seq.camera
    assert (camera.width, camera.height) == (64, 48)
    assert camera.hfov == pytest.approx(2 * np.arctan(32 / 40.0))
    mount = camera.mount
    assert (mount.x, mount.z, mount.yaw, mount.pitch) == pytest.approx((0.2, 1.1, 0.3, 0.1))


def test_epoch_timestamps_keep_sub_microsecond(tmp_path):
    bag = tmp_path / "epoch.bag"
    written = write_bag(bag, ros1=True, t0=1_700_000_000.0)
    import_recording(BagRecording(bag), tmp_path / "seq")
    np.testing.assert_allclose(Sequence(tmp_path / "seq").times, written["image_times"],
                               rtol=0, atol=5e-7)


def test_missing_topic_lists_the_existing_ones(tmp_path):
    bag = tmp_path / "in.bag"
    write_bag(bag, ros1=True)
    with pytest.raises(PlissInputError) as info:
        BagRecording(bag, image_topic="/front/image")
    message = str(info.value)
    assert "/front/image" in message
    for topic in ("/camera/image_raw", "/scan", "/odom", "/tf_static"):
        assert topic in message


def test_wrong_type_topic_is_refused(tmp_path):
    bag = tmp_path / "in.bag"
    write_bag(bag, ros1=True)
    with pytest.raises(PlissInputError, match="sensor_msgs/msg/LaserScan"):
        BagRecording(bag, image_topic="/scan")


def test_several_image_topics_need_a_choice(tmp_path):
    bag = tmp_path / "in_two"
    write_bag(bag, ros1=False, extra_image_topic=True)
    with pytest.raises(PlissInputError, match="/camera/image_raw, /camera2/image_raw"):
        BagRecording(bag)
    recording = BagRecording(bag, image_topic="/camera2/image_raw")
    assert import_recording(recording, tmp_path / "seq").frames == 6


@pytest.mark.parametrize(("ros1", "storage"), [(True, ""), (False, "mcap"), (False, "sqlite3")])
def test_truncated_bag_is_a_clear_error_and_writes_nothing(tmp_path, ros1, storage):
    bag = _bag_path(tmp_path, ros1, storage)
    write_bag(bag, ros1=ros1, storage=storage, n_images=30)
    target = bag if ros1 else next(bag.glob("*.mcap" if storage == "mcap" else "*.db3"))
    data = target.read_bytes()
    target.write_bytes(data[: len(data) // 2])
    with pytest.raises(PlissInputError, match="bag"):
        import_recording(BagRecording(bag), tmp_path / "seq")
    assert not (tmp_path / "seq").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_image_that_fails_to_decode_is_skipped_and_counted(tmp_path):
    bag = tmp_path / "bad"
    written = write_bag(bag, ros1=False, compressed=True, bad_image=2)
    summary = import_recording(BagRecording(bag), tmp_path / "seq")
    assert summary.skipped == {"compressed image failed to decode": 1}
    seq = Sequence(tmp_path / "seq")
    assert seq.n_frames == 5
    np.testing.assert_allclose(seq.times, np.delete(written["image_times"], 2), atol=1e-9)
    assert np.array_equal(seq.read_frame(2), written["images"][3])


def test_out_of_order_images_are_sorted_and_counted(tmp_path):
    bag = tmp_path / "order.bag"
    times = 1000.0 + 0.1 * np.array([0, 2, 1, 3, 5, 4])
    written = write_bag(bag, ros1=True, header_times=times, scan_times=np.sort(times) + 0.01)
    summary = import_recording(BagRecording(bag), tmp_path / "seq")
    assert summary.reordered == 4
    seq = Sequence(tmp_path / "seq")
    assert np.all(np.diff(seq.times) > 0)
    order = np.argsort(times)
    for k, source in enumerate(order):
        assert np.array_equal(seq.read_frame(k), written["images"][source])


def test_frames_without_pose_or_scan_kept_or_dropped(tmp_path):
    bag = tmp_path / "gaps.bag"
    t0 = 1000.0
    write_bag(bag, ros1=True, odom_times=t0 + 0.05 * np.arange(8),
              scan_times=t0 + np.array([0.0, 0.1, 0.2, 0.3]) + 0.01)
    kept = import_recording(BagRecording(bag), tmp_path / "kept")
    assert kept.frames == 6 and kept.kept_without == {"no pose": 2, "no scan": 2}
    assert kept.unsynced == 2 and "kept without pose/scan 2 (no pose: 2, no scan: 2)" in (
        kept.format())
    seq = Sequence(tmp_path / "kept")
    assert np.isnan(seq.poses[4:]).all() and np.isfinite(seq.poses[:4]).all()
    assert np.isnan(seq.scans[4:]).all()
    dropped = import_recording(BagRecording(bag), tmp_path / "dropped", drop_unsynced=True)
    assert dropped.frames == 4 and dropped.dropped == {"no pose": 2, "no scan": 2}
    assert Sequence(tmp_path / "dropped").n_frames == 4


def test_bag_without_images_uses_scans_as_frames(tmp_path):
    bag = tmp_path / "noimg.bag"
    written = write_bag(bag, ros1=True, n_images=0, odom_times=1000.0 + 0.05 * np.arange(10),
                        scan_times=1000.0 + 0.1 * np.arange(4))
    summary = import_recording(BagRecording(bag), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert summary.frames == 4 and not seq.has_frames
    np.testing.assert_allclose(seq.times, written["scan_times"], atol=1e-9)
    assert np.array_equal(seq.scans, np.array(written["ranges"]), equal_nan=True)


def _raw(encoding, data, height=2, width=3, step=None, big=0):
    from types import SimpleNamespace

    channels = {"rgb8": 3, "bgr8": 3, "mono8": 1, "mono16": 2, "bgra8": 4, "32FC1": 4}[encoding]
    return SimpleNamespace(encoding=encoding, height=height, width=width, is_bigendian=big,
                           step=step or width * channels, data=np.asarray(data, np.uint8))


def test_raw_image_encodings_padding_and_failures():
    from pliss.io.rosbag import image_to_rgb

    rgb = np.arange(18, dtype=np.uint8).reshape(2, 3, 3)
    kind = "sensor_msgs/msg/Image"
    assert np.array_equal(image_to_rgb(_raw("rgb8", rgb.ravel()), kind)[0], rgb)
    assert np.array_equal(image_to_rgb(_raw("bgr8", rgb[..., ::-1].ravel()), kind)[0], rgb)
    padded = np.concatenate([rgb.reshape(2, 9), np.zeros((2, 3), np.uint8)], axis=1)
    assert np.array_equal(image_to_rgb(_raw("rgb8", padded.ravel(), step=12), kind)[0], rgb)
    grey = image_to_rgb(_raw("mono8", [0, 1, 2, 3, 4, 5]), kind)[0]
    assert grey.shape == (2, 3, 3) and grey[1, 2].tolist() == [5, 5, 5]
    deep = np.array([0x1234, 0xFF00, 0, 1, 2, 0xABCD], ">u2").view(np.uint8)
    # Big-endian read as such, scaled by the largest value (0xFF00).
    assert image_to_rgb(_raw("mono16", deep, big=1), kind)[0][0, :, 0].tolist() == [18, 255, 0]
    assert image_to_rgb(_raw("rgb8", rgb.ravel()[:10]), kind) == (
        None, "raw image data shorter than height * step")
    assert image_to_rgb(_raw("32FC1", np.zeros(24)), kind) == (
        None, "unsupported image encoding '32FC1'")


@pytest.mark.parametrize(("ros1", "pose_as"), [(True, "pose"), (False, "pose"), (True, "tf"),
                                               (False, "tf")])
def test_poses_from_posestamped_or_tf(tmp_path, ros1, pose_as):
    bag = tmp_path / ("in.bag" if ros1 else "in2")
    written = write_bag(bag, ros1=ros1, pose_as=pose_as)
    summary = import_recording(BagRecording(bag), tmp_path / "seq")
    seq = Sequence(tmp_path / "seq")
    assert summary.poses == 6
    expected = np.array([default_pose(t, 1000.0) for t in written["image_times"]])
    np.testing.assert_allclose(seq.poses[:, :2], expected[:, :2], rtol=0, atol=1e-9)
    assert _angle_error(seq.poses[:, 2], expected[:, 2]).max() < 1e-9
    if pose_as == "tf":
        assert any("poses from /tf" in note for note in summary.notes)
        # the moving odom -> base_link edge does not disturb the static camera mount
        assert seq.camera.mount.yaw == pytest.approx(0.3)


@pytest.mark.parametrize("pose_as", ["odom", "tf"])
def test_zero_quaternions_are_skipped_and_counted_not_read_as_yaw_0(tmp_path, pose_as):
    # Pose samples 3 and 4 (of 16) and the laser's mount carry an all-zero quaternion.
    bag = tmp_path / "in.bag"
    written = write_bag(bag, ros1=True, pose_as=pose_as, zero_rotations=(3, 4),
                        zero_laser_rotation=True)
    summary = import_recording(BagRecording(bag), tmp_path / "seq")
    reason = ("/tf poses" if pose_as == "tf" else "poses") + \
        " with a zero quaternion (no orientation)"
    assert summary.skipped[reason] == 2
    seq = Sequence(tmp_path / "seq")
    expected = np.array([default_pose(t, 1000.0) for t in written["image_times"]])
    assert _angle_error(seq.poses[:, 2], expected[:, 2]).max() < 1e-9
    assert any("base_link -> laser with a zero quaternion ignored" in n for n in summary.notes)
    assert not any("-> base_link with a zero quaternion" in n for n in summary.notes)
    mount = seq.laser.mount
    assert (mount.x, mount.y, mount.z, mount.yaw) == (0.0, 0.0, 0.0, 0.0)  # no transform


def test_ros2_bag_by_storage_file_and_without_embedded_definitions(tmp_path):
    bag = tmp_path / "v8"
    written = write_bag(bag, ros1=False, storage="mcap", version=8)
    storage_file = next(bag.glob("*.mcap"))
    summary = import_recording(BagRecording(storage_file), tmp_path / "seq")
    assert summary.frames == 6
    seq = Sequence(tmp_path / "seq")
    assert np.array_equal(seq.read_frame(5), written["images"][5])


def test_labels_by_timestamp(tmp_path):
    bag = tmp_path / "in.bag"
    written = write_bag(bag, ros1=True)
    labels = tmp_path / "labels.csv"
    labels.write_text("t,category,room_id\n" + "".join(
        f"{float(t)!r},{'lab' if k < 3 else 'corridor'},{7 if k < 3 else 9}\n"
        for k, t in enumerate(written["image_times"])))
    import_recording(BagRecording(bag), tmp_path / "seq", labels=labels)
    seq = Sequence(tmp_path / "seq")
    assert seq.categories.tolist() == ["lab"] * 3 + ["corridor"] * 3
    assert seq.room_ids.tolist() == [7, 7, 7, 9, 9, 9]
    assert seq.label_names == ("corridor", "lab")


def test_import_streams_instead_of_loading_the_bag(tmp_path):
    import tracemalloc

    bag = tmp_path / "big.bag"
    write_bag(bag, ros1=True, n_images=80, height=480, width=640, tf=False)
    size = bag.stat().st_size  # about 74 MB of 640x480 frames
    recording = BagRecording(bag)
    tracemalloc.start()
    try:
        import_recording(recording, tmp_path / "seq")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 0.25 * size, f"peak {peak / 2**20:.1f} MiB for a {size / 2**20:.1f} MiB bag"
    assert Sequence(tmp_path / "seq").n_frames == 80


def test_a_zero_stamp_on_a_simulation_clock_is_its_start_not_unset():
    from types import SimpleNamespace as N

    from pliss.io.rosbag import _stamps_on_own_clock, stamp_seconds

    def header(t):
        return N(stamp=N(sec=int(t), nanosec=round((t - int(t)) * 1e9)))

    zero, record = header(0.0), int(1.7e18)  # a record time of 1.7e9 s
    assert stamp_seconds(zero, record) == pytest.approx(1.7e9)  # unset: the record time
    assert stamp_seconds(zero, record, sim_clock=True) == 0.0
    assert stamp_seconds(header(2.5), record, sim_clock=True) == 2.5

    class Reader:  # messages as (connection, record time ns, payload)
        def __init__(self, stamps):
            self.stamps = stamps

        def messages(self, connections):
            kind = "sensor_msgs/msg/Image"
            return ((N(msgtype=kind), record + int(1e8 * k), t)
                    for k, t in enumerate(self.stamps))

        def deserialize(self, t, kind):
            return N(header=header(t))

    # The first set stamp decides: 0.1 s beside a record time of 1.7e9 s is another clock;
    # a stamp days before its record time (a latched transform) is the wall clock still.
    assert _stamps_on_own_clock(Reader([0.0, 0.1, 0.2]), [], ()) is True
    assert _stamps_on_own_clock(Reader([0.0, 1.7e9 + 0.1]), [], ()) is False
    assert _stamps_on_own_clock(Reader([1.7e9 - 3 * 86400.0, 0.1]), [], ()) is False
    assert _stamps_on_own_clock(Reader([0.0, 0.0]), [], ()) is False  # nothing set
    looked = []
    unset = Reader([0.0] * 10_000)
    unset.deserialize = lambda t, kind: looked.append(t) or N(header=header(t))
    assert _stamps_on_own_clock(unset, [], ()) is False and len(looked) == 200  # a look


def test_16_bit_images_are_scaled_by_their_own_largest_value():
    from pliss.io.rosbag import image_to_rgb

    depth = np.array([500, 1000, 4500, 0, 2250, 4500], "<u2").view(np.uint8)
    grey = image_to_rgb(_raw("mono16", depth), "sensor_msgs/msg/Image")[0][..., 0]
    assert grey.ravel().tolist() == [28, 57, 255, 0, 128, 255]  # as a 16-bit PNG reads


def test_poses_from_tf_are_composed_along_the_chain_to_its_root():
    from types import SimpleNamespace as N

    from pliss.io.tf import TransformTree, tf_pose_track

    def transform(x, y, yaw):
        return N(translation=N(x=x, y=y, z=0.0),
                 rotation=N(x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2)))

    def stamped(parent, child, x, y, yaw):
        return N(header=N(frame_id=parent), child_frame_id=child, transform=transform(x, y, yaw))

    tree = TransformTree()
    tree.add(stamped("base_footprint", "base_link", 0.0, 0.0, 0.0), static=True)
    # odom -> base_footprint moves at 2 Hz; map -> odom, turned a quarter, at 1 Hz.
    samples = {"base_footprint": [("odom", 0.5 * k, transform(0.5 * k, 0.0, 0.0))
                                  for k in range(5)],
               "odom": [("map", 1.0 * k, transform(2.0, 0.0, np.pi / 2)) for k in range(3)]}
    for child, rows in samples.items():
        for parent, _, tf in rows[:1]:
            tree.add(N(header=N(frame_id=parent), child_frame_id=child, transform=tf),
                     static=False)
    times, poses, chain, unoriented = tf_pose_track(samples, tree, "base_link")
    assert chain == ["base_link", "base_footprint", "odom", "map"] and unoriented == 0
    np.testing.assert_allclose(times, [0.0, 0.5, 1.0, 1.5, 2.0])
    # x forward in odom is y in map (turned counter-clockwise), 2 m along map's x first.
    np.testing.assert_allclose(poses[:, 0], 2.0, atol=1e-12)
    np.testing.assert_allclose(poses[:, 1], [0.0, 0.5, 1.0, 1.5, 2.0], atol=1e-12)
    np.testing.assert_allclose(poses[:, 2], np.pi / 2)
    # Without a moving edge above the base there is no path.
    assert tf_pose_track({}, tree, "base_link")[0] is None
    # A loop (a bogus odom <- base_footprint) stops the chain before the edge that closes it.
    looped = {**samples, "odom": [("base_footprint", 0.0, transform(5.0, 0.0, 0.0))]}
    times, poses, chain, _ = tf_pose_track(looped, tree, "base_link")
    assert chain == ["base_link", "base_footprint", "odom"]
    np.testing.assert_allclose(poses[:, 0], [0.0, 0.5, 1.0, 1.5, 2.0], atol=1e-12)


def test_compressed_depth_images_skip_their_header_and_are_scaled():
    from types import SimpleNamespace as N

    import cv2

    from pliss.io.rosbag import image_to_rgb

    depth = np.array([[500, 1000, 4500], [0, 2250, 4500]], np.uint16)
    png = cv2.imencode(".png", depth)[1].tobytes()
    msg = N(format="16UC1; compressedDepth png", data=b"\0" * 12 + png)
    image, reason = image_to_rgb(msg, "sensor_msgs/msg/CompressedImage")
    assert reason == "" and image.shape == (2, 3, 3)
    assert image[..., 0].ravel().tolist() == [28, 57, 255, 0, 128, 255]
    broken = N(format="16UC1; compressedDepth png", data=b"\0" * 12 + b"garbage")
    assert image_to_rgb(broken, "sensor_msgs/msg/CompressedImage") == (
        None, "compressedDepth image failed to decode")
