"""Rooms from the occupancy map, and a labeled map read by them (``pliss map --by-region``).

An extension, not in the map-labeling paper. The CRF's smoothness stops at walls but runs
through doors, so the view through a door paints the next room with this one's label, and a
room whose frames were labeled two ways keeps both. Read by regions, every room of the map
takes one label: the one most of its viewed cells have after the CRF, as ``--by-segments``
gives every frame of a segment one label.

The regions are the map's free space split where it narrows to a door (a distance-transform
room segmentation, as surveyed by Bormann et al., ICRA 2016): the cells farther than half a
door's width from every wall or unknown cell form the rooms' cores, each connected core a
region; the free cells between grow into the nearest core through free space, and the cells
outside it (walls, furniture, unknown) take the region of the nearest free cell that has one.
Cores smaller than ``min_area`` are noise (a gap between furniture) and are left to their
neighbours.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from pliss.errors import PlissInputError
from pliss.io.mapserver import OccupancyMap
from pliss.validation import check_positive

DEFAULT_DOOR_WIDTH = 1.0  # m: a region's core lies farther than half of it from every wall
DEFAULT_MIN_AREA = 0.25  # m^2: smaller cores are left to their neighbours


def map_regions(grid: OccupancyMap, *, door_width: float = DEFAULT_DOOR_WIDTH,
                min_area: float = DEFAULT_MIN_AREA) -> np.ndarray:
    """The map's rooms, split at openings narrower than ``door_width`` (module docstring).

    Parameters
    ----------
    grid : OccupancyMap
        The map (its free cells are the space the rooms divide).
    door_width : float
        Metres; an opening at most this wide separates two regions, a wider one joins them.
    min_area : float
        Square metres; a core smaller than this is not a region of its own.

    Returns
    -------
    (H, W) int
        Region of every cell, ``1 .. K``; 0 everywhere when no core is large enough (a map
        narrower than a door everywhere).
    """
    door_width = float(check_positive(door_width, "door_width"))
    min_area = float(check_positive(min_area, "min_area", strict=False))
    free = grid.free
    # The map's edge is a wall too: an opening against it measures as wide as it is.
    clearance = ndimage.distance_transform_edt(np.pad(free, 1))[1:-1, 1:-1] * grid.resolution
    cores, n = ndimage.label(clearance > door_width / 2, structure=np.ones((3, 3), bool))
    areas = np.bincount(cores.ravel(), minlength=n + 1) * grid.resolution**2
    keep = areas >= min_area
    keep[0] = False
    renumber = np.zeros(n + 1, np.int64)
    renumber[keep] = np.arange(1, keep.sum() + 1)
    regions = renumber[cores]
    if not keep.any():
        return regions
    regions = _grow(regions, free)
    # Every other cell (walls, furniture, unknown, unreached pockets): the nearest region.
    _, (rows, cols) = ndimage.distance_transform_edt(regions == 0, return_indices=True)
    return regions[rows, cols]


def _grow(regions: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``regions`` grown through the ``free`` cells a 4-neighbour layer at a time (a geodesic
    nearest core: a cell joins the core its free path reaches first, never one behind a
    wall; the higher region where two arrive at once). Only the newest layer's neighbours
    are visited, so a long corridor costs its cells, not its length times the map's."""
    h, w = regions.shape
    flat = regions.ravel().copy()
    open_cells = (free & (regions == 0)).ravel()
    best = np.zeros_like(flat)  # scratch: the highest region arriving at each cell
    layer = np.flatnonzero(flat > 0)
    while layer.size:
        row, col = np.divmod(layer, w)
        reached, labels = [], []
        for inside, offset in ((row > 0, -w), (row < h - 1, w), (col > 0, -1), (col < w - 1, 1)):
            source = layer[inside]
            target = source + offset
            ok = open_cells[target]
            reached.append(target[ok])
            labels.append(flat[source[ok]])
        reached, labels = np.concatenate(reached), np.concatenate(labels)
        np.maximum.at(best, reached, labels)
        layer = np.unique(reached)
        flat[layer] = best[layer]
        best[layer] = 0
        open_cells[layer] = False
    return flat.reshape(h, w)


def label_by_region(labels: np.ndarray, regions: np.ndarray, viewed: np.ndarray) -> np.ndarray:
    """``labels`` with each region's cells given the label most of its viewed cells have.

    Parameters
    ----------
    labels : (H, W) int
        A labeled map, ``-1`` where unlabeled.
    regions : (H, W) int
        :func:`map_regions` on the same cells; region 0 is left as it is.
    viewed : (H, W) bool
        The cells that vote (the viewed ones). Every labelled cell of a region takes its
        winner, unviewed ones too (``unviewed="uniform"`` labels them); ``-1`` stays.

    Returns
    -------
    (H, W) int
        A new array. A region none of whose viewed cells has a label is left as it is; ties
        go to the lower label index.
    """
    labels = np.asarray(labels)
    regions = np.asarray(regions)
    viewed = np.asarray(viewed, bool)
    if not labels.shape == regions.shape == viewed.shape or labels.ndim != 2:
        raise PlissInputError(
            f"labels, regions, viewed: expected three (H, W) grids of one shape, got "
            f"{labels.shape}, {regions.shape} and {viewed.shape}")
    out = labels.copy()
    counted = viewed & (labels >= 0) & (regions > 0)
    if not counted.any():
        return out
    n_labels, n_regions = int(labels.max()) + 1, int(regions.max()) + 1
    votes = np.bincount(regions[counted] * n_labels + labels[counted],
                        minlength=n_regions * n_labels).reshape(n_regions, n_labels)
    winner = np.where(votes.any(axis=1), votes.argmax(axis=1), -1)
    relabel = (labels >= 0) & (regions > 0) & (winner[regions] >= 0)
    out[relabel] = winner[regions[relabel]]
    return out
