"""A label grid coarser than the map: whole multiples of the map's cells, same origin.

ROS maps are often 5 cm; the paper labels a 20 cm grid. A label cell is a ``factor x factor``
block of map cells, so the label grid stays aligned with ``map.yaml`` (same origin).
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry, OccupancyMap


def cell_factor(grid: OccupancyMap, resolution: float | None) -> int:
    """Map cells per label cell along each axis for a label ``resolution`` in metres."""
    if resolution is None:
        return 1
    ratio = float(resolution) / grid.resolution
    factor = round(ratio)
    if factor < 1 or abs(ratio - factor) > 1e-6 * max(ratio, 1.0):
        raise PlissInputError(
            f"resolution (--resolution): expected a whole multiple of the map's "
            f"{grid.resolution} m cells, got {resolution!r} m"
        )
    h, w = grid.occupancy.shape
    if factor > max(h, w):
        raise PlissInputError(
            f"resolution (--resolution): expected a label cell no larger than the map "
            f"({max(h, w) * grid.resolution:g} m across), got {resolution:g} m")
    return factor


def coarsen_geometry(geometry: GridGeometry, factor: int) -> GridGeometry:
    """The label grid covering ``geometry`` with cells ``factor`` times larger."""
    h, w = geometry.shape
    return GridGeometry(
        (-(-h // factor), -(-w // factor)), geometry.resolution * factor, geometry.origin
    )


def coarsen_map(grid: OccupancyMap, factor: int) -> OccupancyMap:
    """Pool blocks of ``factor x factor`` cells: occupied if any is, else free if any is (a
    block that is all unknown stays unknown). The CRF takes from it which unviewed cells are
    free; its walls it reads on the map's own cells (:func:`pliss.maps.crf.wall_weights`).
    """
    if factor == 1:
        return grid
    h, w = grid.occupancy.shape
    geometry = coarsen_geometry(grid.geometry, factor)
    hh, ww = geometry.shape
    pad = np.full((hh * factor, ww * factor), -1.0)
    pad[:h, :w] = grid.occupancy
    blocks = pad.reshape(hh, factor, ww, factor)
    occupied = (blocks > grid.occupied_thresh).any(axis=(1, 3))
    free = ((blocks >= 0) & (blocks < grid.free_thresh)).any(axis=(1, 3))
    occupancy = np.where(occupied, 1.0, np.where(free, 0.0, -1.0))
    return OccupancyMap(occupancy, geometry.resolution, grid.origin, grid.occupied_thresh,
                        grid.free_thresh)


def refine_labels(labels: np.ndarray, factor: int, shape: tuple[int, int]) -> np.ndarray:
    """Labels of a coarse grid ``(h, w)`` spread onto the fine grid of ``shape`` (H, W)."""
    fine = np.repeat(np.repeat(np.asarray(labels), factor, axis=0), factor, axis=1)
    return fine[: shape[0], : shape[1]]


MAX_FEATURE_GRID_CELLS = 25_000_000  # 250 m square at 5 cm: any home, in a few GB at most


def feature_geometry(
    points: np.ndarray, poses: np.ndarray, resolution: float, *, margin: float = 0.5
) -> GridGeometry:
    """A grid covering feature points ``(P, 3)`` and poses ``(T, 3)`` plus ``margin`` metres.

    For a visual-SLAM Sequence without ``map.yaml``; the origin is a multiple of
    ``resolution`` so grids of the same place line up.
    """
    xy = np.vstack([np.asarray(points)[:, :2], np.asarray(poses)[:, :2]])
    if not len(xy) or not np.isfinite(xy).all():
        raise PlissInputError("features and poses: expected finite points to size the grid")
    low = np.floor((xy.min(axis=0) - margin) / resolution) * resolution
    high = xy.max(axis=0) + margin
    width, height = (float(v) for v in high - low)
    # Python floats: a product too large is inf, never a wrapped integer.
    cells = float(np.ceil(width / resolution)) * float(np.ceil(height / resolution))
    if not cells <= MAX_FEATURE_GRID_CELLS:
        count = f"{cells:,.0f}" if cells < 1e15 else "over 10^15"
        raise PlissInputError(
            f"resolution: {resolution:g} m cells over the features' {width:.1f} x {height:.1f} m "
            f"make {count} cells; expected at most {MAX_FEATURE_GRID_CELLS:,} (a coarser "
            f"resolution)")
    w, h = np.ceil((high - low) / resolution).astype(int)
    return GridGeometry((int(h), int(w)), float(resolution), (float(low[0]), float(low[1])))
