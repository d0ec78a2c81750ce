"""The whole pipeline on the three-room world: CRF gain, looking into a room, bad input."""

import maps_world as mw
import numpy as np
import pytest
import yaml

from pliss.errors import PlissInputError
from pliss.io import GridGeometry, Sequence, read_map
from pliss.io.sequence import LabelGrid
from pliss.maps.baseline import trajectory_baseline
from pliss.maps.label_map import grid_accuracy, label_map
from pliss.maps.poses import interpolate_poses


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    path = tmp_path_factory.mktemp("maps") / "seq"
    poses = mw.write_world(path, features=True)
    sequence = Sequence(path)
    return sequence, mw.true_distributions(poses, sequence.occupancy_map)


def accuracy(result, sequence):
    return grid_accuracy(result.labels, result.names, sequence.label_grid,
                         mask=result.view_counts > 0)


@pytest.mark.parametrize("seed", range(3))
def test_crf_beats_accumulation_on_noisy_distributions(world, seed):
    sequence, true = world
    noisy = mw.corrupt(true, 0.3, np.random.default_rng(seed))
    plain = label_map(sequence, noisy, mw.NAMES, crf=False)
    smoothed = label_map(sequence, noisy, mw.NAMES, crf=True)
    assert plain.energy_before is None
    assert smoothed.energy_after < smoothed.energy_before
    np.testing.assert_array_equal(smoothed.accumulated_labels, plain.labels)
    assert accuracy(smoothed, sequence) > accuracy(plain, sequence) + 0.01
    assert accuracy(smoothed, sequence) > 0.85


def test_room_only_looked_into_is_labeled_from_the_view_not_by_the_baseline(world):
    sequence, true = world
    bathroom = sequence.label_grid.labels == 2
    assert not np.any(sequence.poses[:, 0] > 10.0)  # the robot never enters it
    result = label_map(sequence, true, mw.NAMES)
    viewed = bathroom & (result.view_counts > 0)
    assert viewed.sum() > 500
    assert (result.labels[viewed] == 2).mean() > 0.6
    baseline = trajectory_baseline(sequence.poses, true, sequence.occupancy_map.geometry)
    assert (baseline.labels()[bathroom] >= 0).sum() == 0
    assert (baseline.labels() >= 0).sum() == len(np.unique(
        sequence.occupancy_map.geometry.world_to_cell(sequence.poses[:, :2]), axis=0))


def test_vslam_trapezia_label_the_map(world):
    sequence, true = world
    result = label_map(sequence, true, mw.NAMES, sensor="vslam")
    assert result.n_frames_without_view == 0
    assert accuracy(result, sequence) > 0.7
    assert (result.labels[sequence.label_grid.labels == 2] == 2).sum() > 500


def test_vslam_fan_labels_the_map_at_least_as_well_as_the_trapezium(world):
    sequence, true = world
    fan = label_map(sequence, true, mw.NAMES, sensor="vslam-fan")
    trapezium = label_map(sequence, true, mw.NAMES, sensor="vslam")
    assert fan.sensor == "vslam-fan" and fan.n_frames_without_view == 0
    assert accuracy(fan, sequence) >= accuracy(trapezium, sequence) - 0.01
    assert (fan.view_counts > 0).sum() <= (trapezium.view_counts > 0).sum()


def test_vslam_without_an_occupancy_map(world, tmp_path):
    _, true = world
    path = tmp_path / "vslam"
    mw.write_world(path, features=True)
    (path / "map.yaml").unlink()
    (path / "map.pgm").unlink()
    result = label_map(Sequence(path), true, mw.NAMES, sensor="vslam")
    geometry = result.geometry
    assert geometry.resolution == pytest.approx(0.2)
    assert np.allclose(np.divide(geometry.origin, 0.2), np.round(np.divide(geometry.origin, 0.2)))
    xs, ys = geometry.cell_centers()
    inner = (ys > 0.5) & (ys < 5.5)
    # Without walls trapezia from the kitchen reach into the office (the paper's caveat), so
    # check the kitchen and the bathroom seen through the door.
    for label, (x0, x1) in ((0, (0.5, 5.5)), (2, (10.5, 13.5))):
        cells = inner & (xs > x0) & (xs < x1) & (result.labels >= 0)
        assert np.bincount(result.labels[cells]).argmax() == label
    with pytest.raises(PlissInputError, match=r"needs map\.yaml"):
        label_map(Sequence(path), true, mw.NAMES, sensor="laser")


def test_coarse_label_grid_as_the_paper(world):
    sequence, true = world
    noisy = mw.corrupt(true, 0.3, np.random.default_rng(5))
    result = label_map(sequence, noisy, mw.NAMES, resolution=0.2)
    assert result.labels.shape == (30, 70) and result.geometry.resolution == pytest.approx(0.2)
    assert result.geometry.origin == sequence.occupancy_map.geometry.origin
    assert accuracy(result, sequence) > 0.9


def test_time_offset_shifts_the_views(world, tmp_path):
    sequence, true = world
    same = label_map(sequence, true, mw.NAMES, crf=False)
    shifted = label_map(sequence, true, mw.NAMES, crf=False, time_offset=0.05)
    assert not np.array_equal(same.view_counts, shifted.view_counts)
    # A frame 0.05 s late is seen from the pose 0.05 s on: the same map as a recording whose
    # poses are those.
    moved = interpolate_poses(sequence.times, sequence.poses, sequence.times + 0.05)
    mw.write_world(tmp_path / "moved", poses=moved)
    expected = label_map(Sequence(tmp_path / "moved"), true, mw.NAMES, crf=False)
    np.testing.assert_array_equal(shifted.view_counts, expected.view_counts)
    np.testing.assert_allclose(shifted.probabilities, expected.probabilities)


def test_bad_distributions_and_poses_are_rejected(world, tmp_path):
    sequence, true = world
    off = true.copy()
    off[7] *= 0.9
    with pytest.raises(PlissInputError, match="frame 7: label distribution sums to"):
        label_map(sequence, off, mw.NAMES)
    with pytest.raises(PlissInputError, match=r"frames: expected values in \[0, 204\)"):
        label_map(sequence, true, mw.NAMES, frames=np.arange(len(true)) + 1)
    with pytest.raises(PlissInputError, match="3 columns"):
        label_map(sequence, true[:, :2] / true[:, :2].sum(1, keepdims=True), mw.NAMES)
    # Arguments that made a map of nonsense, or failed naming another.
    for arguments, message in (
            (dict(frames=np.arange(len(true)) + 0.5), "frames: expected whole-number"),
            (dict(max_height=-1.0), "max_height: expected a finite number > 0, got -1"),
            (dict(time_offset=np.nan), r"time_offset \(seconds\): expected finite values"),
            (dict(names=[mw.NAMES[0]] * 3), r"names: expected distinct label names, got "
                                            rf"\['{mw.NAMES[0]}'\] twice")):
        call = {"distributions": true, "names": mw.NAMES, **arguments}
        with pytest.raises(PlissInputError, match=message):
            label_map(sequence, call.pop("distributions"), call.pop("names"), **call)
    with pytest.raises(PlissInputError, match=r"distributions: expected at most one row per "
                                              r"frame of the Sequence \(204\), got 408"):
        label_map(sequence, np.vstack([true, true]), mw.NAMES)
    with pytest.raises(PlissInputError, match=r"sequence: expected a pliss\.io\.Sequence"):
        label_map(str(sequence.path), true, mw.NAMES)
    poses = mw.tour()
    poses[4, 0] = 20.0
    mw.write_world(tmp_path / "outside", poses=poses)
    with pytest.raises(PlissInputError, match=r"frame 4: pose .* outside the map"):
        label_map(Sequence(tmp_path / "outside"), true, mw.NAMES)


def test_map_yaml_that_does_not_match_its_image(tmp_path):
    mw.write_world(tmp_path / "seq")
    meta_path = tmp_path / "seq" / "map.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["image"] = "missing.pgm"
    meta_path.write_text(yaml.safe_dump(meta))
    with pytest.raises(PlissInputError, match="cannot read image"):
        read_map(meta_path)
    truth = Sequence(tmp_path / "seq").label_grid
    small = LabelGrid(truth.labels[:10], truth.names, truth.geometry)
    with pytest.raises(PlissInputError, match=r"label_grid\.npz: expected the map's shape"):
        grid_accuracy(np.zeros((60, 140), int), mw.NAMES, small)
    geometry = truth.geometry  # the map is unreadable now; its grid equals the truth's
    shifted = LabelGrid(truth.labels, truth.names, GridGeometry(geometry.shape, 0.1, (0.5, 0.0)))
    with pytest.raises(PlissInputError, match="do not match the map's grid"):
        grid_accuracy(np.zeros((60, 140), int), mw.NAMES, shifted, geometry=geometry)


def test_baseline_skips_frames_without_a_pose_and_names_frames_by_number():
    geometry = GridGeometry(shape=(10, 10), resolution=0.1, origin=(0.0, 0.0))
    poses = np.array([[np.nan] * 3, [0.55, 0.25, 0.0], [np.nan] * 3, [0.15, 0.95, 0.0]])
    distributions = np.tile([0.75, 0.25], (4, 1))
    marked = trajectory_baseline(poses, distributions, geometry)
    assert int(marked.view_counts.sum()) == 2  # one cell per posed frame
    poses[3] = [5.0, 5.0, 0.0]
    with pytest.raises(PlissInputError, match=r"frame 3: pose \(5.000, 5.000\) m lies outside"):
        trajectory_baseline(poses, distributions, geometry)


def test_a_range_power_lets_the_frames_own_room_outweigh_what_it_sees_far_off(world):
    # Frames labeled by the room the robot is in, as a frame's truth is: the office's frames
    # looking through the doors paint the kitchen's cells office. Weighing each viewed cell by
    # its range (1 / r^2, as its image share falls) leaves them to the frames inside.
    sequence, _ = world
    grid = sequence.label_grid
    cells = grid.geometry.world_to_cell(sequence.poses[:, :2])
    room = grid.labels[cells[:, 0], cells[:, 1]]
    inside = room >= 0
    position = np.eye(len(mw.NAMES))[room[inside]]
    frames = np.flatnonzero(inside)
    plain = label_map(sequence, position, mw.NAMES, frames=frames, crf=False)
    weighed = label_map(sequence, position, mw.NAMES, frames=frames, crf=False,
                        range_power=2.0)
    entered = np.isin(grid.labels, np.unique(room[inside]))  # the bathroom is never entered

    def entered_accuracy(result):
        return grid_accuracy(result.labels, result.names, grid,
                             mask=entered & (result.view_counts > 0))

    assert entered_accuracy(plain) < 0.995  # cells seen through a door from the next room
    assert entered_accuracy(weighed) > 0.999
    np.testing.assert_array_equal(weighed.view_counts, plain.view_counts)
    np.testing.assert_allclose(weighed.probabilities[weighed.view_counts > 0].sum(axis=-1), 1.0)


@pytest.mark.parametrize("sensor", ["laser", "vslam", "vslam-fan"])
def test_range_weights_are_measured_from_the_camera_not_the_robot(sensor, tmp_path,
                                                                  monkeypatch):
    import importlib

    from pliss.io.sequence import Mount
    from pliss.maps.accumulate import GridAccumulator
    from pliss.maps.poses import camera_poses

    poses = mw.write_world(tmp_path / "seq", features=True, mount=Mount(x=0.5, y=0.0, z=1.2,
                                                                       yaw=0.0, pitch=0.0))
    sequence = Sequence(tmp_path / "seq")
    seen = []

    class Recording(GridAccumulator):
        def add(self, polygon, distribution, camera=None):
            seen.append(np.asarray(camera))
            return super().add(polygon, distribution, camera)

    module = importlib.import_module("pliss.maps.label_map")  # the package names a function so
    monkeypatch.setattr(module, "GridAccumulator", Recording)
    true = mw.true_distributions(poses, sequence.occupancy_map)
    label_map(sequence, true, mw.NAMES, sensor=sensor, crf=False, range_power=2.0)
    cameras = camera_poses(sequence.times, sequence.poses, sequence.camera.mount)
    np.testing.assert_allclose(np.array(seen), cameras[:len(seen), :2])
    assert np.abs(cameras[:, :2] - poses[:, :2]).max() > 0.4  # the mount moved the camera


def test_range_weights_fall_as_the_power_of_the_range():
    from pliss.maps.accumulate import GridAccumulator

    geometry = GridGeometry(shape=(1, 10), resolution=1.0, origin=(0.0, 0.0))
    accumulator = GridAccumulator(geometry, n_labels=2, range_power=2.0)
    strip = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 1.0], [0.0, 1.0]])
    accumulator.add(strip, np.array([1.0, 0.0]), camera=np.array([0.5, 0.5]))
    coverage = accumulator.result().coverage[0]
    # Cell k's centre lies k metres from the camera: weight min(1, k^-2).
    np.testing.assert_allclose(coverage, [1.0, 1.0, 1 / 4, 1 / 9, 1 / 16, 1 / 25, 1 / 36,
                                          1 / 49, 1 / 64, 1 / 81])
    with pytest.raises(PlissInputError, match="camera"):
        accumulator.add(strip, np.array([1.0, 0.0]))
    with pytest.raises(PlissInputError, match="camera: expected"):
        accumulator.add(strip, np.array([1.0, 0.0]), camera=np.zeros(3))
    for bad in (-1.0, 9.0):
        with pytest.raises(PlissInputError, match="range_power"):
            GridAccumulator(geometry, n_labels=2, range_power=bad)


def test_spread_to_nearest_gives_each_cell_the_nearest_trajectory_label():
    from pliss.maps.baseline import spread_to_nearest

    labels = np.full((5, 7), -1)
    labels[2, 1], labels[2, 5] = 0, 1  # two trajectory cells
    cells = np.zeros((5, 7), bool)
    cells[:, 0], cells[:, 6], cells[0, 2] = True, True, True
    spread = spread_to_nearest(labels, cells)
    assert (spread[:, 0] == 0).all() and (spread[:, 6] == 1).all() and spread[0, 2] == 0
    assert spread[2, 1] == 0 and spread[2, 5] == 1  # labeled cells keep theirs
    assert (spread[~cells & (labels < 0)] == -1).all()  # cells not asked for stay unlabeled
    assert (spread_to_nearest(np.full((3, 3), -1), np.ones((3, 3), bool)) == -1).all()


@pytest.mark.parametrize("resolution", [None, 0.2])
def test_a_map_padded_with_unknown_space_labels_the_same_cells_alike(world, tmp_path,
                                                                      resolution):
    # A gmapping grid is mostly unknown space around what the robot mapped: the result on the
    # mapped part is the same, and the evidence is held over the viewed cells alone.
    sequence, true = world
    noisy = mw.corrupt(true, 0.3, np.random.default_rng(2))
    pad = 400
    mw.write_world(tmp_path / "padded", pad=pad)
    plain = label_map(sequence, noisy, mw.NAMES, resolution=resolution)
    padded = label_map(Sequence(tmp_path / "padded"), noisy, mw.NAMES, resolution=resolution)
    cells = pad // (1 if resolution is None else 2)
    inner = tuple(slice(cells, cells + size) for size in plain.labels.shape)
    assert padded.labels.shape == tuple(s + 2 * cells for s in plain.labels.shape)
    for name in ("labels", "accumulated_labels", "view_counts"):
        np.testing.assert_array_equal(getattr(padded, name)[inner], getattr(plain, name))
        outside = getattr(padded, name).copy()
        outside[inner] = -1 if name != "view_counts" else 0
        assert (outside == (-1 if name != "view_counts" else 0)).all()
    assert padded.energy_after == pytest.approx(plain.energy_after, rel=1e-12)
    np.testing.assert_allclose(padded.probabilities[inner], plain.probabilities)
    rows, cols = padded.accumulation.window  # the viewed cells' bounding box, not the grid
    viewed = np.argwhere(padded.view_counts > 0)
    assert (rows.start, cols.start) == tuple(viewed.min(0))
    assert (rows.stop, cols.stop) == tuple(viewed.max(0) + 1)
    assert padded.accumulation.totals.shape == (rows.stop - rows.start, cols.stop - cols.start, 3)
