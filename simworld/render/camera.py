"""The robot's camera: intrinsics, its pose from a robot pose, projection and depth tests.

Frames. The robot pose ``[x, y, yaw]`` is in the map frame (REP-103: x forward, y left, z up,
yaw counter-clockwise). The camera sits on the robot at ``CameraInfo.mount`` (``x, y, z`` metres,
``yaw`` radians CCW, ``pitch`` radians, positive looking down). Its body frame is REP-103 too
(x along the optical axis, y left, z up): ``R_body = Rz(yaw_robot + yaw_mount) @ Ry(pitch)``.
OpenGL's camera frame (what pyrender wants) looks along -Z with Y up and X right, so

    X_gl = -y_body,   Y_gl = z_body,   Z_gl = -x_body,

i.e. ``R_gl = R_body @ BODY_FROM_GL`` with the constant :data:`BODY_FROM_GL` below. Image
pixels: ``u`` right, ``v`` down, pixel ``(i, j)`` (row, column) has its centre at
``u = j + 0.5``, ``v = i + 0.5``; the principal point is the image centre and pixels are
square, with focal length ``f = (W / 2) / tan(hfov / 2)``. Depth is the distance along the
optical axis (``z`` in the optical frame), 0 where nothing was drawn.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import maximum_filter

from pliss.errors import PlissInputError
from pliss.io.sequence import CameraInfo, Mount
from pliss.validation import check_array

BODY_FROM_GL = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
"""Columns: the OpenGL camera axes X, Y, Z expressed in the REP-103 camera body frame."""

Z_NEAR = 0.05
"""Metres: nearest depth the renderer draws."""
Z_FAR = 100.0
"""Metres: farthest depth the renderer draws."""


def check_camera(camera) -> CameraInfo:
    """Return ``camera`` if it is a possible pinhole camera; otherwise raise naming the field.

    Width and height must be positive integers, the horizontal field of view in (0, pi) radians.
    """
    if not isinstance(camera, CameraInfo):
        raise PlissInputError(
            f"camera: expected a pliss.io.CameraInfo, got {type(camera).__name__}"
        )
    for name in ("width", "height"):
        value = getattr(camera, name)
        if not isinstance(value, (int, np.integer)) or value <= 0:
            raise PlissInputError(
                f"camera.{name}: expected a positive number of pixels, got {value!r}"
            )
    hfov = camera.hfov
    if not (isinstance(hfov, (int, float, np.floating)) and np.isfinite(hfov) and 0 < hfov < np.pi):
        raise PlissInputError(
            f"camera.hfov: expected a horizontal field of view in (0, pi) radians, got {hfov!r}"
        )
    mount = camera.mount
    if not isinstance(mount, Mount) or not np.all(np.isfinite(
            [mount.x, mount.y, mount.z, mount.yaw, mount.pitch])):
        raise PlissInputError(f"camera.mount: expected a Mount of finite numbers, got {mount!r}")
    return camera


def camera_from_degrees(width: int, height: int, fov_degrees: float, *, mount: Mount | None = None,
                        ) -> CameraInfo:
    """A checked :class:`CameraInfo` from a horizontal field of view in degrees.

    Parameters
    ----------
    width, height : int
        Image size in pixels.
    fov_degrees : float
        Horizontal field of view, in ``(0, 180)`` degrees.
    mount : Mount, optional
        The camera's pose on the robot; by default 1.2 m above the robot's origin, looking
        level (as on Albert-B).

    Returns
    -------
    CameraInfo
        With ``hfov`` in radians.

    Raises
    ------
    PlissInputError
        Naming the field of view or the size that is not one.
    """
    try:
        hfov = float(np.deg2rad(float(fov_degrees)))
    except (TypeError, ValueError):
        raise PlissInputError(f"fov: expected degrees, got {fov_degrees!r}") from None
    if not 0 < hfov < np.pi:
        raise PlissInputError(
            f"fov: expected a field of view in (0, 180) degrees, got {fov_degrees!r}"
        )
    return check_camera(CameraInfo(width=width, height=height, hfov=hfov,
                                   mount=mount if mount is not None else Mount(z=1.2)))


def body_rotation(yaw: float, pitch: float) -> np.ndarray:
    """``(3, 3)``: ``Rz(yaw) @ Ry(pitch)``, the camera body axes in the map frame."""
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rz @ ry


def camera_position_rotation(pose, camera: CameraInfo) -> tuple[np.ndarray, np.ndarray]:
    """The camera centre ``(3,)`` metres and body rotation ``(3, 3)`` for a robot ``pose``."""
    x, y, yaw = check_array(pose, "pose", ndim=1).tolist()
    mount = camera.mount
    c, s = np.cos(yaw), np.sin(yaw)
    position = np.array([x + c * mount.x - s * mount.y, y + s * mount.x + c * mount.y, mount.z])
    return position, body_rotation(yaw + mount.yaw, mount.pitch)


def gl_camera_pose(pose, camera: CameraInfo) -> np.ndarray:
    """``(4, 4)`` OpenGL camera-to-map transform (pyrender's camera node pose)."""
    position, rotation = camera_position_rotation(pose, camera)
    out = np.eye(4)
    out[:3, :3] = rotation @ BODY_FROM_GL
    out[:3, 3] = position
    return out


def project(points, pose, camera: CameraInfo) -> tuple[np.ndarray, np.ndarray]:
    """Project map points into the image.

    Parameters
    ----------
    points : (P, 3) float
        Map frame, metres.
    pose : (3,) float
        Robot pose ``[x m, y m, yaw rad]`` in the map frame (REP-103: yaw counter-clockwise
        about z from +x).
    camera : CameraInfo

    Returns
    -------
    pixels : (P, 2) float
        ``(u, v)``: column and row coordinates (pixel centres at half-integers).
    depth : (P,) float
        Metres along the optical axis (negative behind the camera).
    """
    points = check_array(points, "points", ndim=2)
    position, rotation = camera_position_rotation(pose, camera)
    body = (points - position) @ rotation  # (P, 3) in the body frame
    depth = body[:, 0]
    focal = camera.focal
    with np.errstate(divide="ignore", invalid="ignore"):
        u = camera.width / 2 - focal * body[:, 1] / depth
        v = camera.height / 2 - focal * body[:, 2] / depth
    return np.stack([u, v], axis=1), depth


def visible_by_depth(points, depth_image: np.ndarray, pose, camera: CameraInfo, *,
                     tolerance: float = 0.05, relative: float = 0.02) -> np.ndarray:
    """Which map points the camera sees: in the image, in front, and not behind a surface.

    A point is occluded when the rendered depth around its pixel (the largest in its 3x3
    neighbourhood, so points on edges and corners pass) is nearer than the point by more than
    ``tolerance + relative * depth``. Glass is not in the depth pass, so points seen through
    glass count as visible.

    Parameters
    ----------
    points : (P, 3) float
        Map frame, metres.
    depth_image : (H, W) float
        The depth pass of this pose (metres along the optical axis, 0 = nothing drawn).
    pose : (3,) float
        Robot pose ``[x m, y m, yaw rad]`` in the map frame (yaw counter-clockwise from +x).
    camera : CameraInfo
    tolerance, relative : float
        Metres, and a fraction of the depth.

    Returns
    -------
    (P,) bool
    """
    depth_image = check_array(depth_image, "depth_image", ndim=2)
    if depth_image.shape != (camera.height, camera.width):
        raise PlissInputError(
            f"depth_image: expected shape {(camera.height, camera.width)}, got {depth_image.shape}"
        )
    pixels, depth = project(points, pose, camera)
    inside = (depth > Z_NEAR) & np.all(np.isfinite(pixels), axis=1)
    inside &= (pixels[:, 0] >= 0) & (pixels[:, 0] < camera.width)
    inside &= (pixels[:, 1] >= 0) & (pixels[:, 1] < camera.height)
    surface = np.where(depth_image > 0, depth_image, np.inf)
    farthest = maximum_filter(surface, size=3, mode="nearest")
    visible = np.zeros(len(depth), dtype=bool)
    rows = pixels[inside, 1].astype(int)
    cols = pixels[inside, 0].astype(int)
    limit = farthest[rows, cols] + tolerance + relative * depth[inside]
    visible[inside] = depth[inside] <= limit
    return visible
