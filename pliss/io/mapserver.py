"""ROS ``map_server`` occupancy maps: a PGM/PNG image plus a YAML file.

In memory a grid is in *map order*, as in ``nav_msgs/OccupancyGrid``: ``cells[i, j]`` is the
cell whose lower-left corner is ``origin + (j * resolution, i * resolution)``, so row 0 is the
lowest ``y``. The image on disk has row 0 at the top (highest ``y``); reading and writing flip it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_path, write_text
from pliss.io.image_file import write_image_file
from pliss.io.sequence_fields import is_number
from pliss.io.text import brief, read_text, yaml_problem

UNKNOWN = -1.0


@dataclass(frozen=True)
class GridGeometry:
    """Where a grid lies in the map frame.

    Attributes
    ----------
    shape : (2,) int
        ``(H, W)`` cells, map order.
    resolution : float
        Cell side in metres.
    origin : (2,) float
        ``(x, y)`` in metres of the lower-left corner of cell ``[0, 0]``.
    """

    shape: tuple[int, int]
    resolution: float
    origin: tuple[float, float]

    def cell_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(x, y)`` of every cell centre, each ``(H, W)`` float in metres."""
        h, w = self.shape
        xs = self.origin[0] + (np.arange(w) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(h) + 0.5) * self.resolution
        return np.meshgrid(xs, ys)

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Map points ``(..., 2)`` in metres to integer cells ``(..., 2)`` as ``(i, j)``."""
        xy = np.asarray(xy, dtype=float)
        j = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        i = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([i, j], axis=-1)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Whether points ``(..., 2)`` in metres fall inside the grid."""
        ij = self.world_to_cell(xy)
        h, w = self.shape
        return (ij[..., 0] >= 0) & (ij[..., 0] < h) & (ij[..., 1] >= 0) & (ij[..., 1] < w)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` in metres, for plotting."""
        h, w = self.shape
        x0, y0 = self.origin
        return (x0, x0 + w * self.resolution, y0, y0 + h * self.resolution)


@dataclass(frozen=True)
class OccupancyMap:
    """An occupancy grid.

    Attributes
    ----------
    occupancy : (H, W) float
        Probability of occupancy in [0, 1] per cell, map order; ``-1`` where unknown.
    resolution : float
        Metres per cell.
    origin : (3,) float
        ``(x m, y m, yaw rad)`` of the lower-left cell, as in map.yaml (yaw must be 0).
    occupied_thresh, free_thresh : float
        Thresholds of map.yaml.
    """

    occupancy: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196

    @property
    def geometry(self) -> GridGeometry:
        """The grid's shape, cell side (m) and origin."""
        return GridGeometry(
            tuple(self.occupancy.shape), float(self.resolution), (self.origin[0], self.origin[1])
        )

    @property
    def occupied(self) -> np.ndarray:
        """``(H, W)`` bool: cells above the occupied threshold."""
        return self.occupancy > self.occupied_thresh

    @property
    def free(self) -> np.ndarray:
        """``(H, W)`` bool: known cells below the free threshold."""
        return (self.occupancy >= 0) & (self.occupancy < self.free_thresh)

    @property
    def unknown(self) -> np.ndarray:
        """``(H, W)`` bool: cells of unknown occupancy."""
        return self.occupancy < 0


def read_map(yaml_path: str | os.PathLike) -> OccupancyMap:
    """Read a map_server map (YAML plus PGM/PNG image).

    Follows the map_server convention: ``occ = (255 - p) / 255`` for pixel value ``p``
    (``p / 255`` when ``negate: 1``); in ``trinary`` and ``scale`` modes values between the
    thresholds are unknown; ``raw`` mode takes pixel values as percent.

    Raises
    ------
    PlissInputError
        If the YAML is malformed, a field is missing or wrong, or the image is unreadable.
    """
    yaml_path = Path(yaml_path)
    try:
        meta = yaml.safe_load(read_text(yaml_path))
    except yaml.YAMLError as exc:
        raise PlissInputError(f"cannot read map YAML {yaml_problem(exc)}",
                              source=str(yaml_path)) from None
    if not isinstance(meta, dict):
        raise PlissInputError("expected a mapping of map fields", source=str(yaml_path))
    for field in ("image", "resolution", "origin"):
        if field not in meta:
            raise PlissInputError(f"missing field {field!r}", source=str(yaml_path))
    resolution = _number(meta, "resolution", yaml_path)
    if not resolution > 0:
        raise PlissInputError(
            f"field 'resolution': expected a number > 0, got {brief(resolution)}",
            source=str(yaml_path))
    origin = meta["origin"]
    if not (isinstance(origin, list) and len(origin) == 3
            and all(is_number(value) for value in origin)):
        raise PlissInputError(
            f"field 'origin': expected [x, y, yaw] in metres and radians, got {brief(origin)}",
            source=str(yaml_path),
        )
    if abs(float(origin[2])) > 1e-9:
        raise PlissInputError(
            f"field 'origin': a rotated map (yaw {origin[2]}) is not supported; expected yaw 0",
            source=str(yaml_path),
        )
    image_path = (yaml_path.parent / str(meta["image"])).resolve()
    image = cv2.imread(str(image_path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise PlissInputError(
            f"field 'image': cannot read image {image_path}", source=str(yaml_path)
        )
    if image.ndim == 3:
        image = image[..., :3].mean(axis=2)
    mode = meta.get("mode", "trinary")
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise PlissInputError(f"field 'negate': expected 0 or 1, got {brief(negate)}",
                              source=str(yaml_path))
    occ_t = _number(meta, "occupied_thresh", yaml_path, default=0.65)
    free_t = _number(meta, "free_thresh", yaml_path, default=0.196)
    if mode not in ("trinary", "scale", "raw"):
        raise PlissInputError(
            f"field 'mode': expected 'trinary', 'scale' or 'raw', got {brief(mode)}",
            source=str(yaml_path),
        )
    image = image[::-1]  # map order: row 0 the lowest y
    if image.dtype in (np.uint8, np.uint16):  # each grey once: a large map takes no temporaries
        occupancy = _occupancy(np.arange(np.iinfo(image.dtype).max + 1, dtype=float), mode,
                               negate, occ_t, free_t)[image]
    else:
        occupancy = _occupancy(image.astype(float), mode, negate, occ_t, free_t)
    return OccupancyMap(
        occupancy=np.ascontiguousarray(occupancy),
        resolution=float(resolution),
        origin=(float(origin[0]), float(origin[1]), 0.0),
        occupied_thresh=occ_t,
        free_thresh=free_t,
    )


def _occupancy(pixels: np.ndarray, mode: str, negate: int, occ_t: float, free_t: float
               ) -> np.ndarray:
    """Occupancy of grey values ``pixels`` (float) by map_server's rule for ``mode``."""
    if mode == "raw":
        return np.where(pixels > 100, UNKNOWN, pixels / 100.0)
    p = pixels / 255.0
    occ = p if negate else 1.0 - p
    if mode == "trinary":
        return np.where(occ > occ_t, 1.0, np.where(occ < free_t, 0.0, UNKNOWN))
    return np.where((occ > occ_t) | (occ < free_t), occ, UNKNOWN)


def _number(meta: dict, key: str, yaml_path: Path, default: float | None = None) -> float:
    """The finite number ``meta[key]`` (``default`` when absent), or a named error."""
    value = meta.get(key, default)
    if not is_number(value):
        raise PlissInputError(f"field {key!r}: expected a number, got {brief(value)}",
                              source=str(yaml_path))
    return float(value)


def write_map(yaml_path: str | os.PathLike, grid: OccupancyMap) -> None:
    """Write ``grid`` as ``<name>.pgm`` plus ``<name>.yaml`` (trinary, map_server convention).

    Occupied cells are written 0, free 254 (255 if the free threshold is below 1/255), and
    every other cell (unknown, or known but between the thresholds, which a trinary map
    cannot hold) 205, map_server's unknown, or where the thresholds leave 205 outside them
    the grey nearest it between them. So the file reads back to the same
    occupied/free/unknown partition; thresholds with no grey between them are refused.
    """
    yaml_path = Path(yaml_path)
    image_path = yaml_path.with_suffix(".pgm")
    occ = grid.occupancy
    between = [p for p in range(1, 254)
               if grid.free_thresh <= 1.0 - p / 255.0 <= grid.occupied_thresh]
    if not between:
        raise PlissInputError(
            f"free_thresh {grid.free_thresh:g} and occupied_thresh {grid.occupied_thresh:g}: "
            "expected thresholds with a grey level between them (free below occupied)",
            source=str(yaml_path))
    middle = min(between, key=lambda p: abs(p - 205))
    pixels = np.full(occ.shape, middle, dtype=np.uint8)
    pixels[grid.free] = 254 if 1.0 - 254 / 255.0 < grid.free_thresh else 255
    pixels[grid.occupied] = 0
    with atomic_path(image_path, suffix=".pgm") as tmp:
        write_image_file(tmp, np.ascontiguousarray(pixels[::-1]))
    meta = {
        "image": image_path.name,
        "mode": "trinary",
        "resolution": float(grid.resolution),
        "origin": [float(grid.origin[0]), float(grid.origin[1]), 0.0],
        "negate": 0,
        "occupied_thresh": float(grid.occupied_thresh),
        "free_thresh": float(grid.free_thresh),
    }
    write_text(yaml_path, yaml.safe_dump(meta, sort_keys=False))
