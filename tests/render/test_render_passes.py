"""Depth and semantic passes against the geometry, glass, and reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import box_home, two_room_home

from pliss.io.sequence import CameraInfo, Mount
from simworld.render import HomeRenderer, viewed_fractions
from simworld.render.camera import body_rotation, camera_position_rotation
from simworld.render.renderer import surface_fractions

pytestmark = pytest.mark.render


def pixel_rays(camera: CameraInfo, pose) -> tuple[np.ndarray, np.ndarray]:
    """Camera centre (3,) and map-frame ray directions (H, W, 3) scaled to unit depth."""
    rows, cols = np.mgrid[0 : camera.height, 0 : camera.width] + 0.5
    f = camera.focal
    body = np.stack([np.ones_like(rows), -(cols - camera.width / 2) / f,
                     -(rows - camera.height / 2) / f], axis=-1)
    centre, rotation = camera_position_rotation(np.asarray(pose, float), camera)
    return centre, body @ rotation.T


def box_depth(camera, pose, bounds) -> np.ndarray:
    """Analytic depth (H, W) inside the axis-aligned box ``bounds`` = (x0, x1, y0, y1, z0, z1)."""
    centre, rays = pixel_rays(camera, pose)
    best = np.full(rays.shape[:2], np.inf)
    for axis in range(3):
        for plane in bounds[2 * axis : 2 * axis + 2]:
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (plane - centre[axis]) / rays[..., axis]
            best = np.where((t > 0) & (t < best), t, best)
    return best


@pytest.mark.parametrize("pose, pitch", [((1.0, 1.2, 0.3), 0.1), ((3.2, 2.0, 2.6), -0.2),
                                         ((2.0, 1.5, -1.4), 0.4)])
def test_box_room_depth_equals_analytic_distance(gl_backend, pose, pitch):
    camera = CameraInfo(width=80, height=60, hfov=float(np.deg2rad(65)),
                        mount=Mount(x=0.1, z=1.2, yaw=0.05, pitch=pitch))
    home = box_home(4.0, 3.0)
    with HomeRenderer(home, camera, backend=gl_backend, rng=0) as renderer:
        depth, room_ids, surfaces = renderer.render_semantic(pose)
    # Inner wall faces are half a thickness (0.05 m) inside the room polygon.
    expected = box_depth(camera, pose, (0.05, 3.95, 0.05, 2.95, 0.0, 2.5))
    # A pixel's quantisation: how much the analytic depth changes across half a pixel, plus
    # the 24-bit depth buffer's step at that depth.
    grad_rows, grad_cols = np.gradient(expected)
    step = expected**2 * 2.0**-23 / 0.05
    tolerance = 0.5 * (np.abs(grad_rows) + np.abs(grad_cols)) + step + 1e-4
    error = np.abs(depth - expected)
    assert np.all(error <= tolerance), f"max excess {np.max(error - tolerance):.4g} m"
    assert np.median(error) < 1e-3
    assert np.all(room_ids == 0)
    assert viewed_fractions(room_ids, 1)[0] == pytest.approx(1.0)
    # Surface kinds agree with the hit points: floor at z = 0, ceiling at 2.5, walls between.
    centre, rays = pixel_rays(camera, pose)
    z = (centre + rays * expected[..., None])[..., 2]
    kind = np.where(z < 1e-6, 1, np.where(z > 2.5 - 1e-6, 2, 0))
    clear = np.abs(grad_rows) + np.abs(grad_cols) < 0.05  # away from the room's edges
    clear &= (np.abs(z) > 0.02) | (kind == 1)
    clear &= (np.abs(z - 2.5) > 0.02) | (kind == 2)
    np.testing.assert_array_equal(surfaces[clear], kind[clear])
    assert surface_fractions(surfaces).sum() == pytest.approx(1.0)


def test_semantic_pass_agrees_with_geometry(gl_backend, small_camera):
    home = two_room_home()
    pose = (1.5, 1.3, 0.05)  # in room 0, looking through the door into room 1
    with HomeRenderer(home, small_camera, backend=gl_backend, rng=1) as renderer:
        result = renderer.render(pose)
    ids = result.room_ids
    assert {0, 1} <= set(np.unique(ids).tolist())
    # Back-project every pixel through the depth pass; the surface point, stepped 2 cm back
    # towards the camera, lies in the air of the room the pixel shows.
    centre, rays = pixel_rays(small_camera, pose)
    points = centre + rays * result.depth[..., None]
    unit = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
    geometric = home.room_at((points - 0.02 * unit)[..., :2])
    interior = np.ones_like(ids, dtype=bool)  # away from edges between two ids
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            interior &= np.roll(ids, (dr, dc), axis=(0, 1)) == ids
    interior[[0, -1], :] = interior[:, [0, -1]] = False
    rng = np.random.default_rng(0)
    rows, cols = np.nonzero(interior)
    sample = rng.choice(len(rows), size=min(400, len(rows)), replace=False)
    agree = ids[rows[sample], cols[sample]] == geometric[rows[sample], cols[sample]]
    assert agree.all(), f"{(~agree).sum()} of {len(sample)} sampled pixels disagree"
    fractions = viewed_fractions(ids, 2)
    assert fractions.sum() == pytest.approx(1.0)  # a closed home: every pixel shows a room
    assert 0.05 < fractions[1] < 0.6


def test_glass_shows_the_room_behind_it(gl_backend, small_camera):
    pose = (2.0, 1.0, 0.0)  # facing the glass wall x = 4 from room 0, away from its door
    with HomeRenderer(two_room_home(glass=True), small_camera, backend=gl_backend,
                      rng=2) as renderer:
        glass = renderer.render(pose)
    with HomeRenderer(two_room_home(), small_camera, backend=gl_backend, rng=2) as renderer:
        wall = renderer.render((2.0, 0.4, 0.0))
    centre = (small_camera.height // 2, small_camera.width // 2)
    assert glass.room_ids[centre] == 1  # the pixel shows the room behind the glass
    # Depth reaches the far wall of room 1 (inner face at x = 7.95), not the pane at x = 4.
    camera_x = 2.0
    assert glass.depth[centre] == pytest.approx((7.95 - camera_x) / np.cos(0.1), abs=0.02)
    assert wall.room_ids[centre] == 0 and wall.depth[centre] < 2.1  # a solid wall stops it
    assert viewed_fractions(glass.room_ids, 2)[1] > 0.5


def test_same_seed_same_pixels(gl_backend, small_camera):
    home = two_room_home()
    pose = (1.0, 1.0, 0.4)
    images = []
    for seed in (5, 5, 6):
        with HomeRenderer(home, small_camera, backend=gl_backend, rng=seed, noise_std=3.0,
                          blur_sigma=0.5) as renderer:
            images.append(renderer.render(pose, frame=7).color)
            again = renderer.render(pose, frame=7).color
            other_frame = renderer.render(pose, frame=8).color
        np.testing.assert_array_equal(images[-1], again)  # noise depends on seed and frame only
        assert np.any(images[-1] != other_frame)
    np.testing.assert_array_equal(images[0], images[1])
    assert np.mean(np.abs(images[0].astype(int) - images[2].astype(int))) > 2.0


def test_depth_check_of_feature_visibility(gl_backend, small_camera):
    home = two_room_home()
    pose = (1.0, 0.8, 0.0)  # door at y in [1.0, 2.0] on x = 4
    with HomeRenderer(home, small_camera, backend=gl_backend, rng=0) as renderer:
        result = renderer.render(pose)
        points = np.array([
            [3.95, 0.5, 1.0],   # on the near face of the dividing wall, in view
            [4.5, 0.5, 1.0],    # behind that wall, inside room 1: hidden
            [7.95, 1.5, 0.6],   # far wall of room 1 seen through the door
            [0.5, 2.0, 1.0],    # behind the camera
        ])
        visible = renderer.visible_points(points, pose, result)
    forward = body_rotation(0.0, 0.1)[:, 0]
    assert forward[0] > 0.99
    np.testing.assert_array_equal(visible, [True, False, True, False])


def test_simworld_feature_visibility_agrees_with_the_depth_pass(gl_backend):
    from simworld.generate import generate_home
    from simworld.sparse_features import make_points, visibility
    from simworld.trajectory import make_trajectory

    home = generate_home(5, rng=1)
    poses = make_trajectory(home, 40, rng=1).poses[::5]
    camera = CameraInfo(width=96, height=72, hfov=float(np.deg2rad(65)),
                        mount=Mount(z=1.2, pitch=0.15))
    points = make_points(home, rng=1, texture_density=4.0)
    geometric = visibility(home, points, poses, camera, max_range=6.0)
    seen = agree = 0
    with HomeRenderer(home, camera, backend=gl_backend, rng=0) as renderer:
        for k, pose in enumerate(poses):
            theirs = geometric.visible(k)
            by_depth = renderer.visible_points(points.points[theirs], pose)
            seen += len(theirs)
            agree += int(by_depth.sum())
    # Disagreements come from furniture details above their boxes (headboards, a television
    # on its stand, wall cabinets), which the geometric test does not know.
    assert seen > 100
    assert agree / seen > 0.95  # 0.99 here; a pitch of the wrong sign gives 0.62


def test_several_renderers_open_at_once(gl_backend, small_camera):
    first = HomeRenderer(two_room_home(), small_camera, backend=gl_backend, rng=0)
    second = HomeRenderer(box_home(), small_camera, backend=gl_backend, rng=0)
    before = first.render_color((1.0, 1.0, 0.3))
    second.close()  # closing one must leave the other's GL context working
    np.testing.assert_array_equal(first.render_color((1.0, 1.0, 0.3)), before)
    first.close()
    first.close()  # idempotent


def test_a_renderer_dropped_without_close_leaves_the_others_working(gl_backend, small_camera):
    import gc

    first = HomeRenderer(two_room_home(), small_camera, backend=gl_backend, rng=0)
    before = first.render_color((1.0, 1.0, 0.3))
    second = HomeRenderer(box_home(), small_camera, backend=gl_backend, rng=0)
    second.render_color((1.0, 1.0, 0.3))
    del second  # never closed: its finaliser must not tear down the shared display
    gc.collect()
    np.testing.assert_array_equal(first.render_color((1.0, 1.0, 0.3)), before)
    first.close()
