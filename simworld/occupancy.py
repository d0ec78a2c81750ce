"""Occupancy and label grids: exact from a Home's geometry, and built from simulated scans.

All grids share one :class:`~pliss.io.mapserver.GridGeometry` (map order, row 0 = lowest y),
so the exact map, the scan-built map and the label grid align cell for cell.

* :func:`exact_occupancy`: occupied where a wall piece or a piece of furniture taller than the
  scan plane touches the cell, free elsewhere inside the footprint, unknown outside.
* :func:`scan_occupancy`: a counting map from scans: each keyframe's beams mark the cells they
  cross as free and the cell of the return as occupied; a cell's occupancy is
  ``hits / (hits + passes)``, unknown where no beam reached. Keyframes are scans taken after the
  robot moved ``keyframe_distance`` or turned ``keyframe_angle`` since the last one, as a SLAM
  front end would pick them. Counts are per beam: a cell crossed by three beams of a keyframe
  counts three passes.
* :func:`label_grid`: the category index of the room containing each cell centre, -1 outside
  (the same rule as the per-frame labels, :meth:`simworld.home.Home.room_at`).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from pliss.io.mapserver import GridGeometry, OccupancyMap
from simworld.home import Home


def grid_geometry(home: Home, resolution: float = 0.05, margin: float = 0.5) -> GridGeometry:
    """The grid covering ``home`` plus ``margin`` metres, origin on a multiple of ``resolution``."""
    x0, y0, x1, y1 = home.bounds
    ox = np.floor((x0 - margin) / resolution) * resolution
    oy = np.floor((y0 - margin) / resolution) * resolution
    w = int(np.ceil((x1 + margin - ox) / resolution))
    h = int(np.ceil((y1 + margin - oy) / resolution))
    return GridGeometry((h, w), float(resolution), (float(ox), float(oy)))


def _centres(geometry: GridGeometry) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = geometry.cell_centers()
    return xs.ravel(), ys.ravel()


def room_id_grid(home: Home, geometry: GridGeometry) -> np.ndarray:
    """``(H, W)`` int64: id of the room containing each cell centre (:meth:`Home.room_at`)."""
    xs, ys = _centres(geometry)
    return home.room_at(np.column_stack([xs, ys])).reshape(geometry.shape)


def footprint_mask(home: Home, geometry: GridGeometry) -> np.ndarray:
    """``(H, W)`` bool: cells whose centre lies in some room."""
    return room_id_grid(home, geometry) >= 0


def obstacle_mask(home: Home, geometry: GridGeometry, z: float = 0.3, *,
                  furniture: bool = True) -> np.ndarray:
    """``(H, W)`` bool: cells whose square touches a wall solid at height ``z`` (or furniture
    taller than ``z``), so even a wall thinner than a cell leaves no gap in the grid."""
    shapes = [Polygon(corners) for corners, _ in home.wall_pieces(z)]
    if furniture:
        shapes += [Polygon(item.footprint) for item in home.furniture if item.height > z]
    if not shapes:
        return np.zeros(geometry.shape, dtype=bool)
    # A cell square touches a shape iff its centre lies in the shape grown by half a cell
    # with square corners (the Minkowski sum with the cell).
    grown = shapely.union_all(shapes).buffer(0.5 * geometry.resolution, join_style="mitre")
    shapely.prepare(grown)
    xs, ys = _centres(geometry)
    return shapely.intersects_xy(grown, xs, ys).reshape(geometry.shape)


def exact_occupancy(home: Home, resolution: float = 0.05, *, z: float = 0.3,
                    geometry: GridGeometry | None = None) -> OccupancyMap:
    """The ground-truth occupancy grid of ``home`` at scan height ``z`` metres."""
    geometry = geometry or grid_geometry(home, resolution)
    occupied = obstacle_mask(home, geometry, z)
    inside = footprint_mask(home, geometry)
    occupancy = np.where(occupied, 1.0, np.where(inside, 0.0, -1.0))
    return OccupancyMap(occupancy, geometry.resolution, (*geometry.origin, 0.0))


def label_grid(home: Home, geometry: GridGeometry, names: tuple[str, ...]) -> np.ndarray:
    """``(H, W)`` int32: index into ``names`` of the category of each cell centre's room, -1
    outside every room."""
    lookup = np.array([names.index(room.category) for room in home.rooms] + [-1], dtype=np.int32)
    ids = room_id_grid(home, geometry)
    return lookup[np.where(ids >= 0, ids, len(home.rooms))]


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
        hits += np.bincount(ij[inside, 0] * w + ij[inside, 1], minlength=h * w)
        n = np.floor(np.maximum(r - res, 0.0) / step).astype(np.int64)
        beam = np.repeat(np.arange(len(r)), n)
        dist = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) * step
        pts = np.stack([ox + dist * dx[beam], oy + dist * dy[beam]], axis=1)
        ij = geometry.world_to_cell(pts)
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < h) & (ij[:, 1] >= 0) & (ij[:, 1] < w)
        cells = np.where(inside, ij[:, 0] * w + ij[:, 1], -1)
        first = np.ones(len(cells), dtype=bool)  # a beam's samples: count each cell once
        first[1:] = (cells[1:] != cells[:-1]) | (beam[1:] != beam[:-1])
        passes += np.bincount(cells[first & inside], minlength=h * w)
    seen = hits + passes
    occupancy = np.full(h * w, -1.0)
    occupancy[seen > 0] = hits[seen > 0] / seen[seen > 0]
    return OccupancyMap(occupancy.reshape(h, w), res, (*geometry.origin, 0.0))
