"""The Sequence: one folder that holds a recording and whatever ground truth it has.

Synthetic worlds and real recordings meet only here, so every later step reads the same
thing. The format is described in ``docs/dataset-format.md``; this module holds its value
types and reader, :mod:`pliss.io.sequence_writer` its writer (re-exported here). Every file
but ``sequence.json`` is optional: a step that needs a missing file says which one.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.image_file import read_image_file
from pliss.io.mapserver import GridGeometry, OccupancyMap, read_map
from pliss.io.npz import load_npz
from pliss.io.sensors import CameraInfo, LaserInfo, Mount
from pliss.io.sequence_arrays import check_features, check_label_grid, check_viewed
from pliss.io.sequence_fields import (
    json_field,
    png_size,
    read_frame_rows,
    room_of_feature,
    row_number,
)
from pliss.io.text import JSON_ERRORS, read_text
from pliss.validation import check_format_version, check_label_names

FORMAT_NAME = "pliss-sequence"
FORMAT_VERSION = 1
FRAME_DIGITS = 6
NOT_IN_DIGEST = ("camera", "laser", "label_names")
MAX_FRAME_PIXELS = 100_000_000
"""Largest frame a Sequence without a camera block is read with: a few kilobytes of PNG can
declare gigapixels."""
"""``sequence.json`` fields a Sequence's :attr:`~Sequence.digest` leaves out (they may be mended
after a run)."""


@dataclass(frozen=True)
class FeatureMap:
    """Sparse 3D points of a visual-SLAM-like map and which frames see them.

    Attributes
    ----------
    points : (P, 3) float
        Map-frame positions in metres.
    visible_indptr : (T + 1,) int
        CSR row pointer: frame ``t`` sees
        ``visible_indices[visible_indptr[t]:visible_indptr[t + 1]]``.
    visible_indices : (nnz,) int
        Point indices.
    """

    points: np.ndarray
    visible_indptr: np.ndarray
    visible_indices: np.ndarray

    def visible(self, frame: int) -> np.ndarray:
        """Indices ``(k,)`` of the points frame ``frame`` sees."""
        return self.visible_indices[self.visible_indptr[frame] : self.visible_indptr[frame + 1]]


@dataclass(frozen=True)
class LabelGrid:
    """Ground-truth category per map cell, map order, aligned with ``map.yaml``.

    Attributes
    ----------
    labels : (H, W) int
        Index into ``names`` per cell, -1 outside rooms.
    names : tuple of str
        The categories.
    geometry : GridGeometry
        The grid's shape, cell side (m) and origin.
    """

    labels: np.ndarray  # (H, W) int indexing names, -1 outside rooms
    names: tuple[str, ...]
    geometry: GridGeometry


def _block(meta: dict, name: str, fields: tuple[tuple[str, type], ...], path: Path) -> dict:
    """The fields of object ``name`` of ``sequence.json``, checked, with its sensor mount."""
    info = meta[name]
    if not isinstance(info, dict):
        raise PlissInputError(f"field {name!r}: expected an object, got {info!r}",
                              source=str(path))
    mount = info.get("mount", {})
    if not isinstance(mount, dict) or set(mount) - set(Mount.__dataclass_fields__):
        raise PlissInputError(f"field '{name}.mount': expected an object of x, y, z, yaw, "
                              f"pitch, got {mount!r}", source=str(path))
    values = {key: json_field(info, key, kind, path, block=name) for key, kind in fields}
    values["mount"] = Mount(**{key: json_field(mount, key, float, path, block=f"{name}.mount")
                               for key in mount})
    return values


class Sequence:
    """A Sequence folder opened for reading; files load lazily and are cached.

    Parameters
    ----------
    path : path-like
        The folder holding ``sequence.json``.

    Raises
    ------
    PlissInputError
        If the folder or its ``sequence.json`` is missing or not of this format.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._first_frame: tuple[int, tuple[int, int]] | None = None  # (frame, (H, W)): frame 0's
        self.meta_path = meta_path = self.path / "sequence.json"
        if not meta_path.is_file():
            what = ("no such folder" if not self.path.exists() else
                    "a file, not a Sequence folder" if not self.path.is_dir() else
                    "not a Sequence: sequence.json is missing")
            if self.path.name == "sequence.json" and self.path.is_file():
                what += " (give the folder that holds it)"
            raise PlissInputError(what, source=str(self.path))
        try:
            self.meta = json.loads(read_text(meta_path))
        except JSON_ERRORS as exc:
            raise PlissInputError(f"cannot parse ({exc})", source=str(meta_path)) from None
        if not isinstance(self.meta, dict) or self.meta.get("format") != FORMAT_NAME:
            got = self.meta.get("format") if isinstance(self.meta, dict) else self.meta
            raise PlissInputError(
                f"field 'format': expected {FORMAT_NAME!r}, got {got!r}",
                source=str(meta_path),
            )
        check_format_version(self.meta.get("version"), FORMAT_VERSION, source=str(meta_path))
        self.n_frames = json_field(self.meta, "n_frames", int, meta_path)
        if self.n_frames < 0:
            raise PlissInputError(f"field 'n_frames': expected an integer >= 0, got "
                                  f"{self.n_frames}", source=str(meta_path))
        self.frame_rate = json_field(self.meta, "frame_rate", float, meta_path, 0.0)
        names = self.meta.get("label_names", [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise PlissInputError(f"field 'label_names': expected a list of names, got "
                                  f"{names!r}", source=str(meta_path))
        self.label_names: tuple[str, ...] = check_label_names(
            names, "field 'label_names'", source=str(meta_path))

    def __repr__(self) -> str:
        return f"Sequence({str(self.path)!r}, n_frames={self.n_frames})"

    def has(self, name: str) -> bool:
        """Whether the optional file ``name`` (e.g. ``"scans.npz"``, ``"frames"``) exists."""
        return (self.path / name).exists()

    @cached_property
    def digest(self) -> str:
        """A fingerprint of the recording, 16 hex digits of SHA-256 over ``sequence.json``'s
        fields but ``camera``, ``laser`` and ``label_names`` (its frame count and rate, source
        and, for a simworld home, the home, tour and rendering), however the file is laid out.

        A RUN records it, so it is read with this Sequence only. The sensor blocks and the
        label names may be added or mended after a run (its labels come from the frames), and
        so may ``poses.csv``; none of them is part of it.
        """
        identity = {k: v for k, v in self.meta.items() if k not in NOT_IN_DIGEST}
        text = json.dumps(identity, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def require(self, name: str) -> Path:
        """Return the path of ``name`` or raise naming what is missing."""
        target = self.path / name
        if not target.exists():
            raise PlissInputError(
                f"this step needs {name}, which the Sequence lacks", source=str(self.path)
            )
        return target

    # -- sensors ---------------------------------------------------------------------------
    @cached_property
    def camera(self) -> CameraInfo | None:
        """The ``camera`` block (checked), or None when the Sequence has none."""
        if self.meta.get("camera") is None:
            return None
        return CameraInfo(**_block(self.meta, "camera", (("width", int), ("height", int),
                                                         ("hfov", float)), self.meta_path))

    @cached_property
    def laser(self) -> LaserInfo | None:
        """The ``laser`` block (checked), or None when the Sequence has none."""
        if self.meta.get("laser") is None:
            return None
        fields = (("angle_min", float), ("angle_increment", float), ("n_beams", int),
                  ("range_min", float), ("range_max", float))
        laser = LaserInfo(**_block(self.meta, "laser", fields, self.meta_path))
        if laser.n_beams < 1:
            raise PlissInputError(f"field 'laser.n_beams': expected at least 1 beam, got "
                                  f"{laser.n_beams}", source=str(self.meta_path))
        return laser

    @cached_property
    def _poses(self) -> tuple[np.ndarray, np.ndarray]:
        path = self.require("poses.csv")
        rows = read_frame_rows(path, ("frame", "t", "x", "y", "yaw"))
        times = np.array([row_number(r, "t", path, k + 2) for k, r in enumerate(rows)])
        if len(times) and not np.all(np.isfinite(times)):  # poses may be unknown, times not
            line = int(np.flatnonzero(~np.isfinite(times))[0]) + 2
            raise PlissInputError(f"line {line}, column 't': expected a finite time in "
                                  f"seconds, got {times[line - 2]}", source=str(path))
        if (back := np.flatnonzero(np.diff(times) < 0)).size:
            row = int(back[0]) + 1
            raise PlissInputError(f"line {row + 2}, column 't': {times[row]:g} s goes back from "
                                  f"the row before's {times[row - 1]:g} s; expected "
                                  "non-decreasing times", source=str(path))
        poses = np.array(
            [[row_number(r, c, path, k + 2) for c in ("x", "y", "yaw")] for k, r in enumerate(rows)]
        ).reshape(-1, 3)
        if np.isinf(poses).any():  # nan is "no pose"; an infinite one is corrupt
            line, column = np.argwhere(np.isinf(poses))[0]
            raise PlissInputError(f"line {line + 2}, column {('x', 'y', 'yaw')[column]!r}: "
                                  f"expected a finite pose or nan (no pose), got "
                                  f"{poses[line, column]}", source=str(path))
        if len(rows) != self.n_frames:
            raise PlissInputError(
                f"expected {self.n_frames} rows, got {len(rows)}", source=str(path)
            )
        return times, poses

    @property
    def times(self) -> np.ndarray:
        """``(T,)`` frame timestamps in seconds."""
        return self._poses[0]

    @property
    def poses(self) -> np.ndarray:
        """``(T, 3)`` robot poses ``[x m, y m, yaw rad]`` in the map frame (REP-103: yaw
        counter-clockwise about z from +x)."""
        return self._poses[1]

    @cached_property
    def _labels(self) -> tuple[np.ndarray, np.ndarray]:
        path = self.require("labels.csv")
        rows = read_frame_rows(path, ("frame", "room_id", "category"))
        if len(rows) != self.n_frames:
            raise PlissInputError(
                f"expected {self.n_frames} rows, got {len(rows)}", source=str(path)
            )
        room_ids = np.array([row_number(r, "room_id", path, k + 2, int)
                             for k, r in enumerate(rows)])
        categories = np.array([r["category"] for r in rows], dtype=object)
        empty = [k for k, c in enumerate(categories) if not c or not c.strip()]
        if empty:  # as pliss import refuses: a frame's category is what every score is against
            raise PlissInputError(
                f"line {empty[0] + 2}, column 'category': expected a category (transition in "
                f"doorways), got {categories[empty[0]]!r} ({len(empty)} such row(s))",
                source=str(path))
        check_label_names(dict.fromkeys(categories.tolist()), "column 'category'", source=str(path))
        if self.label_names:  # the declared categories (and transition) are all there are
            unknown = [k for k, c in enumerate(categories) if c not in self.label_names]
            if unknown:
                raise PlissInputError(
                    f"line {unknown[0] + 2}, column 'category': {categories[unknown[0]]!r} is not "
                    f"one of sequence.json's label_names {list(self.label_names)}",
                    source=str(path))
        return room_ids, categories

    @property
    def room_ids(self) -> np.ndarray:
        """``(T,)`` int: the room the robot is in per frame (-1 outside every room)."""
        return self._labels[0]

    @property
    def categories(self) -> np.ndarray:
        """``(T,)`` str: the category of the robot's room per frame (``transition`` in doors)."""
        return self._labels[1]

    def changepoints(self, *, by: str = "category") -> np.ndarray:
        """Ground-truth change points: frames where ``category`` (or ``room_id``) changes.

        A change point is the 0-based index of the first frame of a new segment.
        """
        if by not in ("category", "room_id"):
            raise PlissInputError(f"by: expected 'category' or 'room_id', got {by!r}")
        values = self.categories if by == "category" else self.room_ids
        return np.flatnonzero(values[1:] != values[:-1]) + 1

    @cached_property
    def scans(self) -> np.ndarray:
        """``(T, B)`` laser ranges in metres (``inf`` for no return)."""
        ranges = self._arrays("scans.npz", "ranges")[0]
        beams = self.laser.n_beams if self.laser is not None else None
        if (ranges.ndim != 2 or ranges.shape[0] != self.n_frames
                or beams not in (None, ranges.shape[1])
                or not np.issubdtype(ranges.dtype, np.number)):
            raise PlissInputError(
                f"array 'ranges': expected ({self.n_frames}, {beams or 'B'}) numbers (frames, "
                f"beams of sequence.json's laser), got {ranges.shape} of {ranges.dtype}",
                source=str(self.path / "scans.npz"))
        return ranges

    @cached_property
    def occupancy_map(self) -> OccupancyMap:
        """``map.yaml`` and its image (map_server convention); required."""
        return read_map(self.require("map.yaml"))

    @cached_property
    def rooms(self) -> list[dict]:
        """Room polygons: dicts with ``id``, ``category`` and ``polygon`` ``(N, 2)`` metres."""
        path = self.require("rooms.geojson")
        try:
            data = json.loads(read_text(path))
        except JSON_ERRORS as exc:
            raise PlissInputError(f"cannot read as GeoJSON ({exc})", source=str(path)) from None
        features = data.get("features") if isinstance(data, dict) else None
        if not isinstance(features, list):
            raise PlissInputError("expected a GeoJSON FeatureCollection (an object with a "
                                  "'features' list)", source=str(path))
        rooms = [room_of_feature(feature, k, path) for k, feature in enumerate(features)]
        return rooms

    @cached_property
    def label_grid(self) -> LabelGrid:
        """``label_grid.npz``, checked: the true category of every map cell; required."""
        path = self.path / "label_grid.npz"
        labels, names, resolution, origin = check_label_grid(*self._arrays(
            "label_grid.npz", "labels", "names", "resolution", "origin"), path)
        return LabelGrid(labels=labels, names=names,
                         geometry=GridGeometry(tuple(labels.shape), resolution, origin))

    @cached_property
    def features(self) -> FeatureMap:
        """``features.npz``, checked: the sparse 3D points and which frames see them."""
        arrays = self._arrays("features.npz", "points", "visible_indptr", "visible_indices")
        return FeatureMap(*check_features(*arrays, self.n_frames, self.path / "features.npz"))

    @cached_property
    def viewed(self) -> tuple[np.ndarray, np.ndarray]:
        """``(fractions (T, R), room_ids (R,))``: share of each frame's pixels showing each room."""
        arrays = self._arrays("viewed.npz", "fractions", "room_ids")
        return check_viewed(*arrays, self.n_frames, self.path / "viewed.npz")

    def _arrays(self, name: str, *keys: str) -> tuple[np.ndarray, ...]:
        """Arrays ``keys`` of the Sequence's file ``name``; a damaged file or a missing array
        is an error naming the file."""
        arrays = load_npz(self.require(name), keys, content=f"a Sequence's {name}")
        return tuple(arrays[key] for key in keys)

    def frame_path(self, frame: int) -> Path:
        """The PNG of frame ``frame`` (an index in ``[0, n_frames)``)."""
        if isinstance(frame, bool) or not isinstance(frame, int | np.integer) \
                or not 0 <= frame < self.n_frames:
            raise PlissInputError(f"frame: expected an index in [0, {self.n_frames}), got "
                                  f"{frame!r}", source=str(self.path))
        return self.path / "frames" / f"{int(frame):0{FRAME_DIGITS}d}.png"

    def read_frame(self, frame: int) -> np.ndarray:
        """Frame ``frame`` as ``(H, W, 3)`` uint8 RGB."""
        path = self.frame_path(frame)
        if not path.is_file():
            raise PlissInputError("the frame image is missing", source=str(path))
        # The size its header gives is checked before the image is decoded: a PNG of a few
        # kilobytes can declare 20,000 x 20,000 pixels.
        declared = png_size(path)
        if declared is not None:
            self._check_frame_size(frame, declared, path)
        image = read_image_file(path)
        self._check_frame_size(frame, image.shape[:2], path)
        return image

    def _check_frame_size(self, frame: int, size: tuple[int, int], path: Path) -> None:
        """Refuse a frame of another size than the camera block's, or (without one) than the
        first frame read: one camera took them all."""
        camera = self.camera
        if camera is None and size[0] * size[1] > MAX_FRAME_PIXELS:
            raise PlissInputError(
                f"a frame of {size[1]}x{size[0]} pixels; expected at most "
                f"{MAX_FRAME_PIXELS / 1e6:.0f} megapixels from a camera", source=str(path))
        if camera is not None and tuple(size) != (camera.height, camera.width):
            raise PlissInputError(
                f"expected a {camera.width}x{camera.height} frame (sequence.json's camera "
                f"block), got {size[1]}x{size[0]}", source=str(path))
        if self._first_frame is None:
            first_size = png_size(self.frame_path(0))
            self._first_frame = (frame, tuple(size)) if first_size is None else (0, first_size)
        first, (height, width) = self._first_frame
        if tuple(size) != (height, width):
            raise PlissInputError(
                f"expected a {width}x{height} frame (as frame {first}: a Sequence's frames come "
                f"from one camera), got {size[1]}x{size[0]}", source=str(path))

    @property
    def has_frames(self) -> bool:
        """Whether the Sequence holds camera frames (``frames/``)."""
        return self.has("frames")


# The writer lives in its own module (it imports the types above); re-exported for callers.
from pliss.io.sequence_writer import SequenceWriter  # noqa: E402

__all__ = ["CameraInfo", "FeatureMap", "LabelGrid", "LaserInfo", "Mount", "Sequence",
           "SequenceWriter"]
