"""Viewed area on a laser occupancy map: ray-trace inside the camera's field of view.

The scan the camera's view would give is simulated by casting rays through the occupancy
grid (Sec. IV-A of the map-labeling paper), smoothed over a window of about 5 degrees whose
weights fall off from the centre so that narrow "peninsulas" through gaps do not reach into
the next place, and closed into a polygon with the camera position.

The paper gives the window and its falling weights, not how they combine the ranges. The
default here is their weighted median, a reading of ours: a spike narrower than half the
window's weight is removed outright and a wall's edge stays where it is; the weighted mean
(``smoothing="mean"``, the usual smoothing filter) spreads a spike over the window and
rounds the edges. On the rendered homes the two map within about two points of each other,
either way. The view is cut at 6 m by default, the visual-SLAM paper's distance threshold:
the paper gives the laser none, and the laser's own ``range_max`` is what it measures, not
what the camera's frame is about.
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import OccupancyMap
from pliss.validation import check_array, check_choice, check_positive

SMOOTHING = ("median", "mean", "none")


def raycast(
    grid: OccupancyMap,
    origin: np.ndarray,
    angles: np.ndarray,
    max_range: float,
    *,
    unknown_blocks: bool = True,
) -> np.ndarray:
    """Exact distance along each ray to the first blocking cell (grid traversal, vectorised).

    Parameters
    ----------
    grid : OccupancyMap
        Occupied cells block; leaving the grid ends a ray.
    origin : (2,) float
        Ray start in map-frame metres. Its own cell never blocks.
    angles : (B,) float
        Ray directions in radians, map frame.
    max_range : float
        Rays that hit nothing stop here (metres).
    unknown_blocks : bool
        Whether unknown cells block too (default True: a ray does not see through what the
        map does not know).

    Returns
    -------
    (B,) float
        Distances in metres, at most ``max_range``.
    """
    origin = check_array(origin, "origin", ndim=1)
    angles = check_array(angles, "angles", ndim=1)
    blocked = grid.occupied | (grid.unknown if unknown_blocks else False)
    return _raycast(blocked, grid.geometry, origin, angles, max_range)


def _raycast(blocked, geometry, origin, angles, max_range) -> np.ndarray:
    # A ray enters a new cell exactly where it crosses a grid line. For each axis the crossings
    # form an arithmetic sequence, and the cell entered at each is known in closed form, so
    # the first blocking cell is found without sorting the crossings of the two axes.
    res = geometry.resolution
    h, w = blocked.shape
    u0 = (origin[0] - geometry.origin[0]) / res
    v0 = (origin[1] - geometry.origin[1]) / res
    limit = max_range / res
    # A ray from inside the grid leaves it within h + w crossings (and stops there), so a
    # range longer than the map costs no more than the map.
    k = np.arange(min(int(np.ceil(limit)), h + w) + 1)
    rays = np.arange(angles.size)
    hit = np.full(angles.size, limit)
    for start, other, along, across, x_axis in (
        (u0, v0, np.cos(angles), np.sin(angles), True),
        (v0, u0, np.sin(angles), np.cos(angles), False),
    ):
        moving = along != 0
        step = np.where(along > 0, 1.0, -1.0)
        # Moving down from a grid line, that line is the first crossed (at t = 0).
        first = np.where(along > 0, np.floor(start) + 1, np.floor(start))
        lines = first[:, None] + step[:, None] * k  # (B, K) grid lines crossed
        safe = np.where(moving, along, 1.0)
        t = np.where(moving[:, None], (lines - start) / safe[:, None], limit + 1.0)
        entered = (lines - (along < 0)[:, None]).astype(np.int64)  # index of the new cell
        side = np.floor(other + np.minimum(t, limit + 1.0) * across[:, None]).astype(np.int64)
        row, col = (side, entered) if x_axis else (entered, side)
        outside = (row < 0) | (row >= h) | (col < 0) | (col >= w)
        stop = outside | blocked[np.clip(row, 0, h - 1), np.clip(col, 0, w - 1)]
        stop &= t <= limit
        first_stop = np.argmax(stop, axis=1)
        found = stop[rays, first_stop]
        hit = np.where(found, np.minimum(hit, t[rays, first_stop]), hit)
    return np.minimum(hit * res, max_range)


def smooth_ranges(ranges: np.ndarray, half_width: int, *, method: str = "median") -> np.ndarray:
    """Smooth a scan with centre-weighted (triangular) weights over ``2 * half_width + 1`` beams.

    Parameters
    ----------
    ranges : (B,) float
        Ranges in metres, finite.
    half_width : int
        Beams on either side of the centre.
    method : {"median", "mean", "none"}
        ``"median"``: weighted median (a spike narrower than half the window's weight is
        removed outright and wall edges stay sharp); ``"mean"``: weighted mean (the spike is
        spread over the window, damped); ``"none"``: unchanged.
        At the ends of the scan the window is cut and the weights renormalised.

    Returns
    -------
    (B,) float
    """
    check_choice(method, "method", SMOOTHING)
    ranges = check_array(ranges, "ranges", ndim=1)
    if method == "none" or half_width == 0 or ranges.size < 2:
        return ranges.copy()
    offsets = np.arange(-half_width, half_width + 1)
    weights = (half_width + 1 - np.abs(offsets)).astype(float)
    index = np.arange(ranges.size)[:, None] + offsets
    valid = (index >= 0) & (index < ranges.size)
    values = ranges[np.clip(index, 0, ranges.size - 1)]
    wts = np.where(valid, weights, 0.0)
    if method == "mean":
        return (values * wts).sum(axis=1) / wts.sum(axis=1)
    order = np.argsort(values, axis=1)
    sorted_values = np.take_along_axis(values, order, axis=1)
    cumulative = np.cumsum(np.take_along_axis(wts, order, axis=1), axis=1)
    pick = np.argmax(cumulative >= 0.5 * cumulative[:, -1:], axis=1)
    return sorted_values[np.arange(ranges.size), pick]


class LaserViewedArea:
    """Viewed-area polygons from a laser occupancy map.

    Parameters
    ----------
    grid : OccupancyMap
        The map the robot localised in.
    hfov : float
        Camera horizontal field of view, radians.
    max_range : float
        Metres; the view is cut here (default 6 m).
    beam_step : float
        Angle between simulated beams, radians (default 0.5 degree, as the paper's scan).
    window : float
        Smoothing window width, radians (default 5 degrees: five beams either side).
    smoothing : {"median", "mean", "none"}
        See :func:`smooth_ranges`.
    unknown_blocks : bool
        Whether unknown cells stop rays (default True: one does not label unmapped space).
    """

    def __init__(
        self,
        grid: OccupancyMap,
        *,
        hfov: float,
        max_range: float = 6.0,
        beam_step: float = np.deg2rad(0.5),
        window: float = np.deg2rad(5.0),
        smoothing: str = "median",
        unknown_blocks: bool = True,
    ):
        self.grid = grid
        self.hfov = check_positive(hfov, "hfov")
        if self.hfov >= 2 * np.pi:
            raise PlissInputError(f"hfov: expected less than 2π radians, got {hfov!r}")
        self.max_range = check_positive(max_range, "max_range")
        self.beam_step = check_positive(beam_step, "beam_step")
        self.window = check_positive(window, "window", strict=False)
        self.smoothing = check_choice(smoothing, "smoothing", SMOOTHING)
        self.unknown_blocks = bool(unknown_blocks)
        self._blocked = grid.occupied | (grid.unknown if self.unknown_blocks else False)
        n = max(int(np.ceil(self.hfov / self.beam_step)), 1) + 1
        self.offsets = np.linspace(-0.5 * self.hfov, 0.5 * self.hfov, n)  # right to left
        self.half_width = round(0.5 * self.window / (self.hfov / (n - 1)))

    def ranges(self, camera_pose: np.ndarray) -> np.ndarray:
        """Smoothed ranges ``(B,)`` in metres over the field of view, right to left."""
        angles = camera_pose[2] + self.offsets
        raw = _raycast(self._blocked, self.grid.geometry, camera_pose[:2], angles, self.max_range)
        return smooth_ranges(raw, self.half_width, method=self.smoothing)

    def polygon(self, camera_pose: np.ndarray) -> np.ndarray | None:
        """Viewed-area polygon ``(B + 1, 2)`` metres (camera, then endpoints), or None if empty.

        Parameters
        ----------
        camera_pose : (3,) float
            Camera ``[x m, y m, yaw rad]`` in the map frame.
        """
        camera_pose = check_array(camera_pose, "camera_pose", ndim=1)
        ranges = self.ranges(camera_pose)
        if not np.any(ranges > 0):
            return None
        angles = camera_pose[2] + self.offsets
        ends = camera_pose[:2] + ranges[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1)
        return np.vstack([camera_pose[:2], ends])
