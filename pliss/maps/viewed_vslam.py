"""Viewed area on a visual-SLAM feature map: the trapezium heuristic (Sec. IV-B).

Sparse 3D features say little about the floor the camera sees, so the view is a trapezium,
the ground projection of the viewing frustum cut to the features: its sides are rays from
the camera (inside the field of view) through the left-most and right-most visible
features; its base passes through the nearest feature and its far side through the
farthest, both perpendicular to the heading, the far side no farther than a distance
threshold. Only features below a height threshold count, so ceiling points seen from afar do
not stretch the view, and features beyond the distance threshold only say that the view
reaches it: they are ignored for the sides and the base (as the paper's Fig. 7 shows them;
one feature 15 m off at a wide bearing had widened the far side from 2.7 to 5.8 m).

:class:`FeatureFanViewedArea` is an extension beyond the paper: the same features, but the
view is a fan of narrow wedges, each reaching as far as the features seen in its bearing
band. Where the trapezium's far side, set by one far feature seen through a door, spans the
whole field of view and crosses the walls beside the door, the fan follows the walls.
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_array, check_positive


class _FeatureViewedArea:
    """What both viewed areas from features share: thresholds and the usable features."""

    shape = "viewed area"

    def __init__(self, *, hfov: float, max_distance: float = 6.0, max_height: float = 2.5,
                 min_features: int = 2):
        self.hfov = check_positive(hfov, "hfov")
        if self.hfov >= np.pi:
            raise PlissInputError(
                f"hfov: a {self.shape} needs a field of view below π, got {hfov!r}")
        self.max_distance = check_positive(max_distance, "max_distance")
        self.max_height = float(max_height)
        self.min_features = int(check_positive(min_features, "min_features", integer=True))

    def _usable(self, camera_pose, points):
        """Forward, left (m) and bearing (rad) of the features in view below the height
        threshold, or None when fewer than ``min_features``."""
        forward, left, bearing = _camera_frame(camera_pose, points, self.hfov, self.max_height)
        return None if len(forward) < self.min_features else (forward, left, bearing)


class TrapeziumViewedArea(_FeatureViewedArea):
    """Viewed-area trapezia from the features a frame sees.

    Parameters
    ----------
    hfov : float
        Camera horizontal field of view, radians.
    max_distance : float
        Distance threshold in metres along the heading (default 6 m, as the paper).
    max_height : float
        Height threshold in metres above the floor (default 2.5 m).
    min_features : int
        Fewer usable features than this give no polygon (default 2).
    """

    shape = "trapezium"

    def polygon(self, camera_pose: np.ndarray, points: np.ndarray) -> np.ndarray | None:
        """Trapezium ``(4, 2)`` metres (near-right, far-right, far-left, near-left), or None.

        Parameters
        ----------
        camera_pose : (3,) float
            Camera ``[x m, y m, yaw rad]`` in the map frame.
        points : (K, 3) float
            Map-frame positions of the features the frame sees (z above the floor).

        Returns
        -------
        (4, 2) float or None
            None when fewer than ``min_features`` features are usable (below the height
            threshold, in front of the camera, inside the field of view and within the
            distance threshold) or they span no area.
        """
        usable = self._usable(camera_pose, points)
        if usable is None:
            return None
        forward, _, bearing = usable
        within = forward <= self.max_distance
        if within.sum() < self.min_features:
            return None
        far = self.max_distance if not within.all() else forward.max()
        forward, bearing = forward[within], bearing[within]
        near = forward.min()
        right, leftmost = bearing.min(), bearing.max()
        if not (far > near and leftmost > right):
            return None
        local = np.array([
            [near, near * np.tan(right)], [far, far * np.tan(right)],
            [far, far * np.tan(leftmost)], [near, near * np.tan(leftmost)],
        ])
        return _to_map(camera_pose, local)


def _to_map(camera_pose, local: np.ndarray) -> np.ndarray:
    """Points ``(K, 2)`` from the camera's ground frame (x forward, y left) to the map's."""
    cos, sin = np.cos(camera_pose[2]), np.sin(camera_pose[2])
    return np.asarray(camera_pose[:2]) + local @ np.array([[cos, -sin], [sin, cos]]).T


def _camera_frame(camera_pose, points, hfov, max_height):
    """Forward and left distances (m) and bearings (rad) of the usable features."""
    camera_pose = check_array(camera_pose, "camera_pose", ndim=1)
    points = check_array(points, "points", ndim=2)
    if points.shape[1] != 3:
        raise PlissInputError(f"points: expected shape (K, 3), got {points.shape}")
    cos, sin = np.cos(camera_pose[2]), np.sin(camera_pose[2])
    dx, dy = points[:, 0] - camera_pose[0], points[:, 1] - camera_pose[1]
    forward = cos * dx + sin * dy
    left = -sin * dx + cos * dy
    bearing = np.arctan2(left, forward)
    usable = (points[:, 2] < max_height) & (forward > 0) & (np.abs(bearing) <= 0.5 * hfov)
    return forward[usable], left[usable], bearing[usable]


class FeatureFanViewedArea(_FeatureViewedArea):
    """Viewed area as a fan of wedges reaching the features seen in each bearing band.

    The field of view is cut into ``bins`` equal bearing bands; a band reaches the farthest
    usable feature in it (ground distance, at most ``max_distance``), a band without features
    the nearer of its nearest non-empty neighbours' reaches. The fan starts at the camera,
    like the laser's viewed area (the trapezium's base at the nearest feature would leave
    nothing of a wall seen square on). Not in the paper.

    Parameters
    ----------
    hfov : float
        Camera horizontal field of view, radians.
    max_distance : float
        Distance threshold in metres (default 6 m).
    max_height : float
        Height threshold in metres above the floor (default 2.5 m).
    bins : int
        Bearing bands across the field of view (default 32: about 2° each at 65°).
    min_features : int
        Fewer usable features than this give no polygon (default 2).
    """

    shape = "fan"

    def __init__(self, *, hfov: float, max_distance: float = 6.0, max_height: float = 2.5,
                 bins: int = 32, min_features: int = 2):
        super().__init__(hfov=hfov, max_distance=max_distance, max_height=max_height,
                         min_features=min_features)
        self.bins = int(check_positive(bins, "bins", integer=True))

    def polygon(self, camera_pose: np.ndarray, points: np.ndarray) -> np.ndarray | None:
        """Fan ``(2 * bins + 1, 2)`` metres: the camera, then the band ends from the right.

        Parameters
        ----------
        camera_pose : (3,) float
            Camera ``[x m, y m, yaw rad]`` in the map frame.
        points : (K, 3) float
            Map-frame positions of the features the frame sees (z above the floor).

        Returns
        -------
        (2 * bins + 1, 2) float or None
            Counter-clockwise; None when fewer than ``min_features`` features are usable.
        """
        usable = self._usable(camera_pose, points)
        if usable is None:
            return None
        forward, left, bearing = usable
        edges = np.linspace(-0.5 * self.hfov, 0.5 * self.hfov, self.bins + 1)
        band = np.clip(np.searchsorted(edges, bearing, side="right") - 1, 0, self.bins - 1)
        reach = np.full(self.bins, np.nan)
        np.fmax.at(reach, band, np.minimum(np.hypot(forward, left), self.max_distance))
        filled = np.flatnonzero(~np.isnan(reach))
        # An empty band takes the nearer of its nearest filled neighbours on either side.
        after = np.searchsorted(filled, np.arange(self.bins))
        above = filled[np.minimum(after, len(filled) - 1)]
        below = filled[np.maximum(after - 1, 0)]
        reach = np.where(np.isnan(reach), np.minimum(reach[below], reach[above]), reach)
        angles = np.column_stack([edges[:-1], edges[1:]]).ravel()
        radii = np.repeat(reach, 2)
        local = np.concatenate([
            [[0.0, 0.0]],
            np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]),
        ])
        return _to_map(camera_pose, local)
