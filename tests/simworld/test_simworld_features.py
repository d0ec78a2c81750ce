"""Sparse features: field of view, range, and occlusion by walls and furniture."""

from __future__ import annotations

import numpy as np
import pytest
from simworld_cases import two_rooms

from pliss.io.sequence import CameraInfo, Mount
from simworld.home import Furniture
from simworld.sparse_features import FeaturePoints, make_points, visibility
from simworld.walls import DoorSpec, RoomSpec, build_home

CAMERA = CameraInfo(320, 240, np.deg2rad(100.0), Mount(z=1.2))


def points_in(xy, z=1.0):
    xy = np.atleast_2d(xy)
    return FeaturePoints(np.column_stack([xy, np.full(len(xy), z)]), np.zeros((len(xy), 2)))


def test_a_feature_behind_a_wall_is_never_visible():
    home = two_rooms(door=False)  # wall at x = 4 between bedroom and kitchen, no door
    rng = np.random.default_rng(0)
    behind = points_in(rng.uniform([4.2, 0.2], [7.8, 2.8], size=(300, 2)), z=1.0)
    poses = np.column_stack([rng.uniform([0.5, 0.5], [3.5, 2.5], size=(50, 2)),
                             rng.uniform(-0.5, 0.5, 50)])
    seen = visibility(home, behind, poses, CAMERA, max_range=50.0)
    assert len(seen.visible_indices) == 0
    # The same points from the kitchen side are seen.
    inside = np.column_stack([np.full(5, 4.3), np.linspace(0.5, 2.5, 5), np.zeros(5)])
    assert len(visibility(home, behind, inside, CAMERA).visible_indices) > 0


def test_doors_and_glass_let_the_view_through():
    with_door = two_rooms(door=True, door_width=0.9)  # door at (4, 1.5), height 2.0
    target = points_in([[6.0, 1.5]], z=1.0)
    pose = np.array([[2.0, 1.5, 0.0]])
    assert visibility(with_door, target, pose, CAMERA).visible(0).tolist() == [0]
    high = points_in([[4.7, 1.5]], z=2.45)
    far = np.array([[0.5, 1.5, 0.0]])  # this ray crosses x = 4 at 2.24 m, above the door's 2 m
    near = np.array([[3.2, 1.5, 0.0]])  # this one at 1.87 m, through the door
    assert visibility(with_door, high, far, CAMERA).visible(0).tolist() == []
    assert visibility(with_door, high, near, CAMERA).visible(0).tolist() == [0]
    glass = two_rooms(door=False, glass=True)
    assert visibility(glass, target, np.array([[2.0, 0.8, 0.0]]), CAMERA).visible(0).tolist() == [0]


def test_field_of_view_and_range():
    home = two_rooms()
    pts = points_in([[3.0, 1.5], [1.0, 1.5], [3.0, 2.9], [3.9, 1.5]], z=1.2)
    pose = np.array([[2.0, 1.5, 0.0]])  # facing +x; hfov 100 deg
    seen = visibility(home, pts, pose, CAMERA, max_range=1.5).visible(0).tolist()
    # ahead: yes; behind: no; 54 degrees to the left (outside 50): no; 1.9 m: beyond range.
    assert seen == [0]
    narrow = CameraInfo(320, 240, np.deg2rad(65.0), Mount(z=1.2, pitch=0.3))
    level = CameraInfo(320, 240, np.deg2rad(65.0), Mount(z=1.2))  # half vfov 25.5 deg
    low = points_in([[3.9, 1.5]], z=0.0)  # 32 degrees below level
    assert visibility(home, low, pose, narrow).visible(0).tolist() == [0]  # pitched down 17
    assert visibility(home, low, pose, level).visible(0).tolist() == []


def test_furniture_occludes_below_its_top():
    a = RoomSpec("office", np.array([[0, 0], [8, 0], [8, 4], [0, 4]]))
    b = RoomSpec("corridor", np.array([[0, 4], [8, 4], [8, 5.5], [0, 5.5]]))
    cabinet = Furniture("cabinet", np.array([4.0, 2.0]), np.array([0.5, 2.0]), 0.0, 1.5)
    home = build_home([a, b], [DoorSpec(np.array([4.0, 4.0]))], furniture=[cabinet])
    pose = np.array([[1.0, 2.0, 0.0]])
    behind_low = points_in([[7.0, 2.0]], z=0.5)
    behind_high = points_in([[7.0, 2.0]], z=2.4)
    assert visibility(home, behind_low, pose, CAMERA, max_range=9).visible(0).tolist() == []
    assert visibility(home, behind_high, pose, CAMERA, max_range=9).visible(0).tolist() == [0]


def test_sampled_points_lie_on_surfaces_and_csr_is_consistent():
    home = two_rooms()
    features = make_points(home, rng=0)
    assert (features.points[:, 2] >= 0).all() and (features.points[:, 2] <= 2.5 + 1e-3).all()
    ids = home.room_at(features.points[:, :2])
    assert (ids >= 0).all()  # every point is on a face toward a room
    poses = np.array([[2.0, 1.5, a] for a in np.linspace(-np.pi, np.pi, 12)])
    fmap = visibility(home, features, poses, CAMERA)
    assert fmap.visible_indptr[0] == 0 and fmap.visible_indptr[-1] == len(fmap.visible_indices)
    assert (np.diff(fmap.visible_indptr) >= 0).all()
    seen = np.unique(fmap.visible_indices)
    # Standing in the bedroom, it sees bedroom faces, and kitchen faces only through the door.
    seen_rooms = home.room_at(features.points[seen, :2])
    assert (seen_rooms == 0).mean() > 0.7
    assert make_points(home, rng=0).points.tolist() == features.points.tolist()
    with pytest.raises(AssertionError):
        np.testing.assert_array_equal(make_points(home, rng=1).points[:5], features.points[:5])


def test_no_feature_is_seen_through_a_wall_s_thickness():
    """A generated home's visible features, each sight line marched in 1 cm steps: none
    passes through a solid wall piece (its thickness included, openings at their heights).
    Wall-end points sat on the meeting wall's centre line and were seen through it from the
    next room (6-10 % of the visibility entries), and jambs were crossed off their centre
    line."""
    from matplotlib.path import Path as PolygonPath

    from simworld.generate import generate_home
    from simworld.trajectory import make_trajectory

    home = generate_home(6, rng=2)
    poses = make_trajectory(home, 600, rng=3).poses
    features = make_points(home, rng=4)
    seen = visibility(home, features, poses, CAMERA)
    frames = np.repeat(np.arange(len(poses)), np.diff(seen.visible_indptr))
    rng = np.random.default_rng(5)
    pick = rng.choice(len(frames), size=min(400, len(frames)), replace=False)
    levels = np.arange(0.05, 2.5, 0.1)
    pieces = {round(z, 2): [PolygonPath(c) for c, glass in home.wall_pieces(z) if not glass]
              for z in levels}
    through = 0
    for k in pick:  # the camera's mount has no offset here: it is at the robot's x, y
        point = seen.points[seen.visible_indices[k]]
        start = np.r_[poses[frames[k], :2], CAMERA.mount.z]
        length = np.linalg.norm(point - start)
        steps = start + np.outer(np.arange(0.0, length - 0.02, 0.01) / length, point - start)
        for z in levels:
            at = steps[np.abs(steps[:, 2] - z) <= 0.05, :2]
            if len(at) and any(p.contains_points(at).any() for p in pieces[round(z, 2)]):
                through += 1
                break
    assert len(pick) > 100 and through == 0, through
