"""The trajectory-only baseline: label the robot's own cell, as earlier methods do.

It is what map labeling looks like without the viewed area: places the robot only looked
into stay unlabeled (Sec. II and Fig. 11 of the map-labeling paper). Scored over the viewed
cells it labels almost none; :func:`spread_to_nearest` draws the map a trajectory-only
method would, each viewed cell taking the label of the nearest cell the trajectory labeled,
so a room looked into takes the label of where the robot stood (Fig. 11's meeting rooms).
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.maps.accumulate import Accumulation, GridAccumulator, check_distributions
from pliss.maps.poses import check_inside
from pliss.validation import check_array


def trajectory_baseline(
    poses: np.ndarray, distributions: np.ndarray, geometry: GridGeometry
) -> Accumulation:
    """Accumulate each frame's distribution in the cell under the robot.

    Parameters
    ----------
    poses : (T, 3) float
        Robot ``[x m, y m, yaw rad]`` per frame, map frame.
    distributions : (T, L) float
        Per-frame label distributions (rows sum to 1).
    geometry : GridGeometry
        The label grid.

    Returns
    -------
    Accumulation
        Evidence only on the cells the trajectory passes through; frames without a pose
        (``nan``) add none.
    """
    poses = check_array(poses, "poses", ndim=2, finite=False)
    distributions = check_distributions(distributions)
    if len(poses) != len(distributions):
        raise PlissInputError(
            f"distributions: expected one row per pose ({len(poses)}), got {len(distributions)}"
        )
    posed = np.isfinite(poses).all(axis=1)  # a frame without a pose (nan) marks no cell
    poses, distributions = poses[posed], distributions[posed]
    check_inside(poses, geometry, frames=np.flatnonzero(posed))
    cells = geometry.world_to_cell(poses[:, :2])
    accumulator = GridAccumulator(geometry, n_labels=distributions.shape[1])
    for (row, col), distribution in zip(cells, distributions, strict=True):
        accumulator.add_cell(int(row), int(col), distribution)
    return accumulator.result()


def spread_to_nearest(labels: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Labels ``(H, W)`` int (``-1`` unlabeled) spread over ``cells`` ``(H, W)`` bool: each
    of them takes the label of the nearest labeled cell (Euclidean, in cells; ties by
    SciPy's distance transform). Cells outside ``cells`` keep their labels; all ``-1``
    when nothing is labeled."""
    from scipy.ndimage import distance_transform_edt

    labels = np.asarray(labels)
    labeled = labels >= 0
    if not labeled.any():
        return np.full(labels.shape, -1, dtype=labels.dtype)
    _, (rows, cols) = distance_transform_edt(~labeled, return_indices=True)
    return np.where(np.asarray(cells, bool), labels[rows, cols], labels)
