"""Portal culling is invisible: the same pixels with and without it, and fewer rooms drawn."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.io.sequence import CameraInfo, Mount
from simworld.generate import generate_home
from simworld.render import HomeRenderer
from simworld.render.visibility import home_portals, view_half_angle, visible_rooms
from simworld.trajectory import make_trajectory

pytestmark = pytest.mark.render


@pytest.mark.parametrize("seed, pitch", [(0, 0.0), (4, 0.25)])
def test_culling_keeps_every_pixel(gl_backend, seed, pitch):
    home = generate_home(8, rng=seed)
    camera = CameraInfo(width=64, height=48, hfov=float(np.deg2rad(100)),
                        mount=Mount(z=1.2, pitch=pitch))
    poses = make_trajectory(home, 40, rng=seed).poses[::4]
    portals, half = home_portals(home), view_half_angle(camera)
    drawn = [len(visible_rooms(home, portals, pose, camera, half)) for pose in poses]
    assert np.mean(drawn) < 0.75 * len(home.rooms)  # culling does cut work
    with HomeRenderer(home, camera, backend=gl_backend, rng=seed, cull=True) as culled:
        fast = [culled.render(pose) for pose in poses]
    with HomeRenderer(home, camera, backend=gl_backend, rng=seed, cull=False) as full:
        slow = [full.render(pose) for pose in poses]
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a.room_ids, b.room_ids)
        np.testing.assert_array_equal(a.depth, b.depth)
        np.testing.assert_array_equal(a.color, b.color)
