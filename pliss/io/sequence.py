"""The Sequence: one folder that holds a recording and whatever ground truth it has.

Synthetic worlds and real recordings meet only here, so every later step reads the same
thing. The format is described in ``docs/dataset-format.md``; this module is its reader and
writer. Every file but ``sequence.json`` is optional: a step that needs a missing file says
which one.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_directory
from pliss.io.mapserver import GridGeometry, OccupancyMap, read_map, write_map

FORMAT_NAME = "pliss-sequence"
FORMAT_VERSION = 1
FRAME_DIGITS = 6


@dataclass(frozen=True)
class Mount:
    """A sensor's pose on the robot (REP-103 base frame: x forward, y left, z up).

    Attributes
    ----------
    x, y, z : float
        Metres.
    yaw, pitch : float
        Radians; yaw CCW about z, pitch positive looking down.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0


@dataclass(frozen=True)
class CameraInfo:
    """A pinhole camera: image size, horizontal field of view and mount."""

    width: int
    height: int
    hfov: float  # radians
    mount: Mount = field(default_factory=Mount)

    @property
    def focal(self) -> float:
        """Focal length in pixels (square pixels)."""
        return 0.5 * self.width / np.tan(0.5 * self.hfov)

    @property
    def vfov(self) -> float:
        """Vertical field of view in radians."""
        return 2.0 * np.arctan(0.5 * self.height / self.focal)


@dataclass(frozen=True)
class LaserInfo:
    """A planar laser in the ``sensor_msgs/LaserScan`` convention."""

    angle_min: float
    angle_increment: float
    n_beams: int
    range_min: float
    range_max: float
    mount: Mount = field(default_factory=Mount)

    @property
    def angles(self) -> np.ndarray:
        """``(B,)`` beam angles in radians in the laser frame."""
        return self.angle_min + self.angle_increment * np.arange(self.n_beams)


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
    """Ground-truth category per map cell, map order, aligned with ``map.yaml``."""

    labels: np.ndarray  # (H, W) int indexing names, -1 outside rooms
    names: tuple[str, ...]
    geometry: GridGeometry


def _read_csv(path: Path, columns: tuple[str, ...]) -> list[dict[str, str]]:
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            missing = [c for c in columns if c not in (reader.fieldnames or [])]
            if missing:
                raise PlissInputError(
                    f"missing column(s) {missing}; expected header {','.join(columns)}, got "
                    f"{reader.fieldnames}",
                    source=str(path),
                )
            return list(reader)
    except OSError as exc:
        raise PlissInputError(f"cannot read ({exc})", source=str(path)) from None


def _number(row: dict[str, str], key: str, path: Path, line: int, kind=float):
    try:
        return kind(row[key])
    except (TypeError, ValueError):
        raise PlissInputError(
            f"line {line}, column {key!r}: expected a {kind.__name__}, got {row[key]!r}",
            source=str(path),
        ) from None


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
        meta_path = self.path / "sequence.json"
        if not meta_path.is_file():
            raise PlissInputError("not a Sequence: sequence.json is missing", source=str(self.path))
        try:
            self.meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise PlissInputError(f"cannot parse ({exc})", source=str(meta_path)) from None
        if self.meta.get("format") != FORMAT_NAME:
            raise PlissInputError(
                f"field 'format': expected {FORMAT_NAME!r}, got {self.meta.get('format')!r}",
                source=str(meta_path),
            )
        if int(self.meta.get("version", -1)) > FORMAT_VERSION:
            raise PlissInputError(
                f"field 'version': this reader knows versions <= {FORMAT_VERSION}, got "
                f"{self.meta.get('version')}",
                source=str(meta_path),
            )
        self.n_frames = int(self.meta["n_frames"])
        self.frame_rate = float(self.meta.get("frame_rate", 0.0))
        self.label_names: tuple[str, ...] = tuple(self.meta.get("label_names", ()))

    def __repr__(self) -> str:
        return f"Sequence({str(self.path)!r}, n_frames={self.n_frames})"

    def has(self, name: str) -> bool:
        """Whether the optional file ``name`` (e.g. ``"scans.npz"``, ``"frames"``) exists."""
        return (self.path / name).exists()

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
        info = self.meta.get("camera")
        if info is None:
            return None
        return CameraInfo(
            width=int(info["width"]),
            height=int(info["height"]),
            hfov=float(info["hfov"]),
            mount=Mount(**info.get("mount", {})),
        )

    @cached_property
    def laser(self) -> LaserInfo | None:
        info = self.meta.get("laser")
        if info is None:
            return None
        return LaserInfo(**{**info, "mount": Mount(**info.get("mount", {}))})

    @cached_property
    def _poses(self) -> tuple[np.ndarray, np.ndarray]:
        path = self.require("poses.csv")
        rows = _read_csv(path, ("frame", "t", "x", "y", "yaw"))
        times = np.array([_number(r, "t", path, k + 2) for k, r in enumerate(rows)])
        poses = np.array(
            [[_number(r, c, path, k + 2) for c in ("x", "y", "yaw")] for k, r in enumerate(rows)]
        ).reshape(-1, 3)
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
        """``(T, 3)`` robot poses ``[x m, y m, yaw rad]`` in the map frame."""
        return self._poses[1]

    @cached_property
    def _labels(self) -> tuple[np.ndarray, np.ndarray]:
        path = self.require("labels.csv")
        rows = _read_csv(path, ("frame", "room_id", "category"))
        if len(rows) != self.n_frames:
            raise PlissInputError(
                f"expected {self.n_frames} rows, got {len(rows)}", source=str(path)
            )
        room_ids = np.array([_number(r, "room_id", path, k + 2, int) for k, r in enumerate(rows)])
        categories = np.array([r["category"] for r in rows], dtype=object)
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
        values = self.categories if by == "category" else self.room_ids
        if by not in ("category", "room_id"):
            raise PlissInputError(f"by: expected 'category' or 'room_id', got {by!r}")
        return np.flatnonzero(values[1:] != values[:-1]) + 1

    @cached_property
    def scans(self) -> np.ndarray:
        """``(T, B)`` laser ranges in metres (``inf`` for no return)."""
        with np.load(self.require("scans.npz")) as data:
            return data["ranges"]

    @cached_property
    def occupancy_map(self) -> OccupancyMap:
        return read_map(self.require("map.yaml"))

    @cached_property
    def rooms(self) -> list[dict]:
        """Room polygons: dicts with ``id``, ``category`` and ``polygon`` ``(N, 2)`` metres."""
        path = self.require("rooms.geojson")
        data = json.loads(path.read_text(encoding="utf-8"))
        rooms = []
        for k, feature in enumerate(data.get("features", [])):
            props = feature.get("properties", {})
            if "id" not in props or "category" not in props:
                raise PlissInputError(
                    f"feature {k}: expected properties id and category", source=str(path)
                )
            rings = feature["geometry"]["coordinates"]
            rooms.append(
                {
                    **props,
                    "polygon": np.asarray(rings[0], dtype=float)[:-1],
                    "holes": [np.asarray(r, dtype=float)[:-1] for r in rings[1:]],
                }
            )
        return rooms

    @cached_property
    def label_grid(self) -> LabelGrid:
        with np.load(self.require("label_grid.npz")) as data:
            labels = data["labels"]
            return LabelGrid(
                labels=labels,
                names=tuple(str(n) for n in data["names"]),
                geometry=GridGeometry(
                    tuple(labels.shape),
                    float(data["resolution"]),
                    tuple(map(float, data["origin"][:2])),
                ),
            )

    @cached_property
    def features(self) -> FeatureMap:
        with np.load(self.require("features.npz")) as data:
            return FeatureMap(data["points"], data["visible_indptr"], data["visible_indices"])

    @cached_property
    def viewed(self) -> tuple[np.ndarray, np.ndarray]:
        """``(fractions (T, R), room_ids (R,))``: share of each frame's pixels showing each room."""
        with np.load(self.require("viewed.npz")) as data:
            return data["fractions"], data["room_ids"]

    def frame_path(self, frame: int) -> Path:
        return self.path / "frames" / f"{frame:0{FRAME_DIGITS}d}.png"

    def read_frame(self, frame: int) -> np.ndarray:
        """Frame ``frame`` as ``(H, W, 3)`` uint8 RGB."""
        path = self.frame_path(frame)
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise PlissInputError("cannot read the frame image", source=str(path))
        return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)

    @property
    def has_frames(self) -> bool:
        return self.has("frames")


class SequenceWriter:
    """Write a Sequence into a temporary folder; it appears at ``path`` only when complete.

    Use as a context manager: on an exception nothing is left at ``path``.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "seq")
    >>> with SequenceWriter(out, n_frames=2, frame_rate=10.0) as w:
    ...     w.write_poses(np.array([0.0, 0.1]), np.zeros((2, 3)))
    >>> Sequence(out).poses.shape
    (2, 3)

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
            "label_names": list(label_names),
        }
        if camera is not None:
            self.meta["camera"] = asdict(camera)
        if laser is not None:
            self.meta["laser"] = asdict(laser)
        if extra:
            self.meta.update(extra)
        self._context = None
        self.tmp: Path | None = None

    def __enter__(self) -> SequenceWriter:
        self._context = atomic_directory(self.path)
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

    def _check_length(self, name: str, n: int) -> None:
        if self.meta["n_frames"] is None:
            raise PlissInputError(f"{name}: call set_n_frames before writing per-frame arrays")
        if n != self.meta["n_frames"]:
            raise PlissInputError(f"{name}: expected {self.meta['n_frames']} frames, got {n}")

    def write_poses(self, times: np.ndarray, poses: np.ndarray) -> None:
        """Write ``times`` ``(T,)`` s and ``poses`` ``(T, 3)`` ``[x m, y m, yaw rad]``."""
        self._check_length("poses", len(poses))
        with (self.tmp / "poses.csv").open("w", newline="", encoding="utf-8") as handle:
            out = csv.writer(handle)
            out.writerow(("frame", "t", "x", "y", "yaw"))
            for k, (t, (x, y, yaw)) in enumerate(zip(times, poses, strict=True)):
                out.writerow((k, repr(float(t)), repr(float(x)), repr(float(y)), repr(float(yaw))))

    def write_labels(self, room_ids: np.ndarray, categories: list[str] | np.ndarray) -> None:
        """Write the robot's room id ``(T,)`` int and category ``(T,)`` str per frame."""
        self._check_length("labels", len(room_ids))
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
        collection = {"type": "FeatureCollection", "features": features}
        (self.tmp / "rooms.geojson").write_text(json.dumps(collection), encoding="utf-8")

    def write_label_grid(self, labels: np.ndarray, names, geometry: GridGeometry) -> None:
        np.savez_compressed(
            self.tmp / "label_grid.npz",
            labels=np.asarray(labels, dtype=np.int32),
            names=np.array(list(names), dtype=str),
            resolution=geometry.resolution,
            origin=np.array([*geometry.origin, 0.0]),
        )

    def write_features(self, features: FeatureMap) -> None:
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
        bgr = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR)
        if not cv2.imwrite(str(path), bgr, self._png_params):
            raise OSError(f"{path}: could not write the frame")
