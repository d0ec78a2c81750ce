"""CARMEN log files, as the Radish repository stores them.

One message per line: ``NAME fields... ipc_timestamp ipc_hostname logger_timestamp``; ``#``
starts a comment. Read here (the CARMEN logfile format):

- ``FLASER``/``RLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta``:
  the old front/rear laser message, 180 degrees starting at -90 degrees with CARMEN's
  beam-count conventions (``carmen_laser_get_fov`` / ``get_angle_increment``);
- ``ROBOTLASER1``/``ROBOTLASER2 laser_type start_angle field_of_view angular_resolution
  maximum_range accuracy remission_mode num_readings [ranges] num_remissions [remissions]
  laser_pose_x laser_pose_y laser_pose_theta robot_pose_x robot_pose_y robot_pose_theta
  laser_tv laser_rv forward_safety_dist side_safety_dist turn_axis``;
- ``ODOM x y theta tv rv accel``;
- ``PARAM name value``: kept (the front laser's maximum range and offset are read from them).

Every other message type is skipped and counted by name. A malformed line raises naming its
line number. Ranges at or beyond the maximum range become ``inf`` (no return), as in
``sensor_msgs/LaserScan``. Images sit beside the log, one file per frame, named by timestamp.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.images import ImageFolderRecording, list_images
from pliss.io.recording import FrameItem, PoseTrack, ScanSpool, Tracks
from pliss.io.sequence import LaserInfo, Mount

LASERS = {"front": ("FLASER", "ROBOTLASER1"), "rear": ("RLASER", "ROBOTLASER2")}
POSE_SOURCES = ("laser", "odom")
ODOM_FIELDS = 6
DEFAULT_MAX_RANGE = 80.0  # what CARMEN's reader assumes for FLASER lines


def laser_fov(n_beams: int) -> float:
    """CARMEN's field of view (radians) of an old-format laser line with ``n_beams`` readings."""
    degrees = {181: 180.0, 180: 179.0, 361: 180.0, 360: 179.5, 401: 100.0, 400: 99.75}
    return np.deg2rad(degrees.get(n_beams, 180.0))


def laser_increment(n_beams: int) -> float:
    """CARMEN's beam spacing (radians) of an old-format laser line."""
    if n_beams in (180, 181):
        return np.pi / 180.0
    if n_beams in (360, 361):
        return np.pi / 360.0
    if n_beams in (400, 401):
        return np.pi / 720.0
    return laser_fov(n_beams) / (n_beams - 1)


class _Line:
    """Tokens of one log line, read left to right, errors naming the line."""

    def __init__(self, tokens: list[str], number: int, source: str):
        self.tokens, self.number, self.source, self.at = tokens, number, source, 1

    def fail(self, what: str) -> PlissInputError:
        got = self.tokens[self.at] if self.at < len(self.tokens) else "end of line"
        return PlissInputError(f"line {self.number} ({self.tokens[0]}): expected {what} at "
                               f"field {self.at}, got {got!r}", source=self.source)

    def floats(self, count: int, what: str, finite: bool = True) -> np.ndarray:
        """The next ``count`` numbers (finite unless ``finite`` is False: range readings)."""
        chunk = self.tokens[self.at : self.at + count]
        if len(chunk) < count:
            raise PlissInputError(
                f"line {self.number} ({self.tokens[0]}): expected {count} value(s) for {what} "
                f"from field {self.at}, but the line ends after {len(chunk)}", source=self.source)
        values = np.empty(count)
        for k, token in enumerate(chunk):  # name the very field that is wrong
            try:
                values[k] = float(token)
                ok = not finite or np.isfinite(values[k])
            except ValueError:
                ok = False
            if not ok:
                self.at += k
                raise self.fail(f"a finite number ({what})" if finite else what)
        self.at += count
        return values

    def count(self, what: str) -> int:
        value = self.floats(1, what)[0]
        if value < 0 or value != int(value):
            self.at -= 1
            raise self.fail(what)
        return int(value)

    def timestamp(self) -> float:
        """``ipc_timestamp ipc_hostname logger_timestamp`` ending the line; returns the first."""
        t = self.floats(1, "ipc_timestamp")[0]
        self.at += 1  # hostname
        self.floats(1, "logger_timestamp")
        if self.at != len(self.tokens):
            raise self.fail("the end of the line")
        return float(t)


class CarmenRecording:
    """A CARMEN log (and the images beside it) opened for import.

    Parameters
    ----------
    path : path-like
        The ``.log``/``.clf`` file.
    images : path-like, optional
        Folder of images named by timestamp; default: the log's own folder if it holds
        images, else none.
    image_timestamps : path-like, optional
        A ``file,t`` CSV giving the images' timestamps instead of their names.
    time_unit : str
        Unit of the timestamps in image file names (``s``, ``ms``, ``us``, ``ns``, or
        ``clock`` for a date and time of day; :func:`pliss.io.images.time_from_name`).
    laser : {"front", "rear"}
        FLASER/ROBOTLASER1 or RLASER/ROBOTLASER2; lines of the other laser are counted as skipped.
    pose : {"laser", "odom"}
        Robot poses from the laser lines (``x y theta`` / ``laser_pose``, the pose corrected logs
        carry; the laser then sits at the robot's origin) or from the ODOM lines.
    """

    def __init__(self, path: str | os.PathLike, *, images: str | os.PathLike | None = None,
                 image_timestamps: str | os.PathLike | None = None, time_unit: str = "s",
                 laser: str = "front", pose: str = "laser"):
        self.path = Path(path)
        self.name = str(self.path)
        if not self.path.is_file():
            raise PlissInputError("no such CARMEN log", source=self.name)
        with self.path.open("rb") as head:  # text, if not UTF-8 (old logs hold Latin-1)
            if b"\x00" in head.read(65536):
                raise PlissInputError("a binary file (NUL bytes), not a CARMEN log",
                                      source=self.name)
        if laser not in LASERS or pose not in POSE_SOURCES:
            raise PlissInputError(f"laser/pose: expected one of {list(LASERS)} / "
                                  f"{list(POSE_SOURCES)}, got {laser!r} / {pose!r}")
        self.laser_names, self.pose_source = LASERS[laser], pose
        self.side = laser
        folder = Path(images) if images is not None else self.path.parent
        self._images = None
        if images is not None or list_images(folder):
            self._images = ImageFolderRecording(folder, timestamps=image_timestamps,
                                                time_unit=time_unit)
        self.has_images = self._images is not None
        self.expected_frames = self._images.expected_frames if self._images else None
        self.params: dict[str, str] = {}
        self.tracks = Tracks()

    def read(self, spool: ScanSpool, stride: int) -> Iterator[FrameItem]:
        """Read the log (scans into ``spool``, poses, parameters), then yield the images."""
        self.tracks = self._read_log(spool)
        if self._images is not None:
            yield from self._images.read(spool, stride)

    def _read_log(self, spool: ScanSpool) -> Tracks:
        tracks = Tracks()
        laser_times, laser_poses, odom_times, odom_poses = [], [], [], []
        configs = []
        with self.path.open(encoding="utf-8", errors="replace") as handle:
            for number, text in enumerate(handle, start=1):
                tokens = text.split()
                if not tokens or tokens[0].startswith("#"):
                    continue
                line, kind = _Line(tokens, number, self.name), tokens[0]
                if kind == "PARAM":
                    if len(tokens) < 3:
                        raise line.fail("a parameter name and value")
                    value = tokens[2:-3] if len(tokens) >= 6 else tokens[2:]
                    self.params[tokens[1]] = " ".join(value)
                elif kind == "ODOM":
                    pose = line.floats(3, "x y theta")
                    line.floats(ODOM_FIELDS - 3, "tv rv accel", finite=False)  # unused
                    odom_times.append(line.timestamp())
                    odom_poses.append(pose)
                elif kind in self.laser_names:
                    t, pose, ranges, config = self._laser(line, kind)
                    configs.append(config)
                    ranges = np.where(ranges >= config[2], np.inf, ranges)
                    laser_times.append(t)
                    laser_poses.append(pose)
                    spool.append(t, ranges, source=f"{self.name}, line {number}")
                else:
                    tracks.skipped[f"{kind} messages"] += 1
        wanted = laser_times if self.pose_source == "laser" else odom_times
        if not wanted:
            lines = "/".join(self.laser_names) if self.pose_source == "laser" else "ODOM"
            skipped = ", ".join(f"{n} {k}" for k, n in tracks.skipped.items()) or "none"
            raise PlissInputError(f"no {lines} line to take the poses from (--pose "
                                  f"{self.pose_source}, --laser {self.side}); other lines read: "
                                  f"{skipped}", source=self.name)
        if configs:
            tracks.laser = self._laser_info(configs[0], spool.n_beams)
        if self.pose_source == "laser" and laser_times:
            tracks.poses = PoseTrack(np.asarray(laser_times), np.asarray(laser_poses))
        elif self.pose_source == "odom" and odom_times:
            tracks.poses = PoseTrack(np.asarray(odom_times), np.asarray(odom_poses))
        tracks.notes.append(f"poses from the {self.pose_source} lines, laser {self.side}")
        return tracks

    def _laser(self, line: _Line, kind: str):
        if kind.startswith("ROBOTLASER"):
            line.floats(1, "laser_type", finite=False)
            start, _, increment, max_range = line.floats(4, "start_angle fov resolution max_range")
            line.floats(2, "accuracy remission_mode", finite=False)
            ranges = line.floats(line.count("num_readings"), "range readings", finite=False)
            line.floats(line.count("num_remissions"), "remission values", finite=False)
            laser_pose = line.floats(3, "laser_pose x y theta")
            line.floats(3, "robot_pose x y theta", finite=False)  # unused: the laser's pose
            line.floats(5, "laser_tv laser_rv forward_safety_dist side_safety_dist turn_axis",
                        finite=False)
            config = (float(start), float(increment), float(max_range))
        else:
            n_readings = line.count("num_readings")
            if n_readings < 2:
                line.at -= 1
                raise line.fail("at least 2 range readings (num_readings)")
            ranges = line.floats(n_readings, "range readings", finite=False)
            laser_pose = line.floats(3, "x y theta")
            line.floats(3, "odom_x odom_y odom_theta", finite=False)  # unused
            max_range = self._param((f"robot_{self.side}_laser_max",
                                     f"laser_{self.side}_laser_max_range"), DEFAULT_MAX_RANGE)
            config = (-np.pi / 2.0, laser_increment(len(ranges)), max_range)
        t = line.timestamp()
        return t, laser_pose, ranges, config

    def _param(self, names: tuple[str, ...], default: float) -> float:
        for name in names:
            if name in self.params:
                try:
                    return float(self.params[name])
                except ValueError:
                    raise PlissInputError(f"PARAM {name}: expected a number, got "
                                          f"{self.params[name]!r}", source=self.name) from None
        return default

    def _laser_info(self, config, n_beams: int) -> LaserInfo:
        start, increment, max_range = config
        mount = Mount()
        if self.pose_source == "odom":
            offset = self._param((f"robot_{self.side}laser_offset",), 0.0)
            mount = Mount(x=offset if self.side == "front" else -offset,
                          yaw=0.0 if self.side == "front" else np.pi)
        return LaserInfo(angle_min=float(start), angle_increment=float(increment),
                         n_beams=int(n_beams), range_min=0.0, range_max=float(max_range),
                         mount=mount)
