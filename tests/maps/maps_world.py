"""A tiny three-room world for the map tests, written as a Sequence.

Rooms in a row along x, separated by one-cell walls with 0.8 m doors:
kitchen [0, 6] m, office [6, 10] m, bathroom [10, 14] m, all 6 m deep. The robot tours the
kitchen and the office and only looks into the bathroom through the office's east door.
Per-frame distributions are the share of the viewed area in each room (what the camera
sees), optionally corrupted.
"""

from __future__ import annotations

import numpy as np
import shapely

from pliss.io import CameraInfo, GridGeometry, OccupancyMap, SequenceWriter
from pliss.maps.viewed_laser import LaserViewedArea

NAMES = ("kitchen", "office", "bathroom")
RES = 0.1
HFOV = np.deg2rad(65.0)


def _box(x0, x1):
    return np.array([[x0, 0.1], [x1, 0.1], [x1, 5.9], [x0, 5.9]])


ROOMS = [
    {"id": 0, "category": "kitchen", "polygon": _box(0.1, 6.0)},
    {"id": 1, "category": "office", "polygon": _box(6.1, 10.0)},
    {"id": 2, "category": "bathroom", "polygon": _box(10.1, 13.9)},
]


def world_map() -> OccupancyMap:
    occupancy = np.zeros((60, 140))
    occupancy[[0, -1], :] = 1.0
    occupancy[:, [0, -1]] = 1.0
    for col in (60, 100):
        occupancy[:, col] = 1.0
        occupancy[26:34, col] = 0.0  # door, y in [2.6, 3.4]
    return OccupancyMap(occupancy, RES, (0.0, 0.0, 0.0))


def label_grid(geometry: GridGeometry) -> np.ndarray:
    xs, ys = geometry.cell_centers()
    labels = np.full(geometry.shape, -1, dtype=np.int32)
    for room in ROOMS:
        (x0, y0), (x1, y1) = room["polygon"].min(0), room["polygon"].max(0)
        labels[(xs > x0) & (xs < x1) & (ys > y0) & (ys < y1)] = room["id"]
    return labels


def tour() -> np.ndarray:
    """Poses ``(T, 3)``: spins in the kitchen and office, then a look into the bathroom."""
    spins = [(1.5, 1.5), (4.5, 1.5), (4.5, 4.5), (1.5, 4.5), (3.0, 3.0),
             (7.5, 1.5), (8.5, 4.5), (8.0, 3.0)]
    poses = []
    for k, (x, y) in enumerate(spins):
        yaws = np.linspace(0, 2 * np.pi, 24, endpoint=False) + 0.1 * k
        poses += [(x, y, yaw) for yaw in yaws]
    poses += [(9.0, 3.0, yaw) for yaw in np.linspace(-0.15, 0.15, 12)]
    poses = np.array(poses)
    poses[:, 2] = np.angle(np.exp(1j * poses[:, 2]))
    return poses


def true_distributions(poses: np.ndarray, grid: OccupancyMap) -> np.ndarray:
    """Share of each frame's viewed area in each room ``(T, 3)``."""
    viewer = LaserViewedArea(grid, hfov=HFOV)
    rooms = [shapely.Polygon(r["polygon"]) for r in ROOMS]
    out = np.zeros((len(poses), len(ROOMS)))
    for t, pose in enumerate(poses):
        view = shapely.Polygon(viewer.polygon(pose))
        out[t] = [view.intersection(room).area for room in rooms]
    return out / out.sum(axis=1, keepdims=True)


def corrupt(distributions: np.ndarray, p: float, rng: np.random.Generator) -> np.ndarray:
    """With probability ``p`` per frame, replace the distribution by a peaked wrong one."""
    out = distributions.copy()
    n_labels = out.shape[1]
    for t in np.flatnonzero(rng.random(len(out)) < p):
        wrong = (np.argmax(out[t]) + rng.integers(1, n_labels)) % n_labels
        out[t] = 0.05 / (n_labels - 1)
        out[t, wrong] = 0.95
    return out


def write_world(path, *, poses: np.ndarray | None = None, features: bool = False,
                viewed: bool = False, mount=None, pad: int = 0) -> np.ndarray:
    """Write the world as a Sequence at ``path``; return the poses.

    ``features`` adds a feature map, ``viewed`` the per-frame viewed-room shares; ``mount``
    (a :class:`pliss.io.Mount`) places the camera on the robot (default at its centre);
    ``pad`` cells of unknown space around the map (as a gmapping grid has), the world where
    it was.
    """
    grid = world_map()
    if pad:
        grid = OccupancyMap(np.pad(grid.occupancy, pad, constant_values=-1.0), RES,
                            (-pad * RES, -pad * RES, 0.0))
    poses = tour() if poses is None else poses
    camera = CameraInfo(width=64, height=48, hfov=float(HFOV),
                        **({} if mount is None else {"mount": mount}))
    rooms_of_frame = np.clip(np.searchsorted([6.05, 10.05], poses[:, 0]), 0, 2)
    with SequenceWriter(path, n_frames=len(poses), frame_rate=10.0, camera=camera,
                        label_names=NAMES) as writer:
        writer.write_poses(np.arange(len(poses)) / 10.0, poses)
        writer.write_map(grid)
        writer.write_labels(rooms_of_frame, [NAMES[r] for r in rooms_of_frame])
        writer.write_rooms(ROOMS)
        writer.write_label_grid(label_grid(grid.geometry), NAMES, grid.geometry)
        if features:
            writer.write_features(wall_features(poses, grid, np.random.default_rng(0)))
        if viewed:
            writer.write_viewed(true_distributions(poses, grid), np.array([0, 1, 2]))
    return poses


def wall_features(poses: np.ndarray, grid: OccupancyMap, rng: np.random.Generator):
    """Feature points on the walls (some above 2.5 m) and which frames see them."""
    from pliss.io import FeatureMap
    from pliss.maps.viewed_laser import raycast

    rows, cols = np.nonzero(grid.occupied)
    cells = np.repeat(np.c_[cols, rows], 3, axis=0)
    xy = (cells + rng.random(cells.shape)) * RES
    points = np.c_[xy, rng.uniform(0.1, 3.2, len(xy))]
    indptr, indices = [0], []
    for pose in poses:
        d = points[:, :2] - pose[:2]
        distance = np.hypot(d[:, 0], d[:, 1])
        bearing = np.angle(np.exp(1j * (np.arctan2(d[:, 1], d[:, 0]) - pose[2])))
        candidates = np.flatnonzero((np.abs(bearing) < HFOV / 2) & (distance < 10.0))
        reach = raycast(grid, pose[:2], pose[2] + bearing[candidates], 10.0)
        seen = candidates[distance[candidates] <= reach + 1.5 * RES]
        indices.extend(seen.tolist())
        indptr.append(len(indices))
    return FeatureMap(points, np.array(indptr), np.array(indices, dtype=np.int64))
