"""Recordings the I/O tests write themselves: bags, CARMEN logs, videos, image folders."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

N_BEAMS = 20
ANGLE_MIN, ANGLE_INC = -1.5, 0.15


def sample_image(k: int, height: int = 48, width: int = 64) -> np.ndarray:
    """A distinct ``(H, W, 3)`` uint8 RGB image per index (smooth, JPEG-friendly)."""
    y, x = np.mgrid[0:height, 0:width]
    r = (x * 4 + k * 10) % 256
    g = (y * 5 + k * 3) % 256
    b = np.full_like(x, (k * 37) % 256)
    return np.stack([r, g, b], axis=-1).astype(np.uint8)


def scan_ranges(k: int) -> np.ndarray:
    """``(N_BEAMS,)`` float32 ranges with a nan, +inf and -inf as LaserScan allows."""
    ranges = (1.0 + 0.1 * k + 0.01 * np.arange(N_BEAMS)).astype(np.float32)
    ranges[3], ranges[7], ranges[11] = np.nan, np.inf, -np.inf
    return ranges


def default_pose(t: float, t0: float) -> tuple[float, float, float]:
    """A pose linear in time whose yaw crosses +pi (so interpolation must unwrap it)."""
    yaw = 3.0 + 2.0 * (t - t0)
    return 0.5 * (t - t0), 0.2 * (t - t0), float((yaw + np.pi) % (2 * np.pi) - np.pi)


def _time(store, seconds: float):
    sec = int(np.floor(seconds))
    nanosec = round((seconds - sec) * 1e9)
    return store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


def _header(store, seconds: float, frame: str, ros1: bool):
    header = store.types["std_msgs/msg/Header"]
    if ros1:
        return header(seq=0, stamp=_time(store, seconds), frame_id=frame)
    return header(stamp=_time(store, seconds), frame_id=frame)


def _quat(store, yaw: float, pitch: float = 0.0):
    # yaw about z then pitch about y
    cy, sy, cp, sp = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    return store.types["geometry_msgs/msg/Quaternion"](
        x=-sy * sp, y=cy * sp, z=sy * cp, w=cy * cp)


def write_bag(path: Path, *, ros1: bool, storage: str = "sqlite3", compressed: bool = False,
              n_images: int = 6, image_times=None, odom_times=None, scan_times=None,
              extra_image_topic: bool = False, pose_fn=None, bad_image: int | None = None,
              height: int = 48, width: int = 64, tf: bool = True, t0: float = 1000.0,
              fx: float = 40.0, header_times=None, pose_as: str = "odom",
              version: int = 9, zero_rotations=(), zero_laser_rotation: bool = False) -> dict:
    """Write a bag; return what was written (times, poses, ranges, images).

    ``pose_as``: the robot poses as ``odom`` (nav_msgs/Odometry on /odom), ``pose``
    (geometry_msgs/PoseStamped on /robot_pose) or ``tf`` (odom -> base_link on /tf).
    ``zero_rotations``: indices of the pose samples written with an all-zero quaternion;
    ``zero_laser_rotation``: the laser's static transform written with one.
    """
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in store.types:
        from rosbags.typesys import get_types_from_msg
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                          "tf2_msgs/msg/TFMessage"))
    if image_times is None:
        image_times = t0 + 0.1 * np.arange(n_images)
    if odom_times is None:
        odom_times = t0 - 0.05 + 0.05 * np.arange(2 * n_images + 4)
    image_times = np.asarray(image_times)
    scan_times = image_times + 0.01 if scan_times is None else np.asarray(scan_times)
    pose_fn = pose_fn or (lambda t: default_pose(t, t0))
    T = store.types
    if ros1:
        from rosbags.rosbag1 import Writer
        writer = Writer(path)
        serialize = store.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer = Writer(path, version=version, storage_plugin=plugin)
        serialize = store.serialize_cdr
    image_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    # header stamps may differ from the record order (out-of-order arrivals)
    header_times = image_times if header_times is None else np.asarray(header_times)
    written = {"image_times": header_times, "odom_times": np.asarray(odom_times), "images": [],
               "scan_times": scan_times, "ranges": [], "poses": []}
    events = []
    for k, (t, stamp) in enumerate(zip(image_times, header_times, strict=True)):
        image = sample_image(k, height, width)
        written["images"].append(image)
        if compressed:
            _, buf = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
            data = np.frombuffer(buf, np.uint8).copy()
            if bad_image == k:
                data = np.frombuffer(b"not an image at all", np.uint8).copy()
            msg = T[image_type](header=_header(store, stamp, "camera_optical_frame", ros1),
                                format="png", data=data)
        else:
            msg = T[image_type](header=_header(store, stamp, "camera_optical_frame", ros1),
                                height=height, width=width, encoding="rgb8", is_bigendian=0,
                                step=width * 3, data=image.reshape(-1).copy())
        events.append((t, "/camera/image_raw", image_type, msg))
        if extra_image_topic:
            events.append((t, "/camera2/image_raw", image_type, msg))
    zero = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=0.0)
    for k, t in enumerate(odom_times):
        x, y, yaw = pose_fn(t)
        written["poses"].append((x, y, yaw))
        rotation = zero if k in zero_rotations else _quat(store, yaw)
        pose = T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=rotation)
        twist = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0, y=0, z=0),
                                             angular=T["geometry_msgs/msg/Vector3"](x=0, y=0, z=0))
        if pose_as == "pose":
            msg = T["geometry_msgs/msg/PoseStamped"](header=_header(store, t, "map", ros1),
                                                     pose=pose)
            events.append((t, "/robot_pose", "geometry_msgs/msg/PoseStamped", msg))
            continue
        if pose_as == "tf":
            moving = T["geometry_msgs/msg/TransformStamped"](
                header=_header(store, t, "odom", ros1), child_frame_id="base_link",
                transform=T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
                    rotation=rotation))
            events.append((t, "/tf", "tf2_msgs/msg/TFMessage",
                           T["tf2_msgs/msg/TFMessage"](transforms=[moving])))
            continue
        msg = T["nav_msgs/msg/Odometry"](
            header=_header(store, t, "odom", ros1), child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))
        events.append((t, "/odom", "nav_msgs/msg/Odometry", msg))
    for k, t in enumerate(scan_times):
        ranges = scan_ranges(k)
        written["ranges"].append(ranges)
        msg = T["sensor_msgs/msg/LaserScan"](
            header=_header(store, t, "laser", ros1), angle_min=ANGLE_MIN,
            angle_max=ANGLE_MIN + ANGLE_INC * (N_BEAMS - 1), angle_increment=ANGLE_INC,
            time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=30.0,
            ranges=ranges, intensities=np.zeros(0, np.float32))
        events.append((t, "/scan", "sensor_msgs/msg/LaserScan", msg))
    if tf:
        def stamped(parent, child, xyz, yaw, pitch=0.0):
            return T["geometry_msgs/msg/TransformStamped"](
                header=_header(store, t0, parent, ros1), child_frame_id=child,
                transform=T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
                    rotation=_quat(store, yaw, pitch)))
        # camera_link looks 0.3 rad left and 0.1 rad down; the optical frame turns z forward.
        optical = T["geometry_msgs/msg/TransformStamped"](
            header=_header(store, t0, "camera_link", ros1), child_frame_id="camera_optical_frame",
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=0, y=0, z=0),
                rotation=T["geometry_msgs/msg/Quaternion"](x=-0.5, y=0.5, z=-0.5, w=0.5)))
        static = T["tf2_msgs/msg/TFMessage"](transforms=[
            stamped("base_link", "camera_link", (0.2, 0.0, 1.1), 0.3, 0.1), optical,
            stamped("base_link", "laser", (0.1, 0.05, 0.3), 0.0)])
        if zero_laser_rotation:
            static.transforms[-1].transform.rotation = zero
        events.append((t0 - 1.0, "/tf_static", "tf2_msgs/msg/TFMessage", static))
    matrices = {"d": np.zeros(5), "k": np.array([fx, 0, width / 2, 0, fx, height / 2, 0, 0, 1.0]),
                "r": np.eye(3).ravel(), "p": np.zeros(12)}
    if ros1:  # ROS1 spells them D, K, R, P
        matrices = {name.upper(): value for name, value in matrices.items()}
    info = T["sensor_msgs/msg/CameraInfo"](
        header=_header(store, t0, "camera_optical_frame", ros1), height=height, width=width,
        distortion_model="plumb_bob", **matrices, binning_x=0, binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                  do_rectify=False))
    events.append((t0, "/camera/camera_info", "sensor_msgs/msg/CameraInfo", info))
    events.sort(key=lambda e: e[0])
    written["camera"] = {"x": 0.2, "z": 1.1, "yaw": 0.3, "pitch": 0.1}
    with writer:
        connections = {}
        for _, topic, kind, _ in events:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, kind, typestore=store)
        for k, (_, topic, kind, msg) in enumerate(events):
            record_ns = round(t0 * 1e9) + k * 1000  # strictly increasing record times
            writer.write(connections[topic], record_ns, serialize(msg, kind))
    return written
