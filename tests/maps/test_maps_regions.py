"""The map's regions (free space split at doors) and a labeled map read by them."""

import json

import maps_world as mw
import numpy as np
import pytest

from pliss.cli import main
from pliss.errors import PlissInputError
from pliss.io import OccupancyMap, Sequence
from pliss.maps.label_map import grid_accuracy, label_map
from pliss.maps.regions import label_by_region, map_regions


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    path = tmp_path_factory.mktemp("regions") / "seq"
    poses = mw.write_world(path, features=True)
    return path, poses


def room_cells(geometry):
    """``(H, W)`` room index of the three-room world's cells, -1 on walls."""
    return mw.label_grid(geometry)


def test_each_room_of_the_world_is_one_region_split_at_its_doors():
    grid = mw.world_map()
    regions = map_regions(grid)  # 1 m: wider than the world's 0.8 m doors
    rooms = room_cells(grid.geometry)
    found = []
    for room in range(3):
        values, counts = np.unique(regions[rooms == room], return_counts=True)
        assert counts.max() / counts.sum() > 0.97  # a door's few cells may go either way
        found.append(values[counts.argmax()])
    assert len(set(found)) == 3 and 0 not in found
    assert set(np.unique(regions)) == set(found)  # walls take a neighbour's region
    # Doors wider than the opening asked for join the rooms; a width no room's clearance
    # allows leaves no region at all.
    assert len(np.unique(map_regions(grid, door_width=0.6))) == 1
    assert np.all(map_regions(grid, door_width=20.0) == 0)


def test_a_core_smaller_than_min_area_is_left_to_its_neighbours():
    occupancy = np.zeros((40, 80))
    occupancy[[0, -1], :] = occupancy[:, [0, -1]] = 1.0
    occupancy[:, 40] = 1.0
    occupancy[18:22, 40] = 0.0  # a 0.4 m door between two 4 m rooms
    occupancy[2:9, 2:9] = 1.0  # furniture leaves a nook behind it ...
    occupancy[2:5, 2:5] = 0.0  # ... a 0.3 m square free pocket no path reaches
    grid = OccupancyMap(occupancy, 0.1)
    regions = map_regions(grid, door_width=0.6)
    assert len(np.unique(regions)) == 2
    assert regions[3, 3] == regions[20, 20]  # the pocket: the nearest region
    assert regions[20, 20] != regions[20, 60]


def test_label_by_region_gives_each_region_its_majority():
    regions = np.array([[1, 1, 1, 2, 2, 0],
                        [1, 1, 1, 2, 2, 0]])
    labels = np.array([[0, 0, 1, 2, 1, 0],
                       [1, 1, -1, -1, -1, 2]])
    viewed = np.ones_like(labels, bool)
    viewed[1, :2] = False  # unviewed cells do not vote (their two 1s would win) ...
    out = label_by_region(labels, regions, viewed)
    # ... but take their region's label, as every labelled cell does; -1 stays.
    np.testing.assert_array_equal(out, [[0, 0, 0, 1, 1, 0],
                                        [0, 0, -1, -1, -1, 2]])
    assert labels[0, 2] == 1  # the input is left as it was
    # Region 2's votes tie (labels 1 and 2): the lower index wins. Region 0 is not read.
    assert out[0, 3] == 1 and out[1, 5] == 2
    # A region with no labeled viewed cell keeps -1.
    lone = label_by_region(np.array([[-1, 3]]), np.array([[1, 2]]), np.array([[True, True]]))
    np.testing.assert_array_equal(lone, [[-1, 3]])
    with pytest.raises(PlissInputError, match="one shape"):
        label_by_region(labels, regions[:, :3], viewed)


def test_a_map_read_by_region_mends_what_the_doors_let_through(world):
    # Frames labeled by the room the robot is in paint what they see through a door with
    # their own room's label; read by region each room takes its own.
    path, poses = world
    sequence = Sequence(path)
    rooms_of_frame = np.clip(np.searchsorted([6.05, 10.05], poses[:, 0]), 0, 2)
    where = np.eye(3)[rooms_of_frame] * 0.9 + 0.1 / 3
    plain = label_map(sequence, where, mw.NAMES)
    read = label_map(sequence, where, mw.NAMES, by_region=True)
    assert plain.regions is None and read.regions.shape == read.labels.shape
    np.testing.assert_array_equal(read.accumulated_labels, plain.accumulated_labels)
    viewed = read.view_counts > 0
    truth = sequence.label_grid

    def accuracy(labels, room=None):
        mask = viewed if room is None else viewed & (truth.labels == room)
        return grid_accuracy(labels, mw.NAMES, truth, mask=mask)

    # The kitchen's view into the office paints some of it as the kitchen ...
    assert accuracy(plain.labels, room=1) < 0.995
    # ... read by region, the rooms the robot was in are wholly right.
    assert accuracy(read.labels, room=0) == 1.0 and accuracy(read.labels, room=1) == 1.0
    assert accuracy(read.labels) > accuracy(plain.labels)
    # The bathroom, only looked into from the office, takes the office's label either way:
    # by region it is wholly the office's.
    assert accuracy(read.labels, room=2) == 0.0
    for region in np.unique(read.regions[viewed]):
        assert len(np.unique(read.labels[viewed & (read.regions == region)])) == 1
    # On a coarser label grid the regions are read at each label cell's block.
    coarse = label_map(sequence, where, mw.NAMES, by_region=True, resolution=0.2)
    assert coarse.regions.shape == coarse.labels.shape == (30, 70)
    assert grid_accuracy(coarse.labels, mw.NAMES, truth, mask=coarse.view_counts > 0,
                         geometry=coarse.geometry) > 0.9 * accuracy(read.labels)


def test_by_region_needs_an_occupancy_map(tmp_path):
    path = tmp_path / "vslam"
    poses = mw.write_world(path, features=True)
    (path / "map.yaml").unlink()
    (path / "map.pgm").unlink()
    distributions = np.full((len(poses), 3), 1 / 3)
    with pytest.raises(PlissInputError, match=r"by_region \(--by-region\).*no map\.yaml"):
        label_map(Sequence(path), distributions, mw.NAMES, sensor="vslam", by_region=True)
    with pytest.raises(PlissInputError, match="door_width"):
        label_map(Sequence(path), distributions, mw.NAMES, sensor="vslam", by_region=True,
                  door_width=0.0)


def test_pliss_map_by_region_records_it(world, tmp_path, capsys):
    path, _ = world
    out = tmp_path / "mapdir"
    assert main(["map", str(path), "--oracle-labels", "--by-region", "--door-width", "1.2",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["by_region"] is True and report["door_width"] == 1.2
    assert report["n_regions"] == 3  # the three rooms, each viewed
    assert "read by 3 regions" in capsys.readouterr().out
    with np.load(out / "labels.npz") as data:
        assert data["map_regions"].shape == data["labels"].shape
        assert len(np.unique(data["map_regions"])) == 3
    plain = tmp_path / "plain"
    assert main(["map", str(path), "--oracle-labels", "--out", str(plain)]) == 0
    assert json.loads((plain / "report.json").read_text())["by_region"] is False
    with np.load(plain / "labels.npz") as data:
        assert "map_regions" not in data.files
    capsys.readouterr()
    assert main(["map", str(path), "--oracle-labels", "--door-width", "1.2",
                 "--out", str(tmp_path / "refused")]) == 2
    assert "--door-width: only with --by-region" in capsys.readouterr().err
    assert not (tmp_path / "refused").exists()


def test_eval_and_report_say_a_map_was_read_by_region(world, tmp_path, capsys):
    from pliss.io.run import RunWriter

    path, poses = world
    sequence = Sequence(path)
    distributions = mw.true_distributions(poses, sequence.occupancy_map)
    with RunWriter(tmp_path / "run", label_names=mw.NAMES) as run:
        for k, row in enumerate(distributions):
            run.write({"frame": k, "t": k / 10, "label": mw.NAMES[int(np.argmax(row))],
                       "distribution": dict(zip(mw.NAMES, row.tolist(), strict=True))})
    scores = {}
    for name, extra in (("plain", []), ("region", ["--by-region"])):
        mapdir = tmp_path / name
        assert main(["map", str(path), str(tmp_path / "run"), *extra, "--out", str(mapdir)]) == 0
        capsys.readouterr()
        assert main(["eval", str(path), str(tmp_path / "run"), str(mapdir), "--json"]) == 0
        scores[name] = json.loads(capsys.readouterr().out)["map"]
        made = json.loads((mapdir / "report.json").read_text())
        assert scores[name]["accuracy"] == pytest.approx(made["accuracy"])
    assert scores["plain"]["by_region"] is False and scores["region"]["by_region"] is True
    assert scores["region"]["accuracy_no_crf"] == scores["plain"]["accuracy_no_crf"]
    assert scores["region"]["accuracy"] != scores["plain"]["accuracy"]
    assert main(["report", str(path), str(tmp_path / "run"), str(tmp_path / "region"),
                 "--out", str(tmp_path / "report")]) == 0
    text = (tmp_path / "report" / "report.md").read_text()
    assert "| with CRF, read by region |" in text
    assert "| with CRF |" not in text


def test_the_map_s_edge_is_a_wall():
    # A 0.8 m gap between a wall's end and the map's edge is a door, as against an outer wall.
    occupancy = np.zeros((40, 80))
    occupancy[8:, 40] = 1.0  # the wall stops 0.8 m short of the map's edge (row 0)
    at_edge = map_regions(OccupancyMap(occupancy, 0.1))
    walled = np.ones((42, 82))
    walled[1:-1, 1:-1] = occupancy
    at_wall = map_regions(OccupancyMap(walled, 0.1))
    assert len(np.unique(at_edge)) == len(np.unique(at_wall)) == 2


def test_coarse_regions_are_the_map_s_at_each_block_centre(world):
    from pliss.maps.grid import coarsen_geometry
    from pliss.maps.label_map import _regions_on

    path, _ = world
    grid = Sequence(path).occupancy_map
    coarse = _regions_on(grid, 2, 1.0)
    assert coarse.shape == coarsen_geometry(grid.geometry, 2).shape
    np.testing.assert_array_equal(coarse, map_regions(grid)[1::2, 1::2])


def test_pliss_map_refuses_by_region_without_a_map_before_reading_the_run(tmp_path, capsys):
    path = tmp_path / "vslam"
    mw.write_world(path, features=True)
    (path / "map.yaml").unlink()
    (path / "map.pgm").unlink()
    # No RUN at that path: the refusal comes first.
    assert main(["map", str(path), str(tmp_path / "no-run"), "--sensor", "vslam", "--by-region",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "--by-region" in err and "no map.yaml" in err
    assert main(["map", str(path), "--oracle-labels", "--sensor", "vslam", "--by-region",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "--by-region" in err and "no map.yaml" in err
    assert not (tmp_path / "out").exists()
