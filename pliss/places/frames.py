"""Labeled training frames: histogram validation, the labels no model is trained for, and runs.

A run is a stretch of consecutive frames of one label (and one group, e.g. the Sequence the
frames come from): one visit of a room, the frames of which share a view.
"""

from __future__ import annotations

import numpy as np

from pliss._validation import check_array
from pliss.errors import PlissInputError

TRANSITION = "transition"  # frames between places (doorways); no model is trained for it
EXCLUDED_LABELS = (TRANSITION, "")


def check_histograms(
    histograms, name: str = "histograms", dim: int | None = None, source: str | None = None
) -> np.ndarray:
    """Validate ``(T, D)`` non-negative whole-number histograms; returns int64."""
    histograms = check_array(
        histograms, name, ndim=2, nonnegative=True, integral=True, source=source
    )
    if dim is not None and histograms.shape[1] != dim:
        raise PlissInputError(
            f"{name}: expected histograms of {dim} bins (the place models' width), got "
            f"{histograms.shape[1]}",
            source=source,
        )
    return histograms.astype(np.int64)


def run_starts(labels: np.ndarray, groups=None) -> np.ndarray:
    """Where runs of consecutive frames of one label (and one group) start, and the end:
    ``(R + 1,)`` indices, run ``r`` is ``[starts[r], starts[r + 1])``."""
    change = labels[1:] != labels[:-1]
    if groups is not None:
        groups = np.asarray(groups)
        if groups.shape != labels.shape:
            raise PlissInputError(f"groups: expected {labels.shape[0]} values (one per "
                                  f"histogram), got {groups.shape[0] if groups.ndim else 0}")
        change |= groups[1:] != groups[:-1]
    return np.flatnonzero(np.r_[True, change, True])
