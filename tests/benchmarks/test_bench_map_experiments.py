"""Experiment 4's scoring (benchmarks/map_experiments.py) on a small image-less Sequence, and
the paper's datasets' definitions against the buildings simworld can make."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from pliss.io.sequence import Sequence
from pliss.maps.crf import check_adjacency


@pytest.fixture(scope="module")
def maps(map_experiments):
    return map_experiments


@pytest.fixture(scope="module")
def office(tmp_path_factory):
    from simworld.cli import main

    out = tmp_path_factory.mktemp("office") / "seq"
    assert main(["generate", "--scene", "glass_office", "--no-render", "--frames", "120",
                 "--frame-rate", "3", "--out", str(out)]) == 0
    return Sequence(out)


def test_adjacency_costs_are_set_both_ways_and_valid(maps):
    names = ["kitchen", "lobby", "meeting_room", "office"]
    matrix = maps.adjacency_matrix(names, {("kitchen", "lobby"): 2.0})
    assert matrix[0, 1] == matrix[1, 0] == 2.0 and matrix[2, 3] == 1.0
    assert np.all(np.diag(matrix) == 0.0)
    check_adjacency(matrix, len(names))


def test_true_labels_map_the_viewed_cells_and_never_the_unentered_rooms(maps, office):
    names = ["kitchen", "lobby", "meeting_room", "office"]
    # Each frame labeled its room's category (doorway frames left out): the map is right
    # where the robot looked from; the meeting rooms, never a frame's category, are wrong.
    truth = np.array([[c == n for n in names] for c in office.categories], float)
    scores = maps.map_scores(office, truth, names, "laser", unentered=True)
    assert scores["crf"] > 75.0 and scores["crf"] >= scores["no_crf"] - 0.5
    assert scores["baseline"] < 5.0  # the trajectory alone labels few of the viewed cells
    # Spread to the viewed cells it labels many right, and never a meeting room: it takes
    # the label of where the robot stood.
    assert scores["spread"] > 50.0 and scores["unentered_spread"] == 0.0
    assert scores["unentered_cells"] > 100
    assert scores["unentered_crf"] == scores["unentered_no_crf"] == 0.0
    plain = maps.map_scores(office, truth, names, "laser")
    assert "unentered_cells" not in plain and plain["crf"] == scores["crf"]


def test_the_oracles_label_by_position_and_by_what_a_frame_shows(maps, office, tmp_path):
    shutil.copytree(office.path, tmp_path / "seq")
    rooms = office.room_ids
    # Each frame shows its own room most, but the last ten show the room after the next.
    fractions = np.zeros((office.n_frames, len(office.rooms)))
    shown = rooms.copy()
    shown[-10:] = (rooms[-10:] + 2) % len(office.rooms)
    fractions[np.arange(office.n_frames), shown] = 0.7
    fractions[np.arange(office.n_frames), (shown + 1) % len(office.rooms)] = 0.2
    np.savez(tmp_path / "seq" / "viewed.npz", fractions=fractions,
             room_ids=np.arange(len(office.rooms)))
    sequence = Sequence(tmp_path / "seq")
    names = ["kitchen", "lobby", "meeting_room", "office"]
    oracles = maps.oracle_distributions(sequence, names)
    position = oracles["oracle, where the robot is"]
    categories = sequence.categories.astype(str)
    in_names = np.isin(categories, names)  # doorway frames (`transition`) left out
    np.testing.assert_array_equal(position.sum(axis=1), in_names.astype(float))
    assert np.all(np.array(names)[position[in_names].argmax(axis=1)] == categories[in_names])
    view = oracles["oracle, what the frame shows most"]
    category = {room["id"]: room["category"] for room in sequence.rooms}
    expected = np.array([category[int(r)] for r in shown])
    np.testing.assert_array_equal(view.sum(axis=1), 1.0)  # every category here is trained
    assert np.all(np.array(names)[view.argmax(axis=1)] == expected)


def test_each_dataset_names_buildings_simworld_makes(maps):
    from simworld.generate import generate_home
    from simworld.scene import load_scene

    for title, dataset in maps.PAPER_DATASETS.items():
        building = generate_home(categories=dataset.rooms, depth=dataset.depth,
                                 widths=dataset.widths, furnished=False, rng=0)
        made = {r.category for r in building.rooms}
        scene = {r.category for r in load_scene(dataset.scene).rooms}
        # Every trained category is made by the training buildings and is in the test one,
        # and the test building has no category left untrained.
        assert set(dataset.trained) <= made and set(dataset.trained) == scene, title
        for a, b in dataset.adjacent_costs:
            assert {a, b} <= set(dataset.trained), title


def test_a_coarser_label_grid_is_scored_on_the_truth_cells(maps, office):
    """``--map-resolution 0.2`` (the paper's grid) on the 5 cm map: the true labels map as
    well as at 5 cm (each 20 cm cell scored on its 16 label-grid cells), and the CRF, its
    walls read on the map's cells, is not worse than accumulation."""
    names = ["kitchen", "lobby", "meeting_room", "office"]
    truth = np.array([[c == n for n in names] for c in office.categories], float)
    fine = maps.map_scores(office, truth, names, "laser")
    coarse = maps.map_scores(office, truth, names, "laser", resolution=0.2)
    assert coarse["crf"] > 75.0 and abs(coarse["crf"] - fine["crf"]) < 10.0
    assert coarse["crf"] >= coarse["no_crf"] - 0.5
    import argparse

    parser = argparse.ArgumentParser()
    maps.add_map_options(parser)
    assert maps.map_options(parser.parse_args(["--range-power", "2", "--map-resolution", "0.2"])) \
        == {"range_power": 2.0, "resolution": 0.2, "by_region": False, "door_width": 1.0}
    assert maps.map_options(parser.parse_args(["--by-region", "--door-width", "1.5"])) \
        == {"range_power": 0.0, "resolution": None, "by_region": True, "door_width": 1.5}


def test_a_paper_dataset_cell_prints_frames_map_and_never_entered_rooms(maps):
    cell = {"pliss": 35.2, "crf": 90.3, "no_crf": 90.4, "baseline": 0.4, "spread": 81.8}
    assert maps.paper_dataset_cell(cell) == "35.2; 90.3 / 90.4 / 0.4 / 81.8"
    oracle = {"crf": 79.8, "no_crf": 79.3, "baseline": 0.2, "spread": 74.2,
              "unentered_cells": 19940, "unentered_crf": 74.1, "unentered_baseline": 0.0,
              "unentered_spread": 46.1}
    assert maps.paper_dataset_cell(oracle) == (
        "-; 79.8 / 79.3 / 0.2 / 74.2; never entered (19940 cells, CRF / baseline / spread) "
        "74.1 / 0.0 / 46.1")
    assert maps.paper_dataset_cell({"pliss": 1.0, "unmapped": True}) == \
        "1.0; none: no frame labeled a trained category"
