"""The map pieces at their edges: the data term's floor, which unviewed cells the CRF joins,
the starting labels it takes, scan smoothing's ties and ends, the trapezium's thresholds."""

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry, OccupancyMap
from pliss.maps.accumulate import Accumulation
from pliss.maps.alpha_expansion import alpha_expansion
from pliss.maps.crf import build_energy
from pliss.maps.viewed_laser import smooth_ranges
from pliss.maps.viewed_vslam import TrapeziumViewedArea


def accumulation(shape=(3, 4)):
    totals = np.zeros((*shape, 2))
    totals[..., 0] = 1.0  # every viewed cell certain of label 0: label 1 has p = 0
    counts = np.ones(shape, int)
    counts[:, -1] = 0  # the last column unviewed
    totals[:, -1] = 0.0
    return Accumulation(totals, counts, totals.sum(-1), GridGeometry(shape, 0.1, (0, 0)))


def test_a_label_of_probability_zero_costs_the_floor():
    energy = build_energy(accumulation(), None)
    assert energy.unary[0, 0, 1] == pytest.approx(-np.log(1e-6))  # about 13.8
    assert energy.unary[0, 0, 0] == pytest.approx(0.0)


def test_uniform_unviewed_cells_join_only_where_the_map_is_free():
    occupancy = np.zeros((3, 4))
    occupancy[0, -1] = -1.0  # unknown
    occupancy[1, -1] = 1.0  # occupied
    grid = OccupancyMap(occupancy, 0.1)
    energy = build_energy(accumulation(), grid, unviewed="uniform")
    np.testing.assert_array_equal(energy.active[:, -1], [False, False, True])
    assert energy.active[:, :-1].all()
    assert not build_energy(accumulation(), grid).active[:, -1].any()  # "exclude"


def test_alpha_expansion_starts_from_the_labels_given_or_the_data_term():
    energy = build_energy(accumulation(), None)
    start = alpha_expansion(energy, max_cycles=0)
    np.testing.assert_array_equal(start.labels[:, :-1], 0)  # argmin of the data term
    assert start.initial_energy == pytest.approx(energy.energy(np.argmin(energy.unary, -1)))
    with pytest.raises(PlissInputError, match=r"values in \[0, 2\)"):
        alpha_expansion(energy, labels=np.full((3, 4), 2))


def test_scan_smoothing_ties_and_ends():
    # The weighted median of (5, 1, 5) under weights (1, 2, 1) is the centre's own 1.
    np.testing.assert_array_equal(smooth_ranges(np.array([5.0, 1.0, 5.0]), 1), [5, 1, 5])
    # At the scan's ends the window's weights are renormalised over the beams there.
    mean = smooth_ranges(np.arange(1.0, 6.0), 2, method="mean")
    assert mean[0] == pytest.approx(10 / 6) and mean[2] == pytest.approx(3.0)


def trapezium(points, **options):
    view = TrapeziumViewedArea(hfov=np.deg2rad(90), max_distance=6.0, max_height=2.5,
                               **options)
    return view.polygon(np.zeros(3), np.asarray(points, float))


def test_the_trapezium_far_side_is_the_farthest_feature_within_range():
    corners = trapezium([[2.0, 1.0, 1.0], [4.0, -1.0, 1.0]])
    assert corners[:, 0].min() == pytest.approx(2.0) and corners[:, 0].max() == pytest.approx(4.0)
    # A feature beyond the range sets the far side at the range itself.
    corners = trapezium([[2.0, 1.0, 1.0], [4.0, -1.0, 1.0], [9.0, 0.0, 1.0]])
    assert corners[:, 0].max() == pytest.approx(6.0)


def test_the_trapezium_thresholds_are_closed_at_their_values():
    # A feature exactly at the distance threshold counts; one exactly at the height does not.
    corners = trapezium([[2.0, 1.0, 1.0], [6.0, -1.0, 1.0]])
    assert corners[:, 0].max() == pytest.approx(6.0)
    assert trapezium([[2.0, 1.0, 1.0], [4.0, -1.0, 2.5]]) is None
    # Features all at one forward distance (a wall seen square on) span no area.
    assert trapezium([[3.0, 1.0, 1.0], [3.0, -1.0, 1.0]]) is None
    # Too few within range: a feature beyond it does not make up the count.
    assert trapezium([[2.0, 1.0, 1.0], [4.0, -1.0, 1.0], [9.0, 0.0, 1.0]],
                     min_features=3) is None


def test_a_ray_from_a_grid_line_starts_in_the_camera_s_own_cell():
    from pliss.maps.viewed_laser import raycast

    # Quarter-metre cells, so the camera's x lies exactly on a grid line.
    occupancy = np.zeros((10, 10))
    occupancy[5, 3] = 1.0  # the camera's own cell (its x on the cell's left edge) ...
    occupancy[5, 8] = 1.0  # ... and a wall 1.25 m ahead
    grid = OccupancyMap(occupancy, 0.25)
    ranges = raycast(grid, np.array([0.75, 1.375]), np.array([0.0, np.pi]), 4.0)
    # Its own cell never blocks: ahead the wall, behind the grid's edge.
    assert ranges == pytest.approx([1.25, 0.75])


@pytest.mark.parametrize("walls", [False, True])
def test_the_crf_on_the_active_cells_box_is_the_crf_on_the_whole_map(walls):
    """A map the robot explored a corner of: the energy built on the active cells' bounding
    box has the same minimum, found by the same moves, as on the whole grid."""
    rng = np.random.default_rng(3)
    shape, box = (60, 70), (slice(12, 31), slice(8, 40))
    totals = np.zeros((*shape, 3))
    totals[box] = rng.gamma(0.5, 1.0, (19, 32, 3))
    counts = np.zeros(shape, int)
    counts[box] = 1
    counts[box][rng.random((19, 32)) < 0.2] = 0  # holes: unviewed inside the box too
    totals[counts == 0] = 0.0
    acc = Accumulation(totals, counts, totals.sum(-1), GridGeometry(shape, 0.1, (0, 0)))
    occupancy = np.zeros(shape)
    occupancy[20, 8:25] = 1.0  # a wall across the explored part
    grid = OccupancyMap(occupancy, 0.1) if walls else None
    whole = build_energy(acc, grid, smoothness=1.5)
    cropped = build_energy(acc, grid, smoothness=1.5, crop=True)
    assert whole.window is None and cropped.window == (slice(12, 31), slice(8, 40))
    assert cropped.unary.shape == (19, 32, 3)
    full, part = alpha_expansion(whole), alpha_expansion(cropped)
    assert part.energy == pytest.approx(full.energy, rel=1e-12)
    assert part.initial_energy == pytest.approx(full.initial_energy, rel=1e-12)
    pasted = np.full(shape, -1)
    pasted[cropped.window] = part.labels
    np.testing.assert_array_equal(pasted, full.labels)
    assert (full.labels[counts > 0] >= 0).all() and part.n_cycles == full.n_cycles
    # Evidence held over its window alone (as GridAccumulator holds it) builds the same.
    held = Accumulation(totals[box], counts[box], totals[box].sum(-1), acc.geometry, box)
    again = build_energy(held, grid, smoothness=1.5, crop=True)
    for name in ("unary", "right_weights", "down_weights", "active"):
        np.testing.assert_array_equal(getattr(again, name), getattr(cropped, name))
    assert again.window == cropped.window


def test_the_map_figure_draws_the_viewed_part_of_a_large_map():
    from pliss.maps.outputs import _drawn_window

    viewed = np.zeros((4000, 4000), bool)
    viewed[1000:1200, 2000:2400] = True  # a home in a gmapping-sized grid
    rows, cols = _drawn_window(viewed)
    assert (rows, cols) == (slice(980, 1220), slice(1980, 2420))  # 5 % of 400 cells around
    assert _drawn_window(np.zeros((30, 40), bool)) == (slice(0, 30), slice(0, 40))
    edge = np.zeros((50, 50), bool)
    edge[0:10, 45:50] = True
    assert _drawn_window(edge) == (slice(0, 11), slice(44, 50))  # clipped to the map
