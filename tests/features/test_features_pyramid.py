import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.features.pyramid import (
    concatenated_pyramid,
    grid_histogram,
    point_histogram,
    pyramid_dimension,
    pyramid_levels,
)


def direct_level_histogram(words, rows, cols, shape, level, n_words):
    """Level ``level`` computed from the positions directly, without the finer levels."""
    n = 2**level
    out = np.zeros((n, n, n_words), np.int64)
    for w, r, c in zip(words, rows, cols, strict=True):
        i = min(int(r * n // shape[0]), n - 1)
        j = min(int(c * n // shape[1]), n - 1)
        out[i, j, w] += 1
    return out


@pytest.mark.parametrize("levels", [0, 1, 2, 3])
def test_coarser_levels_are_sums_and_totals_are_feature_counts(levels):
    rng = np.random.default_rng(levels)
    shape, n_words, n = (61, 83), 7, 500
    rows, cols = rng.random(n) * shape[0], rng.random(n) * shape[1]
    words = rng.integers(0, n_words, n)
    histogram = point_histogram(words, rows, cols, shape, levels=levels, n_words=n_words)
    assert histogram.dtype == np.int64
    assert histogram.shape == (pyramid_dimension(levels, n_words),) == (4**levels * n_words,)
    pyramid = pyramid_levels(histogram, levels=levels, n_words=n_words)
    assert len(pyramid) == levels + 1
    for level, cells in enumerate(pyramid):
        assert cells.shape == (2**level, 2**level, n_words)
        assert cells.sum() == n  # every level counts every feature once
        np.testing.assert_array_equal(
            cells, direct_level_histogram(words, rows, cols, shape, level, n_words)
        )
        if level < levels:  # each cell is the sum of its 2x2 children
            finer = pyramid[level + 1]
            np.testing.assert_array_equal(
                cells, finer[0::2, 0::2] + finer[0::2, 1::2] + finer[1::2, 0::2] + finer[1::2, 1::2]
            )
    np.testing.assert_array_equal(pyramid[0][0, 0], np.bincount(words, minlength=n_words))
    flat = concatenated_pyramid(histogram, levels=levels, n_words=n_words)
    assert flat.shape == (sum(4**lvl for lvl in range(levels + 1)) * n_words,)
    assert flat.sum() == n * (levels + 1)


def test_cells_are_row_major_with_contiguous_bins():
    # one feature in the bottom-left cell of a 2x2 grid: cell index 2
    histogram = point_histogram(np.array([3]), np.array([90.0]), np.array([10.0]), (100, 100),
                                levels=1, n_words=5)
    assert np.flatnonzero(histogram).tolist() == [2 * 5 + 3]


@pytest.mark.parametrize("offset", [0, 1, 2])
@pytest.mark.parametrize("levels", [0, 1, 2])
def test_grid_histogram_equals_point_histogram(offset, levels):
    rng = np.random.default_rng(10 + offset)
    shape = (37, 45)
    word_map = rng.integers(0, 9, (shape[0] - 2 * offset, shape[1] - 2 * offset))
    rows, cols = np.meshgrid(np.arange(word_map.shape[0]) + offset + 0.5,
                             np.arange(word_map.shape[1]) + offset + 0.5, indexing="ij")
    expected = point_histogram(word_map.ravel(), rows.ravel(), cols.ravel(), shape,
                               levels=levels, n_words=9)
    for dtype in (np.uint8, np.intp):  # the calcHist and the bincount paths
        got = grid_histogram(word_map.astype(dtype), offset=offset, shape=shape, levels=levels,
                             n_words=9)
        np.testing.assert_array_equal(got, expected)
        assert got.dtype == np.int64


def test_grid_histogram_with_more_cells_than_rows():
    histogram = grid_histogram(np.zeros((2, 2), np.uint8), offset=0, shape=(2, 2), levels=2,
                               n_words=3)
    assert histogram.sum() == 4 and histogram.shape == (16 * 3,)


def test_bad_levels_and_shapes_are_refused():
    with pytest.raises(PlissInputError, match="levels"):
        pyramid_dimension(-1, 4)
    with pytest.raises(PlissInputError, match="levels"):
        pyramid_dimension(1.5, 4)
    with pytest.raises(PlissInputError, match="expected shape"):
        pyramid_levels(np.zeros(10), levels=1, n_words=4)
