"""Viewed-area polygons: ray casting, scan smoothing, pose interpolation, the trapezium."""

import numpy as np
import pytest
import shapely

from pliss.errors import PlissInputError
from pliss.io.mapserver import OccupancyMap
from pliss.io.sequence import Mount
from pliss.maps.poses import camera_poses, interpolate_poses
from pliss.maps.viewed_laser import LaserViewedArea, raycast, smooth_ranges
from pliss.maps.viewed_vslam import FeatureFanViewedArea, TrapeziumViewedArea


def wall_map(res=0.1, slit=False):
    """A 5 m square with a wall at x = 3 m; optionally a one-cell slit at y = 2.5 m."""
    n = round(5.0 / res)
    occupancy = np.zeros((n, n))
    occupancy[:, round(3.0 / res)] = 1.0
    if slit:
        occupancy[round(2.5 / res), round(3.0 / res)] = 0.0
    return OccupancyMap(occupancy, res, (0.0, 0.0, 0.0))


def test_raycast_distances_are_exact():
    grid = wall_map()
    angles = np.array([0.0, 0.3, np.pi / 2, np.pi, -np.pi / 4])
    ranges = raycast(grid, np.array([1.05, 2.5]), angles, 6.0)
    expected = [1.95, 1.95 / np.cos(0.3), 2.5, 1.05, 1.95 * np.sqrt(2)]
    np.testing.assert_allclose(ranges, expected, atol=1e-9)
    assert raycast(grid, np.array([1.05, 2.5]), np.array([np.pi]), 0.5)[0] == pytest.approx(0.5)


def slow_raycast(grid, origin, angle, max_range, step=1e-3):
    """March along the ray in 1 mm steps: the first sample in a blocking cell or off the map."""
    distances = np.arange(step, max_range + step / 2, step)
    points = origin + distances[:, None] * [np.cos(angle), np.sin(angle)]
    cells = grid.geometry.world_to_cell(points)
    h, w = grid.occupancy.shape
    off = (cells[:, 0] < 0) | (cells[:, 0] >= h) | (cells[:, 1] < 0) | (cells[:, 1] >= w)
    stop = off.copy()
    stop[~off] = grid.occupied[cells[~off, 0], cells[~off, 1]]
    return distances[np.argmax(stop)] if stop.any() else max_range


def test_raycast_matches_a_slow_march_on_random_maps():
    rng = np.random.default_rng(4)
    for _ in range(3):
        occupancy = (rng.random((60, 70)) < 0.04).astype(float)
        origin = np.array([-1.0, 2.0]) + rng.uniform([0.5, 0.5], [3.0, 2.5])
        i, j = np.floor((origin[::-1] - [2.0, -1.0]) / 0.05).astype(int)
        occupancy[i, j] = 0.0  # the camera's own cell never blocks
        grid = OccupancyMap(occupancy, 0.05, (-1.0, 2.0, 0.0))
        angles = rng.uniform(-np.pi, np.pi, 40)
        ranges = raycast(grid, origin, angles, 2.5)
        expected = [slow_raycast(grid, origin, a, 2.5) for a in angles]
        np.testing.assert_allclose(ranges, expected, atol=1.5e-3)


def test_a_ray_from_a_grid_line_stops_at_the_wall_beside_it():
    """A camera exactly on a grid line casting towards lower indices skipped the cell it
    enters at once: a wall in the next column was passed through (3.0 m, not 0)."""
    occupancy = np.zeros((50, 50))
    occupancy[:, 29] = 1.0  # the column [2.9, 3.0) m
    grid = OccupancyMap(occupancy, 0.1, (0.0, 0.0, 0.0))
    west, south = raycast(grid, np.array([3.0, 2.5]), np.array([np.pi, -np.pi / 2]), 6.0)
    assert west == pytest.approx(0.0, abs=1e-9)
    assert south == pytest.approx(2.5)
    occupancy = np.zeros((50, 50))
    occupancy[19, :] = 1.0  # the row [1.9, 2.0) m
    grid = OccupancyMap(occupancy, 0.1, (0.0, 0.0, 0.0))
    ranges = raycast(grid, np.array([2.5, 3.0]), np.array([-np.pi / 2, -np.pi / 2 + 0.2]), 6.0)
    np.testing.assert_allclose(ranges, [1.0, 1.0 / np.cos(0.2)], atol=1e-9)


def test_a_range_longer_than_the_map_costs_no_more_than_the_map():
    # --max-range 1e12 asked for 146 TiB of grid-line crossings; the map bounds every ray.
    grid = wall_map()
    angles = np.linspace(-np.pi, np.pi, 73)
    origin = np.array([1.05, 2.5])
    np.testing.assert_array_equal(raycast(grid, origin, angles, 1e12),
                                  raycast(grid, origin, angles, 20.0))


def test_unknown_cells_block_only_when_asked():
    occupancy = np.zeros((10, 10))
    occupancy[:, 5] = -1.0
    grid = OccupancyMap(occupancy, 0.1, (0.0, 0.0, 0.0))
    origin, east = np.array([0.25, 0.55]), np.array([0.0])
    assert raycast(grid, origin, east, 6.0)[0] == pytest.approx(0.25)
    assert raycast(grid, origin, east, 6.0, unknown_blocks=False)[0] == pytest.approx(0.75)


def test_weighted_median_removes_a_one_beam_spike_exactly():
    ranges = np.full(41, 2.0)
    ranges[20] = 6.0
    np.testing.assert_array_equal(smooth_ranges(ranges, 5, method="median"), np.full(41, 2.0))
    mean = smooth_ranges(ranges, 5, method="mean")
    # Triangular weights 1..6..1 (sum 36): the spike keeps only 6/36 of its height.
    assert mean.max() == pytest.approx(2.0 + 4.0 * 6 / 36)
    step = np.r_[np.full(20, 2.0), np.full(21, 4.0)]
    np.testing.assert_array_equal(smooth_ranges(step, 5), step)  # edges stay sharp


def test_smoothed_polygon_drops_a_one_beam_spike_through_a_slit():
    # 1 cm cells: the slit is narrower than the beam spacing at 2 m, so one beam passes.
    grid = wall_map(res=0.01, slit=True)
    camera = np.array([1.005, 2.505, 0.0])
    raw = LaserViewedArea(grid, hfov=np.deg2rad(65), smoothing="none").polygon(camera)
    smooth = LaserViewedArea(grid, hfov=np.deg2rad(65)).polygon(camera)
    assert (raw[:, 0] > 3.1).sum() == 1  # the raw scan has the spike
    assert smooth[:, 0].max() < 3.0 + 0.005  # the smoothed one stops at the wall (half a cell)
    assert smooth.shape == raw.shape


def test_laser_polygon_is_camera_plus_endpoints_inside_the_fov():
    viewer = LaserViewedArea(wall_map(), hfov=np.deg2rad(60))
    assert viewer.offsets.size == 121 and viewer.half_width == 5
    polygon = viewer.polygon(np.array([1.05, 2.5, 0.0]))
    np.testing.assert_allclose(polygon[0], [1.05, 2.5])
    assert shapely.Polygon(polygon).is_valid
    # Against the wall 1.95 m ahead, a 60° view is the triangle of half-width 1.95 tan 30°.
    area = shapely.Polygon(polygon).area
    assert area == pytest.approx(1.95**2 * np.tan(np.deg2rad(30)), rel=0.01)


def test_pose_interpolation_with_time_offset_and_yaw_wrap():
    times = np.array([0.0, 0.1, 0.2])
    poses = np.array([[0.0, 0.0, 3.0], [1.0, 0.0, -3.0], [2.0, 2.0, -2.9]])
    mid = interpolate_poses(times, poses, np.array([0.05]))[0]
    assert mid[0] == pytest.approx(0.5)
    assert abs(mid[2]) == pytest.approx(np.pi, abs=1e-9)  # the short way across ±π
    cams = camera_poses(times, poses, Mount(x=0.5), time_offset=0.05)
    np.testing.assert_allclose(cams[0, :2], [0.5 + 0.5 * np.cos(np.pi), 0.0], atol=1e-9)
    np.testing.assert_allclose(cams[-1, :2], [2.0 + 0.5 * np.cos(-2.9), 2.0 + 0.5 * np.sin(-2.9)])
    with pytest.raises(PlissInputError, match="non-decreasing"):
        interpolate_poses(times[::-1], poses, times)


def test_interpolation_never_bridges_a_time_without_a_pose():
    # An import leaves a frame without a pose (nan) across a gap in the poses; a time offset
    # must not invent one there, nor hold an end pose the recording never had.
    times = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    poses = np.array([[0.0, 0.0, 3.1], [np.nan] * 3, [np.nan] * 3, [3.0, 0.0, -3.1],
                      [4.0, 1.0, -3.0], [5.0, 1.0, -2.9]])
    got = interpolate_poses(times, poses, np.array([0.0, 0.05, 0.15, 0.3, 0.35, 0.6, -1.0]))
    assert np.isnan(got[1:3]).all()  # beside and between the rows without a pose
    np.testing.assert_allclose(got[[0, 3, 5, 6], 0], [0.0, 3.0, 5.0, 0.0])  # rows, held ends
    assert got[4, 0] == pytest.approx(3.5)
    np.testing.assert_allclose(np.cos(got[4, 2]), np.cos(-3.05), atol=1e-9)  # short arc
    leading = poses.copy()
    leading[0] = np.nan
    assert np.isnan(interpolate_poses(times, leading, np.array([-0.5, 0.05]))).all()
    cams = camera_poses(times, poses, Mount(), time_offset=0.05)
    assert np.isnan(cams[:3]).all() and np.isfinite(cams[3:]).all()


def test_trapezium_sides_ignore_features_beyond_the_distance_threshold():
    """A feature past the threshold sets the far side at the threshold and no more: at a
    wide bearing it had widened the far side from 2.7 to 5.8 m across."""
    viewer = TrapeziumViewedArea(hfov=np.deg2rad(90), max_distance=6.0, max_height=2.5)
    camera = np.array([0.0, 0.0, 0.0])  # looking along +x
    near_points = np.array([[1.0, 0.2, 1.0], [4.0, -0.8, 1.0], [5.0, 1.25, 1.0]])
    far_point = np.array([[15.0 * np.cos(0.65), 15.0 * np.sin(0.65), 1.0]])
    got = viewer.polygon(camera, np.vstack([near_points, far_point]))
    t_right, t_left = -0.8 / 4.0, 1.25 / 5.0
    expected = np.array([[1.0, t_right], [6.0, 6.0 * t_right], [6.0, 6.0 * t_left],
                         [1.0, t_left]])
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert got[2, 1] - got[1, 1] == pytest.approx(2.7)
    # Fewer usable features than needed within the threshold: no view.
    assert viewer.polygon(camera, np.vstack([near_points[:1], far_point])) is None


def test_trapezium_matches_a_hand_built_case():
    viewer = TrapeziumViewedArea(hfov=np.deg2rad(90), max_distance=6.0, max_height=2.5)
    camera = np.array([1.0, 2.0, np.pi / 2])  # looking along +y: forward = +y, left = -x
    points = np.array([
        [1.0, 3.0, 1.0],    # nearest: forward 1
        [0.0, 5.0, 0.5],    # left-most: forward 3, left 1 (bearing atan(1/3))
        [3.0, 6.0, 2.0],    # right-most: forward 4, left -2 (bearing -atan(1/2))
        [1.0, 12.0, 1.0],   # forward 10: far side is capped at 6 m
        [-5.0, 6.0, 1.0],   # outside the 90° field of view: ignored
        [1.0, 2.5, 3.0],    # above the height threshold: ignored
        [1.0, 1.0, 1.0],    # behind the camera: ignored
    ])
    got = viewer.polygon(camera, points)
    near, far = 1.0, 6.0
    t_right, t_left = -0.5, 1.0 / 3.0
    local = np.array([[near, near * t_right], [far, far * t_right],
                      [far, far * t_left], [near, near * t_left]])  # (forward, left)
    expected = camera[:2] + np.c_[-local[:, 1], local[:, 0]]  # yaw π/2: x = -left, y = forward
    np.testing.assert_allclose(got, expected, atol=1e-12)


def _wall_with_a_door(distance=3.0, door=(-0.4, 0.4), beyond=6.0):
    """Features on a wall ``distance`` m ahead of a camera at the origin facing +x, and
    through a door in it (``door``: its left-right extent, m) on a wall ``beyond`` m ahead."""
    lateral = np.linspace(-2.0, 2.0, 81)
    wall = lateral[(lateral < door[0]) | (lateral > door[1])]
    through = np.linspace(0.6 * door[0], 0.6 * door[1], 5) * beyond / distance
    points = [[distance, y, z] for y in wall for z in (0.5, 1.5)]
    points += [[beyond, y, 1.0] for y in through]
    return np.array(points, dtype=float)


def test_fan_follows_the_wall_where_the_trapezium_crosses_it():
    hfov = np.deg2rad(65)
    camera = np.array([0.0, 0.0, 0.0])
    points = _wall_with_a_door()
    fan = shapely.Polygon(FeatureFanViewedArea(hfov=hfov).polygon(camera, points))
    trapezium = shapely.Polygon(TrapeziumViewedArea(hfov=hfov).polygon(camera, points))
    assert fan.is_valid and trapezium.is_valid
    behind_the_wall = shapely.Point(5.0, -1.5)  # beside the door, past the wall
    through_the_door = shapely.Point(5.0, 0.0)
    assert trapezium.contains(behind_the_wall) and not fan.contains(behind_the_wall)
    assert fan.contains(through_the_door) and fan.contains(shapely.Point(2.9, -1.0))
    assert fan.area < 0.6 * trapezium.area
    # Every vertex but the base lies within the wall (or the far wall through the door).
    reach = np.hypot(*np.asarray(fan.exterior.coords).T)
    assert reach.max() <= np.hypot(6.0, 0.6 * 0.4 * 2) + 1e-9


def test_fan_empty_bands_take_the_nearer_neighbour_and_rotate_with_the_camera():
    viewer = FeatureFanViewedArea(hfov=np.deg2rad(60), bins=3, max_distance=6.0)
    # Right band reaches 2 m, left band 4 m, middle band empty: it takes 2 m.
    right = [2.0 * np.cos(-0.4), 2.0 * np.sin(-0.4), 1.0]
    left = [4.0 * np.cos(0.4), 4.0 * np.sin(0.4), 1.0]
    got = viewer.polygon(np.zeros(3), np.array([right, left]))
    assert got.shape == (2 * 3 + 1, 2)
    np.testing.assert_array_equal(got[0], [0.0, 0.0])  # the fan starts at the camera
    np.testing.assert_allclose(np.hypot(*got[1:].T), [2.0, 2.0, 2.0, 2.0, 4.0, 4.0], atol=1e-12)
    np.testing.assert_allclose(np.arctan2(got[1:, 1], got[1:, 0]),
                               np.deg2rad([-30, -10, -10, 10, 10, 30]), atol=1e-12)
    turned = viewer.polygon(np.array([1.0, 2.0, np.pi / 2]),
                            np.array([[1.0 - p[1], 2.0 + p[0], p[2]] for p in (right, left)]))
    np.testing.assert_allclose(turned, np.c_[1.0 - got[:, 1], 2.0 + got[:, 0]], atol=1e-12)


@pytest.mark.parametrize("kind, name", [(TrapeziumViewedArea, "a trapezium"),
                                        (FeatureFanViewedArea, "a fan")])
def test_feature_views_need_two_usable_features_and_check_their_input(kind, name):
    viewer = kind(hfov=1.0)
    camera = np.array([0.0, 0.0, 0.0])
    assert viewer.polygon(camera, np.array([[2.0, 0.0, 1.0], [3.0, 0.0, 4.0]])) is None
    with pytest.raises(PlissInputError, match="points"):
        viewer.polygon(camera, np.zeros((3, 2)))
    with pytest.raises(PlissInputError, match=f"hfov: {name} needs a field of view below"):
        kind(hfov=4.0)


def test_fan_checks_its_bands():
    with pytest.raises(PlissInputError, match="bins"):
        FeatureFanViewedArea(hfov=1.0, bins=0)
