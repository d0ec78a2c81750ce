"""``pliss import``: a real recording in, a Sequence folder out."""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from pliss.cli.types import non_negative_number, number_in, positive_int
from pliss.errors import PlissInputError
from pliss.io.atomic import check_replaceable, make_parent, sync_folder, warn_leftovers

FORMATS = ("images", "video", "carmen", "rosbag")


# Options each format reads; another format given one would ignore it (refused instead).
FORMAT_OPTIONS = {
    "image_topic": ("rosbag",), "scan_topic": ("rosbag",), "odom_topic": ("rosbag",),
    "base_frame": ("rosbag",), "timestamps": ("images", "carmen", "video"),
    "frame_rate": ("images",),
    "images": ("carmen",), "laser": ("carmen",), "pose": ("carmen",),
}
DEFAULTS = {"laser": "front", "pose": "laser", "time_unit": "s"}  # the parser's too


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", help="folder, video file, CARMEN log or bag")
    parser.add_argument("--format", required=True, choices=FORMATS)
    parser.add_argument("--out", required=True, help="the Sequence folder to write (a folder "
                        "of Sequences for an images tree with one folder per home/floor)")
    parser.add_argument("--image-topic", help="bag: image topic (default: the only one)")
    parser.add_argument("--scan-topic", help="bag: LaserScan topic (default: the only one)")
    parser.add_argument("--odom-topic", help="bag: Odometry/PoseStamped topic")
    parser.add_argument("--base-frame", help="bag: the robot's tf frame (default: odometry's "
                        "child frame, else base_link)")
    parser.add_argument("--labels", help="per-frame label CSV (key column file, frame or t, "
                        "and category); in an images tree, a file name looked up in each folder")
    parser.add_argument("--map", help="map_server YAML to copy into the Sequence")
    parser.add_argument("--trajectory", help="TUM trajectory file giving the poses")
    parser.add_argument("--stride", type=positive_int, default=1, help="keep every K-th image")
    parser.add_argument("--timestamps", help="images, carmen: file,t CSV of image times (in "
                        "an images tree: a file name looked up in each folder); video: "
                        "frame,t CSV (frames from 0)")
    parser.add_argument("--frame-rate", type=number_in(1e-3, 1e4, closed_low=True,
                                                        closed_high=True),
                        help="images: frames at this rate (Hz, 0.001 to 10,000)")
    parser.add_argument("--time-unit", default=DEFAULTS["time_unit"],
                        choices=("s", "ms", "us", "ns", "clock"),  # NAME_TIME_UNITS
                        help="images, carmen: unit of the last number in an image's file "
                             "name; clock: its time of day HH-MM-SS[.fff] (or HHMMSS), after "
                             "an optional date YYYY-MM-DD (seconds since 1970, UTC); undated "
                             "names of a recording through midnight are ordered across it")
    parser.add_argument("--images", help="carmen: folder of images named by timestamp")
    parser.add_argument("--laser", default=DEFAULTS["laser"], choices=("front", "rear"),
                        help="carmen: FLASER/ROBOTLASER1 (front) or RLASER/ROBOTLASER2 (rear)")
    parser.add_argument("--pose", default=DEFAULTS["pose"], choices=("laser", "odom"),
                        help="carmen: poses from the laser lines or the ODOM lines")
    parser.add_argument("--hfov-deg", type=number_in(0.0, 180.0),
                        help="camera horizontal field of view in degrees, in (0, 180), when "
                             "the recording has no CameraInfo")
    parser.add_argument("--scan-tolerance", type=non_negative_number, default=0.05,
                        help="seconds between a frame and its nearest scan at most")
    parser.add_argument("--max-pose-gap", type=non_negative_number, default=1.0,
                        help="seconds: no pose is interpolated across a longer gap")
    parser.add_argument("--drop-unsynced", action="store_true",
                        help="drop frames without a pose or scan (default: keep, with nan)")
    parser.add_argument("--png", default="fast", choices=("fast", "compact", "small"),
                        help="frame PNG preset: fast (unfiltered, largest), compact (about "
                        "half the size, a quarter the speed), small (zlib 6, slowest)")


def _recording(args: argparse.Namespace, source: Path, *, timestamps=None):
    if args.format == "images":
        from pliss.io.images import ImageFolderRecording

        return ImageFolderRecording(source, timestamps=timestamps, frame_rate=args.frame_rate,
                                    time_unit=args.time_unit)
    if args.format == "video":
        from pliss.io.video import VideoRecording

        return VideoRecording(source, timestamps=timestamps)
    if args.format == "carmen":
        from pliss.io.carmen import CarmenRecording

        return CarmenRecording(source, images=args.images, image_timestamps=timestamps,
                               time_unit=args.time_unit, laser=args.laser, pose=args.pose)
    from pliss.io.rosbag import BagRecording

    return BagRecording(source, image_topic=args.image_topic, scan_topic=args.scan_topic,
                        odom_topic=args.odom_topic, base_frame=args.base_frame)


def _import_one(args, source: Path, out: Path, *, labels, timestamps,
                shown: Path | None = None) -> str:
    """Import one recording into the Sequence ``out``; returns its summary (what it wrote,
    named as ``shown`` when given), to print once it is in place."""
    from tqdm import tqdm

    from pliss.io.importer import import_recording
    from pliss.io.tum import read_tum

    recording = _recording(args, source, timestamps=timestamps)
    trajectory = read_tum(args.trajectory) if args.trajectory else None
    total = recording.expected_frames
    if total is not None and args.stride > 1:
        total = -(-total // args.stride)
    with tqdm(total=total, unit="frame", desc=source.name, disable=None) as bar:
        summary = import_recording(
            recording, out, trajectory=trajectory, labels=labels, map_yaml=args.map,
            stride=args.stride, scan_tolerance=args.scan_tolerance,
            max_pose_gap=args.max_pose_gap, drop_unsynced=args.drop_unsynced,
            hfov=None if args.hfov_deg is None else float(np.deg2rad(args.hfov_deg)),
            png=args.png, progress=bar.update)
    return (summary.format() if shown is None
            else dataclasses.replace(summary, out=str(shown)).format())


def _check_options(args: argparse.Namespace) -> None:
    for name, formats in FORMAT_OPTIONS.items():
        if getattr(args, name) not in (None, DEFAULTS.get(name)) and args.format not in formats:
            raise PlissInputError(f"--{name.replace('_', '-')}: read by --format "
                                  f"{' or '.join(formats)} only, not {args.format}")
    if args.timestamps is not None and args.frame_rate is not None:
        raise PlissInputError("--timestamps and --frame-rate both give the image times; give one")
    if args.time_unit != DEFAULTS["time_unit"] and (
            args.frame_rate is not None or args.timestamps is not None
            or args.format in ("video", "rosbag")):
        raise PlissInputError("--time-unit: the unit of times in image file names, which "
                              "--timestamps, --frame-rate, a video or a bag do not use")


def run(args: argparse.Namespace) -> int:
    _check_options(args)
    source, out = Path(args.source), Path(args.out)
    if not source.exists():
        raise PlissInputError("no such file or folder", source=str(source))
    if source.is_dir() and out.resolve().is_relative_to(source.resolve()):
        # its frames would be found as images of the recording by the next import or training
        raise PlissInputError(f"--out: {out} lies inside the recording's folder; write the "
                              "Sequence beside it", source=str(source))
    if args.format != "images" or not source.is_dir():
        print(_import_one(args, source, out, labels=args.labels, timestamps=args.timestamps))
        return 0
    from pliss.io.images import find_image_folders, list_images

    if list_images(source):
        print(_import_one(args, source, out, labels=args.labels, timestamps=args.timestamps))
        return 0
    folders = find_image_folders(source)
    if not folders:
        raise PlissInputError("no images in the folder or below it", source=str(source))
    # One folder per home/floor (VPC-like): one Sequence each, under --out. All are imported
    # into a staging folder inside --out first and moved in at the end (earlier Sequences
    # moved aside, and back if a move fails), so a failure leaves --out as it was.
    if (out / "sequence.json").exists() or (out.exists() and not out.is_dir()):
        raise PlissInputError("--out: an images tree imports one Sequence per folder into a "
                              "folder; this is a Sequence or a file", source=str(out))
    targets = [out / folder.relative_to(source) for folder in folders]
    for target in targets:
        check_replaceable(target, "sequence.json")
    created = not out.exists()
    make_parent(out)
    out.mkdir(exist_ok=True)
    warn_leftovers(out / "import-tree", prefix="import-tree")
    staging = Path(tempfile.mkdtemp(prefix=".import-tree.", suffix=".tmp", dir=out))
    summaries = []  # printed once every Sequence is in place: a later failure writes none
    try:
        for folder, target in zip(folders, targets, strict=True):
            def beside(name, folder=folder):
                return None if name is None else folder / Path(name).name
            summaries.append(_import_one(
                args, folder, staging / "new" / target.relative_to(out), shown=target,
                labels=beside(args.labels), timestamps=beside(args.timestamps)))
        # A folder nested in another moves with it: only the outermost targets move.
        outermost = [t for t in targets if not any(o in t.parents for o in targets)]
        _move_in(outermost, out, staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not any(out.iterdir()):
            out.rmdir()
        raise
    shutil.rmtree(staging, ignore_errors=True)
    for summary in summaries:
        print(summary)
    return 0


def _move_in(targets: list[Path], out: Path, staging: Path) -> None:
    """Move the staged Sequences onto ``targets``, all or none."""
    moved: list[tuple[Path, Path | None]] = []
    try:
        for target in targets:
            relative = target.relative_to(out)
            old = None
            if target.exists():
                old = staging / "old" / relative
                old.parent.mkdir(parents=True, exist_ok=True)
                os.replace(target, old)
            target.parent.mkdir(parents=True, exist_ok=True)
            moved.append((target, old))
            os.replace(staging / "new" / relative, target)  # each written whole and synced
            sync_folder(target.parent)
    except OSError as exc:
        for target, old in reversed(moved):
            if target.exists():
                shutil.rmtree(target)
            if old is not None:
                os.replace(old, target)
        raise PlissInputError(f"--out: cannot move the imported Sequences in ({exc}); nothing "
                              "was changed", source=str(out)) from None
