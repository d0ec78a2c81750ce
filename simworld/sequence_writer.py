"""Write a whole Sequence for a Home and a Trajectory, through :class:`pliss.io.SequenceWriter`.

What is written (``docs/dataset-format.md``): ``poses.csv``; ``labels.csv`` (the room
containing the pose, ``transition`` within 0.4 m of a door); ``scans.npz``; ``map.pgm`` +
``map.yaml`` (exact occupancy from the geometry) and ``map_scans.pgm`` + ``map_scans.yaml``
(built from the simulated scans), both on the grid of ``label_grid.npz``; ``rooms.geojson``;
``features.npz``; and, with a renderer, ``frames/`` and ``viewed.npz``. ``sequence.json``
carries the laser and camera blocks, the doors and glass walls (``home`` block) and the tour.

The rendering seam. ``render`` is any object with a ``camera`` attribute
(:class:`pliss.io.sequence.CameraInfo`) and a method ``render(home, pose) -> RenderedFrame``
taking the :class:`~simworld.home.Home` and one robot pose ``(3,)`` ``[x, y, yaw]`` (the camera
sits at ``camera.mount`` on the robot). Its ``RenderedFrame`` holds the ``(H, W, 3)`` uint8 RGB
image and ``viewed``, ``(R,)`` float, the fraction of the image's pixels that show room ``r``
(indexed by room id; the rest is outside or sky). A renderer with a ``provenance(home)``
method gives the ``render`` block of ``sequence.json`` (how the frames were drawn). Without a
renderer the Sequence is image-less.
The whole folder appears only when complete.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from pliss.io.mapserver import write_map
from pliss.io.sequence import CameraInfo, Mount, SequenceWriter
from pliss.validation import as_generator
from simworld.home import TRANSITION, TRANSITION_DISTANCE, Home
from simworld.laser import LaserModel, simulate_scans
from simworld.occupancy import exact_occupancy, label_grid, scan_occupancy
from simworld.sparse_features import make_points, visibility
from simworld.trajectory import Trajectory

DEFAULT_CAMERA = CameraInfo(width=320, height=240, hfov=float(np.deg2rad(65.0)),
                            mount=Mount(z=1.2))
"""The Albert-B camera's 65 degree field of view, at 1.2 m, looking level."""


@dataclass(frozen=True)
class RenderedFrame:
    """One rendered frame: ``rgb`` ``(H, W, 3)`` uint8 and ``viewed`` ``(R,)`` room fractions."""

    rgb: np.ndarray
    viewed: np.ndarray


class Renderer(Protocol):
    """What :func:`write_sequence` needs from a renderer."""

    camera: CameraInfo

    def render(self, home: Home, pose: np.ndarray) -> RenderedFrame: ...


def home_metadata(home: Home) -> dict:
    """The ``home`` block of ``sequence.json``: doors, glass walls, furniture, provenance."""
    return {
        "name": home.name,
        "source": home.source,
        "transition_distance": TRANSITION_DISTANCE,
        "doors": [
            {"id": k, "position": [float(v) for v in d.position], "width": float(d.width),
             "rooms": [int(r) for r in d.rooms], "normal": [float(v) for v in d.normal]}
            for k, d in enumerate(home.doors)
        ],
        "glass_walls": [
            {"start": [float(v) for v in w.start], "end": [float(v) for v in w.end],
             "rooms": [int(r) for r in w.rooms]}
            for w in home.walls if w.glass
        ],
        "furniture": [
            {"kind": f.kind, "footprint": np.round(f.footprint, 6).tolist(),
             "height": float(f.height), "room_id": int(f.room_id)}
            for f in home.furniture
        ],
        **{k: v for k, v in home.extra.items() if isinstance(v, (int, float, str, list, dict))},
    }


def room_features(home: Home) -> list[dict]:
    """Rooms for ``rooms.geojson``: id, category, name, enterable, glass, polygon."""
    glass_rooms = {r for w in home.walls if w.glass for r in w.rooms}
    return [
        {"id": room.id, "category": room.category, "name": room.name,
         "enterable": room.enterable, "glass": room.id in glass_rooms, "polygon": room.polygon}
        for room in home.rooms
    ]


def write_sequence(
    home: Home,
    trajectory: Trajectory,
    out: str | os.PathLike,
    *,
    laser: LaserModel | None = None,
    camera: CameraInfo | None = None,
    render: Renderer | None = None,
    rng=None,
    resolution: float = 0.05,
    feature_range: float = 6.0,
    texture_density: float = 1.5,
) -> None:
    """Write the Sequence of ``trajectory`` through ``home`` to folder ``out``.

    Parameters
    ----------
    home : Home
    trajectory : Trajectory
    out : path-like
        The Sequence folder (replaced atomically if it exists).
    laser : LaserModel, optional
        Laser geometry and noise (default :class:`LaserModel`).
    camera : CameraInfo, optional
        Used for feature visibility; a renderer's own camera takes precedence.
    render : Renderer, optional
        Produces frames and viewed-room fractions; ``None`` writes an image-less Sequence.
    rng : int or numpy.random.Generator, optional
        Seed of the scan noise and the feature points.
    resolution : float
        Metres per cell of the maps and the label grid.
    feature_range : float
        Metres within which a feature can be seen.
    texture_density : float
        Mean feature points per square metre of textured wall face (a Poisson draw).
    """
    laser = laser or LaserModel()
    camera = render.camera if render is not None else (camera or DEFAULT_CAMERA)
    rng = as_generator(rng)
    scan_rng, feature_rng = (np.random.default_rng(s) for s in rng.integers(2**63, size=2))
    poses = trajectory.poses
    names = (*home.category_names, TRANSITION)
    room_ids, categories = home.labels_at(poses[:, :2])
    ranges = simulate_scans(home, poses, laser, rng=scan_rng)
    exact = exact_occupancy(home, resolution, z=laser.mount.z)
    geometry = exact.geometry
    from_scans = scan_occupancy(poses, ranges, laser.angles + laser.mount.yaw, geometry,
                                laser_offset=(laser.mount.x, laser.mount.y))
    features = visibility(home, make_points(home, rng=feature_rng, texture_density=texture_density),
                          poses, camera, max_range=feature_range)
    extra = {
        "source": f"simworld: {home.source or home.name}",
        "home": home_metadata(home),
        "trajectory": {"room_order": [int(r) for r in trajectory.room_order],
                       "peeks": [int(r) for r in trajectory.peeks],
                       "skipped_rooms": [int(r) for r in trajectory.skipped]},
        "maps": {"map.yaml": "exact occupancy from the geometry",
                 "map_scans.yaml": "counting occupancy built from the simulated scans"},
    }
    if render is not None and hasattr(render, "provenance"):
        extra["render"] = render.provenance(home)
    with SequenceWriter(out, n_frames=len(poses), frame_rate=trajectory.frame_rate,
                        camera=camera, laser=laser.info, label_names=names, extra=extra) as w:
        w.write_poses(trajectory.times, poses)
        w.write_labels(room_ids, categories)
        w.write_scans(ranges, laser.info)
        w.write_map(exact)
        write_map(w.tmp / "map_scans.yaml", from_scans)
        w.write_rooms(room_features(home))
        w.write_label_grid(label_grid(home, geometry, names), names, geometry)
        w.write_features(features)
        if render is not None:
            fractions = np.zeros((len(poses), len(home.rooms)))
            for k, pose in enumerate(poses):
                frame = render.render(home, pose)
                w.write_frame(k, frame.rgb)
                fractions[k] = frame.viewed
            w.write_viewed(fractions, np.arange(len(home.rooms)))

