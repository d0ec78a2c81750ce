"""The laser: exact ranges in a box room, glass modes, furniture, noise, and an oracle."""

from __future__ import annotations

import numpy as np
import pytest
from simworld_cases import box_home, table, two_rooms

from pliss.io.sequence import Mount
from simworld.generate import generate_home
from simworld.laser import LaserModel, cast_rays, simulate_scans


def analytic_box_ranges(origins, headings, angles, width, depth):
    theta = headings[:, None] + angles[None, :]
    dx, dy = np.cos(theta), np.sin(theta)
    x, y = origins[:, :1], origins[:, 1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(dx > 0, (width - x) / dx, np.where(dx < 0, -x / dx, np.inf))
        ty = np.where(dy > 0, (depth - y) / dy, np.where(dy < 0, -y / dy, np.inf))
    return np.minimum(tx, ty)


@pytest.mark.parametrize("n_beams,angle_min,fov", [(360, -np.pi, 2 * np.pi),
                                                   (541, -0.75 * np.pi, 1.5 * np.pi),
                                                   (7, 0.3, 1.0)])
def test_box_room_ranges_equal_the_analytic_distances(n_beams, angle_min, fov):
    home = box_home(4.0, 3.0)
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform([0.05, 0.05], [3.95, 2.95], size=(200, 2)),
                             rng.uniform(-np.pi, np.pi, 200)])
    increment = fov / n_beams
    model = LaserModel(n_beams=n_beams, angle_min=angle_min, angle_increment=increment,
                       range_max=100.0, range_min=0.0)
    ranges = simulate_scans(home, poses, model, noise=False)
    expected = analytic_box_ranges(poses[:, :2], poses[:, 2], model.angles, 4.0, 3.0)
    assert np.isfinite(ranges).all()
    np.testing.assert_allclose(ranges, expected, rtol=0, atol=1e-9)


def test_thick_walls_return_from_the_inner_face():
    home = box_home(4.0, 3.0, thickness=0.2)
    model = LaserModel(n_beams=4, angle_min=0.0, angle_increment=np.pi / 2)
    ranges = simulate_scans(home, np.array([[1.0, 1.0, 0.0]]), model, noise=False)
    np.testing.assert_allclose(ranges[0], [2.9, 1.9, 0.9, 0.9], atol=1e-9)


def brute_force(origins, headings, segments, angles):
    out = np.full((len(origins), len(angles)), np.inf)
    for t, (o, h) in enumerate(zip(origins, headings, strict=True)):
        for b, a in enumerate(angles):
            d = np.array([np.cos(h + a), np.sin(h + a)])
            for p, q in segments:
                e = q - p
                den = d[0] * e[1] - d[1] * e[0]
                if den == 0:
                    continue
                r = ((p - o)[0] * e[1] - (p - o)[1] * e[0]) / den
                v = ((p - o)[0] * d[1] - (p - o)[1] * d[0]) / den
                if r > 0 and 0 <= v <= 1:
                    out[t, b] = min(out[t, b], r)
    return out


def test_cast_rays_matches_a_brute_force_loop_in_a_furnished_home():
    home = generate_home(6, rng=3)
    segments, _ = home.obstacle_segments(0.3)
    rng = np.random.default_rng(0)
    centre = home.rooms[0].centroid
    origins = centre + rng.normal(0, 0.3, size=(3, 2))
    headings = rng.uniform(-np.pi, np.pi, 3)
    angles = -np.pi + 2 * np.pi / 45 * np.arange(45)
    fast = cast_rays(origins, headings, segments, angle_min=-np.pi,
                     angle_increment=2 * np.pi / 45, n_beams=45)
    np.testing.assert_allclose(fast, brute_force(origins, headings, segments, angles), atol=1e-9)


def test_simulated_scans_match_brute_force_along_a_tour():
    from simworld.trajectory import make_trajectory

    home = generate_home(6, rng=4)
    poses = make_trajectory(home, 400, rng=0).poses[::80]  # free-space poses
    model = LaserModel(n_beams=60, angle_increment=2 * np.pi / 60, range_max=50.0)
    segments, _ = home.obstacle_segments(model.mount.z)
    expected = brute_force(poses[:, :2], poses[:, 2], segments, model.angles)
    np.testing.assert_allclose(simulate_scans(home, poses, model, noise=False), expected,
                               atol=1e-9)


def test_glass_modes():
    home = two_rooms(glass=True, door=False)  # kitchen's walls to other rooms are glass
    pose = np.array([[2.0, 1.5, 0.0]])  # facing +x, the glass wall at x = 4 (thickness 0.1)
    one = dict(n_beams=1, angle_min=0.0, angle_increment=0.1, range_max=20.0)
    through = simulate_scans(home, pose, LaserModel(glass="transparent", **one), noise=False)
    opaque = simulate_scans(home, pose, LaserModel(glass="opaque", **one), noise=False)
    specular = simulate_scans(home, pose, LaserModel(glass="specular", **one), noise=False)
    assert through[0, 0] == pytest.approx(8.0 - 0.05 - 2.0)  # the kitchen's far wall
    assert opaque[0, 0] == pytest.approx(4.0 - 0.05 - 2.0)
    assert specular[0, 0] == pytest.approx(opaque[0, 0])  # head-on: glass returns
    oblique = np.array([[2.0, 0.5, np.deg2rad(30)]])
    spec_oblique = simulate_scans(home, oblique, LaserModel(glass="specular", **one), noise=False)
    opaque_oblique = simulate_scans(home, oblique, LaserModel(glass="opaque", **one), noise=False)
    assert spec_oblique[0, 0] > opaque_oblique[0, 0] + 0.5  # 30 degrees off: passes through


def test_furniture_blocks_only_above_the_scan_plane():
    one = dict(n_beams=1, angle_min=0.0, angle_increment=0.1)
    pose = np.array([[0.5, 1.5, 0.0]])
    tall = box_home(4.0, 3.0, furniture=[table([2.0, 1.5], height=0.75)])
    low = box_home(4.0, 3.0, furniture=[table([2.0, 1.5], height=0.2)])
    assert simulate_scans(tall, pose, LaserModel(**one), noise=False)[0, 0] == pytest.approx(1.0)
    assert simulate_scans(low, pose, LaserModel(**one), noise=False)[0, 0] == pytest.approx(3.5)


def test_bad_poses_are_rejected():
    from pliss.errors import PlissInputError

    with pytest.raises(PlissInputError, match=r"poses: expected shape \(T, 3\)"):
        simulate_scans(box_home(), np.zeros((4, 2)))


def test_noise_range_limits_and_mount():
    home = box_home(20.0, 20.0)
    poses = np.tile([[10.0, 10.0, 0.0]], (400, 1))
    model = LaserModel(sigma=0.02, range_max=30.0)
    clean = simulate_scans(home, poses, model, noise=False)
    noisy = simulate_scans(home, poses, model, rng=0)
    error = (noisy - clean).ravel()
    assert abs(error.mean()) < 0.002 and error.std() == pytest.approx(0.02, rel=0.05)
    short = simulate_scans(home, poses[:1], LaserModel(range_max=5.0), noise=False)
    assert np.isinf(short).all()  # every wall is 10 m or more away: no return
    dropped = simulate_scans(home, poses, LaserModel(range_max=30.0, p_dropout=0.3), rng=1)
    assert np.isinf(dropped).mean() == pytest.approx(0.3, abs=0.02)
    ahead = LaserModel(n_beams=1, angle_min=0.0, angle_increment=0.1, mount=Mount(x=1.0, z=0.3))
    assert simulate_scans(home, poses[:1], ahead, noise=False)[0, 0] == pytest.approx(9.0)
    np.testing.assert_array_equal(simulate_scans(home, poses, model, rng=5),
                                  simulate_scans(home, poses, model, rng=5))


@pytest.mark.parametrize("fields, message", [
    ({"sigma": -0.01}, r"sigma \(--laser-noise\): expected a finite number >= 0, got -0.01"),
    ({"p_dropout": 1.0}, r"p_dropout: expected a probability in \[0, 1\), got 1.0"),
    ({"range_min": 5.0, "range_max": 2.0}, r"expected 0 <= range_min < range_max"),
    ({"n_beams": 0}, r"n_beams: expected a finite number > 0, got 0"),
])
def test_impossible_laser_models_are_refused(fields, message):
    # A negative noise level was accepted and written to the Sequence as if it were valid.
    from pliss.errors import PlissInputError

    with pytest.raises(PlissInputError, match=message):
        LaserModel(**fields)
