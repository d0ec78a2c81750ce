"""A label grid coarser than the map: cell factors, pooled walls, accuracy on the fine grid."""

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry, OccupancyMap
from pliss.io.sequence import LabelGrid
from pliss.maps.grid import cell_factor, coarsen_map, feature_geometry, refine_labels
from pliss.maps.label_map import grid_accuracy


def test_cell_factor_must_be_a_whole_multiple():
    grid = OccupancyMap(np.zeros((10, 10)), 0.05, (0.0, 0.0, 0.0))
    assert cell_factor(grid, None) == 1 and cell_factor(grid, 0.2) == 4
    with pytest.raises(PlissInputError, match="whole multiple"):
        cell_factor(grid, 0.12)
    with pytest.raises(PlissInputError, match="whole multiple"):
        cell_factor(grid, 0.01)
    assert cell_factor(grid, 0.5) == 10  # one cell for the whole map
    with pytest.raises(PlissInputError,
                       match=r"no larger than the map \(0.5 m across\), got 1e\+12 m"):
        cell_factor(grid, 1e12)  # was a factor of 2e13 and an array too big to allocate


def test_a_feature_grid_of_too_many_cells_is_refused():
    points = np.array([[0.0, 0.0, 1.0], [12.0, 8.0, 1.0]])
    poses = np.array([[1.0, 1.0, 0.0]])
    geometry = feature_geometry(points, poses, 0.2)  # 13.1 x 9.1 m: margin, origin on 0.2 m
    assert geometry.shape == (46, 66) and geometry.resolution == 0.2
    with pytest.raises(PlissInputError, match=r"resolution: 0.0001 m cells over the features' "
                                              r"13.0 x 9.0 m make 11,7[\d,]+ cells; expected "
                                              r"at most 25,000,000"):
        feature_geometry(points, poses, 1e-4)
    with pytest.raises(PlissInputError, match=r"make over 10\^15 cells"):  # no overflow
        feature_geometry(points, poses, 1e-300)


def test_pooling_keeps_thin_walls_and_unknown_blocks():
    occupancy = np.zeros((8, 9))
    occupancy[:, 5] = 1.0  # a one-cell wall inside the second coarse column
    occupancy[:4, 6:] = -1.0
    grid = OccupancyMap(occupancy, 0.05, (1.0, 2.0, 0.0))
    coarse = coarsen_map(grid, 4)
    assert coarse.occupancy.shape == (2, 3) and coarse.resolution == pytest.approx(0.2)
    assert coarse.origin == (1.0, 2.0, 0.0)
    np.testing.assert_array_equal(coarse.occupied, [[False, True, False], [False, True, False]])
    # The padded last column: its block is partly unknown, partly free (row 1) or unknown.
    assert coarse.unknown[0, 2] and coarse.free[1, 2]


def test_accuracy_of_a_coarse_grid_is_counted_on_the_fine_grid():
    truth = OccupancyMap(np.zeros((5, 6)), 0.1, (0.0, 0.0, 0.0)).geometry
    fine = np.zeros((5, 6), int)
    fine[:, 3:] = 1
    coarse = np.array([[0, 1, 1], [0, 1, 1], [0, 0, 1]])
    np.testing.assert_array_equal(refine_labels(coarse, 2, (5, 6))[:, 2:4], [[1, 1]] * 4 + [[0, 0]])
    names = ("a", "b")
    accuracy = grid_accuracy(coarse, names, LabelGrid(fine, names, truth))
    # Refined: rows 0-3 wrong at column 2, row 4 at column 3: 5 of the 30 fine cells.
    assert accuracy == pytest.approx(25 / 30)
    # Labels none of which is a category (a run's discovered places) scored 0 % silently.
    with pytest.raises(PlissInputError, match=r"names: none of \['new-1', 'new-2'\] is a "
                                              r"category of the label grid"):
        grid_accuracy(coarse, ("new-1", "new-2"), LabelGrid(fine, names, truth))
    assert grid_accuracy(coarse, ("a", "new-1"), LabelGrid(fine, names, truth)) < accuracy


def test_accuracy_of_a_coarse_grid_takes_its_factor_from_the_geometry():
    """10 x 10 truth cells of 5 cm under labels of 30 cm (factor 6, 2 x 2 cells): factor 5
    fits the shape too, and was taken, scoring 0.9 for labels all right."""
    truth_geometry = OccupancyMap(np.zeros((10, 10)), 0.05, (0.0, 0.0, 0.0)).geometry
    fine = np.zeros((10, 10), int)
    fine[:, 6:] = 1
    coarse = np.array([[0, 1], [0, 1]])
    names = ("a", "b")
    geometry = GridGeometry((2, 2), 0.3, (0.0, 0.0))
    accuracy = grid_accuracy(coarse, names, LabelGrid(fine, names, truth_geometry),
                             geometry=geometry)
    assert accuracy == pytest.approx(1.0)  # factor 6: columns 0-5 "a", 6-9 "b", all right
    fine[:, 5] = 1  # one column the 30 cm cells cannot tell
    accuracy = grid_accuracy(coarse, names, LabelGrid(fine, names, truth_geometry),
                             geometry=geometry)
    assert accuracy == pytest.approx(0.9)
