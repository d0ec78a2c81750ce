"""Camera poses in the map frame: timestamp interpolation and the camera mount."""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.io.sequence import Mount
from pliss.validation import check_array


def interpolate_poses(times: np.ndarray, poses: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Poses at ``query`` times by linear interpolation (yaw along the shorter arc).

    Parameters
    ----------
    times : (T,) float
        Pose timestamps in seconds, non-decreasing.
    poses : (T, 3) float
        ``[x m, y m, yaw rad]`` in the map frame; a row of ``nan`` is a time without a pose.
    query : (Q,) float
        Times to interpolate at; times outside ``[times[0], times[-1]]`` take the end pose
        (the pose is held, as a robot standing still).

    Returns
    -------
    (Q, 3) float
        ``nan`` where a bracketing row has no pose: a gap in the poses is never bridged.
    """
    times = check_array(times, "times", ndim=1, min_rows=1)
    poses = check_array(poses, "poses", ndim=2, finite=False)
    if poses.shape != (times.size, 3):
        raise PlissInputError(f"poses: expected shape ({times.size}, 3), got {poses.shape}")
    if np.any(np.diff(times) < 0):
        k = int(np.flatnonzero(np.diff(times) < 0)[0]) + 1
        raise PlissInputError(f"times: expected non-decreasing timestamps, row {k} goes back")
    query = check_array(query, "query", ndim=1)
    # np.interp gives nan between a row and a nan neighbour; yaw is unwrapped over the rows
    # with a pose only (a nan would spoil every later row's unwrapping).
    yaw = poses[:, 2].copy()
    known = np.isfinite(yaw)
    yaw[known] = np.unwrap(yaw[known])
    out = np.stack(
        [np.interp(query, times, poses[:, 0]), np.interp(query, times, poses[:, 1]),
         np.interp(query, times, yaw)], axis=1,
    )
    out[:, 2] = np.angle(np.exp(1j * out[:, 2]))
    return out


def camera_poses(
    times: np.ndarray, poses: np.ndarray, mount: Mount, *, time_offset: float = 0.0
) -> np.ndarray:
    """Camera ``[x m, y m, yaw rad]`` per frame in the map frame.

    Parameters
    ----------
    times : (T,) float
        Frame timestamps (s) on the pose clock.
    poses : (T, 3) float
        Robot base poses at ``times``; a row of ``nan`` (no pose) gives ``nan``, and so does a
        ``time_offset`` that takes a frame next to one.
    mount : Mount
        The camera's pose on the robot base.
    time_offset : float
        Seconds added to each frame's timestamp before the pose is looked up: an image
        stamped ``t`` was taken at pose time ``t + time_offset`` (laser-camera offset).

    Returns
    -------
    (T, 3) float
    """
    times = check_array(times, "times", ndim=1)
    base = interpolate_poses(times, poses, times + float(time_offset)) if time_offset else (
        check_array(poses, "poses", ndim=2, finite=False)
    )
    cos, sin = np.cos(base[:, 2]), np.sin(base[:, 2])
    x = base[:, 0] + cos * mount.x - sin * mount.y
    y = base[:, 1] + sin * mount.x + cos * mount.y
    return np.stack([x, y, base[:, 2] + mount.yaw], axis=1)


def check_inside(poses: np.ndarray, geometry: GridGeometry, *, source: str = "poses",
                 frames: np.ndarray | None = None) -> None:
    """Raise naming the first pose outside the grid (by its entry of ``frames`` if given)."""
    outside = ~geometry.contains(np.asarray(poses)[:, :2])
    if outside.any():
        row = int(np.flatnonzero(outside)[0])
        k = row if frames is None else int(frames[row])
        x_min, x_max, y_min, y_max = geometry.extent
        raise PlissInputError(
            f"frame {k}: pose ({poses[row, 0]:.3f}, {poses[row, 1]:.3f}) m lies outside the map "
            f"[{x_min:.3f}, {x_max:.3f}] x [{y_min:.3f}, {y_max:.3f}] m "
            f"({int(outside.sum())} of {len(poses)} poses outside)",
            source=source,
        )
