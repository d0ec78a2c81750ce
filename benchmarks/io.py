"""Import speed and memory: a bag of 640x480 raw images plus laser scans into a Sequence.

Prints frames per second of ``pliss.io`` importing a ROS1 bag (wall clock, against the
300 frames/s target, and per CPU second, which a shared machine's load does not change), next
to the raw primitives measured in the same run (rosbags reading and deserialising the same
messages; OpenCV encoding the same frames as PNG), and the peak memory of imports of two bag
lengths, which must not grow with the length (the readers stream). ``--quick``: a tiny bag.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import cv2
import numpy as np

N_BEAMS = 720


def camera_like_image(k: int, height: int, width: int, rng: np.random.Generator) -> np.ndarray:
    """A smooth scene drifting sideways plus sensor noise: compresses like a camera frame."""
    y, x = np.mgrid[0:height, 0:width].astype(np.float32)
    shift = 3.0 * k
    r = 128 + 90 * np.sin((x + shift) / 37.0) * np.cos(y / 53.0)
    g = 128 + 80 * np.cos((x + shift) / 61.0 + y / 29.0)
    b = 100 + 60 * np.sin((x + y + shift) / 47.0)
    noise = rng.normal(0, 3.0, (height, width, 3)).astype(np.float32)
    return np.clip(np.stack([r, g, b], -1) + noise, 0, 255).astype(np.uint8)


def write_bench_bag(path: Path, n_frames: int, height: int, width: int) -> None:
    """A ROS1 bag: rgb8 images at 30 Hz, LaserScan at 30 Hz, Odometry at 60 Hz."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    rng = np.random.default_rng(0)
    images = [camera_like_image(k, height, width, rng) for k in range(8)]

    def header(t, frame):
        sec = int(t)
        return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=int((t - sec) * 1e9)), frame_id=frame)

    vec = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    twist = T["geometry_msgs/msg/TwistWithCovariance"](
        twist=T["geometry_msgs/msg/Twist"](linear=vec, angular=vec), covariance=np.zeros(36))
    with Writer(path) as writer:
        image_c = writer.add_connection("/camera/image_raw", "sensor_msgs/msg/Image",
                                        typestore=store)
        scan_c = writer.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        odom_c = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        t0 = 1000.0
        for k in range(n_frames):
            t = t0 + k / 30.0
            for j in range(2):
                to = t + j / 60.0
                pose = T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.1 * to, y=0.0, z=0.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0, y=0, z=0, w=1.0))
                odom = T["nav_msgs/msg/Odometry"](
                    header=header(to, "odom"), child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose,
                                                                   covariance=np.zeros(36)),
                    twist=twist)
                writer.write(odom_c, int(to * 1e9), store.serialize_ros1(odom,
                                                                         "nav_msgs/msg/Odometry"))
            image = T["sensor_msgs/msg/Image"](
                header=header(t, "camera"), height=height, width=width, encoding="rgb8",
                is_bigendian=0, step=3 * width, data=images[k % len(images)].reshape(-1))
            writer.write(image_c, int(t * 1e9) + 1,
                         store.serialize_ros1(image, "sensor_msgs/msg/Image"))
            ranges = (2.0 + np.sin(np.arange(N_BEAMS) / 50.0 + k)).astype(np.float32)
            scan = T["sensor_msgs/msg/LaserScan"](
                header=header(t + 0.005, "laser"), angle_min=-np.pi, angle_max=np.pi,
                angle_increment=2 * np.pi / N_BEAMS, time_increment=0.0, scan_time=1 / 30,
                range_min=0.05, range_max=30.0, ranges=ranges,
                intensities=np.zeros(0, np.float32))
            writer.write(scan_c, int(t * 1e9) + 2,
                         store.serialize_ros1(scan, "sensor_msgs/msg/LaserScan"))


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)  # all threads of this process
    return usage.ru_utime + usage.ru_stime


def import_bag(bag: Path, out: Path, png: str) -> tuple[float, float]:
    """``(frames per wall second, frames per CPU second)`` of one import."""
    from pliss.io.importer import import_recording
    from pliss.io.rosbag import BagRecording

    start, cpu = time.perf_counter(), _cpu_seconds()
    summary = import_recording(BagRecording(bag), out, png=png)
    elapsed, cpu = time.perf_counter() - start, _cpu_seconds() - cpu
    assert summary.scans == summary.frames
    return summary.frames / elapsed, summary.frames / cpu


def raw_read(bag: Path) -> float:
    """Messages per CPU second: rosbags reading and deserialising the image topic only."""
    from rosbags.highlevel import AnyReader

    start = _cpu_seconds()
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic == "/camera/image_raw"]
        count = 0
        for connection, _, raw in reader.messages(connections=wanted):
            reader.deserialize(raw, connection.msgtype)
            count += 1
    return count / (_cpu_seconds() - start)


def raw_encode(height: int, width: int, png: str, n: int = 30) -> float:
    """Frames per CPU second: cv2.imencode of the same PNG preset alone, one thread."""
    from pliss.io.importer import PNG_PRESETS

    rng = np.random.default_rng(1)
    image = camera_like_image(0, height, width, rng)
    start = _cpu_seconds()
    for _ in range(n):
        cv2.imencode(".png", image, list(PNG_PRESETS[png]))
    return n / (_cpu_seconds() - start)


def child_peak(bag: Path, out: Path) -> None:
    """Run in a subprocess: import once under tracemalloc; print peak bytes as JSON."""
    tracemalloc.start()
    import_bag(bag, out, "fast")
    _, peak = tracemalloc.get_traced_memory()
    rss_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"traced_peak": peak, "max_rss": rss_kib * 1024}))


def measure_peak(bag: Path, out: Path) -> dict:
    result = subprocess.run([sys.executable, __file__, "--child", str(bag), str(out)],
                            check=True, capture_output=True, text=True)
    return json.loads(result.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="tiny bag, smoke test")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child_peak(Path(args.child[0]), Path(args.child[1]))
        return 0
    height, width = (48, 64) if args.quick else (480, 640)
    short, long = (10, 20) if args.quick else (200, 800)
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        bags = {n: scratch / f"bench_{n}.bag" for n in (short, long)}
        for n, bag in bags.items():
            write_bench_bag(bag, n, height, width)
        read_rate = raw_read(bags[long])
        rows = []
        for png in ("fast", "compact"):
            fps, per_cpu = import_bag(bags[long], scratch / f"seq_{png}", png)
            encode = raw_encode(height, width, png)
            rows.append((f"import frames/s, png={png}", fps, "target", 300.0))
            rows.append((f"import frames/CPU-s, {png}", per_cpu, "rosbags read+deser./CPU-s",
                         read_rate))
            rows.append((f"import frames/CPU-s, {png}", per_cpu, "cv2 PNG encode/CPU-s", encode))
        peaks = {n: measure_peak(bag, scratch / f"peak_{n}") for n, bag in bags.items()}
    print(f"bag: {long} frames of {width}x{height} rgb8 + {N_BEAMS}-beam scans + odometry; "
          f"load average at the end {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'figure':<28} {'value':>10}  {'reference':<28} {'value':>10} {'ratio':>7}")
    for name, value, ref_name, ref in rows:
        print(f"{name:<28} {value:>10.1f}  {ref_name:<28} {ref:>10.1f} {value / ref:>7.2f}")
    for key in ("traced_peak", "max_rss"):
        a, b = peaks[short][key] / 2**20, peaks[long][key] / 2**20
        print(f"{key + f' MiB, {long} frames':<28} {b:>10.1f}  {f'{short} frames':<28} "
              f"{a:>10.1f} {b / a:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
