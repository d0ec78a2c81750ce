"""ROS1 ``.bag`` and ROS2 (sqlite3, MCAP) bags through ``rosbags``, with no ROS install.

Reads ``sensor_msgs/Image`` and ``CompressedImage`` (frames), ``sensor_msgs/LaserScan``
(scans, ranges kept exactly as the message has them: ``nan`` invalid, ``inf`` no return),
``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped`` or ``PoseWithCovarianceStamped`` (robot
poses; without one, the ``/tf`` transform whose child is the base frame), ``tf``/``tf_static``
(camera and laser mounts on the base frame) and ``sensor_msgs/CameraInfo`` (field of view).

A topic is chosen by option; when none is given the only topic of the right type is taken, and
when there are several the error lists them. Timestamps are ``header.stamp`` (the bag's record
time when a stamp is zero). One pass over the bag, one message at a time.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
import struct
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io.image_file import eight_bit
from pliss.io.recording import FrameItem, PoseTrack, ScanSpool, Tracks
from pliss.io.sequence import LaserInfo
from pliss.io.tf import TransformTree, has_rotation, quaternion_matrix, tf_pose_track

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
SCAN_TYPES = ("sensor_msgs/msg/LaserScan",)
POSE_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped",
              "geometry_msgs/msg/PoseWithCovarianceStamped")
TF_TYPE = "tf2_msgs/msg/TFMessage"
INFO_TYPE = "sensor_msgs/msg/CameraInfo"
# encoding -> (channels, bytes per channel, OpenCV conversion to RGB or None)
ENCODINGS = {
    "rgb8": (3, 1, None), "bgr8": (3, 1, cv2.COLOR_BGR2RGB), "rgba8": (4, 1, cv2.COLOR_RGBA2RGB),
    "bgra8": (4, 1, cv2.COLOR_BGRA2RGB), "mono8": (1, 1, cv2.COLOR_GRAY2RGB),
    "8UC1": (1, 1, cv2.COLOR_GRAY2RGB), "8UC3": (3, 1, cv2.COLOR_BGR2RGB),
    "mono16": (1, 2, cv2.COLOR_GRAY2RGB), "16UC1": (1, 2, cv2.COLOR_GRAY2RGB),
}


def _require_rosbags() -> None:
    try:
        import rosbags  # noqa: F401
    except ModuleNotFoundError:
        raise PlissInputError("reading ROS bags needs rosbags, not installed; "
                              "pip install 'pliss[ros]'") from None


def _bag_errors() -> tuple[type[BaseException], ...]:
    _require_rosbags()
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError

    return (AnyReaderError, Reader1Error, Reader2Error, SerdeError, sqlite3.Error,
            struct.error, EOFError,
            OSError, IndexError, KeyError, ValueError)


SIM_CLOCK_GAP = 86400.0
"""Seconds between header stamps and record times beyond which the stamps run on a clock of
their own (a simulation's, from 0, recorded on the wall clock)."""


def stamp_seconds(header, record_time_ns: int, *, sim_clock: bool = False) -> float:
    """``header.stamp`` in seconds, or the record time when the stamp is unset (zero); on a
    ``sim_clock`` (the stamps on a clock of their own) a zero stamp is the clock's start."""
    stamp = header.stamp
    if stamp.sec == 0 and stamp.nanosec == 0 and not sim_clock:
        return record_time_ns * 1e-9
    return stamp.sec + stamp.nanosec * 1e-9


def _first_header(msg, kind: str):
    if kind == TF_TYPE:
        return msg.transforms[0].header if len(msg.transforms) else None
    return getattr(msg, "header", None)


def image_to_rgb(msg, msgtype: str) -> tuple[np.ndarray | None, str]:
    """Decode an Image or CompressedImage message to ``(H, W, 3)`` uint8 RGB.

    Returns ``(None, reason)`` for an image that cannot be decoded, so it can be counted.
    """
    if msgtype.endswith("CompressedImage"):
        data = np.frombuffer(msg.data, dtype=np.uint8)
        if "compressedDepth" in str(getattr(msg, "format", "")):
            # image_transport's compressedDepth: a 12-byte header (format, depth quantisation)
            # before a 16-bit PNG, scaled here as every 16-bit image is.
            depth = cv2.imdecode(data[12:], cv2.IMREAD_UNCHANGED)
            if depth is None or depth.ndim != 2:
                return None, "compressedDepth image failed to decode"
            return cv2.cvtColor(eight_bit(depth), cv2.COLOR_GRAY2RGB), ""
        bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
        if bgr is None:
            return None, "compressed image failed to decode"
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), ""
    if msg.encoding not in ENCODINGS:
        return None, f"unsupported image encoding {msg.encoding!r}"
    channels, depth, conversion = ENCODINGS[msg.encoding]
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if height * width == 0 or step < width * channels * depth or len(data) < height * step:
        return None, "raw image data shorter than height * step"
    rows = data[: height * step].reshape(height, step)[:, : width * channels * depth]
    if depth == 2:  # scaled by its own largest value, as a 16-bit image file is
        rows = eight_bit(rows.view(">u2" if bool(msg.is_bigendian) else "<u2"))
    image = rows.reshape(height, width, channels)
    if conversion is None:
        return np.ascontiguousarray(image), ""
    return cv2.cvtColor(image if channels > 1 else image[..., 0], conversion), ""


def _pose_of(msg, msgtype: str) -> np.ndarray | None:
    """``[x, y, yaw]`` of a pose or odometry message; None when its quaternion is zero."""
    pose = msg.pose if msgtype.endswith("PoseStamped") else msg.pose.pose
    q = pose.orientation
    if not has_rotation(q):
        return None
    rotation = quaternion_matrix(q.x, q.y, q.z, q.w)
    return np.array([pose.position.x, pose.position.y,
                     np.arctan2(rotation[1, 0], rotation[0, 0])])


class BagRecording:
    """A ROS1 or ROS2 bag opened for import.

    Parameters
    ----------
    path : path-like
        A ROS1 ``.bag`` file, or a ROS2 bag folder (its ``.db3``/``.mcap`` file also works).
    image_topic, scan_topic, odom_topic : str, optional
        Topics to use; default: the only one of the right type (absent if there is none).
    base_frame : str, optional
        The robot's frame for mounts; default the odometry's ``child_frame_id`` or
        ``base_link``.
    """

    def __init__(self, path: str | os.PathLike, *, image_topic: str | None = None,
                 scan_topic: str | None = None, odom_topic: str | None = None,
                 base_frame: str | None = None):
        path = Path(path)
        if path.suffix in (".db3", ".mcap") and (path.parent / "metadata.yaml").exists():
            path = path.parent
        if not path.exists():
            raise PlissInputError("no such bag file or folder", source=str(path))
        self.path = path
        self.name = str(path)
        self.base_frame = base_frame
        with self._open() as reader:
            self.topics = {name: info.msgtype for name, info in reader.topics.items()}
            counts = {name: info.msgcount for name, info in reader.topics.items()}
        self.image_topic = self._choose("image_topic", image_topic, IMAGE_TYPES)
        self.scan_topic = self._choose("scan_topic", scan_topic, SCAN_TYPES)
        self.odom_topic = self._choose("odom_topic", odom_topic, POSE_TYPES)
        self.has_images = self.image_topic is not None
        self.expected_frames = counts.get(self.image_topic) if self.has_images else None
        self.tracks = Tracks()

    @contextlib.contextmanager
    def _open(self) -> Iterator:
        _require_rosbags()
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        try:
            reader = AnyReader([self.path], default_typestore=get_typestore(Stores.LATEST))
            reader.open()
        except _bag_errors() as exc:
            hint = "; a truncated ROS1 bag must be reindexed first" if self.path.is_file() else ""
            raise PlissInputError(f"cannot open the bag ({type(exc).__name__}: {exc}){hint}",
                                  source=self.name) from None
        try:
            yield reader
        finally:
            reader.close()

    def _listing(self) -> str:
        return ", ".join(f"{name} ({kind})" for name, kind in sorted(self.topics.items()))

    def _choose(self, option: str, topic: str | None, types: tuple[str, ...]) -> str | None:
        if topic is not None:
            if topic not in self.topics:
                raise PlissInputError(f"{option}: no topic {topic!r}; the bag has: "
                                      f"{self._listing()}", source=self.name)
            if self.topics[topic] not in types:
                raise PlissInputError(f"{option}: topic {topic!r} is {self.topics[topic]}, "
                                      f"expected one of {', '.join(types)}", source=self.name)
            return topic
        found = sorted(name for name, kind in self.topics.items() if kind in types)
        if len(found) > 1:
            raise PlissInputError(
                f"{option}: several topics of type {' or '.join(types)}: {', '.join(found)}; "
                f"choose one (--{option.replace('_', '-')})", source=self.name)
        return found[0] if found else None

    def read(self, spool: ScanSpool, stride: int) -> Iterator[FrameItem]:
        """One pass over the bag: yield every ``stride``-th image; file the rest on the way.

        Poses, scans (into ``spool``), transforms and camera info fill :attr:`tracks`, which is
        complete once the iterator is exhausted. Images skipped by the stride are not decoded.
        """
        self.tracks = tracks = Tracks()
        tf_topics = [t for t, kind in self.topics.items() if kind == TF_TYPE]
        info_topics = sorted(t for t, kind in self.topics.items() if kind == INFO_TYPE)
        info_topic = self._camera_info_topic(info_topics)
        wanted = {self.image_topic, self.odom_topic, self.scan_topic, info_topic, *tf_topics}
        tree, times, poses, tf_poses = TransformTree(), [], [], {}
        laser_frame = camera_frame = None
        errors = _bag_errors()
        with self._open() as reader:
            connections = [c for c in reader.connections if c.topic in wanted]
            sim_clock = _stamps_on_own_clock(reader, connections, _bag_errors())
            if sim_clock:
                tracks.notes.append("header stamps run on a clock of their own (a simulation's): "
                                    "a zero stamp is its start, not unset")
            stream = reader.messages(connections=connections)
            count, image_index = 0, -1
            while True:
                try:
                    connection, record_ns, raw = next(stream)
                    topic, kind = connection.topic, connection.msgtype
                    if topic == self.image_topic:
                        image_index += 1
                        if image_index % stride:
                            continue
                    msg = reader.deserialize(raw, kind)
                except StopIteration:
                    break
                except errors as exc:
                    raise PlissInputError(f"truncated or corrupt bag after {count} messages "
                                          f"({type(exc).__name__}: {exc})",
                                          source=self.name) from None
                count += 1
                if topic == self.image_topic:
                    camera_frame = camera_frame or msg.header.frame_id.lstrip("/")
                    image, reason = image_to_rgb(msg, kind)
                    t = stamp_seconds(msg.header, record_ns, sim_clock=sim_clock)
                    yield FrameItem(t, image, str(image_index), reason, image_index)
                elif kind == TF_TYPE:
                    for transform in msg.transforms:
                        tree.add(transform, static=topic.endswith("tf_static"))
                        child = transform.child_frame_id.lstrip("/")
                        if not topic.endswith("tf_static"):
                            tf_poses.setdefault(child, []).append(
                                (transform.header.frame_id.lstrip("/"),
                                 stamp_seconds(transform.header, record_ns,
                                               sim_clock=sim_clock), transform.transform))
                elif topic == self.odom_topic:
                    pose = _pose_of(msg, kind)
                    if pose is None:
                        tracks.skipped["poses with a zero quaternion (no orientation)"] += 1
                        continue
                    times.append(stamp_seconds(msg.header, record_ns, sim_clock=sim_clock))
                    poses.append(pose)
                    if self.base_frame is None and kind.endswith("Odometry"):
                        self.base_frame = msg.child_frame_id.lstrip("/") or None
                elif topic == self.scan_topic:
                    if tracks.laser is None:
                        laser_frame = msg.header.frame_id.lstrip("/")
                        tracks.laser = LaserInfo(
                            angle_min=float(msg.angle_min), n_beams=len(msg.ranges),
                            angle_increment=float(msg.angle_increment),
                            range_min=float(msg.range_min), range_max=float(msg.range_max))
                    spool.append(stamp_seconds(msg.header, record_ns, sim_clock=sim_clock),
                                 msg.ranges, source=f"{self.name} topic {topic}")
                elif topic == info_topic and tracks.hfov is None:
                    fx = (msg.K if hasattr(msg, "K") else msg.k)[0]  # ROS1 spells it K
                    if fx > 0:
                        tracks.hfov = float(2.0 * np.arctan(0.5 * msg.width / fx))
        base = self.base_frame or "base_link"
        counted: set[str] = set()  # edges whose unoriented samples the skipped poses count
        if times:
            tracks.poses = PoseTrack(np.asarray(times), np.asarray(poses))
        else:  # the base frame's path composed along /tf (odom -> base, map -> odom, ...)
            tf_times, tf_path, chain, unoriented = tf_pose_track(tf_poses, tree, base)
            if unoriented:
                tracks.skipped["/tf poses with a zero quaternion (no orientation)"] += unoriented
            counted = {f"{parent} -> {child}" for child in chain
                       for parent, _, _ in tf_poses.get(child, ())}
            if tf_times is not None and len(tf_times):
                tracks.poses = PoseTrack(tf_times, tf_path)
                tracks.notes.append(f"poses from /tf: {base!r} in {chain[-1]!r} through "
                                    + " -> ".join(reversed(chain)))
        tracks.notes.extend(f"{count} transform(s) {edge} with a zero quaternion ignored"
                            for edge, count in tree.ignored.items() if edge not in counted)
        if camera_frame:
            tracks.camera_mount = tree.mount(base, camera_frame, optical=None, notes=tracks.notes)
        if laser_frame and tracks.laser is not None:
            mount = tree.mount(base, laser_frame, optical=False, notes=tracks.notes)
            tracks.laser = LaserInfo(**{**tracks.laser.__dict__, "mount": mount})
        tracks.notes.append(f"topics: image {self.image_topic}, scan {self.scan_topic}, "
                            f"pose {self.odom_topic}, camera_info {info_topic}")

    def _camera_info_topic(self, candidates: list[str]) -> str | None:
        if self.image_topic is not None:
            namespace = self.image_topic.rsplit("/", 1)[0]
            near = [t for t in candidates if t.rsplit("/", 1)[0] == namespace]
            if len(near) == 1:
                return near[0]
        return candidates[0] if len(candidates) == 1 else None


CLOCK_LOOK = 200
"""Messages the first look at a bag's clock reads at most."""


def _stamps_on_own_clock(reader, connections, errors) -> bool:
    """Whether the bag's first set header stamp (``tf_static`` aside: latched, it may be days
    old) is a simulation's clock recorded on the wall clock: under ``SIM_CLOCK_GAP`` seconds
    while its record time is more than that later. A cheap first look, ``CLOCK_LOOK``
    messages at most; a damaged bag is left to the full pass to report."""
    moving = [c for c in connections if not c.topic.endswith("tf_static")]
    try:
        for count, (connection, record_ns, raw) in enumerate(
                reader.messages(connections=moving)):
            if count >= CLOCK_LOOK:
                break
            header = _first_header(reader.deserialize(raw, connection.msgtype),
                                   connection.msgtype)
            if header is not None and (header.stamp.sec or header.stamp.nanosec):
                stamp = header.stamp.sec + header.stamp.nanosec * 1e-9
                return stamp < SIM_CLOCK_GAP < record_ns * 1e-9 - stamp
    except errors:
        pass
    return False
