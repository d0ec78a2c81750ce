"""Viewed area on a visual-SLAM feature map: the trapezium heuristic (Sec. IV-B).

Sparse 3D features say little about the floor the camera sees, so the view is a trapezium,
the ground projection of the viewing frustum cut to the features: its sides are rays from
the camera (inside the field of view) through the left-most and right-most visible
features; its base passes through the nearest feature and its far side through the
farthest, both perpendicular to the heading, the far side no farther than a distance
threshold. Only features below a height threshold count, so ceiling points seen from afar do
not stretch the view.
"""

from __future__ import annotations

import numpy as np

from pliss._validation import check_array, check_positive
from pliss.errors import PlissInputError


class TrapeziumViewedArea:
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

    def __init__(
        self,
        *,
        hfov: float,
        max_distance: float = 6.0,
        max_height: float = 2.5,
        min_features: int = 2,
    ):
        self.hfov = check_positive(hfov, "hfov")
        if self.hfov >= np.pi:
            raise PlissInputError(f"hfov: a trapezium needs a field of view below π, got {hfov!r}")
        self.max_distance = check_positive(max_distance, "max_distance")
        self.max_height = float(max_height)
        self.min_features = int(check_positive(min_features, "min_features", integer=True))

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
            threshold, in front of the camera and inside the field of view) or they span no
            area.
        """
        camera_pose = check_array(camera_pose, "camera_pose", ndim=1)
        points = check_array(points, "points", ndim=2)
        if points.shape[1] != 3:
            raise PlissInputError(f"points: expected shape (K, 3), got {points.shape}")
        cos, sin = np.cos(camera_pose[2]), np.sin(camera_pose[2])
        dx, dy = points[:, 0] - camera_pose[0], points[:, 1] - camera_pose[1]
        forward = cos * dx + sin * dy
        left = -sin * dx + cos * dy
        bearing = np.arctan2(left, forward)
        usable = (points[:, 2] < self.max_height) & (forward > 0)
        usable &= np.abs(bearing) <= 0.5 * self.hfov
        if usable.sum() < self.min_features:
            return None
        forward, bearing = forward[usable], bearing[usable]
        near = forward.min()
        far = min(forward.max(), self.max_distance)
        right, leftmost = bearing.min(), bearing.max()
        if not (far > near and leftmost > right):
            return None
        local = np.array([
            [near, near * np.tan(right)], [far, far * np.tan(right)],
            [far, far * np.tan(leftmost)], [near, near * np.tan(leftmost)],
        ])
        rotation = np.array([[cos, -sin], [sin, cos]])
        return camera_pose[:2] + local @ rotation.T
