"""Sparse 3D features, as a visual-SLAM map would hold, and which frames see them.

Points (map frame, metres) are placed where a feature detector fires: on the vertical edges of
wall pieces (wall ends, door and window jambs) and their floor and top corners, on the corners
and top surface of furniture, and on textured wall faces (``texture_density`` points per square
metre on each face that faces a room; glass carries none). Each wall point is pushed 1 mm off
its face and remembers the face's normal.

A point is visible from a frame when it is in the camera's field of view (horizontal and
vertical, pitch included), between ``min_range`` and ``max_range`` metres, on the front side of
its face, and not occluded: the 3D segment from the camera to the point crosses no opaque wall
where the wall is solid (openings let the view through at their heights; glass walls never
occlude) and passes through no piece of furniture below its height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliss.io.sequence import CameraInfo, FeatureMap
from pliss.validation import as_generator
from simworld.home import OUTSIDE, Home

OFFSET = 1e-3  # metres off the face


@dataclass(frozen=True)
class FeaturePoints:
    """Points ``(P, 3)`` metres and their face normals ``(P, 2)`` (zero: seen from any side)."""

    points: np.ndarray
    normals: np.ndarray


def make_points(home: Home, *, rng=None, texture_density: float = 1.5,
                edge_points: int = 4) -> FeaturePoints:
    """Sample the feature points of ``home`` (reproducible from ``rng``)."""
    rng = as_generator(rng)
    points, normals = [], []
    corner_inset = max((w.thickness for w in home.walls), default=0.0) / 2 + OFFSET

    def add(xy, z, normal):
        xy = np.atleast_2d(xy)
        z = np.broadcast_to(np.asarray(z, dtype=float), (len(xy),))
        points.append(np.column_stack([xy, z]))
        normals.append(np.broadcast_to(np.asarray(normal, dtype=float), (len(xy), 2)))

    for wall in home.walls:
        half = 0.5 * wall.thickness + OFFSET
        for side, room in ((+1.0, wall.rooms[1]), (-1.0, wall.rooms[0])):
            if room == OUTSIDE or wall.glass:
                continue
            n = side * wall.normal
            # Textured face: uniform on the face, rejected where an opening is.
            n_tex = rng.poisson(texture_density * wall.length * wall.height)
            s = rng.uniform(0, wall.length, n_tex)
            z = rng.uniform(0, wall.height, n_tex)
            keep = np.ones(n_tex, dtype=bool)
            for o in wall.openings:
                keep &= ~((s >= o.start) & (s <= o.end) & (z >= o.bottom) & (z < o.top))
            add(wall.start + s[keep, None] * wall.direction + half * n, z[keep], n)
            # Edges of solid pieces at two representative heights (floor and top corners too).
            # A wall's ends are moved in by the half thickness of the walls meeting there: the
            # room's corner is at the meeting wall's face, not its centre line (a point there
            # sat inside that wall and was seen through it from the next room).
            inset = min(corner_inset, 0.5 * wall.length)
            ends = {inset, wall.length - inset}
            for o in wall.openings:
                ends |= {o.start, o.end}
            for e in sorted(ends):
                zs = np.concatenate([[0.0, wall.height],
                                     rng.uniform(0.1, wall.height - 0.1, edge_points)])
                add(np.repeat((wall.point_at(e) + half * n)[None], len(zs), 0), zs, n)
    for item in home.furniture:
        corners = item.footprint
        centre = item.center
        outward = corners - centre
        grow = corners + OFFSET * outward / np.linalg.norm(outward, axis=1)[:, None]
        add(grow, 0.0, (0.0, 0.0))
        add(grow, item.height + OFFSET, (0.0, 0.0))
        n_top = rng.poisson(4.0 * item.size[0] * item.size[1]) + 1
        local = (rng.uniform(-0.5, 0.5, (n_top, 2)) * item.size)
        c, s = np.cos(item.yaw), np.sin(item.yaw)
        add(local @ np.array([[c, s], [-s, c]]) + centre, item.height + OFFSET, (0.0, 0.0))
    return FeaturePoints(np.concatenate(points), np.concatenate(normals))


def _camera_frames(poses: np.ndarray, camera: CameraInfo) -> tuple[np.ndarray, np.ndarray]:
    m = camera.mount
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    xy = poses[:, :2] + np.stack([c * m.x - s * m.y, s * m.x + c * m.y], axis=1)
    return np.column_stack([xy, np.full(len(poses), m.z)]), poses[:, 2] + m.yaw


def _wall_occluded(cam, pts, home: Home) -> np.ndarray:
    """``(K,)`` bool: segment ``cam[k] -> pts[k]`` (3D) hits a solid opaque wall.

    A wall is solid between its two faces (``thickness / 2`` either side of its centre line,
    its ends extended as far, as :meth:`simworld.home.Home.wall_pieces` closes corners): the
    segment is blocked where it crosses either face at a solid part (not an opening at that
    height). Its centre line alone let a view through a jamb's thickness, and a point inside
    a wall be seen from both sides.
    """
    walls = [w for w in home.walls if not w.glass]
    blocked = np.zeros(len(cam), dtype=bool)
    d = pts[:, :2] - cam[:, :2]
    for wall in walls:
        half = 0.5 * wall.thickness
        along = half * wall.direction
        for side in ((-1.0, 1.0) if half > 0 else (0.0,)):
            start = wall.start + side * half * wall.normal - along
            e = (wall.end + side * half * wall.normal + along) - start
            denom = d[:, 0] * e[1] - d[:, 1] * e[0]
            rel = start - cam[:, :2]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (rel[:, 0] * e[1] - rel[:, 1] * e[0]) / denom
                u = (rel[:, 0] * d[:, 1] - rel[:, 1] * d[:, 0]) / denom
            hit = (denom != 0) & (t > 0) & (t < 1 - 1e-9) & (u >= 0) & (u <= 1)
            if not hit.any():
                continue
            z = cam[:, 2] + t * (pts[:, 2] - cam[:, 2])
            solid = hit & (z >= 0) & (z < wall.height)
            s = u * (wall.length + 2 * half) - half  # along the centre line, from its start
            for o in wall.openings:
                solid &= ~((s >= o.start) & (s <= o.end) & (z >= o.bottom) & (z < o.top))
            blocked |= solid
    return blocked


def _furniture_occluded(cam, pts, home: Home) -> np.ndarray:
    """``(K,)`` bool: segment ``cam[k] -> pts[k]`` passes through a box below its top."""
    blocked = np.zeros(len(cam), dtype=bool)
    lo_xy = np.minimum(cam[:, :2], pts[:, :2])
    hi_xy = np.maximum(cam[:, :2], pts[:, :2])
    for item in home.furniture:
        corners = item.footprint
        near = np.flatnonzero((lo_xy <= corners.max(axis=0)).all(axis=1)
                              & (hi_xy >= corners.min(axis=0)).all(axis=1)
                              & (np.minimum(cam[:, 2], pts[:, 2]) < item.height))
        if not len(near):
            continue
        c, s = np.cos(item.yaw), np.sin(item.yaw)
        rot = np.array([[c, -s], [s, c]])  # box frame -> map; its transpose maps back
        p0 = (cam[near, :2] - item.center) @ rot
        p1 = (pts[near, :2] - item.center) @ rot
        d = p1 - p0
        t0 = np.zeros(len(near))
        t1 = np.full(len(near), 1.0 - 1e-6)
        for axis in (0, 1):
            half = 0.5 * item.size[axis]
            with np.errstate(divide="ignore", invalid="ignore"):
                ta = (-half - p0[:, axis]) / d[:, axis]
                tb = (half - p0[:, axis]) / d[:, axis]
            parallel = d[:, axis] == 0
            inside = np.abs(p0[:, axis]) <= half
            lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
            hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
            t0, t1 = np.maximum(t0, lo), np.minimum(t1, hi)
        rise = pts[near, 2] - cam[near, 2]
        z0 = cam[near, 2] + t0 * rise
        z1 = cam[near, 2] + t1 * rise
        blocked[near] |= (t0 < t1) & (np.minimum(z0, z1) < item.height - 1e-6)
    return blocked


def visibility(home: Home, features: FeaturePoints, poses: np.ndarray, camera: CameraInfo, *,
               min_range: float = 0.1, max_range: float = 6.0) -> FeatureMap:
    """Which points each frame sees (field of view, range, facing, occlusion).

    Parameters
    ----------
    poses : (T, 3) float
        Robot poses ``[x m, y m, yaw rad]``.
    camera : CameraInfo
        Field of view and mount (height ``mount.z``, ``pitch`` positive looking down).

    Returns
    -------
    FeatureMap
        Points and CSR visibility (indices sorted within each frame).
    """
    cams, yaws = _camera_frames(np.asarray(poses, dtype=float), camera)
    pts, normals = features.points, features.normals
    half_h, half_v = 0.5 * camera.hfov, 0.5 * camera.vfov
    pitch = camera.mount.pitch
    counts = np.zeros(len(cams), dtype=np.int64)
    indices = []
    chunk = max(1, 2_000_000 // max(len(pts), 1))
    for f0 in range(0, len(cams), chunk):
        cam, yaw = cams[f0 : f0 + chunk, None, :], yaws[f0 : f0 + chunk, None]
        rel = pts[None] - cam  # (F, P, 3)
        c, s = np.cos(yaw), np.sin(yaw)
        fwd = rel[..., 0] * c + rel[..., 1] * s
        left = -rel[..., 0] * s + rel[..., 1] * c
        # Pitch down by `pitch`: rotate (fwd, z) about the camera's left axis.
        depth = fwd * np.cos(pitch) - rel[..., 2] * np.sin(pitch)
        up = fwd * np.sin(pitch) + rel[..., 2] * np.cos(pitch)
        dist = np.sqrt(np.einsum("fpk,fpk->fp", rel, rel))
        facing = np.einsum("fpk,pk->fp", -rel[..., :2], normals) >= 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ok = ((depth > 0) & (np.abs(left) <= np.tan(half_h) * depth)
                  & (np.abs(up) <= np.tan(half_v) * depth)
                  & (dist >= min_range) & (dist <= max_range) & facing)
        f_idx, p_idx = np.nonzero(ok)
        if len(f_idx):
            cam_xyz = cams[f0 + f_idx]
            hidden = _wall_occluded(cam_xyz, pts[p_idx], home)
            hidden |= _furniture_occluded(cam_xyz, pts[p_idx], home)
            f_idx, p_idx = f_idx[~hidden], p_idx[~hidden]
        counts[f0 : f0 + chunk] = np.bincount(f_idx, minlength=len(cam))
        indices.append(p_idx)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    flat = np.concatenate(indices).astype(np.int64) if indices else np.zeros(0, np.int64)
    return FeatureMap(pts, indptr, flat)
