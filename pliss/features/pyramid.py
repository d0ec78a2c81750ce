"""Spatial-pyramid histograms of visual words (Lazebnik et al. 2006, as PLISS uses them).

``levels`` V is the index of the finest level: level 0 is the whole image (K bins), level l is a
``2^l x 2^l`` grid of cells. Only the finest level is modelled, so the histogram PLISS consumes has
``4^V K`` bins: cells in row-major order (top row first, left to right), each cell's K bins
contiguous. Coarser levels are sums of 2x2 blocks of finer cells (:func:`pyramid_levels`).

The paper's "two-level pyramid" is read as levels 0 and 1, V = 1 (the default everywhere):
1,024 bins at 256 words. Read as V = 2 it would be 4,096; its text counts levels from V = 0,
so two levels end at V = 1.

A feature belongs to the cell holding its centre. Positions are continuous pixel coordinates: the
pixel with integer index ``(r, c)`` covers ``[r, r + 1) x [c, c + 1)``, so its centre is
``(r + 0.5, c + 0.5)``; along an axis of length L, a centre ``y`` falls in cell
``floor(y * 2^V / L)``.
"""

from __future__ import annotations

import functools
import itertools

import cv2
import numpy as np

from pliss.errors import PlissInputError

MAX_LEVELS = 5  # 4^5 = 1024 cells; the paper never needed more than 3


def check_levels(levels) -> int:
    """Return ``levels`` as an int in ``[0, MAX_LEVELS]`` or raise naming the argument."""
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)):
        raise PlissInputError(f"levels (--levels): expected an integer, got {levels!r}")
    if not 0 <= levels <= MAX_LEVELS:
        raise PlissInputError(f"levels (--levels): expected 0 <= levels <= {MAX_LEVELS}, got "
                              f"{levels}")
    return int(levels)


def pyramid_dimension(levels: int, n_words: int) -> int:
    """Length ``4^V K`` of the finest-level histogram."""
    return 4 ** check_levels(levels) * int(n_words)


def cell_coordinate(centres: np.ndarray, length: int, levels: int) -> np.ndarray:
    """Cell index ``(N,)`` along one axis of the finest grid for continuous ``centres`` (pixels)."""
    n = 2**levels
    return np.clip(np.floor(np.asarray(centres) * (n / length)).astype(np.intp), 0, n - 1)


def point_histogram(
    words: np.ndarray, rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int], *,
    levels: int, n_words: int,
) -> np.ndarray:
    """Finest-level histogram of words at scattered positions.

    Parameters
    ----------
    words : (N,) int
        Word index of each feature, in ``[0, n_words)``.
    rows, cols : (N,) float
        Feature centres in continuous pixel coordinates.
    shape : (H, W)
        Image size in pixels.

    Returns
    -------
    (4^V K,) int64
    """
    n = 2**levels
    cells = cell_coordinate(rows, shape[0], levels) * n + cell_coordinate(cols, shape[1], levels)
    return np.bincount(cells * n_words + words, minlength=n * n * n_words).astype(np.int64)


@functools.lru_cache(maxsize=64)
def _cell_bounds(count: int, offset: int, length: int, levels: int) -> tuple[int, ...]:
    """``(2^V + 1,)`` boundaries splitting ``count`` map rows (pixel ``offset`` onwards) by cell."""
    cells = cell_coordinate(np.arange(count) + offset + 0.5, length, levels)
    return tuple(int(b) for b in np.searchsorted(cells, np.arange(2**levels + 1)))


def grid_histogram(
    word_map: np.ndarray, *, offset: int, shape: tuple[int, int], levels: int, n_words: int
) -> np.ndarray:
    """Finest-level histogram of a dense word map (one word per pixel).

    Parameters
    ----------
    word_map : (h, w) int
        Words of the pixels ``[offset, offset + h) x [offset, offset + w)`` of the image (a border
        of ``offset`` pixels has no feature, as in the census transform).
    offset : int
        Pixels skipped on every side.
    shape : (H, W)
        Size of the whole image.

    Returns
    -------
    (4^V K,) int64
    """
    row_bounds = _cell_bounds(word_map.shape[0], offset, shape[0], levels)
    col_bounds = _cell_bounds(word_map.shape[1], offset, shape[1], levels)
    # calcHist is exact below 2^24 counts per bin and three times faster than bincount on a view.
    use_calchist = word_map.dtype == np.uint8 and word_map.size < 2**24
    parts = []
    for r0, r1 in itertools.pairwise(row_bounds):
        for c0, c1 in itertools.pairwise(col_bounds):
            cell = word_map[r0:r1, c0:c1]
            if cell.size == 0:
                parts.append(np.zeros(n_words, np.int64))
            elif use_calchist:
                counts = cv2.calcHist([cell], [0], None, [n_words], [0, n_words])
                parts.append(counts.ravel().astype(np.int64))
            else:
                parts.append(np.bincount(cell.ravel(), minlength=n_words).astype(np.int64))
    return np.concatenate(parts)


def pyramid_levels(histogram: np.ndarray, *, levels: int, n_words: int) -> tuple[np.ndarray, ...]:
    """Every level of the pyramid from its finest level.

    Parameters
    ----------
    histogram : (4^V K,) int
        Finest-level histogram as the extractors return it.
    levels : int
        ``V``, the finest level (level ``V`` has ``4^V`` cells).
    n_words : int
        ``K``, the words of a cell's histogram.

    Returns
    -------
    tuple of arrays
        Element ``l`` has shape ``(2^l, 2^l, K)``: level ``l``'s cell histograms, each the sum of
        the 2x2 block of level ``l + 1`` cells it covers.
    """
    levels = check_levels(levels)
    histogram = np.asarray(histogram)
    if histogram.shape != (4**levels * n_words,):
        raise PlissInputError(
            f"histogram: expected shape ({4**levels * n_words},) for levels={levels} and "
            f"{n_words} words, got {histogram.shape}"
        )
    n = 2**levels
    finest = histogram.reshape(n, n, n_words)
    out = [finest]
    while out[-1].shape[0] > 1:
        fine = out[-1]
        half = fine.shape[0] // 2
        out.append(fine.reshape(half, 2, half, 2, n_words).sum(axis=(1, 3)))
    return tuple(reversed(out))


def concatenated_pyramid(histogram: np.ndarray, *, levels: int, n_words: int) -> np.ndarray:
    """All levels flattened and concatenated, coarsest first: ``(sum_l 4^l K,)`` int64."""
    return np.concatenate(
        [level.ravel() for level in pyramid_levels(histogram, levels=levels, n_words=n_words)]
    ).astype(np.int64)
