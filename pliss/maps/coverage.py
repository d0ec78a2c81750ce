"""Exact fraction of each grid cell that a polygon covers.

The polygon's area is the line integral ``-∮ y dx``. Cutting every edge where it crosses a
grid line leaves pieces that each lie in one cell; a piece in row ``r`` adds the area between
itself and the bottom of row ``r`` to its own cell and a full column strip to every cell below
it. Summed over a closed ring the strips below the polygon cancel, so only the rows of the
polygon's bounding box are touched. The result is exact up to rounding, costs time in
proportion to the number of grid-line crossings, and is fully vectorised.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.validation import check_array


@dataclass(frozen=True)
class Coverage:
    """Cells a polygon touches and the share of each it covers.

    Attributes
    ----------
    rows, cols : (K,) int
        Cell indices in map order (row 0 = lowest y), unique, inside the grid.
    fractions : (K,) float
        Covered share of each cell's area, in (0, 1].
    """

    rows: np.ndarray
    cols: np.ndarray
    fractions: np.ndarray

    @property
    def area_cells(self) -> float:
        """Covered area inside the grid, in cells (multiply by ``resolution**2`` for m²)."""
        return float(self.fractions.sum())


MIN_COVER = 1e-9
"""Smallest fraction of a cell that counts as covered: below it lies the round-off of the
exact area's sums (cells behind a viewed wall's surface had been counted as viewed at 1e-12,
and their number had moved with the map's origin)."""


def _split_points(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge ids and parameters ``t`` where edges ``a -> b`` (1-D coords) cross integers."""
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    first = np.floor(lo) + 1.0
    counts = np.maximum(np.ceil(hi) - first, 0).astype(np.int64)
    edge = np.repeat(np.arange(a.size), counts)
    if edge.size == 0:
        return edge, np.empty(0)
    offsets = np.arange(edge.size) - np.repeat(np.cumsum(counts) - counts, counts)
    value = first[edge] + offsets
    return edge, (value - a[edge]) / (b[edge] - a[edge])


def polygon_coverage(vertices: np.ndarray, geometry: GridGeometry) -> Coverage:
    """Exact covered fraction of every grid cell a simple polygon overlaps.

    Parameters
    ----------
    vertices : (N, 2) float
        Polygon ring in map-frame metres, either orientation, not closed (the first vertex is
        not repeated). ``N >= 3``. Parts outside the grid are ignored.
    geometry : GridGeometry
        The grid.

    Returns
    -------
    Coverage
        Touched cells and their fractions; empty when the polygon misses the grid or has no
        area.

    Examples
    --------
    >>> from pliss.io.mapserver import GridGeometry
    >>> g = GridGeometry((4, 4), 1.0, (0.0, 0.0))
    >>> c = polygon_coverage(np.array([[0.5, 0.5], [2.5, 0.5], [2.5, 1.0], [0.5, 1.0]]), g)
    >>> round(c.area_cells, 6)
    1.0
    """
    vertices = check_array(vertices, "vertices", ndim=2)
    if vertices.shape[0] < 3 or vertices.shape[1] != 2:
        raise PlissInputError(f"vertices: expected shape (N >= 3, 2), got {vertices.shape}")
    res = geometry.resolution
    u = (vertices[:, 0] - geometry.origin[0]) / res  # grid units: cell (i, j) is [j, j+1]x[i, i+1]
    v = (vertices[:, 1] - geometry.origin[1]) / res
    # Local window: the rows and columns of the bounding box. Its corner is taken out first,
    # so the sums' round-off is the polygon's size's, not its distance from the map's origin.
    r0, c0 = int(np.floor(v.min())), int(np.floor(u.min()))
    u, v = u - c0, v - r0
    signed = 0.5 * float(np.dot(u, np.roll(v, -1)) - np.dot(np.roll(u, -1), v))
    if signed == 0.0:
        return _empty()
    if signed < 0:  # make the ring counter-clockwise so covered area comes out positive
        u, v = u[::-1].copy(), v[::-1].copy()
    u0, v0 = u, v
    u1, v1 = np.roll(u, -1), np.roll(v, -1)
    edge_u, t_u = _split_points(u0, u1)
    edge_v, t_v = _split_points(v0, v1)
    n = u.size
    edges = np.concatenate([np.arange(n), np.arange(n), edge_u, edge_v])
    ts = np.concatenate([np.zeros(n), np.ones(n), t_u, t_v])
    order = np.lexsort((ts, edges))
    edges, ts = edges[order], ts[order]
    same = edges[1:] == edges[:-1]
    e, ta, tb = edges[:-1][same], ts[:-1][same], ts[1:][same]
    du_edge, dv_edge = u1 - u0, v1 - v0
    ua, ub = u0[e] + ta * du_edge[e], u0[e] + tb * du_edge[e]
    va, vb = v0[e] + ta * dv_edge[e], v0[e] + tb * dv_edge[e]
    du = ub - ua
    keep = du != 0.0  # vertical pieces add no area
    ua, ub, va, vb, du = ua[keep], ub[keep], va[keep], vb[keep], du[keep]
    col = np.floor(0.5 * (ua + ub)).astype(np.int64)
    row = np.floor(0.5 * (va + vb)).astype(np.int64)
    nr, nc = int(row.max()) + 1, int(col.max()) + 1
    flat = row * nc + col
    partial = np.bincount(flat, weights=-(0.5 * (va + vb) - row) * du, minlength=nr * nc)
    strip = np.bincount(flat, weights=-du, minlength=nr * nc).reshape(nr, nc)
    # A piece in row r covers the whole column below r: sum strips of the rows above.
    below = np.cumsum(strip[::-1], axis=0)[::-1]
    full = np.zeros((nr, nc))
    full[:-1] = below[1:]
    cover = partial.reshape(nr, nc) + full
    rows_local, cols_local = np.nonzero(cover > MIN_COVER)
    rows, cols = rows_local + r0, cols_local + c0
    h, w = geometry.shape
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    fractions = np.clip(cover[rows_local[inside], cols_local[inside]], 0.0, 1.0)
    return Coverage(rows[inside], cols[inside], fractions)


def _empty() -> Coverage:
    return Coverage(np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0))


def polygon_coverage_shapely(vertices: np.ndarray, geometry: GridGeometry) -> Coverage:
    """The same as :func:`polygon_coverage` through shapely's vectorised box intersection.

    Slower; kept as the reference the tests and the benchmark compare with.
    """
    import shapely

    vertices = check_array(vertices, "vertices", ndim=2)
    polygon = shapely.Polygon(vertices)
    res = geometry.resolution
    x_min, y_min, x_max, y_max = polygon.bounds
    h, w = geometry.shape
    j0 = max(int(np.floor((x_min - geometry.origin[0]) / res)), 0)
    j1 = min(int(np.floor((x_max - geometry.origin[0]) / res)), w - 1)
    i0 = max(int(np.floor((y_min - geometry.origin[1]) / res)), 0)
    i1 = min(int(np.floor((y_max - geometry.origin[1]) / res)), h - 1)
    if j1 < j0 or i1 < i0:
        return _empty()
    ii, jj = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    x0 = geometry.origin[0] + jj * res
    y0 = geometry.origin[1] + ii * res
    boxes = shapely.box(x0, y0, x0 + res, y0 + res)
    shapely.prepare(polygon)
    fractions = shapely.area(shapely.intersection(boxes, polygon)) / res**2
    keep = fractions > 1e-15
    return Coverage(ii[keep], jj[keep], np.clip(fractions[keep], 0.0, 1.0))
