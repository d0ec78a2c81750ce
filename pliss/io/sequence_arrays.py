"""Checks of a Sequence's array files (``features.npz``, ``label_grid.npz``, ``viewed.npz``).

Each function takes the arrays :func:`pliss.io.npz.load_npz` read and returns them checked
against the layout ``docs/dataset-format.md`` gives, or raises
:class:`~pliss.errors.PlissInputError` naming the file, the array and what was wrong: an index
out of range or a row count that disagrees with the Sequence would otherwise fail far from the
file (an ``IndexError`` in the map's projection, a broadcast error in the oracle labels).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_array, check_label_names


def _integers(value, name: str, path: Path, ndim: int) -> np.ndarray:
    array = np.asarray(value)
    if array.ndim != ndim or not (np.issubdtype(array.dtype, np.integer) or array.size == 0):
        raise PlissInputError(f"{name}: expected {ndim}-D integers, got {array.ndim}-D "
                              f"{array.dtype}", source=str(path))
    return array.astype(np.int64, copy=False)


def check_features(points, indptr, indices, n_frames: int, path: Path):
    """``features.npz``: ``points (P, 3)`` metres, CSR ``indptr (T + 1,)``, ``indices (nnz,)``.

    Returns
    -------
    points, indptr, indices : ndarray
        Float and int64 arrays; frame ``t`` sees ``points[indices[indptr[t]:indptr[t + 1]]]``.
    """
    points = check_array(points, "points", ndim=2, source=str(path))
    if points.shape[1] != 3:
        raise PlissInputError(f"points: expected shape (P, 3), got {points.shape}",
                              source=str(path))
    indptr = _integers(indptr, "visible_indptr", path, 1)
    indices = _integers(indices, "visible_indices", path, 1)
    if indptr.size != n_frames + 1:
        raise PlissInputError(f"visible_indptr: expected {n_frames + 1} entries (n_frames + 1), "
                              f"got {indptr.size}", source=str(path))
    steps = np.diff(indptr)
    if indptr[0] != 0 or indptr[-1] != indices.size or (steps < 0).any():
        where = int(np.argmax(steps < 0)) if (steps < 0).any() else None
        raise PlissInputError(
            f"visible_indptr: expected 0 first, never decreasing, {indices.size} (the number of "
            f"visible_indices) last; got {indptr[0]} first, {indptr[-1]} last"
            + ("" if where is None else f", decreasing after frame {where}"), source=str(path))
    outside = (indices < 0) | (indices >= len(points))
    if outside.any():
        k = int(np.argmax(outside))
        raise PlissInputError(f"visible_indices: expected point indices in [0, {len(points)}), "
                              f"got {indices[k]} at entry {k}", source=str(path))
    return points, indptr, indices


def check_label_grid(labels, names, resolution, origin, path: Path, *, name: str = "labels"):
    """``label_grid.npz`` (and a map's ``labels.npz``): ``labels (H, W)`` int into ``names`` (-1
    outside rooms, or unlabeled), the grid's ``resolution`` (m) and ``origin`` (its lower-left
    corner, m); ``name`` is the labels' array, for messages.

    Returns
    -------
    labels : (H, W) int64
    names : tuple of str
    resolution : float
    origin : (float, float)
    """
    labels = _integers(labels, name, path, 2)
    names = check_label_names(
        (n.decode() if isinstance(n, bytes) else str(n) for n in np.atleast_1d(names)),
        "names", source=str(path))
    bad = (labels < -1) | (labels >= len(names))
    if bad.any():
        i, j = np.argwhere(bad)[0].tolist()
        raise PlissInputError(f"{name}: expected -1 or an index into the {len(names)} names, got "
                              f"{labels[i, j]} at cell ({i}, {j})", source=str(path))
    resolution = check_array(resolution, "resolution", ndim=0, source=str(path))
    if not resolution > 0:
        raise PlissInputError(f"resolution: expected metres > 0, got {float(resolution)}",
                              source=str(path))
    origin = check_array(origin, "origin", ndim=1, source=str(path))
    if origin.size < 2:
        raise PlissInputError(f"origin: expected [x, y] metres, got {origin.tolist()}",
                              source=str(path))
    return labels, names, float(resolution), (float(origin[0]), float(origin[1]))


def check_viewed(fractions, room_ids, n_frames: int, path: Path):
    """``viewed.npz``: ``fractions (T, R)`` in [0, 1], each frame's share of pixels showing
    each room of ``room_ids (R,)``.

    Returns
    -------
    fractions : (T, R) float
    room_ids : (R,) int64
    """
    room_ids = _integers(room_ids, "room_ids", path, 1)
    rooms, counts = np.unique(room_ids, return_counts=True)
    if (counts > 1).any():
        raise PlissInputError(f"room_ids: expected each room once, got {rooms[counts > 1][0]} "
                              f"{'twice' if counts.max() == 2 else 'more than once'}",
                              source=str(path))
    fractions = check_array(fractions, "fractions", ndim=2, nonnegative=True, source=str(path))
    if fractions.shape != (n_frames, room_ids.size):
        raise PlissInputError(f"fractions: expected shape ({n_frames}, {room_ids.size}) "
                              f"(n_frames, room_ids), got {fractions.shape}", source=str(path))
    above = fractions.sum(axis=1) > 1.0 + 1e-6
    if above.any():
        raise PlissInputError(f"fractions: expected each frame's shares to sum to at most 1, got "
                              f"{fractions[above][0].sum():.6g} at frame {int(np.argmax(above))}",
                              source=str(path))
    return fractions, room_ids
