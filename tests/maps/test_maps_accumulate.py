"""Accumulation held over the viewed cells: the same sums as the whole grid's, bounded memory."""

import tracemalloc

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.maps.accumulate import Accumulation, GridAccumulator
from pliss.maps.coverage import polygon_coverage


def star(centre, radius, rng, n=9):
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radii = radius * rng.uniform(0.3, 1.0, n)
    return np.asarray(centre) + np.c_[radii * np.cos(angles), radii * np.sin(angles)]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("range_power", [0.0, 2.0])
def test_sums_over_a_growing_window_are_the_whole_grid_s(seed, range_power):
    rng = np.random.default_rng(seed)
    geometry = GridGeometry((300, 400), 0.1, (-5.0, -3.0))
    accumulator = GridAccumulator(geometry, n_labels=4, range_power=range_power)
    totals, counts, coverage = np.zeros((300, 400, 4)), np.zeros((300, 400), int), np.zeros(
        (300, 400))
    xs, ys = geometry.cell_centers()
    # Polygons far apart and in no order grow the window up, down, left and right, some
    # reaching past the grid's edge; single cells too (the trajectory baseline's).
    for k in range(40):
        centre = rng.uniform((-6.0, -4.0), (36.0, 28.0))
        distribution = rng.dirichlet(np.ones(4))
        if k % 5 == 4:
            row, col = rng.integers(0, 300), rng.integers(0, 400)
            accumulator.add_cell(int(row), int(col), distribution)
            totals[row, col] += distribution
            counts[row, col] += 1
            coverage[row, col] += 1.0
            continue
        polygon = star(centre, rng.uniform(0.2, 4.0), rng)
        touched = accumulator.add(polygon, distribution, centre)
        cover = polygon_coverage(polygon, geometry)
        weights = cover.fractions * np.maximum(np.hypot(
            xs[cover.rows, cover.cols] - centre[0], ys[cover.rows, cover.cols] - centre[1]),
            1.0) ** -range_power
        assert touched == cover.rows.size
        totals[cover.rows, cover.cols] += weights[:, None] * distribution
        counts[cover.rows, cover.cols] += 1
        coverage[cover.rows, cover.cols] += weights
    result = accumulator.result()
    np.testing.assert_allclose(result.on_grid(result.totals, 0.0), totals, rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_array_equal(result.on_grid(result.view_counts, 0), counts)
    np.testing.assert_allclose(result.on_grid(result.coverage, 0.0), coverage, rtol=1e-12,
                               atol=1e-15)
    whole = Accumulation(totals, counts, coverage, geometry)
    np.testing.assert_array_equal(result.viewed, counts > 0)
    np.testing.assert_array_equal(result.labels(), whole.labels())
    np.testing.assert_allclose(result.probabilities(), whole.probabilities(), rtol=1e-12)
    rows, cols = result.window  # the touched cells' bounding box
    touched = np.argwhere(counts > 0)
    assert (rows.start, cols.start, rows.stop, cols.stop) == (*touched.min(0),
                                                            *(touched.max(0) + 1))
    # Any window of the grid, inside the held one, across its edge or outside it.
    for window in [(slice(0, 300), slice(0, 400)), (slice(rows.start + 3, rows.stop - 2),
                   slice(cols.start - 7, cols.start + 9)), (slice(0, 1), slice(399, 400)),
                   (slice(10, 10), slice(5, 50))]:
        np.testing.assert_allclose(result.probabilities(window),
                                   whole.probabilities()[window], rtol=1e-12)


def test_a_large_map_holds_only_what_frames_viewed():
    # A gmapping-sized grid, 4,000 x 4,000 cells, 32 labels, a home in one corner: the whole
    # grid's sums would take 16 M x 32 x 8 bytes = 4.1 GB.
    geometry = GridGeometry((4000, 4000), 0.05, (-100.0, -100.0))
    rng = np.random.default_rng(0)
    tracemalloc.start()
    try:
        accumulator = GridAccumulator(geometry, n_labels=32)
        for _ in range(200):
            accumulator.add(star(rng.uniform(0.0, 10.0, 2), 3.0, rng), np.full(32, 1 / 32))
        result = accumulator.result()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6  # the viewed 16 x 16 m at most, with the growth margins: 1.5 x 1.5
    assert result.totals.shape[:2] == (result.window[0].stop - result.window[0].start,
                                       result.window[1].stop - result.window[1].start)
    assert result.viewed.shape == (4000, 4000)
    assert result.probabilities((slice(0, 5), slice(0, 5))).shape == (5, 5, 32)


def test_nothing_viewed_is_an_empty_window_and_a_uniform_grid():
    geometry = GridGeometry((20, 30), 0.1, (0.0, 0.0))
    accumulator = GridAccumulator(geometry, n_labels=3)
    assert accumulator.add(np.array([[10.0, 10.0], [11.0, 10.0], [11.0, 11.0]]),
                           np.ones(3) / 3) == 0  # outside the grid
    result = accumulator.result()
    assert result.totals.shape == (0, 0, 3) and not result.viewed.any()
    assert (result.labels() == -1).all()
    np.testing.assert_allclose(result.probabilities(), np.full((20, 30, 3), 1 / 3))


def test_arrays_that_do_not_fit_their_window_are_refused():
    geometry = GridGeometry((20, 30), 0.1, (0.0, 0.0))
    with pytest.raises(PlissInputError, match=r"over the window \(2, 3\)"):
        Accumulation(np.zeros((2, 4, 3)), np.zeros((2, 4), int), np.zeros((2, 4)), geometry,
                     (slice(5, 7), slice(1, 4)))
    with pytest.raises(ValueError, match="step 1"):
        Accumulation(np.zeros((20, 30, 3)), np.zeros((20, 30), int), np.zeros((20, 30)),
                     geometry).probabilities((slice(0, 20, 2), slice(None)))


def test_a_cell_outside_the_grid_is_refused_not_wrapped_into_the_window():
    geometry = GridGeometry((20, 30), 0.1, (0.0, 0.0))
    accumulator = GridAccumulator(geometry, n_labels=2)
    accumulator.add_cell(5, 5, np.array([1.0, 0.0]))
    for row, col in ((-1, 5), (5, 30), (20, 0)):
        with pytest.raises(PlissInputError, match=r"outside the grid \(20, 30\)"):
            accumulator.add_cell(row, col, np.array([1.0, 0.0]))
    assert accumulator.result().view_counts.sum() == 1
