"""Which rooms a camera can see: 2D portal culling through doors, glass walls and windows.

Rooms only see each other through *portals*: door openings, glass walls and windows in walls
between two rooms. From the camera's room, each portal inside the current horizontal view
interval narrows it to the portal's angular extent and opens the room behind; what no chain
of portals reaches cannot appear in the image, so the renderer skips drawing it. The test is
conservative (it ignores the portals' heights and furniture in the way) and exact where it
matters: rendering with and without culling gives the same pixels (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simworld.render.camera import camera_position_rotation

NEAR_PORTAL = 0.3
"""Metres: a camera this close to a portal sees through all of it (it may stand in it)."""


@dataclass(frozen=True)
class Portal:
    """An opening between rooms ``rooms`` along the segment ``a -> b`` (metres)."""

    rooms: tuple[int, int]
    a: np.ndarray
    b: np.ndarray


def home_portals(home) -> tuple[Portal, ...]:
    """Every door, glass wall and inner window of ``home`` as a :class:`Portal`."""
    portals = []
    for door in home.doors:
        a, b = door.jambs
        portals.append(Portal(tuple(door.rooms), a, b))
    for wall in home.walls:
        if min(wall.rooms) < 0:
            continue
        if wall.glass:
            portals.append(Portal(tuple(wall.rooms), wall.start, wall.end))
        for opening in wall.openings:
            if opening.kind != "door":  # doors are in home.doors already
                portals.append(Portal(tuple(wall.rooms), wall.point_at(opening.start),
                                      wall.point_at(opening.end)))
    return tuple(portals)


def view_half_angle(camera) -> float | None:
    """Largest horizontal angle (radians) of any image corner from the camera's heading.

    ``None`` when the view reaches straight down or up (every direction is in view).
    """
    focal = camera.focal
    half_w, half_h = camera.width / 2 / focal, camera.height / 2 / focal
    _, rotation = camera_position_rotation(np.zeros(3), _level(camera))
    corners = np.array([[1.0, sx * half_w, sy * half_h] for sx in (-1, 1) for sy in (-1, 1)])
    world = corners @ rotation.T
    forward = world[:, 0]
    if np.any(forward <= 1e-6):
        return None
    return float(np.max(np.abs(np.arctan2(world[:, 1], forward))))


def _level(camera):
    # The camera's pitch with its yaw zeroed: the half angle is measured from its heading.
    from dataclasses import replace

    return replace(camera, mount=replace(camera.mount, x=0.0, y=0.0, yaw=0.0))


def _wrap(angle):
    return (angle + np.pi) % (2 * np.pi) - np.pi


def _segment_distance(point, a, b) -> float:
    ab = b - a
    s = np.clip(np.dot(point - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(point - (a + s * ab)))


def visible_rooms(home, portals, pose, camera, half_angle: float | None) -> set[int] | None:
    """Rooms the camera at robot ``pose`` may see, or ``None`` for "assume all".

    Parameters
    ----------
    home : simworld.home.Home
    portals : tuple of Portal
        From :func:`home_portals`.
    pose : (3,) float
        Robot pose ``[x m, y m, yaw rad]``.
    camera : CameraInfo
    half_angle : float or None
        From :func:`view_half_angle`.
    """
    if half_angle is None:
        return None
    position, rotation = camera_position_rotation(np.asarray(pose, dtype=float), camera)
    eye = position[:2]
    start = int(home.room_at(eye))
    if start < 0:
        return None
    heading = float(np.arctan2(rotation[1, 0], rotation[0, 0]))
    margin = 0.02
    seen = {start}
    stack = [(start, -half_angle - margin, half_angle + margin, -1)]
    steps = 0
    while stack:
        room, lo, hi, came_through = stack.pop()
        steps += 1
        if steps > 10_000:  # a pathological plan: fall back to drawing everything
            return None
        for k, portal in enumerate(portals):
            if room not in portal.rooms or k == came_through:
                continue
            other = portal.rooms[1] if portal.rooms[0] == room else portal.rooms[0]
            if _segment_distance(eye, portal.a, portal.b) < NEAR_PORTAL:
                new_lo, new_hi = lo, hi
            else:
                rel = np.stack([portal.a, portal.b]) - eye
                angles = _wrap(np.arctan2(rel[:, 1], rel[:, 0]) - heading)
                a0, a1 = sorted(angles.tolist())
                if a1 - a0 > np.pi:  # the portal straddles the direction behind the camera
                    continue
                new_lo, new_hi = max(lo, a0), min(hi, a1)
            if new_lo < new_hi:
                seen.add(other)
                stack.append((other, new_lo, new_hi, k))
    return seen
