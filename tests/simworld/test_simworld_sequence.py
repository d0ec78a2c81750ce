"""Whole Sequences: ground truth against the geometry, reproducible bytes, atomic writes."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from shapely.geometry import Point

from pliss.io import Sequence
from pliss.io.mapserver import read_map
from simworld.generate import generate_home
from simworld.home import TRANSITION, TRANSITION_DISTANCE
from simworld.sequence_writer import RenderedFrame, write_sequence
from simworld.trajectory import make_trajectory


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    home = generate_home(8, rng=11)
    run = make_trajectory(home, 400, rng=11)
    out = tmp_path_factory.mktemp("seq") / "home"
    write_sequence(home, run, out, rng=11)
    return home, run, Sequence(out)


def test_labels_are_the_room_polygon_containing_the_pose(written):
    home, run, seq = written
    assert seq.n_frames == 400 and seq.poses.shape == (400, 3)
    np.testing.assert_allclose(seq.poses, run.poses, rtol=0, atol=1e-12)
    rooms = {r["id"]: r for r in seq.rooms}
    from shapely.geometry import Polygon

    for pose, rid, category in zip(seq.poses, seq.room_ids, seq.categories, strict=True):
        p = Point(pose[:2])
        containing = [k for k, r in rooms.items() if Polygon(r["polygon"]).covers(p)]
        assert rid == min(containing)
        near_door = home.door_distance(pose[:2]) <= TRANSITION_DISTANCE
        assert category == (TRANSITION if near_door else rooms[rid]["category"])
    cps = seq.changepoints()
    assert len(cps) >= 2 and all(seq.categories[c] != seq.categories[c - 1] for c in cps)


def test_grids_align_and_agree_with_the_geometry(written):
    home, _, seq = written
    exact = seq.occupancy_map
    grid = seq.label_grid
    assert grid.labels.shape == exact.occupancy.shape
    assert grid.geometry.origin == pytest.approx(exact.geometry.origin)
    assert set(grid.names) >= {r.category for r in home.rooms}
    xs, ys = grid.geometry.cell_centers()
    rng = np.random.default_rng(0)
    cells = rng.integers(0, grid.labels.size, 3000)
    for i in cells:
        p = Point(xs.flat[i], ys.flat[i])
        rooms = [r for r in home.rooms if r.shape.contains(p)]
        if rooms:
            assert grid.names[grid.labels.flat[i]] == rooms[0].category
        elif not home.footprint.buffer(0.03).contains(p):
            assert grid.labels.flat[i] == -1
            assert exact.unknown.flat[i] or exact.occupied.flat[i]  # outside, or an outer wall
    # Built from scans: where it says occupied, the geometry is occupied (within a cell).
    from_scans = read_map(seq.path / "map_scans.yaml")
    assert from_scans.geometry == exact.geometry
    from scipy import ndimage

    near_solid = ndimage.binary_dilation(exact.occupied, iterations=1)
    occupied = from_scans.occupied
    assert occupied.sum() > 200
    assert (occupied & near_solid).sum() / occupied.sum() > 0.95
    assert (from_scans.free & exact.free).sum() / from_scans.free.sum() > 0.95


def test_sensors_and_metadata(written):
    home, run, seq = written
    assert seq.scans.shape == (400, 360) and seq.laser.n_beams == 360
    finite = seq.scans[np.isfinite(seq.scans)]
    assert finite.min() >= seq.laser.range_min and finite.max() <= seq.laser.range_max
    fmap = seq.features
    assert fmap.points.shape[1] == 3 and len(fmap.visible_indptr) == 401
    assert np.diff(fmap.visible_indptr).mean() > 5
    assert seq.camera.hfov == pytest.approx(np.deg2rad(65))
    assert len(seq.meta["home"]["doors"]) == len(home.doors)
    assert seq.meta["trajectory"]["room_order"] == list(run.room_order)
    assert not seq.has("frames") and not seq.has("viewed.npz")  # image-less is valid
    assert seq.label_names[-1] == TRANSITION


def digest(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def test_same_seed_same_bytes(tmp_path):
    for name in ("a", "b", "c"):
        seed = 3 if name != "c" else 4
        home = generate_home(6, rng=seed)
        write_sequence(home, make_trajectory(home, 120, rng=seed), tmp_path / name, rng=seed)
    a, b, c = digest(tmp_path / "a"), digest(tmp_path / "b"), digest(tmp_path / "c")
    assert a == b and len(a) >= 10
    assert a["poses.csv"] != c["poses.csv"] and a["scans.npz"] != c["scans.npz"]


class FlatRenderer:
    """A stand-in renderer: grey images, the robot's own room fully viewed."""

    def __init__(self, camera, fail_at=None):
        self.camera, self.fail_at, self.calls = camera, fail_at, 0

    def render(self, home, pose):
        self.calls += 1
        if self.fail_at is not None and self.calls > self.fail_at:
            raise RuntimeError("renderer broke")
        viewed = np.zeros(len(home.rooms))
        viewed[home.room_at(pose[:2])] = 1.0
        return RenderedFrame(np.full((self.camera.height, self.camera.width, 3), 128, np.uint8),
                             viewed)


def test_renderer_seam_and_nothing_half_written(tmp_path):
    from simworld.sequence_writer import DEFAULT_CAMERA

    home = generate_home(4, rng=0)
    run = make_trajectory(home, 20, rng=0)
    camera = type(DEFAULT_CAMERA)(32, 24, DEFAULT_CAMERA.hfov, DEFAULT_CAMERA.mount)
    write_sequence(home, run, tmp_path / "ok", render=FlatRenderer(camera), rng=0)
    seq = Sequence(tmp_path / "ok")
    assert seq.read_frame(19).shape == (24, 32, 3)
    fractions, room_ids = seq.viewed
    assert room_ids.tolist() == list(range(len(home.rooms)))
    assert fractions.shape == (20, len(home.rooms)) and (fractions.sum(axis=1) == 1).all()
    assert (fractions.argmax(axis=1) == seq.room_ids).all()
    with pytest.raises(RuntimeError):
        write_sequence(home, run, tmp_path / "broken", render=FlatRenderer(camera, 5), rng=0)
    assert not (tmp_path / "broken").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["ok"]
