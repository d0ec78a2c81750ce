"""The pipeline on a simworld home (tests may use simworld; pliss itself never does)."""

import numpy as np
import pytest
import shapely

from pliss.io import Sequence
from pliss.maps.baseline import trajectory_baseline
from pliss.maps.label_map import grid_accuracy, label_map
from pliss.maps.poses import camera_poses
from pliss.maps.viewed_laser import LaserViewedArea

simworld_writer = pytest.importorskip("simworld.sequence_writer")


@pytest.fixture(scope="module")
def home_sequence(tmp_path_factory):
    from simworld.generate import generate_home
    from simworld.trajectory import make_trajectory

    home = generate_home(4, rng=1)
    trajectory = make_trajectory(home, n_frames=400, rng=1)
    path = tmp_path_factory.mktemp("simworld") / "seq"
    simworld_writer.write_sequence(home, trajectory, path, rng=1)
    return Sequence(path)


def viewed_room_distributions(sequence):
    """Share of each frame's laser viewed area in each room category, and those frames."""
    names = sequence.label_names
    rooms = [(shapely.Polygon(r["polygon"], r["holes"]), names.index(r["category"]))
             for r in sequence.rooms]
    viewer = LaserViewedArea(sequence.occupancy_map, hfov=sequence.camera.hfov)
    cameras = camera_poses(sequence.times, sequence.poses, sequence.camera.mount)
    shares = np.zeros((sequence.n_frames, len(names)))
    for k, camera in enumerate(cameras):
        view = shapely.Polygon(viewer.polygon(camera)).buffer(0)
        for polygon, label in rooms:
            shares[k, label] += view.intersection(polygon).area
    frames = np.flatnonzero(shares.sum(1) > 0)
    return shares[frames] / shares[frames].sum(1, keepdims=True), frames


def test_crf_helps_on_a_simworld_home_and_views_reach_unentered_rooms(home_sequence):
    sequence = home_sequence
    names = sequence.label_names
    truth, frames = viewed_room_distributions(sequence)
    rng = np.random.default_rng(0)
    noisy = truth.copy()
    hit = np.flatnonzero(rng.random(len(noisy)) < 0.3)
    wrong = (np.argmax(noisy[hit], 1) + rng.integers(1, len(names), hit.size)) % len(names)
    noisy[hit] = 0.0
    noisy[hit, wrong] = 1.0
    scores = []
    for crf in (False, True):
        result = label_map(sequence, noisy, names, frames=frames, crf=crf, resolution=0.2)
        scores.append(grid_accuracy(result.labels, names, sequence.label_grid,
                                    mask=result.view_counts > 0))
    assert scores[1] >= scores[0] + 0.005 and scores[1] > 0.8  # measured 82.9 -> 84.1 %
    # The viewed area reaches rooms the robot never entered; the baseline cannot. (Whether
    # such a room gets its own label depends on frames dominated by it, which the tour of a
    # simworld home need not contain; the three-room test covers that.)
    entered = set(sequence.room_ids[frames].tolist())
    unentered = [r["id"] for r in sequence.rooms if r["id"] not in entered]
    full = label_map(sequence, truth, names, frames=frames)
    baseline = trajectory_baseline(sequence.poses[frames], truth,
                                   sequence.occupancy_map.geometry).labels()
    room_of_cell = room_ids_grid(sequence)
    assert unentered
    for room in unentered:
        assert (baseline[room_of_cell == room] >= 0).sum() == 0
    assert sum(((room_of_cell == r) & (full.labels >= 0)).sum() for r in unentered) > 50


def room_ids_grid(sequence):
    xs, ys = sequence.occupancy_map.geometry.cell_centers()
    points = shapely.points(xs.ravel(), ys.ravel())
    out = np.full(xs.size, -1)
    for room in sequence.rooms:
        inside = shapely.contains(shapely.Polygon(room["polygon"], room["holes"]), points)
        out[inside] = room["id"]
    return out.reshape(xs.shape)
