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


@dataclass(frozen=True)
class Accumulation:
    """Label evidence per grid cell.

    Attributes
    ----------
    totals : (H, W, L) float
        Sum over frames of covered fraction (times the range weight) times the frame's label
        distribution.
    view_counts : (H, W) int
        Number of frames whose viewed area touched the cell.
    coverage : (H, W) float
        Sum over frames of the covered fraction, times the range weight with a
        ``range_power`` (``totals.sum(-1)``).
    geometry : GridGeometry
        Where the grid lies (the input map's).
    """

    totals: np.ndarray
    view_counts: np.ndarray
    coverage: np.ndarray
    geometry: GridGeometry

    @property
    def viewed(self) -> np.ndarray:
        """``(H, W)`` bool: cells some frame viewed."""
        return self.view_counts > 0

    def probabilities(self, window: tuple[slice, slice] = (slice(None), slice(None))
                      ) -> np.ndarray:
        """``(H, W, L)`` normalised distributions (of the cells in ``window``, rows and
        columns); uniform where no frame viewed the cell."""
        totals, coverage = self.totals[window], self.coverage[window]
        out = np.full(totals.shape, 1.0 / totals.shape[-1])
        seen = coverage > 0
        out[seen] = totals[seen] / coverage[seen][:, None]
        return out

    def labels(self) -> np.ndarray:
        """``(H, W)`` int: most probable label per cell, -1 where unviewed."""
        out = np.argmax(self.totals, axis=-1)
        out[self.coverage <= 0] = -1
        return out


class GridAccumulator:
    """Running sums for :class:`Accumulation`; add one frame at a time.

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
        h, w = geometry.shape
        self.geometry = geometry
        self.n_labels = int(n_labels)
        self.range_power = check_positive(range_power, "range_power", strict=False)
        if self.range_power > MAX_RANGE_POWER:
            raise PlissInputError(f"range_power (--range-power): expected at most "
                                  f"{MAX_RANGE_POWER:g}, got {self.range_power:g}")
        self._totals = np.zeros((h * w, self.n_labels))
        self._counts = np.zeros(h * w, dtype=np.int64)
        self._coverage = np.zeros(h * w)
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
        flat = cover.rows * self.geometry.shape[1] + cover.cols  # unique, so += is safe
        weights = cover.fractions
        if self.range_power > 0:
            if camera is None:
                raise PlissInputError("camera: a range_power needs the camera's position")
            camera = check_array(camera, "camera", ndim=1)
            if camera.shape != (2,):
                raise PlissInputError(f"camera: expected (x, y) metres, got shape {camera.shape}")
            weights = weights * self._range_weights(cover.rows, cover.cols, camera)
        self._totals[flat] += weights[:, None] * distribution
        self._counts[flat] += 1
        self._coverage[flat] += weights
        return int(flat.size)

    def _range_weights(self, rows, cols, camera) -> np.ndarray:
        ranges = np.hypot(self._centre_x[cols] - camera[0], self._centre_y[rows] - camera[1])
        return np.maximum(ranges, 1.0) ** -self.range_power  # 1 within a metre

    def add_cell(self, row: int, col: int, distribution: np.ndarray) -> None:
        """Add a distribution to one whole cell (the trajectory-only baseline)."""
        flat = row * self.geometry.shape[1] + col
        self._totals[flat] += distribution
        self._counts[flat] += 1
        self._coverage[flat] += 1.0

    def result(self) -> Accumulation:
        """A snapshot of the sums."""
        h, w = self.geometry.shape
        return Accumulation(
            totals=self._totals.reshape(h, w, self.n_labels).copy(),
            view_counts=self._counts.reshape(h, w).copy(),
            coverage=self._coverage.reshape(h, w).copy(),
            geometry=self.geometry,
        )
