"""The map CRF on the 4-neighbour grid (Sec. V): energy, label-adjacency costs, wall weights.

``E(L) = sum_s D_s(l_s) + sum_(s,t) w_st * V(l_s, l_t)`` with the data term
``D_s(l) = -log p_s(l)`` of the cell's normalised accumulated distribution and ``V`` the
smoothness weight times a label-adjacency cost matrix. ``w_st`` is 0 across a wall (an
occupied cell of the occupancy map on the segment between the two cells' centres) and 1
elsewhere, so labels never smooth through walls. On a label grid coarser than the map the
walls are read on the map's own cells: a label cell a wall passes through still smooths with
the cells on its side (it had no edges at all, 15-24 % of the viewed cells of the homes at
20 cm).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import OccupancyMap
from pliss.io.text import csv_text
from pliss.maps.accumulate import Accumulation, window_spans
from pliss.maps.grid import coarsen_geometry, coarsen_map
from pliss.validation import check_array, check_choice, check_positive

UNVIEWED = ("exclude", "uniform")
PROBABILITY_FLOOR = 1e-6  # caps the data term at -log(1e-6) ≈ 13.8
MAX_PAIRWISE_COST = 1e6
"""Largest smoothness times adjacency cost: far past every data term, short of the costs that
overflow to inf in the cut (``--smoothness 1e308`` kept PyMaxflow's native loop running)."""


def check_adjacency(matrix, n_labels: int, *, source: str | None = None) -> np.ndarray:
    """Validate a label-adjacency cost matrix ``(L, L)`` and return it as float.

    It must be square of size ``n_labels``, finite, non-negative and symmetric, and a
    different-label cost may never be below either same-label cost (``V[a, b] >= V[a, a]``).

    Parameters
    ----------
    matrix : (L, L) array_like
        ``V[a, b]``, the cost of neighbouring cells labeled ``a`` and ``b``.
    n_labels : int
        The map's labels L.
    source : str, optional
        The file the matrix came from, named in errors.

    Returns
    -------
    (L, L) float

    Raises
    ------
    PlissInputError
        Naming the first entry (or the shape) that breaks a rule.
    """
    matrix = check_array(matrix, "adjacency", ndim=2, nonnegative=True, source=source)
    if matrix.shape != (n_labels, n_labels):
        raise PlissInputError(
            f"adjacency: expected a {n_labels}x{n_labels} matrix (one row and column per "
            f"label), got shape {matrix.shape}",
            source=source,
        )
    if not np.allclose(matrix, matrix.T, rtol=0, atol=1e-12):
        a, b = np.argwhere(~np.isclose(matrix, matrix.T, rtol=0, atol=1e-12))[0]
        raise PlissInputError(
            f"adjacency: expected a symmetric matrix, got [{a}, {b}] = {matrix[a, b]} but "
            f"[{b}, {a}] = {matrix[b, a]}",
            source=source,
        )
    diagonal = np.diag(matrix)
    below = matrix < np.maximum(diagonal[:, None], diagonal[None, :])
    np.fill_diagonal(below, False)
    if below.any():
        a, b = np.argwhere(below)[0]
        raise PlissInputError(
            f"adjacency: a different-label cost may not be below a same-label cost, got "
            f"[{a}, {b}] = {matrix[a, b]} < max([{a}, {a}], [{b}, {b}]) = "
            f"{max(diagonal[a], diagonal[b])}",
            source=source,
        )
    return matrix


def potts(n_labels: int) -> np.ndarray:
    """The Potts adjacency matrix ``(L, L)``: 0 on the diagonal, 1 elsewhere."""
    return 1.0 - np.eye(int(n_labels))


def read_adjacency(path: str | os.PathLike, label_names: tuple[str, ...]) -> np.ndarray:
    """Read an adjacency matrix from CSV and order it as ``label_names``.

    The CSV has a header row ``,name_1,...,name_L`` and one row per label starting with its
    name; rows and columns may come in any order, but every label must appear exactly once.
    """
    path = Path(path)
    try:
        rows = [r for r in csv.reader(csv_text(path)) if r]
    except csv.Error as exc:
        raise PlissInputError(f"not a CSV file ({exc})", source=str(path)) from None
    if not rows:
        raise PlissInputError("empty file; expected a header row of label names", source=str(path))
    header = [name.strip() for name in rows[0][1:]]
    row_names = [r[0].strip() for r in rows[1:]]
    for kind, names in (("column", header), ("row", row_names)):
        if sorted(names) != sorted(label_names):
            raise PlissInputError(
                f"expected one {kind} per label {list(label_names)}, got {names}", source=str(path)
            )
    values = np.empty((len(row_names), len(header)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header) + 1:
            raise PlissInputError(f"row {row[0].strip()!r}: expected {len(header)} values (one "
                                  f"per column), got {len(row) - 1}", source=str(path))
        for j, (name, value) in enumerate(zip(header, row[1:], strict=True)):
            try:
                values[i, j] = float(value)
            except ValueError:
                raise PlissInputError(f"row {row[0].strip()!r}, column {name!r}: expected a "
                                      f"number, got {value!r}", source=str(path)) from None
    rows_order = [row_names.index(n) for n in label_names]
    cols_order = [header.index(n) for n in label_names]
    ordered = values[np.ix_(rows_order, cols_order)]
    return check_adjacency(ordered, len(label_names), source=str(path))


@dataclass(frozen=True)
class GridEnergy:
    """A pairwise energy on an ``(H, W)`` 4-neighbour grid.

    Attributes
    ----------
    unary : (H, W, L) float
        Data cost per cell and label (0 for inactive cells).
    label_cost : (L, L) float
        Pairwise cost between labels (smoothness weight times adjacency).
    right_weights : (H, W - 1) float
        Weight of the edge from cell ``(i, j)`` to ``(i, j + 1)``.
    down_weights : (H - 1, W) float
        Weight of the edge from cell ``(i, j)`` to ``(i + 1, j)``.
    active : (H, W) bool
        Cells that take part; inactive ones have no data term and no edges.
    window : (slice, slice) or None
        Where these ``H x W`` cells lie in the map's grid (rows, columns) when the energy
        was built on the active cells' bounding box alone (``build_energy(crop=True)``);
        None: the whole grid.
    """

    unary: np.ndarray
    label_cost: np.ndarray
    right_weights: np.ndarray
    down_weights: np.ndarray
    active: np.ndarray
    window: tuple[slice, slice] | None = None

    @property
    def n_labels(self) -> int:
        """Labels L of the unary costs ``(H, W, L)``."""
        return self.unary.shape[-1]

    def energy(self, labels: np.ndarray) -> float:
        """Total energy of ``labels`` ``(H, W)`` int (any value on inactive cells)."""
        labels = np.where(self.active, labels, 0)
        data = np.take_along_axis(self.unary, labels[..., None], axis=-1)[..., 0].sum()
        v = self.label_cost
        right = (self.right_weights * v[labels[:, :-1], labels[:, 1:]]).sum()
        down = (self.down_weights * v[labels[:-1, :], labels[1:, :]]).sum()
        return float(data + right + down)


def wall_weights(grid: OccupancyMap, factor: int = 1, window: tuple[slice, slice] | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Edge weights ``(H, W-1)`` and ``(H-1, W)`` of the label grid of ``factor x factor``
    blocks of ``grid``'s cells: 0 where an occupied map cell lies on the segment between two
    label cells' centres (along a stretch of it, not at an end), 1 elsewhere. Given a
    ``window`` (rows and columns of the label grid, step 1), the weights of the edges inside
    it alone, ``(h, w-1)`` and ``(h-1, w)``, read from its own blocks.

    Between horizontal neighbours the map cells looked at are the one or two rows the
    segment runs through (or along, for an even ``factor``), from the column the left centre
    lies in (or right of it, on a column line) to the column the right centre lies in (or
    left of it); and so for vertical ones. At ``factor`` 1 those are the two cells
    themselves, so an edge touching an occupied cell is cut. A map whose size is not a
    multiple of ``factor`` is padded with its last row and column, so the last label row's
    segments, in the padding, still meet the walls beside them.
    """
    h, w = coarsen_geometry(grid.geometry, factor).shape
    rows, cols = grid.occupied.shape
    occupied = np.pad(grid.occupied, ((0, h * factor - rows), (0, w * factor - cols)),
                      mode="edge")
    if window is not None:  # an edge's segment lies in its two cells' blocks
        (r0, r1), (c0, c1) = window_spans(window, (h, w))
        occupied = occupied[r0 * factor:r1 * factor, c0 * factor:c1 * factor]
        h, w = r1 - r0, c1 - c0
    lo, hi = (factor - 1) // 2, factor // 2  # the map cells holding a label cell's centre
    band = occupied.reshape(h, factor, w * factor)[:, lo : hi + 1].any(axis=1)  # (h, W)
    blocked = _crossed(band, factor, lo, hi)  # (h, w - 1)
    band = occupied.reshape(h * factor, w, factor)[:, :, lo : hi + 1].any(axis=2)  # (H, w)
    blocked_down = _crossed(band.T, factor, lo, hi).T  # (h - 1, w)
    return (~blocked).astype(float), (~blocked_down).astype(float)


def _crossed(band: np.ndarray, factor: int, lo: int, hi: int) -> np.ndarray:
    """``(n, m - 1)``: any of ``band``'s ``(n, m * factor)`` cells from label cell ``k``'s
    centre (column ``k * factor + hi``: on an even factor's column line, the cell right of
    it) to ``k + 1``'s (column ``(k + 1) * factor + lo``, the cell left of it)."""
    n, width = band.shape
    m = width // factor
    if m < 2:
        return np.zeros((n, 0), bool)
    counts = np.concatenate([np.zeros((n, 1), int), np.cumsum(band, axis=1)], axis=1)
    start = np.arange(m - 1) * factor + hi
    stop = np.arange(1, m) * factor + lo + 1
    return (counts[:, stop] - counts[:, start]) > 0


def build_energy(
    accumulation: Accumulation,
    grid: OccupancyMap | None,
    *,
    smoothness: float = 1.0,
    adjacency: np.ndarray | None = None,
    unviewed: str = "exclude",
    crop: bool = False,
) -> GridEnergy:
    """The map CRF's energy from accumulated evidence and the occupancy grid.

    Parameters
    ----------
    accumulation : Accumulation
        Per-cell label sums and view counts.
    grid : OccupancyMap or None
        Walls cut edges: the accumulation's grid, or the map it was coarsened from (whole
        multiples of its cells, same origin), whose own cells then place the walls
        (:func:`wall_weights`). None: no walls (visual-SLAM maps have none).
    smoothness : float
        Weight of the pairwise term, >= 0.
    adjacency : (L, L) float, optional
        Label-adjacency costs, validated by :func:`check_adjacency`; Potts when omitted.
    unviewed : {"exclude", "uniform"}
        ``"exclude"``: cells no frame viewed stay out of the CRF (label -1). ``"uniform"``:
        unviewed free cells join with a uniform data term and take their labels from their
        neighbours (unviewed occupied and unknown cells stay out).
    crop : bool
        Build it on the bounding box of the active cells alone (its ``window``): inactive
        cells have no data term and no edges, so the minimum is the same, and a large map
        the robot explored a corner of costs that corner (a map padded to 4,000 x 4,000
        cells had cost 2.5 minutes and 6.6 GB where its home costs seconds).

    Returns
    -------
    GridEnergy
    """
    check_choice(unviewed, "unviewed", UNVIEWED)
    smoothness = check_positive(smoothness, "smoothness", strict=False)
    n_labels = accumulation.totals.shape[-1]
    adjacency = potts(n_labels) if adjacency is None else check_adjacency(adjacency, n_labels)
    if smoothness * adjacency.max(initial=0.0) > MAX_PAIRWISE_COST:
        raise PlissInputError(
            f"smoothness (--smoothness) {smoothness:g} times the largest adjacency cost "
            f"{adjacency.max():g}: expected at most {MAX_PAIRWISE_COST:g} (a cell's data term "
            f"is at most {-np.log(PROBABILITY_FLOOR):.1f}; larger costs only overflow the cut)")
    shape = accumulation.geometry.shape
    viewed = accumulation.viewed
    if grid is None:
        active = viewed if unviewed == "exclude" else np.ones(shape, bool)
    else:
        factor = _coarsening(grid, accumulation)
        active = viewed if unviewed == "exclude" else viewed | coarsen_map(grid, factor).free
    window = bounding_window(active) if crop else None
    if window is not None:
        active = active[window]
    if grid is None:
        h, w = active.shape
        right, down = np.ones((h, w - 1)), np.ones((h - 1, w))
    else:  # the walls of the window alone: a large map's are most of the cost
        right, down = wall_weights(grid, factor, window)
    log_probabilities = np.log(np.maximum(
        accumulation.probabilities(window or (slice(None), slice(None))), PROBABILITY_FLOOR))
    unary = np.where(active[..., None], -log_probabilities, 0.0)
    right = right * active[:, :-1] * active[:, 1:]
    down = down * active[:-1, :] * active[1:, :]
    return GridEnergy(unary, smoothness * adjacency, right, down, active.copy(), window)


def bounding_window(cells: np.ndarray) -> tuple[slice, slice]:
    """Rows and columns of the smallest box holding every true cell of ``cells`` ``(H, W)``
    bool (the first cell alone when none is)."""
    rows, cols = np.flatnonzero(cells.any(axis=1)), np.flatnonzero(cells.any(axis=0))
    if not rows.size:
        return slice(0, 1), slice(0, 1)
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def _coarsening(grid: OccupancyMap, accumulation: Accumulation) -> int:
    """The factor that coarsens ``grid`` to the accumulation's grid, or an error."""
    target = accumulation.geometry
    factor = max(1, round(target.resolution / grid.resolution))
    coarse = coarsen_geometry(grid.geometry, factor)
    if (coarse.shape != target.shape  # 0.05 * 3 is 0.15000000000000002: compared to 1e-9
            or not np.isclose(coarse.resolution, target.resolution, rtol=1e-9, atol=0.0)
            or not np.allclose(coarse.origin, target.origin, rtol=0.0, atol=1e-9)):
        raise PlissInputError(
            f"grid: expected the accumulation's grid {target} or a map it coarsens (whole "
            f"multiples of its cells, same origin), got {grid.geometry}")
    return factor
