"""Occupancy and label grids: exact from a Home's geometry, and built from simulated scans.

All grids share one :class:`~pliss.io.mapserver.GridGeometry` (map order, row 0 = lowest y),
so the exact map, the scan-built map and the label grid align cell for cell.

* :func:`exact_occupancy`: occupied where a wall piece or a piece of furniture taller than the
  scan plane covers the cell centre, free elsewhere inside the footprint, unknown outside.
* :func:`scan_occupancy`: a counting map from scans: each keyframe's beams mark the cells they
  cross as free and the cell of the return as occupied; a cell's occupancy is
  ``hits / (hits + passes)``, unknown where no beam reached. Keyframes are scans taken after the
  robot moved ``keyframe_distance`` or turned ``keyframe_angle`` since the last one, as a SLAM
  front end would pick them.
* :func:`label_grid`: the category index of the room covering each cell centre, -1 outside.
"""

from __future__ import annotations

import cv2
import numpy as np

from pliss.io.mapserver import GridGeometry, OccupancyMap
from simworld.home import Home

_SHIFT = 8  # sub-pixel bits for cv2.fillPoly


def grid_geometry(home: Home, resolution: float = 0.05, margin: float = 0.5) -> GridGeometry:
    """The grid covering ``home`` plus ``margin`` metres, origin on a multiple of ``resolution``."""
    x0, y0, x1, y1 = home.bounds
    ox = np.floor((x0 - margin) / resolution) * resolution
    oy = np.floor((y0 - margin) / resolution) * resolution
    w = int(np.ceil((x1 + margin - ox) / resolution))
    h = int(np.ceil((y1 + margin - oy) / resolution))
    return GridGeometry((h, w), float(resolution), (float(ox), float(oy)))


def _fill(mask: np.ndarray, polygon: np.ndarray, geometry: GridGeometry, value: int) -> None:
    """Set cells whose centres lie in ``polygon`` ``(N, 2)`` metres to ``value`` (in place)."""
    pixels = (np.asarray(polygon) - geometry.origin) / geometry.resolution - 0.5
    points = np.round(pixels * (1 << _SHIFT)).astype(np.int32)
    cv2.fillPoly(mask, [points], int(value), lineType=cv2.LINE_8, shift=_SHIFT)


def footprint_mask(home: Home, geometry: GridGeometry) -> np.ndarray:
    """``(H, W)`` bool: cells inside some room."""
    mask = np.zeros(geometry.shape, dtype=np.uint8)
    for room in home.rooms:
        _fill(mask, room.polygon, geometry, 1)
    return mask.astype(bool)


def obstacle_mask(home: Home, geometry: GridGeometry, z: float = 0.3, *,
                  furniture: bool = True) -> np.ndarray:
    """``(H, W)`` bool: cells covered by a wall solid at height ``z`` (or furniture taller)."""
    mask = np.zeros(geometry.shape, dtype=np.uint8)
    for corners, _ in home.wall_pieces(z):
        _fill(mask, corners, geometry, 1)
    if furniture:
        for item in home.furniture:
            if item.height > z:
                _fill(mask, item.footprint, geometry, 1)
    return mask.astype(bool)


def exact_occupancy(home: Home, resolution: float = 0.05, *, z: float = 0.3,
                    geometry: GridGeometry | None = None) -> OccupancyMap:
    """The ground-truth occupancy grid of ``home`` at scan height ``z`` metres."""
    geometry = geometry or grid_geometry(home, resolution)
    occupied = obstacle_mask(home, geometry, z)
    inside = footprint_mask(home, geometry)
    occupancy = np.where(occupied, 1.0, np.where(inside, 0.0, -1.0))
    return OccupancyMap(occupancy, geometry.resolution, (*geometry.origin, 0.0))


def label_grid(home: Home, geometry: GridGeometry, names: tuple[str, ...]) -> np.ndarray:
    """``(H, W)`` int32: index into ``names`` of the category of each cell's room, -1 outside."""
    labels = np.full(geometry.shape, -1, dtype=np.int32)
    lookup = {name: k for k, name in enumerate(names)}
    for room in home.rooms:
        mask = np.zeros(geometry.shape, dtype=np.uint8)
        _fill(mask, room.polygon, geometry, 1)
        labels[(mask > 0) & (labels < 0)] = lookup[room.category]
    return labels


def keyframes(poses: np.ndarray, *, distance: float = 0.25, angle: float = 0.3) -> np.ndarray:
    """Indices of poses ``(T, 3)`` taken after moving ``distance`` m or turning ``angle`` rad."""
    keep = [0] if len(poses) else []
    for k in range(1, len(poses)):
        last = poses[keep[-1]]
        turn = abs((poses[k, 2] - last[2] + np.pi) % (2 * np.pi) - np.pi)
        if np.hypot(*(poses[k, :2] - last[:2])) >= distance or turn >= angle:
            keep.append(k)
    return np.asarray(keep, dtype=np.int64)


def scan_occupancy(poses: np.ndarray, ranges: np.ndarray, angles: np.ndarray,
                   geometry: GridGeometry, *, keyframe_distance: float = 0.25,
                   keyframe_angle: float = 0.3, laser_offset: tuple[float, float] = (0.0, 0.0),
                   ) -> OccupancyMap:
    """A counting occupancy map from scans.

    Parameters
    ----------
    poses : (T, 3) float
        Robot poses ``[x m, y m, yaw rad]``.
    ranges : (T, B) float
        Scans, metres; non-finite beams are ignored.
    angles : (B,) float
        Beam angles in the laser frame (laser yaw included), radians.
    geometry : GridGeometry
        The grid to fill.
    laser_offset : (2,) float
        Laser position on the robot, metres.
    """
    h, w = geometry.shape
    res = geometry.resolution
    hits = np.zeros(h * w, dtype=np.int64)
    passes = np.zeros(h * w, dtype=np.int64)
    step = 0.5 * res
    for k in keyframes(poses, distance=keyframe_distance, angle=keyframe_angle):
        x, y, yaw = poses[k]
        c, s = np.cos(yaw), np.sin(yaw)
        ox = x + c * laser_offset[0] - s * laser_offset[1]
        oy = y + s * laser_offset[0] + c * laser_offset[1]
        r = ranges[k]
        ok = np.isfinite(r)
        theta = yaw + angles[ok]
        r = r[ok]
        dx, dy = np.cos(theta), np.sin(theta)
        ij = geometry.world_to_cell(np.stack([ox + r * dx, oy + r * dy], axis=1))
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < h) & (ij[:, 1] >= 0) & (ij[:, 1] < w)
        hit_cells = np.unique(ij[inside, 0] * w + ij[inside, 1])
        hits[hit_cells] += 1
        n = np.floor(np.maximum(r - res, 0.0) / step).astype(np.int64)
        beam = np.repeat(np.arange(len(r)), n)
        dist = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) * step
        pts = np.stack([ox + dist * dx[beam], oy + dist * dy[beam]], axis=1)
        ij = geometry.world_to_cell(pts)
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < h) & (ij[:, 1] >= 0) & (ij[:, 1] < w)
        cells = np.setdiff1d(ij[inside, 0] * w + ij[inside, 1], hit_cells)  # sorted, unique
        passes[cells] += 1
    seen = hits + passes
    occupancy = np.full(h * w, -1.0)
    occupancy[seen > 0] = hits[seen > 0] / seen[seen > 0]
    return OccupancyMap(occupancy.reshape(h, w), res, (*geometry.origin, 0.0))
