"""Accumulate per-frame label distributions over the cells each frame viewed.

A cell wholly inside the viewed polygon gets the frame's distribution; a boundary cell gets
it times the exact fraction of the cell inside (Sec. IV, Fig. 5). Per-cell view counts are
kept beside the sums.

With a ``range_power`` p > 0 (an extension; 0, the paper's, by default) a cell whose centre
lies r metres from the camera is weighted by ``min(1, (1 m / r)^p)`` besides: the share of
the image a surface takes falls with its distance (its solid angle as ``1 / r^2``, p = 2), so
a frame says less about what it sees far off, such as a room seen through its door from the
corridor, than about the place it is in. A cell's probabilities are normalised by its summed
weights, so only the weights' ratios count: a cell only ever seen from afar keeps a confident
distribution, outweighed wherever nearer frames saw it too. ``range_power`` is at most
:data:`MAX_RANGE_POWER`, so no weight of a cell within reach underflows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.maps.coverage import polygon_coverage
from pliss.validation import check_array, check_positive

SUM_TOLERANCE = 1e-6
MAX_RANGE_POWER = 8.0  # 1000 m ** -8 = 1e-24: a weight never underflows to 0


def check_distributions(distributions: np.ndarray, *, source: str = "distributions") -> np.ndarray:
    """Check ``(T, L)`` per-frame distributions: non-negative rows summing to 1 (1e-6)."""
    distributions = check_array(distributions, "distributions", ndim=2, nonnegative=True)
    sums = distributions.sum(axis=1)
    bad = np.abs(sums - 1.0) > SUM_TOLERANCE
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise PlissInputError(
            f"frame {k}: label distribution sums to {float(sums[k]):.9g}, expected 1 "
            f"(tolerance {SUM_TOLERANCE}; {int(bad.sum())} frame(s) off)",
            source=source,
        )
    return distributions


WHOLE = (slice(None), slice(None))
GROWTH = 0.5  # a window that must grow grows by half its size besides, so copies stay few
MIN_GROWTH = 16  # cells


@dataclass(frozen=True)
class Accumulation:
    """Label evidence per grid cell, held over the bounding box of the viewed cells.

    A robot's map is often mostly unknown space (a gmapping grid of 4,000 x 4,000 cells
    around a home), so the sums cover only ``window``, the rows and columns of the grid
    frames viewed; every cell outside it is unviewed. :attr:`viewed`, :meth:`labels` and
    :meth:`probabilities` read the whole grid.

    Attributes
    ----------
    totals : (h, w, L) float
        Sum over frames of covered fraction (times the range weight) times the frame's label
        distribution, for the cells of ``window``.
    view_counts : (h, w) int
        Number of frames whose viewed area touched each cell of ``window``.
    coverage : (h, w) float
        Sum over frames of the covered fraction, times the range weight with a
        ``range_power`` (``totals.sum(-1)``).
    geometry : GridGeometry
        Where the grid lies (the input map's), ``(H, W)`` cells.
    window : (slice, slice)
        Rows and columns of the grid the arrays hold (``start`` and ``stop`` both set);
        the whole grid when not given.
    """

    totals: np.ndarray
    view_counts: np.ndarray
    coverage: np.ndarray
    geometry: GridGeometry
    window: tuple[slice, slice] = WHOLE

    def __post_init__(self):
        rows, cols = window_spans(self.window, self.geometry.shape)
        object.__setattr__(self, "window", (slice(*rows), slice(*cols)))
        shape = (rows[1] - rows[0], cols[1] - cols[0])
        if self.view_counts.shape != shape or self.coverage.shape != shape \
                or self.totals.shape[:2] != shape:
            raise PlissInputError(
                f"Accumulation: expected totals, view_counts and coverage over the window "
                f"{shape}, got {self.totals.shape[:2]}, {self.view_counts.shape} and "
                f"{self.coverage.shape}")

    @property
    def viewed(self) -> np.ndarray:
        """``(H, W)`` bool: cells some frame viewed."""
        return self.on_grid(self.view_counts > 0, False)

    def on_grid(self, values: np.ndarray, fill) -> np.ndarray:
        """``values`` ``(h, w, ...)`` over :attr:`window` placed on the whole grid
        ``(H, W, ...)``, ``fill`` elsewhere."""
        out = np.full(self.geometry.shape + values.shape[2:], fill, dtype=values.dtype)
        out[self.window] = values
        return out

    def probabilities(self, window: tuple[slice, slice] = WHOLE) -> np.ndarray:
        """``(H, W, L)`` normalised distributions (of the cells in ``window``, rows and
        columns of the grid); uniform where no frame viewed the cell."""
        (rows, cols), (held_rows, held_cols) = window_spans(window, self.geometry.shape), \
            window_spans(self.window, self.geometry.shape)
        n_labels = self.totals.shape[-1]
        out = np.full((rows[1] - rows[0], cols[1] - cols[0], n_labels), 1.0 / n_labels)
        low = (max(rows[0], held_rows[0]), max(cols[0], held_cols[0]))
        high = (min(rows[1], held_rows[1]), min(cols[1], held_cols[1]))
        if low[0] < high[0] and low[1] < high[1]:
            in_held = (slice(low[0] - held_rows[0], high[0] - held_rows[0]),
                       slice(low[1] - held_cols[0], high[1] - held_cols[0]))
            in_out = (slice(low[0] - rows[0], high[0] - rows[0]),
                      slice(low[1] - cols[0], high[1] - cols[0]))
            coverage = self.coverage[in_held]
            seen = coverage > 0
            out[in_out][seen] = self.totals[in_held][seen] / coverage[seen][:, None]
        return out

    def labels(self) -> np.ndarray:
        """``(H, W)`` int: most probable label per cell, -1 where unviewed."""
        labels = np.argmax(self.totals, axis=-1)
        labels[self.coverage <= 0] = -1
        return self.on_grid(labels, -1)


def window_spans(window: tuple[slice, slice], shape: tuple[int, int]
                 ) -> list[tuple[int, int]]:
    """``(start, stop)`` of a window's rows and of its columns on a grid of ``shape``."""
    spans = []
    for part, size in zip(window, shape, strict=True):
        start, stop, step = part.indices(size)
        if step != 1:
            raise ValueError(f"window: expected slices of step 1, got {part}")
        spans.append((start, max(start, stop)))
    return spans


class GridAccumulator:
    """Running sums for :class:`Accumulation`; add one frame at a time.

    The sums are kept over a window of the grid that grows to hold every cell a frame
    touched (by half its size besides, whenever it must), so memory follows the area viewed,
    not the map's size.

    Parameters
    ----------
    geometry : GridGeometry
        The label grid (usually the occupancy map's).
    n_labels : int
        Number of labels ``L``.
    range_power : float
        Weight of a cell r metres from the camera, ``min(1, r^-range_power)`` (0: every
        viewed cell alike, the paper's); needs the camera's position in :meth:`add`.
    """

    def __init__(self, geometry: GridGeometry, *, n_labels: int, range_power: float = 0.0):
        self.geometry = geometry
        self.n_labels = int(n_labels)
        self.range_power = check_positive(range_power, "range_power", strict=False)
        if self.range_power > MAX_RANGE_POWER:
            raise PlissInputError(f"range_power (--range-power): expected at most "
                                  f"{MAX_RANGE_POWER:g}, got {self.range_power:g}")
        self._corner = (0, 0)  # grid row and column of the held window's first cell
        self._totals = np.zeros((0, 0, self.n_labels))
        self._counts = np.zeros((0, 0), dtype=np.int64)
        self._coverage = np.zeros((0, 0))
        if self.range_power > 0:  # the cell centres' x by column and y by row, once
            xs, ys = geometry.cell_centers()
            self._centre_x, self._centre_y = xs[0], ys[:, 0]

    def add(self, polygon: np.ndarray, distribution: np.ndarray,
            camera: np.ndarray | None = None) -> int:
        """Add one frame's distribution ``(L,)`` over the polygon ``(N, 2)`` metres.

        ``camera`` ``(2,)`` metres, the camera's position, is needed with a ``range_power``.
        The distribution is trusted here (check a whole run with
        :func:`check_distributions`). Returns the number of cells touched.
        """
        cover = polygon_coverage(polygon, self.geometry)
        weights = cover.fractions
        if self.range_power > 0:
            if camera is None:
                raise PlissInputError("camera: a range_power needs the camera's position")
            camera = check_array(camera, "camera", ndim=1)
            if camera.shape != (2,):
                raise PlissInputError(f"camera: expected (x, y) metres, got shape {camera.shape}")
            weights = weights * self._range_weights(cover.rows, cover.cols, camera)
        if not cover.rows.size:
            return 0
        flat = self._flat(cover.rows, cover.cols)  # unique, so += is safe
        self._totals.reshape(-1, self.n_labels)[flat] += weights[:, None] * distribution
        self._counts.reshape(-1)[flat] += 1
        self._coverage.reshape(-1)[flat] += weights
        return int(flat.size)

    def _range_weights(self, rows, cols, camera) -> np.ndarray:
        ranges = np.hypot(self._centre_x[cols] - camera[0], self._centre_y[rows] - camera[1])
        return np.maximum(ranges, 1.0) ** -self.range_power  # 1 within a metre

    def add_cell(self, row: int, col: int, distribution: np.ndarray) -> None:
        """Add a distribution to one whole cell (the trajectory-only baseline)."""
        flat = self._flat(np.array([row]), np.array([col]))
        self._totals.reshape(-1, self.n_labels)[flat] += distribution
        self._counts.reshape(-1)[flat] += 1
        self._coverage.reshape(-1)[flat] += 1.0

    def _flat(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Flat indices into the held arrays of grid cells ``rows, cols``, the window grown
        first to hold them."""
        (r0, c0), (h, w) = self._corner, self._counts.shape
        low, high = (int(rows.min()), int(cols.min())), (int(rows.max()) + 1, int(cols.max()) + 1)
        if min(low) < 0 or high[0] > self.geometry.shape[0] or high[1] > self.geometry.shape[1]:
            raise PlissInputError(f"cells rows {low[0]}..{high[0] - 1}, columns {low[1]}.."
                                  f"{high[1] - 1}: outside the grid {self.geometry.shape}")
        if h == 0 or low[0] < r0 or low[1] < c0 or high[0] > r0 + h or high[1] > c0 + w:
            self._grow(low, high)  # amortised: each growth adds half the window at least
            (r0, c0), (h, w) = self._corner, self._counts.shape
        return (rows - r0) * w + (cols - c0)

    def _grow(self, low: tuple[int, int], high: tuple[int, int]) -> None:
        """Grow the held window to hold rows and columns ``low`` to ``high`` (exclusive),
        on each side that must grow by half the window's size besides."""
        (r0, c0), (h, w) = self._corner, self._counts.shape
        start, stop = [], []
        for axis, size in enumerate(self.geometry.shape):
            first, length = (r0, c0)[axis], (h, w)[axis]
            margin = max(MIN_GROWTH, int(GROWTH * length))
            if length == 0:
                begin, end = low[axis] - MIN_GROWTH, high[axis] + MIN_GROWTH
            else:
                begin = first if low[axis] >= first else low[axis] - margin
                end = first + length if high[axis] <= first + length else high[axis] + margin
            start.append(max(0, begin))
            stop.append(min(size, end))
        shape = (stop[0] - start[0], stop[1] - start[1])
        old = (slice(r0 - start[0], r0 - start[0] + h), slice(c0 - start[1], c0 - start[1] + w))
        for name, extra in (("_totals", (self.n_labels,)), ("_counts", ()), ("_coverage", ())):
            held = getattr(self, name)
            grown = np.zeros(shape + extra, dtype=held.dtype)
            grown[old] = held
            setattr(self, name, grown)
        self._corner = (start[0], start[1])

    def result(self) -> Accumulation:
        """A snapshot of the sums, over the bounding box of the cells touched."""
        (r0, c0), touched = self._corner, self._counts > 0
        rows, cols = np.flatnonzero(touched.any(axis=1)), np.flatnonzero(touched.any(axis=0))
        if not rows.size:
            return Accumulation(np.zeros((0, 0, self.n_labels)), np.zeros((0, 0), np.int64),
                                np.zeros((0, 0)), self.geometry, (slice(0, 0), slice(0, 0)))
        mine = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
        return Accumulation(
            totals=self._totals[mine].copy(), view_counts=self._counts[mine].copy(),
            coverage=self._coverage[mine].copy(), geometry=self.geometry,
            window=(slice(r0 + int(rows[0]), r0 + int(rows[-1]) + 1),
                    slice(c0 + int(cols[0]), c0 + int(cols[-1]) + 1)),
        )
