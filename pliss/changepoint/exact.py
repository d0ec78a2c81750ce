"""Exact Bayesian online change-point detection (Adams and MacKay; PLISS section IV.A-C)."""

from __future__ import annotations

from typing import Any

import numpy as np

from pliss.changepoint.filter import RunLengthFilter
from pliss.changepoint.hazard import Hazard
from pliss.validation import check_positive, check_probability


class ExactBOCPD(RunLengthFilter):
    """The exact run-length posterior: O(t) time and memory at step ``t``.

    Parameters
    ----------
    model : ObservationModel
    hazard : Hazard
    prune_threshold : float, optional
        Drop hypotheses whose posterior probability falls below this (the MAP one is always
        kept). ``None`` (default) keeps every hypothesis: the posterior is exact.
    max_run_length : int, optional
        Keep at most this many of the most recent run lengths (truncation, as some peers do).
    record_threshold : float, optional
        See :class:`RunLengthFilter`.
    map_segmentation : bool
        See :class:`RunLengthFilter`.

    Examples
    --------
    >>> import numpy as np
    >>> from pliss.changepoint import ConstantHazard, GaussianModel
    >>> data = np.r_[np.zeros(30), np.full(30, 5.0)] + np.random.default_rng(0).normal(size=60)
    >>> bocpd = ExactBOCPD(GaussianModel(), ConstantHazard(100))
    >>> for x in data:
    ...     _ = bocpd.update(x)
    >>> bocpd.changepoints().tolist()
    [30]
    """

    def __init__(
        self,
        model: Any,
        hazard: Hazard,
        *,
        prune_threshold: float | None = None,
        max_run_length: int | None = None,
        record_threshold: float | None = None,
        map_segmentation: bool = True,
    ):
        super().__init__(
            model, hazard, record_threshold=record_threshold, map_segmentation=map_segmentation
        )
        self.prune_threshold = (
            None
            if prune_threshold is None
            else check_probability(prune_threshold, "prune_threshold")
        )
        self.max_run_length = (
            None
            if max_run_length is None
            else int(check_positive(max_run_length, "max_run_length", integer=True))
        )

    def _reduce(self, log_probs: np.ndarray):
        keep = np.ones(log_probs.shape[0], dtype=bool)
        if self.prune_threshold is not None:
            keep &= log_probs >= np.log(self.prune_threshold)
            keep[np.argmax(log_probs)] = True
        if self.max_run_length is not None and keep.shape[0] > self.max_run_length:
            keep[self.max_run_length :] = False
        if keep.all():
            return None
        indices = np.flatnonzero(keep)
        kept = log_probs[indices]
        return indices, kept - np.logaddexp.reduce(kept)
