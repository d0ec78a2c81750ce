"""The Sequence writer: builds a Sequence folder under a temporary name, renamed when complete.

The format is described in ``docs/dataset-format.md``; :mod:`pliss.io.sequence` holds its
value types and reader (and re-exports this writer, so ``pliss.io.sequence.SequenceWriter``
keeps working).
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_directory
from pliss.io.image_file import write_image_file
from pliss.io.mapserver import GridGeometry, OccupancyMap, write_map
from pliss.io.sequence import (
    FORMAT_NAME,
    FORMAT_VERSION,
    FRAME_DIGITS,
    CameraInfo,
    FeatureMap,
    LaserInfo,
)
from pliss.io.sequence_fields import room_of_feature
from pliss.validation import check_label_names

ROW_STRIDE = 8
"""Rows of a frame's pixels that :meth:`SequenceWriter.frames_digest` hashes: one in so many."""


class SequenceWriter:
    """Write a Sequence into a temporary folder; it appears at ``path`` only when complete.

    Use as a context manager: on an exception nothing is left at ``path``.

    Examples
    --------
    >>> import numpy as np, tempfile, os, shutil
    >>> from pliss.io.sequence import Sequence
    >>> out = os.path.join(tempfile.mkdtemp(), "seq")
    >>> with SequenceWriter(out, n_frames=2, frame_rate=10.0) as w:
    ...     w.write_poses(np.array([0.0, 0.1]), np.zeros((2, 3)))
    >>> Sequence(out).poses.shape
    (2, 3)
    >>> shutil.rmtree(os.path.dirname(out))

    Streaming (a source whose length is unknown up front): pass ``n_frames=None``, write
    frames one by one as they are read, then call :meth:`set_n_frames` before the per-frame
    arrays. ``png_params`` are OpenCV ``imwrite`` flags for the frames (speed vs size).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        n_frames: int | None,
        frame_rate: float,
        camera: CameraInfo | None = None,
        laser: LaserInfo | None = None,
        label_names: tuple[str, ...] | list[str] = (),
        extra: dict | None = None,
        png_params: tuple[int, ...] = (),
    ):
        self.path = Path(path)
        self._png_params = [int(v) for v in png_params]
        self.meta = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "n_frames": None if n_frames is None else int(n_frames),
            "frame_rate": float(frame_rate),
            "label_names": list(check_label_names(label_names, "label_names")),
        }
        if camera is not None:
            self.meta["camera"] = asdict(camera)
        if laser is not None:
            self.meta["laser"] = asdict(laser)
        if extra:
            self.meta.update(extra)
        self._context = None
        self.tmp: Path | None = None
        self._pixel_digests: dict[int, bytes] = {}  # frame -> SHA-256 of its pixels

    def __enter__(self) -> SequenceWriter:
        self._context = atomic_directory(self.path, marker="sequence.json")
        self.tmp = self._context.__enter__()
        (self.tmp / "frames").mkdir()
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None and self.meta["n_frames"] is None:
            error = PlissInputError("streaming SequenceWriter: set_n_frames was never called")
            self._context.__exit__(PlissInputError, error, None)  # removes the temporary folder
            raise error
        if exc_type is None:
            frames = self.tmp / "frames"
            if not any(frames.iterdir()):
                frames.rmdir()
            (self.tmp / "sequence.json").write_text(
                json.dumps(self.meta, indent=2), encoding="utf-8"
            )
        return self._context.__exit__(exc_type, exc, tb)

    def set_n_frames(self, n_frames: int, *, frame_rate: float | None = None) -> None:
        """Fix the frame count (and rate) of a writer opened with ``n_frames=None``."""
        self.meta["n_frames"] = int(n_frames)
        if frame_rate is not None:
            self.meta["frame_rate"] = float(frame_rate)

    def set_camera(self, camera: CameraInfo) -> None:
        """Set the camera block once a streaming source has shown its first image."""
        self.meta["camera"] = asdict(camera)

    def reorder_frames(self, order: np.ndarray) -> None:
        """Renumber written frames: new frame ``k`` is old frame ``order[k]``.

        Written frames missing from ``order`` are deleted (a streaming importer writes frames
        as they come and drops or sorts them once it has seen them all).
        """
        folder = self.tmp / "frames"
        keep = {f"{int(old):0{FRAME_DIGITS}d}.png" for old in order}
        for path in folder.iterdir():
            if path.name not in keep:
                path.unlink()
        for name in keep:
            os.replace(folder / name, folder / f"old-{name}")
        for new, old in enumerate(order):
            name = f"{int(old):0{FRAME_DIGITS}d}.png"
            os.replace(folder / f"old-{name}", folder / f"{new:0{FRAME_DIGITS}d}.png")
        self._pixel_digests = {new: self._pixel_digests[int(old)]
                               for new, old in enumerate(order) if int(old) in
                               self._pixel_digests}

    def frames_digest(self) -> str | None:
        """16 hex digits of SHA-256 over the written frames' pixels (every eighth row) in
        frame order (None without frames): what tells two recordings apart, whatever their
        PNG settings."""
        if not self._pixel_digests:
            return None
        combined = hashlib.sha256()
        for frame in sorted(self._pixel_digests):
            combined.update(self._pixel_digests[frame])
        return combined.hexdigest()[:16]

    def _check_length(self, name: str, n: int) -> None:
        if self.meta["n_frames"] is None:
            raise PlissInputError(f"{name}: call set_n_frames before writing per-frame arrays")
        if n != self.meta["n_frames"]:
            raise PlissInputError(f"{name}: expected {self.meta['n_frames']} frames, got {n}")

    def write_poses(self, times: np.ndarray, poses: np.ndarray) -> None:
        """Write ``times`` ``(T,)`` s and ``poses`` ``(T, 3)`` ``[x m, y m, yaw rad]``, the yaw
        wrapped into ``[-pi, pi)`` (a trajectory's wrapping can round to ``+pi``)."""
        from pliss.io.sync import wrap_angle

        self._check_length("poses", len(poses))
        try:
            poses = np.array(poses, dtype=float)
        except (TypeError, ValueError):
            poses = None
        if poses is None or poses.ndim != 2 or poses.shape[1:] != (3,):
            got = "no array" if poses is None else poses.shape
            raise PlissInputError(f"poses: expected shape ({self.meta['n_frames']}, 3) "
                                  f"[x, y, yaw], got {got}")
        poses[:, 2] = wrap_angle(poses[:, 2])
        with (self.tmp / "poses.csv").open("w", newline="", encoding="utf-8") as handle:
            out = csv.writer(handle)
            out.writerow(("frame", "t", "x", "y", "yaw"))
            for k, (t, (x, y, yaw)) in enumerate(zip(times, poses, strict=True)):
                out.writerow((k, repr(float(t)), repr(float(x)), repr(float(y)), repr(float(yaw))))

    def write_labels(self, room_ids: np.ndarray, categories: list[str] | np.ndarray) -> None:
        """Write the robot's room id ``(T,)`` int and category ``(T,)`` str per frame."""
        self._check_length("labels", len(room_ids))
        check_label_names(dict.fromkeys(str(c) for c in categories), "categories")
        with (self.tmp / "labels.csv").open("w", newline="", encoding="utf-8") as handle:
            out = csv.writer(handle)
            out.writerow(("frame", "room_id", "category"))
            for k, (room, category) in enumerate(zip(room_ids, categories, strict=True)):
                out.writerow((k, int(room), str(category)))

    def write_scans(self, ranges: np.ndarray, laser: LaserInfo) -> None:
        """Write ``ranges`` ``(T, B)`` metres and set the laser parameters."""
        self._check_length("scans", len(ranges))
        np.savez_compressed(
            self.tmp / "scans.npz",
            ranges=np.asarray(ranges),
            angle_min=laser.angle_min,
            angle_increment=laser.angle_increment,
            range_min=laser.range_min,
            range_max=laser.range_max,
        )
        self.meta["laser"] = asdict(laser)

    def write_map(self, grid: OccupancyMap) -> None:
        """Write the occupancy map as ``map.yaml`` and ``map.pgm`` (map_server, trinary)."""
        write_map(self.tmp / "map.yaml", grid)

    def write_rooms(self, rooms: list[dict]) -> None:
        """Write rooms (dicts with ``id``, ``category``, ``polygon`` ``(N, 2)``) as GeoJSON."""
        features = []
        for room in rooms:
            ring = np.asarray(room["polygon"], dtype=float).tolist()
            rings = [[*ring, ring[0]]]
            for hole in room.get("holes", []):
                hole = np.asarray(hole, dtype=float).tolist()
                rings.append([*hole, hole[0]])
            props = {k: v for k, v in room.items() if k not in ("polygon", "holes")}
            features.append(
                {
                    "type": "Feature",
                    "properties": props,
                    "geometry": {"type": "Polygon", "coordinates": rings},
                }
            )
        for k, feature in enumerate(features):  # what the reader would refuse, refused here
            room_of_feature(json.loads(json.dumps(feature)), k, self.path / "rooms.geojson")
        collection = {"type": "FeatureCollection", "features": features}
        (self.tmp / "rooms.geojson").write_text(json.dumps(collection), encoding="utf-8")

    def write_label_grid(self, labels: np.ndarray, names, geometry: GridGeometry) -> None:
        """Write ``label_grid.npz``: ``labels`` ``(H, W)`` int indexing ``names``, -1 outside
        rooms, on ``geometry`` (the map's grid)."""
        np.savez_compressed(
            self.tmp / "label_grid.npz",
            labels=np.asarray(labels, dtype=np.int32),
            names=np.array(list(names), dtype=str),
            resolution=geometry.resolution,
            origin=np.array([*geometry.origin, 0.0]),
        )

    def write_features(self, features: FeatureMap) -> None:
        """Write ``features.npz``: the sparse 3D points and, per frame, those it sees."""
        self._check_length("feature visibility", len(features.visible_indptr) - 1)
        np.savez_compressed(
            self.tmp / "features.npz",
            points=features.points,
            visible_indptr=features.visible_indptr,
            visible_indices=features.visible_indices,
        )

    def write_viewed(self, fractions: np.ndarray, room_ids: np.ndarray) -> None:
        """Write the per-frame viewed-room fractions ``(T, R)`` and their room ids ``(R,)``."""
        self._check_length("viewed", len(fractions))
        np.savez_compressed(self.tmp / "viewed.npz", fractions=fractions, room_ids=room_ids)

    def write_frame(self, frame: int, image: np.ndarray) -> None:
        """Write frame ``frame`` from an ``(H, W, 3)`` uint8 RGB image as PNG."""
        path = self.tmp / "frames" / f"{frame:0{FRAME_DIGITS}d}.png"
        image = np.ascontiguousarray(image)
        write_image_file(path, cv2.cvtColor(image, cv2.COLOR_RGB2BGR), self._png_params)
        # Every eighth row tells recordings apart at an eighth of the hashing (0.1 ms a frame
        # of 640x480 against 0.7, beside about 2 ms of importing it).
        self._pixel_digests[frame] = hashlib.sha256(
            f"{image.shape}{image.dtype}".encode() + image[::ROW_STRIDE].tobytes()).digest()
